//! The `polypack` command line: one subcommand per file of this folder.

pub mod domain;
pub mod plot;
pub mod psd;
pub mod psd_args;
pub mod sweep;

use clap::{Parser, Subcommand};

/// Dense packings of polydisperse discs by geometric deposition, streamed as they are built.
#[derive(Debug, Parser)]
#[command(name = "polypack", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print a size distribution: class table, N_p, d_min/d_max, analytic C_u.
    Psd(psd::Args),
    /// Map the accessible domain of shape parameters (a, b) (paper Fig. 6) to CSV, SVG, PNG.
    Domain(domain::Args),
    /// Run a parameter sweep from a TOML config (resumable): results.csv, curves.jsonl.
    Sweep(sweep::Args),
    /// Draw the paper's figures (SVG and PNG) from a sweep's output directory.
    Plot(plot::Args),
}

/// Run the parsed command line; returns the process exit code.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Psd(args) => psd::run(args),
        Command::Domain(args) => domain::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Plot(args) => plot::run(args),
    }
}

/// Exit status for an error: 2 for invalid input (a [`ParamError`](crate::validate::ParamError)
/// or an inaccessible distribution anywhere in the chain), 1 otherwise.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    let bad_input = e.chain().any(|c| {
        c.downcast_ref::<crate::validate::ParamError>().is_some()
            || c.downcast_ref::<crate::psd::PsdError>().is_some()
            || c.downcast_ref::<crate::sweep::ConfigError>().is_some()
            || c.downcast_ref::<clap::Error>().is_some()
    });
    if bad_input {
        2
    } else {
        1
    }
}
