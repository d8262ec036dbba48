//! Particle size distribution (SPEC §1, paper Sec. II A–B, III): a cumulative volume
//! distribution `h(d) = I_{d_r}(a, b)` over `[d_min, d_max]`, cut into size classes, with the
//! paper's representativity rules fixing how many discs each class gets.

use crate::rng::PackRng;
use crate::validate::ParamError;

/// How the class edges divide `[d_min, d_max]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spacing {
    /// Equal widths `(d_max − d_min)/N_c` (the paper's choice).
    Linear,
    /// Edges `d_min·(d_max/d_min)^(i/N_c)`.
    Geometric,
}

/// Everything that fixes a size distribution and its sampling.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PsdParams {
    /// Size span `s = (d_max − d_min)/(d_max + d_min)`, in `[0, 1)`.
    pub span: f64,
    /// Beta shape parameter `a > 0`.
    pub a: f64,
    /// Beta shape parameter `b > 0`.
    pub b: f64,
    /// Largest diameter (> 0; only ratios matter, default 1).
    pub d_max: f64,
    /// Number of classes `N_c` (≥ 1).
    pub classes: u32,
    /// Class spacing.
    pub spacing: Spacing,
    /// Minimum discs in the least populated class, `N_plc_min` (≥ 1).
    pub per_class_min: u64,
    /// Minimum total number of discs `N_p_min` (≥ 1).
    pub n_min: u64,
    /// Realizability limit `N_p_max` (≥ 1): a distribution needing more is not accessible.
    pub n_max: u64,
}

impl Default for PsdParams {
    fn default() -> Self {
        Self {
            span: 0.5,
            a: 1.0,
            b: 1.0,
            d_max: 1.0,
            classes: 10,
            spacing: Spacing::Linear,
            per_class_min: 10,
            n_min: 30_000,
            n_max: 100_000,
        }
    }
}

/// Why a size distribution cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PsdError {
    /// A parameter is outside its allowed range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The distribution needs more discs than `N_p_max` (paper Eq. 13).
    #[error("distribution not statistically accessible: it needs N_p = {required} discs, above n-max = {limit}")]
    NotAccessible {
        /// The `N_p` the representativity rules require.
        required: u64,
        /// The `N_p_max` in force.
        limit: u64,
    },
}
