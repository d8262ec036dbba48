//! The one error every entry point (CLI, config file, network request) reports for bad input:
//! the parameter's name, the value given, and the range it must lie in.

use std::fmt;

/// A parameter outside its allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ParamError {
    /// Parameter name as the user spells it (CLI flag / config key / message field).
    pub name: String,
    /// The value that was given, as text.
    pub value: String,
    /// The allowed range or rule, in words.
    pub allowed: String,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "invalid {} = {}: allowed {}",
            self.name, self.value, self.allowed
        )
    }
}

impl ParamError {
    /// A new error for `name` with `value`, allowed `allowed`.
    pub fn new(
        name: impl Into<String>,
        value: impl fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        Self {
            name: name.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Require a finite `value` with `lo ≤ value` (or `<` when `lo_open`) and `value < hi`
/// (or `≤` when `!hi_open`).
pub fn check_range(
    name: &str,
    value: f64,
    lo: f64,
    lo_open: bool,
    hi: f64,
    hi_open: bool,
) -> Result<f64, ParamError> {
    let ok_lo = if lo_open { value > lo } else { value >= lo };
    let ok_hi = if hi_open { value < hi } else { value <= hi };
    if value.is_finite() && ok_lo && ok_hi {
        Ok(value)
    } else {
        let l = if lo_open { "(" } else { "[" };
        let h = if hi_open { ")" } else { "]" };
        let hs = if hi.is_infinite() {
            "inf".to_string()
        } else {
            hi.to_string()
        };
        Err(ParamError::new(
            name,
            value,
            format!("a finite number in {l}{lo}, {hs}{h}"),
        ))
    }
}
