//! `polypack plot DIR`: the paper's figures from a sweep's output directory, as SVG and PNG
//! in `DIR/figures` (or `--out`).

use std::path::PathBuf;

use crate::plot::{plot_all, Study};

/// Arguments of `polypack plot`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A sweep's output directory (results.csv, curves.jsonl, snapshots/).
    pub dir: PathBuf,
    /// Where to write the figures [default: DIR/figures].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Read the results and draw every figure there is data for; list what was written.
pub fn run(args: Args) -> anyhow::Result<()> {
    let study = Study::load(&args.dir)?;
    let out = args.out.unwrap_or_else(|| args.dir.join("figures"));
    let written = plot_all(&study, &out)?;
    for w in &written {
        if w.files.is_empty() {
            println!("{}: no data", w.figure);
        } else {
            let names: Vec<String> = w.files.iter().map(|f| f.display().to_string()).collect();
            println!("{}: {}", w.figure, names.join(", "));
        }
    }
    Ok(())
}
