//! The files of one packing, as `polypack pack` (and `polypack request`) write them:
//! `particles.csv`, `packing.json`, `descriptors.json` and the snapshot picture. Each file is
//! written atomically.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{atomic, particles_csv, snapshot, OutputError};
use crate::analysis::{self, AnalysisError, DescribeParams, Descriptors};
use crate::deposit::{PackSpec, Protocol};
use crate::geometry::{Particle, PeriodicBox};
use crate::psd::{c_u_sample, Psd, Spacing};

/// Contents of `packing.json`: the box and every parameter that fixed the packing.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PackingInfo {
    /// Box width L (same unit as the diameters).
    pub box_width: f64,
    /// Height of the floor (always 0).
    pub floor_y: f64,
    /// The box is periodic in x (always true).
    pub periodic_x: bool,
    /// Deposition protocol.
    pub protocol: Protocol,
    /// Size span s.
    pub span: f64,
    /// Shape parameter a.
    pub a: f64,
    /// Shape parameter b.
    pub b: f64,
    /// Seed of the random generator.
    pub seed: u64,
    /// Number of discs deposited.
    pub n_particles: usize,
    /// Smallest diameter of the distribution.
    pub d_min: f64,
    /// Largest diameter of the distribution.
    pub d_max: f64,
    /// Number of classes N_c.
    pub classes: u32,
    /// Class spacing.
    pub spacing: Spacing,
    /// N_plc_min.
    pub per_class_min: u64,
    /// N_p_min.
    pub n_min: u64,
    /// N_p_max.
    pub n_max: u64,
    /// Box width in units of d_max, as requested.
    pub width: f64,
}

impl PackingInfo {
    /// The record of a packing of `n_particles` discs built from `spec`.
    pub fn new(spec: &PackSpec, psd: &Psd, n_particles: usize) -> Self {
        let p = psd.params();
        Self {
            box_width: spec.width * psd.d_max(),
            floor_y: 0.0,
            periodic_x: true,
            protocol: spec.protocol,
            span: p.span,
            a: p.a,
            b: p.b,
            seed: spec.seed,
            n_particles,
            d_min: psd.d_min(),
            d_max: psd.d_max(),
            classes: p.classes,
            spacing: p.spacing,
            per_class_min: p.per_class_min,
            n_min: p.n_min,
            n_max: p.n_max,
            width: spec.width,
        }
    }
}

/// Every descriptor of a packing of `psd` in a box of width `box_width`, with both C_u filled.
pub fn describe(
    particles: &[Particle],
    box_width: f64,
    psd: &Psd,
) -> Result<Descriptors, AnalysisError> {
    let mut d = analysis::describe(particles, box_width, &DescribeParams::default())?;
    d.c_u_analytic = Some(psd.c_u_analytic());
    let diameters: Vec<f64> = particles.iter().map(|p| p.diameter).collect();
    d.c_u_sample = c_u_sample(&diameters);
    Ok(d)
}

/// What [`write_dir`] wrote.
#[derive(Debug)]
pub struct Written {
    /// The descriptors, or why they are undefined (then `descriptors.json` holds the reason).
    pub descriptors: Result<Descriptors, AnalysisError>,
    /// The snapshot picture (SVG or PNG).
    pub snapshot: PathBuf,
}

/// Write the four outputs of a finished packing into `dir` (which must exist).
pub fn write_dir(
    dir: &Path,
    spec: &PackSpec,
    psd: &Psd,
    particles: &[Particle],
) -> Result<Written, OutputError> {
    let info = PackingInfo::new(spec, psd, particles.len());
    particles_csv::write(&dir.join("particles.csv"), particles)?;
    let json = |v: serde_json::Result<String>| v.map(|s| s + "\n").unwrap_or_default();
    atomic::write_file(
        &dir.join("packing.json"),
        json(serde_json::to_string_pretty(&info)).as_bytes(),
    )?;
    let descriptors = describe(particles, info.box_width, psd);
    let text = match &descriptors {
        Ok(d) => json(serde_json::to_string_pretty(d)),
        Err(e) => json(serde_json::to_string_pretty(
            &serde_json::json!({ "error": e.to_string() }),
        )),
    };
    atomic::write_file(&dir.join("descriptors.json"), text.as_bytes())?;
    let counts = match &descriptors {
        Ok(d) => d.contact_counts.clone(),
        Err(_) => {
            let c = analysis::find_contacts(
                particles,
                PeriodicBox::new(info.box_width),
                DescribeParams::default().contact_tolerance,
            );
            analysis::contact_counts(&c, particles.len())
        }
    };
    let snapshot = snapshot::write(particles, info.box_width, &counts, &dir.join("snapshot"))?;
    Ok(Written {
        descriptors,
        snapshot,
    })
}
