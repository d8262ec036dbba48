//! The size-distribution flags shared by `psd`, `domain`, `pack` and `sweep` (SPEC §1), as one
//! clap argument group. Counts accept integer-valued scientific notation (`1e5`).

use crate::psd::{PsdParams, Spacing};
use crate::validate::ParamError;

/// Class spacing as a command-line value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SpacingArg {
    /// Equal class widths (the paper's choice).
    Linear,
    /// Edges in geometric progression from d_min to d_max.
    Geometric,
}

impl From<SpacingArg> for Spacing {
    fn from(s: SpacingArg) -> Self {
        match s {
            SpacingArg::Linear => Spacing::Linear,
            SpacingArg::Geometric => Spacing::Geometric,
        }
    }
}

/// Size distribution and sampling parameters (paper Sec. II A–B).
#[derive(Debug, Clone, clap::Args)]
pub struct PsdArgs {
    /// Size span s = (d_max − d_min)/(d_max + d_min), in [0, 1); 0 is monodisperse.
    #[arg(long, allow_negative_numbers = true)]
    pub span: f64,
    /// Beta shape parameter a > 0 of the cumulative volume distribution [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub a: Option<f64>,
    /// Beta shape parameter b > 0 of the cumulative volume distribution [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub b: Option<f64>,
    /// Largest diameter d_max, the length unit (only ratios matter).
    #[arg(long = "d-max", default_value_t = 1.0, allow_negative_numbers = true)]
    pub d_max: f64,
    /// Number of size classes N_c.
    #[arg(long, default_value = "10", value_parser = parse_count_u32)]
    pub classes: u32,
    /// Class spacing.
    #[arg(long, value_enum, default_value_t = SpacingArg::Linear)]
    pub spacing: SpacingArg,
    /// Minimum number of discs in the least populated class, N_plc_min.
    #[arg(long = "per-class-min", default_value = "10", value_parser = parse_count)]
    pub per_class_min: u64,
    /// Minimum total number of discs N_p_min.
    #[arg(long = "n-min", default_value = "30000", value_parser = parse_count)]
    pub n_min: u64,
    /// Realizability limit N_p_max: a distribution needing more discs is refused. `domain`
    /// takes a comma-separated list (e.g. 1e5,1e6); every other command exactly one.
    #[arg(long = "n-max", default_value = "100000", value_delimiter = ',', value_parser = parse_count)]
    pub n_max: Vec<u64>,
}

impl PsdArgs {
    /// The parameters, unvalidated except that `--n-max` must be a single value here
    /// ([`crate::psd::Psd::new`] checks every range).
    pub fn params(&self) -> Result<PsdParams, ParamError> {
        let n_max = match self.n_max.as_slice() {
            [one] => *one,
            many => {
                let text: Vec<String> = many.iter().map(u64::to_string).collect();
                return Err(ParamError::new(
                    "n-max",
                    text.join(","),
                    "a single integer (a list only for `domain`)",
                ));
            }
        };
        Ok(self.params_with_n_max(n_max))
    }

    /// The parameters with `n_max` in place of `--n-max` (for `domain`, which takes a list).
    pub fn params_with_n_max(&self, n_max: u64) -> PsdParams {
        PsdParams {
            span: self.span,
            a: self.a.unwrap_or(1.0),
            b: self.b.unwrap_or(1.0),
            d_max: self.d_max,
            classes: self.classes,
            spacing: self.spacing.into(),
            per_class_min: self.per_class_min,
            n_min: self.n_min,
            n_max,
        }
    }
}

/// Largest count written in scientific notation that is still an exact integer in f64.
const EXACT_F64_INT: f64 = 9_007_199_254_740_992.0;

/// A non-negative integer, written plainly (`100000`) or in integer-valued scientific
/// notation (`1e5`, `2.5e4`); ranges are checked later, by the parameter's validation.
pub fn parse_count(s: &str) -> Result<u64, String> {
    if let Ok(n) = s.parse::<u64>() {
        return Ok(n);
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v <= EXACT_F64_INT => {
            Ok(v as u64)
        }
        _ => Err(format!("`{s}` is not a non-negative integer")),
    }
}

/// [`parse_count`] for counts held in a `u32`.
pub fn parse_count_u32(s: &str) -> Result<u32, String> {
    let n = parse_count(s)?;
    u32::try_from(n).map_err(|_| format!("`{s}` is above {}", u32::MAX))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_accept_scientific_notation() {
        assert_eq!(parse_count("100000"), Ok(100_000));
        assert_eq!(parse_count("1e5"), Ok(100_000));
        assert_eq!(parse_count("2.5e4"), Ok(25_000));
        assert_eq!(parse_count("0"), Ok(0));
        for bad in ["1.5", "-1", "1e300", "nan", "inf", "", "x"] {
            assert!(parse_count(bad).is_err(), "{bad}");
        }
        assert!(parse_count_u32("1e10").is_err());
    }
}
