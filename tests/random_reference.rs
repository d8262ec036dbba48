//! Differential test of the random protocol: the engine (cover grid, arc searched chunk by
//! chunk, chord and bounding-square screens) against a brute-force reference of the same rule
//! that scans every image of every placed disc at every step. Same seed, same diameters: the
//! positions and supports must agree bit for bit.
//!
//! The rule (SPEC §3 "Random", with the engine's documented choices): drop at `x ~ U[0, L)`;
//! fall to the highest cap (exact ties: the higher centre, then the left one); roll downhill on
//! the side landed on (exact tie: side drawn) to the first entry into another disc (travel
//! measured in diamond angles; an entry, the equator or the floor line within 1e-9 of that
//! behind the start counts as met at once; exact ties: the smaller id; a disc before the floor)
//! or the floor; off the equator fall again; on a contact rest on the first stable pair of the
//! touching discs, else pivot on the one whose contact is nearest below the centre, or stay
//! wedged when that roll is blocked at once.

mod sample;

use polypack::deposit::circle::{self, Turn};
use polypack::deposit::{Deposition, Protocol};
use polypack::geometry::{Disc, Particle, PeriodicBox, Support};
use polypack::psd::Spacing;
use polypack::rng::{self, PackRng};
const SAME_CONTACT: f64 = 1e-9;
const MAX_STEPS: usize = 10_000;

/// A placed disc as seen from the current frame: id and image.
#[derive(Clone, Copy, Debug)]
struct Img {
    id: u32,
    d: Disc,
}

fn same(a: &Img, b: &Img) -> bool {
    a.id == b.id && (a.d.x - b.d.x).abs() < 1e-9
}

enum Motion {
    Fall(f64, f64, Option<Img>),
    Roll(Img, [f64; 2], Turn),
}

type Rest = ([f64; 2], [Option<Support>; 2]);

struct Reference {
    width: f64,
    placed: Vec<Disc>,
}

impl Reference {
    /// Every image of every placed disc with a shift of up to three box widths.
    fn images(&self) -> impl Iterator<Item = Img> + '_ {
        self.placed.iter().enumerate().flat_map(move |(id, d)| {
            (-3..=3).map(move |k| Img {
                id: id as u32,
                d: Disc {
                    x: d.x + k as f64 * self.width,
                    ..*d
                },
            })
        })
    }

    fn side(x: f64, cx: f64, rng: &mut PackRng) -> Turn {
        if x > cx || (x == cx && rng::uniform(rng) < 0.5) {
            Turn::Clockwise
        } else {
            Turn::CounterClockwise
        }
    }

    fn fall(&self, x: f64, from_y: f64, skip: Option<Img>, r: f64) -> Option<(Img, f64)> {
        let limit = from_y + 1e-12 * (1.0 + from_y.abs().min(1e300));
        let mut best: Option<(Img, f64)> = None;
        for e in self.images() {
            if skip.is_some_and(|s| same(&s, &e)) {
                continue;
            }
            let big = e.d.r + r;
            let dx = x - e.d.x;
            if dx.abs() >= big {
                continue;
            }
            let cap = e.d.y + (big * big - dx * dx).sqrt();
            let higher_left = |b: &Img| e.d.y > b.d.y || (e.d.y == b.d.y && e.d.x < b.d.x);
            if cap <= limit && best.is_none_or(|(b, y)| cap > y || (cap == y && higher_left(&b))) {
                best = Some((e, cap));
            }
        }
        best
    }

    fn roll(
        &self,
        on: Img,
        from: [f64; 2],
        turn: Turn,
        r: f64,
        rng: &mut PackRng,
    ) -> Result<Motion, Rest> {
        let c = [on.d.x, on.d.y];
        let big = on.d.r + r;
        let ahead = if turn == Turn::Clockwise { -1.0 } else { 1.0 };
        let start = [(from[0] - c[0]) / big, (from[1] - c[1]) / big];
        let t0 = circle::diamond(start);
        let equator = [-ahead, 0.0];
        // Travel to a point a rounding error behind the start is none.
        let travel = |w: [f64; 2]| match circle::diamond_sweep(t0, w, turn) {
            d if d > 4.0 - SAME_CONTACT => 0.0,
            d => d,
        };
        let mut best = travel(equator);
        let mut best_dir = equator;
        let mut hit: Option<Option<Img>> = None;
        for e in self.images() {
            if same(&e, &on) {
                continue;
            }
            let Some(w) = circle::entry_direction(c, big, [e.d.x, e.d.y], e.d.r + r, turn) else {
                continue;
            };
            let d = circle::diamond_sweep(t0, w, turn);
            let (d, w) = if d > 4.0 - SAME_CONTACT {
                (0.0, start)
            } else {
                (d, w)
            };
            let wins = match hit {
                Some(Some(h)) => d < best || (d == best && e.id < h.id),
                _ => d <= best,
            };
            if wins {
                (best, best_dir) = (d, w);
                hit = Some(Some(e));
            }
        }
        let s = (r - c[1]) / big;
        if s > -1.0 && s < 1.0 {
            let f = [-ahead * ((1.0 - s) * (1.0 + s)).sqrt(), s];
            if travel(f) < best {
                best_dir = f;
                hit = Some(None);
            }
        }
        let q = [c[0] + big * best_dir[0], c[1] + big * best_dir[1]];
        match hit {
            None => Ok(Motion::Fall(q[0], q[1], Some(on))),
            Some(None) => Err((
                [q[0], r],
                [Some(Support::Disc(on.id)), Some(Support::Floor)],
            )),
            Some(Some(k)) => self.settle(q, on, k, r, rng),
        }
    }

    fn settle(
        &self,
        q: [f64; 2],
        on: Img,
        k: Img,
        r: f64,
        rng: &mut PackRng,
    ) -> Result<Motion, Rest> {
        let mut touching = vec![on, k];
        for e in self.images() {
            let big = e.d.r + r;
            let gap = (e.d.x - q[0]).hypot(e.d.y - q[1]) - big;
            if gap.abs() <= 1e-9 * big && !touching.iter().any(|t| same(t, &e)) {
                touching.push(e);
            }
        }
        touching[2..].sort_by_key(|e| e.id);
        let support = |e: &Img| Some(Support::Disc(e.id));
        for (i, a) in touching.iter().enumerate() {
            for b in &touching[i + 1..] {
                if circle::is_stable(q, a.d, b.d) {
                    return Err((q, [support(a), support(b)]));
                }
            }
        }
        let below = |s: &Img| {
            let cp = circle::contact_point(q, s.d);
            (cp[1] < q[1]).then(|| (cp[0] - q[0]).abs())
        };
        let Some((_, pivot)) = touching
            .iter()
            .filter_map(|e| below(e).map(|d| (d, *e)))
            .min_by(|a, b| a.0.total_cmp(&b.0))
        else {
            return Ok(Motion::Fall(q[0], q[1], Some(on)));
        };
        let turn = Self::side(q[0], pivot.d.x, rng);
        let (pc, pbig) = ([pivot.d.x, pivot.d.y], pivot.d.r + r);
        let t0 = circle::diamond([(q[0] - pc[0]) / pbig, (q[1] - pc[1]) / pbig]);
        let blocker = touching.iter().find(|o| {
            !same(o, &pivot)
                && circle::entry_direction(pc, pbig, [o.d.x, o.d.y], o.d.r + r, turn).is_some_and(
                    |w| {
                        let d = circle::diamond_sweep(t0, w, turn);
                        !(SAME_CONTACT..=4.0 - SAME_CONTACT).contains(&d)
                    },
                )
        });
        if let Some(o) = blocker {
            return Err((q, [support(&pivot), support(o)]));
        }
        Ok(Motion::Roll(pivot, q, turn))
    }

    fn place(&mut self, r: f64, rng: &mut PackRng) -> (Disc, [Option<Support>; 2]) {
        let mut motion = Motion::Fall(rng::uniform(rng) * self.width, f64::INFINITY, None);
        let mut done = None;
        for _ in 0..MAX_STEPS {
            let next = match motion {
                Motion::Fall(x, from_y, skip) => match self.fall(x, from_y, skip, r) {
                    Some((e, y)) if y > r => {
                        let turn = Self::side(x, e.d.x, rng);
                        Ok(Motion::Roll(e, [x, y], turn))
                    }
                    _ => Err(([x, r], [Some(Support::Floor), None])),
                },
                Motion::Roll(on, from, turn) => self.roll(on, from, turn, r, rng),
            };
            match next {
                Ok(m) => motion = m,
                Err(rest) => {
                    done = Some(rest);
                    break;
                }
            }
        }
        let (p, supports) = done.unwrap_or(match motion {
            Motion::Roll(on, from, _) => (from, [Some(Support::Disc(on.id)), None]),
            Motion::Fall(x, ..) => ([x, r], [Some(Support::Floor), None]),
        });
        let disc = Disc {
            x: PeriodicBox::new(self.width).wrap(p[0]),
            y: p[1],
            r,
        };
        self.placed.push(disc);
        (disc, supports)
    }
}

fn diameters(span: f64, a: f64, b: f64, n: usize, seed: u64) -> (Vec<f64>, PackRng) {
    sample::diameters(span, a, b, Spacing::Geometric, n, seed).unwrap()
}

fn compare(span: f64, a: f64, b: f64, n: usize, width: f64, seed: u64) {
    let (d, rng) = diameters(span, a, b, n, seed);
    let fast: Vec<Particle> =
        Deposition::with_diameters(Protocol::Random, width, d.clone(), rng.clone())
            .collect::<Result<_, _>>()
            .unwrap();
    let mut reference = Reference {
        width,
        placed: Vec::new(),
    };
    let mut rng = rng;
    for (i, (p, &di)) in fast.iter().zip(&d).enumerate() {
        let (disc, supports) = reference.place(0.5 * di, &mut rng);
        assert!(
            p.x == disc.x && p.y == disc.y && p.supports == supports,
            "span {span}, width {width}, seed {seed}: disc {i} at ({}, {}) {:?}, reference \
             ({}, {}) {supports:?}",
            p.x,
            p.y,
            p.supports,
            disc.x,
            disc.y
        );
    }
}

#[test]
fn engine_matches_brute_force_reference() {
    let mut cases = 0;
    for (k, span) in [0.0, 0.3, 0.6, 0.8, 0.9, 0.97].into_iter().enumerate() {
        for (j, width) in [2.0, 3.5, 8.0, 20.0].into_iter().enumerate() {
            let seed = 1000 + 10 * k as u64 + j as u64;
            compare(span, 1.0, 1.0, 300, width, seed);
            cases += 1;
        }
    }
    for (seed, (a, b)) in [(0.5, 3.0), (3.0, 0.5), (2.0, 2.0)].into_iter().enumerate() {
        compare(0.9, a, b, 300, 6.0, 7 + seed as u64);
        cases += 1;
    }
    assert_eq!(cases, 27);
}

#[test]
fn monodisperse_exact_contacts_match() {
    // Equal discs build exact lattice contacts, the home of every tie rule.
    for seed in 0..6 {
        compare(0.0, 1.0, 1.0, 300, 5.0, seed);
    }
}
