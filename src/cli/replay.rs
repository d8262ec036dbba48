//! `polypack replay FILE`: republish a recording on the configured zenoh transport with the
//! recorded timing scaled by `--rate` (0: as fast as possible). Each message goes out on the
//! zenoh key equal to its recorded topic without the leading slash, payload unchanged.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;

use super::tool::ConfigArg;
use crate::transport::zenoh::ZenohTransport;
use crate::validate::ParamError;

/// Arguments of `polypack replay`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The MCAP recording.
    pub file: PathBuf,
    /// Speed factor of the recorded timing (2 = twice as fast); 0 = as fast as possible.
    #[arg(long, default_value_t = 1.0)]
    pub rate: f64,
    /// Start over at the end, until interrupted.
    #[arg(long = "loop")]
    pub repeat: bool,
    /// Replay only these topics (recorded names, e.g. `/polypack/particles`); default: all.
    #[arg(long = "topic")]
    pub topics: Vec<String>,
    /// Wait up to this many seconds for a subscriber on each replayed key before starting.
    #[arg(long, default_value_t = 2.0)]
    pub wait: f64,
    /// Where to publish.
    #[command(flatten)]
    pub config: ConfigArg,
}

/// One recorded message: topic, log time (ns since the Unix epoch), CDR payload.
pub type Recorded = (String, u64, Vec<u8>);

/// Every message of the recording `file` on one of `topics` (all topics when empty), in file
/// order.
pub fn load(file: &Path, topics: &[String]) -> anyhow::Result<Vec<Recorded>> {
    let bytes = std::fs::read(file).with_context(|| file.display().to_string())?;
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).with_context(|| file.display().to_string())? {
        let m =
            m.with_context(|| format!("{}: damaged (try `polypack bag recover`)", file.display()))?;
        let topic = &m.channel.topic;
        if topics.is_empty() || topics.iter().any(|t| t == topic) {
            out.push((topic.clone(), m.log_time, m.data.into_owned()));
        }
    }
    Ok(out)
}

/// Put `messages` on `z` once, each on its topic's zenoh key, with the recorded timing scaled
/// by `rate` (0: as fast as possible); returns the messages sent.
pub fn publish(z: &ZenohTransport, messages: &[Recorded], rate: f64) -> anyhow::Result<u64> {
    let Some(t0) = messages.first().map(|m| m.1) else {
        return Ok(0);
    };
    let pass = Instant::now();
    for (topic, t, payload) in messages {
        if rate > 0.0 {
            let due = Duration::from_secs_f64(t.saturating_sub(t0) as f64 * 1e-9 / rate);
            if let Some(wait) = due.checked_sub(pass.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        z.put(&topic[1..], payload)
            .map_err(|e| anyhow::anyhow!("zenoh: cannot publish on {topic}: {e}"))?;
    }
    Ok(messages.len() as u64)
}

/// Publish the recording (again and again with `--loop`).
pub fn run(args: Args) -> anyhow::Result<()> {
    crate::validate::check_range("rate", args.rate, 0.0, false, 1e6, false)?;
    crate::validate::check_range("wait", args.wait, 0.0, false, 3600.0, false)?;
    if args.topics.iter().any(|t| !t.starts_with('/')) {
        return Err(ParamError::new(
            "topic",
            args.topics.join(","),
            "recorded topic names, each starting with '/'",
        )
        .into());
    }
    let config = args.config.load()?;
    let messages = load(&args.file, &args.topics)?;
    let rt = super::tool::runtime()?;
    let z = rt.block_on(super::tool::session(&config))?;
    let mut keys: Vec<&str> = messages.iter().map(|(t, _, _)| &t[1..]).collect();
    keys.sort_unstable();
    keys.dedup();
    let deadline = Duration::from_secs_f64(args.wait);
    rt.block_on(async {
        let start = Instant::now();
        for k in &keys {
            let left = deadline.saturating_sub(start.elapsed());
            if !z.wait_for_subscriber(k, left).await? {
                tracing::warn!(key = k, "no subscriber yet");
            }
        }
        anyhow::Ok(())
    })?;
    if messages.is_empty() {
        eprintln!("polypack: {}: no messages to replay", args.file.display());
        return Ok(());
    }
    let mut sent = 0u64;
    let started = Instant::now();
    loop {
        sent += publish(&z, &messages, args.rate)?;
        if !args.repeat {
            break;
        }
    }
    tracing::info!(sent, seconds = started.elapsed().as_secs_f64(), "replayed");
    crate::transport::Sink::close(&z)?;
    Ok(())
}
