//! Radial functions around reference disc centres (SPEC §4): the pair correlation g(r) of
//! centres and the radial solid fraction ρ(r).
//!
//! Both use `K` equal bins `[k·Δ, (k+1)·Δ)` up to `R = K·Δ`. Every periodic image within `R`
//! counts (a box narrower than `2R` shows a disc, even the reference itself, more than once).
//!
//! ρ(r) is exact: the solid area inside the circle of radius `k·Δ` around a reference is the
//! sum of the disc–circle intersection areas (lenses) of all discs near it, the reference
//! included; the solid fraction of an annulus is the difference of two such areas over the
//! annulus area. Discs are assumed not to overlap.

use super::cells::CellList;
use super::reduce;
use crate::geometry::{Particle, PeriodicBox};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Equal radial bins: `count` bins of width `width` (length unit), covering `[0, count·width)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadialBins {
    /// Bin width Δ (length).
    pub width: f64,
    /// Number of bins K (the radial functions need K ≥ 1).
    pub count: usize,
}

impl RadialBins {
    /// Outer radius `K·Δ` of the last bin.
    pub fn max(&self) -> f64 {
        self.width * self.count as f64
    }

    /// Area `π((k+1)² − k²)Δ²` of annulus `k`.
    fn annulus_area(&self, k: usize) -> f64 {
        PI * (2 * k + 1) as f64 * self.width * self.width
    }
}

/// Area of the intersection of the circle of radius `rc` centred at the origin with a disc of
/// radius `a` whose centre is at distance `dist` (all lengths ≥ 0).
pub fn lens_area(rc: f64, a: f64, dist: f64) -> f64 {
    if dist >= rc + a {
        return 0.0;
    }
    if dist <= (rc - a).abs() {
        let m = rc.min(a);
        return PI * m * m;
    }
    let c1 = ((dist * dist + rc * rc - a * a) / (2.0 * dist * rc)).clamp(-1.0, 1.0);
    let c2 = ((dist * dist + a * a - rc * rc) / (2.0 * dist * a)).clamp(-1.0, 1.0);
    let k = (-dist + rc + a) * (dist + rc - a) * (dist - rc + a) * (dist + rc + a);
    rc * rc * c1.acos() + a * a * c2.acos() - 0.5 * k.max(0.0).sqrt()
}

/// The pair correlation `g(r_k)` per bin: the mean number of centres (other than the
/// reference's own, unshifted) in annulus `k` around the references, over `density · area_k`.
/// `density` is the number of centres per unit area of the bulk; `refs` is non-empty.
pub(crate) fn pair_correlation(
    particles: &[Particle],
    bx: PeriodicBox,
    cells: &CellList,
    refs: &[u32],
    bins: RadialBins,
    density: f64,
) -> Vec<f64> {
    let reach = bins.max();
    let counts = refs
        .par_iter()
        .fold(
            || vec![0u64; bins.count],
            |mut h, &i| {
                let p = &particles[i as usize];
                cells.for_each_within(bx.wrap(p.x), p.y, reach, |n| {
                    if n.index == i && n.shift == 0 {
                        return;
                    }
                    let k = (n.dist() / bins.width) as usize;
                    if k < bins.count {
                        h[k] += 1;
                    }
                });
                h
            },
        )
        .reduce(|| vec![0u64; bins.count], add_u64);
    let n_ref = refs.len() as f64;
    counts
        .iter()
        .enumerate()
        .map(|(k, &c)| c as f64 / (n_ref * density * bins.annulus_area(k)))
        .collect()
}

fn add_u64(mut a: Vec<u64>, b: Vec<u64>) -> Vec<u64> {
    a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
    a
}

fn add_f64(mut a: Vec<f64>, b: Vec<f64>) -> Vec<f64> {
    a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
    a
}

/// The radial solid fraction per bin: mean over the references of the exact solid area in
/// annulus `k` over its area. `r_max` is the largest disc radius (bounds the search);
/// `refs` is non-empty.
pub(crate) fn radial_solid_fraction(
    particles: &[Particle],
    bx: PeriodicBox,
    cells: &CellList,
    refs: &[u32],
    bins: RadialBins,
    r_max: f64,
) -> Vec<f64> {
    let k_max = bins.count;
    let outer = bins.max();
    // area[k] = Σ over references of the solid area inside radius k·Δ, k = 0..=K, kept as
    // lens areas of discs cut by circle k plus, in `full`, whole discs entering at circle k
    // (prefix-summed at the end).
    let (lens, full) = reduce::ordered(
        refs,
        |chunk| {
            let (mut lens, mut full) = (vec![0.0; k_max + 1], vec![0.0; k_max + 1]);
            for &i in chunk {
                let p = &particles[i as usize];
                cells.for_each_within(bx.wrap(p.x), p.y, outer + r_max, |n| {
                    let dist = n.dist();
                    let a = n.r;
                    if dist - a >= outer {
                        return;
                    }
                    // First circle holding the whole disc, first circle strictly cutting it.
                    let k_full = ((dist + a) / bins.width).ceil() as usize;
                    let k_cut = ((dist - a).max(0.0) / bins.width).floor() as usize + 1;
                    if k_full <= k_max {
                        full[k_full] += PI * a * a;
                    }
                    for (k, l) in lens
                        .iter_mut()
                        .enumerate()
                        .take(k_full.min(k_max + 1))
                        .skip(k_cut)
                    {
                        *l += lens_area(k as f64 * bins.width, a, dist);
                    }
                });
            }
            (lens, full)
        },
        |(l1, f1), (l2, f2)| (add_f64(l1, l2), add_f64(f1, f2)),
    );
    let mut whole = 0.0;
    let area: Vec<f64> = lens
        .iter()
        .zip(&full)
        .map(|(l, f)| {
            whole += f;
            l + whole
        })
        .collect();
    let n_ref = refs.len() as f64;
    (0..k_max)
        .map(|k| (area[k + 1] - area[k]) / (n_ref * bins.annulus_area(k)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two unit circles at unit distance overlap in 2π/3 − √3/2; containment and separation.
    #[test]
    fn lens_hand_cases() {
        let want = 2.0 * PI / 3.0 - 3f64.sqrt() / 2.0;
        assert!((lens_area(1.0, 1.0, 1.0) - want).abs() < 1e-14);
        assert_eq!(lens_area(1.0, 0.5, 2.0), 0.0);
        assert!((lens_area(2.0, 0.5, 1.0) - PI * 0.25).abs() < 1e-15);
        assert!((lens_area(0.3, 0.5, 0.1) - PI * 0.09).abs() < 1e-15);
        // Half-plane limit: a huge circle through the disc centre cuts it nearly in half.
        assert!((lens_area(1e4, 1.0, 1e4) - PI / 2.0).abs() < 1e-4);
    }

    /// One disc seen from a reference far off: the annuli it crosses add up to its area.
    #[test]
    fn annuli_add_up_to_the_disc() {
        let ps = [
            Particle {
                id: 0,
                x: 1.0,
                y: 5.0,
                diameter: 0.2,
                supports: [None, None],
            },
            Particle {
                id: 1,
                x: 3.37,
                y: 5.9,
                diameter: 1.3,
                supports: [None, None],
            },
        ];
        let bx = PeriodicBox::new(20.0);
        let cells = CellList::new(&ps, bx, 1.0);
        let bins = RadialBins {
            width: 0.05,
            count: 100,
        };
        let rho = radial_solid_fraction(&ps, bx, &cells, &[0], bins, 0.65);
        let solid: f64 = rho
            .iter()
            .enumerate()
            .map(|(k, r)| r * bins.annulus_area(k))
            .sum();
        assert!((solid - PI * (0.01 + 0.65 * 0.65)).abs() < 1e-12, "{solid}");
        assert!((rho[0] - 1.0).abs() < 1e-14 && (rho[1] - 1.0).abs() < 1e-14);
    }
}
