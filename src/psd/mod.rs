//! Particle size distribution (SPEC §1, paper Sec. II A–B, III): a cumulative volume
//! distribution `h(d) = I_{d_r}(a, b)` over `[d_min, d_max]`, cut into size classes, with the
//! paper's representativity rules fixing how many discs each class gets.

pub mod domain;

use std::f64::consts::PI;

use statrs::function::beta::beta_reg;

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
    #[error(
        "distribution not statistically accessible: it needs N_p = {} discs, above n-max = {limit}",
        required_text(*.required)
    )]
    NotAccessible {
        /// The `N_p` the representativity rules require; `u64::MAX` reads "at least u64::MAX"
        /// (the count does not fit a `u64`).
        required: u64,
        /// The `N_p_max` in force.
        limit: u64,
    },
}

/// `N_p` as text, with the saturated value `u64::MAX` spelt as a lower bound.
fn required_text(required: u64) -> String {
    if required == u64::MAX {
        format!("at least {required}")
    } else {
        required.to_string()
    }
}

/// Allowed `d_max` range: only ratios matter, and this keeps every product of diameters far
/// from f64 overflow and underflow.
pub const D_MAX_RANGE: (f64, f64) = (1e-100, 1e100);

/// Largest shape parameter `a`, `b` accepted. statrs evaluates `I_x(a, b)` by a continued
/// fraction cut at 140 terms, which converges for shapes up to about this size; beyond it the
/// CVD would be silently wrong (and such peaked CVDs need astronomically many discs anyway).
pub const SHAPE_MAX: f64 = 1000.0;

/// Largest number of classes accepted (`N_c`).
pub const MAX_CLASSES: u32 = 1000;

/// Largest `N_p_max` accepted: the drawn diameters are held in memory (8 bytes per disc,
/// before the packing itself), so larger limits could only fail by exhausting memory.
pub const MAX_N_MAX: u64 = 1_000_000_000;

impl PsdParams {
    /// Check every field against its allowed range, naming the first bad one as the user spells
    /// it (`span`, `a`, `b`, `d-max`, `classes`, `per-class-min`, `n-min`, `n-max`); NaN and
    /// infinities are refused, and `n-min ≤ n-max` is required.
    pub fn validate(&self) -> Result<(), PsdError> {
        check_range("span", self.span, 0.0, false, 1.0, true)?;
        check_range("a", self.a, 0.0, true, SHAPE_MAX, false)?;
        check_range("b", self.b, 0.0, true, SHAPE_MAX, false)?;
        check_range(
            "d-max",
            self.d_max,
            D_MAX_RANGE.0,
            false,
            D_MAX_RANGE.1,
            false,
        )?;
        check_count("classes", u64::from(self.classes), u64::from(MAX_CLASSES))?;
        check_count("per-class-min", self.per_class_min, u64::MAX)?;
        check_count("n-min", self.n_min, u64::MAX)?;
        check_count("n-max", self.n_max, MAX_N_MAX)?;
        if self.n_min > self.n_max {
            return Err(ParamError::new(
                "n-min",
                self.n_min,
                format!("an integer in [1, n-max = {}]", self.n_max),
            )
            .into());
        }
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
        Err(ParamError::new(
            name,
            value,
            format!("an integer in [1, {hi}]"),
        ))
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

/// A size distribution ready to be sampled: the classes with their disc counts (SPEC §1).
/// Only [`Psd::new`] builds one, so its counts always obey the representativity rules and
/// `N_p ≤ n_max`.
#[derive(Clone, Debug, PartialEq)]
pub struct Psd {
    params: PsdParams,
    d_min: f64,
    classes: Vec<SizeClass>,
    n_particles: u64,
}

/// What `polypack psd --json` prints about a distribution: the [`Psd`] plus its analytic `C_u`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PsdSummary<'a> {
    /// The parameters it was built from.
    pub params: &'a PsdParams,
    /// Total number of discs `N_p`.
    pub n_particles: u64,
    /// Smallest diameter `d_min` (unit of `d_max`).
    pub d_min: f64,
    /// Largest diameter `d_max`.
    pub d_max: f64,
    /// Analytic coefficient of uniformity `d_60/d_10` (≥ 1).
    pub c_u_analytic: f64,
    /// The classes with their counts, in increasing diameter order.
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
        return Ok((p.d_max, vec![one]));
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
    let mut classes: Vec<SizeClass> = edges(p, d_min)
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
        // N_i = floor(N_p_min / N'_p · N'_i), in exact integer arithmetic (N'_p ≥ N_plc_min ≥ 1).
        for c in &mut classes {
            c.count = (u128::from(p.n_min) * u128::from(c.count) / u128::from(first_total)) as u64;
        }
    }
    Ok((d_min, classes))
}

/// `Σ N_i`, or `None` if it does not fit a `u64`.
fn total(classes: &[SizeClass]) -> Option<u64> {
    classes
        .iter()
        .try_fold(0u64, |acc, c| acc.checked_add(c.count))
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
        let n_particles = total(&classes).unwrap_or(u64::MAX);
        if n_particles > params.n_max {
            return Err(PsdError::NotAccessible {
                required: n_particles,
                limit: params.n_max,
            });
        }
        Ok(Psd {
            params,
            d_min,
            classes,
            n_particles,
        })
    }

    /// The number of discs `N_p` the distribution requires, whatever `n_max` is (the accessible
    /// domain compares it with several limits). Saturates at `u64::MAX` when it does not fit a
    /// `u64`. Fails only on an invalid parameter.
    pub fn required_particles(params: &PsdParams) -> Result<u64, PsdError> {
        match plan(params) {
            Ok((_, classes)) => Ok(total(&classes).unwrap_or(u64::MAX)),
            Err(PsdError::NotAccessible { required, .. }) => Ok(required),
            Err(e) => Err(e),
        }
    }

    /// The parameters the distribution was built from.
    pub fn params(&self) -> &PsdParams {
        &self.params
    }

    /// Smallest diameter `d_min = d_max (1 − s)/(1 + s)` (equal to `d_max` when monodisperse).
    pub fn d_min(&self) -> f64 {
        self.d_min
    }

    /// Largest diameter `d_max`.
    pub fn d_max(&self) -> f64 {
        self.params.d_max
    }

    /// The classes in increasing diameter order; their edges tile `[d_min, d_max]`.
    pub fn classes(&self) -> &[SizeClass] {
        &self.classes
    }

    /// Total number of discs `N_p = Σ N_i` (`n_min ≤ N_p ≤ n_max` up to the floors of Eq. 6).
    pub fn n_particles(&self) -> u64 {
        self.n_particles
    }

    /// Whether the distribution is monodisperse (`s = 0`: every disc has diameter `d_max`).
    pub fn is_monodisperse(&self) -> bool {
        self.d_min >= self.params.d_max
    }

    /// Cumulative volume distribution `h(d) = I_{d_r}(a, b)` in `[0, 1]`: the volume fraction of
    /// discs of diameter ≤ `d` (0 below `d_min`, 1 from `d_max`; a step at `d_max` when `s = 0`).
    pub fn cvd(&self, d: f64) -> f64 {
        let d_max = self.params.d_max;
        if d >= d_max {
            1.0
        } else if d <= self.d_min {
            0.0
        } else {
            beta_reg(
                self.params.a,
                self.params.b,
                ((d - self.d_min) / (d_max - self.d_min)).clamp(0.0, 1.0),
            )
        }
    }

    /// Diameter `d_x = h⁻¹(x/100)` below which lies `x` percent of the volume, found by bisection
    /// of the monotone `h` on real diameters in `[d_min, d_max]` until the bracket cannot shrink
    /// further in f64.
    fn diameter_at_percent(&self, x: f64) -> f64 {
        let q = x / 100.0;
        let (mut lo, mut hi) = (self.d_min, self.params.d_max);
        loop {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                return hi;
            }
            if self.cvd(mid) < q {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }

    /// Analytic coefficient of uniformity `C_u = d_60/d_10` of the CVD (1 when monodisperse;
    /// → 6 for `a = b = 1` as `s → 1`).
    pub fn c_u_analytic(&self) -> f64 {
        if self.is_monodisperse() {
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

    /// The `N_p` diameters in deposition order: drawn class by class (inverse transform of
    /// `F_i` with [`rng::uniform`]), then the whole list shuffled by Fisher–Yates
    /// ([`rng::shuffle`]). The generator is ChaCha8 ([`crate::rng`]), so the same parameters
    /// and generator state give the same list on every machine.
    pub fn sample(&self, rng: &mut PackRng) -> Vec<f64> {
        let mut d = self.draw_by_class(rng);
        rng::shuffle(rng, &mut d);
        d
    }

    /// The serializable summary printed by `polypack psd --json`.
    pub fn summary(&self) -> PsdSummary<'_> {
        PsdSummary {
            params: &self.params,
            n_particles: self.n_particles,
            d_min: self.d_min,
            d_max: self.params.d_max,
            c_u_analytic: self.c_u_analytic(),
            classes: &self.classes,
        }
    }
}

/// Empirical coefficient of uniformity `d_60/d_10` of a drawn sample, from volume-weighted
/// quantiles: diameters sorted, weights `∝ d²` (disc area), and `d_x` = the smallest diameter
/// whose cumulative area fraction reaches `x/100` (no interpolation). O(N log N).
/// `None` for an empty sample or one without a positive finite total area.
pub fn c_u_sample(diameters: &[f64]) -> Option<f64> {
    let mut d = diameters.to_vec();
    d.sort_by(f64::total_cmp);
    let area: f64 = d.iter().map(|x| x * x).sum();
    if !(area > 0.0 && area.is_finite()) {
        return None;
    }
    let (t10, t60) = (0.1 * area, 0.6 * area);
    let mut d10 = None;
    let mut cum = 0.0;
    for &x in &d {
        cum += x * x;
        if d10.is_none() && cum >= t10 {
            d10 = Some(x);
        }
        if cum >= t60 {
            return d10.map(|d10| x / d10);
        }
    }
    // The running sum ends exactly at `area` (same terms, same order), so the loop returned.
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The hand-worked example: a = b = 1, s = 1/3, N_c = 2, N_plc_min = 10.
    ///
    /// d_min = (1 − 1/3)/(1 + 1/3) = 0.5; edges 0.5, 0.75, 1; h is linear so f = 1/2, 1/2.
    /// Medians: 2·0.5·0.75/1.25 = 0.6 and 2·0.75·1/1.75 = 6/7.
    /// n_1/n_2 = (6/7)²/0.6² = (36/49)/(36/100) = 100/49 ≈ 2.0408, class 2 is the least, so
    /// N'_1 = floor(10·100/49) = 20, N'_2 = 10, N'_p = 30.
    /// With N_p_min = 100 > 30: N_1 = floor(100/30·20) = 66, N_2 = floor(100/30·10) = 33, N_p = 99.
    /// With N_p_min = 20 ≤ 30: N_i = N'_i, N_p = 30.
    fn hand_params(n_min: u64, n_max: u64) -> PsdParams {
        PsdParams {
            span: 1.0 / 3.0,
            a: 1.0,
            b: 1.0,
            d_max: 1.0,
            classes: 2,
            spacing: Spacing::Linear,
            per_class_min: 10,
            n_min,
            n_max,
        }
    }

    #[test]
    fn hand_worked_counts_rescaled() {
        let psd = Psd::new(hand_params(100, 1000)).unwrap();
        let c = psd.classes();
        assert!((psd.d_min() - 0.5).abs() < 1e-15);
        assert_eq!((c[0].lo, c[1].hi), (psd.d_min(), 1.0));
        assert!((c[0].hi - 0.75).abs() < 1e-15 && c[1].lo == c[0].hi);
        assert!((c[0].volume_fraction - 0.5).abs() < 1e-12);
        assert!((c[1].volume_fraction - 0.5).abs() < 1e-12);
        assert!((c[0].median - 0.6).abs() < 1e-15);
        assert!((c[1].median - 6.0 / 7.0).abs() < 1e-15);
        assert_eq!((c[0].count, c[1].count), (66, 33));
        assert_eq!(psd.n_particles(), 99);
    }

    #[test]
    fn hand_worked_counts_without_rescale_and_accessibility_boundary() {
        let psd = Psd::new(hand_params(20, 30)).unwrap();
        let counts: Vec<u64> = psd.classes().iter().map(|c| c.count).collect();
        assert_eq!(counts, vec![20, 10]);
        assert_eq!(psd.n_particles(), 30);
        assert_eq!(
            Psd::new(hand_params(20, 29)),
            Err(PsdError::NotAccessible {
                required: 30,
                limit: 29
            })
        );
        assert_eq!(Psd::required_particles(&hand_params(20, 29)), Ok(30));
        let msg = Psd::new(hand_params(20, 29)).unwrap_err().to_string();
        assert!(
            msg.contains("N_p = 30") && msg.contains("n-max = 29"),
            "{msg}"
        );
    }

    #[test]
    fn geometric_edges() {
        let p = PsdParams {
            spacing: Spacing::Geometric,
            ..hand_params(20, 100)
        };
        let psd = Psd::new(p).unwrap();
        let c = psd.classes();
        assert!((c[0].hi - 0.5 * 2f64.sqrt()).abs() < 1e-15);
        assert_eq!((c[0].lo, c[1].hi), (psd.d_min(), 1.0));
    }

    #[test]
    fn monodisperse() {
        let p = PsdParams {
            span: 0.0,
            n_min: 500,
            ..PsdParams::default()
        };
        let psd = Psd::new(p).unwrap();
        assert!(psd.is_monodisperse());
        assert_eq!(psd.n_particles(), 500);
        assert_eq!(psd.d_min(), 1.0);
        assert_eq!(psd.c_u_analytic(), 1.0);
        let d = psd.sample(&mut rng::from_seed(3));
        assert_eq!(d.len(), 500);
        assert!(d.iter().all(|&x| x == 1.0));
        assert_eq!(c_u_sample(&d), Some(1.0));
    }

    #[test]
    fn every_field_is_validated_by_its_flag_name() {
        let ok = PsdParams::default();
        let cases: Vec<(&str, PsdParams)> = vec![
            ("span", PsdParams { span: 1.0, ..ok }),
            ("span", PsdParams { span: -0.1, ..ok }),
            (
                "span",
                PsdParams {
                    span: f64::NAN,
                    ..ok
                },
            ),
            ("a", PsdParams { a: 0.0, ..ok }),
            (
                "a",
                PsdParams {
                    a: f64::INFINITY,
                    ..ok
                },
            ),
            (
                "a",
                PsdParams {
                    a: SHAPE_MAX * 2.0,
                    ..ok
                },
            ),
            ("b", PsdParams { b: -1.0, ..ok }),
            ("b", PsdParams { b: f64::NAN, ..ok }),
            ("d-max", PsdParams { d_max: 0.0, ..ok }),
            (
                "d-max",
                PsdParams {
                    d_max: f64::NEG_INFINITY,
                    ..ok
                },
            ),
            ("classes", PsdParams { classes: 0, ..ok }),
            (
                "classes",
                PsdParams {
                    classes: MAX_CLASSES + 1,
                    ..ok
                },
            ),
            (
                "per-class-min",
                PsdParams {
                    per_class_min: 0,
                    ..ok
                },
            ),
            ("n-min", PsdParams { n_min: 0, ..ok }),
            ("n-max", PsdParams { n_max: 0, ..ok }),
            (
                "n-max",
                PsdParams {
                    n_max: MAX_N_MAX + 1,
                    ..ok
                },
            ),
            (
                "n-min",
                PsdParams {
                    n_min: 11,
                    n_max: 10,
                    ..ok
                },
            ),
        ];
        for (name, p) in cases {
            match Psd::new(p) {
                Err(PsdError::Param(e)) => assert_eq!(e.name, name, "{p:?}"),
                other => panic!("{name}: {other:?}"),
            }
        }
        assert!(ok.validate().is_ok());
    }

    #[test]
    fn shape_max_is_within_statrs_accuracy() {
        // I_{1/2}(a, a) = 1/2 exactly; the symmetric case converges slowest.
        assert!((beta_reg(SHAPE_MAX, SHAPE_MAX, 0.5) - 0.5).abs() < 1e-12);
        // I_x(a, 1) = x^a.
        let x: f64 = 0.999;
        assert!((beta_reg(SHAPE_MAX, 1.0, x) / x.powf(SHAPE_MAX) - 1.0).abs() < 1e-10);
    }

    #[test]
    fn huge_requirements_saturate_instead_of_overflowing() {
        let p = PsdParams {
            span: 0.999,
            a: 1.0,
            b: 900.0,
            ..PsdParams::default()
        };
        assert_eq!(Psd::required_particles(&p), Ok(u64::MAX));
        let msg = Psd::new(p).unwrap_err().to_string();
        assert!(msg.contains("at least"), "{msg}");
    }

    #[test]
    fn c_u_tends_to_six_for_uniform_volume() {
        let mut last = 1.0;
        for s in [0.2, 0.5, 0.9, 0.99, 0.999] {
            let psd = Psd::new(PsdParams {
                span: s,
                n_max: MAX_N_MAX,
                ..PsdParams::default()
            })
            .unwrap();
            let cu = psd.c_u_analytic();
            // h linear: d_x = d_min + (x/100)(1 − d_min), so C_u = (d_min + 0.6 w)/(d_min + 0.1 w).
            let (dm, w) = (psd.d_min(), 1.0 - psd.d_min());
            assert!(
                (cu - (dm + 0.6 * w) / (dm + 0.1 * w)).abs() < 1e-12,
                "s = {s}"
            );
            assert!(cu > last);
            last = cu;
        }
        // s = 0.999: d_min = 1/1999, C_u = 5.975.
        assert!((last - 6.0).abs() < 0.03, "{last}");
    }

    /// With geometric classes the sample's volume fractions follow `f_i` (see the proptest), so
    /// its `C_u` approaches the analytic one. (With linear classes at large span the median rule
    /// over-weights the first class, and the empirical `C_u` is larger: 4.74 vs 4.21 at s = 0.9.)
    #[test]
    fn c_u_sample_close_to_analytic() {
        let psd = Psd::new(PsdParams {
            span: 0.9,
            spacing: Spacing::Geometric,
            ..PsdParams::default()
        })
        .unwrap();
        let d = psd.sample(&mut rng::from_seed(11));
        let (emp, ana) = (c_u_sample(&d).unwrap(), psd.c_u_analytic());
        assert!((emp / ana - 1.0).abs() < 0.1, "{emp} vs {ana}");
        assert_eq!(c_u_sample(&[]), None);
        // Hand case: areas 1, 4, 9 (total 14), cumulative 1, 5, 14: 10 % (1.4) is first reached
        // at d = 2, 60 % (8.4) at d = 3, so C_u = 1.5.
        assert_eq!(c_u_sample(&[3.0, 1.0, 2.0]), Some(1.5));
    }

    #[test]
    fn same_seed_same_sample() {
        let psd = Psd::new(PsdParams {
            span: 0.8,
            n_min: 2000,
            ..PsdParams::default()
        })
        .unwrap();
        let a = psd.sample(&mut rng::from_seed(42));
        let b = psd.sample(&mut rng::from_seed(42));
        let c = psd.sample(&mut rng::from_seed(43));
        assert_eq!(a.len() as u64, psd.n_particles());
        assert_eq!(a, b);
        assert_ne!(a, c);
        // The deposition order is a permutation of the per-class draws.
        let mut sorted = a.clone();
        sorted.sort_by(f64::total_cmp);
        let mut drawn = psd.draw_by_class(&mut rng::from_seed(42));
        drawn.sort_by(f64::total_cmp);
        assert_eq!(sorted, drawn);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Per class, the drawn area matches its expectation `N_i·lo·hi` (the mean of d² under
        /// `F_i`) within 6 standard deviations; with geometric spacing, where the median factor
        /// `(lo + hi)²/(4·lo·hi)` is the same for every class, that expectation is `f_i` up to
        /// the floors of `N'_i`.
        #[test]
        fn sample_volume_fractions_follow_classes(
            span in 0.05f64..0.97,
            a in 0.5f64..4.0,
            b in 0.5f64..4.0,
            classes in 2u32..12,
            geometric in any::<bool>(),
            seed in any::<u64>(),
        ) {
            let p = PsdParams {
                span, a, b, classes,
                spacing: if geometric { Spacing::Geometric } else { Spacing::Linear },
                per_class_min: 200,
                n_min: 20_000,
                n_max: 1_000_000_000,
                d_max: 1.0,
            };
            let psd = Psd::new(p).unwrap();
            let drawn = psd.draw_by_class(&mut rng::from_seed(seed));
            let cls = psd.classes();
            let expected: Vec<f64> = cls.iter().map(|c| c.count as f64 * c.lo * c.hi).collect();
            let total: f64 = expected.iter().sum();
            let mut start = 0;
            for (c, e) in cls.iter().zip(&expected) {
                let n = c.count as usize;
                let part = &drawn[start..start + n];
                start += n;
                prop_assert!(part.iter().all(|&d| d >= c.lo && d <= c.hi));
                let got: f64 = part.iter().map(|d| d * d).sum();
                let mean_d4 = c.lo * c.hi * (c.hi.powi(3) - c.lo.powi(3)) / (3.0 * (c.hi - c.lo));
                let sd = (c.count as f64 * (mean_d4 - (c.lo * c.hi).powi(2)).max(0.0)).sqrt();
                prop_assert!((got - e).abs() <= 6.0 * sd + 1e-9 * total, "{c:?}: {got} vs {e}");
                if geometric {
                    let frac = e / total;
                    prop_assert!(
                        (frac / c.volume_fraction - 1.0).abs() <= 2.0 / 200.0,
                        "{c:?}: {frac} vs {}", c.volume_fraction
                    );
                }
            }
        }
    }
}
