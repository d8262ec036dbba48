//! The one kind of x–y chart most figures are: data series (mean with an error bar from the
//! seeds' minimum to maximum, joined by lines) and the paper's values as black reference
//! marks, drawn with plotters to SVG and PNG with the same layout.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::PlotError;
use crate::output::atomic;

/// Picture size of a chart, pixels.
pub const SIZE: (u32, u32) = (900, 640);

/// One point of a series: x, the mean of y over seeds, and its minimum and maximum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stat {
    /// Abscissa.
    pub x: f64,
    /// Mean over the depositions (seeds) at this x.
    pub mean: f64,
    /// Smallest value over the seeds.
    pub lo: f64,
    /// Largest value over the seeds.
    pub hi: f64,
}

/// A data series.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points in increasing x.
    pub points: Vec<Stat>,
    /// Draw markers and error bars (false: a plain curve, for g(r), ρ(r)).
    pub markers: bool,
}

/// A value the paper gives, drawn in black.
#[derive(Clone, Debug, PartialEq)]
pub enum Reference {
    /// A point (x, y), drawn as a cross.
    Point(f64, f64),
    /// A dashed segment from (x0, y0) to (x1, y1).
    Segment(f64, f64, f64, f64),
}

/// A labelled reference mark (one legend entry for all its marks).
#[derive(Clone, Debug, PartialEq)]
pub struct Marks {
    /// Legend text, e.g. "paper: ρ ≈ 0.91 at s = 0.97".
    pub label: String,
    /// The marks.
    pub marks: Vec<Reference>,
}

/// A whole chart.
#[derive(Clone, Debug, PartialEq)]
pub struct Chart {
    /// Title above the plot.
    pub title: String,
    /// x axis label.
    pub x_desc: String,
    /// y axis label.
    pub y_desc: String,
    /// x values are log10 of the quantity; ticks are labelled with the quantity itself.
    pub x_log10: bool,
    /// The data.
    pub series: Vec<Series>,
    /// The paper's values.
    pub references: Vec<Marks>,
}

/// Series colour number `k`.
pub fn colour(k: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    C[k % C.len()]
}

/// `[lo, hi]` with 6 % padding (a unit window around a single value).
pub fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.06 * (hi - lo) } else { 0.5 };
    (lo - pad, hi + pad)
}

impl Chart {
    /// Whether there is any data point to draw.
    pub fn has_data(&self) -> bool {
        self.series.iter().any(|s| !s.points.is_empty())
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for s in &self.series {
            for p in &s.points {
                xs.push(p.x);
                ys.extend([p.lo, p.hi, p.mean]);
            }
        }
        for m in &self.references {
            for r in &m.marks {
                match *r {
                    Reference::Point(x, y) => {
                        xs.push(x);
                        ys.push(y);
                    }
                    Reference::Segment(x0, y0, x1, y1) => {
                        xs.extend([x0, x1]);
                        ys.extend([y0, y1]);
                    }
                }
            }
        }
        (padded(xs.into_iter()), padded(ys.into_iter()))
    }

    /// The corner of the plot area holding the fewest drawn points (series means and points
    /// along the reference marks), for the legend; ties go to the upper left, then clockwise.
    fn legend_corner(&self, x: (f64, f64), y: (f64, f64)) -> SeriesLabelPosition {
        let mut points: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| (p.x, p.mean)))
            .collect();
        for m in &self.references {
            for r in &m.marks {
                match *r {
                    Reference::Point(px, py) => points.push((px, py)),
                    Reference::Segment(x0, y0, x1, y1) => points.extend((0..=10).map(|i| {
                        let t = f64::from(i) / 10.0;
                        (x0 + t * (x1 - x0), y0 + t * (y1 - y0))
                    })),
                }
            }
        }
        let corners = [
            (SeriesLabelPosition::UpperLeft, false, true),
            (SeriesLabelPosition::UpperRight, true, true),
            (SeriesLabelPosition::LowerRight, true, false),
            (SeriesLabelPosition::LowerLeft, false, false),
        ];
        let inside = |&(px, py): &(f64, f64), right: bool, upper: bool| {
            let u = (px - x.0) / (x.1 - x.0);
            let v = (py - y.0) / (y.1 - y.0);
            (if right { u > 0.55 } else { u < 0.45 }) && (if upper { v > 0.6 } else { v < 0.4 })
        };
        corners
            .into_iter()
            .min_by_key(|&(_, right, upper)| {
                points.iter().filter(|p| inside(p, right, upper)).count()
            })
            .map_or(SeriesLabelPosition::UpperLeft, |c| c.0)
    }

    /// Draw on `root`.
    pub fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let err = |e: &dyn std::fmt::Display| e.to_string();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 24))
            .margin(14)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        let log = self.x_log10;
        let x_fmt = move |v: &f64| {
            if log {
                // Three significant digits: 10^1.2 reads 15.8, not 15.849; 10^1 reads 10.
                let q = 10f64.powf(*v);
                let decimals = (2 - q.abs().log10().floor() as i32).max(0) as usize;
                let t = format!("{q:.decimals$}");
                if t.contains('.') {
                    t.trim_end_matches('0').trim_end_matches('.').to_string()
                } else {
                    t
                }
            } else {
                format!("{v:.2}")
                    .trim_end_matches('0')
                    .trim_end_matches('.')
                    .to_string()
            }
        };
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .x_desc(&self.x_desc)
            .y_desc(&self.y_desc)
            .x_label_formatter(&x_fmt)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 20))
            .draw()
            .map_err(|e| err(&e))?;
        for (k, s) in self.series.iter().enumerate() {
            let c = colour(k);
            let style = ShapeStyle::from(&c).stroke_width(2);
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().map(|p| (p.x, p.mean)),
                    style,
                ))
                .map_err(|e| err(&e))?
                .label(&s.label)
                .legend(move |(x, y)| {
                    PathElement::new(
                        vec![(x, y), (x + 20, y)],
                        ShapeStyle::from(&c).stroke_width(2),
                    )
                });
            if s.markers {
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .map(|p| Circle::new((p.x, p.mean), 3, c.filled())),
                    )
                    .map_err(|e| err(&e))?;
                let cap = 0.006 * (x1 - x0);
                for p in s.points.iter().filter(|p| p.hi > p.lo) {
                    let bar = [
                        vec![(p.x, p.lo), (p.x, p.hi)],
                        vec![(p.x - cap, p.lo), (p.x + cap, p.lo)],
                        vec![(p.x - cap, p.hi), (p.x + cap, p.hi)],
                    ];
                    chart
                        .draw_series(bar.into_iter().map(|l| PathElement::new(l, c)))
                        .map_err(|e| err(&e))?;
                }
            }
        }
        for (k, m) in self.references.iter().enumerate() {
            let c = RGBColor(0, 0, 0).mix(if k % 2 == 0 { 1.0 } else { 0.55 });
            let mut first = true;
            for r in &m.marks {
                let anno = match *r {
                    Reference::Point(x, y) => chart
                        .draw_series(std::iter::once(Cross::new((x, y), 7, c.stroke_width(2))))
                        .map_err(|e| err(&e))?,
                    Reference::Segment(xa, ya, xb, yb) => chart
                        .draw_series(DashedLineSeries::new(
                            [(xa, ya), (xb, yb)],
                            8,
                            5,
                            c.stroke_width(2),
                        ))
                        .map_err(|e| err(&e))?,
                };
                if first {
                    let anno = anno.label(&m.label);
                    if matches!(r, Reference::Point(..)) {
                        anno.legend(move |(x, y)| Cross::new((x + 10, y), 6, c.stroke_width(2)));
                    } else {
                        anno.legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                        });
                    }
                    first = false;
                }
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .position(self.legend_corner((x0, x1), (y0, y1)))
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))
    }
}

/// Write a picture drawn by `draw` to `stem.svg` and `stem.png` (atomically, same layout).
pub fn write_both(
    stem: &Path,
    size: (u32, u32),
    draw: impl Fn(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
    draw_png: impl Fn(&DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
) -> Result<Vec<PathBuf>, PlotError> {
    crate::output::fonts::register();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        draw(&root).map_err(|m| PlotError::draw(&svg, m))?;
    }
    atomic::write_file(&svg, text.as_bytes())?;
    atomic::write_with(&png, |tmp| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        draw_png(&root)
    })
    .map_err(|e| match e {
        atomic::WithError::Io(source) => PlotError::from(crate::output::OutputError::Write {
            path: png.clone(),
            source,
        }),
        atomic::WithError::Fill(m) => PlotError::draw(&png, m),
    })?;
    Ok(vec![svg, png])
}

/// Write `chart` as `stem.svg` and `stem.png`.
pub fn write_chart(chart: &Chart, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    write_both(stem, SIZE, |r| chart.draw(r), |r| chart.draw(r))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart(points: &[(f64, f64)]) -> Chart {
        Chart {
            title: String::new(),
            x_desc: String::new(),
            y_desc: String::new(),
            x_log10: false,
            series: vec![Series {
                label: "s".into(),
                points: points
                    .iter()
                    .map(|&(x, mean)| Stat {
                        x,
                        mean,
                        lo: mean,
                        hi: mean,
                    })
                    .collect(),
                markers: true,
            }],
            references: Vec::new(),
        }
    }

    #[test]
    fn legend_goes_to_an_empty_corner() {
        let rising = chart(&[(0.0, 0.0), (0.5, 0.5), (1.0, 1.0)]);
        let ((x0, x1), (y0, y1)) = rising.ranges();
        assert!(matches!(
            rising.legend_corner((x0, x1), (y0, y1)),
            SeriesLabelPosition::UpperLeft
        ));
        let high_left = chart(&[(0.0, 1.0), (0.1, 0.95), (0.5, 0.5), (1.0, 0.0)]);
        let ((x0, x1), (y0, y1)) = high_left.ranges();
        assert!(matches!(
            high_left.legend_corner((x0, x1), (y0, y1)),
            SeriesLabelPosition::UpperRight
        ));
    }
}
