//! `polypack domain`: the accessible domain of shape parameters `(a, b)` at a fixed span and
//! fixed sampling parameters (paper Fig. 6), written as `DIR/domain.csv`, `DIR/domain.svg` and
//! `DIR/domain.png`.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::psd_args::PsdArgs;
use crate::output::{atomic, domain_plot};
use crate::psd::domain::{accessible_domain, grid_axis, DomainRow};
use crate::validate::ParamError;

/// Arguments of `polypack domain`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Span and sampling parameters (`--a`/`--b` are not used: the grid sets them; `--n-max`
    /// is a comma-separated list of limits, e.g. 1e5,1e6).
    #[command(flatten)]
    pub psd: PsdArgs,
    /// Range of a, as lo:hi (both in (0, 1000]).
    #[arg(long = "a-range", default_value = "0.1:10", value_parser = parse_range)]
    pub a_range: (f64, f64),
    /// Range of b, as lo:hi (both in (0, 1000]).
    #[arg(long = "b-range", default_value = "0.1:10", value_parser = parse_range)]
    pub b_range: (f64, f64),
    /// Grid points per axis (≥ 2), ends included.
    #[arg(long, default_value_t = 40)]
    pub steps: u32,
    /// Output directory (created if needed).
    #[arg(long)]
    pub out: PathBuf,
}

/// `lo:hi` as two numbers (ranges are checked by [`grid_axis`]).
fn parse_range(s: &str) -> Result<(f64, f64), String> {
    let (lo, hi) = s
        .split_once(':')
        .ok_or_else(|| format!("`{s}` is not lo:hi"))?;
    let num = |t: &str| {
        t.trim()
            .parse::<f64>()
            .map_err(|_| format!("`{t}` in `{s}` is not a number"))
    };
    Ok((num(lo)?, num(hi)?))
}

/// Compute the grid, then write the CSV and the pictures (nothing is written on bad input).
pub fn run(args: Args) -> anyhow::Result<()> {
    for (name, given) in [("a", args.psd.a), ("b", args.psd.b)] {
        if let Some(v) = given {
            return Err(
                ParamError::new(name, v, "not used by domain (use --a-range/--b-range)").into(),
            );
        }
    }
    let limits = &args.psd.n_max;
    // accessible_domain compares with every limit; the base's own n_max is not used.
    let base = args
        .psd
        .params_with_n_max(limits.iter().copied().max().unwrap_or(1));
    let a = grid_axis("a-range", args.a_range.0, args.a_range.1, args.steps)?;
    let b = grid_axis("b-range", args.b_range.0, args.b_range.1, args.steps)?;
    let rows = accessible_domain(&base, &a, &b, limits)?;
    super::prepare_out(&args.out)?;
    atomic::write_file(&args.out.join("domain.csv"), csv(&rows, limits).as_bytes())?;
    domain_plot::write(
        &rows,
        &a,
        &b,
        limits,
        base.span,
        &args.out.join("domain.svg"),
        &args.out.join("domain.png"),
    )?;
    let inside: Vec<String> = limits
        .iter()
        .enumerate()
        .map(|(k, l)| {
            let n = rows.iter().filter(|r| r.accessible[k]).count();
            format!("N_p ≤ {l}: {n}/{}", rows.len())
        })
        .collect();
    println!(
        "accessible grid points: {}; wrote {}",
        inside.join(", "),
        args.out.display()
    );
    Ok(())
}

/// `a,b,n_p_required,accessible_<limit>…` with 1/0 flags, one row per grid point.
fn csv(rows: &[DomainRow], limits: &[u64]) -> String {
    let mut s = String::from("a,b,n_p_required");
    for l in limits {
        // Writing to a String cannot fail.
        let _ = write!(s, ",accessible_{l}");
    }
    s.push('\n');
    for r in rows {
        let _ = write!(s, "{},{},{}", r.a, r.b, r.n_p_required);
        for &ok in &r.accessible {
            s.push_str(if ok { ",1" } else { ",0" });
        }
        s.push('\n');
    }
    s
}
