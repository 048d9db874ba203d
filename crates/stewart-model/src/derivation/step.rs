//! One line of the worked calculation and how it compares with the paper.

use serde::{Deserialize, Serialize};

/// How a line compares with the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Agreement {
    /// An input value (given, not computed).
    Input,
    /// The paper's arithmetic on its own printed operands gives its printed result, to the printed precision.
    Agrees,
    /// Off by about one unit in the last printed digit (a rounding or truncation slip).
    LastDigit,
    /// It does not: the printed result does not follow from the printed operands.
    Disagrees,
    /// Nothing printed to compare with.
    NotPrinted,
}

/// One line of the worked calculation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DerivationStep {
    /// Stable identifier (`k_ls_bend`, `k3`, `m1` ...).
    pub key: String,
    /// The paper's symbol.
    pub symbol: String,
    /// The formula as text.
    pub formula: String,
    /// The unit of the value.
    pub unit: String,
    /// The value recomputed from the current inputs.
    pub value: f64,
    /// The paper's printed value, as printed.
    pub printed: Option<String>,
    /// The printed value as a number.
    pub printed_value: Option<f64>,
    /// This line's formula applied to the paper's own printed operands.
    pub from_printed_operands: Option<f64>,
    /// `(from_printed_operands - printed) / printed`.
    pub line_relative_error: Option<f64>,
    /// The relative tolerance implied by the printed digits of the operands and the result.
    pub tolerance: Option<f64>,
    /// `(value - printed) / printed`: how far the current inputs put this line from the paper.
    pub relative_difference: Option<f64>,
    /// The verdict on the paper's arithmetic for this line.
    pub agreement: Agreement,
    /// A remark, where one is due.
    pub note: Option<String>,
}
