//! `polypack demo`: the whole pipeline in one process on embedded defaults. Starts the node
//! of `--config` (as `polypack node` does, recording on), sends one request over zenoh and
//! collects the streamed packing (as `polypack request` does), counts the same batches
//! received over iceoryx2 when the config enables it, writes the packing like `pack`, prints
//! its descriptors and the recording, then shuts the node down (the recording is finished).

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use super::request::{self, Received};
use crate::config::NodeConfig;
use crate::msgs::polypack_msgs::PackingRequest;

/// Arguments of `polypack demo`: the flags of `polypack request`, with small defaults.
#[derive(Debug, clap::Args)]
#[group(skip)]
#[command(
    mut_arg("span", |a| a.default_value("0.5").required(false)),
    mut_arg("n_min", |a| a.default_value("5000")),
    mut_arg("width", |a| a.default_value("40")),
    mut_arg("out", |a| a.default_value("out/demo").help("Output directory (created if needed)")),
    mut_arg("config", |a| a
        .default_value("launch_configs/default.toml")
        .help("Launch configuration of the node started in this process")),
)]
pub struct Args {
    /// The request to send, where to write it, and the node's configuration.
    #[command(flatten)]
    pub request: request::Args,
}

/// Batches of one run received over iceoryx2.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct IoxCount {
    /// Batch samples received.
    pub batches: u64,
    /// Discs in them.
    pub discs: u64,
}

#[cfg(feature = "iceoryx2")]
mod iox {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{mpsc, Arc};
    use std::thread::JoinHandle;
    use std::time::Duration;

    use super::IoxCount;
    use crate::config::Iceoryx2Config;
    use crate::transport::iceoryx2::{request_hash, IceoryxError, IceoryxSubscriber};

    /// A consumer thread subscribed to the batch service, counting one run's batches.
    pub struct Counter {
        stop: Arc<AtomicBool>,
        thread: JoinHandle<Result<IoxCount, IceoryxError>>,
    }

    impl Counter {
        /// Subscribe (before returning) and count the batches of `request_id`.
        pub fn start(config: &Iceoryx2Config, request_id: &str) -> anyhow::Result<Self> {
            let config = config.clone();
            let hash = request_hash(request_id);
            let stop = Arc::new(AtomicBool::new(false));
            let stopping = Arc::clone(&stop);
            let (ready_tx, ready_rx) = mpsc::channel();
            let thread = std::thread::spawn(move || {
                let mut sub = match IceoryxSubscriber::open(&config) {
                    Ok(s) => {
                        let _ = ready_tx.send(None);
                        s
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Some(e.to_string()));
                        return Err(e);
                    }
                };
                let mut n = IoxCount::default();
                loop {
                    match sub.try_recv()? {
                        Some(b) if b.header.request_hash == hash => {
                            n.batches += 1;
                            n.discs += b.particles.len() as u64;
                        }
                        Some(_) => {}
                        // Stopped only after the run ended: what is left is drained first.
                        None if stopping.load(Ordering::Acquire) => return Ok(n),
                        None => std::thread::sleep(Duration::from_millis(1)),
                    }
                }
            });
            match ready_rx.recv() {
                Ok(None) => Ok(Self { stop, thread }),
                Ok(Some(e)) => anyhow::bail!("iceoryx2 consumer: {e}"),
                Err(_) => anyhow::bail!("iceoryx2 consumer thread ended"),
            }
        }

        /// Stop once every waiting batch is read; the count.
        pub fn finish(self) -> anyhow::Result<IoxCount> {
            self.stop.store(true, Ordering::Release);
            match self.thread.join() {
                Ok(n) => Ok(n?),
                Err(_) => anyhow::bail!("iceoryx2 consumer thread panicked"),
            }
        }
    }
}

/// Serve `config` in this process, stream `req` to the zenoh client, then stop the node and
/// wait until it has finished its sinks (the recording is complete).
async fn session(
    config: &NodeConfig,
    req: &PackingRequest,
    timeout: Duration,
) -> anyhow::Result<Received> {
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let mut node = tokio::spawn(crate::node::run(config.clone(), async {
        let _ = stopped.await;
    }));
    let got = tokio::select! {
        got = request::follow(config, req, timeout) => got,
        ended = &mut node => return Err(match ended {
            Ok(Ok(())) => anyhow::anyhow!("the node stopped before the run ended"),
            Ok(Err(e)) => e.into(),
            Err(e) => e.into(),
        }),
    };
    let _ = stop.send(());
    node.await??;
    got
}

/// The finished recordings of this process in `dir` that were modified since `since`,
/// by name (the recorder names its files `polypack_<seconds>_<pid>_NNNN.mcap`).
fn recordings(dir: &Path, since: SystemTime) -> anyhow::Result<Vec<PathBuf>> {
    let tag = format!("_{}_", std::process::id());
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let fresh = entry.metadata()?.modified()? >= since;
        if fresh && name.starts_with("polypack_") && name.contains(&tag) && name.ends_with(".mcap")
        {
            out.push(entry.path());
        }
    }
    out.sort();
    Ok(out)
}

/// Run the demo.
pub fn run(args: Args) -> anyhow::Result<()> {
    let a = &args.request;
    let config = a.config.load()?;
    let (req, job) = request::prepare(a)?;
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("out/demo"));
    super::prepare_out(&out)?;
    let since = SystemTime::now() - Duration::from_secs(1);
    #[cfg(feature = "iceoryx2")]
    let counter = config
        .iceoryx2
        .enabled
        .then(|| iox::Counter::start(&config.iceoryx2, &req.request_id))
        .transpose()?;
    let rt = super::tool::runtime()?;
    let got = rt.block_on(session(&config, &req, Duration::from_secs_f64(a.timeout)));
    #[cfg(feature = "iceoryx2")]
    let iox = counter.map(iox::Counter::finish).transpose()?;
    #[cfg(not(feature = "iceoryx2"))]
    let iox: Option<IoxCount> = None;
    let got = got?;
    let written = crate::output::pack::write_dir(&out, &job.spec, &job.psd, &got.particles)?;
    println!(
        "{} discs streamed over zenoh by the node (request {:?}, {} protocol, span {}, width {} d_max, seed {})",
        got.particles.len(),
        req.request_id,
        job.spec.protocol,
        job.spec.psd.span,
        job.spec.width,
        job.spec.seed
    );
    if let Some(n) = iox {
        println!(
            "{} batches ({} discs) received over iceoryx2 service {:?}",
            n.batches, n.discs, config.iceoryx2.service
        );
    }
    super::pack::print_descriptors(&written);
    println!("wrote {}", out.display());
    if config.recording.enabled {
        for bag in recordings(&config.recording.dir, since)? {
            println!("recording {}", bag.display());
        }
    }
    Ok(())
}
