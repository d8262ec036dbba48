//! The free surface `H(x)` of a packing and the bulk window `[y0, y1]` (SPEC §4).
//!
//! `H(x)` is the upper envelope of the upper half-circles of all discs, periodic in x, and 0
//! wherever no disc lies above `x`. Its minimum is computed exactly: every cap is concave, so
//! on each piece of the envelope the minimum sits at a piece end, and the pieces are found
//! exactly (circle–circle intersections) by divide-and-conquer merging of envelopes after an
//! exact, conservative culling of the discs that cannot reach the surface. Cost O(N log N).

use super::AnalysisError;
use crate::geometry::{Particle, PeriodicBox};

/// One periodic image of a disc's upper cap, restricted to `[0, L]`.
#[derive(Clone, Copy, Debug)]
struct Cap {
    cx: f64,
    cy: f64,
    r: f64,
}

impl Cap {
    /// Height of the cap at `x` (clamped to the cap's end value `cy` just outside its span).
    fn height(&self, x: f64) -> f64 {
        let u = x - self.cx;
        self.cy + (self.r * self.r - u * u).max(0.0).sqrt()
    }
}

/// A piece `[a, b]` of an envelope: which cap is on top there (`None`: no disc, `H = 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Piece {
    a: f64,
    b: f64,
    cap: Option<u32>,
}

/// The free-surface height `H(x)` at abscissa `x`: the top of the highest disc above `x`, or 0
/// if no disc covers `x`. Direct O(N) evaluation, for checks and plots.
pub fn surface_height(particles: &[Particle], bx: PeriodicBox, x: f64) -> f64 {
    let l = bx.width;
    particles.iter().fold(0.0_f64, |h, p| {
        let r = 0.5 * p.diameter;
        let u0 = bx.dx(p.x, x);
        let k = (r / l).ceil() as i64 + 1;
        (-k..=k)
            .map(|s| u0 + s as f64 * l)
            .filter(|u| u.abs() <= r)
            .fold(h, |h, u| h.max(p.y + (r * r - u * u).max(0.0).sqrt()))
    })
}

/// The exact minimum over x in `[0, L)` of the free surface `H(x)` (0 when some x is covered
/// by no disc, including an empty packing).
pub fn min_surface_height(particles: &[Particle], bx: PeriodicBox) -> f64 {
    let l = bx.width;
    let caps = surface_candidates(particles, bx);
    if caps.is_empty() {
        return 0.0;
    }
    let env = envelope(&caps, 0, caps.len(), l);
    env.iter()
        .map(|p| match p.cap {
            None => 0.0,
            Some(c) => {
                let cap = &caps[c as usize];
                cap.height(p.a).min(cap.height(p.b))
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// The images of the caps that may be on the surface somewhere, restricted to `[0, L]`.
///
/// Culling: x is cut into columns of width `w`; a disc that spans a whole column is at least as
/// high as its lower end value there, which bounds `H` from below on that column. A disc whose
/// top `y + r` is below that bound on every column it touches is never on the surface.
fn surface_candidates(particles: &[Particle], bx: PeriodicBox) -> Vec<Cap> {
    let l = bx.width;
    let n = particles.len();
    if n == 0 {
        return Vec::new();
    }
    let mean_r = particles.iter().map(|p| 0.5 * p.diameter).sum::<f64>() / n as f64;
    let ncol = ((2.0 * l / mean_r).ceil() as usize).clamp(1, 4 * n);
    let w = l / ncol as f64;
    let col_of = |x: f64| x.div_euclid(w) as i64;
    let mut lower = vec![0.0_f64; ncol];
    for p in particles {
        let r = 0.5 * p.diameter;
        // Columns fully inside [x − r, x + r].
        let first = ((p.x - r) / w).ceil() as i64;
        let last = ((p.x + r) / w).floor() as i64 - 1;
        for c in first..=last {
            let (a, b) = (c as f64 * w, (c + 1) as f64 * w);
            let far = (a - p.x).abs().max((b - p.x).abs());
            let v = p.y + (r * r - far * far).max(0.0).sqrt();
            let k = c.rem_euclid(ncol as i64) as usize;
            if v > lower[k] {
                lower[k] = v;
            }
        }
    }
    let mut caps = Vec::new();
    for p in particles {
        let r = 0.5 * p.diameter;
        let top = p.y + r;
        let keep = (col_of(p.x - r)..=col_of(p.x + r))
            .any(|c| top >= lower[c.rem_euclid(ncol as i64) as usize]);
        if keep {
            // Every image whose span meets [0, L].
            let k_lo = ((-r - p.x) / l).ceil() as i64;
            let k_hi = ((l + r - p.x) / l).floor() as i64;
            for k in k_lo..=k_hi {
                caps.push(Cap {
                    cx: p.x + k as f64 * l,
                    cy: p.y,
                    r,
                });
            }
        }
    }
    caps
}

/// Upper envelope over `[0, L]` of `caps[lo..hi]` (non-empty range), as pieces in x order.
fn envelope(caps: &[Cap], lo: usize, hi: usize, l: f64) -> Vec<Piece> {
    if hi - lo == 1 {
        let c = &caps[lo];
        let a = (c.cx - c.r).max(0.0);
        let b = (c.cx + c.r).min(l);
        let mut out = Vec::with_capacity(3);
        push(&mut out, 0.0, a, None);
        push(&mut out, a, b, Some(lo as u32));
        push(&mut out, b, l, None);
        return out;
    }
    let mid = lo + (hi - lo) / 2;
    let left = envelope(caps, lo, mid, l);
    let right = envelope(caps, mid, hi, l);
    merge(caps, &left, &right)
}

/// Append a piece, dropping empty ones and coalescing with an equal neighbour.
fn push(out: &mut Vec<Piece>, a: f64, b: f64, cap: Option<u32>) {
    if b <= a {
        return;
    }
    if let Some(last) = out.last_mut() {
        if last.cap == cap {
            last.b = b;
            return;
        }
    }
    out.push(Piece { a, b, cap });
}

/// Upper envelope of two envelopes covering `[0, L]`.
fn merge(caps: &[Cap], p: &[Piece], q: &[Piece]) -> Vec<Piece> {
    let mut out = Vec::with_capacity(p.len() + q.len());
    let (mut i, mut j) = (0, 0);
    let mut a = 0.0_f64;
    while i < p.len() && j < q.len() {
        let b = p[i].b.min(q[j].b);
        match (p[i].cap, q[j].cap) {
            (None, c) | (c, None) => push(&mut out, a, b, c),
            (Some(u), Some(v)) => upper_of_two(caps, u, v, a, b, &mut out),
        }
        a = b;
        if p[i].b <= b {
            i += 1;
        }
        if q[j].b <= b {
            j += 1;
        }
    }
    out
}

/// Upper envelope of caps `u` and `v` on `[a, b]`, where both span the whole interval.
fn upper_of_two(caps: &[Cap], u: u32, v: u32, a: f64, b: f64, out: &mut Vec<Piece>) {
    let (cu, cv) = (&caps[u as usize], &caps[v as usize]);
    let mut cuts = [a, b, b, b];
    let mut n = 1;
    for x in circle_crossings(cu, cv) {
        if x > a && x < b {
            cuts[n] = x;
            n += 1;
        }
    }
    cuts[n] = b;
    cuts[1..n].sort_by(f64::total_cmp);
    for k in 0..n {
        let (s, e) = (cuts[k], cuts[k + 1]);
        let m = 0.5 * (s + e);
        let top = if cv.height(m) > cu.height(m) { v } else { u };
        push(out, s, e, Some(top));
    }
}

/// Abscissae where the two full circles intersect (0, 1 or 2 values; NaN-free).
fn circle_crossings(c1: &Cap, c2: &Cap) -> impl Iterator<Item = f64> {
    let (dx, dy) = (c2.cx - c1.cx, c2.cy - c1.cy);
    let d2 = dx * dx + dy * dy;
    let d = d2.sqrt();
    let mut xs = [f64::NAN; 2];
    if d > 0.0 && d <= c1.r + c2.r && d >= (c1.r - c2.r).abs() {
        let along = (d2 + c1.r * c1.r - c2.r * c2.r) / (2.0 * d);
        let h = (c1.r * c1.r - along * along).max(0.0).sqrt();
        let (ux, uy) = (dx / d, dy / d);
        let px = c1.cx + along * ux;
        xs = [px - h * uy, px + h * uy];
    }
    xs.into_iter().filter(|x| x.is_finite())
}

/// The bulk window `[y0, y1]` (lengths) with `y0 = bottom_margin·d_max` and
/// `y1 = min_x H(x) − top_margin·d_max` (margins in units of the largest diameter `d_max`).
/// An empty or inverted window (`y1 ≤ y0`, including an empty packing) is an error.
pub fn bulk_window(
    particles: &[Particle],
    bx: PeriodicBox,
    bottom_margin: f64,
    top_margin: f64,
) -> Result<[f64; 2], AnalysisError> {
    let d_max = particles.iter().map(|p| p.diameter).fold(0.0, f64::max);
    let h_min = min_surface_height(particles, bx);
    let y0 = bottom_margin * d_max;
    let y1 = h_min - top_margin * d_max;
    if y1 > y0 {
        Ok([y0, y1])
    } else {
        Err(AnalysisError::EmptyWindow { y0, y1, h_min })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    use crate::analysis::tests::disc;

    /// Two unit-radius discs at x = 0.5 and 2 in a box of width 3 (1.5 apart both ways): the
    /// caps cross at x = 1.25 and 2.75, where H = 1 + sqrt(1 − 0.75²).
    #[test]
    fn two_caps_hand_case() {
        let ps = [disc(0.5, 1.0, 2.0), disc(2.0, 1.0, 2.0)];
        let bx = PeriodicBox::new(3.0);
        let want = 1.0 + (1.0f64 - 0.5625).sqrt();
        assert!((min_surface_height(&ps, bx) - want).abs() < 1e-14);
        assert!((surface_height(&ps, bx, 2.75) - want).abs() < 1e-14);
        let w = bulk_window(&ps, bx, 0.1, 0.1).unwrap();
        assert!((w[0] - 0.2).abs() < 1e-15 && (w[1] - (want - 0.2)).abs() < 1e-14);
        assert!(matches!(
            bulk_window(&ps, bx, 2.0, 2.0),
            Err(AnalysisError::EmptyWindow { .. })
        ));
    }

    /// A gap in the cover makes the minimum 0 (the floor shows through).
    #[test]
    fn uncovered_floor() {
        let ps = [disc(1.0, 0.5, 1.0), disc(3.0, 0.5, 1.0)];
        assert_eq!(min_surface_height(&ps, PeriodicBox::new(4.0)), 0.0);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The exact minimum lies below H sampled on a fine grid and just outside every cap's
        /// ends (where a gap in the cover narrower than the grid step shows the floor), and
        /// within the grid's resolution of the sampled minimum.
        #[test]
        fn exact_minimum_matches_sampling(
            width in 2.0f64..8.0,
            raw in prop::collection::vec((0.0f64..1.0, 0.0f64..4.0, 0.2f64..1.0), 1..60),
        ) {
            let bx = PeriodicBox::new(width);
            let ps: Vec<Particle> = raw.iter().map(|&(u, y, d)| disc(u * width, y + 0.5 * d, d)).collect();
            let exact = min_surface_height(&ps, bx);
            let n = 20_000;
            let ends = ps.iter().flat_map(|p| {
                let r = 0.5 * p.diameter + 1e-9;
                [p.x - r, p.x + r]
            });
            let sampled = (0..n)
                .map(|k| width * k as f64 / n as f64)
                .chain(ends)
                .map(|x| surface_height(&ps, bx, x.rem_euclid(width)))
                .fold(f64::INFINITY, f64::min);
            prop_assert!(exact <= sampled + 1e-12, "exact {} sampled {}", exact, sampled);
            // Near a cap's end H has unbounded slope: a grid step δ hides at most sqrt(2 r δ).
            let slack = (2.0 * 0.5 * width / n as f64).sqrt() + 1e-9;
            prop_assert!(sampled - exact <= slack, "exact {} sampled {}", exact, sampled);
        }
    }
}
