//! `polypack sweep CONFIG --out DIR`: run a parameter sweep (see [`crate::sweep`]). The whole
//! config is checked before anything is written; a killed sweep resumes when run again with
//! the same `--out`.

use std::path::PathBuf;

use anyhow::Context;

use crate::sweep::{self, RunOptions, SweepConfig};
use crate::validate::ParamError;

/// Arguments of `polypack sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The sweep configuration (TOML, e.g. launch_configs/quick.toml).
    pub config: PathBuf,
    /// Output directory: results.csv, curves.jsonl, snapshots/ (created if needed; an
    /// existing one is resumed).
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// Check the config, then run what is not done yet and print a summary.
pub fn run(args: Args) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&args.config).map_err(|e| {
        ParamError::new(
            "config",
            args.config.display(),
            format!("a readable TOML file ({e})"),
        )
    })?;
    let plan = SweepConfig::parse(&text)
        .and_then(|c| c.plan())
        .with_context(|| format!("in {}", args.config.display()))?;
    crate::output::atomic::ensure_dir(&args.out).map_err(|e| {
        ParamError::new(
            "out",
            args.out.display(),
            format!("a writable directory ({e})"),
        )
    })?;
    for s in &plan.skipped {
        eprintln!(
            "skipped {} (span = {}, a = {}, b = {}, classes = {}): {}",
            s.point, s.spec.psd.span, s.spec.psd.a, s.spec.psd.b, s.spec.psd.classes, s.reason
        );
    }
    let summary = sweep::run(
        &plan,
        &args.out,
        RunOptions {
            threads: args.threads,
            progress: true,
        },
    )?;
    for (key, error) in &summary.failed {
        eprintln!("failed {key}: {error}");
    }
    println!(
        "{} depositions planned, {} already done, {} run now in {:.1} s, {} failed, {} grid points skipped; results in {}",
        summary.planned,
        summary.already_done,
        summary.ran,
        summary.wall_s,
        summary.failed.len(),
        summary.skipped.len(),
        args.out.display()
    );
    Ok(())
}
