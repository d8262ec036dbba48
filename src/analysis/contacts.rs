//! Disc–disc contacts of a packing (SPEC §4): pairs whose gap
//! `|c_i − c_j| − r_i − r_j` is at most `tolerance·min(d_i, d_j)` (minimum image in x), found
//! with the cell list in O(N). Floor contacts are not contacts here.
//!
//! Each pair is searched from its larger disc only (ties: from the lower index), so a query
//! reaches `2 r_i (1 + tolerance)` at most and small discs never scan the neighbourhood of the
//! largest one. In a box narrower than `2 (r_i + r_j)` two discs can touch through two
//! different images; each such touching is a separate contact.

use super::cells::CellList;
use crate::geometry::{Particle, PeriodicBox};
use rayon::prelude::*;

/// One contact between two discs, `i` and `j` being indices into the slice the contacts were
/// found in, `(dx, dy)` the branch vector from the centre of `i` to the touching image of the
/// centre of `j` (length unit of the packing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Index of the first disc.
    pub i: u32,
    /// Index of the second disc.
    pub j: u32,
    /// x component of the branch vector from `i` to `j` (minimum image, or the touching image).
    pub dx: f64,
    /// y component of the branch vector from `i` to `j`.
    pub dy: f64,
}

impl Contact {
    /// Centre distance `|c_j − c_i|` (the branch length).
    pub fn length(&self) -> f64 {
        self.dx.hypot(self.dy)
    }

    /// Orientation of the contact normal in `[0, π)` radians from the x axis (a normal and
    /// its opposite are the same direction).
    pub fn angle(&self) -> f64 {
        let t = self.dy.atan2(self.dx).rem_euclid(std::f64::consts::PI);
        if t >= std::f64::consts::PI {
            0.0
        } else {
            t
        }
    }
}

/// Every contact of `particles` in the periodic box `bx`, each pair (and touching image)
/// once: gap `≤ tolerance·min(d_i, d_j)` (`tolerance` dimensionless, SPEC default 1e−6).
/// Discs must have finite centres and positive diameters below `L`. The order of the
/// returned list is deterministic (by searching disc, then cell order).
pub fn find_contacts(particles: &[Particle], bx: PeriodicBox, tolerance: f64) -> Vec<Contact> {
    contacts_with(
        particles,
        bx,
        &CellList::for_packing(particles, bx),
        tolerance,
    )
}

/// [`find_contacts`] with a cell list already built over `particles` (any cell size works;
/// [`CellList::for_packing`] is the efficient one).
pub(crate) fn contacts_with(
    particles: &[Particle],
    bx: PeriodicBox,
    cells: &CellList,
    tolerance: f64,
) -> Vec<Contact> {
    particles
        .par_iter()
        .enumerate()
        .flat_map_iter(|(i, p)| {
            let ri = 0.5 * p.diameter;
            let mut found = Vec::new();
            cells.for_each_within(bx.wrap(p.x), p.y, 2.0 * ri * (1.0 + tolerance), |n| {
                let j = n.index as usize;
                let smaller = n.r < ri || (n.r == ri && j > i);
                if j == i || !smaller {
                    return;
                }
                let gap = n.dist() - ri - n.r;
                if gap <= tolerance * 2.0 * n.r {
                    found.push(Contact {
                        i: i as u32,
                        j: n.index,
                        dx: n.dx,
                        dy: n.dy,
                    });
                }
            });
            found
        })
        .collect()
}

/// Number of contacts of every disc (same indexing as the slice the contacts were found in,
/// of length `n`).
pub fn contact_counts(contacts: &[Contact], n: usize) -> Vec<u32> {
    let mut counts = vec![0u32; n];
    for c in contacts {
        counts[c.i as usize] += 1;
        counts[c.j as usize] += 1;
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    use crate::analysis::tests::disc;

    /// All contacts by checking every pair and both images: `(min, max, dx·sign)` keys.
    fn brute_force(ps: &[Particle], bx: PeriodicBox, tol: f64) -> Vec<(u32, u32, i64, i64)> {
        let mut out = Vec::new();
        for i in 0..ps.len() {
            for j in i + 1..ps.len() {
                let (a, b) = (&ps[i], &ps[j]);
                for k in -2i64..=2 {
                    let dx = b.x + k as f64 * bx.width - a.x;
                    let dy = b.y - a.y;
                    let gap = dx.hypot(dy) - 0.5 * (a.diameter + b.diameter);
                    if gap <= tol * a.diameter.min(b.diameter) {
                        out.push(key(i as u32, j as u32, dx, dy));
                    }
                }
            }
        }
        out.sort();
        out
    }

    /// A pair key independent of which disc was searched from (branch from lower index,
    /// rounded to 1e−9).
    fn key(i: u32, j: u32, dx: f64, dy: f64) -> (u32, u32, i64, i64) {
        let (a, b, s) = if i < j { (i, j, 1.0) } else { (j, i, -1.0) };
        (
            a,
            b,
            (s * dx * 1e9).round() as i64,
            (s * dy * 1e9).round() as i64,
        )
    }

    fn sorted_keys(c: &[Contact]) -> Vec<(u32, u32, i64, i64)> {
        let mut v: Vec<_> = c.iter().map(|c| key(c.i, c.j, c.dx, c.dy)).collect();
        v.sort();
        v
    }

    /// Three unit discs in a row across the periodic boundary of a box of width 3: each
    /// touches both others, the pair (0, 2) through x = 0 / L.
    #[test]
    fn periodic_contact_across_boundary() {
        let bx = PeriodicBox::new(3.0);
        let ps = [
            disc(0.25, 0.5, 1.0),
            disc(1.25, 0.5, 1.0),
            disc(2.25, 0.5, 1.0),
        ];
        let c = find_contacts(&ps, bx, 1e-6);
        assert_eq!(c.len(), 3);
        let wrap = c
            .iter()
            .find(|c| (c.i.min(c.j), c.i.max(c.j)) == (0, 2))
            .expect("contact through the boundary");
        assert!((wrap.dx.abs() - 1.0).abs() < 1e-12 && wrap.dy == 0.0);
        assert_eq!(contact_counts(&c, 3), vec![2, 2, 2]);
    }

    /// The tolerance is relative to the smaller diameter: a gap of 0.9e−6·d_small counts,
    /// 1.1e−6·d_small does not, whatever the larger disc.
    #[test]
    fn tolerance_relative_to_smaller_disc() {
        let bx = PeriodicBox::new(20.0);
        for (gap, want) in [(0.9e-7, 1), (1.1e-7, 0)] {
            let ps = [disc(5.0, 1.0, 2.0), disc(5.0 + 1.05 + gap, 1.0, 0.1)];
            assert_eq!(find_contacts(&ps, bx, 1e-6).len(), want, "gap {gap}");
        }
    }

    #[test]
    fn angle_in_half_open_interval() {
        let c = |dx, dy| Contact { i: 0, j: 1, dx, dy };
        assert_eq!(c(1.0, 0.0).angle(), 0.0);
        assert_eq!(c(-1.0, 0.0).angle(), 0.0);
        assert!((c(0.0, -1.0).angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((c(-1.0, 1.0).angle() - 0.75 * std::f64::consts::PI).abs() < 1e-15);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Cell-list contacts equal brute force on random polydisperse configurations, with
        /// discs snapped into contact so that contacts exist (and narrow boxes where the
        /// search reach exceeds L/2).
        #[test]
        fn cell_list_matches_brute_force(
            width in 2.2f64..12.0,
            raw in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.05f64..1.0, 0usize..1000), 1..120),
        ) {
            let bx = PeriodicBox::new(width);
            let mut ps: Vec<Particle> = Vec::new();
            for (u, v, d, partner) in raw {
                let mut p = disc(u * width, 0.5 + v * 6.0, d);
                if !ps.is_empty() && partner % 2 == 0 {
                    // Place it exactly touching an earlier disc, at an angle given by u.
                    let q = ps[partner % ps.len()];
                    let a = u * std::f64::consts::TAU;
                    let l = 0.5 * (d + q.diameter);
                    p.x = bx.wrap(q.x + l * a.cos());
                    p.y = q.y + l * a.sin();
                }
                ps.push(p);
            }
            let got = sorted_keys(&find_contacts(&ps, bx, 1e-6));
            prop_assert_eq!(got, brute_force(&ps, bx, 1e-6));
        }
    }
}
