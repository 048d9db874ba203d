//! Display units: SI or US customary, applied to every field and plot (the model stays in SI).

use serde::{Deserialize, Serialize};
use stewart_model::params::ParamKind;

/// The unit system of every field and plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Units {
    /// kg, N/m, N s/m, N, um, mm/s, J.
    #[default]
    Si,
    /// lb, lbf/in, lbf s/in, lbf, mil (0.001 in), in/s, in lbf.
    Us,
}

/// A physical quantity shown to the user.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// kg | lb
    Mass,
    /// N/m | lbf/in
    Stiffness,
    /// N s/m | lbf s/in
    Damping,
    /// N | lbf
    Force,
    /// N s | lbf s
    Impulse,
    /// Displacement: um | mil
    Displacement,
    /// mm/s | in/s
    Velocity,
    /// m/s^2 | in/s^2
    Acceleration,
    /// J | in lbf
    Energy,
}

const LB_KG: f64 = 0.453_592_37;
const LBF_N: f64 = 4.448_221_615_260_5;
const IN_M: f64 = 0.0254;

impl Quantity {
    /// The quantity of a model parameter.
    pub fn of(kind: ParamKind) -> Self {
        match kind {
            ParamKind::Mass => Self::Mass,
            ParamKind::Stiffness => Self::Stiffness,
            ParamKind::Damping => Self::Damping,
        }
    }

    /// SI value per display unit: `si = display * factor`.
    pub fn factor(self, units: Units) -> f64 {
        match (self, units) {
            (Self::Mass, Units::Si) | (Self::Stiffness, Units::Si) | (Self::Damping, Units::Si) => {
                1.0
            }
            (Self::Force | Self::Impulse | Self::Energy | Self::Acceleration, Units::Si) => 1.0,
            (Self::Displacement, Units::Si) => 1e-6,
            (Self::Velocity, Units::Si) => 1e-3,
            (Self::Mass, Units::Us) => LB_KG,
            (Self::Stiffness | Self::Damping, Units::Us) => LBF_N / IN_M,
            (Self::Force | Self::Impulse, Units::Us) => LBF_N,
            (Self::Displacement, Units::Us) => 1e-3 * IN_M,
            (Self::Velocity | Self::Acceleration, Units::Us) => IN_M,
            (Self::Energy, Units::Us) => LBF_N * IN_M,
        }
    }

    /// The unit's symbol.
    pub fn unit(self, units: Units) -> &'static str {
        match (self, units) {
            (Self::Mass, Units::Si) => "kg",
            (Self::Stiffness, Units::Si) => "N/m",
            (Self::Damping, Units::Si) => "N s/m",
            (Self::Force, Units::Si) => "N",
            (Self::Impulse, Units::Si) => "N s",
            (Self::Displacement, Units::Si) => "µm",
            (Self::Velocity, Units::Si) => "mm/s",
            (Self::Acceleration, Units::Si) => "m/s²",
            (Self::Energy, Units::Si) => "J",
            (Self::Mass, Units::Us) => "lb",
            (Self::Stiffness, Units::Us) => "lbf/in",
            (Self::Damping, Units::Us) => "lbf s/in",
            (Self::Force, Units::Us) => "lbf",
            (Self::Impulse, Units::Us) => "lbf s",
            (Self::Displacement, Units::Us) => "mil",
            (Self::Velocity, Units::Us) => "in/s",
            (Self::Acceleration, Units::Us) => "in/s²",
            (Self::Energy, Units::Us) => "in lbf",
        }
    }

    /// SI to display.
    pub fn to_display(self, units: Units, si: f64) -> f64 {
        si / self.factor(units)
    }

    /// Display to SI.
    pub fn to_si(self, units: Units, display: f64) -> f64 {
        display * self.factor(units)
    }
}

/// The styles of the app's one number formatter, [`format_number`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Fields and labels: seven significant digits, trailing zeros dropped, in 1e-3 to 1e6;
    /// beyond, `3.60000e8` (`50.787k` style values read back exactly as typed).
    Field,
    /// Sentences (the lessons): three decimals, trailing zeros dropped, in 1e-2 to 1e5; beyond,
    /// four significant digits with the mantissa's trailing zeros dropped (`1.667e6`).
    Short,
    /// Tables of estimates: five significant digits in exponent form (`4.8212e4`), 0 as `0`.
    Scientific,
}

/// A number for the screen in a style (see [`Style`]); data files use [`format_full`].
pub fn format_number(v: f64, style: Style) -> String {
    if v == 0.0 {
        return "0".to_owned();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    match style {
        Style::Field if (1e-3..1e6).contains(&a) => {
            // Seven significant digits, trailing zeros dropped.
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let decimals = (6 - a.log10().floor() as i32).max(0) as usize;
            trim_decimals(&format!("{v:.decimals$}")).to_owned()
        }
        Style::Field => format!("{v:.5e}"),
        Style::Short if (1e-2..1e5).contains(&a) => format!("{}", (v * 1e3).round() / 1e3),
        Style::Short => {
            let e = format!("{v:.4e}");
            // 1.6670e6 -> 1.667e6
            match e.split_once('e') {
                Some((m, x)) => format!("{}e{x}", trim_decimals(m)),
                None => e,
            }
        }
        Style::Scientific => format!("{v:.4e}"),
    }
}

/// `1.2300` -> `1.23`, `5.000` -> `5`; a number without a decimal point stays as it is.
fn trim_decimals(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// A number in the [`Style::Field`] style (fields and labels): the formatter most calls want.
pub fn format_eng(v: f64) -> String {
    format_number(v, Style::Field)
}

/// A number written in full for data files: the shortest form that reads back the same, and
/// nothing for a value that is not finite.
pub fn format_full(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn us_factors_match_definitions() {
        // 1 lbf/in = 4.4482216152605 N / 0.0254 m = 175.1268 N/m.
        assert!((Quantity::Stiffness.factor(Units::Us) - 175.126_835_246_476_4).abs() < 1e-9);
        let back = Quantity::Mass.to_si(Units::Us, Quantity::Mass.to_display(Units::Us, 2167.079));
        assert!((back - 2167.079).abs() < 1e-9);
        assert_eq!(format_eng(50_787.0), "50787");
        assert_eq!(format_eng(3.6e8), "3.60000e8");
        assert_eq!(format_eng(428_472.312_05), "428472.3");
        assert_eq!(format_eng(9.023_637_933), "9.023638");
        assert_eq!(format_eng(2167.079), "2167.079");
        assert_eq!(format_number(1.667e6, Style::Short), "1.667e6");
        assert_eq!(format_number(10.4482, Style::Short), "10.448");
        assert_eq!(format_number(48_212.345, Style::Scientific), "4.8212e4");
        assert_eq!(format_number(0.0, Style::Scientific), "0");
    }
}
