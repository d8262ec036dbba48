//! Floor points known to be reachable from above, remembered between placements of the
//! potential-based protocol's floor phase.
//!
//! A floor point `x` found reachable for a disc of radius `r` stays reachable for every radius
//! `r' ≤ r` (free space only grows as `r` shrinks, and `x` stays on the free floor) until a new
//! disc comes close to the path that proved it: a free vertical ray above `x`, or a boundary walk
//! from `x` to such a ray. Each proof is kept with the abscissa range `[x0, x1]` of its path; a
//! new disc of radius `r_n` voids it when its centre lies within `r_n + r` of that range (the
//! region is taken to extend from the floor to `y → +∞`, so the test is on x only). Removing
//! discs from the front never voids one: it does not change the unbounded face.

/// The radius of a voided proof left in place ([`FloorReach::disc_added`]): no disc is that
/// small, so it answers no sweep.
const VOIDED: f64 = f64::NEG_INFINITY;

#[derive(Clone, Copy, Debug)]
struct Proof {
    /// Largest radius the point is known reachable for ([`VOIDED`] when voided).
    r: f64,
    /// Abscissa range of the proof's path (unwrapped frame, `x0 ≤ x1`).
    x0: f64,
    x1: f64,
}

/// The remembered reachable floor points of one bed (box width `width`).
#[derive(Debug)]
pub struct FloorReach {
    width: f64,
    /// Keyed by the bits of the canonical abscissa in `[0, L)` (order-preserving for x ≥ 0),
    /// sorted by key: a sweep reads them in order from one array (they are found far less
    /// often than asked about). Voided proofs stay in place until they are half of it.
    points: Vec<(u64, Proof)>,
    /// How many of `points` are voided.
    voided: usize,
    /// Scratch list of the points an insertion adds.
    fresh: Vec<(u64, Proof)>,
    /// Upper bound, over the points held, of how far (in x) from its point a proof's voiding
    /// region reaches before the new disc's radius is added: `max(x − x0, x1 − x, 0) + r`.
    reach: f64,
}

impl FloorReach {
    /// Nothing known, box width `width` (> 0).
    pub fn new(width: f64) -> Self {
        Self {
            width,
            points: Vec::new(),
            voided: 0,
            fresh: Vec::new(),
            reach: 0.0,
        }
    }

    /// Which floor stretches hold a point known reachable for radius `r`, asked from left to
    /// right ([`Sweep::known`]): one pass over the points for all of a floor's stretches
    /// instead of one search per stretch.
    pub fn sweep(&self, r: f64) -> Sweep<'_> {
        Sweep {
            reach: self,
            r,
            next: 0,
        }
    }

    /// Whether some point of the one stretch `[a, b]` (`a` in `[0, L)`, `b ≤ a + L`) is known
    /// reachable for radius `r` ([`Sweep::known`], from the first point at or right of `a`).
    pub fn known(&self, a: f64, b: f64, r: f64) -> bool {
        let lo = a.max(0.0).to_bits();
        Sweep {
            reach: self,
            r,
            next: self.points.partition_point(|e| e.0 < lo),
        }
        .known(a, b)
    }

    /// Remember that the floor points `x` of `proofs`, given as `(x, x0, x1)`, are reachable for
    /// radius `r`, each proved by a path spanning abscissae `[x0, x1]` (same frame as `x`). A
    /// point already held keeps its proof unless `r` is larger; of equal points in `proofs`,
    /// the first counts. The new points go in by one pass from the back, so each held point
    /// moves once, not once per new point before it.
    pub fn insert_all(&mut self, r: f64, proofs: impl IntoIterator<Item = (f64, f64, f64)>) {
        let mut new = std::mem::take(&mut self.fresh);
        new.clear();
        for (x, x0, x1) in proofs {
            self.reach = self.reach.max((x - x0).max(x1 - x).max(0.0) + r);
            let x = crate::geometry::rem_period(x, self.width);
            new.push((x.to_bits(), Proof { r, x0, x1 }));
        }
        new.sort_by_key(|e| e.0);
        new.dedup_by_key(|e| e.0);
        new.retain(
            |&(k, p)| match self.points.binary_search_by_key(&k, |e| e.0) {
                Ok(i) => {
                    let held = &mut self.points[i].1;
                    if r > held.r {
                        if held.r == VOIDED {
                            self.voided -= 1;
                        }
                        *held = p;
                    }
                    false
                }
                Err(_) => true,
            },
        );
        // The array grows by the new points' count (their copies are overwritten). Held points
        // from `end` on are in their places; the j-th new point goes after the held points
        // below it and the j new points before it.
        let mut end = self.points.len();
        self.points.extend_from_slice(&new);
        for (j, &e) in new.iter().enumerate().rev() {
            let at = self.points[..end].partition_point(|h| h.0 < e.0);
            self.points.copy_within(at..end, at + j + 1);
            self.points[at + j] = e;
            end = at;
        }
        self.fresh = new;
    }

    /// A disc of radius `r_n` was placed at abscissa `x_n`: forget every proof it may void.
    ///
    /// Only the points within `reach + r_n` of `x_n` (periodic distance) can be voided: an
    /// image `x'` of `x_n` in `[x0 − m, x1 + m]`, `m = r_n + r`, lies within
    /// `max(x − x0, x1 − x, 0) + m` of the point `x`. So only the keys in that window are
    /// tested (with a slack far above rounding), unless it spans the box.
    pub fn disc_added(&mut self, x_n: f64, r_n: f64) {
        let w = self.width;
        let voids = |p: &Proof| {
            let m = r_n + p.r;
            let lo = p.x0 - m;
            let image = lo + crate::geometry::rem_period(x_n - lo, w);
            image <= p.x1 + m
        };
        let h = self.reach + r_n + 1e-9 * w;
        if 2.0 * h >= w {
            self.points.retain(|(_, p)| p.r != VOIDED && !voids(p));
            self.voided = 0;
            return;
        }
        let c = crate::geometry::rem_period(x_n, w);
        let (lo, hi) = (c - h, c + h);
        // The window inside the box, and its parts wrapped from either side (empty unless the
        // window crosses that edge; disjoint, as the window is narrower than the box).
        let windows = [(lo.max(0.0), hi.min(w)), (lo + w, w), (0.0, hi - w)];
        for (a, b) in windows {
            if a <= b {
                let (ka, kb) = ((a + 0.0).to_bits(), b.to_bits());
                let from = self.points.partition_point(|e| e.0 < ka);
                for (k, p) in &mut self.points[from..] {
                    if *k > kb {
                        break;
                    }
                    if p.r != VOIDED && voids(p) {
                        p.r = VOIDED;
                        self.voided += 1;
                    }
                }
            }
        }
        if 2 * self.voided > self.points.len() {
            self.points.retain(|(_, p)| p.r != VOIDED);
            self.voided = 0;
        }
    }

    /// Whether some floor point is known reachable (for some radius, hence for the smallest):
    /// it is free too, as a disc covering it would lie near its proof's path.
    pub fn holds_any(&self) -> bool {
        self.points.len() > self.voided
    }

    /// Forget everything (the floor phase is over).
    pub fn clear(&mut self) {
        self.points.clear();
        self.voided = 0;
        self.reach = 0.0;
    }
}

/// Known reachable floor points for one radius, asked about disjoint floor stretches in order
/// of their start ([`FloorReach::sweep`]).
pub struct Sweep<'a> {
    reach: &'a FloorReach,
    r: f64,
    /// Index of the first point at or right of the last stretch asked.
    next: usize,
}

impl Sweep<'_> {
    /// Whether some point of `[a, b]` (`a` in `[0, L)`, `b ≤ a + L`, `a` beyond every earlier
    /// stretch asked) is known reachable for the sweep's radius.
    pub fn known(&mut self, a: f64, b: f64) -> bool {
        let (w, r) = (self.reach.width, self.r);
        let (lo, hi) = (a.max(0.0).to_bits(), b.min(w).to_bits());
        let points = &self.reach.points;
        while points.get(self.next).is_some_and(|e| e.0 < lo) {
            self.next += 1;
        }
        let mut hit = false;
        while let Some((k, p)) = points.get(self.next) {
            if *k > hi {
                break;
            }
            self.next += 1;
            if p.r >= r {
                hit = true;
                break;
            }
        }
        // Only the stretch across the periodic edge reaches back to the points from 0.
        hit || (b > w && {
            let end = (b - w).to_bits();
            points
                .iter()
                .take_while(|e| e.0 <= end)
                .any(|(_, p)| p.r >= r)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    impl FloorReach {
        /// One proof remembered alone.
        fn insert(&mut self, x: f64, r: f64, x0: f64, x1: f64) {
            self.insert_all(r, [(x, x0, x1)]);
        }

        /// One stretch asked alone.
        fn sweep_known(&self, a: f64, b: f64, r: f64) -> bool {
            self.sweep(r).known(a, b)
        }

        /// The points, as (key, radius, path range), in key order.
        fn held(&self) -> Vec<(u64, f64, f64, f64)> {
            self.points
                .iter()
                .filter(|e| e.1.r != VOIDED)
                .map(|&(k, p)| (k, p.r, p.x0, p.x1))
                .collect()
        }
    }

    /// Reference of [`FloorReach::disc_added`]: every point tested.
    fn voided_by_scan(points: &mut Vec<(u64, f64, f64, f64)>, w: f64, x_n: f64, r_n: f64) {
        points.retain(|&(_, r, x0, x1)| {
            let m = r_n + r;
            let images = ((x0 - m - x_n) / w).ceil() as i64..=((x1 + m - x_n) / w).floor() as i64;
            images.is_empty()
        });
    }

    proptest! {
        /// A new disc voids exactly the proofs whose path range, widened by both radii, holds
        /// one of its images, as a test of every point says (paths up to a box wide, either
        /// side of their point, across the periodic edge); points found again between discs,
        /// some where a voided one was, are held as a fresh map would hold them, and a sweep
        /// sees exactly the points held.
        #[test]
        fn disc_added_voids_as_a_scan_of_every_point(
            proofs in proptest::collection::vec(
                (0.0..10.0f64, 0.05..0.5f64, 0.0..4.0f64, 0.0..4.0f64, 0u8..4), 0..40),
            discs in proptest::collection::vec((-12.0..22.0f64, 0.05..0.6f64), 1..12),
            again in proptest::collection::vec((0usize..40, 0.05..0.5f64), 0..12),
        ) {
            let w = 10.0;
            let mut f = FloorReach::new(w);
            for (x, r, left, right, kind) in proofs {
                // Mostly short paths (as on the floor), some long, some a bare ray.
                let (left, right) = match kind {
                    0 => (0.0, 0.0),
                    1 => (left, right),
                    _ => (0.1 * left, 0.1 * right),
                };
                f.insert(x, r, x - left, x + right);
            }
            let xs: Vec<f64> = f.held().iter().map(|p| f64::from_bits(p.0)).collect();
            let mut reference = f.held();
            for (i, (x_n, r_n)) in discs.into_iter().enumerate() {
                f.disc_added(x_n, r_n);
                voided_by_scan(&mut reference, w, x_n, r_n);
                prop_assert_eq!(f.held(), reference.clone(), "disc at {} of radius {}", x_n, r_n);
                if let (Some(&(which, r)), false) = (again.get(i), xs.is_empty()) {
                    let x = xs[which % xs.len()];
                    f.insert(x, r, x, x);
                    let k = x.to_bits();
                    match reference.binary_search_by_key(&k, |p| p.0) {
                        Ok(j) if r > reference[j].1 => reference[j] = (k, r, x, x),
                        Ok(_) => {}
                        Err(j) => reference.insert(j, (k, r, x, x)),
                    }
                    prop_assert_eq!(f.held(), reference.clone(), "found again at {}", x);
                }
                let known = reference.iter().any(|p| p.1 >= 0.25);
                prop_assert_eq!(f.sweep(0.25).known(0.0, w), known);
            }
        }

        /// A batch of proofs is held as inserting them one after another into a map would
        /// hold it: new points in key order, a held point replaced only by a larger radius,
        /// the first of equal new points counting (some new points equal held ones or each
        /// other, some held ones are voided first).
        #[test]
        fn insert_all_is_one_insert_after_another(
            held in proptest::collection::vec((0u32..60, 0.05..0.5f64), 0..30),
            void_at in proptest::option::of(0.0..10.0f64),
            batches in proptest::collection::vec(
                (0.05..0.5f64, proptest::collection::vec((0u32..60, 0.0..0.3f64), 0..12)),
                1..5),
        ) {
            let w = 10.0;
            let grid = |i: u32| f64::from(i) * w / 60.0;
            let mut f = FloorReach::new(w);
            type Map = std::collections::BTreeMap<u64, (f64, f64, f64)>;
            let one = |map: &mut Map, x: f64, r: f64, x0: f64, x1: f64| {
                let e = map.entry(x.to_bits()).or_insert((r, x0, x1));
                if r > e.0 {
                    *e = (r, x0, x1);
                }
            };
            let mut map = Map::new();
            for &(i, r) in &held {
                let x = grid(i);
                f.insert(x, r, x, x);
                one(&mut map, x, r, x, x);
            }
            if let Some(x_n) = void_at {
                f.disc_added(x_n, 0.3);
                let mut reference: Vec<_> =
                    map.iter().map(|(&k, &(r, x0, x1))| (k, r, x0, x1)).collect();
                voided_by_scan(&mut reference, w, x_n, 0.3);
                map = reference.into_iter().map(|(k, r, x0, x1)| (k, (r, x0, x1))).collect();
            }
            for (r, proofs) in batches {
                let batch: Vec<(f64, f64, f64)> = proofs
                    .iter()
                    .map(|&(i, half)| (grid(i), grid(i) - half, grid(i) + half))
                    .collect();
                f.insert_all(r, batch.iter().copied());
                for &(x, x0, x1) in &batch {
                    one(&mut map, x, r, x0, x1);
                }
                let want: Vec<_> = map.iter().map(|(&k, &(r, x0, x1))| (k, r, x0, x1)).collect();
                prop_assert_eq!(f.held(), want);
            }
        }

        /// The sweep over sorted disjoint stretches (the last one may cross the periodic
        /// edge) answers as a scan of every point does.
        #[test]
        fn sweep_matches_a_scan_of_every_point(
            points in proptest::collection::vec((0.0..10.0f64, 0.05..0.5f64), 0..40),
            cuts in proptest::collection::vec(0.0..10.0f64, 0..30),
            wrap in 0.0..3.0f64,
            r in 0.05..0.5f64,
        ) {
            let mut f = FloorReach::new(10.0);
            for &(x, pr) in &points {
                f.insert(x, pr, x, x);
            }
            let mut cuts = cuts;
            cuts.sort_by(f64::total_cmp);
            cuts.dedup();
            let mut stretches: Vec<(f64, f64)> =
                cuts.chunks_exact(2).map(|c| (c[0], c[1])).collect();
            if let Some(last) = stretches.last_mut() {
                last.1 += wrap;
            }
            let mut sweep = f.sweep(r);
            for &(a, b) in &stretches {
                let scan = points.iter().any(|&(x, pr)| {
                    pr >= r && ((a <= x && x <= b) || (b > 10.0 && x <= b - 10.0))
                });
                prop_assert_eq!(sweep.known(a, b), scan, "stretch ({}, {})", a, b);
            }
        }
    }

    #[test]
    fn known_for_smaller_radii_inside_the_stretch() {
        let mut f = FloorReach::new(10.0);
        assert!(!f.holds_any());
        f.insert(4.0, 0.2, 4.0, 4.0);
        assert!(f.sweep_known(3.5, 4.5, 0.2));
        assert!(f.sweep_known(3.5, 4.5, 0.1));
        assert!(!f.sweep_known(3.5, 4.5, 0.3));
        assert!(!f.sweep_known(4.1, 4.5, 0.1));
    }

    #[test]
    fn stretches_across_the_periodic_edge() {
        let mut f = FloorReach::new(10.0);
        f.insert(10.3, 0.2, 10.3, 10.3);
        assert!(f.sweep_known(9.5, 10.5, 0.2));
        assert!(!f.sweep_known(9.5, 10.2, 0.2));
    }

    #[test]
    fn a_disc_near_the_path_voids_the_proof() {
        let mut f = FloorReach::new(10.0);
        f.insert(4.0, 0.2, 3.0, 5.0);
        f.disc_added(8.0, 0.5);
        assert!(f.sweep_known(3.9, 4.1, 0.1));
        assert!(f.holds_any());
        f.disc_added(5.6, 0.5);
        assert!(!f.sweep_known(3.9, 4.1, 0.1));
        assert!(!f.holds_any());
        f.insert(0.1, 0.2, -0.5, 0.1);
        f.disc_added(9.4, 0.1);
        assert!(!f.sweep_known(0.0, 0.2, 0.1));
    }
}
