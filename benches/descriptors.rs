//! Descriptors of a 10^6-disc packing (target ≤ 2 s): `cargo bench --no-default-features
//! --bench descriptors`.
//!
//! The packing is synthetic, built in well under a second: a triangular lattice of unit
//! spacing, 1000 × 1000, periodic in x (L = 1000), each centre jittered by up to 0.1 in x and
//! y, and each radius set to half the distance to its nearest lattice neighbour, shrunk for 30 %
//! of the discs by a factor uniform in [0.3, 1). Radii never exceed half of any neighbour
//! distance, so no two discs overlap; mutual nearest neighbours of full size touch.

use criterion::{criterion_group, criterion_main, Criterion};
use polypack::analysis::{describe, DescribeParams};
use polypack::geometry::{Particle, PeriodicBox};
use polypack::rng::{from_seed, uniform};
use std::hint::black_box;
use std::time::Duration;

const NX: usize = 1000;
const NY: usize = 1000;

fn packing() -> Vec<Particle> {
    let mut rng = from_seed(7);
    let h = 3f64.sqrt() / 2.0;
    let bx = PeriodicBox::new(NX as f64);
    let pos: Vec<(f64, f64)> = (0..NY * NX)
        .map(|n| {
            let (i, k) = (n % NX, n / NX);
            let jx = 0.2 * (uniform(&mut rng) - 0.5);
            let jy = 0.2 * (uniform(&mut rng) - 0.5);
            let x = i as f64 + 0.5 * (k % 2) as f64 + jx;
            (bx.wrap(x), 1.0 + k as f64 * h + jy)
        })
        .collect();
    let at = |i: i64, k: usize| pos[k * NX + i.rem_euclid(NX as i64) as usize];
    (0..NY * NX)
        .map(|n| {
            let (i, k) = ((n % NX) as i64, n / NX);
            let (x, y) = pos[n];
            // Lattice neighbours: same row i ± 1; rows k ± 1 at i and i − 1 (even k) or i + 1.
            let side = if k % 2 == 0 { -1 } else { 1 };
            let mut near = vec![at(i - 1, k), at(i + 1, k)];
            for kk in [k.wrapping_sub(1), k + 1] {
                if kk < NY {
                    near.push(at(i, kk));
                    near.push(at(i + side, kk));
                }
            }
            let dist = near
                .iter()
                .map(|&(xn, yn)| bx.dx(x, xn).hypot(yn - y))
                .fold(f64::INFINITY, f64::min);
            let shrink = if uniform(&mut rng) < 0.3 {
                0.3 + 0.7 * uniform(&mut rng)
            } else {
                1.0
            };
            Particle {
                id: n as u32,
                x,
                y,
                diameter: dist * shrink,
                supports: [None, None],
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let ps = packing();
    let params = DescribeParams::default();
    let d = describe(&ps, NX as f64, &params).expect("descriptors of the synthetic packing");
    eprintln!(
        "10^6 discs: window {:?}, rho = {:.4}, z = {:.3}, n_contacts = {}",
        d.window, d.solid_fraction, d.coordination, d.n_contacts
    );
    let mut g = c.benchmark_group("descriptors");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("describe_1e6", |b| {
        b.iter(|| describe(black_box(&ps), NX as f64, &params))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
