//! A picture of a packing with every disc coloured by its number of contacts, as in the
//! paper's Fig. 17: one discrete colour per count 0, 1, …, 7 and one for 8 or more, with a
//! legend. Up to [`SVG_MAX_DISCS`] discs it is an SVG with exact circles; beyond, a PNG
//! rasterised at a scale that keeps the smallest discs visible (each disc paints at least the
//! pixel of its centre) within [`PNG_MAX_SIDE`] pixels a side. The x period is honoured: a
//! disc crossing `x = 0` or `x = L` is drawn on both sides, clipped to the box.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::{atomic, fonts, OutputError};
use crate::geometry::Particle;

/// Largest number of discs drawn as SVG; larger packings become PNG.
pub const SVG_MAX_DISCS: usize = 20_000;

/// Largest PNG side in pixels (the box is scaled to fit, legend aside).
pub const PNG_MAX_SIDE: u32 = 16000;

/// Preferred PNG scale: pixels per unit length (the unit of `d_max`).
const PNG_PX_PER_UNIT: f64 = 120.0;

/// SVG box width in user units (pixels at 100 % zoom).
const SVG_BOX_WIDTH: f64 = 1200.0;

/// The colour of a disc with `k` contacts (`k ≥ 8` share the last one), as RGB.
pub fn contact_colour(k: u32) -> (u8, u8, u8) {
    const PALETTE: [(u8, u8, u8); 9] = [
        (200, 200, 200), // 0: rattler
        (140, 86, 75),   // 1
        (148, 103, 189), // 2
        (31, 119, 180),  // 3
        (44, 160, 44),   // 4
        (255, 127, 14),  // 5
        (214, 39, 40),   // 6
        (227, 119, 194), // 7
        (23, 190, 207),  // 8 or more
    ];
    PALETTE[k.min(8) as usize]
}

/// Legend label of colour row `k` (0..=8).
fn label(k: u32) -> String {
    if k >= 8 {
        "8+".to_string()
    } else {
        k.to_string()
    }
}

/// Draw `particles` (box width `box_width`, floor at `y = 0`) coloured by `contacts[i]`, the
/// contact count of `particles[i]`, to `stem` with extension `.svg` (≤ [`SVG_MAX_DISCS`] discs)
/// or `.png`, written atomically. Returns the path written.
pub fn write(
    particles: &[Particle],
    box_width: f64,
    contacts: &[u32],
    stem: &Path,
) -> Result<PathBuf, OutputError> {
    let svg = particles.len() <= SVG_MAX_DISCS;
    let path = stem.with_extension(if svg { "svg" } else { "png" });
    let draw_error = |message: String| OutputError::Draw {
        path: path.clone(),
        message,
    };
    if contacts.len() != particles.len() {
        return Err(draw_error(format!(
            "{} contact counts for {} discs",
            contacts.len(),
            particles.len()
        )));
    }
    if !(box_width.is_finite() && box_width > 0.0) {
        return Err(draw_error(format!("box width {box_width} is not positive")));
    }
    let top = particles
        .iter()
        .map(|p| p.y + 0.5 * p.diameter)
        .filter(|t| t.is_finite())
        .fold(0.0, f64::max)
        .max(0.05 * box_width);
    if svg {
        atomic::write_file(
            &path,
            render_svg(particles, box_width, top, contacts).as_bytes(),
        )?;
    } else {
        atomic::write_with(&path, |tmp| {
            render_png(particles, box_width, top, contacts, tmp)
        })
        .map_err(|e| match e {
            atomic::WithError::Io(source) => OutputError::Write {
                path: path.clone(),
                source,
            },
            atomic::WithError::Fill(message) => draw_error(message),
        })?;
    }
    Ok(path)
}

/// The x offsets (0, ±L) at which a disc of centre `x`, radius `r` shows inside `[0, L)`.
fn images(x: f64, r: f64, l: f64) -> impl Iterator<Item = f64> {
    [0.0, -l, l]
        .into_iter()
        .filter(move |&o| x + o + r > 0.0 && x + o - r < l)
}

/// The SVG text: box on the left (y up, floor at the bottom), legend on the right.
fn render_svg(particles: &[Particle], l: f64, top: f64, contacts: &[u32]) -> String {
    let scale = SVG_BOX_WIDTH / l;
    let (w, h) = (SVG_BOX_WIDTH, (top * scale).ceil().max(300.0));
    let legend_x = w + 20.0;
    let mut s = String::with_capacity(200 + particles.len() * 90);
    // Writing to a String cannot fail.
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{tw}" height="{h}" viewBox="0 0 {tw} {h}">"#,
        tw = w + 140.0
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<clipPath id="box"><rect x="0" y="0" width="{w}" height="{h}"/></clipPath>"#
    );
    let _ = writeln!(
        s,
        r##"<g clip-path="url(#box)" stroke="#333" stroke-width="{:.3}">"##,
        (0.02 * scale).min(0.5)
    );
    for (p, &k) in particles.iter().zip(contacts) {
        let (r, g, b) = contact_colour(k);
        let rad = 0.5 * p.diameter;
        for o in images(p.x, rad, l) {
            let _ = writeln!(
                s,
                r#"<circle cx="{:.3}" cy="{:.3}" r="{:.3}" fill="rgb({r},{g},{b})"/>"#,
                (p.x + o) * scale,
                h - p.y * scale,
                rad * scale
            );
        }
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(
        s,
        r##"<line x1="0" y1="{h}" x2="{w}" y2="{h}" stroke="black" stroke-width="2"/>"##
    );
    let _ = writeln!(
        s,
        r#"<g font-family="DejaVu Sans, sans-serif" font-size="16"><text x="{legend_x}" y="24">contacts</text>"#
    );
    for k in 0..=8u32 {
        let (r, g, b) = contact_colour(k);
        let y = 40.0 + 26.0 * f64::from(k);
        let _ = writeln!(
            s,
            r#"<rect x="{legend_x}" y="{y}" width="18" height="18" fill="rgb({r},{g},{b})" stroke="black"/><text x="{}" y="{}">{}</text>"#,
            legend_x + 26.0,
            y + 15.0,
            label(k)
        );
    }
    let _ = writeln!(s, "</g>\n</svg>");
    s
}

/// Rasterise the discs into an RGB buffer and write it as PNG to `out` (plotters' bitmap
/// backend encodes it and draws the legend text in DejaVu Sans).
fn render_png(
    particles: &[Particle],
    l: f64,
    top: f64,
    contacts: &[u32],
    out: &Path,
) -> Result<(), String> {
    let max_side = f64::from(PNG_MAX_SIDE);
    let scale = PNG_PX_PER_UNIT.min(max_side / l).min(max_side / top);
    let legend_w = 160u32;
    // Both sides are at most PNG_MAX_SIDE (+ legend) by the choice of scale.
    let bw = ((l * scale).ceil() as u32).max(1);
    let bh = ((top * scale).ceil() as u32).max(300);
    let (tw, th) = (bw + legend_w, bh);
    let mut raster = Raster::new(tw, bw, bh);
    let outline_rgb = (60, 60, 60);
    for (p, &k) in particles.iter().zip(contacts) {
        let rad = 0.5 * p.diameter * scale;
        let cy = f64::from(bh) - p.y * scale;
        for o in images(p.x, 0.5 * p.diameter, l) {
            let cx = (p.x + o) * scale;
            if rad >= 2.5 {
                raster.disc(cx, cy, rad, outline_rgb);
                raster.disc(cx, cy, rad - 1.0, contact_colour(k));
            } else {
                raster.disc(cx, cy, rad, contact_colour(k));
            }
        }
    }
    fonts::register();
    let mut backend = BitMapBackend::new(out, (tw, th));
    backend
        .blit_bitmap((0, 0), (tw, th), &raster.buf)
        .map_err(|e| e.to_string())?;
    let root = backend.into_drawing_area();
    let lx = bw as i32 + 20;
    let font = ("sans-serif", 24).into_font().color(&BLACK);
    root.draw(&Text::new("contacts", (lx, 10), font.clone()))
        .map_err(|e| e.to_string())?;
    for k in 0..=8u32 {
        let (r, g, b) = contact_colour(k);
        let y = 50 + 34 * k as i32;
        root.draw(&Rectangle::new(
            [(lx, y), (lx + 24, y + 24)],
            RGBColor(r, g, b).filled(),
        ))
        .map_err(|e| e.to_string())?;
        root.draw(&Text::new(label(k), (lx + 34, y), font.clone()))
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// An RGB pixel buffer (row stride `stride` pixels) whose left `bw × bh` part is the box.
struct Raster {
    buf: Vec<u8>,
    stride: u32,
    bw: u32,
    bh: u32,
}

impl Raster {
    /// A white buffer of `stride × bh` pixels with a box of width `bw`.
    fn new(stride: u32, bw: u32, bh: u32) -> Self {
        Self {
            buf: vec![255; stride as usize * bh as usize * 3],
            stride,
            bw,
            bh,
        }
    }

    /// Paint pixel `(i, j)` if it lies in the box; whether it did.
    fn put(&mut self, i: i64, j: i64, (r, g, b): (u8, u8, u8)) -> bool {
        if i >= 0 && j >= 0 && i < i64::from(self.bw) && j < i64::from(self.bh) {
            let at = (j as usize * self.stride as usize + i as usize) * 3;
            self.buf[at..at + 3].copy_from_slice(&[r, g, b]);
            true
        } else {
            false
        }
    }

    /// Paint the pixels whose centres lie in the disc `(cx, cy, r)` (pixel units, y down); a
    /// disc that covers no pixel centre paints the pixel holding its centre, so that no disc
    /// vanishes.
    fn disc(&mut self, cx: f64, cy: f64, r: f64, rgb: (u8, u8, u8)) {
        let mut painted = false;
        let j0 = (cy - r - 0.5).ceil() as i64;
        let j1 = (cy + r - 0.5).floor() as i64;
        for j in j0..=j1 {
            let dy = j as f64 + 0.5 - cy;
            let half = (r * r - dy * dy).max(0.0).sqrt();
            let i0 = (cx - half - 0.5).ceil() as i64;
            let i1 = (cx + half - 0.5).floor() as i64;
            for i in i0..=i1 {
                painted |= self.put(i, j, rgb);
            }
        }
        if !painted {
            self.put(cx.floor() as i64, cy.floor() as i64, rgb);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(n: usize, l: f64) -> (Vec<Particle>, Vec<u32>) {
        let d = l / n as f64;
        let ps = (0..n)
            .map(|i| Particle {
                id: i as u32,
                x: (i as f64 + 0.5) * d,
                y: 0.5 * d,
                diameter: 0.9 * d,
                supports: [None, None],
            })
            .collect();
        (ps, (0..n as u32).map(|k| k % 10).collect())
    }

    #[test]
    fn small_packing_is_svg() {
        let dir = tempfile::tempdir().unwrap();
        let (ps, k) = row(50, 10.0);
        let path = write(&ps, 10.0, &k, &dir.path().join("snapshot")).unwrap();
        assert_eq!(path.extension().unwrap(), "svg");
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
        assert!(text.trim_end().ends_with("</svg>"));
        assert_eq!(text.matches("<circle").count(), 50);
        assert!(text.contains(">8+</text>"));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn large_packing_is_png() {
        let dir = tempfile::tempdir().unwrap();
        let (ps, k) = row(SVG_MAX_DISCS + 1, 100.0);
        let path = write(&ps, 100.0, &k, &dir.path().join("snapshot")).unwrap();
        assert_eq!(path.extension().unwrap(), "png");
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn mismatched_counts_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (ps, _) = row(3, 3.0);
        assert!(write(&ps, 3.0, &[1, 2], &dir.path().join("s")).is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn periodic_images_and_tiny_discs() {
        assert_eq!(images(0.1, 0.5, 10.0).count(), 2);
        assert_eq!(images(5.0, 0.5, 10.0).count(), 1);
        let mut raster = Raster::new(4, 4, 4);
        raster.disc(1.2, 1.2, 0.1, (9, 9, 9));
        assert_eq!(raster.buf.iter().filter(|&&v| v == 9).count(), 3);
        // A disc of radius 1 centred on a pixel centre covers it and its 4 neighbours.
        let mut raster = Raster::new(4, 4, 4);
        raster.disc(1.5, 1.5, 1.0, (9, 9, 9));
        assert_eq!(raster.buf.iter().filter(|&&v| v == 9).count(), 15);
    }
}
