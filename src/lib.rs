//! polypack: dense packings of polydisperse discs by geometric deposition, after Voivret,
//! Radjaï, Delenne & El Youssoufi, *Space-filling properties of polydisperse granular media*,
//! Phys. Rev. E 76, 021301 (2007), streamed as they are built.
//!
//! The science core ([`geometry`], [`psd`], [`deposit`], [`analysis`]) has no middleware
//! dependency.

pub mod analysis;
pub mod cli;
pub mod config;
pub mod deposit;
pub mod geometry;
pub mod msgs;
pub mod node;
pub mod output;
pub mod plot;
pub mod psd;
#[cfg(feature = "mcap")]
pub mod record;
pub mod rng;
pub mod sweep;
pub mod transport;
pub mod validate;
