//! Particle size distribution (SPEC §1, paper Sec. II A–B, III): a cumulative volume
//! distribution `h(d) = I_{d_r}(a, b)` over `[d_min, d_max]`, cut into size classes, with the
//! paper's representativity rules fixing how many discs each class gets.

pub mod domain;

use std::f64::consts::PI;

use statrs::function::beta::{beta_reg, inv_beta_reg};

use crate::rng::{self, PackRng};
use crate::validate::{check_range, ParamError};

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

/// Allowed `d_max` range: only ratios matter, and this keeps every product of diameters far
/// from f64 overflow and underflow.
pub const D_MAX_RANGE: (f64, f64) = (1e-100, 1e100);

/// Largest number of classes accepted (`N_c`).
pub const MAX_CLASSES: u32 = 1000;

/// Largest `N_p_max` accepted: the drawn diameters are held in memory (8 bytes per disc,
/// before the packing itself), so larger limits could only fail by exhausting memory.
pub const MAX_N_MAX: u64 = 1_000_000_000;

impl PsdParams {
    /// Check every field against its allowed range, naming the first bad one as the user spells
    /// it (`span`, `a`, `b`, `d-max`, `classes`, `per-class-min`, `n-min`, `n-max`).
    pub fn validate(&self) -> Result<(), PsdError> {
        check_range("span", self.span, 0.0, false, 1.0, true)?;
        check_range("a", self.a, 0.0, true, f64::INFINITY, true)?;
        check_range("b", self.b, 0.0, true, f64::INFINITY, true)?;
        check_range("d-max", self.d_max, D_MAX_RANGE.0, false, D_MAX_RANGE.1, false)?;
        check_count("classes", u64::from(self.classes), u64::from(MAX_CLASSES))?;
        check_count("per-class-min", self.per_class_min, u64::MAX)?;
        check_count("n-min", self.n_min, u64::MAX)?;
        check_count("n-max", self.n_max, MAX_N_MAX)?;
        Ok(())
    }

    /// Smallest diameter `d_min = d_max (1 − s)/(1 + s)`, same unit as `d_max`.
    pub fn d_min(&self) -> f64 {
        self.d_max * (1.0 - self.span) / (1.0 + self.span)
    }
}

/// Require an integer count in `[1, hi]`.
pub(crate) fn check_count(name: &str, value: u64, hi: u64) -> Result<u64, ParamError> {
    if (1..=hi).contains(&value) {
        Ok(value)
    } else if hi == u64::MAX {
        Err(ParamError::new(name, value, "an integer ≥ 1"))
    } else {
        Err(ParamError::new(name, value, format!("an integer in [1, {hi}]")))
    }
}

/// One size class `[lo, hi]` of the distribution (diameters in the unit of `d_max`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SizeClass {
    /// Smallest diameter of the class.
    pub lo: f64,
    /// Largest diameter of the class.
    pub hi: f64,
    /// Volume (area) fraction `f_i = h(hi) − h(lo)` of the class in the CVD, in `[0, 1]`.
    pub volume_fraction: f64,
    /// Number median `d_m,i = 2·lo·hi/(lo + hi)` of the class (volume uniform in `d`).
    pub median: f64,
    /// Number of discs `N_i` the representativity rules give this class.
    pub count: u64,
}

/// A sampled-ready size distribution: the classes with their disc counts (SPEC §1).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Psd {
    /// The parameters it was built from.
    pub params: PsdParams,
    /// Smallest diameter `d_min`.
    pub d_min: f64,
    /// Largest diameter `d_max`.
    pub d_max: f64,
    /// The classes in increasing diameter order; their edges tile `[d_min, d_max]`.
    pub classes: Vec<SizeClass>,
    /// Total number of discs `N_p = Σ N_i` (≤ `n_max`).
    pub n_particles: u64,
}

/// What `--json` prints about a distribution: the [`Psd`] plus its analytic `C_u`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PsdSummary<'a> {
    /// The parameters it was built from.
    pub params: &'a PsdParams,
    /// Total number of discs `N_p`.
    pub n_particles: u64,
    /// Smallest diameter `d_min`.
    pub d_min: f64,
    /// Largest diameter `d_max`.
    pub d_max: f64,
    /// Analytic coefficient of uniformity `d_60/d_10` (≥ 1).
    pub c_u_analytic: f64,
    /// The classes with their counts.
    pub classes: &'a [SizeClass],
}

/// Volume-fraction difference of the regularized incomplete beta `I(a, b)` between reduced
/// diameters `x_lo ≤ x_hi`, with `y = 1 − x` given separately (computed from `d_max − d`, so
/// exact near 1). Uses `I_x(a,b) = 1 − I_{1−x}(b,a)` in the upper tail, so that tiny fractions
/// of the classes near `d_max` are not lost to cancellation against 1.
fn beta_mass(a: f64, b: f64, (x_lo, y_lo): (f64, f64), (x_hi, y_hi): (f64, f64)) -> f64 {
    if beta_reg(a, b, x_lo) <= 0.5 {
        beta_reg(a, b, x_hi) - beta_reg(a, b, x_lo)
    } else {
        beta_reg(b, a, y_lo) - beta_reg(b, a, y_hi)
    }
}

/// Class edges `d_0 = d_min < … < d_{N_c} = d_max` (first and last set exactly).
fn edges(p: &PsdParams, d_min: f64) -> Vec<f64> {
    let n = p.classes;
    let mut e: Vec<f64> = (0..=n)
        .map(|i| {
            let t = f64::from(i) / f64::from(n);
            match p.spacing {
                Spacing::Linear => d_min + (p.d_max - d_min) * t,
                Spacing::Geometric => d_min * (p.d_max / d_min).powf(t),
            }
        })
        .collect();
    e[0] = d_min;
    e[n as usize] = p.d_max;
    e
}

/// The classes and their counts `N_i`, without the `n_max` check. On counts beyond `u64`
/// (or a class whose positive volume fraction underflows f64, which would need more discs than
/// any `u64`) it returns `NotAccessible` with `required = u64::MAX`, read "at least u64::MAX".
fn plan(p: &PsdParams) -> Result<(f64, Vec<SizeClass>), PsdError> {
    p.validate()?;
    let d_min = p.d_min();
    if d_min >= p.d_max {
        // s = 0 (or so small that d_min rounds to d_max): monodisperse, N_p = N_p_min.
        let one = SizeClass {
            lo: p.d_max,
            hi: p.d_max,
            volume_fraction: 1.0,
            median: p.d_max,
            count: p.n_min,
        };
        return Ok((d_min, vec![one]));
    }
    let overflow = PsdError::NotAccessible {
        required: u64::MAX,
        limit: p.n_max,
    };
    let width = p.d_max - d_min;
    let reduced = |d: f64| {
        (
            ((d - d_min) / width).clamp(0.0, 1.0),
            ((p.d_max - d) / width).clamp(0.0, 1.0),
        )
    };
    let e = edges(p, d_min);
    let mut classes: Vec<SizeClass> = e
        .windows(2)
        .map(|w| {
            let (lo, hi) = (w[0], w[1]);
            SizeClass {
                lo,
                hi,
                volume_fraction: beta_mass(p.a, p.b, reduced(lo), reduced(hi)).max(0.0),
                median: 2.0 * lo * hi / (lo + hi),
                count: 0,
            }
        })
        .collect();
    if classes
        .iter()
        .any(|c| c.volume_fraction == 0.0 && c.hi > c.lo)
    {
        return Err(overflow);
    }
    // n_i = f_i / V(d_m,i) with V(d) = π d²/4; classes with f_i = 0 (only possible when
    // lo = hi, i.e. a degenerate class at a span of ~1e-16) hold nothing and get N_i = 0.
    let density = |c: &SizeClass| c.volume_fraction / (PI * c.median * c.median / 4.0);
    let n_least = classes
        .iter()
        .filter(|c| c.volume_fraction > 0.0)
        .map(density)
        .fold(f64::INFINITY, f64::min);
    let mut first_total: u64 = 0;
    // N'_i = floor(N_plc_min · n_i / min_j n_j), in f64 until it is known to fit a u64.
    for c in classes.iter_mut().filter(|c| c.volume_fraction > 0.0) {
        let n = (p.per_class_min as f64 * (density(c) / n_least)).floor();
        // 2^64 as f64: anything at or above it does not fit a u64.
        if n >= 18_446_744_073_709_551_616.0 {
            return Err(overflow);
        }
        c.count = n as u64;
        first_total = first_total.checked_add(c.count).ok_or(overflow.clone())?;
    }
    if first_total < p.n_min {
        // N_i = floor(N_p_min / N'_p · N'_i), in exact integer arithmetic.
        for c in &mut classes {
            c.count = (u128::from(p.n_min) * u128::from(c.count) / u128::from(first_total)) as u64;
        }
    }
    Ok((d_min, classes))
}

impl Psd {
    /// Build the distribution: classes, volume fractions and counts by the representativity
    /// rules of SPEC §1. Refuses with [`PsdError::NotAccessible`] when `N_p > n_max` (accessible
    /// means `N_p ≤ N_p_max`; the paper's Eq. 13 writes `<`, SPEC wins), never truncating.
    ///
    /// Monodisperse case: `s = 0` gives one class `[d_max, d_max]` with `N_p = n_min` discs
    /// (`per-class-min` plays no role there).
    pub fn new(params: PsdParams) -> Result<Psd, PsdError> {
        let (d_min, classes) = plan(&params)?;
        let n_particles = total(&classes).ok_or(PsdError::NotAccessible {
            required: u64::MAX,
            limit: params.n_max,
        })?;
        if n_particles > params.n_max {
            return Err(PsdError::NotAccessible {
                required: n_particles,
                limit: params.n_max,
            });
        }
        Ok(Psd {
            params,
            d_min,
            d_max: params.d_max,
            classes,
            n_particles,
        })
    }

    /// The number of discs `N_p` the distribution requires, ignoring `n_max` (used for the
    /// accessible domain). Saturates at `u64::MAX` when the count does not fit a `u64`.
    pub fn required_particles(params: &PsdParams) -> Result<u64, PsdError> {
        match plan(params) {
            Ok((_, classes)) => Ok(total(&classes).unwrap_or(u64::MAX)),
            Err(PsdError::NotAccessible { required, .. }) => Ok(required),
            Err(e) => Err(e),
        }
    }

    /// Cumulative volume distribution `h(d) = I_{d_r}(a, b)` in `[0, 1]`: the volume fraction of
    /// discs of diameter ≤ `d` (0 below `d_min`, 1 from `d_max`; a step at `d_max` when `s = 0`).
    pub fn cvd(&self, d: f64) -> f64 {
        if d >= self.d_max {
            1.0
        } else if d <= self.d_min {
            0.0
        } else {
            beta_reg(
                self.params.a,
                self.params.b,
                (d - self.d_min) / (self.d_max - self.d_min),
            )
        }
    }

    /// Diameter `d_x = h⁻¹(x/100) = d_min + (d_max − d_min)·I⁻¹(x/100; a, b)` below which lies
    /// `x` percent of the volume.
    fn diameter_at_percent(&self, x: f64) -> f64 {
        self.d_min
            + (self.d_max - self.d_min) * inv_beta_reg(self.params.a, self.params.b, x / 100.0)
    }

    /// Analytic coefficient of uniformity `C_u = d_60/d_10` of the CVD (1 when monodisperse;
    /// → 6 for `a = b = 1` as `s → 1`).
    pub fn c_u_analytic(&self) -> f64 {
        if self.d_min >= self.d_max {
            return 1.0;
        }
        self.diameter_at_percent(60.0) / self.diameter_at_percent(10.0)
    }

    /// The diameters class by class, `N_i` per class in increasing class order, each drawn by
    /// inverse transform of the class's number CDF `F_i(d) = (1/lo − 1/d)/(1/lo − 1/hi)`:
    /// `d = 1/(1/lo − u(1/lo − 1/hi))`, `u` = [`rng::uniform`], clamped to `[lo, hi]` against
    /// rounding.
    fn draw_by_class(&self, rng: &mut PackRng) -> Vec<f64> {
        let mut out = Vec::with_capacity(usize::try_from(self.n_particles).unwrap_or(0));
        for c in &self.classes {
            let (inv_lo, inv_hi) = (1.0 / c.lo, 1.0 / c.hi);
            for _ in 0..c.count {
                let u = rng::uniform(rng);
                out.push((1.0 / (inv_lo - u * (inv_lo - inv_hi))).clamp(c.lo, c.hi));
            }
        }
        out
    }

    /// The `N_p` diameters in deposition order: drawn class by class (see SPEC §1; inverse
    /// transform of `F_i` with [`rng::uniform`]), then the whole list shuffled by Fisher–Yates
    /// ([`rng::shuffle`]). The generator is ChaCha8 ([`crate::rng`]), so the same parameters and
    /// generator state give the same list on every machine.
    pub fn sample(&self, rng: &mut PackRng) -> Vec<f64> {
        let mut d = self.draw_by_class(rng);
        rng::shuffle(rng, &mut d);
        d
    }

    /// The serializable summary printed by `--json`.
    pub fn summary(&self) -> PsdSummary<'_> {
        PsdSummary {
            params: &self.params,
            n_particles: self.n_particles,
            d_min: self.d_min,
            d_max: self.d_max,
            c_u_analytic: self.c_u_analytic(),
            classes: &self.classes,
        }
    }

    /// A human-readable table: one row per class (index, `lo`, `hi`, `f_i`, `N_i`, median),
    /// then `N_p`, `d_min`, `d_max` and the analytic `C_u`.
    pub fn summary_table(&self) -> String {
        let mut s = format!(
            "{:>5} {:>12} {:>12} {:>12} {:>10} {:>12}\n",
            "class", "lo", "hi", "f_i", "N_i", "median"
        );
        for (i, c) in self.classes.iter().enumerate() {
            s.push_str(&format!(
                "{:>5} {:>12.6} {:>12.6} {:>12.6e} {:>10} {:>12.6}\n",
                i + 1,
                c.lo,
                c.hi,
                c.volume_fraction,
                c.count,
                c.median
            ));
        }
        s.push_str(&format!(
            "N_p = {}, d_min = {:.6}, d_max = {:.6}, C_u = {:.4}\n",
            self.n_particles,
            self.d_min,
            self.d_max,
            self.c_u_analytic()
        ));
        s
    }
}

/// `Σ N_i`, or `None` if it does not fit a `u64`.
fn total(classes: &[SizeClass]) -> Option<u64> {
    classes.iter().try_fold(0u64, |acc, c| acc.checked_add(c.count))
}

/// Empirical coefficient of uniformity `d_60/d_10` of a drawn sample, from volume-weighted
/// quantiles: diameters sorted, weights `∝ d²` (disc area), and `d_x` = the smallest diameter
/// whose cumulative area fraction reaches `x/100` (no interpolation). O(N log N).
/// NaN for an empty sample or one without positive total area.
pub fn c_u_sample(diameters: &[f64]) -> f64 {
    let mut d = diameters.to_vec();
    d.sort_by(f64::total_cmp);
    let area: f64 = d.iter().map(|x| x * x).sum();
    if !(area > 0.0 && area.is_finite()) {
        return f64::NAN;
    }
    let (t10, t60) = (0.1 * area, 0.6 * area);
    let (mut d10, mut d60) = (f64::NAN, f64::NAN);
    let mut cum = 0.0;
    for &x in &d {
        cum += x * x;
        if d10.is_nan() && cum >= t10 {
            d10 = x;
        }
        if cum >= t60 {
            d60 = x;
            break;
        }
    }
    // The running sum ends exactly at `area` (same terms, same order), so both are set.
    d60 / d10
}
