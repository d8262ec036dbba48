//! The sweep's TOML configuration: the seeds, optional `[defaults]`, and a list of
//! `[[points]]`, each a grid over span × a × b × classes × width for one protocol. Keys are
//! spelt like the `pack` flags (`per-class-min`, `n-min`, …). Unknown keys are refused, and
//! every value is range-checked by [`SweepConfig::plan`] before any deposition starts, with
//! errors naming the key as `points[3].span` (0-based index of the `[[points]]` table).
//!
//! ```toml
//! seeds = [1, 2]                       # at least 2 distinct seeds, every point gets each
//! [defaults]                           # any point key; overridden by the point's own
//! n-min = 3000
//! [[points]]
//! protocol = "potential"               # "potential" (default) or "random"
//! span = { from = 0.02, to = 0.97, steps = 50 }   # a number, a list, or a range
//! a = [1, 3]                           # a number or a list (same for b, classes, width)
//! snapshot = true                      # keep a picture crop of the first seed (Fig. 11/17)
//! skip-inaccessible = true             # drop grid points needing N_p > n-max (else refuse)
//! ```

use std::collections::hash_map::{Entry, HashMap};

use serde::Deserialize;

use super::results::run_key;
use crate::deposit::{check_width, PackSpec, Protocol};
use crate::psd::{Psd, PsdError, PsdParams, Spacing};
use crate::validate::ParamError;

/// Most depositions one sweep may plan (a guard against a mistyped range).
pub const MAX_RUNS: usize = 100_000;

/// Most steps of one span range.
pub const MAX_STEPS: u32 = 10_000;

/// A list of real values: one number, a list, or an inclusive range of `steps` values.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Reals {
    /// A single value.
    One(f64),
    /// Explicit values.
    List(Vec<f64>),
    /// `steps` equally spaced values from `from` to `to`, both included.
    Range(RealRange),
}

/// An inclusive range of equally spaced values.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealRange {
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values (≥ 2).
    pub steps: u32,
}

/// A list of counts: one integer or a list.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Counts {
    /// A single value.
    One(u32),
    /// Explicit values.
    List(Vec<u32>),
}

/// The keys a point (or `[defaults]`) may set; each absent key falls back to `[defaults]`,
/// then to the SPEC default.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct PointConfig {
    /// Deposition protocol (default potential).
    pub protocol: Option<Protocol>,
    /// Size spans s in [0, 1) (required, in the point or the defaults).
    pub span: Option<Reals>,
    /// Shape parameters a > 0 (default 1).
    pub a: Option<Reals>,
    /// Shape parameters b > 0 (default 1).
    pub b: Option<Reals>,
    /// Numbers of classes N_c (default 10).
    pub classes: Option<Counts>,
    /// Class spacing (default linear).
    pub spacing: Option<Spacing>,
    /// N_plc_min (default 10).
    pub per_class_min: Option<u64>,
    /// N_p_min (default 30 000).
    pub n_min: Option<u64>,
    /// N_p_max (default 100 000).
    pub n_max: Option<u64>,
    /// Box widths in units of d_max (default 100).
    pub width: Option<Reals>,
    /// Keep a snapshot crop of the first seed of every grid point (default false).
    pub snapshot: Option<bool>,
    /// Drop grid points that are not statistically accessible instead of refusing the config
    /// (default false).
    pub skip_inaccessible: Option<bool>,
}

/// A whole sweep configuration file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    /// Seeds every grid point is deposited with (≥ 2, distinct).
    pub seeds: Vec<u64>,
    /// Values for keys a point leaves out.
    #[serde(default)]
    pub defaults: PointConfig,
    /// The grid points.
    pub points: Vec<PointConfig>,
}

/// Why a configuration cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// Not valid TOML, an unknown key or a value of the wrong type.
    #[error("{0}")]
    Syntax(String),
    /// A value out of range (the key is named as `points[i].key`).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A grid point whose distribution is not accessible (and `skip-inaccessible` is off).
    #[error("{key}: {source} (set skip-inaccessible = true to drop such points)")]
    NotAccessible {
        /// The point, as `points[i]` with its span, a and b.
        key: String,
        /// The PSD's refusal, with the N_p required and the limit.
        source: PsdError,
    },
}

/// One deposition to run: its spec and whether to keep a snapshot crop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run {
    /// Everything that fixes the packing.
    pub spec: PackSpec,
    /// Keep a snapshot crop (Fig. 11/17).
    pub snapshot: bool,
    /// Number of discs `N_p` the distribution gives.
    pub n_particles: u64,
}

/// A grid point left out because its distribution is not accessible.
#[derive(Clone, Debug, PartialEq)]
pub struct Skipped {
    /// The point, as `points[i]`.
    pub point: String,
    /// Its parameters (seed 0).
    pub spec: PackSpec,
    /// The PSD's refusal.
    pub reason: String,
}

/// The validated plan of a sweep: every deposition, in config order, without duplicates.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Depositions to run (grid point × seed).
    pub runs: Vec<Run>,
    /// Grid points dropped as not accessible.
    pub skipped: Vec<Skipped>,
}

impl Reals {
    /// The values, each checked finite; `name` names them in errors.
    fn values(&self, name: &str) -> Result<Vec<f64>, ParamError> {
        let v = match self {
            Reals::One(x) => vec![*x],
            Reals::List(v) => v.clone(),
            Reals::Range(r) => {
                if !(2..=MAX_STEPS).contains(&r.steps) {
                    return Err(ParamError::new(
                        format!("{name}.steps"),
                        r.steps,
                        format!("an integer in [2, {MAX_STEPS}]"),
                    ));
                }
                for (k, x) in [("from", r.from), ("to", r.to)] {
                    if !x.is_finite() {
                        return Err(ParamError::new(format!("{name}.{k}"), x, "a finite number"));
                    }
                }
                if r.from >= r.to {
                    return Err(ParamError::new(
                        format!("{name}.to"),
                        r.to,
                        format!("a number above from = {}", r.from),
                    ));
                }
                let last = f64::from(r.steps - 1);
                (0..r.steps)
                    .map(|i| {
                        if i == r.steps - 1 {
                            r.to
                        } else {
                            // Rounded to 12 significant digits so that 0.02 + k·0.019 prints
                            // (and keys) as the decimal a reader expects.
                            let x = r.from + (r.to - r.from) * (f64::from(i) / last);
                            format!("{x:.12e}").parse().unwrap_or(x)
                        }
                    })
                    .collect()
            }
        };
        if v.is_empty() {
            return Err(ParamError::new(name, "[]", "a non-empty list"));
        }
        Ok(v)
    }
}

impl Counts {
    /// The values; `name` names them in errors.
    fn values(&self, name: &str) -> Result<Vec<u32>, ParamError> {
        let v = match self {
            Counts::One(x) => vec![*x],
            Counts::List(v) => v.clone(),
        };
        if v.is_empty() {
            return Err(ParamError::new(name, "[]", "a non-empty list"));
        }
        Ok(v)
    }
}

impl PointConfig {
    /// This point with every absent key taken from `defaults`.
    fn merged(&self, defaults: &PointConfig) -> PointConfig {
        let d = defaults.clone();
        PointConfig {
            protocol: self.protocol.or(d.protocol),
            span: self.span.clone().or(d.span),
            a: self.a.clone().or(d.a),
            b: self.b.clone().or(d.b),
            classes: self.classes.clone().or(d.classes),
            spacing: self.spacing.or(d.spacing),
            per_class_min: self.per_class_min.or(d.per_class_min),
            n_min: self.n_min.or(d.n_min),
            n_max: self.n_max.or(d.n_max),
            width: self.width.clone().or(d.width),
            snapshot: self.snapshot.or(d.snapshot),
            skip_inaccessible: self.skip_inaccessible.or(d.skip_inaccessible),
        }
    }
}

/// Rename a [`ParamError`] from the PSD's or the engine's key to the config's `points[i].key`.
fn in_point(point: &str, e: ParamError) -> ParamError {
    ParamError {
        name: format!("{point}.{}", e.name),
        ..e
    }
}

impl SweepConfig {
    /// Parse TOML text (unknown keys and wrong types are refused with TOML's line and key).
    pub fn parse(text: &str) -> Result<SweepConfig, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Syntax(e.to_string()))
    }

    /// Check every value and expand the grid into depositions (grid points in config order,
    /// span outermost, then a, b, classes, width; each grid point once per seed). Identical
    /// depositions listed twice are run once. Nothing is deposited here; this is cheap.
    pub fn plan(&self) -> Result<Plan, ConfigError> {
        if self.seeds.len() < 2 {
            return Err(ParamError::new(
                "seeds",
                format!("{:?}", self.seeds),
                "a list of at least 2 distinct seeds",
            )
            .into());
        }
        for (k, s) in self.seeds.iter().enumerate() {
            if self.seeds[..k].contains(s) {
                return Err(
                    ParamError::new(format!("seeds[{k}]"), s, "a seed not already listed").into(),
                );
            }
        }
        if self.points.is_empty() {
            return Err(ParamError::new("points", "[]", "at least one [[points]] table").into());
        }
        let mut runs: Vec<Run> = Vec::new();
        let mut index: HashMap<String, usize> = HashMap::new();
        let mut skipped = Vec::new();
        for (i, raw) in self.points.iter().enumerate() {
            let point = format!("points[{i}]");
            let p = raw.merged(&self.defaults);
            let named = |k: &str| format!("{point}.{k}");
            let spans = p
                .span
                .as_ref()
                .ok_or_else(|| ParamError::new(named("span"), "(missing)", "a span in [0, 1)"))?
                .values(&named("span"))?;
            let one = Reals::One(1.0);
            let a_values = p.a.as_ref().unwrap_or(&one).values(&named("a"))?;
            let b_values = p.b.as_ref().unwrap_or(&one).values(&named("b"))?;
            let classes = p
                .classes
                .as_ref()
                .unwrap_or(&Counts::One(10))
                .values(&named("classes"))?;
            let widths = p
                .width
                .as_ref()
                .unwrap_or(&Reals::One(100.0))
                .values(&named("width"))?;
            for &w in &widths {
                check_width(w).map_err(|e| in_point(&point, e))?;
            }
            let base = PsdParams {
                spacing: p.spacing.unwrap_or(Spacing::Linear),
                per_class_min: p.per_class_min.unwrap_or(10),
                n_min: p.n_min.unwrap_or(30_000),
                n_max: p.n_max.unwrap_or(100_000),
                ..PsdParams::default()
            };
            for &span in &spans {
                for &a in &a_values {
                    for &b in &b_values {
                        for &nc in &classes {
                            let psd = PsdParams {
                                span,
                                a,
                                b,
                                classes: nc,
                                ..base
                            };
                            let n_particles = match Psd::new(psd) {
                                Ok(d) => d.n_particles(),
                                Err(PsdError::Param(e)) => return Err(in_point(&point, e).into()),
                                Err(e) => {
                                    let spec = PackSpec {
                                        psd,
                                        protocol: p.protocol.unwrap_or(Protocol::Potential),
                                        width: widths[0],
                                        seed: 0,
                                    };
                                    if p.skip_inaccessible.unwrap_or(false) {
                                        skipped.push(Skipped {
                                            point: point.clone(),
                                            spec,
                                            reason: e.to_string(),
                                        });
                                        continue;
                                    }
                                    return Err(ConfigError::NotAccessible {
                                        key: format!("{point} (span = {span}, a = {a}, b = {b}, classes = {nc})"),
                                        source: e,
                                    });
                                }
                            };
                            for &width in &widths {
                                for &seed in &self.seeds {
                                    let run = Run {
                                        spec: PackSpec {
                                            psd,
                                            protocol: p.protocol.unwrap_or(Protocol::Potential),
                                            width,
                                            seed,
                                        },
                                        snapshot: p.snapshot.unwrap_or(false)
                                            && seed == self.seeds[0],
                                        n_particles,
                                    };
                                    match index.entry(run_key(&run.spec)) {
                                        Entry::Occupied(o) => {
                                            runs[*o.get()].snapshot |= run.snapshot
                                        }
                                        Entry::Vacant(v) => {
                                            v.insert(runs.len());
                                            runs.push(run);
                                        }
                                    }
                                    if runs.len() > MAX_RUNS {
                                        return Err(ParamError::new(
                                            "points",
                                            format!("more than {MAX_RUNS} depositions"),
                                            format!("at most {MAX_RUNS} depositions per sweep"),
                                        )
                                        .into());
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(Plan { runs, skipped })
    }
}
