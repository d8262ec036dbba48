//! `polypack bench`: time depositions (and optionally the descriptors) of one specification,
//! several seeds in a row, and report the median time, the rate and the peak memory per disc.
//! This is the benchmark behind the speed figures in the README (one thread, no I/O).

use std::time::Instant;

use super::pack::PackArgs;
use crate::deposit::{DepositError, Deposition, PackSpec};
use crate::geometry::Particle;
use crate::output::pack;
use crate::psd::Psd;

/// Deposit every disc of `spec` (distribution `psd`); returns the finished deposition, its
/// discs in order and the time the deposition took, s.
pub fn timed_deposition(
    spec: &PackSpec,
    psd: &Psd,
) -> Result<(Deposition, Vec<Particle>, f64), DepositError> {
    let mut dep = Deposition::from_psd(spec, psd)?;
    let t0 = Instant::now();
    let mut particles = Vec::with_capacity(dep.total());
    for p in dep.by_ref() {
        particles.push(p?);
    }
    Ok((dep, particles, t0.elapsed().as_secs_f64()))
}

/// Arguments of `polypack bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// What to pack (the seed is that of the first run; run i uses seed + i).
    #[command(flatten)]
    pub pack: PackArgs,
    /// Number of timed runs (≥ 1).
    #[arg(long, default_value_t = 5)]
    pub repeat: u32,
    /// Also time the descriptors of each packing.
    #[arg(long)]
    pub describe: bool,
}

/// Peak resident set size of this process so far, in bytes (Linux `VmHWM`; 0 elsewhere).
pub fn peak_rss() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<u64>().ok())
            })
        })
        .map_or(0, |kb| kb * 1024)
}

/// The median of `v` (mean of the two middle values for an even length; `v` is sorted).
/// `v` must not be empty.
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The instruction-set extensions this binary was compiled to use, of those that change the
/// engines' code (`-C target-cpu`; `.cargo/config.toml` sets x86-64-v2), so that a figure names
/// the build that gave it. Empty off x86-64.
fn built_for() -> Vec<&'static str> {
    [
        ("sse4.2", cfg!(target_feature = "sse4.2")),
        ("popcnt", cfg!(target_feature = "popcnt")),
        ("avx2", cfg!(target_feature = "avx2")),
        ("fma", cfg!(target_feature = "fma")),
        ("bmi2", cfg!(target_feature = "bmi2")),
        ("avx512f", cfg!(target_feature = "avx512f")),
    ]
    .into_iter()
    .filter_map(|(name, on)| on.then_some(name))
    .collect()
}

/// Run the benchmark and print one line per run and a summary (also as JSON).
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.repeat == 0 {
        return Err(crate::validate::ParamError::new("repeat", 0, "an integer ≥ 1").into());
    }
    let base = args.pack.spec()?;
    let psd = Psd::new(base.psd)?;
    let rss0 = peak_rss();
    let (mut times, mut describe_times) = (Vec::new(), Vec::new());
    let mut n = 0;
    for i in 0..args.repeat {
        let spec = PackSpec {
            seed: base.seed + i as u64,
            ..base
        };
        let (dep, particles, dt) = timed_deposition(&spec, &psd)?;
        n = particles.len();
        let mut line = format!(
            "run {i}: {n} discs in {dt:.3} s ({:.0} discs/s), front {}, wedged {}",
            n as f64 / dt,
            dep.front_len(),
            dep.wedged()
        );
        if args.describe {
            let t1 = Instant::now();
            let d = pack::describe(&particles, spec.width * psd.d_max(), &psd);
            let dd = t1.elapsed().as_secs_f64();
            describe_times.push(dd);
            line += &format!(
                ", descriptors {dd:.3} s (rho = {})",
                d.map(|d| format!("{:.4}", d.solid_fraction))
                    .unwrap_or_else(|e| e.to_string())
            );
        }
        println!("{line}");
        times.push(dt);
    }
    let peak = peak_rss().saturating_sub(rss0);
    let med = median(&mut times);
    let features = built_for();
    let summary = serde_json::json!({
        "protocol": base.protocol,
        "span": base.psd.span, "a": base.psd.a, "b": base.psd.b,
        "width": base.width, "n_particles": n, "runs": args.repeat,
        "median_s": med, "discs_per_s": n as f64 / med,
        "describe_median_s": (!describe_times.is_empty()).then(|| median(&mut describe_times)),
        "peak_rss_growth_bytes": peak,
        "bytes_per_disc": peak as f64 / n.max(1) as f64,
        "arch": std::env::consts::ARCH, "target_features": features,
    });
    println!(
        "median {med:.3} s, {:.0} discs/s, peak memory growth {:.0} bytes/disc ({} build: {})",
        n as f64 / med,
        peak as f64 / n.max(1) as f64,
        std::env::consts::ARCH,
        features.join(" ")
    );
    println!("{summary}");
    Ok(())
}
