//! One function per figure of the paper. Each takes the parsed [`Study`] and the output
//! folder and returns the files written (`figNN.svg`, `figNN.png`; Fig. 6 writes one pair per
//! span), or no file when the study has no data for the figure.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{self, write_both, write_chart, Chart, Marks, Reference, Series, Stat};
use super::{reference_sampling, same, span_rows, stats, PlotError, Sampling, Study};
use crate::deposit::Protocol;
use crate::output::domain_plot;
use crate::psd::domain::{accessible_domain, grid_axis};
use crate::psd::{Psd, PsdParams, MAX_N_MAX};
use crate::sweep::results::{Row, Scalars};
use crate::sweep::Snapshot;

/// The shape parameters (a, b) of the paper's Figs. 7, 10, 14, 19, 21, 22.
pub const SHAPES: [(f64, f64); 5] = [(1.0, 1.0), (1.0, 3.0), (2.0, 4.0), (3.0, 1.0), (4.0, 2.0)];

fn out_stem(out: &Path, name: &str) -> PathBuf {
    out.join(name)
}

/// Write `chart` unless it is empty.
fn emit(chart: &Chart, out: &Path, name: &str) -> Result<Vec<PathBuf>, PlotError> {
    if chart.has_data() {
        write_chart(chart, &out_stem(out, name))
    } else {
        Ok(Vec::new())
    }
}

fn point(x: f64, y: f64) -> Reference {
    Reference::Point(x, y)
}

fn marks(label: &str, marks: Vec<Reference>) -> Marks {
    Marks {
        label: label.to_string(),
        marks,
    }
}

/// One series per shape of [`SHAPES`] over s (reference sampling, potential-based).
fn shape_series(study: &Study, metric: fn(&Scalars) -> f64) -> Vec<Series> {
    let Some(sampling) = reference_sampling(study) else {
        return Vec::new();
    };
    SHAPES
        .iter()
        .map(|&(a, b)| Series {
            label: format!("a = {a}, b = {b}"),
            points: stats(
                span_rows(study, sampling, Protocol::Potential, a, b)
                    .map(|(r, s)| (r.spec.psd.span, metric(s))),
            ),
            markers: true,
        })
        .filter(|s| !s.points.is_empty())
        .collect()
}

/// A chart over s with the axis labels of the paper.
fn over_span(title: &str, y_desc: &str, series: Vec<Series>, references: Vec<Marks>) -> Chart {
    Chart {
        title: title.to_string(),
        x_desc: "s".to_string(),
        y_desc: y_desc.to_string(),
        x_log10: false,
        series,
        references,
    }
}

/// Fig. 4: ρ vs N_c for a = b = 4, s = 0.97 (potential-based), one series per sampling.
pub fn fig04(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let rows: Vec<(&Row, &Scalars)> = study
        .good()
        .filter(|(r, _)| {
            r.spec.protocol == Protocol::Potential
                && same(r.spec.psd.a, 4.0)
                && same(r.spec.psd.b, 4.0)
                && same(r.spec.psd.span, 0.97)
        })
        .collect();
    let mut groups: Vec<(f64, u64, u64)> = Vec::new();
    for (r, _) in &rows {
        let g = (r.spec.width, r.spec.psd.n_min, r.spec.psd.per_class_min);
        if !groups
            .iter()
            .any(|h| same(h.0, g.0) && h.1 == g.1 && h.2 == g.2)
        {
            groups.push(g);
        }
    }
    let series: Vec<Series> = groups
        .iter()
        .map(|&(w, n_min, plc)| Series {
            label: format!("L = {w}, N_p ≥ {n_min}, N_plc ≥ {plc}"),
            points: stats(
                rows.iter()
                    .filter(|(r, _)| {
                        same(r.spec.width, w)
                            && r.spec.psd.n_min == n_min
                            && r.spec.psd.per_class_min == plc
                    })
                    .map(|(r, s)| (f64::from(r.spec.psd.classes), s.solid_fraction)),
            ),
            markers: true,
        })
        .filter(|s| s.points.len() > 1)
        .collect();
    let (lo, hi) = chart::padded(series.iter().flat_map(|s| s.points.iter().map(|p| p.mean)));
    let chart = Chart {
        title: "Fig. 4: solid fraction vs number of classes (a = b = 4, s = 0.97)".into(),
        x_desc: "N_c".into(),
        y_desc: "ρ".into(),
        x_log10: false,
        series,
        references: vec![marks(
            "paper: saturates at N_c ≈ 10",
            vec![Reference::Segment(10.0, lo, 10.0, hi)],
        )],
    };
    emit(&chart, out, "fig04")
}

/// Fig. 5: ρ vs L/d_max at s = 0.97, one series per protocol and shape (log axis), with the
/// paper's slopes (potential: +0.02 per decade; random: flat) drawn from each series' first
/// point.
pub fn fig05(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let rows: Vec<(&Row, &Scalars)> = study
        .good()
        .filter(|(r, _)| same(r.spec.psd.span, 0.97))
        .collect();
    let mut groups: Vec<(Protocol, f64, f64, u64)> = Vec::new();
    for (r, _) in &rows {
        let p = &r.spec.psd;
        let g = (r.spec.protocol, p.a, p.b, p.n_min);
        if !groups
            .iter()
            .any(|h| h.0 == g.0 && same(h.1, g.1) && same(h.2, g.2) && h.3 == g.3)
        {
            groups.push(g);
        }
    }
    let mut series = Vec::new();
    let mut slopes = Vec::new();
    let mut flats = Vec::new();
    for (protocol, a, b, n_min) in groups {
        let points = stats(
            rows.iter()
                .filter(|(r, _)| {
                    r.spec.protocol == protocol
                        && same(r.spec.psd.a, a)
                        && same(r.spec.psd.b, b)
                        && r.spec.psd.n_min == n_min
                })
                .map(|(r, s)| (r.spec.width.log10(), s.solid_fraction)),
        );
        if points.len() < 2 {
            continue;
        }
        let (first, last) = (points[0], points[points.len() - 1]);
        let rate = if protocol == Protocol::Potential {
            0.02
        } else {
            0.0
        };
        let seg = Reference::Segment(
            first.x,
            first.mean,
            last.x,
            first.mean + rate * (last.x - first.x),
        );
        if protocol == Protocol::Potential {
            slopes.push(seg);
        } else {
            flats.push(seg);
        }
        series.push(Series {
            label: format!("{protocol}, a = {a}, b = {b}, N_p ≥ {n_min}"),
            points,
            markers: true,
        });
    }
    let chart = Chart {
        title: "Fig. 5: solid fraction vs box width (s = 0.97)".into(),
        x_desc: "L/d_max".into(),
        y_desc: "ρ".into(),
        x_log10: true,
        series,
        references: vec![
            marks("paper: potential +0.02 per decade", slopes),
            marks("paper: random flat", flats),
        ],
    };
    emit(&chart, out, "fig05")
}

/// Fig. 6: accessible domains of (a, b) at s = 0.1 and s = 0.97 for N_p_max = 10^5, 10^6,
/// 10^7, with the sampling (N_c, N_plc_min, N_p_min) of the reference rows (the SPEC
/// defaults when there are none). Computed from the PSD alone.
pub fn fig06(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let s = reference_sampling(study);
    let limits = [100_000, 1_000_000, 10_000_000];
    let mut files = Vec::new();
    let a = grid_axis("a-range", 0.2, 10.0, 50)?;
    let b = grid_axis("b-range", 0.2, 10.0, 50)?;
    for span in [0.1, 0.97] {
        let base = PsdParams {
            span,
            classes: s.map_or(10, |s| s.classes),
            spacing: s.map_or(crate::psd::Spacing::Linear, |s| s.spacing),
            per_class_min: s.map_or(10, |s| s.per_class_min),
            n_min: s.map_or(30_000, |s| s.n_min),
            n_max: limits[limits.len() - 1],
            ..PsdParams::default()
        };
        let rows = accessible_domain(&base, &a, &b, &limits)?;
        let stem = out_stem(out, &format!("fig06_s{:03.0}", span * 100.0));
        let (svg, png) = (stem.with_extension("svg"), stem.with_extension("png"));
        domain_plot::write(&rows, &a, &b, &limits, span, &svg, &png)?;
        files.extend([svg, png]);
    }
    Ok(files)
}

/// Analytic C_u(s) of shape (a, b) on `steps` spans in [0, 0.99] (sampling-independent; the
/// PSD is built with the loosest sampling so that every span is representable).
pub fn c_u_curve(a: f64, b: f64, steps: u32) -> Vec<Stat> {
    (0..steps)
        .filter_map(|i| {
            let span = 0.99 * f64::from(i) / f64::from(steps - 1);
            let psd = Psd::new(PsdParams {
                span,
                a,
                b,
                per_class_min: 1,
                n_min: 1,
                n_max: MAX_N_MAX,
                ..PsdParams::default()
            })
            .ok()?;
            let c = psd.c_u_analytic();
            Some(Stat {
                x: span,
                mean: c,
                lo: c,
                hi: c,
            })
        })
        .collect()
}

/// Fig. 7: C_u vs s for the five shapes, analytic curves, with the empirical C_u of the
/// drawn samples (reference sampling) as markers.
pub fn fig07(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let mut series: Vec<Series> = SHAPES
        .iter()
        .map(|&(a, b)| Series {
            label: format!("a = {a}, b = {b} (analytic)"),
            points: c_u_curve(a, b, 100),
            markers: false,
        })
        .collect();
    series.extend(
        shape_series(study, |s| s.c_u_sample.unwrap_or(1.0))
            .into_iter()
            .map(|s| Series {
                label: format!("{} (sample)", s.label),
                ..s
            }),
    );
    let chart = over_span(
        "Fig. 7: coefficient of uniformity vs size span",
        "C_u",
        series,
        vec![
            marks("paper: C_u → 6 for a = b = 1", vec![point(0.99, 6.0)]),
            marks(
                "paper: ≈ linear to ≈ 2 for (3,1), (4,2)",
                vec![Reference::Segment(0.0, 1.0, 0.99, 2.0)],
            ),
        ],
    );
    emit(&chart, out, "fig07")
}

/// Fig. 9: ρ vs s for both protocols, a = b = 1 (reference sampling; other samplings of
/// a = b = 1 with at least two spans as extra series).
pub fn fig09(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let Some(reference) = reference_sampling(study) else {
        return Ok(Vec::new());
    };
    let mut samplings = vec![reference];
    for (r, _) in study.good() {
        let s = Sampling::of(r);
        if !samplings.contains(&s) && same(r.spec.psd.a, 1.0) && same(r.spec.psd.b, 1.0) {
            samplings.push(s);
        }
    }
    let mut series = Vec::new();
    for (k, sampling) in samplings.iter().enumerate() {
        for protocol in [Protocol::Potential, Protocol::Random] {
            let points = stats(
                span_rows(study, *sampling, protocol, 1.0, 1.0)
                    .map(|(r, s)| (r.spec.psd.span, s.solid_fraction)),
            );
            let enough = if k == 0 { 1 } else { 2 };
            if points.len() >= enough {
                series.push(Series {
                    label: if k == 0 {
                        protocol.to_string()
                    } else {
                        format!("{protocol}, {}", sampling.label())
                    },
                    points,
                    markers: true,
                });
            }
        }
    }
    let chart = over_span(
        "Fig. 9: solid fraction vs size span (a = b = 1)",
        "ρ",
        series,
        vec![
            marks(
                "paper potential: min ≈ 0.82, 0.91 at s = 0.97",
                vec![Reference::Segment(0.1, 0.82, 0.4, 0.82), point(0.97, 0.91)],
            ),
            marks(
                "paper random: min ≈ 0.81, 0.84 at s = 0.97",
                vec![Reference::Segment(0.1, 0.81, 0.4, 0.81), point(0.97, 0.84)],
            ),
        ],
    );
    emit(&chart, out, "fig09")
}

/// Fig. 10: ρ vs s, potential-based, five shapes.
pub fn fig10(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let chart = over_span(
        "Fig. 10: solid fraction vs size span (potential-based)",
        "ρ",
        shape_series(study, |s| s.solid_fraction),
        Vec::new(),
    );
    emit(&chart, out, "fig10")
}

/// Fig. 12: ρ vs a for b = 1, s = 0.97 (potential-based), one series per sampling.
pub fn fig12(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let rows: Vec<(&Row, &Scalars)> = study
        .good()
        .filter(|(r, _)| {
            r.spec.protocol == Protocol::Potential
                && same(r.spec.psd.b, 1.0)
                && same(r.spec.psd.span, 0.97)
        })
        .collect();
    let mut samplings: Vec<Sampling> = Vec::new();
    for (r, _) in &rows {
        let s = Sampling::of(r);
        if !samplings.contains(&s) {
            samplings.push(s);
        }
    }
    let series: Vec<Series> = samplings
        .iter()
        .map(|&sampling| Series {
            label: sampling.label(),
            points: stats(
                rows.iter()
                    .filter(|(r, _)| Sampling::of(r) == sampling)
                    .map(|(r, s)| (r.spec.psd.a, s.solid_fraction)),
            ),
            markers: true,
        })
        .filter(|s| s.points.len() > 1)
        .collect();
    let (lo, hi) = chart::padded(series.iter().flat_map(|s| s.points.iter().map(|p| p.mean)));
    let chart = Chart {
        title: "Fig. 12: solid fraction vs a (b = 1, s = 0.97)".into(),
        x_desc: "a".into(),
        y_desc: "ρ".into(),
        x_log10: false,
        series,
        references: vec![marks(
            "paper: maximum at a = 1",
            vec![Reference::Segment(1.0, lo, 1.0, hi)],
        )],
    };
    emit(&chart, out, "fig12")
}

/// The spans (of a = b = 1, potential-based, reference sampling) nearest to each target that
/// have curves, without repeats.
fn curve_spans(study: &Study, targets: &[f64]) -> Vec<f64> {
    let Some(sampling) = reference_sampling(study) else {
        return Vec::new();
    };
    let available: Vec<f64> = span_rows(study, sampling, Protocol::Potential, 1.0, 1.0)
        .filter(|(r, _)| study.curves.contains_key(&r.key()))
        .map(|(r, _)| r.spec.psd.span)
        .collect();
    let mut out: Vec<f64> = Vec::new();
    for &t in targets {
        if let Some(&s) = available
            .iter()
            .min_by(|a, b| (*a - t).abs().total_cmp(&(*b - t).abs()))
        {
            if !out.iter().any(|&o| same(o, s)) {
                out.push(s);
            }
        }
    }
    out
}

/// The seed-averaged curve `pick` of a = b = 1, potential-based rows at `span` (reference
/// sampling), as (x, y) pairs.
fn mean_curve(
    study: &Study,
    span: f64,
    pick: fn(&crate::sweep::results::Curves) -> (Vec<f64>, Vec<f64>),
) -> Vec<Stat> {
    let Some(sampling) = reference_sampling(study) else {
        return Vec::new();
    };
    let mut all = Vec::new();
    for (r, _) in span_rows(study, sampling, Protocol::Potential, 1.0, 1.0) {
        if same(r.spec.psd.span, span) {
            if let Some(c) = study.curves.get(&r.key()) {
                let (x, y) = pick(c);
                all.extend(x.into_iter().zip(y));
            }
        }
    }
    stats(all.into_iter())
}

/// Fig. 13: g(r) for several spans (a = b = 1, potential-based), r in units of ⟨d⟩.
pub fn fig13(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let series: Vec<Series> = curve_spans(study, &[0.02, 0.2, 0.4, 0.6, 0.97])
        .into_iter()
        .map(|s| Series {
            label: format!("s = {s}"),
            points: mean_curve(study, s, |c| (c.g_r.r.clone(), c.g_r.g.clone())),
            markers: false,
        })
        .collect();
    let chart = Chart {
        title: "Fig. 13: radial distribution function (a = b = 1)".into(),
        x_desc: "r/⟨d⟩".into(),
        y_desc: "g".into(),
        x_log10: false,
        series,
        references: vec![marks(
            "paper: peaks at multiples of ⟨d⟩ for s < 0.4",
            vec![point(1.0, 1.0), point(2.0, 1.0), point(3.0, 1.0)],
        )],
    };
    emit(&chart, out, "fig13")
}

/// Fig. 14: ℓ/⟨d⟩ vs s for the five shapes.
pub fn fig14(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let chart = over_span(
        "Fig. 14: mean contact distance over mean diameter",
        "ℓ/⟨d⟩",
        shape_series(study, |s| s.contact_distance_ratio),
        vec![marks(
            "paper: ℓ ≈ ⟨d⟩ for s < 0.2",
            vec![Reference::Segment(0.0, 1.0, 0.2, 1.0)],
        )],
    );
    emit(&chart, out, "fig14")
}

/// Fig. 15: ρ(r) for three spans (a = b = 1, potential-based), with each packing's ρ dashed.
pub fn fig15(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let spans = curve_spans(study, &[0.02, 0.42, 0.97]);
    let series: Vec<Series> = spans
        .iter()
        .map(|&s| Series {
            label: format!("s = {s}"),
            points: mean_curve(study, s, |c| (c.rho_r.r.clone(), c.rho_r.rho.clone())),
            markers: false,
        })
        .collect();
    let reach = series
        .iter()
        .flat_map(|s| s.points.last().map(|p| p.x))
        .fold(0.0, f64::max);
    let levels: Vec<Reference> = match reference_sampling(study) {
        Some(sampling) => spans
            .iter()
            .filter_map(|&span| {
                let rho = stats(
                    span_rows(study, sampling, Protocol::Potential, 1.0, 1.0)
                        .filter(|(r, _)| same(r.spec.psd.span, span))
                        .map(|(_, s)| (0.0, s.solid_fraction)),
                );
                rho.first()
                    .map(|p| Reference::Segment(0.0, p.mean, reach, p.mean))
            })
            .collect(),
        None => Vec::new(),
    };
    let chart = Chart {
        title: "Fig. 15: solid fraction around a disc (a = b = 1)".into(),
        x_desc: "r/⟨d⟩".into(),
        y_desc: "ρ(r)".into(),
        x_log10: false,
        series,
        references: vec![marks("ρ of the packing (paper: the limit of ρ(r))", levels)],
    };
    emit(&chart, out, "fig15")
}

/// Fig. 18: P_k vs s for k = 2…6 (a = b = 1, potential-based).
pub fn fig18(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let Some(sampling) = reference_sampling(study) else {
        return Ok(Vec::new());
    };
    let series: Vec<Series> = (2..=6)
        .map(|k| Series {
            label: format!("P{k}"),
            points: stats(
                span_rows(study, sampling, Protocol::Potential, 1.0, 1.0)
                    .map(|(r, s)| (r.spec.psd.span, s.p_k[k])),
            ),
            markers: true,
        })
        .filter(|s| !s.points.is_empty())
        .collect();
    let chart = over_span(
        "Fig. 18: connectivity P_k vs size span (a = b = 1)",
        "P_k",
        series,
        vec![
            marks(
                "paper: P4 ≈ 0.8, P3 ≈ P5 ≈ 0.1 at s = 0.02; P4 ≈ 0.6 at s = 0.2",
                vec![point(0.02, 0.8), point(0.02, 0.1), point(0.2, 0.6)],
            ),
            marks(
                "paper: P2, P6 appear at s ≈ 0.2; P5 declines beyond 0.4",
                vec![
                    Reference::Segment(0.2, 0.0, 0.2, 0.3),
                    Reference::Segment(0.4, 0.0, 0.4, 0.3),
                ],
            ),
        ],
    );
    emit(&chart, out, "fig18")
}

/// Fig. 19: coordination z vs s for the five shapes.
pub fn fig19(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let chart = over_span(
        "Fig. 19: coordination number vs size span",
        "z",
        shape_series(study, |s| s.coordination),
        vec![marks("paper: z ≈ 4 at s = 0.02", vec![point(0.02, 4.0)])],
    );
    emit(&chart, out, "fig19")
}

/// Fig. 21: half-interval anisotropy vs s for the five shapes.
pub fn fig21(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let chart = over_span(
        "Fig. 21: fabric anisotropy over a quarter vs size span",
        "a_c (half interval)",
        shape_series(study, |s| s.anisotropy_half),
        vec![marks(
            "paper: ≈ 0.85 at s ≈ 0, below 0.5 at s ≈ 1 (a = b = 1)",
            vec![point(0.0, 0.85), point(1.0, 0.5)],
        )],
    );
    emit(&chart, out, "fig21")
}

/// Fig. 22: ψ4 vs s for the five shapes (and ψ6 of a = b = 1).
pub fn fig22(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let mut series = shape_series(study, |s| s.psi4);
    if let Some(psi6) = shape_series(study, |s| s.psi6).into_iter().next() {
        if psi6.label == "a = 1, b = 1" {
            series.push(Series {
                label: "ψ6, a = 1, b = 1".into(),
                ..psi6
            });
        }
    }
    let chart = over_span(
        "Fig. 22: fourfold bond order vs size span",
        "ψ4",
        series,
        vec![marks(
            "paper: ψ4 ≈ 0.5 near s = 0 → ≈ 0 at s ≈ 1 (a = b = 1)",
            vec![point(0.02, 0.5), point(1.0, 0.0)],
        )],
    );
    emit(&chart, out, "fig22")
}

/// Draw P(θ) curves in polar form on `root`: each histogram is mirrored to [π, 2π) (normals
/// are axial) and drawn as a closed curve of radius P(θ).
fn draw_polar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    curves: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let r_max = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.1))
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE)
        * 1.1;
    let mut chart = ChartBuilder::on(root)
        .caption(
            "Fig. 20: contact-normal orientations P(θ) (a = b = 1)",
            ("sans-serif", 22),
        )
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-r_max..r_max, -r_max..r_max)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("P(θ) cos θ")
        .y_desc("P(θ) sin θ")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(|e| err(&e))?;
    for deg in [45.0f64, 135.0] {
        let t = deg.to_radians();
        chart
            .draw_series(DashedLineSeries::new(
                [
                    (-r_max * t.cos(), -r_max * t.sin()),
                    (r_max * t.cos(), r_max * t.sin()),
                ],
                6,
                5,
                BLACK.stroke_width(1),
            ))
            .map_err(|e| err(&e))?
            .label(format!("paper: peak at {deg}°"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    }
    for (k, (label, pts)) in curves.iter().enumerate() {
        let c = chart::colour(k);
        let mut ring: Vec<(f64, f64)> = pts
            .iter()
            .chain(
                pts.iter()
                    .map(|(t, p)| (t + 180.0, *p))
                    .collect::<Vec<_>>()
                    .iter(),
            )
            .map(|&(t, p)| {
                let a = t.to_radians();
                (p * a.cos(), p * a.sin())
            })
            .collect();
        if let Some(&f) = ring.first() {
            ring.push(f);
        }
        chart
            .draw_series(LineSeries::new(ring, c.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

/// Fig. 20: polar P(θ) for several spans (a = b = 1, potential-based), seed-averaged; the
/// histogram is a fraction per bin, drawn as a density (per radian).
pub fn fig20(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let curves: Vec<(String, Vec<(f64, f64)>)> = curve_spans(study, &[0.02, 0.2, 0.5, 0.97])
        .into_iter()
        .map(|s| {
            let pts = mean_curve(study, s, |c| {
                let bins = c.p_theta.p.len().max(1) as f64;
                (
                    c.p_theta.theta_deg.clone(),
                    c.p_theta.p.iter().map(|p| p * bins / PI).collect(),
                )
            });
            (
                format!("s = {s}"),
                pts.into_iter().map(|p| (p.x, p.mean)).collect(),
            )
        })
        .filter(|c: &(String, Vec<(f64, f64)>)| !c.1.is_empty())
        .collect();
    if curves.is_empty() {
        return Ok(Vec::new());
    }
    write_both(
        &out_stem(out, "fig20"),
        (760, 760),
        |r| draw_polar(r, &curves),
        |r| draw_polar(r, &curves),
    )
}

/// The snapshot of a = b = 1, potential-based nearest in span to each target (within 0.05).
fn pick_snapshots<'a>(study: &'a Study, targets: &[f64]) -> Vec<&'a Snapshot> {
    let mut out: Vec<&Snapshot> = Vec::new();
    for &t in targets {
        let best = study
            .snapshots
            .iter()
            .filter(|s| {
                s.spec.protocol == Protocol::Potential
                    && same(s.spec.psd.a, 1.0)
                    && same(s.spec.psd.b, 1.0)
                    && (s.spec.psd.span - t).abs() <= 0.05
            })
            .min_by(|a, b| {
                (a.spec.psd.span - t)
                    .abs()
                    .total_cmp(&(b.spec.psd.span - t).abs())
            });
        if let Some(b) = best {
            if !out.iter().any(|o| o.key == b.key) {
                out.push(b);
            }
        }
    }
    out
}

/// Panel side in pixels of the snapshot figures.
const PANEL: u32 = 900;

/// Draw snapshot panels stacked vertically; discs grey, or coloured by contact count with the
/// palette of [`crate::output::snapshot::contact_colour`].
fn draw_snapshots<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[&Snapshot],
    by_contacts: bool,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let areas = root.split_evenly((panels.len(), 1));
    for (area, snap) in areas.iter().zip(panels) {
        let side = snap.side;
        let title = format!(
            "s = {}, {} discs shown, square of side {:.1} d_max",
            snap.spec.psd.span,
            snap.discs.len(),
            side
        );
        let chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 18))
            .margin(8)
            .margin_top(if by_contacts { 40 } else { 20 })
            .build_cartesian_2d(0.0..side, 0.0..side)
            .map_err(|e| err(&e))?;
        let plot = chart.plotting_area();
        let scale = f64::from(plot.dim_in_pixel().0) / side;
        let inside = |v: f64| (0.0..=side).contains(&v);
        for d in snap.discs.iter().filter(|d| inside(d[0]) && inside(d[1])) {
            let (r, g, b) = if by_contacts {
                crate::output::snapshot::contact_colour(d[3] as u32)
            } else {
                (150, 150, 150)
            };
            let px = (0.5 * d[2] * scale).round().max(1.0) as i32;
            plot.draw(&Circle::new((d[0], d[1]), px, RGBColor(r, g, b).filled()))
                .map_err(|e| err(&e))?;
        }
        if by_contacts {
            for k in 0..=8u32 {
                let (r, g, b) = crate::output::snapshot::contact_colour(k);
                let label = if k == 8 {
                    "8+".to_string()
                } else {
                    k.to_string()
                };
                let x = 10 + 60 * k as i32;
                area.draw(&Rectangle::new(
                    [(x, 26), (x + 14, 40)],
                    RGBColor(r, g, b).filled(),
                ))
                .map_err(|e| err(&e))?;
                area.draw(&Text::new(label, (x + 18, 26), ("sans-serif", 14)))
                    .map_err(|e| err(&e))?;
            }
        }
    }
    root.present().map_err(|e| err(&e))
}

fn snapshot_figure(
    out: &Path,
    name: &str,
    panels: &[&Snapshot],
    by_contacts: bool,
) -> Result<Vec<PathBuf>, PlotError> {
    if panels.is_empty() {
        return Ok(Vec::new());
    }
    let size = (PANEL, PANEL * panels.len() as u32);
    write_both(
        &out_stem(out, name),
        size,
        |r| draw_snapshots(r, panels, by_contacts),
        |r| draw_snapshots(r, panels, by_contacts),
    )
}

/// Fig. 11: snapshots at s ≈ 0.02, 0.42, 0.97 (a = b = 1, potential-based).
pub fn fig11(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    snapshot_figure(
        out,
        "fig11",
        &pick_snapshots(study, &[0.02, 0.42, 0.97]),
        false,
    )
}

/// Fig. 17: snapshots at s ≈ 0.02 and 0.2 coloured by contact count.
pub fn fig17(study: &Study, out: &Path) -> Result<Vec<PathBuf>, PlotError> {
    snapshot_figure(out, "fig17", &pick_snapshots(study, &[0.02, 0.2]), true)
}
