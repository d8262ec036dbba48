//! Parameter sweeps for the paper's figures (`polypack sweep`): a grid of depositions from a
//! TOML [`config`], run in parallel (one deposition per thread, a rayon pool over all cores),
//! each appended to the [`results`] files as soon as it finishes, so that a killed sweep
//! resumes where it stopped: on start the rows already written are read back and their
//! depositions skipped.
//!
//! Descriptors use [`DescribeParams::default`](crate::analysis::DescribeParams::default) (SPEC §4). A deposition whose engine or
//! descriptors fail is recorded as a row with its error (it would fail again) and reported.

pub mod config;
pub mod results;

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::deposit::{Deposition, PackSpec};
use crate::geometry::Particle;
use crate::output::{atomic, pack, OutputError};
use crate::psd::Psd;
pub use config::{ConfigError, Plan, Run, Skipped, SweepConfig};
use results::{run_key, Curves, ResultsFile, Row, Scalars, P_K_COLUMNS};

/// Folder of the snapshot crops inside the output directory.
pub const SNAPSHOT_DIR: &str = "snapshots";

/// Most discs in one snapshot crop.
pub const SNAPSHOT_MAX_DISCS: f64 = 20_000.0;

/// Largest side of a snapshot crop, in units of d_max.
pub const SNAPSHOT_MAX_SIDE: f64 = 30.0;

/// A square crop of a packing for the paper's Fig. 11 and 17: the discs meeting the square
/// `[0, side]²` whose lower edge is the bulk window's bottom, in coordinates relative to the
/// square's lower-left corner (x images across the period included), with their contact
/// counts. The side is the smallest of [`SNAPSHOT_MAX_SIDE`], the box width, the window height
/// and the side that holds about [`SNAPSHOT_MAX_DISCS`] discs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Key of the deposition ([`results::run_key`]).
    pub key: String,
    /// Its parameters.
    pub spec: PackSpec,
    /// Side of the square, in units of d_max.
    pub side: f64,
    /// Discs as `[x, y, diameter, contacts]`, lengths in units of d_max.
    pub discs: Vec<[f64; 4]>,
}

/// What a sweep did.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Depositions in the plan.
    pub planned: usize,
    /// Depositions found already done in the output directory.
    pub already_done: usize,
    /// Depositions run now.
    pub ran: usize,
    /// Depositions (now or earlier) recorded with an error: key and message.
    pub failed: Vec<(String, String)>,
    /// Grid points left out as not accessible.
    pub skipped: Vec<Skipped>,
    /// Wall time of this invocation, seconds.
    pub wall_s: f64,
}

/// Why a sweep stopped.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A result file could not be read or written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The thread pool could not be built.
    #[error("cannot start the worker threads: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
}

/// Settings of [`run`] that are not part of the study.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunOptions {
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// Show a progress bar on stderr (drawn only when stderr is a terminal).
    pub progress: bool,
}

/// The outcome of one deposition, ready to be written.
struct Outcome {
    /// Discs the run was planned to place (its share of the progress bar).
    planned: u64,
    row: Row,
    curves: Option<Curves>,
    snapshot: Option<Snapshot>,
}

/// `P_k` as the fixed columns: k = 0…15, then everything from 16 on summed.
fn p_k_columns(p_k: &std::collections::BTreeMap<u32, f64>) -> [f64; P_K_COLUMNS] {
    let mut out = [0.0; P_K_COLUMNS];
    for (&k, &v) in p_k {
        out[(k as usize).min(P_K_COLUMNS - 1)] += v;
    }
    out
}

/// The snapshot crop of a described packing (see [`Snapshot`]).
fn crop(spec: &PackSpec, particles: &[Particle], contacts: &[u32], window: [f64; 2]) -> Snapshot {
    let width = spec.width;
    let [y0, y1] = window;
    let in_window = particles
        .iter()
        .filter(|p| (y0..=y1).contains(&p.y))
        .count()
        .max(1) as f64;
    let density = in_window / (width * (y1 - y0));
    let side = SNAPSHOT_MAX_SIDE
        .min(width)
        .min(y1 - y0)
        .min((SNAPSHOT_MAX_DISCS / density).sqrt());
    let mut discs = Vec::new();
    for (p, &k) in particles.iter().zip(contacts) {
        let r = 0.5 * p.diameter;
        let y = p.y - y0;
        if y < -r || y > side + r {
            continue;
        }
        for x in [p.x, p.x - width] {
            if x >= -r && x <= side + r {
                discs.push([x, y, p.diameter, f64::from(k)]);
            }
        }
    }
    Snapshot {
        key: run_key(spec),
        spec: *spec,
        side,
        discs,
    }
}

/// Deposit, describe and crop one run (never panics on a failing engine: the error is kept).
fn execute(run: &Run) -> Outcome {
    let spec = run.spec;
    let started = Instant::now();
    let mut particles: Vec<Particle> = Vec::with_capacity(run.n_particles as usize);
    let mut error = None;
    match Deposition::new(&spec) {
        Ok(dep) => {
            let total = dep.total();
            for p in dep {
                match p {
                    Ok(p) => particles.push(p),
                    Err(e) => {
                        error = Some(format!(
                            "deposition stopped after {} of {total} discs: {e}",
                            particles.len()
                        ));
                        break;
                    }
                }
            }
        }
        Err(e) => error = Some(format!("deposition refused: {e}")),
    }
    let deposit_s = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let mut row = Row {
        spec,
        n_particles: particles.len() as u64,
        deposit_s,
        describe_s: 0.0,
        scalars: None,
        error,
    };
    if row.error.is_some() {
        return Outcome {
            planned: run.n_particles,
            row,
            curves: None,
            snapshot: None,
        };
    }
    let psd = Psd::new(spec.psd);
    let described = match &psd {
        Ok(psd) => {
            pack::describe(&particles, spec.width * psd.d_max(), psd).map_err(|e| e.to_string())
        }
        Err(e) => Err(e.to_string()),
    };
    row.describe_s = started.elapsed().as_secs_f64();
    let d = match described {
        Ok(d) => d,
        Err(e) => {
            row.error = Some(format!("descriptors failed: {e}"));
            return Outcome {
                planned: run.n_particles,
                row,
                curves: None,
                snapshot: None,
            };
        }
    };
    row.scalars = Some(Scalars {
        solid_fraction: d.solid_fraction,
        coordination: d.coordination,
        anisotropy: d.anisotropy,
        anisotropy_half: d.anisotropy_half,
        psi4: d.psi4,
        psi6: d.psi6,
        contact_distance_ratio: d.contact_distance_ratio,
        n_contacts: d.n_contacts as u64,
        window: d.window,
        c_u_analytic: d.c_u_analytic.unwrap_or(f64::NAN),
        c_u_sample: d.c_u_sample,
        p_k: p_k_columns(&d.p_k),
    });
    let snapshot = run
        .snapshot
        .then(|| crop(&spec, &particles, &d.contact_counts, d.window));
    Outcome {
        planned: run.n_particles,
        curves: Some(Curves {
            key: row.key(),
            g_r: d.g_r,
            rho_r: d.rho_r,
            p_theta: d.p_theta,
        }),
        row,
        snapshot,
    }
}

/// File name of a snapshot crop: its key with the separators made file-name safe.
pub fn snapshot_path(dir: &Path, key: &str) -> PathBuf {
    let stem: String = key
        .chars()
        .map(|c| match c {
            '|' => '_',
            '=' => '-',
            c => c,
        })
        .collect();
    dir.join(SNAPSHOT_DIR).join(format!("{stem}.json"))
}

/// Run every deposition of `plan` not already in `out` (created if needed), appending each
/// result as it finishes. Returns what was done; engine and descriptor failures are in
/// [`Summary::failed`], not errors.
pub fn run(plan: &Plan, out: &Path, options: RunOptions) -> Result<Summary, SweepError> {
    let started = Instant::now();
    atomic::ensure_dir(out)?;
    let (mut file, existing) = ResultsFile::open(out)?;
    let planned_keys: HashSet<String> = plan.runs.iter().map(|r| run_key(&r.spec)).collect();
    let done: HashSet<String> = existing.iter().map(Row::key).collect();
    let mut failed: Vec<(String, String)> = existing
        .iter()
        .filter(|r| planned_keys.contains(&r.key()))
        .filter_map(|r| r.error.clone().map(|e| (r.key(), e)))
        .collect();
    let mut pending: Vec<&Run> = plan
        .runs
        .iter()
        .filter(|r| !done.contains(&run_key(&r.spec)))
        .collect();
    // Largest first, so that the last depositions to finish are short ones.
    pending.sort_by_key(|r| std::cmp::Reverse(r.n_particles));
    let already_done = plan.runs.len() - pending.len();
    let total_discs: u64 = pending.iter().map(|r| r.n_particles).sum();
    let bar = if options.progress {
        indicatif::ProgressBar::new(total_discs)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {percent:>3}% of discs, ETA {eta_precise} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let n_pending = pending.len();
    bar.set_message(format!("0/{n_pending} depositions"));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.threads)
        .build()?;
    let stop = AtomicBool::new(false);
    let (tx, rx) = std::sync::mpsc::channel::<Outcome>();
    let mut ran = 0;
    let write_result: Result<(), OutputError> = std::thread::scope(|scope| {
        let stop = &stop;
        let pending = &pending;
        let pool = &pool;
        scope.spawn(move || {
            pool.install(|| {
                pending
                    .par_iter()
                    .with_max_len(1)
                    .for_each_with(tx, |tx, r| {
                        if !stop.load(Ordering::Relaxed) {
                            // The receiver only hangs up after an error, when results are moot.
                            let _ = tx.send(execute(r));
                        }
                    });
            });
        });
        for outcome in rx {
            let key = outcome.row.key();
            if let Some(s) = &outcome.snapshot {
                let bytes = serde_json::to_vec(s).map_err(|e| OutputError::Write {
                    path: snapshot_path(out, &key),
                    source: std::io::Error::other(e),
                });
                if let Err(e) =
                    bytes.and_then(|b| atomic::write_file(&snapshot_path(out, &key), &b))
                {
                    stop.store(true, Ordering::Relaxed);
                    return Err(e);
                }
            }
            if let Err(e) = file.append(&outcome.row, outcome.curves.as_ref()) {
                stop.store(true, Ordering::Relaxed);
                return Err(e);
            }
            ran += 1;
            match &outcome.row.error {
                Some(e) => {
                    tracing::warn!(key, error = e.as_str(), "deposition failed");
                    failed.push((key, e.clone()));
                }
                None => tracing::info!(
                    key,
                    n_particles = outcome.row.n_particles,
                    deposit_s = outcome.row.deposit_s,
                    describe_s = outcome.row.describe_s,
                    "deposition done ({ran}/{n_pending})"
                ),
            }
            bar.inc(outcome.planned);
            bar.set_message(format!("{ran}/{n_pending} depositions"));
        }
        Ok(())
    });
    bar.finish_and_clear();
    write_result?;
    Ok(Summary {
        planned: plan.runs.len(),
        already_done,
        ran,
        failed,
        skipped: plan.skipped.clone(),
        wall_s: started.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests;
