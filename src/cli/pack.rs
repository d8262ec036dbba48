//! `polypack pack`: build one packing and write `particles.csv`, `packing.json`,
//! `descriptors.json` and a snapshot into `--out`.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use super::psd_args::PsdArgs;
use crate::deposit::{Deposition, PackSpec, Protocol};
use crate::geometry::Particle;
use crate::output::pack;
use crate::psd::Psd;

/// The flags that fix one packing: protocol, size distribution, box width, seed.
#[derive(Debug, Clone, clap::Args)]
pub struct PackArgs {
    /// Deposition protocol: random or potential.
    #[arg(long, default_value = "potential")]
    pub protocol: Protocol,
    /// The size distribution.
    #[command(flatten)]
    pub psd: PsdArgs,
    /// Box width in units of d_max, in [2, 1e6].
    #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
    pub width: f64,
    /// Seed of the random generator (same seed, same packing on every machine).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

impl PackArgs {
    /// The packing specification (ranges are checked by [`Deposition::new`]).
    pub fn spec(&self) -> Result<PackSpec, crate::validate::ParamError> {
        Ok(PackSpec {
            psd: self.psd.params()?,
            protocol: self.protocol,
            width: self.width,
            seed: self.seed,
        })
    }
}

/// Arguments of `polypack pack`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// What to pack.
    #[command(flatten)]
    pub pack: PackArgs,
    /// Output directory (created if needed).
    #[arg(long)]
    pub out: PathBuf,
}

/// A progress bar on stderr for `total` discs, hidden when stderr is not a terminal.
pub fn progress_bar(total: u64, what: &str) -> indicatif::ProgressBar {
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(total)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:40}] {pos}/{len} discs, {per_sec}, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// Run a deposition to the end, with a progress bar; the discs in deposition order.
pub fn deposit_all(dep: Deposition, label: &str) -> anyhow::Result<Vec<Particle>> {
    let bar = progress_bar(dep.total() as u64, label);
    let mut out = Vec::with_capacity(dep.total());
    for p in dep {
        out.push(p?);
        if out.len() % 1024 == 0 {
            bar.set_position(out.len() as u64);
        }
    }
    bar.finish_and_clear();
    Ok(out)
}

/// Print the main descriptors of a written packing (solid fraction, window, coordination).
pub fn print_descriptors(written: &pack::Written) {
    match &written.descriptors {
        Ok(d) => println!(
            "solid fraction {:.4} in window [{:.3}, {:.3}], coordination {:.3}",
            d.solid_fraction, d.window[0], d.window[1], d.coordination
        ),
        Err(e) => println!("descriptors undefined: {e}"),
    }
}

/// Build the packing and write its files.
pub fn run(args: Args) -> anyhow::Result<()> {
    let spec = args.pack.spec()?;
    let psd = Psd::new(spec.psd)?;
    let dep = Deposition::from_psd(&spec, &psd)?;
    super::prepare_out(&args.out)?;
    let t0 = Instant::now();
    let particles = deposit_all(dep, &spec.protocol.to_string())?;
    let deposit_s = t0.elapsed().as_secs_f64();
    let written = pack::write_dir(&args.out, &spec, &psd, &particles)?;
    println!(
        "{} discs deposited in {deposit_s:.3} s ({} protocol, span {}, a {}, b {}, width {} d_max, seed {})",
        particles.len(),
        spec.protocol,
        spec.psd.span,
        spec.psd.a,
        spec.psd.b,
        spec.width,
        spec.seed
    );
    print_descriptors(&written);
    println!("wrote {}", args.out.display());
    Ok(())
}
