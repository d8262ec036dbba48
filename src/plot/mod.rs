//! The paper's figures from a sweep's results (`polypack plot DIR`), as SVG and PNG.
//!
//! Each figure is a function of a parsed [`Study`] that returns the files it wrote, or
//! nothing when the study holds no data for it. Series select rows by their parameters, not
//! by the config that produced them: a figure over s uses the potential-based (or random)
//! rows of the *reference sampling* — the most common combination of classes, spacing,
//! N_plc_min, N_p_min, N_p_max and width among the good rows — so that the N_c and width
//! series of Fig. 4 and 5 do not mix in. Each point is the mean over the seeds; the error bar
//! spans their minimum to maximum. The paper's values (SPEC §5) are drawn in black.

pub mod chart;
pub mod figures;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::deposit::Protocol;
use crate::output::OutputError;
use crate::psd::Spacing;
use crate::sweep::results::{self, Curves, Row, Scalars};
use crate::sweep::{Snapshot, SNAPSHOT_DIR};
use chart::Stat;

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Reading results or writing a picture failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A parameter of a figure is invalid (e.g. the accessible domain's grid).
    #[error(transparent)]
    Psd(#[from] crate::psd::PsdError),
    /// A figure's own parameter is out of range.
    #[error(transparent)]
    Param(#[from] crate::validate::ParamError),
}

impl PlotError {
    fn draw(path: &Path, message: String) -> PlotError {
        PlotError::Output(OutputError::Draw {
            path: path.to_path_buf(),
            message,
        })
    }
}

/// Everything a sweep directory holds, parsed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Study {
    /// The rows of `results.csv`.
    pub rows: Vec<Row>,
    /// The curves of `curves.jsonl` by row key.
    pub curves: HashMap<String, Curves>,
    /// The snapshot crops of `snapshots/`.
    pub snapshots: Vec<Snapshot>,
}

impl Study {
    /// Read a sweep's output directory.
    pub fn load(dir: &Path) -> Result<Study, OutputError> {
        let (rows, curves) = results::load(dir)?;
        let mut snapshots = Vec::new();
        let sdir = dir.join(SNAPSHOT_DIR);
        if let Ok(entries) = std::fs::read_dir(&sdir) {
            let mut paths: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "json"))
                .collect();
            paths.sort();
            for p in paths {
                let bytes = std::fs::read(&p).map_err(|source| OutputError::Read {
                    path: p.clone(),
                    source,
                })?;
                let s: Snapshot =
                    serde_json::from_slice(&bytes).map_err(|e| OutputError::Format {
                        path: p.clone(),
                        line: e.line(),
                        message: e.to_string(),
                    })?;
                snapshots.push(s);
            }
        }
        Ok(Study {
            rows,
            curves,
            snapshots,
        })
    }

    /// The good rows (with descriptors).
    pub fn good(&self) -> impl Iterator<Item = (&Row, &Scalars)> {
        self.rows
            .iter()
            .filter_map(|r| r.scalars.as_ref().map(|s| (r, s)))
    }
}

/// The sampling of a row apart from its span and shape: classes, spacing, N_plc_min, N_p_min,
/// N_p_max and the width's bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sampling {
    /// N_c.
    pub classes: u32,
    /// Class spacing.
    pub spacing: Spacing,
    /// N_plc_min.
    pub per_class_min: u64,
    /// N_p_min.
    pub n_min: u64,
    /// N_p_max.
    pub n_max: u64,
    /// Box width in d_max, as `f64::to_bits`.
    pub width_bits: u64,
}

impl Sampling {
    /// The sampling of `row`.
    pub fn of(row: &Row) -> Sampling {
        let p = &row.spec.psd;
        Sampling {
            classes: p.classes,
            spacing: p.spacing,
            per_class_min: p.per_class_min,
            n_min: p.n_min,
            n_max: p.n_max,
            width_bits: row.spec.width.to_bits(),
        }
    }

    /// Box width in d_max.
    pub fn width(&self) -> f64 {
        f64::from_bits(self.width_bits)
    }

    /// Short text for legends, e.g. "L = 100, N_p ≥ 30000".
    pub fn label(&self) -> String {
        format!(
            "L = {}, N_c = {}, N_p ≥ {}",
            self.width(),
            self.classes,
            self.n_min
        )
    }
}

/// The most common sampling among the good rows (ties: the first seen).
pub fn reference_sampling(study: &Study) -> Option<Sampling> {
    let mut counts: Vec<(Sampling, usize)> = Vec::new();
    for (r, _) in study.good() {
        let s = Sampling::of(r);
        match counts.iter_mut().find(|(c, _)| *c == s) {
            Some(c) => c.1 += 1,
            None => counts.push((s, 1)),
        }
    }
    let best = counts.iter().map(|c| c.1).max()?;
    counts.into_iter().find(|c| c.1 == best).map(|c| c.0)
}

/// Two parameters equal up to rounding of their decimal text.
pub fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// Mean, minimum and maximum of `y` over the rows grouped by equal `x`, in increasing x.
pub fn stats(points: impl Iterator<Item = (f64, f64)>) -> Vec<Stat> {
    let mut groups: Vec<(f64, Vec<f64>)> = Vec::new();
    for (x, y) in points {
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        match groups.iter_mut().find(|g| same(g.0, x)) {
            Some(g) => g.1.push(y),
            None => groups.push((x, vec![y])),
        }
    }
    groups.sort_by(|a, b| a.0.total_cmp(&b.0));
    groups
        .into_iter()
        .map(|(x, ys)| Stat {
            x,
            mean: ys.iter().sum::<f64>() / ys.len() as f64,
            lo: ys.iter().copied().fold(f64::INFINITY, f64::min),
            hi: ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        })
        .collect()
}

/// Filter for the rows of a series over s: protocol, shape, and the reference sampling.
pub fn span_rows<'a>(
    study: &'a Study,
    sampling: Sampling,
    protocol: Protocol,
    a: f64,
    b: f64,
) -> impl Iterator<Item = (&'a Row, &'a Scalars)> + 'a {
    study.good().filter(move |(r, _)| {
        r.spec.protocol == protocol
            && same(r.spec.psd.a, a)
            && same(r.spec.psd.b, b)
            && Sampling::of(r) == sampling
    })
}

/// A figure's outcome: its name and the files written (empty: no data for it).
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// Figure name, e.g. "fig09".
    pub figure: &'static str,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Draw every figure of the paper that the study has data for into `out` (created).
pub fn plot_all(study: &Study, out: &Path) -> Result<Vec<Written>, PlotError> {
    crate::output::atomic::ensure_dir(out)?;
    type Figure = fn(&Study, &Path) -> Result<Vec<PathBuf>, PlotError>;
    let all: [(&'static str, Figure); 17] = [
        ("fig04", figures::fig04),
        ("fig05", figures::fig05),
        ("fig06", figures::fig06),
        ("fig07", figures::fig07),
        ("fig09", figures::fig09),
        ("fig10", figures::fig10),
        ("fig11", figures::fig11),
        ("fig12", figures::fig12),
        ("fig13", figures::fig13),
        ("fig14", figures::fig14),
        ("fig15", figures::fig15),
        ("fig17", figures::fig17),
        ("fig18", figures::fig18),
        ("fig19", figures::fig19),
        ("fig20", figures::fig20),
        ("fig21", figures::fig21),
        ("fig22", figures::fig22),
    ];
    all.iter()
        .map(|(name, f)| {
            Ok(Written {
                figure: name,
                files: f(study, out)?,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deposit::PackSpec;
    use crate::psd::PsdParams;
    use crate::sweep::results::P_K_COLUMNS;

    fn row(protocol: Protocol, span: f64, width: f64, seed: u64, rho: f64) -> Row {
        let mut p_k = [0.0; P_K_COLUMNS];
        p_k[4] = 1.0;
        Row {
            spec: PackSpec {
                psd: PsdParams {
                    span,
                    ..PsdParams::default()
                },
                protocol,
                width,
                seed,
            },
            n_particles: 100,
            deposit_s: 1.0,
            describe_s: 0.1,
            scalars: Some(Scalars {
                solid_fraction: rho,
                coordination: 4.0,
                anisotropy: 0.1,
                anisotropy_half: 0.8,
                psi4: 0.5,
                psi6: 0.1,
                contact_distance_ratio: 1.0,
                n_contacts: 200,
                window: [2.0, 20.0],
                c_u_analytic: 1.5,
                c_u_sample: Some(1.4),
                p_k,
            }),
            error: None,
        }
    }

    #[test]
    fn stats_are_mean_min_max_per_x() {
        let s = stats([(0.5, 1.0), (0.1, 2.0), (0.5, 3.0), (0.1, f64::NAN)].into_iter());
        assert_eq!(
            s,
            vec![
                Stat {
                    x: 0.1,
                    mean: 2.0,
                    lo: 2.0,
                    hi: 2.0
                },
                Stat {
                    x: 0.5,
                    mean: 2.0,
                    lo: 1.0,
                    hi: 3.0
                },
            ]
        );
    }

    #[test]
    fn figures_from_fixed_rows() {
        let mut rows = Vec::new();
        for (k, span) in [0.02, 0.5, 0.97].into_iter().enumerate() {
            for seed in [1, 2] {
                let rho = 0.82 + 0.03 * k as f64 + 0.001 * seed as f64;
                rows.push(row(Protocol::Potential, span, 100.0, seed, rho));
                rows.push(row(Protocol::Random, span, 100.0, seed, rho - 0.02));
            }
        }
        for w in [10.0, 30.0] {
            rows.push(row(Protocol::Potential, 0.97, w, 1, 0.88 + w / 1000.0));
        }
        let study = Study {
            rows,
            ..Study::default()
        };
        let reference = reference_sampling(&study).unwrap();
        assert_eq!(reference.width(), 100.0);
        assert_eq!(
            span_rows(&study, reference, Protocol::Random, 1.0, 1.0).count(),
            6
        );
        let dir = tempfile::tempdir().unwrap();
        for (name, f) in [
            (
                "fig09",
                figures::fig09 as fn(&Study, &Path) -> Result<Vec<PathBuf>, PlotError>,
            ),
            ("fig05", figures::fig05),
            ("fig18", figures::fig18),
        ] {
            let files = f(&study, dir.path()).unwrap();
            assert_eq!(files.len(), 2, "{name}");
            let svg = std::fs::read_to_string(&files[0]).unwrap();
            assert!(svg.contains("<svg") && svg.contains("paper"), "{name}");
            assert_eq!(&std::fs::read(&files[1]).unwrap()[..4], b"\x89PNG");
        }
        // No curves and no snapshots in this study: those figures write nothing.
        assert!(figures::fig13(&study, dir.path()).unwrap().is_empty());
        assert!(figures::fig11(&study, dir.path()).unwrap().is_empty());
        let c_u = figures::c_u_curve(1.0, 1.0, 100);
        assert!(
            (c_u.last().unwrap().mean - 6.0).abs() < 0.3,
            "{:?}",
            c_u.last()
        );
        assert_eq!(c_u[0].mean, 1.0);
    }
}
