//! The engine's number formatting for messages: a value in plain or scientific notation, a duration.

/// Formats a number for an error message: plain between 1e-3 and 1e6 in magnitude (and whole
/// numbers below 1e12, such as counts), scientific otherwise (`1e300`, not a 301-digit number),
/// and `NaN`, `inf`, `-inf` as such.
pub fn format_value(value: f64) -> String {
    if value.is_nan() {
        "NaN".to_owned()
    } else if value.is_infinite() {
        if value > 0.0 { "inf" } else { "-inf" }.to_owned()
    } else if value == 0.0
        || (1e-3..1e6).contains(&value.abs())
        || (value.fract() == 0.0 && value.abs() < 1e12)
    {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

/// Formats a duration for a message: `12.345 ms` below one second, `1.234 s` from one second.
pub fn format_seconds(s: f64) -> String {
    if s < 1.0 {
        format!("{:.3} ms", s * 1e3)
    } else {
        format!("{s:.3} s")
    }
}
