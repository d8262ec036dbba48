//! `polypack psd`: print a size distribution's class table, `N_p`, `d_min`/`d_max` and its
//! analytic coefficient of uniformity, as text or JSON.

use super::psd_args::PsdArgs;
use crate::psd::Psd;

/// Arguments of `polypack psd`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The size distribution.
    #[command(flatten)]
    pub psd: PsdArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Build the distribution and print it to stdout.
pub fn run(args: Args) -> anyhow::Result<()> {
    let psd = Psd::new(args.psd.params()?)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&psd.summary())?);
    } else {
        print!("{}", table(&psd));
    }
    Ok(())
}

/// The human-readable table: one row per class (index, edges, `f_i`, `N_i`, median), then
/// `N_p`, `d_min`, `d_max` and the analytic `C_u`.
fn table(psd: &Psd) -> String {
    let mut s = format!(
        "{:>5} {:>12} {:>12} {:>12} {:>10} {:>12}\n",
        "class", "lo", "hi", "f_i", "N_i", "median"
    );
    for (i, c) in psd.classes().iter().enumerate() {
        s.push_str(&format!(
            "{:>5} {:>12.6} {:>12.6} {:>12.6e} {:>10} {:>12.6}\n",
            i + 1,
            c.lo,
            c.hi,
            c.volume_fraction,
            c.count,
            c.median
        ));
    }
    s.push_str(&format!(
        "N_p = {}\nd_min = {}\nd_max = {}\nC_u = {:.6}\n",
        psd.n_particles(),
        psd.d_min(),
        psd.d_max(),
        psd.c_u_analytic()
    ));
    s
}
