//! Deposition engine (SPEC §2–3, paper Sec. II C): discs placed one at a time in the
//! shuffled order of a size distribution, by the random or the potential-based protocol,
//! in a box periodic in x with a flat floor. The engine is a stream: [`Deposition`] yields
//! each [`Particle`] the moment it is placed, so `pack`, the node and the sweep all consume
//! the same sequence.
//!
//! Randomness: one [`PackRng`] seeded from the packing's seed draws first the diameters
//! (per class, then shuffled: [`crate::psd::Psd::sample`]), then every deposition choice
//! (random protocol: the drop abscissa and exact-tie sides; potential-based: the floor draws).

pub mod circle;
pub mod cover;
pub mod floor;
pub mod floor_cover;
pub mod floor_reach;
pub mod grid;
pub mod pairs;
pub mod potential;
pub mod random;
pub mod walk;

use crate::geometry::{Particle, PeriodicBox};
use crate::psd::{Psd, PsdError, PsdParams};
use crate::rng::{self, PackRng};
use crate::validate::{check_range, ParamError};
use potential::{Placement, Potential};
use random::RandomFall;

/// Smallest box width, in units of d_max.
pub const MIN_WIDTH: f64 = 2.0;
/// Largest box width, in units of d_max.
pub const MAX_WIDTH: f64 = 1e6;

/// How each disc finds its place.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Protocol {
    /// Vertical fall at a random abscissa, then rolling to a stable rest (paper's "random").
    Random,
    /// Lowest stable reachable site (paper's "potential-based", a greedy minimum of Σ y).
    Potential,
}

impl std::str::FromStr for Protocol {
    type Err = ParamError;
    fn from_str(s: &str) -> Result<Self, ParamError> {
        match s {
            "random" => Ok(Protocol::Random),
            "potential" => Ok(Protocol::Potential),
            _ => Err(ParamError::new("protocol", s, "random or potential")),
        }
    }
}

impl std::fmt::Display for Protocol {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Protocol::Random => "random",
            Protocol::Potential => "potential",
        })
    }
}

/// Everything that fixes a packing: same spec, same packing, bit for bit.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PackSpec {
    /// The size distribution and its sampling.
    pub psd: PsdParams,
    /// The deposition protocol.
    pub protocol: Protocol,
    /// Box width in units of d_max, in `[2, 10^6]`.
    pub width: f64,
    /// Seed of the one random generator.
    pub seed: u64,
}

/// Why a deposition cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DepositError {
    /// The size distribution is invalid or not accessible.
    #[error(transparent)]
    Psd(#[from] PsdError),
    /// A deposition parameter is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// No stable reachable site exists for a disc (potential-based protocol). This happens only
    /// in boxes a few d_max wide, where every two-disc site can be screened or unstable; the
    /// deposition stops there rather than break the SPEC's rules.
    #[error("no stable reachable site for disc {id} of diameter {diameter}")]
    NoSite {
        /// The disc's id.
        id: u32,
        /// Its diameter.
        diameter: f64,
    },
}

enum Engine {
    Random(Box<RandomFall>),
    Potential(Box<Potential>),
}

/// A deposition in progress: an iterator over the placed discs, in deposition order.
pub struct Deposition {
    diameters: Vec<f64>,
    next: usize,
    rng: PackRng,
    bx: PeriodicBox,
    engine: Engine,
}

/// Check a box width in units of d_max.
pub fn check_width(width: f64) -> Result<f64, ParamError> {
    check_range("width", width, MIN_WIDTH, false, MAX_WIDTH, false)
}

impl Deposition {
    /// Validate `spec`, draw the diameters and set up an empty bed.
    pub fn new(spec: &PackSpec) -> Result<Self, DepositError> {
        Self::from_psd(spec, &Psd::new(spec.psd)?)
    }

    /// [`Deposition::new`] with the distribution already built from `spec.psd`.
    pub fn from_psd(spec: &PackSpec, psd: &Psd) -> Result<Self, DepositError> {
        check_width(spec.width)?;
        let mut rng = rng::from_seed(spec.seed);
        let diameters = psd.sample(&mut rng);
        Ok(Self::with_diameters(
            spec.protocol,
            spec.width * psd.d_max(),
            diameters,
            rng,
        ))
    }

    /// A deposition of the given diameters, in this order, in a box of absolute width
    /// `width` (which must be at least twice the largest diameter), drawing from `rng`.
    pub fn with_diameters(
        protocol: Protocol,
        width: f64,
        diameters: Vec<f64>,
        rng: PackRng,
    ) -> Self {
        let r_max = 0.5 * diameters.iter().copied().fold(0.0, f64::max);
        let r_min = 0.5 * diameters.iter().copied().fold(f64::INFINITY, f64::min);
        let engine = match protocol {
            Protocol::Random => Engine::Random(Box::new(RandomFall::new(width, &diameters))),
            Protocol::Potential => Engine::Potential(Box::new(Potential::new(
                width,
                r_min.min(r_max).max(f64::MIN_POSITIVE),
                r_max.max(f64::MIN_POSITIVE),
            ))),
        };
        Self {
            diameters,
            next: 0,
            rng,
            bx: PeriodicBox::new(width),
            engine,
        }
    }

    /// Total number of discs this deposition places.
    pub fn total(&self) -> usize {
        self.diameters.len()
    }

    /// Discs placed so far.
    pub fn placed(&self) -> usize {
        self.next
    }

    /// The box.
    pub fn periodic_box(&self) -> PeriodicBox {
        self.bx
    }

    /// The diameters in deposition order.
    pub fn diameters(&self) -> &[f64] {
        &self.diameters
    }

    /// Random-protocol discs left wedged where the SPEC's pivot rule had no move (0 for the
    /// potential-based protocol).
    pub fn wedged(&self) -> u64 {
        match &self.engine {
            Engine::Random(r) => r.wedged(),
            Engine::Potential(_) => 0,
        }
    }

    /// Discs of the potential-based front (0 for the random protocol).
    pub fn front_len(&self) -> usize {
        match &self.engine {
            Engine::Random(_) => 0,
            Engine::Potential(p) => p.front_len(),
        }
    }
}

impl Iterator for Deposition {
    type Item = Result<Particle, DepositError>;

    fn next(&mut self) -> Option<Self::Item> {
        let d = *self.diameters.get(self.next)?;
        let id = self.next as u32;
        self.next += 1;
        let r = 0.5 * d;
        let placed: Option<Placement> = match &mut self.engine {
            Engine::Random(e) => Some(e.place(r, &mut self.rng)),
            Engine::Potential(e) => e.place(r, &mut self.rng),
        };
        Some(match placed {
            Some(p) => Ok(Particle {
                id,
                x: p.disc.x,
                y: p.disc.y,
                diameter: d,
                supports: p.supports,
            }),
            None => {
                self.next = self.diameters.len();
                Err(DepositError::NoSite { id, diameter: d })
            }
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.diameters.len() - self.next;
        (n, Some(n))
    }
}
