//! `polypack bench-stream`: the speed of streaming, recording and replay (the figures of the
//! README's speed section). Every measurement that needs a consumer starts one in another
//! process (this binary, hidden subcommands `zenoh-sub` / `iox-sub`) and isolates itself: its
//! own zenoh namespace `bench/PID` on a free loopback port, its own iceoryx2 root directory and
//! service, its own temporary directory for files.
//!
//! - `zenoh`: the same packing deposited alone, through the node's run loop
//!   ([`crate::node::run::execute`]) publishing to no transport, and through the run loop
//!   streaming to a zenoh subscriber process until it holds every disc (wall and CPU time).
//! - `iceoryx2`: delivery latency of particle batches to a subscriber process (publication time
//!   in the batch header, same machine clock), waiting on the event, spinning or sleeping.
//! - `record`: the recorder alone on prebuilt batches: particle batches only, the Foxglove scene
//!   channel only, and the node's recorder sink (both, as the node writes them).
//! - `replay`: `polypack replay --rate 0` on a recording made by the node's recorder: read-only
//!   load and decode, and republishing to a zenoh subscriber process.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use anyhow::Context;

use super::bench::{median, timed_deposition};
use super::pack::PackArgs;
use crate::config::{Iceoryx2Config, RecordingConfig, ZenohConfig};
use crate::geometry::Particle;
use crate::msgs::foxglove_msgs::SceneUpdate;
use crate::msgs::polypack_msgs::ParticleBatch;
use crate::msgs::RosMessage;
use crate::node::recorder::{now_ns, RecorderSink, SCENE_FRAME};
use crate::node::request::Job;
use crate::node::run::{execute, Outcome};
use crate::node::Sinks;
use crate::psd::Psd;
use crate::record::scene::{batch_scene, time_from_ns};
use crate::record::{Recorder, RecorderConfig};
use crate::transport::iceoryx2::{
    latency_quantile, IceoryxError, IceoryxSubscriber, IceoryxTransport,
};
use crate::transport::zenoh::{Role, ZenohTransport};
use crate::transport::{ros_name, Batch, Body, Outbound, Sink, Topic, TransportError};
use crate::validate::ParamError;

/// How long the benchmark waits for a subscriber process to connect or to report.
const CHILD_TIMEOUT: Duration = Duration::from_secs(120);

/// Arguments of `polypack bench-stream`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// What to measure.
    #[command(subcommand)]
    pub what: What,
}

/// The measurements.
#[derive(Debug, clap::Subcommand)]
pub enum What {
    /// Deposition alone vs streaming the same packing to a zenoh subscriber process.
    Zenoh(ZenohArgs),
    /// Delivery latency of iceoryx2 batches to a subscriber process.
    Iceoryx2(IoxArgs),
    /// Recorder throughput on prebuilt batches (particles, scene, both as the node does).
    Record(RecordArgs),
    /// `replay --rate 0` throughput: read-only decode, and to a zenoh subscriber process.
    Replay(RecordArgs),
    /// The subscriber process of `zenoh` and `replay` (started by them).
    #[command(hide = true)]
    ZenohSub(ZenohSubArgs),
    /// The subscriber process of `iceoryx2` (started by it).
    #[command(hide = true)]
    IoxSub(IoxSubArgs),
}

/// How the streamed packing is batched, and how often each measurement is repeated.
#[derive(Debug, Clone, clap::Args)]
pub struct Common {
    /// What to pack (run i uses seed + i).
    #[command(flatten)]
    pub pack: PackArgs,
    /// Discs per batch, in [1, 1000000] (the node's default is 1000).
    #[arg(long, default_value_t = 1000)]
    pub batch: usize,
    /// Longest time between two batches, ms, ≥ 1 (the node's default is 20).
    #[arg(long, default_value_t = 20)]
    pub period_ms: u64,
    /// Timed runs of each measurement (≥ 1); the median is reported.
    #[arg(long, default_value_t = 5)]
    pub repeat: u32,
}

impl Common {
    fn check(&self) -> Result<(), ParamError> {
        if self.repeat == 0 {
            return Err(ParamError::new("repeat", 0, "an integer ≥ 1"));
        }
        if !(1..=1_000_000).contains(&self.batch) {
            return Err(ParamError::new(
                "batch",
                self.batch,
                "an integer in [1, 1000000]",
            ));
        }
        if self.period_ms == 0 {
            return Err(ParamError::new("period-ms", 0, "an integer ≥ 1"));
        }
        Ok(())
    }

    /// The node's job for run `i`.
    fn job(&self, i: u32) -> anyhow::Result<Job> {
        let base = self.pack.spec()?;
        let spec = crate::deposit::PackSpec {
            seed: base.seed + u64::from(i),
            ..base
        };
        Ok(Job {
            request_id: format!("bench-{i}"),
            spec,
            psd: Psd::new(spec.psd)?,
            batch: self.batch,
            period: Duration::from_millis(self.period_ms),
        })
    }
}

/// Arguments of `polypack bench-stream zenoh`.
#[derive(Debug, clap::Args)]
pub struct ZenohArgs {
    /// Packing, batching, repetitions.
    #[command(flatten)]
    pub common: Common,
}

/// Arguments of `polypack bench-stream iceoryx2`.
#[derive(Debug, clap::Args)]
pub struct IoxArgs {
    /// Batches published (≥ 1).
    #[arg(long, default_value_t = 10_000)]
    pub batches: u64,
    /// Discs per batch, in [1, 100000].
    #[arg(long, default_value_t = 1000)]
    pub batch: usize,
    /// Time between two publications, µs (0: back to back, as fast as the subscriber takes
    /// them).
    #[arg(long, default_value_t = 1000)]
    pub period_us: u64,
    /// How the subscriber waits for a batch.
    #[arg(long, value_enum, default_value_t = WaitMode::Event)]
    pub wait: WaitMode,
    /// With `--wait sleep`: the sleep between two polls, µs.
    #[arg(long, default_value_t = 10)]
    pub sleep_us: u64,
    /// Batches at the start left out of the statistics (first touch of shared memory).
    #[arg(long, default_value_t = 10)]
    pub warmup: u64,
}

/// How the iceoryx2 subscriber process waits for the next batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WaitMode {
    /// Sleep on the service's event until the publisher's notification
    /// (`IceoryxSubscriber::recv_timeout`, what consumers use).
    Event,
    /// Poll, yielding the core between polls.
    Spin,
    /// Poll, sleeping `--sleep-us` between polls.
    Sleep,
}

/// Arguments of `polypack bench-stream record` and `replay`.
#[derive(Debug, clap::Args)]
pub struct RecordArgs {
    /// Packing (deposited once, then recorded `--repeat` times), batching, repetitions.
    #[command(flatten)]
    pub common: Common,
    /// Directory for the temporary recordings (default: the system's temporary directory).
    #[arg(long)]
    pub dir: Option<PathBuf>,
    /// zstd level of the recordings, in [-10, 19] other than 0 (negative: zstd's fast levels).
    #[arg(
        long,
        default_value_t = crate::record::DEFAULT_ZSTD_LEVEL,
        allow_negative_numbers = true
    )]
    pub zstd_level: i32,
    /// Threads compressing the recordings' chunks beside the writing thread, in [0, 8].
    #[arg(long, default_value_t = crate::record::DEFAULT_ZSTD_THREADS)]
    pub zstd_threads: u32,
}

/// Arguments of the hidden `zenoh-sub` subscriber process.
#[derive(Debug, clap::Args)]
pub struct ZenohSubArgs {
    /// The publisher's listen endpoint.
    #[arg(long)]
    pub endpoint: String,
    /// The namespace of the topics.
    #[arg(long)]
    pub namespace: String,
    /// Discs of one run: a report line is printed when a run's discs are all in.
    #[arg(long)]
    pub discs: u64,
    /// Runs to receive before exiting.
    #[arg(long)]
    pub runs: u32,
}

/// Arguments of the hidden `iox-sub` subscriber process.
#[derive(Debug, clap::Args)]
pub struct IoxSubArgs {
    /// iceoryx2 root directory.
    #[arg(long)]
    pub root: String,
    /// iceoryx2 prefix.
    #[arg(long)]
    pub prefix: String,
    /// iceoryx2 service name.
    #[arg(long)]
    pub service: String,
    /// Batches to receive before reporting.
    #[arg(long)]
    pub batches: u64,
    /// Batches left out of the statistics.
    #[arg(long)]
    pub warmup: u64,
    /// How to wait.
    #[arg(long, value_enum)]
    pub wait: WaitMode,
    /// Sleep between polls with `--wait sleep`, µs.
    #[arg(long)]
    pub sleep_us: u64,
}

/// Run one measurement.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.what {
        What::Zenoh(a) => zenoh(&a.common),
        What::Iceoryx2(a) => iceoryx2(&a),
        What::Record(a) => record(&a),
        What::Replay(a) => replay(&a),
        What::ZenohSub(a) => zenoh_sub(&a),
        What::IoxSub(a) => iox_sub(&a),
    }
}

/// The 1-minute load average now (Linux; `None` elsewhere).
fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// CPU time the calling thread has run so far, ns (Linux `schedstat`; 0 elsewhere): unlike
/// wall time, it does not grow when other jobs take the cores.
fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

/// CPU time all threads of this process have run so far, ns (Linux; 0 elsewhere).
fn process_cpu_ns() -> u64 {
    std::fs::read_dir("/proc/self/task")
        .map(|tasks| {
            tasks
                .filter_map(Result::ok)
                .filter_map(|t| std::fs::read_to_string(t.path().join("schedstat")).ok())
                .filter_map(|s| s.split_whitespace().next()?.parse::<u64>().ok())
                .sum()
        })
        .unwrap_or(0)
}

/// A subscriber process (this binary with `args`) and its report lines.
struct Subscriber {
    child: Child,
    lines: mpsc::Receiver<String>,
}

impl Subscriber {
    fn spawn(args: &[&str]) -> anyhow::Result<Self> {
        let exe = std::env::current_exe().context("cannot find this executable")?;
        let mut child = Command::new(exe)
            .arg("bench-stream")
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .context("cannot start the subscriber process")?;
        let out = child.stdout.take().context("no subscriber stdout")?;
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Ok(Self { child, lines })
    }

    /// The next report line, as JSON.
    fn report(&self) -> anyhow::Result<serde_json::Value> {
        let line = self
            .lines
            .recv_timeout(CHILD_TIMEOUT)
            .context("the subscriber process did not report")?;
        serde_json::from_str(&line).with_context(|| format!("subscriber said {line:?}"))
    }

    fn wait(mut self) -> anyhow::Result<()> {
        let status = self.child.wait()?;
        anyhow::ensure!(status.success(), "subscriber process failed: {status}");
        Ok(())
    }
}

fn field(v: &serde_json::Value, key: &str) -> anyhow::Result<u64> {
    v[key]
        .as_u64()
        .with_context(|| format!("no {key} in report {v}"))
}

/// A zenoh publisher session on a free loopback port under namespace `bench/PID`, and a
/// subscriber process connected to it expecting `runs` runs of `discs` discs.
fn zenoh_pair(
    rt: &tokio::runtime::Runtime,
    discs: u64,
    runs: u32,
) -> anyhow::Result<(ZenohTransport, Subscriber)> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let ns = format!("bench/{}", std::process::id());
    let config = ZenohConfig {
        listen: vec![endpoint.clone()],
        ..ZenohConfig::default()
    };
    let z = rt.block_on(ZenohTransport::open(&config, Role::Node, &ns, None))?;
    let sub = Subscriber::spawn(&[
        "zenoh-sub",
        "--endpoint",
        &endpoint,
        "--namespace",
        &ns,
        "--discs",
        &discs.to_string(),
        "--runs",
        &runs.to_string(),
    ])?;
    sub.report()?;
    for topic in [Topic::Particles, Topic::Status] {
        let matched = rt.block_on(z.wait_for_subscriber(&topic.key(&ns), CHILD_TIMEOUT))?;
        anyhow::ensure!(matched, "the subscriber process did not connect");
    }
    Ok((z, sub))
}

/// A sink that times the sink inside it: CDR encoding and sending, for batches and for the
/// other messages.
struct Timed<S> {
    inner: S,
    /// Discs of a whole run: the batch that ends with the last of them is the run's last.
    run_discs: u64,
    batches: AtomicU64,
    discs: AtomicU64,
    encode_ns: AtomicU64,
    batch_send_ns: AtomicU64,
    others: AtomicU64,
    other_ns: AtomicU64,
    last_batch_ns: AtomicU64,
    last_batch_cpu_ns: AtomicU64,
}

impl<S: Sink> Timed<S> {
    fn new(inner: S, run_discs: u64) -> Self {
        Self {
            inner,
            run_discs,
            batches: AtomicU64::new(0),
            discs: AtomicU64::new(0),
            encode_ns: AtomicU64::new(0),
            batch_send_ns: AtomicU64::new(0),
            others: AtomicU64::new(0),
            other_ns: AtomicU64::new(0),
            last_batch_ns: AtomicU64::new(0),
            last_batch_cpu_ns: AtomicU64::new(0),
        }
    }

    /// When the last batch was handed over, ns since the Unix epoch, and the CPU time of the
    /// process then ([`process_cpu_ns`], read at the run's last batch only: reading it costs
    /// about as much as a batch's publication).
    fn last_batch(&self) -> (u64, u64) {
        (
            self.last_batch_ns.load(Ordering::Relaxed),
            self.last_batch_cpu_ns.load(Ordering::Relaxed),
        )
    }

    /// The counters since the last call, as JSON (the counters restart at 0).
    fn take(&self) -> serde_json::Value {
        let t = |a: &AtomicU64| a.swap(0, Ordering::Relaxed);
        let (batches, discs) = (t(&self.batches), t(&self.discs));
        let (encode, send) = (t(&self.encode_ns), t(&self.batch_send_ns));
        let (others, other_ns) = (t(&self.others), t(&self.other_ns));
        serde_json::json!({
            "batches": batches,
            "encode_s": encode as f64 * 1e-9,
            "batch_send_s": send as f64 * 1e-9,
            "ns_per_batch": (encode + send) as f64 / batches.max(1) as f64,
            "ns_per_disc": (encode + send) as f64 / discs.max(1) as f64,
            "other_messages": others,
            "other_s": other_ns as f64 * 1e-9,
        })
    }
}

fn elapsed_ns(t: Instant) -> u64 {
    u64::try_from(t.elapsed().as_nanos()).unwrap_or(u64::MAX)
}

impl<S: Sink> Sink for Timed<S> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn publish(&self, msg: &Outbound<'_>) -> Result<(), TransportError> {
        let t0 = Instant::now();
        msg.cdr();
        let encoded = elapsed_ns(t0);
        let t1 = Instant::now();
        let r = self.inner.publish(msg);
        let sent = elapsed_ns(t1);
        if let Body::Batch(b) = msg.body() {
            self.batches.fetch_add(1, Ordering::Relaxed);
            self.discs
                .fetch_add(b.particles.len() as u64, Ordering::Relaxed);
            self.encode_ns.fetch_add(encoded, Ordering::Relaxed);
            self.batch_send_ns.fetch_add(sent, Ordering::Relaxed);
            self.last_batch_ns.store(now_ns(), Ordering::Relaxed);
            if u64::from(b.first_id) + b.particles.len() as u64 == self.run_discs {
                self.last_batch_cpu_ns
                    .store(process_cpu_ns(), Ordering::Relaxed);
            }
        } else {
            self.others.fetch_add(1, Ordering::Relaxed);
            self.other_ns.fetch_add(encoded + sent, Ordering::Relaxed);
        }
        r
    }

    fn close(&self) -> Result<(), TransportError> {
        self.inner.close()
    }
}

/// A sink that takes everything and does nothing: the node's run loop without transports.
struct Discard;

impl Sink for Discard {
    fn name(&self) -> &'static str {
        "none"
    }

    fn publish(&self, _msg: &Outbound<'_>) -> Result<(), TransportError> {
        Ok(())
    }
}

/// The node's run loop on `job` publishing to `sink` alone; returns when it started (ns since
/// the Unix epoch) and the CPU time of the process then ([`process_cpu_ns`]).
fn run_loop(job: &Job, sink: Arc<dyn Sink>) -> anyhow::Result<(u64, u64)> {
    let mut sinks = Sinks::new();
    sinks.push(sink);
    let start = (now_ns(), process_cpu_ns());
    let outcome = execute(job, &sinks, &AtomicBool::new(false));
    anyhow::ensure!(outcome == Outcome::Done, "run ended {outcome:?}");
    Ok(start)
}

/// `bench-stream zenoh`: per run, the same packing three ways, in a rotating order: the
/// deposition alone; the node's run loop publishing to no transport (until its last batch
/// was handed over); the run loop streaming to the zenoh subscriber process (until the last
/// disc arrived there). The run loop's descriptors come after its last batch and are not
/// timed.
fn zenoh(c: &Common) -> anyhow::Result<()> {
    c.check()?;
    let first = c.job(0)?;
    let n = first.psd.n_particles();
    let rt = super::tool::runtime()?;
    let (z, sub) = zenoh_pair(&rt, n, c.repeat)?;
    let streamed = Arc::new(Timed::new(z, n));
    let bare = Arc::new(Timed::new(Discard, n));
    let mut t: [Vec<f64>; 3] = Default::default();
    let mut cpu: [Vec<f64>; 3] = Default::default();
    let (mut ratios, mut cpu_ratios) = (Vec::new(), Vec::new());
    let (mut per_batch, mut per_disc) = (Vec::new(), Vec::new());
    let load0 = load_average();
    for i in 0..c.repeat {
        let job = c.job(i)?;
        let (mut times, mut cpus) = ([0.0; 3], [0.0; 3]);
        let mut cost = serde_json::Value::Null;
        for k in 0..3 {
            let what = (k + i as usize) % 3;
            let s = |x: u64, from: u64| x.saturating_sub(from) as f64 * 1e-9;
            (times[what], cpus[what]) = match what {
                0 => {
                    let cpu0 = process_cpu_ns();
                    let (_, discs, dt) = timed_deposition(&job.spec, &job.psd)?;
                    anyhow::ensure!(discs.len() as u64 == n, "{} discs", discs.len());
                    (dt, s(process_cpu_ns(), cpu0))
                }
                1 => {
                    let (start, cpu0) = run_loop(&job, bare.clone())?;
                    bare.take();
                    let (end, cpu1) = bare.last_batch();
                    (s(end, start), s(cpu1, cpu0))
                }
                _ => {
                    let (start, cpu0) = run_loop(&job, streamed.clone())?;
                    cost = streamed.take();
                    let report = sub.report()?;
                    anyhow::ensure!(
                        field(&report, "discs")? == n && field(&report, "gaps")? == 0,
                        "the subscriber did not get every batch in order: {report}"
                    );
                    let (_, cpu1) = streamed.last_batch();
                    (s(field(&report, "last_ns")?, start), s(cpu1, cpu0))
                }
            };
        }
        let [a, l, z] = times;
        let [ca, cl, cz] = cpus;
        println!(
            "run {i}: {n} discs; wall: deposition alone {a:.3} s, run loop without transport \
             {l:.3} s, streamed to the subscriber {z:.3} s ({:+.1} %); CPU of this process: \
             {ca:.3} s, {cl:.3} s, {cz:.3} s ({:+.1} %); publish cost {cost}",
            (z / a - 1.0) * 100.0,
            (cz / ca - 1.0) * 100.0
        );
        per_batch.push(cost["ns_per_batch"].as_f64().unwrap_or(f64::NAN));
        per_disc.push(cost["ns_per_disc"].as_f64().unwrap_or(f64::NAN));
        ratios.push(z / a - 1.0);
        cpu_ratios.push(cz / ca - 1.0);
        for (v, x) in t.iter_mut().zip(times) {
            v.push(x);
        }
        for (v, x) in cpu.iter_mut().zip(cpus) {
            v.push(x);
        }
    }
    let load1 = load_average();
    streamed.close()?;
    sub.wait()?;
    let [ma, ml, ms] = t.map(|mut v| median(&mut v));
    let [ca, cl, cs] = cpu.map(|mut v| median(&mut v));
    let summary = serde_json::json!({
        "bench": "zenoh",
        "protocol": first.spec.protocol, "span": first.spec.psd.span,
        "width": first.spec.width, "n_particles": n, "batch": c.batch,
        "period_ms": c.period_ms, "runs": c.repeat,
        "deposition_median_s": ma, "run_loop_median_s": ml, "streamed_median_s": ms,
        "overhead_of_medians": ms / ma - 1.0,
        "overhead_median_of_runs": median(&mut ratios),
        "cpu_deposition_median_s": ca, "cpu_run_loop_median_s": cl, "cpu_streamed_median_s": cs,
        "cpu_overhead_median_of_runs": median(&mut cpu_ratios),
        "publish_ns_per_batch_median": median(&mut per_batch),
        "publish_ns_per_disc_median": median(&mut per_disc),
        "load_before": load0, "load_after": load1,
    });
    let pct = |k: &str| summary[k].as_f64().unwrap_or(f64::NAN) * 100.0;
    println!(
        "median wall: deposition {ma:.3} s, run loop {ml:.3} s, streamed {ms:.3} s, overhead \
         {:+.1} % (median of runs {:+.1} %); median CPU: {ca:.3} s, {cl:.3} s, {cs:.3} s, \
         overhead (median of runs) {:+.1} %; publish {:.0} ns/disc",
        pct("overhead_of_medians"),
        pct("overhead_median_of_runs"),
        pct("cpu_overhead_median_of_runs"),
        summary["publish_ns_per_disc_median"]
            .as_f64()
            .unwrap_or(f64::NAN)
    );
    println!("{summary}");
    Ok(())
}

/// `bench-stream zenoh-sub`: count the discs of each run, check the batches arrive in order,
/// print a JSON line when a run's discs are all in.
fn zenoh_sub(a: &ZenohSubArgs) -> anyhow::Result<()> {
    let config = ZenohConfig {
        listen: vec![a.endpoint.clone()],
        ..ZenohConfig::default()
    };
    let rt = super::tool::runtime()?;
    rt.block_on(async {
        let z = ZenohTransport::open(&config, Role::Tool, &a.namespace, None).await?;
        let (_sub, mut rx) = z.subscribe(&ros_name(&a.namespace, "*")[1..]).await?;
        println!("{{\"ready\":true}}");
        let mut runs = std::collections::HashMap::<String, Run>::new();
        let (mut messages, mut bytes) = (0u64, 0u64);
        let mut reported = 0;
        while reported < a.runs {
            let Some((key, cdr)) = rx.recv().await else {
                anyhow::bail!("the session closed");
            };
            messages += 1;
            bytes += cdr.len() as u64;
            if Topic::from_name(&a.namespace, &key) != Some(Topic::Particles) {
                continue;
            }
            let b = ParticleBatch::decode(&cdr)?;
            let now = now_ns();
            let r = runs.entry(b.request_id.clone()).or_insert(Run {
                first_ns: now,
                ..Run::default()
            });
            if b.sequence != r.batches || u64::from(b.first_id) != r.discs {
                r.gaps += 1;
            }
            r.batches = b.sequence + 1;
            r.discs = u64::from(b.first_id) + b.particles.len() as u64;
            if r.discs >= a.discs {
                let r = runs.remove(&b.request_id).unwrap_or_default();
                let line = serde_json::json!({
                    "request_id": b.request_id, "discs": r.discs, "batches": r.batches,
                    "gaps": r.gaps, "first_ns": r.first_ns, "last_ns": now,
                    "messages": messages, "bytes": bytes,
                });
                println!("{line}");
                (messages, bytes) = (0, 0);
                reported += 1;
            }
        }
        z.close()?;
        anyhow::Ok(())
    })
}

/// What the zenoh subscriber process knows of one run.
#[derive(Debug, Default)]
struct Run {
    discs: u64,
    batches: u64,
    gaps: u64,
    first_ns: u64,
}

/// `bench-stream iceoryx2`: publish prebuilt batches at a fixed period to a subscriber process
/// and print the delivery latencies it measured.
fn iceoryx2(a: &IoxArgs) -> anyhow::Result<()> {
    if a.batches == 0 {
        return Err(ParamError::new("batches", 0, "an integer ≥ 1").into());
    }
    if !(1..=100_000).contains(&a.batch) {
        return Err(ParamError::new("batch", a.batch, "an integer in [1, 100000]").into());
    }
    let root = tempfile::tempdir()?;
    let config = Iceoryx2Config {
        enabled: true,
        service: format!("polypack/bench/{}", std::process::id()),
        root_dir: root.path().display().to_string(),
        prefix: "polypack_bench_".to_string(),
        slow_consumer_wait_ms: 10_000,
        ..Iceoryx2Config::default()
    };
    let tx = IceoryxTransport::open(&config, a.batch)?;
    let sub = Subscriber::spawn(&[
        "iox-sub",
        "--root",
        &config.root_dir,
        "--prefix",
        &config.prefix,
        "--service",
        &config.service,
        "--batches",
        &a.batches.to_string(),
        "--warmup",
        &a.warmup.to_string(),
        "--wait",
        match a.wait {
            WaitMode::Event => "event",
            WaitMode::Spin => "spin",
            WaitMode::Sleep => "sleep",
        },
        "--sleep-us",
        &a.sleep_us.to_string(),
    ])?;
    sub.report()?;
    let t0 = Instant::now();
    while tx.subscriber_count() == 0 {
        anyhow::ensure!(t0.elapsed() < CHILD_TIMEOUT, "no subscriber came");
        std::thread::sleep(Duration::from_millis(1));
    }
    let discs: Vec<Particle> = (0..a.batch as u32)
        .map(|i| Particle {
            id: i,
            x: f64::from(i) * 0.618,
            y: f64::from(i) * 1e-3,
            diameter: 0.5,
            supports: [None, None],
        })
        .collect();
    let mut costs = Vec::with_capacity(a.batches as usize);
    let load0 = load_average();
    let start = Instant::now();
    for k in 0..a.batches {
        let due = Duration::from_micros(a.period_us.saturating_mul(k));
        if let Some(wait) = due.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        let t = Instant::now();
        let first = u32::try_from(k * a.batch as u64).unwrap_or(u32::MAX);
        tx.publish_batch("bench", k, first, &discs)?;
        costs.push(t.elapsed().as_secs_f64() * 1e6);
    }
    let report = sub.report()?;
    let load1 = load_average();
    sub.wait()?;
    let publish_med = median(&mut costs);
    let publish_p99 = costs[((costs.len() as f64 * 0.99).ceil() as usize).saturating_sub(1)];
    let summary = serde_json::json!({
        "bench": "iceoryx2", "batches": a.batches, "batch": a.batch,
        "period_us": a.period_us, "wait": format!("{:?}", a.wait).to_lowercase(),
        "sleep_us": a.sleep_us, "warmup": a.warmup,
        "subscriber": report,
        "publish_us_median": publish_med, "publish_us_p99": publish_p99,
        "missed_deliveries": tx.missed_deliveries(),
        "load_before": load0, "load_after": load1,
    });
    println!(
        "latency p50 {} µs, p99 {} µs, max {} µs over {} batches; publish {:.1} µs/batch \
         (median)",
        report["p50_us"], report["p99_us"], report["max_us"], report["counted"], publish_med
    );
    println!("{summary}");
    Ok(())
}

/// `bench-stream iox-sub`: receive batches, measure their latencies, print them as JSON.
fn iox_sub(a: &IoxSubArgs) -> anyhow::Result<()> {
    let config = Iceoryx2Config {
        enabled: true,
        service: a.service.clone(),
        root_dir: a.root.clone(),
        prefix: a.prefix.clone(),
        ..Iceoryx2Config::default()
    };
    let mut sub = IceoryxSubscriber::open(&config)?;
    println!("{{\"ready\":true}}");
    let (mut received, mut gaps) = (0u64, 0u64);
    let mut latencies = Vec::with_capacity(a.batches as usize);
    let mut idle = Instant::now();
    while received < a.batches {
        let got = match if a.wait == WaitMode::Event {
            sub.recv_timeout(CHILD_TIMEOUT)
        } else {
            sub.try_recv()
        } {
            Ok(Some(b)) => Some(Some(b.latency)),
            Err(IceoryxError::Gap { .. }) => {
                gaps += 1;
                Some(None)
            }
            Ok(None) => None,
            Err(e) => return Err(e.into()),
        };
        match got {
            Some(latency) => {
                received += 1;
                idle = Instant::now();
                if let Some(l) = latency.filter(|_| received > a.warmup) {
                    latencies.push(l);
                }
            }
            None => {
                anyhow::ensure!(idle.elapsed() < CHILD_TIMEOUT, "no batch for too long");
                match a.wait {
                    WaitMode::Event | WaitMode::Spin => std::thread::yield_now(),
                    WaitMode::Sleep => std::thread::sleep(Duration::from_micros(a.sleep_us)),
                }
            }
        }
    }
    let mean =
        latencies.iter().map(Duration::as_secs_f64).sum::<f64>() / latencies.len().max(1) as f64;
    let counted = latencies.len();
    let mut q =
        |p: f64| latency_quantile(&mut latencies, p).map_or(f64::NAN, |d| d.as_secs_f64() * 1e6);
    let line = serde_json::json!({
        "received": received, "gaps": gaps, "counted": counted,
        "p50_us": q(0.5), "p99_us": q(0.99), "p999_us": q(0.999), "max_us": q(1.0),
        "mean_us": mean * 1e6,
    });
    println!("{line}");
    Ok(())
}

/// The discs of `c`'s first packing, deposited once, with the deposition time.
fn prebuilt(c: &Common) -> anyhow::Result<(Job, Vec<Particle>)> {
    let job = c.job(0)?;
    let (_, discs, dt) = timed_deposition(&job.spec, &job.psd)?;
    println!(
        "deposited {} discs in {dt:.3} s ({:.0} discs/s)",
        discs.len(),
        discs.len() as f64 / dt
    );
    Ok((job, discs))
}

fn batches<'a>(request_id: &'a str, discs: &'a [Particle], size: usize) -> Vec<Batch<'a>> {
    discs
        .chunks(size)
        .enumerate()
        .map(|(k, particles)| Batch {
            request_id,
            sequence: k as u64,
            first_id: (k * size) as u32,
            particles,
        })
        .collect()
}

/// Bytes of the files in `dir`.
fn dir_bytes(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .map(|it| {
            it.filter_map(Result::ok)
                .filter_map(|e| e.metadata().ok())
                .map(|m| m.len())
                .sum()
        })
        .unwrap_or(0)
}

/// What `bench-stream record` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Channels {
    /// Particle batches only (CDR encode + MCAP write + zstd).
    Particles,
    /// The Foxglove scene of each batch only.
    Scene,
    /// The node's recorder sink: batches and their scenes.
    Node,
}

/// Wall and CPU time of writing the messages of a recording, and wall time of finishing it.
#[derive(Debug, Clone, Copy)]
struct RecordTimes {
    /// Writing the messages, s.
    write: f64,
    /// CPU time of the writing thread while writing the messages, s.
    write_cpu: f64,
    /// Finishing the file (last chunk, summary, fsync, rename), s.
    finish: f64,
}

/// Record every batch once into the empty directory `dir`.
fn record_once(
    what: Channels,
    a: &RecordArgs,
    dir: &Path,
    batches: &[Batch<'_>],
    ns: &str,
) -> anyhow::Result<RecordTimes> {
    let t0 = Instant::now();
    let cpu0 = thread_cpu_ns();
    let written = match what {
        Channels::Node => {
            let config = RecordingConfig {
                dir: dir.to_path_buf(),
                zstd_level: a.zstd_level,
                zstd_threads: a.zstd_threads,
                ..RecordingConfig::default()
            };
            let sink = RecorderSink::create(&config, ns)?;
            for b in batches {
                sink.publish(&Outbound::new(Body::Batch(*b)))?;
            }
            let written = (t0.elapsed(), thread_cpu_ns());
            sink.close()?;
            written
        }
        Channels::Particles | Channels::Scene => {
            let mut config = RecorderConfig::new(dir, "bench");
            config.zstd_level = a.zstd_level;
            config.zstd_threads = a.zstd_threads;
            let mut rec = Recorder::create(config)?;
            let topic = if what == Channels::Particles {
                rec.add_topic_for::<ParticleBatch>(&Topic::Particles.ros_name(ns))?
            } else {
                rec.add_topic_for::<SceneUpdate>(&ros_name(ns, "scene"))?
            };
            for b in batches {
                let t = now_ns();
                if what == Channels::Particles {
                    rec.write_cdr(topic, t, t, Outbound::new(Body::Batch(*b)).cdr())?;
                } else {
                    let scene = batch_scene(&b.to_msg(), time_from_ns(t), SCENE_FRAME);
                    rec.write(topic, t, &scene)?;
                }
            }
            let written = (t0.elapsed(), thread_cpu_ns());
            rec.finish()?;
            written
        }
    };
    Ok(RecordTimes {
        write: written.0.as_secs_f64(),
        write_cpu: written.1.saturating_sub(cpu0) as f64 * 1e-9,
        finish: (t0.elapsed() - written.0).as_secs_f64(),
    })
}

/// `bench-stream record`: the recorder alone on prebuilt batches.
fn record(a: &RecordArgs) -> anyhow::Result<()> {
    a.common.check()?;
    let (job, discs) = prebuilt(&a.common)?;
    let batches = batches(&job.request_id, &discs, a.common.batch);
    let dir = a.dir.clone().unwrap_or_else(std::env::temp_dir);
    let ns = format!("bench/{}", std::process::id());
    let n = discs.len() as f64;
    let mut results = serde_json::Map::new();
    let load0 = load_average();
    for (name, what) in [
        ("particles", Channels::Particles),
        ("scene", Channels::Scene),
        ("node", Channels::Node),
    ] {
        let (mut writes, mut cpus, mut finishes, mut size) =
            (Vec::new(), Vec::new(), Vec::new(), 0);
        for i in 0..a.common.repeat {
            let tmp = tempfile::tempdir_in(&dir)?;
            let t = record_once(what, a, tmp.path(), &batches, &ns)?;
            let bytes = dir_bytes(tmp.path());
            println!(
                "{name} run {i}: messages written in {:.3} s ({:.3e} discs/s; CPU {:.3} s), \
                 file finished in {:.3} s, {:.1} MB on disk",
                t.write,
                n / t.write,
                t.write_cpu,
                t.finish,
                bytes as f64 * 1e-6
            );
            writes.push(t.write);
            cpus.push(t.write_cpu);
            finishes.push(t.finish);
            size = bytes;
        }
        let (w, c, f) = (
            median(&mut writes),
            median(&mut cpus),
            median(&mut finishes),
        );
        println!(
            "{name}: median {w:.3} s writing ({:.3e} discs/s; {:.3e} discs per CPU second) + \
             {f:.3} s finishing ({:.3e} discs/s overall), {:.1} B/disc on disk",
            n / w,
            n / c,
            n / (w + f),
            size as f64 / n
        );
        results.insert(
            name.to_string(),
            serde_json::json!({
                "write_median_s": w, "write_cpu_median_s": c, "finish_median_s": f,
                "discs_per_s": n / w, "discs_per_cpu_s": n / c,
                "discs_per_s_with_finish": n / (w + f), "file_bytes": size,
            }),
        );
    }
    let summary = serde_json::json!({
        "bench": "record", "protocol": job.spec.protocol, "span": job.spec.psd.span,
        "n_particles": discs.len(), "batch": a.common.batch, "runs": a.common.repeat,
        "zstd_level": a.zstd_level, "zstd_threads": a.zstd_threads, "results": results,
        "load_before": load0, "load_after": load_average(),
    });
    println!("{summary}");
    Ok(())
}

/// `bench-stream replay`: record prebuilt batches with the node's recorder (batches and their
/// scenes), then time loading and decoding the file, and republishing it at `--rate 0` to a
/// subscriber process (all topics, and the particle topic only).
fn replay(a: &RecordArgs) -> anyhow::Result<()> {
    use super::replay::{load, publish};
    a.common.check()?;
    let (job, discs) = prebuilt(&a.common)?;
    let n = discs.len() as u64;
    let dir = a.dir.clone().unwrap_or_else(std::env::temp_dir);
    let tmp = tempfile::tempdir_in(&dir)?;
    let ns = format!("bench/{}", std::process::id());
    let t = record_once(
        Channels::Node,
        a,
        tmp.path(),
        &batches(&job.request_id, &discs, a.common.batch),
        &ns,
    )?;
    let file = std::fs::read_dir(tmp.path())?
        .next()
        .context("no recording")??
        .path();
    println!(
        "recorded {n} discs in {:.3} s: {} ({:.1} MB)",
        t.write + t.finish,
        file.display(),
        std::fs::metadata(&file)?.len() as f64 * 1e-6
    );
    let particles_topic = Topic::Particles.ros_name(&ns);
    let (mut load_s, mut decode_s) = (Vec::new(), Vec::new());
    let mut messages = Vec::new();
    for _ in 0..a.common.repeat {
        let t0 = Instant::now();
        messages = load(&file, &[])?;
        load_s.push(t0.elapsed().as_secs_f64());
        let t1 = Instant::now();
        let mut decoded = 0;
        for (topic, _, cdr) in &messages {
            if *topic == particles_topic {
                decoded += ParticleBatch::decode(cdr)?.particles.len() as u64;
            }
        }
        decode_s.push(t1.elapsed().as_secs_f64());
        anyhow::ensure!(
            decoded == n,
            "{decoded} discs in the recording, expected {n}"
        );
    }
    let (ml, md) = (median(&mut load_s), median(&mut decode_s));
    println!(
        "read-only: load (read + MCAP + zstd) {ml:.3} s = {:.3e} discs/s; CDR decode {md:.3} s \
         = {:.3e} discs/s; both {:.3e} discs/s",
        n as f64 / ml,
        n as f64 / md,
        n as f64 / (ml + md)
    );
    let particles_only: Vec<_> = messages
        .iter()
        .filter(|m| m.0 == particles_topic)
        .cloned()
        .collect();
    let rt = super::tool::runtime()?;
    let (z, sub) = zenoh_pair(&rt, n, 2 * a.common.repeat)?;
    let mut results = serde_json::Map::new();
    let load0 = load_average();
    for (name, msgs) in [
        ("all_topics", &messages),
        ("particles_only", &particles_only),
    ] {
        let mut times = Vec::new();
        for i in 0..a.common.repeat {
            let start = now_ns();
            let t0 = Instant::now();
            let sent = publish(&z, msgs, 0.0)?;
            let put_s = t0.elapsed().as_secs_f64();
            let report = sub.report()?;
            anyhow::ensure!(
                field(&report, "discs")? == n && field(&report, "gaps")? == 0,
                "the subscriber did not get every batch in order: {report}"
            );
            let dt = field(&report, "last_ns")?.saturating_sub(start) as f64 * 1e-9;
            println!(
                "{name} run {i}: {sent} messages put in {put_s:.3} s, last disc at the \
                 subscriber after {dt:.3} s: {:.3e} discs/s ({:.1} MB received)",
                n as f64 / dt,
                field(&report, "bytes")? as f64 * 1e-6
            );
            times.push(dt);
        }
        let med = median(&mut times);
        println!("{name}: median {med:.3} s, {:.3e} discs/s", n as f64 / med);
        results.insert(
            name.to_string(),
            serde_json::json!({"median_s": med, "discs_per_s": n as f64 / med}),
        );
    }
    let load1 = load_average();
    z.close()?;
    sub.wait()?;
    let summary = serde_json::json!({
        "bench": "replay", "protocol": job.spec.protocol, "span": job.spec.psd.span,
        "n_particles": n, "batch": a.common.batch, "runs": a.common.repeat,
        "load_median_s": ml, "decode_median_s": md,
        "read_only_discs_per_s": n as f64 / (ml + md),
        "to_subscriber": results, "load_before": load0, "load_after": load1,
    });
    println!("{summary}");
    Ok(())
}
