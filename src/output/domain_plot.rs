//! The accessible-domain picture (paper Fig. 6): the `(a, b)` grid, each cell shaded by the
//! smallest realizability limit `N_p_max` of the list under which the distribution is
//! accessible (the domains are nested: a larger limit only adds cells), blank where none is.
//! Written as SVG and PNG, with text in DejaVu Sans.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{atomic, fonts, OutputError};
use crate::psd::domain::DomainRow;

/// Picture size in pixels.
const SIZE: (u32, u32) = (900, 760);

/// Shade of the `k`-th of `n` limits, darkest for the smallest.
fn shade(k: usize, n: usize) -> RGBColor {
    let t = if n <= 1 {
        0.0
    } else {
        k as f64 / (n - 1) as f64
    };
    let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(lerp(20.0, 170.0), lerp(60.0, 210.0), lerp(140.0, 245.0))
}

/// Draw the domain on `root`. `a_values`, `b_values`: the grid axes; `n_max`: the limits in the
/// order of each row's `accessible`; `span`: for the title.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    rows: &[DomainRow],
    a_values: &[f64],
    b_values: &[f64],
    n_max: &[u64],
    span: f64,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let half_step = |v: &[f64]| {
        if v.len() > 1 {
            0.5 * (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64
        } else {
            0.5
        }
    };
    let (ha, hb) = (half_step(a_values), half_step(b_values));
    let ax = (a_values[0] - ha)..(a_values[a_values.len() - 1] + ha);
    let bx = (b_values[0] - hb)..(b_values[b_values.len() - 1] + hb);
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("Accessible shape parameters, s = {span}"),
            ("sans-serif", 26),
        )
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(ax, bx)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("a")
        .y_desc("b")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 22))
        .draw()
        .map_err(|e| err(&e))?;
    for (k, limit) in n_max.iter().enumerate().rev() {
        let colour = shade(k, n_max.len());
        let cells = rows
            .iter()
            .filter(|r| r.accessible.iter().position(|&ok| ok) == Some(k))
            .map(|r| {
                Rectangle::new(
                    [(r.a - ha, r.b - hb), (r.a + ha, r.b + hb)],
                    colour.filled(),
                )
            });
        chart
            .draw_series(cells)
            .map_err(|e| err(&e))?
            .label(format!("N_p ≤ {limit}"))
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 18))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

/// Write the picture to `svg` and `png` atomically. `rows` come from
/// [`accessible_domain`](crate::psd::domain::accessible_domain) over `a_values × b_values`
/// (non-empty) with the limits `n_max`.
pub fn write(
    rows: &[DomainRow],
    a_values: &[f64],
    b_values: &[f64],
    n_max: &[u64],
    span: f64,
    svg: &Path,
    png: &Path,
) -> Result<(), OutputError> {
    fonts::register();
    let draw_error = |path: &Path, message: String| OutputError::Draw {
        path: path.to_path_buf(),
        message,
    };
    if a_values.is_empty() || b_values.is_empty() {
        return Err(draw_error(svg, "empty grid".to_string()));
    }
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
        draw(&root, rows, a_values, b_values, n_max, span).map_err(|m| draw_error(svg, m))?;
    }
    atomic::write_file(svg, text.as_bytes())?;
    atomic::write_with(png, |tmp| {
        let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
        draw(&root, rows, a_values, b_values, n_max, span)
    })
    .map_err(|e| match e {
        atomic::WithError::Io(source) => OutputError::Write {
            path: png.to_path_buf(),
            source,
        },
        atomic::WithError::Fill(m) => draw_error(png, m),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::psd::domain::{accessible_domain, grid_axis};
    use crate::psd::PsdParams;

    #[test]
    fn writes_svg_and_png() {
        let dir = tempfile::tempdir().unwrap();
        let base = PsdParams {
            span: 0.97,
            ..PsdParams::default()
        };
        let a = grid_axis("a-range", 0.5, 8.0, 6).unwrap();
        let b = grid_axis("b-range", 0.5, 8.0, 6).unwrap();
        let limits = [100_000, 1_000_000];
        let rows = accessible_domain(&base, &a, &b, &limits).unwrap();
        let (svg, png) = (dir.path().join("d.svg"), dir.path().join("d.png"));
        write(&rows, &a, &b, &limits, 0.97, &svg, &png).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.starts_with("<svg") && text.contains("N_p ≤ 100000"));
        assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }
}
