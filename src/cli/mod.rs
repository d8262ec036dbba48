//! The `polypack` command line: one subcommand per file of this folder.

#[cfg(feature = "mcap")]
pub mod bag;
pub mod bench;
#[cfg(all(feature = "zenoh", feature = "iceoryx2", feature = "mcap"))]
pub mod bench_stream;
#[cfg(feature = "zenoh")]
pub mod demo;
pub mod domain;
#[cfg(feature = "zenoh")]
pub mod echo;
pub mod node;
pub mod pack;
pub mod plot;
pub mod psd;
pub mod psd_args;
#[cfg(all(feature = "zenoh", feature = "mcap"))]
pub mod replay;
#[cfg(feature = "zenoh")]
pub mod request;
pub mod sweep;
#[cfg(feature = "zenoh")]
pub mod tool;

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
    /// Build one packing and write particles.csv, packing.json, descriptors.json, a snapshot.
    Pack(pack::Args),
    /// Time depositions: median time, discs/s, peak memory per disc.
    Bench(bench::Args),
    /// Measure streaming (zenoh, iceoryx2), recording and replay speed.
    #[cfg(all(feature = "zenoh", feature = "iceoryx2", feature = "mcap"))]
    BenchStream(bench_stream::Args),
    /// Run the streaming node until SIGINT/SIGTERM (config: launch_configs/*.toml).
    Node(node::Args),
    /// One-command demo: start a node in this process, request a packing over zenoh, stream
    /// it, write it like `pack`, print the descriptors and the recording, stop the node.
    #[cfg(feature = "zenoh")]
    Demo(Box<demo::Args>),
    /// Send a packing request to a running node, show progress, write what it streamed.
    #[cfg(feature = "zenoh")]
    Request(Box<request::Args>),
    /// Print the decoded messages of one of the node's topics.
    #[cfg(feature = "zenoh")]
    Echo(echo::Args),
    /// Inspect (`info`) or repair (`recover`) an MCAP recording.
    #[cfg(feature = "mcap")]
    Bag(bag::Args),
    /// Republish a recording on zenoh with its recorded timing.
    #[cfg(all(feature = "zenoh", feature = "mcap"))]
    Replay(replay::Args),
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
        Command::Pack(args) => pack::run(args),
        Command::Bench(args) => bench::run(args),
        #[cfg(all(feature = "zenoh", feature = "iceoryx2", feature = "mcap"))]
        Command::BenchStream(args) => bench_stream::run(args),
        Command::Node(args) => node::run(args),
        #[cfg(feature = "zenoh")]
        Command::Demo(args) => demo::run(*args),
        #[cfg(feature = "zenoh")]
        Command::Request(args) => request::run(*args),
        #[cfg(feature = "zenoh")]
        Command::Echo(args) => echo::run(args),
        #[cfg(feature = "mcap")]
        Command::Bag(args) => bag::run(args),
        #[cfg(all(feature = "zenoh", feature = "mcap"))]
        Command::Replay(args) => replay::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Plot(args) => plot::run(args),
    }
}

/// Create the output directory `dir` and check it is writable; the error names `out`.
pub fn prepare_out(dir: &std::path::Path) -> Result<(), crate::validate::ParamError> {
    crate::output::atomic::ensure_dir(dir).map_err(|e| {
        crate::validate::ParamError::new(
            "out",
            dir.display(),
            format!("a writable directory ({e})"),
        )
    })
}

/// Exit status for an error: 2 for invalid input (a [`ParamError`](crate::validate::ParamError)
/// or an inaccessible distribution anywhere in the chain), 1 otherwise.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    let bad_input = e.chain().any(|c| {
        c.downcast_ref::<crate::validate::ParamError>().is_some()
            || c.downcast_ref::<crate::psd::PsdError>().is_some()
            || c.downcast_ref::<crate::sweep::ConfigError>().is_some()
            || c.downcast_ref::<clap::Error>().is_some()
            || matches!(
                c.downcast_ref::<crate::deposit::DepositError>(),
                Some(crate::deposit::DepositError::Param(_) | crate::deposit::DepositError::Psd(_))
            )
            || c.downcast_ref::<crate::config::ConfigError>().is_some()
            || c.downcast_ref::<crate::node::NodeError>()
                .is_some_and(|n| matches!(n, crate::node::NodeError::Config(_)))
    });
    if bad_input {
        2
    } else {
        1
    }
}
