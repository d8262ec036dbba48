//! The potential-based protocol (SPEC §3): each disc goes to the lowest free, stable site that
//! is reachable from above; floor positions first, drawn uniformly over the free reachable
//! floor; ties smallest x.
//!
//! How it stays fast and exact:
//! - **Front.** Only discs that border the unbounded face of free space for the smallest radius
//!   of the sample can touch a reachable site or block one, so only they are kept in a grid.
//!   A disc leaves the front when its dilated circle is covered by its neighbours, or when every
//!   free arc of it borders a bounded face (checked by walking, see [`super::walk`]) — each
//!   only ever happens once, as obstacles are only added. Points found on bounded faces are
//!   remembered per front disc for the rest of the run (a bounded face stays bounded), so a
//!   pocket is walked once, not at every placement next to it, and every walk (burial,
//!   reachability, floor) stops as soon as it passes one ([`Reach::Known`]): a region that
//!   closes onto a known cavity is walked up to where it meets it, not once around the whole
//!   cavity (which under a thin roof can wrap around the box, hundreds of discs). Faces only
//!   split, and a face cut off the unbounded one borders the disc that cut it, so every free
//!   arc of each new disc is walked: its new faces are found whole at once, and the discs
//!   that border nothing else leave the front. A disc the checks miss stays in the front: it
//!   is a real obstacle, so walks stay exact, and a site on it is never reachable.
//! - **Floor.** While the floor is open, a placement first draws a few abscissae uniformly over
//!   the box ([`floor_tries`]) and takes the first that is free and reachable, which needs a
//!   look around that point only. When none is, it enumerates the free floor stretches and
//!   draws by length over the reachable ones; either way the position is uniform over the free
//!   reachable floor. The stretches an enumeration of the whole floor found are kept while
//!   they are few: for a disc no smaller, the floor is enumerated within them only. When the
//!   floor is full at one radius, it is enumerated at the smallest only if no point is
//!   remembered reachable. Stretches found unreachable are remembered for ever, and floor points
//!   found reachable are remembered until a new disc comes near their proof
//!   ([`super::floor_reach`]). A draw, or a stretch free of the front, in a floor cell that a
//!   placed disc covers for every radius is turned down at once ([`super::floor_cover`]).
//! - **Pairs.** Every pair of front discs close enough to hold a disc between them is a
//!   candidate, with the set of radii for which it provably cannot ([`super::pairs`]). The radius
//!   range of the sample is cut into geometric bins, each a binary tree of parts; a pair's
//!   entry sits in the smallest part holding all its allowed radii in the bin, in the order of
//!   a key from which a lower bound of its site height at any radius r of the part follows
//!   (`key + (r − lo)`: a stable site rises at least as fast as the radius) — a min-heap per
//!   part, and a sorted queue of the entries a search put back unchanged. A new pair waits in
//!   a bin's pending list and is keyed only when that bin is next searched; an entry remembers
//!   the version of its pair's exclusions it was keyed from, so it is filed again only when
//!   they have grown.
//! - **Search.** For a disc of radius r, pairs are popped in the order of their bound at r from
//!   the parts of r's bin that hold r, and tested exactly (site, stability, overlap with front
//!   discs within 1e−9·d_min). Reachability (by walking) is decided only for the lowest free,
//!   stable site found, once the next bound exceeds its height; the search stops at the first
//!   reachable one. A blocker found on the way is turned into an excluded radius interval for
//!   that pair, and so is an unreachable site (up to the pair's first blocker above it:
//!   `Potential::exclude_unreachable`); a pair left no radius dies at once, so its entries in
//!   other bins go stale.
//! - **Walked bins.** A bin searched rarely (large discs: a search pops about 1.75 entries
//!   per placement since the bin's last one, most of them pairs blocked below the surface) is
//!   searched instead by walking one period of the unbounded face's boundary, where circles
//!   meet at every reachable site ([`Potential::walk_sites`]); its candidates go through the
//!   same test loop, and no pair is filed in that bin any more.

use super::circle::{self, PairAxis, PairFrame, TOP};
use super::floor;
use super::floor_cover::FloorCover;
use super::floor_reach::FloorReach;
use super::grid::{Entry, Grid};
use super::pairs::{self, Excluded};
use super::walk::{Bounded, Reach, Start, Walker};
use crate::geometry::{rem_period, Disc, Support};
use crate::rng::{self, PackRng};
use rustc_hash::FxHashSet;
use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap, VecDeque};

/// Ratio between the largest and the smallest radius of one search bin. Wider bins key each
/// new pair into fewer bins, and a search is expected to pop more entries (not counted); of the
/// ratios 1.08–2.0 tried, 1.25 ran within 0.7 % of the fewest instructions at L = 100 d_max and
/// fewer than 1.3 at L = 400 and 1000 (`docs/speed-history.md`).
const BIN_RATIO: f64 = 1.25;
/// Most search bins.
const MAX_BINS: usize = 64;
/// Times a bin's radius range is halved (in log radius) into parts: a bin is a binary tree of
/// `2^(PART_LEVELS+1) − 1` parts, the bin itself at the root. Four levels ran 0.5 % fewer
/// instructions than five at L = 100, 200 and 400 d_max and the same at L = 1000 (s = 0.97,
/// after the twenty-third session's changes; `docs/speed-history.md`).
const PART_LEVELS: u32 = 4;
/// How many floor abscissae are drawn uniformly over a box of width `width` for one disc
/// (largest radius `r_max`), each taken if it is free and reachable, before the free
/// reachable floor is enumerated and drawn from by its length ([`floor::pick`], with one draw
/// more). Either way the position is uniform over the free reachable floor. A try costs one
/// bit where a placed disc covers the floor for every radius ([`super::floor_cover`]; most of
/// the floor once it fills) and a look around one point elsewhere, the enumeration a pass over
/// the whole floor, about one disc per `2 r_max` of width: so the tries grow with the width, as
/// that pass does, `FLOOR_TRIES_PER_COLUMN` per `2 r_max`.
pub fn floor_tries(width: f64, r_max: f64) -> usize {
    16 + (FLOOR_TRIES_PER_COLUMN * width / (2.0 * r_max)) as usize
}
/// Floor tries per `2 r_max` of box width ([`floor_tries`]). Of 1, 2, 4, 8 and 16, 4 ran the
/// fewest instructions at L = 100 d_max and within 0.3 % of the fewest (2) at L = 1000
/// (s = 0.97, 3·10^4 discs; `docs/speed-history.md`).
const FLOOR_TRIES_PER_COLUMN: f64 = 4.0;
/// Free reachable floor stretches, per `2 r_max` of box width, within which an enumeration
/// looks rather than at the whole floor ([`Potential::floor_pieces`]). Looking within one
/// lists the front discs of about two grid cells by three (by the query's reach, not
/// counted), a pass over the whole floor those of one row of cells: of 0.015, 1/16, 1/4 and 1,
/// 1/16 ran the fewest instructions at L = 1000 d_max (s = 0.97, 3·10^4 discs, before the
/// shortcut of [`FloorReach::holds_any`]; with it, 1/16 against 1/4 only;
/// `docs/speed-history.md`).
const FLOOR_OPEN_PER_COLUMN: f64 = 1.0 / 16.0;
/// Dead floor stretches looked at (leftwards) for one floor point.
const DEAD_SCAN: usize = 8;
/// Fewest placements between two purges of dead queue entries. A purge reads every entry, so
/// one also waits until the entries pushed since the last one number half of those it left
/// (its cost is then paid by those pushes, whatever the front's size), but no longer than
/// [`PURGE_MAX`] placements. Of 128, 256, 512 and 1024 (with dead pairs killed at once), 512
/// ran the fewest instructions at L = 400 d_max (10^5 discs, 2.4 % fewer than 256) and within
/// 0.06 % of the fewest (1024) at L = 100 (s = 0.97, 3·10^4 discs; `docs/speed-history.md`).
const PURGE_EVERY: usize = 512;
/// Most placements between two purges.
const PURGE_MAX: usize = 16_384;
/// A bin is searched by walking the boundary of the unbounded face
/// ([`Potential::walk_sites`]) once, on average, more than `WALK_PER_FRONT` searches per front
/// disc pass between two of its searches. Popping a bin's queues costs about 1.75 entries per
/// search since its last one (the pairs made meanwhile, mostly blocked below the surface), a
/// walk about as much as half an entry per front disc (10^5 discs, s = 0.97, L = 100 d_max,
/// 750 front discs: a walk of the circles alone 155 µs for 290 circles, a queue search of a disc above 0.9 r_max
/// 960 µs for 2,230 entries). 0.5 ran fewer instructions than 0.35 at 10^5 discs (8.345
/// against 8.414·10^9) and than 0.8 at 3·10^4 (2.633 against 2.670·10^9); 4.6 % fewer than
/// never walking at 10^5; at L = 400 no bin is walked.
const WALK_PER_FRONT: f64 = 0.5;
/// Searches of a bin before it may be walked ([`WALK_PER_FRONT`]).
const WALK_MIN_SEARCHES: usize = 8;

/// Whether dead queue entries are purged after a placement: `since` placements since the
/// last purge, `pushed` entries pushed since then, `held` entries that purge left.
fn purge_due(since: usize, pushed: usize, held: usize) -> bool {
    since >= PURGE_EVERY && (2 * pushed >= held || since >= PURGE_MAX)
}

/// The dead floor stretches `(from bits, radius bits) → to` looked at for the floor point `x`:
/// the [`DEAD_SCAN`] nearest starting at or left of it.
fn nearest_dead(
    dead: &BTreeMap<(u64, u64), f64>,
    x: f64,
) -> impl Iterator<Item = (&(u64, u64), &f64)> {
    dead.range(..=(key_bits(x), u64::MAX)).rev().take(DEAD_SCAN)
}

/// Whether one of the dead floor stretches `entries` holds the floor point `x` at radius `r`.
fn dead_in<'a>(
    mut entries: impl Iterator<Item = (&'a (u64, u64), &'a f64)>,
    x: f64,
    r: f64,
) -> bool {
    entries.any(|(&(_, r_dead), &hi)| x < hi && f64::from_bits(r_dead) <= r)
}

/// Whether the free floor stretch `(a, b)` (`a` in `[0, L)`, `b ≤ a + L`) for the radius of
/// `walker`, neither known to hold a reachable point nor known dead, is reachable: decided by
/// a free vertical ray or a walk from its left end.
fn judge_floor(walker: &Walker<'_>, a: f64, b: f64) -> Floor {
    if let Some(x) = walker.floor_stretch_free(a, b) {
        return Floor::Proved((x, x, x));
    }
    match walker.walk_span(Start::Floor { x: a }) {
        (Reach::Outer, [x0, x1]) => Floor::Proved((a, x0, x1)),
        _ => Floor::FoundDead,
    }
}

/// [`Potential::floor_dead`] asked for the points of a whole floor from left to right: one pass
/// over the dead stretches, keeping the [`DEAD_SCAN`] last passed, instead of one B-tree search
/// per point. A point left of the one before it is looked up alone.
struct DeadSweep<'a> {
    potential: &'a Potential,
    rest: std::iter::Peekable<std::collections::btree_map::Iter<'a, (u64, u64), f64>>,
    passed: VecDeque<(&'a (u64, u64), &'a f64)>,
    /// Key bits of the last point swept to.
    at: u64,
}

impl DeadSweep<'_> {
    /// Whether the floor point `x` (in `[0, L)`) is known unreachable at radius `r`.
    fn dead(&mut self, x: f64, r: f64) -> bool {
        let k = key_bits(x);
        if k < self.at {
            return self.potential.floor_dead(x, r);
        }
        self.at = k;
        while let Some(e) = self.rest.next_if(|e| *e.0 <= (k, u64::MAX)) {
            self.passed.push_back(e);
            if self.passed.len() > DEAD_SCAN {
                self.passed.pop_front();
            }
        }
        dead_in(self.passed.iter().copied(), x, r) || self.potential.dead_across_edge(x, r)
    }
}

/// How a free floor stretch not known to hold a reachable point nor known dead was judged
/// ([`judge_floor`]).
enum Floor {
    /// Reachable: the proof's floor point and the abscissa range `(x, x0, x1)` of its path.
    Proved((f64, f64, f64)),
    /// Found dead now.
    FoundDead,
}

/// Two front discs that may hold a disc between them. Everything a search reads of a pair is
/// in its 128 bytes, aligned to the 64-byte cache lines (two lines, never three): at
/// 3·10^4 discs, s = 0.97 (cachegrind, 48 KiB L1 data cache), 18.8 → 16.2·10^6 L1 data misses
/// with the discs copied in and the alignment, for 0.2 % fewer instructions; 10^5 discs 1.6 %
/// faster (five rounds in turn, AMD EPYC VM); peak memory up to 33 bytes per disc more
/// (L = 400 d_max, 10^5 discs: 199 → 232).
#[derive(Debug)]
#[repr(align(64))]
struct Pair {
    j: u32,
    k: u32,
    /// The axis of the two discs, made once with the pair: a pair with none has no site at
    /// any radius and is never made.
    axis: PairAxis,
    excluded: Excluded,
    /// Disc `j` and the image of disc `k` that pairs with it, copied here: a search reads
    /// them with the pair, not from the list of all discs.
    discs: [Disc; 2],
}

const _: () = assert!(std::mem::size_of::<Pair>() == 128);

impl Pair {
    /// The pair's discs and their frame.
    fn frame(&self) -> (Disc, Disc, PairFrame) {
        let [a, b] = self.discs;
        (a, b, PairFrame::with_axis(a, b, self.axis))
    }
}

/// A kept enumeration of the whole floor ([`Potential::floor_open`]). Every floor point free
/// and reachable now or later for a disc as large or larger lies in one of its stretches (free
/// reachable floor only shrinks with the radius and with time), so an enumeration for such a
/// disc looks only there.
#[derive(Debug)]
struct FloorOpen {
    /// The disc radius it was made for.
    r: f64,
    /// Number of free reachable floor stretches it found.
    stretches: usize,
    /// Those stretches widened by a margin far above rounding and merged
    /// ([`floor::windows`]); `None` when they leave none of the floor out.
    windows: Option<Vec<(f64, f64)>>,
}

/// [`Potential::links`] of a disc out of the front.
const NOT_FRONT: u32 = u32::MAX;

/// A heap entry: pair `slot` of generation `gen` may serve its part `[lo, hi]` of a bin at
/// radius `r` with a site no lower than `key + (r − lo)` ([`bound`]), computed from the
/// pair's exclusions at version `ver` ([`Excluded::version`]; an old
/// entry that passes for current after the version's wrap-round keeps a key that is still a
/// lower bound, as exclusions only grow).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Entry2 {
    key: u64,
    slot: u32,
    gen: u16,
    ver: u8,
}

/// The pairs whose allowed radii in a bin all lie in one part of its radius range, in key
/// order: a min-heap of the entries pushed since they were last popped, and the entries a
/// search popped and put back unchanged, which come out of a search in key order and so stay a
/// sorted queue (one step to take out and put back, not two heap sifts from the top).
/// Together they pop in the order one heap would.
#[derive(Debug)]
struct Part {
    /// Radius range `[lo, hi]`.
    lo: f64,
    hi: f64,
    heap: BinaryHeap<Reverse<Entry2>>,
    kept: VecDeque<Entry2>,
}

impl Part {
    fn new(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            heap: BinaryHeap::new(),
            kept: VecDeque::new(),
        }
    }

    /// The smallest entry.
    fn peek(&self) -> Option<Entry2> {
        let top = self.heap.peek().map(|&Reverse(e)| e);
        match (top, self.kept.front()) {
            (Some(t), Some(&k)) => Some(t.min(k)),
            (t, k) => t.or(k.copied()),
        }
    }

    /// Take out the smallest entry, `top` (as [`Part::peek`] gave it).
    fn pop(&mut self, top: Entry2) {
        if self.kept.front() == Some(&top) {
            self.kept.pop_front();
        } else {
            self.heap.pop();
        }
    }
}

/// The pairs that may serve one radius range. Its parts form a binary tree over the range
/// (part `i` has the halves `2i + 1` and `2i + 2`), and a pair's entry sits in the smallest
/// part that holds all of its allowed radii in the bin, so that a search at radius r pops only
/// from the parts that hold r (one per level): a pair whose exclusions leave it a narrow range
/// of radii is not popped by every search of its bin.
#[derive(Debug)]
struct Bin {
    /// The parts, the whole bin's radius range `[lo, hi]` first.
    parts: Vec<Part>,
    /// Pairs (slot, generation) made since the bin was last searched that may serve it: keyed
    /// only when it is next searched, so a pair that dies before then is never keyed here,
    /// and one that lives is keyed with the exclusions found by then (which often leave it no
    /// radius in the bin). At 10^5 discs, s = 0.97, a third of the pending pairs die first
    /// and 38 % of the others are left no radius: 45 % fewer keys, 36 % as many entries.
    pending: Vec<(u32, u16)>,
    /// Searches of the bin so far.
    searches: usize,
    /// Whether the bin is searched by walking the boundary of the unbounded face instead
    /// ([`Potential::walk_sites`]): its queues then hold only a search's candidates.
    walked: bool,
}

impl Bin {
    /// The bin `[lo, hi]` with its parts, each halved at the geometric mean of its ends.
    fn new(lo: f64, hi: f64) -> Self {
        let n = (1usize << (PART_LEVELS + 1)) - 1;
        let mut parts = vec![Part::new(lo, hi)];
        for i in 1..n {
            let up = &parts[(i - 1) / 2];
            let mid = (up.lo * up.hi).sqrt();
            let (a, b) = if i % 2 == 1 {
                (up.lo, mid)
            } else {
                (mid, up.hi)
            };
            parts.push(Part::new(a, b));
        }
        Self {
            parts,
            pending: Vec::new(),
            searches: 0,
            walked: false,
        }
    }

    /// The bin's smallest radius.
    fn lo(&self) -> f64 {
        self.parts[0].lo
    }

    /// The bin's largest radius.
    fn hi(&self) -> f64 {
        self.parts[0].hi
    }

    /// The smallest part holding the radii `[a, b]` of the bin.
    fn part_of(&self, a: f64, b: f64) -> usize {
        let mut i = 0;
        while 2 * i + 2 < self.parts.len() {
            let left = 2 * i + 1;
            if b <= self.parts[left].hi {
                i = left;
            } else if a >= self.parts[left + 1].lo {
                i = left + 1;
            } else {
                break;
            }
        }
        i
    }

    /// The parts holding radius `r`, root first.
    fn path(&self, r: f64) -> [usize; PART_LEVELS as usize + 1] {
        let mut path = [0; PART_LEVELS as usize + 1];
        for l in 1..path.len() {
            let left = 2 * path[l - 1] + 1;
            path[l] = if r <= self.parts[left].hi {
                left
            } else {
                left + 1
            };
        }
        path
    }

    /// Put back `kept`, entries popped in order and unchanged (in each part all below what is
    /// left there), and push `raised`, entries whose key went up or that changed part.
    fn put_back(&mut self, kept: &[(u8, Entry2)], raised: &[(u8, Entry2)]) {
        for &(i, e) in kept.iter().rev() {
            self.parts[i as usize].kept.push_front(e);
        }
        for &(i, e) in raised {
            self.parts[i as usize].heap.push(Reverse(e));
        }
    }
}

/// Lists a placement fills and empties again, kept between placements so that their
/// memory is allocated once, not grown afresh at every placement.
#[derive(Debug, Default)]
struct Scratch {
    /// Free, stable sites of a search not yet walked: site, wrapped x, pair slot.
    found: Vec<([f64; 2], f64, u32)>,
    /// Entries a search popped and puts back unchanged, in pop order, with their part.
    kept: Vec<(u8, Entry2)>,
    /// Entries a search popped whose key went up or that changed part, with their part.
    raised: Vec<(u8, Entry2)>,
    /// A new disc's partners: front disc and periodic shift.
    partners: Vec<(u32, i8)>,
    /// Front discs to check for burial, in order, and the same as a set.
    queue: Vec<u32>,
    queued: FxHashSet<u32>,
    /// Circles a burial walk passed: id and diamond angle.
    visited: Vec<(u32, f64)>,
    /// Discs bordering a face a burial walk found bounded.
    closed: Vec<u32>,
    /// Arcs `(start, length)` of a dilated circle covered by its neighbours, or stretches of
    /// the floor line covered by the front.
    covered: Vec<(f64, f64)>,
    /// The free arcs of a dilated circle that a burial check walks from.
    arcs: Vec<(f64, f64)>,
    /// Front discs that may block a pair found unreachable.
    blockers: Vec<Disc>,
    /// Circles of a boundary walk ([`Potential::walk_sites`]): id and image.
    circles: Vec<(u32, Disc)>,
}

/// What testing a pair at one radius found.
enum Outcome {
    /// A free, stable site (reachability not yet decided).
    Site([f64; 2]),
    /// Not valid now; keep the entry as it is.
    Keep,
    /// Not valid now; its exclusions grew: file the entry again ([`Potential::file`]).
    Refile,
    /// Its exclusions left it no radius: the pair died.
    Dead,
}

/// Whether diamond angle `th` lies on the arc from `u` counter-clockwise to `v` (diamond
/// angles, `u ≤ v`).
fn in_arc(th: f64, u: f64, v: f64) -> bool {
    circle::diamond_ccw(u, th) < v - u
}

/// The height of the point at diamond angle `t` on a unit circle (the sine of its angle).
fn height(t: f64) -> f64 {
    let [x, y] = circle::undiamond(t);
    y / (x * x + y * y).sqrt()
}

/// A diamond angle inside the arc from `u` counter-clockwise to `v` at (about) its highest
/// point.
fn highest_inner(u: f64, v: f64) -> f64 {
    if in_arc(TOP, u, v) {
        return TOP;
    }
    let inset = 1e-3 * (v - u);
    if height(u) > height(v) {
        u + inset
    } else {
        v - inset
    }
}

/// Whether the gap between discs `a` and `b` may be below `gap` (a hair generous, so that
/// rounding never drops a pair: the exact tests come later).
fn near(a: Disc, b: Disc, gap: f64) -> bool {
    let (dx, dy) = (a.x - b.x, a.y - b.y);
    let lim = a.r + b.r + gap;
    dx * dx + dy * dy < lim * lim * (1.0 + 1e-9)
}

/// Whether front entry `e` is one of a pair's own discs: disc `j` at `a` or disc `k` at `b`
/// (the same image, not another periodic one).
fn is_support(e: &Entry, (j, a): (u32, Disc), (k, b): (u32, Disc)) -> bool {
    e.is_image(j, &a) || e.is_image(k, &b)
}

/// Non-negative f64 to an order-preserving integer key.
fn key_bits(y: f64) -> u64 {
    y.max(0.0).to_bits()
}

/// The lowest site height a heap entry with key `key` allows at radius `r` in the part of a
/// bin from radius `lo` ([`Potential::key_in`]).
fn bound(key: u64, r: f64, lo: f64) -> f64 {
    f64::from_bits(key) + (r - lo).max(0.0)
}

/// State of a potential-based deposition.
#[derive(Debug)]
pub struct Potential {
    width: f64,
    r_min: f64,
    r_max: f64,
    tol: f64,
    discs: Vec<Disc>,
    /// For each disc, while it is in the front, the index in `lists` of the pairs made with it
    /// (slot, the other disc's id modulo 2^16, generation: 8 bytes, so that a boundary walk
    /// finds a pair in the list without reading the pairs of other discs); [`NOT_FRONT`] once
    /// it left. Its pairs die when it leaves, so that no search or purge ever has to look for
    /// pairs with a disc out of the front.
    links: Vec<u32>,
    /// Lists of the pairs of front discs (some since dead by the other disc leaving: a list
    /// drops those before it grows), and the indices of the free ones.
    lists: Vec<Vec<(u32, u16, u16)>>,
    free_lists: Vec<u32>,
    front: Grid,
    /// Smallest radius found with no free, reachable floor: none for it or any larger radius
    /// ever again (free reachable floor only shrinks with the radius and with time). The floor
    /// is shut for good once this is `r_min`.
    floor_shut: f64,
    /// Floor stretches found unreachable: `(key_bits(from), radius bits) → to`, unreachable
    /// for that radius and every larger one. A stretch is dropped when one holding it at a
    /// radius as small or smaller comes, and not added when one is known.
    dead_floor: BTreeMap<(u64, u64), f64>,
    /// How many of `dead_floor`'s stretches cross the periodic edge (end beyond L).
    dead_floor_wrapping: usize,
    floor_reach: FloorReach,
    /// The last enumeration of the whole floor kept, or `None` before the first.
    floor_open: Option<FloorOpen>,
    /// Most stretches of [`Potential::floor_open`] that an enumeration looks within, rather
    /// than at the whole floor ([`FLOOR_OPEN_PER_COLUMN`] per `2 r_max` of box width).
    floor_open_max: usize,
    /// Floor cells covered for every radius, where a floor draw is turned down at once.
    floor_cover: FloorCover,
    /// Floor draws tried before the floor is enumerated ([`floor_tries`]).
    floor_tries: usize,
    /// Angles on front discs' dilated circles (at r_min) known to lie on bounded faces.
    bounded: Bounded,
    bins: Vec<Bin>,
    /// The bins' edges in radius, ascending: bin `i` is `[edges[i], edges[i + 1]]`.
    edges: Vec<f64>,
    pairs: Vec<Pair>,
    /// Generation of each pair slot, bumped when its pair dies: a queue entry of another
    /// generation is stale. Kept apart from the pairs so that discarding stale entries reads
    /// 2 bytes per slot, not a whole pair. Pairs die when their exclusions leave them no
    /// radius (in a search, before the placement's new pairs are made) and when a disc leaves
    /// the front (after), so a slot dies at most twice per placement, and stale entries are
    /// purged at least every [`PURGE_MAX`] placements: 16 bits never wrap round to a stale
    /// entry's generation.
    gens: Vec<u16>,
    free_slots: Vec<u32>,
    /// Placements since the last purge.
    since_purge: usize,
    /// [`WALK_PER_FRONT`] (∞ in tests that compare with never walking).
    walk_per_front: f64,
    /// Queue entries (heap entries and pending pairs) pushed since the last purge.
    pushed: usize,
    /// Queue entries the last purge left.
    held: usize,
    scratch: Scratch,
}

/// Where a disc was put.
#[derive(Clone, Copy, Debug)]
pub struct Placement {
    /// Centre, x in `[0, L)`.
    pub disc: Disc,
    /// The supports.
    pub supports: [Option<Support>; 2],
}

impl Potential {
    /// An empty bed of width `width` for discs with radii in `[r_min, r_max]`; the overlap
    /// tolerance is `1e−9·2·r_min`.
    pub fn new(width: f64, r_min: f64, r_max: f64) -> Self {
        let nb = if r_max > r_min * (1.0 + 1e-12) {
            (((r_max / r_min).ln() / BIN_RATIO.ln()).ceil() as usize).clamp(1, MAX_BINS)
        } else {
            1
        };
        let q = (r_max / r_min).powf(1.0 / nb as f64);
        let bins = (0..nb)
            .map(|i| {
                let lo = if i == 0 {
                    r_min
                } else {
                    r_min * q.powi(i as i32)
                };
                let hi = if i + 1 == nb {
                    r_max
                } else {
                    r_min * q.powi(i as i32 + 1)
                };
                Bin::new(lo, hi)
            })
            .collect::<Vec<_>>();
        let edges = bins
            .iter()
            .map(Bin::lo)
            .chain([bins[nb - 1].hi()])
            .collect();
        Self {
            width,
            r_min,
            r_max,
            tol: 1e-9 * 2.0 * r_min,
            discs: Vec::new(),
            links: Vec::new(),
            lists: Vec::new(),
            free_lists: Vec::new(),
            front: Grid::new(width, r_max),
            floor_shut: f64::INFINITY,
            dead_floor: BTreeMap::new(),
            dead_floor_wrapping: 0,
            floor_reach: FloorReach::new(width),
            floor_open: None,
            floor_open_max: (FLOOR_OPEN_PER_COLUMN * width / (2.0 * r_max)) as usize,
            floor_cover: FloorCover::new(width, r_min),
            floor_tries: floor_tries(width, r_max),
            bounded: Bounded::default(),
            bins,
            edges,
            pairs: Vec::new(),
            gens: Vec::new(),
            free_slots: Vec::new(),
            since_purge: 0,
            walk_per_front: WALK_PER_FRONT,
            pushed: 0,
            held: 0,
            scratch: Scratch::default(),
        }
    }

    /// Number of discs in the front.
    pub fn front_len(&self) -> usize {
        self.front.len()
    }

    fn bin_of(&self, r: f64) -> usize {
        self.bins
            .iter()
            .position(|b| r <= b.hi())
            .unwrap_or(self.bins.len() - 1)
    }

    /// Whether disc `m` is in the front.
    fn in_front(&self, m: u32) -> bool {
        self.links[m as usize] != NOT_FRONT
    }

    /// Disc `j` and the image of disc `k` shifted by `shift` box widths.
    fn pair_discs(&self, j: u32, k: u32, shift: i8) -> (Disc, Disc) {
        let a = self.discs[j as usize];
        let mut b = self.discs[k as usize];
        b.x += shift as f64 * self.width;
        (a, b)
    }

    /// Place a disc of radius `r`; `rng` is drawn from only for a floor position.
    pub fn place(&mut self, r: f64, rng: &mut PackRng) -> Option<Placement> {
        let placed = self
            .place_on_floor(r, rng)
            .or_else(|| self.place_on_pair(r))?;
        self.add(placed.disc);
        Some(placed)
    }

    /// Whether the floor point `x` (in `[0, L)`) is known unreachable at radius `r`: it lies in
    /// a stretch found unreachable at a radius ≤ r (unreachable stays unreachable for larger
    /// discs and for ever, as obstacles only accumulate).
    fn floor_dead(&self, x: f64, r: f64) -> bool {
        dead_in(nearest_dead(&self.dead_floor, x), x, r) || self.dead_across_edge(x, r)
    }

    /// The part of [`Potential::floor_dead`] that looks at `x + L`, which only a stretch
    /// across the periodic edge can hold.
    fn dead_across_edge(&self, x: f64, r: f64) -> bool {
        let y = x + self.width;
        self.dead_floor_wrapping > 0 && dead_in(nearest_dead(&self.dead_floor, y), y, r)
    }

    /// [`Potential::floor_dead`] for points asked in increasing order.
    fn dead_sweep(&self) -> DeadSweep<'_> {
        DeadSweep {
            potential: self,
            rest: self.dead_floor.iter().peekable(),
            passed: VecDeque::with_capacity(DEAD_SCAN + 1),
            at: 0,
        }
    }

    /// Remember the floor stretch `(a, b)` (`a` in `[0, L)`) unreachable at radius `r`,
    /// dropping the stretches it holds that were found at radii ≥ r: the same pocket seen at
    /// ever smaller radii would otherwise pile up entries until the [`DEAD_SCAN`] nearest ones
    /// to the left of a point no longer reach the one that holds it, and the pocket would be
    /// walked again at every placement.
    fn add_dead_floor(&mut self, a: f64, b: f64, r: f64) {
        // A stretch whose middle is known dead at a radius ≤ r lies wholly in that dead
        // stretch (both are connected free floor, and free floor only shrinks).
        if self.floor_dead(rem_period(0.5 * (a + b), self.width), r) {
            return;
        }
        let (ka, kr) = (key_bits(a), r.to_bits());
        let held: Vec<(u64, u64)> = self
            .dead_floor
            .range((ka, kr)..(key_bits(b), 0))
            .filter(|&(&(_, r_other), &to)| to <= b && r_other >= kr)
            .map(|(&k, _)| k)
            .collect();
        let w = self.width;
        for k in held {
            if self.dead_floor.remove(&k).is_some_and(|to| to > w) {
                self.dead_floor_wrapping -= 1;
            }
        }
        let to = self.dead_floor.entry((ka, kr)).or_insert(f64::NEG_INFINITY);
        if *to <= w && b > w {
            self.dead_floor_wrapping += 1;
        }
        *to = to.max(b);
    }

    /// The floor stretches `(start, length)` that front discs cover for a disc of radius `r`
    /// (their floor exclusions), into `covered` (cleared first), for [`floor::circle_gaps`]:
    /// every one that meets one of `windows` ([`floor::windows`]), or every one.
    fn floor_covered(&self, r: f64, windows: Option<&[(f64, f64)]>, covered: &mut Vec<(f64, f64)>) {
        covered.clear();
        let mut push = |l: Disc| {
            if let Some(w) = circle::floor_exclusion(l, r) {
                covered.push((l.x - w, 2.0 * w));
            }
        };
        match windows {
            None => self.front.for_each_in_band(0.0, r, r, |e| push(e.disc)),
            Some(windows) => {
                for &(lo, hi) in windows {
                    self.front
                        .for_each_rect([lo, hi], [0.0, r], r, |e| push(self.discs[e.id as usize]));
                }
            }
        }
    }

    /// Free reachable floor stretches `(from, to)` at radius `r`, canonical pieces: found within
    /// the windows of the last enumeration of the whole floor kept ([`Potential::floor_open`])
    /// when that was for a radius no larger than `r` and found few enough stretches
    /// ([`Potential::floor_open_max`]), and on the whole floor otherwise. A whole-floor
    /// enumeration is kept when it finds few enough, or when none is kept yet.
    fn floor_pieces(&mut self, r: f64) -> Vec<(f64, f64)> {
        let gaps = match self.floor_open.take() {
            Some(open) if open.r <= r && open.stretches <= self.floor_open_max => {
                let gaps = self.reachable_gaps(r, open.windows.as_deref());
                self.floor_open = Some(open);
                gaps
            }
            last => {
                let gaps = self.reachable_gaps(r, None);
                if gaps.len() <= self.floor_open_max || last.is_none() {
                    let margin = 1e-9 * (self.width + self.r_max);
                    self.floor_open = Some(FloorOpen {
                        r,
                        stretches: gaps.len(),
                        windows: floor::windows(&gaps, margin, self.width),
                    });
                } else {
                    self.floor_open = last;
                }
                gaps
            }
        };
        floor::canonical_pieces(&gaps, self.width)
    }

    /// Free reachable floor stretches `(from, to)` at radius `r`, as [`floor::circle_gaps`]
    /// gives them: all of them, or those lying wholly in one of `windows` ([`floor::windows`]).
    fn reachable_gaps(&mut self, r: f64, windows: Option<&[(f64, f64)]>) -> Vec<(f64, f64)> {
        let mut covered = std::mem::take(&mut self.scratch.covered);
        self.floor_covered(r, windows, &mut covered);
        let walker = self.walker(r);
        let mut dead = Vec::new();
        let mut proofs = Vec::new();
        // The gaps come sorted by start.
        let mut reach = self.floor_reach.sweep(r);
        let mut known_dead = self.dead_sweep();
        let gaps: Vec<(f64, f64)> = floor::circle_gaps(&mut covered, self.width)
            .into_iter()
            .filter(|&(a, b)| {
                if b <= a {
                    return false;
                }
                // Outside the windows the discs were not all listed: such a gap need not be
                // free, and no free reachable floor lies there.
                if windows.is_some_and(|w| !floor::in_windows(w, (a, b), self.width)) {
                    return false;
                }
                if self.front.is_empty() {
                    return true;
                }
                // Free of the front but covered by a disc that left it: unreachable, as a
                // connected free stretch lies in one face ([`super::floor_cover`]).
                let mid = rem_period(0.5 * (a + b), self.width);
                if self.floor_cover.covered(mid) {
                    return false;
                }
                // A stretch known to hold a reachable point cannot lie in a dead one, so the
                // cheaper and (three times) likelier test goes first.
                if reach.known(a, b) {
                    return true;
                }
                if known_dead.dead(mid, r) {
                    return false;
                }
                match judge_floor(&walker, a, b) {
                    Floor::Proved(proof) => {
                        proofs.push(proof);
                        true
                    }
                    Floor::FoundDead => {
                        dead.push((a, b));
                        false
                    }
                }
            })
            .collect();
        self.scratch.covered = covered;
        self.floor_reach.insert_all(r, proofs);
        for (a, b) in dead {
            self.add_dead_floor(a, b, r);
        }
        gaps
    }

    fn place_on_floor(&mut self, r: f64, rng: &mut PackRng) -> Option<Placement> {
        if r >= self.floor_shut {
            return None;
        }
        // The draws come from a copy of the generator, kept only if the disc goes to the
        // floor: with no free reachable floor nothing is drawn, whether or not a draw was
        // tried first.
        let mut draws = rng.clone();
        let mut x = None;
        for _ in 0..self.floor_tries {
            let t = rng::uniform(&mut draws) * self.width;
            if self.floor_point_open(t, r) {
                x = Some(t);
                break;
            }
        }
        let x = match x {
            Some(x) => x,
            None => {
                let pieces = self.floor_pieces(r);
                if pieces.is_empty() {
                    // Free reachable floor only shrinks with r and with time: none at r means
                    // none for a disc as large or larger ever again, and none at r_min none at
                    // all.
                    self.floor_shut = r;
                    if r > self.r_min
                        && !self.floor_reach.holds_any()
                        && self.floor_pieces(self.r_min).is_empty()
                    {
                        self.floor_shut = self.r_min;
                    }
                    if self.floor_shut <= self.r_min {
                        self.floor_reach.clear();
                        self.floor_cover.clear();
                        self.floor_open = None;
                    }
                    return None;
                }
                floor::pick(&pieces, rng::uniform(&mut draws))?
            }
        };
        *rng = draws;
        Some(Placement {
            disc: Disc {
                x: self.wrap(x),
                y: r,
                r,
            },
            supports: [Some(Support::Floor), None],
        })
    }

    /// The free floor stretch `(a, b)` (`a < x < b`, in the frame of `x`) that holds the floor
    /// point `x` for a disc of radius `r`, or `None` if a front disc covers `x` (its floor
    /// exclusion, ends included). Found in windows of growing width around `x`: a covered
    /// stretch that ends within `d` of `x` belongs to a disc within `d + r + r_max` of it.
    /// With nothing covered anywhere, `(0, L)`, as [`floor::circle_gaps`] gives it.
    fn floor_stretch_at(&self, x: f64, r: f64) -> Option<(f64, f64)> {
        let mut d = 2.0 * (r + self.r_max);
        loop {
            let (mut a, mut b) = (f64::NEG_INFINITY, f64::INFINITY);
            let covered = self.front.any_rect([x - d, x + d], [0.0, r], r, |e| {
                let Some(w) = circle::floor_exclusion(e.disc, r) else {
                    return false;
                };
                let (lo, hi) = (e.disc.x - w, e.disc.x + w);
                if hi < x {
                    a = a.max(hi);
                } else if lo > x {
                    b = b.min(lo);
                } else {
                    return true;
                }
                false
            });
            if covered {
                return None;
            }
            if a >= x - d && b <= x + d {
                return Some((a, b));
            }
            // A window a box wide on either side holds an image of every covered stretch on
            // each side of `x`.
            if d >= self.width {
                return Some((0.0, self.width));
            }
            d *= 2.0;
        }
    }

    /// Whether the floor point `x` (in `[0, L]`) is free and reachable for a disc of radius
    /// `r`; a stretch found reachable or dead on the way is remembered.
    fn floor_point_open(&mut self, x: f64, r: f64) -> bool {
        if self.front.is_empty() {
            return true;
        }
        if self.floor_cover.covered(x) {
            return false;
        }
        let Some((a, b)) = self.floor_stretch_at(x, r) else {
            return false;
        };
        let (a, b) = if a < 0.0 {
            (a + self.width, b + self.width)
        } else {
            (a, b)
        };
        if self.floor_reach.known(a, b, r) {
            return true;
        }
        if self.floor_dead(rem_period(0.5 * (a + b), self.width), r) {
            return false;
        }
        match judge_floor(&self.walker(r), a, b) {
            Floor::Proved(proof) => {
                self.floor_reach.insert_all(r, [proof]);
                true
            }
            Floor::FoundDead => {
                self.add_dead_floor(a, b, r);
                false
            }
        }
    }

    /// The boundary walker for radius `r` over the front, stopping at known bounded points.
    fn walker(&self, r: f64) -> Walker<'_> {
        Walker::new(&self.front, self.width, r, self.r_max).with_bounded(&self.bounded)
    }

    fn wrap(&self, x: f64) -> f64 {
        crate::geometry::PeriodicBox::new(self.width).wrap(x)
    }

    /// Test pair `slot` at radius `r` for its entry keyed at exclusion version `ver`: the site
    /// if valid, otherwise whether its entry stays as it is or is filed again.
    fn test_pair(&mut self, slot: u32, r: f64, ver: u8) -> Outcome {
        let p = &self.pairs[slot as usize];
        if p.excluded.contains(r) {
            // Filed from the same exclusions, the entry would come out the same.
            if p.excluded.version() == ver {
                return Outcome::Keep;
            }
            return Outcome::Refile;
        }
        let (da, db, frame) = p.frame();
        let Some(site) = frame.site(r) else {
            return Outcome::Keep;
        };
        if !circle::is_stable(site, da, db) || site[1] < r - self.tol {
            return Outcome::Keep;
        }
        let (tol, rr) = (self.tol, r);
        let (ja, kb) = (p.j, p.k);
        let mut blocker: Option<Entry> = None;
        self.front.any_near(site[0], site[1], r, |e| {
            let big = e.disc.r + rr - tol;
            let (dx, dy) = (e.disc.x - site[0], e.disc.y - site[1]);
            if dx * dx + dy * dy < big * big && !is_support(&e, (ja, da), (kb, db)) {
                blocker = Some(e);
                true
            } else {
                false
            }
        });
        if let Some(e) = blocker {
            let (r_lo, r_hi) = (self.r_min, self.r_max);
            let p = &mut self.pairs[slot as usize];
            pairs::exclude_blocker(&mut p.excluded, (da, db, &frame), e.disc, r_lo, r_hi);
            if self.kill_if_excluded(slot) {
                return Outcome::Dead;
            }
            return Outcome::Refile;
        }
        Outcome::Site(site)
    }

    /// Whether the free, stable site `site` of pair `slot` for radius `r` is reachable from
    /// above: walked from the site along the right support's dilated circle.
    fn reachable(&self, slot: u32, site: [f64; 2], r: f64) -> bool {
        let p = &self.pairs[slot as usize];
        let [da, db] = p.discs;
        let (id, disc) = if da.x > db.x { (p.j, da) } else { (p.k, db) };
        let dir = [site[0] - disc.x, site[1] - disc.y];
        self.walker(r)
            .walk(Start::Circle { id, disc, dir }, |_, _| {})
            == Reach::Outer
    }

    /// Pair `slot`'s free, stable site for radius `r` was found unreachable: exclude the radii
    /// above r up to its first blocker (joined to that blocker's interval). Every front disc
    /// that may block the pair's site at some radius is made an exclusion first, so the sites
    /// of the radii ρ in between are free of the front at ρ, hence at r: the path of sites from
    /// r to ρ stays in the bounded face of free space (for radius r) that holds the site at r,
    /// and the face holding the site at ρ, for radius ρ, lies inside it (free space only
    /// shrinks as the radius grows). So those sites are unreachable, and stay so, as obstacles
    /// only accumulate. Without this, the same pocket is walked again at every search that
    /// meets the pair (18 times per pocket on average at 10^5 discs, s = 0.97).
    fn exclude_unreachable(&mut self, slot: u32, r: f64) {
        let p = &self.pairs[slot as usize];
        let (da, db, frame) = p.frame();
        let (ja, kb, gap) = (p.j, p.k, 2.0 * self.r_max);
        let mut blockers = std::mem::take(&mut self.scratch.blockers);
        blockers.clear();
        self.front.for_each_rect(
            [da.x.min(db.x), da.x.max(db.x)],
            [da.y.min(db.y), da.y.max(db.y)],
            gap,
            |e| {
                if near(e.disc, da, gap)
                    && near(e.disc, db, gap)
                    && !is_support(&e, (ja, da), (kb, db))
                {
                    blockers.push(e.disc);
                }
            },
        );
        let (r_lo, r_hi) = (self.r_min, self.r_max);
        let excluded = &mut self.pairs[slot as usize].excluded;
        for &c in &blockers {
            pairs::exclude_blocker(excluded, (da, db, &frame), c, r_lo, r_hi);
        }
        self.scratch.blockers = blockers;
        // A front disc within the overlap tolerance of the site at r leaves r excluded: the
        // path of sites would start inside it, so nothing more is claimed.
        if !excluded.contains(r) {
            let end = excluded.through_next_excluded(r);
            excluded.add(r, end);
        }
        self.kill_if_excluded(slot);
    }

    /// Where pair `slot`'s entry goes in bin `b`: the smallest part holding all of its allowed
    /// radii there, its key in that part ([`Potential::key_in`]) and the version of the
    /// exclusions it was keyed from; `None` if it has no allowed radius in the bin (most
    /// calls: always inlined, so that answer costs no call; 0.8 % fewer instructions).
    #[inline(always)]
    fn file(&self, slot: u32, b: usize) -> Option<(u8, u64, u8)> {
        let p = &self.pairs[slot as usize];
        let bin = &self.bins[b];
        // A pair left no radius in the bin is found so without reading its discs.
        let (first, last) = p.excluded.allowed_range(bin.lo(), bin.hi())?;
        let i = bin.part_of(first, last);
        let part = &bin.parts[i];
        // The part holds [first, last], and every radius of the bin outside it is excluded.
        let starts = p.excluded.allowed_starts((first, last));
        let (a, c, frame) = p.frame();
        let key = Self::key_in(starts, (a, c, &frame), part.lo, part.hi)?;
        Some((i as u8, key, p.excluded.version()))
    }

    /// The heap key of a pair in the bin `[lo, hi]`, from the starts of its allowed stretches
    /// there ([`Excluded::allowed_starts`]), its discs and their frame: a `key` such that the
    /// pair's site at any allowed radius r of the bin is no lower than `key + (r − lo)`
    /// ([`bound`]). The site is stable throughout an allowed stretch (initial exclusions), and a
    /// stable site rises at least as fast as the radius: r grows both distances to the centres
    /// at the same rate, so the site moves along the bisector of the two unit vectors `u_a`,
    /// `u_b` from the centres to it, at vertical speed `cos((α − β)/2) / cos((α + β)/2) ≥ 1`,
    /// where `α, β ∈ (0, π/2)` are their angles from the vertical, on either side of it (the
    /// site above both centres and between them in x). So the site at r in the stretch from `s`
    /// is no lower than the site at `s` plus `r − s`. A stable site also lies above both
    /// centres.
    fn key_in(
        starts: impl Iterator<Item = f64>,
        (a, b, frame): (Disc, Disc, &PairFrame),
        lo: f64,
        hi: f64,
    ) -> Option<u64> {
        let floor_key = a.y.max(b.y) - (hi - lo);
        let mut key = f64::INFINITY;
        for s in starts {
            let y = frame
                .site(s)
                .map_or(floor_key, |p| p[1] - 1e-7 * (1.0 + s) - (s - lo));
            key = key.min(y.max(floor_key));
        }
        key.is_finite().then(|| key_bits(key))
    }

    /// Key the pairs waiting for bin `b` that are still alive into its heap.
    fn key_pending(&mut self, b: usize) {
        let mut pending = std::mem::take(&mut self.bins[b].pending);
        for (slot, gen) in pending.drain(..) {
            if self.gens[slot as usize] != gen {
                continue;
            }
            if let Some((i, key, ver)) = self.file(slot, b) {
                self.bins[b].parts[i as usize].heap.push(Reverse(Entry2 {
                    key,
                    slot,
                    gen,
                    ver,
                }));
                self.pushed += 1;
            }
        }
        self.bins[b].pending = pending;
    }

    fn place_on_pair(&mut self, r: f64) -> Option<Placement> {
        let b = self.bin_of(r);
        self.count_search(b);
        if self.bins[b].walked && !self.walk_sites(r, b) {
            self.unwalk(b);
        }
        let path = self.bins[b].path(r);
        self.key_pending(b);
        // Free, stable sites popped so far whose reachability is not yet decided, lowest first
        // (height, then wrapped x; exact ties in the order found), with their wrapped x: a site
        // is walked only once no entry left in the heap can hold a lower one.
        let mut found = std::mem::take(&mut self.scratch.found);
        let mut kept = std::mem::take(&mut self.scratch.kept);
        let mut raised = std::mem::take(&mut self.scratch.raised);
        let mut best: Option<([f64; 2], u32)> = None;
        // The smallest entry of each part holding r with its bound at r, updated as it pops.
        let head = |part: &Part| part.peek().map(|e| (bound(e.key, r, part.lo), e));
        let mut heads = path.map(|i| head(&self.bins[b].parts[i]));
        loop {
            // The entry with the lowest bound at r among the parts holding r.
            let next = heads
                .iter()
                .enumerate()
                .filter_map(|(level, h)| h.map(|(low, e)| (low, level, e)))
                .min_by(|x, y| x.0.total_cmp(&y.0));
            if let Some(&(site, _, slot)) = found.first() {
                if next.is_none_or(|(low, _, _)| low > site[1]) {
                    found.remove(0);
                    if self.reachable(slot, site, r) {
                        best = Some((site, slot));
                        break;
                    }
                    self.exclude_unreachable(slot, r);
                    continue;
                }
            }
            let Some((_, level, top)) = next else {
                break;
            };
            let i = path[level];
            let part = &mut self.bins[b].parts[i];
            part.pop(top);
            heads[level] = head(part);
            if self.gens[top.slot as usize] != top.gen {
                continue;
            }
            let i = i as u8;
            match self.test_pair(top.slot, r, top.ver) {
                Outcome::Site(site) => {
                    let x = self.wrap(site[0]);
                    let at = found.partition_point(|&(s, sx, _)| {
                        s[1] < site[1] || (s[1] == site[1] && sx <= x)
                    });
                    found.insert(at, (site, x, top.slot));
                    kept.push((i, top));
                }
                Outcome::Keep => kept.push((i, top)),
                Outcome::Dead => {}
                Outcome::Refile => {
                    if let Some((j, key, ver)) = self.file(top.slot, b) {
                        if j == i && key <= top.key {
                            kept.push((i, Entry2 { ver, ..top }));
                        } else {
                            raised.push((j, Entry2 { key, ver, ..top }));
                        }
                    }
                }
            }
        }
        if self.bins[b].walked {
            // A walked bin's queues hold only this search's candidates (no pair is pending or
            // filed there), all in the root part's sorted queue.
            let parts = &mut self.bins[b].parts;
            debug_assert!(parts.iter().all(|p| p.heap.is_empty()));
            debug_assert!(parts[1..].iter().all(|p| p.kept.is_empty()));
            parts[0].kept.clear();
        } else {
            self.bins[b].put_back(&kept, &raised);
            self.pushed += raised.len();
        }
        found.clear();
        kept.clear();
        raised.clear();
        (self.scratch.found, self.scratch.kept, self.scratch.raised) = (found, kept, raised);
        let (site, slot) = best?;
        let p = &self.pairs[slot as usize];
        Some(Placement {
            disc: Disc {
                x: self.wrap(site[0]),
                y: site[1],
                r,
            },
            supports: [Some(Support::Disc(p.j)), Some(Support::Disc(p.k))],
        })
    }

    /// Count a search in bin `b`. Once the bin is searched rarely enough that popping its
    /// queues would cost more than walking the boundary ([`WALK_PER_FRONT`]), it is walked
    /// from then on: its queues are dropped and no pair is filed there any more.
    fn count_search(&mut self, b: usize) {
        self.bins[b].searches += 1;
        let searches: usize = self.bins.iter().map(|bin| bin.searches).sum();
        let front = self.front.len() as f64;
        let bin = &mut self.bins[b];
        if !bin.walked
            && bin.searches >= WALK_MIN_SEARCHES
            && searches as f64 > self.walk_per_front * front * bin.searches as f64
        {
            bin.walked = true;
            bin.pending = Vec::new();
            for part in &mut bin.parts {
                part.heap = BinaryHeap::new();
                part.kept = VecDeque::new();
            }
        }
    }

    /// Bin `b` is searched by its queues again, with every live pair pending: read from the
    /// front discs' pair lists (a list left by a disc is empty), each pair once.
    fn unwalk(&mut self, b: usize) {
        let gens = &self.gens;
        let mut pending: Vec<(u32, u16)> = self
            .lists
            .iter()
            .flatten()
            .filter(|&&(slot, _, gen)| gens[slot as usize] == gen)
            .map(|&(slot, _, gen)| (slot, gen))
            .collect();
        pending.sort_unstable();
        pending.dedup();
        self.pushed += pending.len();
        self.bins[b].pending = pending;
        self.bins[b].walked = false;
    }

    /// Fill walked bin `b`'s queue with the candidates for radius `r` along one period of the
    /// unbounded face's boundary ([`Walker::outer_boundary`]), walked from the highest front
    /// disc: every free site reachable from above is where two of its circles meet. The
    /// candidates are the live pairs of circles met one after the other and one apart (a third
    /// circle may cut into a site by less than the overlap tolerance, and the walk steps onto
    /// it) whose site in the walk's frame is stable, each keyed a hair under that site (its
    /// own frame may round differently), so that the search tests them lowest first as it
    /// tests popped entries. `false` when the walk stops before a period.
    fn walk_sites(&mut self, r: f64, b: usize) -> bool {
        let top = self.front.top();
        let mut high: Option<(u32, Disc)> = None;
        // The grid's cells are under 4 r_max tall, so the highest disc's centre lies within
        // 5 r_max of its top.
        self.front
            .for_each_in_band(top - 5.0 * self.r_max, top, 0.0, |e| {
                let t = e.disc.y + e.disc.r;
                if high.is_none_or(|(i, h)| t > h.y + h.r || (t == h.y + h.r && e.id < i)) {
                    high = Some((e.id, e.disc));
                }
            });
        let Some((id, disc)) = high else {
            return false;
        };
        let mut circles = std::mem::take(&mut self.scratch.circles);
        circles.clear();
        circles.push((id, disc));
        let whole = self
            .walker(r)
            .outer_boundary(id, disc, |i, d| circles.push((i, d)));
        if !whole {
            self.scratch.circles = circles;
            return false;
        }
        let lo = self.bins[b].lo();
        let mut entries = std::mem::take(&mut self.bins[b].parts[0].kept);
        for (n, &(ia, a)) in circles.iter().enumerate() {
            for &(ic, c) in circles.iter().skip(n + 1).take(2) {
                let Some(site) =
                    PairAxis::new(a, c).and_then(|x| PairFrame::with_axis(a, c, x).site(r))
                else {
                    continue;
                };
                if !circle::is_stable(site, a, c) || site[1] < r - self.tol {
                    continue;
                }
                let Some(slot) = self.pair_of((ia, a), (ic, c)) else {
                    continue;
                };
                let low = site[1] - 1e-9 * (1.0 + site[1].abs()) - (r - lo);
                entries.push_back(Entry2 {
                    key: key_bits(low),
                    slot,
                    gen: self.gens[slot as usize],
                    ver: self.pairs[slot as usize].excluded.version(),
                });
            }
        }
        entries.make_contiguous().sort_unstable();
        self.bins[b].parts[0].kept = entries;
        self.scratch.circles = circles;
        true
    }

    /// The live pair of the front discs `ia` and `ic` at the images `a` and `c` (which may be
    /// two images of one disc), if there is one.
    fn pair_of(&self, (ia, a): (u32, Disc), (ic, c): (u32, Disc)) -> Option<u32> {
        let ((j, ja), (k, kc)) = if ia < ic || (ia == ic && a.x < c.x) {
            ((ia, a), (ic, c))
        } else {
            ((ic, c), (ia, a))
        };
        let lap = |m: u32, d: Disc| ((d.x - self.discs[m as usize].x) / self.width).round();
        let shift = lap(k, kc) - lap(j, ja);
        if (j == k && shift == 0.0) || !self.in_front(j) {
            return None;
        }
        self.lists[self.links[j as usize] as usize]
            .iter()
            .find(|&&(slot, other, gen)| {
                let p = &self.pairs[slot as usize];
                other == k as u16
                    && self.gens[slot as usize] == gen
                    && (p.j, p.k) == (j, k)
                    && lap(k, p.discs[1]) == shift
            })
            .map(|&(slot, _, _)| slot)
    }

    /// Disc `m` left the front: its pairs die.
    fn leave_front(&mut self, m: u32) {
        let l = std::mem::replace(&mut self.links[m as usize], NOT_FRONT);
        let mut list = std::mem::take(&mut self.lists[l as usize]);
        for (slot, _, gen) in list.drain(..) {
            if self.gens[slot as usize] == gen {
                self.kill(slot);
            }
        }
        self.lists[l as usize] = list;
        self.free_lists.push(l);
    }

    /// Pair `slot` dies: its queue entries go stale and the slot is free.
    fn kill(&mut self, slot: u32) {
        let gen = &mut self.gens[slot as usize];
        *gen = gen.wrapping_add(1);
        self.pairs[slot as usize].excluded = Excluded::default();
        self.free_slots.push(slot);
    }

    /// Whether pair `slot` has no allowed radius left in the sample's range: it can never
    /// hold a disc, so it is killed (its entries in the other bins would each be popped and
    /// filed to nothing: 13 % of the pops at 10^5 discs, s = 0.97). A dead slot holds no
    /// exclusion, so it is never killed twice.
    fn kill_if_excluded(&mut self, slot: u32) -> bool {
        let none = self.pairs[slot as usize]
            .excluded
            .allowed_range(self.r_min, self.r_max)
            .is_none();
        if none {
            self.kill(slot);
        }
        none
    }

    /// Record a placed disc: front, new pairs, burials.
    fn add(&mut self, disc: Disc) {
        let n = self.discs.len() as u32;
        self.discs.push(disc);
        let l = self.free_lists.pop().unwrap_or_else(|| {
            self.lists.push(Vec::new());
            (self.lists.len() - 1) as u32
        });
        self.links.push(l);
        self.front.insert(n, disc);
        if self.floor_shut > self.r_min {
            self.floor_reach.disc_added(disc.x, disc.r);
            self.floor_cover.disc_added(disc);
        }
        let mut partners = std::mem::take(&mut self.scratch.partners);
        self.front
            .for_each_near(disc.x, disc.y, disc.r + 2.0 * self.r_max, |e| {
                if !near(e.disc, disc, 2.0 * self.r_max) {
                    return;
                }
                let shift = ((e.disc.x - self.discs[e.id as usize].x) / self.width).round() as i8;
                if !(e.id == n && shift <= 0) {
                    partners.push((e.id, shift));
                }
            });
        for (m, shift) in partners.drain(..) {
            let (j, k, shift) = if m < n { (m, n, -shift) } else { (n, m, shift) };
            self.new_pair(j, k, shift);
        }
        self.scratch.partners = partners;
        self.bury_around(n);
        self.since_purge += 1;
        if purge_due(self.since_purge, self.pushed, self.held) {
            self.purge();
        }
    }

    fn new_pair(&mut self, j: u32, k: u32, shift: i8) {
        let (a, b) = self.pair_discs(j, k, shift);
        let Some(axis) = PairAxis::new(a, b) else {
            return;
        };
        let frame = PairFrame::with_axis(a, b, axis);
        let p = Pair {
            j,
            k,
            axis,
            excluded: pairs::initial_exclusion((a, b, &frame), self.r_min, self.r_max, self.tol),
            discs: [a, b],
        };
        let Some((first, last)) = p.excluded.allowed_range(self.r_min, self.r_max) else {
            return;
        };
        let slot = match self.free_slots.pop() {
            Some(s) => {
                self.pairs[s as usize] = p;
                s
            }
            None => {
                self.pairs.push(p);
                self.gens.push(0);
                (self.pairs.len() - 1) as u32
            }
        };
        let gen = self.gens[slot as usize];
        for (m, other) in [(j, k), (k, j)] {
            let list = &mut self.lists[self.links[m as usize] as usize];
            if list.len() == list.capacity() {
                let gens = &self.gens;
                list.retain(|&(s, _, g)| gens[s as usize] == g);
            }
            list.push((slot, other as u16, gen));
        }
        // Only the bins `[lo, hi]` with `hi >= first` and `lo <= last` hold an allowed radius:
        // a run, found by counting without a branch per bin (where it starts and ends is not
        // predictable).
        let start = self.edges[1..].iter().filter(|&&hi| hi < first).count();
        let end = self.edges[..self.bins.len()]
            .iter()
            .filter(|&&lo| lo <= last)
            .count();
        for bin in &mut self.bins[start..end.max(start)] {
            if !bin.walked {
                bin.pending.push((slot, gen));
                self.pushed += 1;
            }
        }
    }

    /// Drop queue entries of dead pairs.
    fn purge(&mut self) {
        self.since_purge = 0;
        self.pushed = 0;
        self.held = 0;
        let gens = &self.gens;
        let current = |e: &Entry2| gens[e.slot as usize] == e.gen;
        for bin in &mut self.bins {
            for part in &mut bin.parts {
                part.heap.retain(|Reverse(e)| current(e));
                part.kept.retain(current);
                self.held += part.heap.len() + part.kept.len();
            }
            bin.pending.retain(|&(s, g)| gens[s as usize] == g);
            self.held += bin.pending.len();
        }
    }

    /// Whether disc `m` no longer borders the unbounded face at radius r_min. The points of
    /// every walk that closed here are added to `bounded`, their discs to `closed`. With
    /// `every_arc`, each free arc not known bounded is walked even once one is found on the
    /// unbounded face: done for a new disc, which borders every face it cut off the unbounded
    /// one, so that those faces are found (and the discs that border nothing else leave the
    /// front) at once.
    fn is_buried(&mut self, m: u32, every_arc: bool, closed: &mut Vec<u32>) -> bool {
        let r = self.r_min;
        let disc = self.discs[m as usize];
        let big = disc.r + r;
        let c = [disc.x, disc.y];
        // A free upward ray from the top of the dilated circle (which the ray test also finds
        // covered when a neighbour covers it) proves the disc borders the unbounded face.
        let top_open = self.walker(r).free_up(circle::top(c, big), Some((m, disc)));
        let mut outer = top_open;
        if outer && !every_arc {
            return false;
        }
        let mut covered = std::mem::take(&mut self.scratch.covered);
        covered.clear();
        self.front.for_each_near(disc.x, disc.y, big + r, |e| {
            if e.is_image(m, &disc) {
                return;
            }
            let o = [e.disc.x, e.disc.y];
            covered.extend(circle::covered_diamond(c, big, o, e.disc.r + r));
        });
        covered.extend(circle::floor_covered_diamond(c, big, r));
        let mut arcs = std::mem::take(&mut self.scratch.arcs);
        floor::arc_gaps(&mut covered, &mut arcs);
        self.scratch.covered = covered;
        // Points now covered stay covered: forget them.
        if let Some(known) = self.bounded.get_mut(&m) {
            known.retain(|&mut th| arcs.iter().any(|&(u, v)| in_arc(th, u, v)));
        }
        // Upper arcs first: they are the likely ones to face the open top, and a walk from an
        // arc under the bed may go once around a tunnel before it can say so.
        arcs.sort_by(|a, b| height(0.5 * (b.0 + b.1)).total_cmp(&height(0.5 * (a.0 + a.1))));
        // A walk of the arc `(u, v)` starts at its highest point.
        let start = |u, v| Start::Circle {
            id: m,
            disc,
            dir: circle::undiamond(highest_inner(u, v)),
        };
        for &(u, v) in &arcs {
            // The arc through a top already found open faces the open top: a walk from it
            // starts at that top and answers at once (debug builds check that it does).
            if top_open && in_arc(TOP, u, v) {
                debug_assert_eq!(self.walker(r).walk(start(u, v), |_, _| {}), Reach::Outer);
                continue;
            }
            let seen = self
                .bounded
                .get(&m)
                .is_some_and(|known| known.iter().any(|&th| in_arc(th, u, v)));
            if seen {
                continue;
            }
            let mut visited = std::mem::take(&mut self.scratch.visited);
            visited.clear();
            let reach = self
                .walker(r)
                .walk(start(u, v), |id, t| visited.push((id, t)));
            if reach != Reach::Outer {
                for &(id, th) in &visited {
                    self.bounded.entry(id).or_default().push(th);
                    closed.push(id);
                }
            }
            self.scratch.visited = visited;
            if reach == Reach::Outer {
                outer = true;
                if !every_arc {
                    break;
                }
            }
        }
        self.scratch.arcs = arcs;
        !outer
    }

    /// Remove from the front the discs that the new disc `n` buried.
    fn bury_around(&mut self, n: u32) {
        let d = self.discs[n as usize];
        let r = self.r_min;
        let mut queue = std::mem::take(&mut self.scratch.queue);
        queue.clear();
        queue.push(n);
        self.front.for_each_near(d.x, d.y, d.r + 2.0 * r, |e| {
            if e.id != n && near(e.disc, d, 2.0 * r) {
                queue.push(e.id);
            }
        });
        queue.sort_unstable();
        queue.dedup();
        // A closed face can hold thousands of front discs: membership by set, order by queue.
        let mut queued = std::mem::take(&mut self.scratch.queued);
        queued.clear();
        queued.extend(queue.iter().copied());
        let mut closed = std::mem::take(&mut self.scratch.closed);
        let mut i = 0;
        while i < queue.len() {
            let m = queue[i];
            i += 1;
            if !self.in_front(m) {
                continue;
            }
            if self.is_buried(m, m == n, &mut closed) {
                self.leave_front(m);
                self.bounded.remove(&m);
                let disc = self.discs[m as usize];
                self.front.remove(m, disc);
            }
            for p in closed.drain(..) {
                if queued.insert(p) {
                    queue.push(p);
                }
            }
        }
        (self.scratch.queue, self.scratch.queued, self.scratch.closed) = (queue, queued, closed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    /// One pocket found unreachable at ever smaller radii (each time a wider stretch), with
    /// many narrower stretches of the same pocket at larger radii starting between its left end
    /// and its middle: the widest, smallest-radius one is still found, and holds the others.
    #[test]
    fn a_pocket_seen_at_many_radii_stays_known_dead() {
        let mut p = Potential::new(100.0, 0.01, 0.5);
        for i in (0..40).rev() {
            let r = 0.01 + 0.001 * i as f64;
            let w = 0.5 - 0.01 * i as f64;
            p.add_dead_floor(50.0 - w, 50.0 + w, r);
        }
        assert_eq!(p.dead_floor.len(), 1);
        assert!(p.floor_dead(50.0, 0.01));
        assert!(p.floor_dead(49.6, 0.2));
        assert!(!p.floor_dead(50.0, 0.009));
        assert!(!p.floor_dead(50.6, 0.2));
        // Found in the other order (wide at the smallest radius first: the narrower ones are
        // held by it), and a stretch at a smaller radius that holds no other: both found.
        let mut q = Potential::new(100.0, 0.01, 0.5);
        for i in 0..40 {
            let r = 0.01 + 0.001 * i as f64;
            let w = 0.5 - 0.01 * i as f64;
            q.add_dead_floor(50.0 - w, 50.0 + w, r);
        }
        assert_eq!(q.dead_floor.len(), 1);
        q.add_dead_floor(49.95, 49.96, 0.001);
        assert_eq!(q.dead_floor.len(), 2);
        assert!(q.floor_dead(49.955, 0.001));
        assert!(q.floor_dead(50.0, 0.01));
        assert!(q.floor_dead(49.6, 0.2));
        // A stretch across the periodic edge holds points on both sides of it, until a wider
        // one at a smaller radius takes its place.
        assert!(!q.floor_dead(0.2, 0.05));
        q.add_dead_floor(99.5, 100.5, 0.05);
        assert_eq!(q.dead_floor_wrapping, 1);
        assert!(q.floor_dead(0.2, 0.05) && q.floor_dead(99.7, 0.05));
        assert!(!q.floor_dead(0.6, 0.05) && !q.floor_dead(0.2, 0.04));
        q.add_dead_floor(99.0, 100.7, 0.04);
        assert_eq!(q.dead_floor_wrapping, 1);
        assert!(q.floor_dead(0.6, 0.04) && q.floor_dead(0.2, 0.05));
        q.add_dead_floor(98.0, 99.9, 0.01);
        assert_eq!(q.dead_floor_wrapping, 1);
    }

    #[test]
    fn purges_wait_for_pushes_but_never_longer_than_purge_max() {
        assert!(!purge_due(PURGE_EVERY - 1, 1 << 20, 0));
        assert!(purge_due(PURGE_EVERY, 50, 100));
        assert!(!purge_due(PURGE_EVERY, 49, 100));
        assert!(!purge_due(PURGE_MAX - 1, 0, 100));
        assert!(purge_due(PURGE_MAX, 0, 100));
    }

    /// Queue entries number at most those the last purge left plus those pushed since (every
    /// push is counted), and a purge leaves no entry of a dead pair and counts what it left.
    #[test]
    fn purges_leave_only_live_entries_and_count_them() {
        let mut p = Potential::new(8.0, 0.02, 0.1);
        let mut rng = rng::from_seed(3);
        let mut purges = 0;
        for _ in 0..4000 {
            let r = 0.02 + 0.08 * rng::uniform(&mut rng) * rng::uniform(&mut rng);
            p.place(r, &mut rng);
            let gens = &p.gens;
            let (mut total, mut stale) = (0, 0);
            for bin in &p.bins {
                for part in &bin.parts {
                    let entries = part.heap.iter().map(|Reverse(e)| e).chain(&part.kept);
                    for e in entries {
                        total += 1;
                        stale += usize::from(gens[e.slot as usize] != e.gen);
                    }
                }
                total += bin.pending.len();
                stale += bin
                    .pending
                    .iter()
                    .filter(|&&(s, g)| gens[s as usize] != g)
                    .count();
            }
            assert!(
                total <= p.held + p.pushed,
                "{total} > {} + {}",
                p.held,
                p.pushed
            );
            if p.since_purge == 0 {
                purges += 1;
                assert_eq!((stale, total), (0, p.held));
            }
        }
        assert!(purges > 2, "{purges} purges");
    }

    /// Searching the rarely searched bins by walking the boundary of the unbounded face gives
    /// the same packing, bit for bit, as always popping the queues, over spans, widths and
    /// seeds where walks happen (fails when a walk misses the pair of the lowest site: checked
    /// by dropping the candidates whose first circle has the larger id). Halfway, the walking
    /// engine stops walking and its walked bins go back to their queues ([`Potential::unwalk`],
    /// as after a walk that stops early): it must go on placing as the other does.
    #[test]
    fn walked_bins_place_as_the_queues_do() {
        let mut walks = 0;
        for (seed, width, span) in [(1, 3.0, 0.97), (2, 5.0, 0.9), (3, 8.0, 0.97), (4, 4.0, 0.6)] {
            let (r_max, r_min) = (0.1, 0.1 * (1.0 - span));
            let mut walked = Potential::new(width, r_min, r_max);
            let mut popped = Potential::new(width, r_min, r_max);
            popped.walk_per_front = f64::INFINITY;
            let (mut a, mut b, mut draw) = (
                rng::from_seed(seed),
                rng::from_seed(seed),
                rng::from_seed(seed + 100),
            );
            for n in 0..1500 {
                if n == 750 {
                    walks += walked.bins.iter().filter(|b| b.walked).count();
                    walked.walk_per_front = f64::INFINITY;
                    for b in 0..walked.bins.len() {
                        if walked.bins[b].walked {
                            walked.unwalk(b);
                        }
                    }
                }
                // Many small discs and a few large ones, as in a wide size distribution.
                let u = rng::uniform(&mut draw);
                let r = r_min + (r_max - r_min) * u * u * u;
                let (p, q) = (walked.place(r, &mut a), popped.place(r, &mut b));
                let key =
                    |p: Option<Placement>| p.map(|p| (p.disc.x.to_bits(), p.disc.y.to_bits()));
                assert_eq!(key(p), key(q), "seed {seed}, disc {n}");
                if p.is_none() {
                    break;
                }
            }
        }
        assert!(walks > 0, "no bin was walked");
    }

    /// Every pair whose slot is in use has both discs in the front and an allowed radius, every
    /// list of a front disc holds its pairs in use, and no slot is free twice (fails when a
    /// disc leaves the front with a pair still live, when a list drops a live pair, or when a
    /// pair excluded at every radius lives on).
    #[test]
    fn pairs_die_with_their_discs() {
        let mut p = Potential::new(6.0, 0.02, 0.1);
        let mut rng = rng::from_seed(11);
        for _ in 0..3000 {
            let r = 0.02 + 0.08 * rng::uniform(&mut rng) * rng::uniform(&mut rng);
            p.place(r, &mut rng);
            let free: HashSet<u32> = p.free_slots.iter().copied().collect();
            assert_eq!(free.len(), p.free_slots.len(), "a slot free twice");
            for (s, pair) in p.pairs.iter().enumerate() {
                if free.contains(&(s as u32)) {
                    continue;
                }
                assert!(
                    pair.excluded.allowed_range(p.r_min, p.r_max).is_some(),
                    "pair {s} lives with no allowed radius"
                );
                for m in [pair.j, pair.k] {
                    assert!(p.in_front(m), "pair {s} has disc {m} out of the front");
                    let list = &p.lists[p.links[m as usize] as usize];
                    assert!(
                        list.iter()
                            .any(|&(t, _, g)| t == s as u32 && g == p.gens[s]),
                        "pair {s} not in the list of {m}"
                    );
                }
            }
        }
        assert!(p.front_len() < p.discs.len() / 2, "too few burials to test");
    }

    /// The sweep looks at the same [`DEAD_SCAN`] stretches as the look-up: a wide dead stretch
    /// with k narrow ones (found at a smaller radius, so not dropped as held by it) starting
    /// between its start and the point asked counts only while k < DEAD_SCAN, for both.
    #[test]
    fn dead_sweep_keeps_the_lookup_window() {
        for k in 0..DEAD_SCAN + 3 {
            let mut p = Potential::new(10.0, 0.01, 0.1);
            p.add_dead_floor(4.0, 5.5, 0.05);
            for i in 0..k {
                let a = 4.01 + 0.01 * i as f64;
                p.add_dead_floor(a, a + 0.005, 0.02);
            }
            let mut sweep = p.dead_sweep();
            assert!(!sweep.dead(3.5, 0.06));
            assert_eq!(sweep.dead(5.0, 0.06), k < DEAD_SCAN, "k = {k}");
            assert_eq!(p.floor_dead(5.0, 0.06), k < DEAD_SCAN, "k = {k}");
        }
    }

    proptest::proptest! {
        /// The dead-stretch sweep answers as one look-up per point does: random dead stretches
        /// (some across the periodic edge, many starting close together so that more than
        /// [`DEAD_SCAN`] start left of a point they hold), asked at random points in increasing
        /// order with a few out of order (as the gap across the edge comes) and at random radii.
        #[test]
        fn dead_sweep_matches_one_lookup_per_point(
            stretches in proptest::collection::vec(
                (0.0f64..10.0, 0.0f64..1.5, 0.01f64..0.1, proptest::bool::ANY), 0..60),
            points in proptest::collection::vec(
                (0.0f64..10.0, 0.01f64..0.1, proptest::bool::ANY), 1..80),
            back in proptest::collection::vec(0.0f64..10.0, 0..3),
        ) {
            let mut p = Potential::new(10.0, 0.01, 0.1);
            for &(a, w, r, shared) in &stretches {
                let a = if shared { 4.0 + 0.01 * a } else { a };
                p.add_dead_floor(a, a + w, r);
            }
            let mut points: Vec<(f64, f64)> = points
                .into_iter()
                .map(|(x, r, near)| (if near { 4.0 + 0.2 * x } else { x }, r))
                .collect();
            points.sort_by(|x, y| x.0.total_cmp(&y.0));
            for (i, &x) in back.iter().enumerate() {
                let at = (i * 7) % points.len();
                points.insert(at, (x, points[at].1));
            }
            let mut sweep = p.dead_sweep();
            for &(x, r) in &points {
                proptest::prop_assert_eq!(sweep.dead(x, r), p.floor_dead(x, r), "x {} r {}", x, r);
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: 1024,
            ..proptest::prelude::ProptestConfig::default()
        })]

        /// A pair's heap key bounds its site from below at every radius of the bin whose site
        /// is stable, by [`bound`]: pairs of discs in random positions with up to three
        /// blockers excluding radii (so that allowed stretches start inside the bin), bins of
        /// random range, 400 radii each. A key that assumed the site rises faster than the
        /// radius (`(s − lo)` taken 1.5 times) fails it.
        #[test]
        fn key_bounds_the_site_at_every_stable_radius(
            (ra, rb) in (0.02f64..0.5, 0.02f64..0.5),
            (dx, dy, gap) in (-1.0f64..1.0, -1.0f64..1.0, 0.0f64..1.0),
            blockers in proptest::collection::vec((-1.0f64..2.0, -0.5f64..1.5, 0.02f64..0.5), 0..4),
            (lo, ratio) in (0.02f64..0.5, 1.0f64..1.6),
        ) {
            let (r_min, r_max) = (0.02, 0.5);
            let hi = (lo * ratio).min(r_max);
            let a = Disc { x: 0.0, y: 0.5, r: ra };
            let len = (dx * dx + dy * dy).sqrt().max(1e-3);
            let d = ra + rb + gap;
            let b = Disc { x: d * dx / len, y: 0.5 + d * dy / len, r: rb };
            // Centres one above the other have no site at any radius: no pair is made.
            let Some(frame) = PairFrame::new(a, b) else {
                return Ok(());
            };
            let mut ex = pairs::initial_exclusion((a, b, &frame), r_min, r_max, 0.0);
            for &(x, y, r) in &blockers {
                let c = Disc { x, y, r };
                if !near(c, a, 0.0) && !near(c, b, 0.0) {
                    pairs::exclude_blocker(&mut ex, (a, b, &frame), c, r_min, r_max);
                }
            }
            let starts = ex.allowed_range(lo, hi).into_iter().flat_map(|fl| ex.allowed_starts(fl));
            let Some(key) = Potential::key_in(starts, (a, b, &frame), lo, hi)
            else {
                return Ok(());
            };
            for i in 0..=400 {
                let r = lo + (hi - lo) * i as f64 / 400.0;
                let Some(site) = frame.site(r) else {
                    continue;
                };
                if ex.contains(r) || !circle::is_stable(site, a, b) {
                    continue;
                }
                let low = bound(key, r, lo);
                proptest::prop_assert!(site[1] >= low, "r {r}: site {site:?} below {low}");
            }
        }

        /// The stretch found around one floor point is the gap of the whole floor's union of
        /// floor exclusions that holds it (to rounding, which the union's wrapping to the box
        /// may change), and a covered point is covered there: beds of up to 79 discs in
        /// boxes 5 to 80 largest radii wide, sparse and full floors, points across the box.
        #[test]
        fn floor_stretch_is_the_gap_holding_the_point(
            seed in proptest::prelude::any::<u64>(),
            n in 0usize..80,
            width in 2.5f64..40.0,
            r in 0.02f64..0.5,
            us in proptest::collection::vec(0.0f64..1.0, 1..16),
        ) {
            let mut rng = rng::from_seed(seed);
            let mut p = Potential::new(width, 0.02, 0.5);
            for _ in 0..n {
                if p.place(0.02 + 0.48 * rng::uniform(&mut rng), &mut rng).is_none() {
                    break;
                }
            }
            let mut covered = Vec::new();
            p.floor_covered(r, None, &mut covered);
            let gaps = floor::circle_gaps(&mut covered, width);
            let eps = 1e-9 * width;
            for u in us {
                let x = u * width;
                let near_end = gaps.iter().any(|&(a, b)| {
                    [a, b, a - width, b - width].iter().any(|&e| (e - x).abs() < eps)
                });
                if near_end {
                    continue;
                }
                let holding = gaps.iter().find_map(|&(a, b)| {
                    [0.0, -width]
                        .into_iter()
                        .find(|&s| a + s < x && x < b + s)
                        .map(|s| (a + s, b + s))
                });
                match (p.floor_stretch_at(x, r), holding) {
                    (None, None) => {}
                    (Some((a, b)), Some((ga, gb))) => {
                        proptest::prop_assert!(
                            (a - ga).abs() < eps && (b - gb).abs() < eps,
                            "x {x}: found ({a}, {b}), gap ({ga}, {gb})"
                        );
                    }
                    (found, gap) => {
                        proptest::prop_assert!(false, "x {x}: found {found:?}, gap {gap:?}")
                    }
                }
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: 128,
            ..proptest::prelude::ProptestConfig::default()
        })]

        /// The free reachable floor found within the stretches kept from an earlier
        /// whole-floor enumeration (kept however many) is that of the whole floor, bit for
        /// bit: an enumeration before every placement of beds of up to 200 discs, at a random
        /// radius each, in boxes 5 to 40 largest radii wide, until the floor shuts. Windows
        /// narrowed below the stretches' ends, or gaps taken outside the windows, fail it.
        #[test]
        fn floor_found_within_the_open_stretches_is_the_whole_floors(
            seed in proptest::prelude::any::<u64>(),
            n in 1usize..200,
            width in 2.5f64..20.0,
        ) {
            let mut rng = rng::from_seed(seed);
            let mut p = Potential::new(width, 0.02, 0.5);
            p.floor_open_max = usize::MAX;
            for _ in 0..n {
                if p.floor_shut <= p.r_min {
                    break;
                }
                let q = 0.02 + 0.48 * rng::uniform(&mut rng);
                let whole = floor::canonical_pieces(&p.reachable_gaps(q, None), width);
                proptest::prop_assert_eq!(p.floor_pieces(q), whole);
                if p.place(0.02 + 0.48 * rng::uniform(&mut rng), &mut rng).is_none() {
                    break;
                }
            }
        }
    }
}
