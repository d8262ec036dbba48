//! `polypack request [pack flags]`: send a packing request to a running node over zenoh,
//! follow its progress, collect the streamed discs and (with `--out`) write them like `pack`
//! (`output::pack::write_dir`).
//! Ctrl-C sends a `Cancel` and waits for the node to confirm it.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

use super::psd_args::PsdArgs;
use super::tool::ConfigArg;
use crate::geometry::Particle;
use crate::msgs::polypack_msgs::{Cancel, Descriptors, PackingRequest, ParticleBatch, RunStatus};
use crate::msgs::RosMessage;
use crate::transport::Topic;

/// Arguments of `polypack request`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The size distribution.
    #[command(flatten)]
    pub psd: PsdArgs,
    /// Deposition protocol: random or potential.
    #[arg(long, default_value = "potential")]
    pub protocol: String,
    /// Box width in units of d_max.
    #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
    pub width: f64,
    /// Seed of the random generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Identifier of the run (default: `request-<pid>-<seconds>`).
    #[arg(long)]
    pub id: Option<String>,
    /// Discs per streamed batch (0 = the node's default).
    #[arg(long = "batch-size", default_value_t = 0)]
    pub batch_size: u32,
    /// Longest time between batches, ms (0 = the node's default).
    #[arg(long = "batch-period-ms", default_value_t = 0)]
    pub batch_period_ms: u32,
    /// Give up if no node subscribes to requests within this many seconds.
    #[arg(long, default_value_t = 10.0)]
    pub timeout: f64,
    /// Directory for the files `pack` writes: particles.csv, packing.json, descriptors.json
    /// and the snapshot (nothing written without it).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Where the node is.
    #[command(flatten)]
    pub config: ConfigArg,
}

/// The node refused the request; its message names the bad field (exit status 2).
#[derive(Debug, thiserror::Error)]
#[error("request {request_id:?} rejected: {message}")]
pub struct Rejected {
    /// The request.
    pub request_id: String,
    /// The node's reason.
    pub message: String,
}

/// What a finished request delivered.
#[derive(Debug, Clone, PartialEq)]
pub struct Received {
    /// The last status (DONE, CANCELLED or FAILED).
    pub status: RunStatus,
    /// The discs in deposition order.
    pub particles: Vec<Particle>,
    /// The descriptors, if the run published them.
    pub descriptors: Option<Descriptors>,
}

impl Args {
    /// The request message these flags describe.
    pub fn message(&self, request_id: String) -> anyhow::Result<PackingRequest> {
        let p = self.psd.params()?;
        if p.d_max != 1.0 {
            return Err(crate::validate::ParamError::new(
                "d-max",
                p.d_max,
                "1 (requests are in units of d_max)",
            )
            .into());
        }
        Ok(PackingRequest {
            request_id,
            protocol: self.protocol.clone(),
            span: p.span,
            a: p.a,
            b: p.b,
            classes: p.classes,
            spacing: match p.spacing {
                crate::psd::Spacing::Linear => "linear".into(),
                crate::psd::Spacing::Geometric => "geometric".into(),
            },
            per_class_min: p.per_class_min,
            n_min: p.n_min,
            n_max: p.n_max,
            width: self.width,
            seed: self.seed,
            batch_size: self.batch_size,
            batch_period_ms: self.batch_period_ms,
        })
    }
}

/// Collects the batches of one run, in sequence order without gaps.
#[derive(Default)]
struct Collector {
    particles: Vec<Particle>,
    pending: BTreeMap<u64, ParticleBatch>,
    next: u64,
}

impl Collector {
    fn add(&mut self, b: ParticleBatch) -> anyhow::Result<()> {
        self.pending.insert(b.sequence, b);
        while let Some(b) = self.pending.remove(&self.next) {
            if b.first_id as usize != self.particles.len() {
                anyhow::bail!(
                    "batch {} starts at disc {}, expected {}",
                    b.sequence,
                    b.first_id,
                    self.particles.len()
                );
            }
            for p in &b.particles {
                self.particles.push(Particle::try_from(p)?);
            }
            self.next += 1;
        }
        Ok(())
    }
}

/// Send `req` to the node `config` describes and collect the run; `progress` sees every
/// status of the run. Needs a multi-threaded runtime.
pub async fn send(
    config: &crate::config::NodeConfig,
    req: &PackingRequest,
    timeout: Duration,
    mut progress: impl FnMut(&RunStatus),
) -> anyhow::Result<Received> {
    let ns = &config.namespace;
    let z = super::tool::session(config).await?;
    let (_sub, mut rx) = z
        .subscribe(&crate::transport::ros_name(ns, "*")[1..])
        .await?;
    let request_key = Topic::Request.key(ns);
    if !z.wait_for_subscriber(&request_key, timeout).await? {
        anyhow::bail!("no node subscribes to {request_key} (waited {timeout:?})");
    }
    let payload = req.encode();
    tokio::task::block_in_place(|| z.put(&request_key, &payload))
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    let mut collector = Collector::default();
    let mut descriptors = None;
    let mut cancel_sent = false;
    let ctrl_c = tokio::signal::ctrl_c();
    tokio::pin!(ctrl_c);
    loop {
        let (key, cdr) = tokio::select! {
            got = rx.recv() => match got {
                Some(m) => m,
                None => anyhow::bail!("zenoh session closed"),
            },
            _ = &mut ctrl_c, if !cancel_sent => {
                cancel_sent = true;
                let c = Cancel { request_id: req.request_id.clone() }.encode();
                tokio::task::block_in_place(|| z.put(&Topic::Cancel.key(ns), &c))
                    .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
                continue;
            }
        };
        match Topic::from_name(ns, &key) {
            Some(Topic::Particles) => {
                let b = ParticleBatch::decode(&cdr)?;
                if b.request_id == req.request_id {
                    collector.add(b)?;
                }
            }
            Some(Topic::Descriptors) => {
                let d = Descriptors::decode(&cdr)?;
                if d.request_id == req.request_id {
                    descriptors = Some(d);
                }
            }
            Some(Topic::Status) => {
                let s = RunStatus::decode(&cdr)?;
                if s.request_id != req.request_id {
                    continue;
                }
                progress(&s);
                match s.state {
                    RunStatus::REJECTED => {
                        return Err(Rejected {
                            request_id: s.request_id,
                            message: s.message,
                        }
                        .into())
                    }
                    RunStatus::DONE | RunStatus::CANCELLED | RunStatus::FAILED => {
                        if collector.particles.len() as u64 != s.deposited {
                            anyhow::bail!(
                                "received {} discs of the {} published",
                                collector.particles.len(),
                                s.deposited
                            );
                        }
                        return Ok(Received {
                            status: s,
                            particles: collector.particles,
                            descriptors,
                        });
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
}

/// The request id `polypack request` uses without `--id`: `request-<pid>-<unix seconds>`.
pub fn default_id() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    format!("request-{}-{secs}", std::process::id())
}

/// The request the flags describe, checked as the node will check it (except the node's own
/// `n-max` ceiling), and the run it stands for (spec and size distribution, for writing).
pub fn prepare(args: &Args) -> anyhow::Result<(PackingRequest, crate::node::request::Job)> {
    crate::validate::check_range("timeout", args.timeout, 0.0, false, 3600.0, false)?;
    let req = args.message(args.id.clone().unwrap_or_else(default_id))?;
    let mut local = crate::config::NodeConfig::default();
    local.limits.max_particles = crate::psd::MAX_N_MAX;
    let job = crate::node::request::validate(&req, &local)?;
    Ok((req, job))
}

/// Send `req` to the node of `config` with a progress bar on stderr; the run must end DONE
/// (a cancelled run is reported on stderr and returned as it is).
pub async fn follow(
    config: &crate::config::NodeConfig,
    req: &PackingRequest,
    timeout: Duration,
) -> anyhow::Result<Received> {
    let bar = super::pack::progress_bar(0, "streaming");
    let got = send(config, req, timeout, |s| {
        bar.set_length(s.total);
        bar.set_position(s.deposited);
    })
    .await?;
    bar.finish_and_clear();
    match got.status.state {
        RunStatus::DONE => {}
        RunStatus::CANCELLED => eprintln!("polypack: {}", got.status.message),
        _ => anyhow::bail!("run failed: {}", got.status.message),
    }
    Ok(got)
}

/// Send the request, show progress on stderr, write the output like `pack` does.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = args.config.load()?;
    // Refuse bad flags before contacting the node (whose own limit decides n-max).
    let (req, job) = prepare(&args)?;
    if let Some(dir) = &args.out {
        super::prepare_out(dir)?;
    }
    let rt = super::tool::runtime()?;
    let got = rt.block_on(follow(&config, &req, Duration::from_secs_f64(args.timeout)))?;
    if let Some(dir) = &args.out {
        crate::output::pack::write_dir(dir, &job.spec, &job.psd, &got.particles)?;
    }
    if let Some(d) = &got.descriptors {
        println!("{}", serde_json::to_string(d)?);
    }
    Ok(())
}
