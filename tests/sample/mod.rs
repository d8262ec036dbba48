//! Seeded diameter sequences for the engine tests: a 4-class distribution (d_max = 1, at
//! least one disc per class) drawn with the packing's own generator, cut to the first `n` discs.
//! Returns the diameters in deposition order and the generator as the engine would get it.

use polypack::psd::{Psd, PsdError, PsdParams, Spacing};
use polypack::rng::{self, PackRng};

/// The first `n` diameters of the seeded sample of span `span`, shape `(a, b)`, class
/// spacing `spacing`, and the generator after drawing them.
pub fn diameters(
    span: f64,
    a: f64,
    b: f64,
    spacing: Spacing,
    n: usize,
    seed: u64,
) -> Result<(Vec<f64>, PackRng), PsdError> {
    let params = PsdParams {
        span,
        a,
        b,
        d_max: 1.0,
        classes: 4,
        spacing,
        per_class_min: 1,
        n_min: n as u64,
        n_max: 10_000_000,
    };
    let psd = Psd::new(params)?;
    let mut rng = rng::from_seed(seed);
    let mut d = psd.sample(&mut rng);
    d.truncate(n);
    Ok((d, rng))
}
