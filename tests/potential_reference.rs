//! Differential test of the potential-based protocol: the fast engine against a brute-force
//! reference that enumerates every candidate site (free floor stretches, every pair of discs and
//! periodic images), tests overlap against every disc, and decides reachability from above on
//! the full arrangement of dilated circles (boundary arcs joined at their crossings,
//! union-find; the component of the highest circle top is the unbounded face).
//!
//! Only the formulas that fix a site's coordinates bit for bit are shared (`pair_site`,
//! `floor_exclusion`, the floor union and draw); the search, freeness and reachability are not.

mod sample;

use polypack::deposit::circle::{floor_exclusion, is_stable, pair_site};
use polypack::deposit::floor::{canonical_pieces, circle_gaps, pick};
use polypack::deposit::potential::floor_tries;
use polypack::deposit::{Deposition, Protocol};
use polypack::geometry::{Disc, PeriodicBox, Support};
use polypack::psd::Spacing;
use polypack::rng::{self, PackRng};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

struct Brute {
    width: f64,
    tol: f64,
    /// The engine's floor draws tried before it enumerates the floor.
    floor_tries: usize,
    discs: Vec<Disc>,
}

struct Uf(Vec<usize>);

impl Uf {
    fn find(&mut self, i: usize) -> usize {
        let mut i = i;
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }
    fn union(&mut self, a: usize, b: usize) {
        let (a, b) = (self.find(a), self.find(b));
        self.0[a] = b;
    }
}

/// A crossing of circle `i` at angle `th` with circle `other` (its angle there) or the floor.
type Vertex = (usize, f64, Option<(usize, f64)>);

/// The arrangement of dilated circles and the floor line at one radius.
struct Arrangement {
    angles: Vec<Vec<f64>>,
    arc_base: Vec<usize>,
    floor_xs: Vec<f64>,
    floor_base: usize,
    uf: Uf,
    boundary: Vec<bool>,
    outer: Option<usize>,
}

impl Brute {
    fn images(&self, x: f64, l: &Disc) -> [f64; 3] {
        let d = PeriodicBox::new(self.width).dx(x, l.x);
        [x + d - self.width, x + d, x + d + self.width]
    }

    /// Strictly inside some dilated disc other than the image `skip` (disc, centre x), or
    /// below the floor line.
    fn covered(&self, p: [f64; 2], r: f64, skip: Option<(usize, f64)>) -> bool {
        if p[1] < r - 1e-12 {
            return true;
        }
        self.discs.iter().enumerate().any(|(i, l)| {
            let big = l.r + r;
            self.images(p[0], l).iter().any(|&x| {
                let (dx, dy) = (x - p[0], l.y - p[1]);
                let d2 = dx * dx + dy * dy;
                let own = skip.is_some_and(|(s, cx)| s == i && (x - cx).abs() < 1e-9);
                !own && d2 < big * big * (1.0 - 1e-12)
            })
        })
    }

    fn arrangement(&self, r: f64) -> Arrangement {
        let n = self.discs.len();
        let mut vertices: Vec<Vertex> = Vec::new();
        let mut floor_xs = Vec::new();
        for i in 0..n {
            let a = self.discs[i];
            let ra = a.r + r;
            for j in i..n {
                let b = self.discs[j];
                let rb = b.r + r;
                for bx in self.images(a.x, &b) {
                    let (dx, dy) = (bx - a.x, b.y - a.y);
                    let d = dx.hypot(dy);
                    if (i == j && d < 1e-9) || d >= ra + rb || d <= (ra - rb).abs() {
                        continue;
                    }
                    if i == j && bx < a.x {
                        continue;
                    }
                    let phi = dy.atan2(dx);
                    let alpha = ((d * d + ra * ra - rb * rb) / (2.0 * d * ra))
                        .clamp(-1.0, 1.0)
                        .acos();
                    for s in [1.0, -1.0] {
                        let th = phi + s * alpha;
                        let q = [a.x + ra * th.cos(), a.y + ra * th.sin()];
                        let tj = (q[1] - b.y).atan2(q[0] - bx);
                        vertices.push((i, th.rem_euclid(TAU), Some((j, tj.rem_euclid(TAU)))));
                    }
                }
            }
            let s = (r - a.y) / ra;
            if s > -1.0 && s < 1.0 {
                for th in [s.asin(), PI - s.asin()] {
                    vertices.push((i, th.rem_euclid(TAU), None));
                    floor_xs.push((a.x + ra * th.cos()).rem_euclid(self.width));
                }
            }
        }
        let mut angles: Vec<Vec<f64>> = vec![Vec::new(); n];
        for &(i, th, other) in &vertices {
            angles[i].push(th);
            if let Some((j, tj)) = other {
                angles[j].push(tj);
            }
        }
        for a in angles.iter_mut() {
            a.sort_by(f64::total_cmp);
        }
        floor_xs.sort_by(f64::total_cmp);
        let mut arc_base = Vec::with_capacity(n);
        let mut total = 0;
        for a in &angles {
            arc_base.push(total);
            total += a.len().max(1);
        }
        let floor_base = total;
        total += floor_xs.len().max(1);
        let mut boundary = vec![false; total];
        for i in 0..n {
            let a = self.discs[i];
            let ra = a.r + r;
            let ang = &angles[i];
            for k in 0..ang.len().max(1) {
                let (t0, t1) = if ang.is_empty() {
                    (0.0, TAU)
                } else {
                    let t1 = if k + 1 < ang.len() {
                        ang[k + 1]
                    } else {
                        ang[0] + TAU
                    };
                    (ang[k], t1)
                };
                let tm = 0.5 * (t0 + t1);
                let q = [a.x + ra * tm.cos(), a.y + ra * tm.sin()];
                boundary[arc_base[i] + k] = t1 > t0 && !self.covered(q, r, Some((i, a.x)));
            }
        }
        for k in 0..floor_xs.len().max(1) {
            let (x0, x1) = if floor_xs.is_empty() {
                (0.0, self.width)
            } else {
                let x1 = if k + 1 < floor_xs.len() {
                    floor_xs[k + 1]
                } else {
                    floor_xs[0] + self.width
                };
                (floor_xs[k], x1)
            };
            boundary[floor_base + k] = x1 > x0 && !self.covered([0.5 * (x0 + x1), r], r, None);
        }
        let mut arr = Arrangement {
            angles,
            arc_base,
            floor_xs,
            floor_base,
            uf: Uf((0..total).collect()),
            boundary,
            outer: None,
        };
        for &(i, th, other) in &vertices {
            let mut incident = vec![arr.arc_before(i, th), arr.arc_after(i, th)];
            match other {
                Some((j, tj)) => {
                    incident.push(arr.arc_before(j, tj));
                    incident.push(arr.arc_after(j, tj));
                }
                None => {
                    let x =
                        (self.discs[i].x + (self.discs[i].r + r) * th.cos()).rem_euclid(self.width);
                    incident.push(arr.floor_before(x));
                    incident.push(arr.floor_after(x));
                }
            }
            let b: Vec<usize> = incident.into_iter().filter(|&a| arr.boundary[a]).collect();
            for w in b.windows(2) {
                arr.uf.union(w[0], w[1]);
            }
        }
        let top = (0..n).max_by(|&a, &b| {
            (self.discs[a].y + self.discs[a].r).total_cmp(&(self.discs[b].y + self.discs[b].r))
        });
        if let Some(t) = top {
            let a = arr.arc_containing(t, FRAC_PI_2);
            arr.outer = Some(arr.uf.find(a));
        }
        arr
    }
}

impl Arrangement {
    fn position(list: &[f64], v: f64) -> usize {
        list.iter()
            .enumerate()
            .min_by(|a, b| (a.1 - v).abs().total_cmp(&(b.1 - v).abs()))
            .map_or(0, |p| p.0)
    }
    fn arc_after(&self, i: usize, th: f64) -> usize {
        self.arc_base[i] + Self::position(&self.angles[i], th)
    }
    fn arc_before(&self, i: usize, th: f64) -> usize {
        let n = self.angles[i].len();
        self.arc_base[i] + (Self::position(&self.angles[i], th) + n - 1) % n
    }
    fn floor_after(&self, x: f64) -> usize {
        self.floor_base + Self::position(&self.floor_xs, x)
    }
    fn floor_before(&self, x: f64) -> usize {
        let n = self.floor_xs.len();
        self.floor_base + (Self::position(&self.floor_xs, x) + n - 1) % n
    }
    fn arc_containing(&self, i: usize, th: f64) -> usize {
        let ang = &self.angles[i];
        if ang.is_empty() {
            return self.arc_base[i];
        }
        let th = th.rem_euclid(TAU);
        let k = ang.iter().rposition(|&a| a <= th).unwrap_or(ang.len() - 1);
        self.arc_base[i] + k
    }
    fn floor_containing(&self, x: f64) -> usize {
        if self.floor_xs.is_empty() {
            return self.floor_base;
        }
        let k = self
            .floor_xs
            .iter()
            .rposition(|&a| a <= x)
            .unwrap_or(self.floor_xs.len() - 1);
        self.floor_base + k
    }
    fn is_outer(&mut self, part: usize) -> bool {
        match self.outer {
            None => true,
            Some(o) => self.boundary[part] && self.uf.find(part) == o,
        }
    }
}

impl Brute {
    /// The brute-force site: `None` when no site exists, else the centre and the supporting
    /// pair (`None` for the floor).
    #[allow(clippy::type_complexity)]
    fn place(&mut self, r: f64, rng: &mut PackRng) -> Option<([f64; 2], Option<(usize, usize)>)> {
        let bx = PeriodicBox::new(self.width);
        let mut arr = self.arrangement(r);
        let mut covered = Vec::new();
        for l in &self.discs {
            if let Some(w) = floor_exclusion(*l, r) {
                covered.push((l.x - w, 2.0 * w));
            }
        }
        let gaps: Vec<(f64, f64)> = circle_gaps(&mut covered, self.width)
            .into_iter()
            .filter(|&(a, b)| {
                let part = arr.floor_containing((0.5 * (a + b)).rem_euclid(self.width));
                b > a && arr.is_outer(part)
            })
            .collect();
        let pieces = canonical_pieces(&gaps, self.width);
        if !pieces.is_empty() {
            // The engine's draw: a few abscissae uniform over the box, the first free and
            // reachable one taken, else one drawn by length over the free reachable floor.
            for _ in 0..self.floor_tries {
                let x = rng::uniform(rng) * self.width;
                let free = self.discs.iter().all(|l| {
                    floor_exclusion(*l, r).is_none_or(|w| {
                        [-1.0, 0.0, 1.0].iter().all(|&k| {
                            let c = l.x + k * self.width;
                            c + w < x || c - w > x
                        })
                    })
                });
                if free && arr.is_outer(arr.floor_containing(x.rem_euclid(self.width))) {
                    return Some(([bx.wrap(x), r], None));
                }
            }
            let x = pick(&pieces, rng::uniform(rng)).unwrap();
            return Some(([bx.wrap(x), r], None));
        }
        let mut best: Option<([f64; 2], (usize, usize))> = None;
        let n = self.discs.len();
        for j in 0..n {
            for k in j..n {
                for shift in -1i32..=1 {
                    if j == k && shift != 1 {
                        continue;
                    }
                    let a = self.discs[j];
                    let mut b = self.discs[k];
                    b.x += shift as f64 * self.width;
                    let Some(p) = pair_site(a, b, r) else {
                        continue;
                    };
                    if !is_stable(p, a, b) || p[1] < r - self.tol {
                        continue;
                    }
                    let overlaps = self.discs.iter().any(|l| {
                        let big = l.r + r - self.tol;
                        self.images(p[0], l)
                            .iter()
                            .any(|&x| (x - p[0]).powi(2) + (l.y - p[1]).powi(2) < big * big)
                    });
                    if overlaps {
                        continue;
                    }
                    let (right, rd) = if a.x > b.x { (j, a) } else { (k, b) };
                    let th = (p[1] - rd.y).atan2(p[0] - rd.x) - 1e-7;
                    let arc = arr.arc_containing(right, th);
                    if !arr.is_outer(arc) {
                        continue;
                    }
                    let better = best.is_none_or(|(s, _)| {
                        p[1] < s[1] || (p[1] == s[1] && bx.wrap(p[0]) < bx.wrap(s[0]))
                    });
                    if better {
                        best = Some((p, (j, k)));
                    }
                }
            }
        }
        best.map(|(p, pair)| ([bx.wrap(p[0]), p[1]], Some(pair)))
    }
}

fn compare(span: f64, a: f64, b: f64, n: usize, width: f64, seed: u64) {
    compare_spaced(Spacing::Linear, span, a, b, n, width, seed);
}

/// Both engines on the same seeded sample, disc by disc; returns how many discs were placed
/// (fewer than `n` when both found no site for the next one).
fn compare_spaced(
    spacing: Spacing,
    span: f64,
    a: f64,
    b: f64,
    n: usize,
    width: f64,
    seed: u64,
) -> usize {
    let (d, rng_fast) = sample::diameters(span, a, b, spacing, n, seed).unwrap();
    let mut rng_brute = rng_fast.clone();
    let d_min = d.iter().copied().fold(f64::INFINITY, f64::min);
    let d_max = d.iter().copied().fold(0.0, f64::max);
    let mut brute = Brute {
        width,
        tol: 1e-9 * d_min,
        floor_tries: floor_tries(width, 0.5 * d_max),
        discs: Vec::new(),
    };
    let fast = Deposition::with_diameters(Protocol::Potential, width, d.clone(), rng_fast);
    for (i, p) in fast.enumerate() {
        let r = 0.5 * d[i];
        let brute_site = brute.place(r, &mut rng_brute);
        let (p, (q, pair)) = match (p, brute_site) {
            (Ok(p), Some(b)) => (p, b),
            (Err(_), None) => return i,
            (p, b) => panic!("span {span} a {a} b {b:?} width {width} seed {seed}: disc {i}: fast {p:?}, brute {b:?}"),
        };
        assert!(
            p.x == q[0] && p.y == q[1],
            "span {span} a {a} b {b} width {width} seed {seed}: disc {i} (d = {}) \
             fast ({}, {}) {:?} vs brute ({}, {}) {:?}",
            d[i],
            p.x,
            p.y,
            p.supports,
            q[0],
            q[1],
            pair
        );
        let expect = match pair {
            None => [Some(Support::Floor), None],
            Some((j, k)) => [Some(Support::Disc(j as u32)), Some(Support::Disc(k as u32))],
        };
        assert_eq!(p.supports, expect, "disc {i}");
        brute.discs.push(Disc {
            x: q[0],
            y: q[1],
            r,
        });
    }
    d.len()
}

/// The shape of a case the property test drew (large-favouring, s ≈ 0.97, a 7.5 d_max box),
/// with a seed found by trying seeds 0–399 (16, 79, 177, 251 and 350 end early): under the
/// SPEC's strict stability rule disc 38 has no stable, free, reachable site, and the brute
/// force agrees with the engine on every disc before it and on that.
#[test]
fn no_site_agrees_with_brute_force() {
    let placed = compare_spaced(
        Spacing::Geometric,
        0.9656947933300835,
        3.370928686049872,
        0.6333622859275602,
        120,
        7.472073571523583,
        350,
    );
    assert_eq!(placed, 38);
}

#[test]
fn monodisperse_matches_brute_force() {
    for seed in 0..4 {
        compare(0.0, 1.0, 1.0, 120, 6.0, seed);
    }
}

#[test]
fn polydisperse_matches_brute_force() {
    let cases = [
        (0.2, 1.0, 1.0),
        (0.5, 1.0, 1.0),
        (0.8, 1.0, 3.0),
        (0.97, 1.0, 1.0),
        (0.6, 3.0, 1.0),
        (0.9, 2.0, 4.0),
        (0.97, 4.0, 2.0),
        (0.4, 0.5, 0.5),
    ];
    let mut seed = 100;
    for &(s, a, b) in &cases {
        for (n, width) in [
            (150, 4.0),
            (250, 7.0),
            (300, 10.0),
            (80, 2.0),
            (200, 5.5),
            (180, 8.0),
        ] {
            seed += 1;
            compare(s, a, b, n, width, seed);
        }
    }
}
