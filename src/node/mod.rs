//! The streaming node: takes `PackingRequest`s from every enabled transport, runs up to
//! `limits.concurrency` depositions at once on blocking threads (the rest wait in a queue of
//! `limits.queue`; past it a request is rejected with "busy"), streams each run's discs in
//! batches as they are deposited, reports `RunStatus` progress and publishes the final
//! `Descriptors`; records the whole session. Runs until its shutdown future completes
//! (SIGINT/SIGTERM for `polypack node`), then cancels what is left and finishes the recording.
//!
//! Status sequence of a run: `ACCEPTED` (or `QUEUED` then, when a slot frees, `ACCEPTED`),
//! `RUNNING` once and after every batch, then `DONE`, `CANCELLED` (with the number of discs
//! published) or `FAILED`. A refused request gets a single `REJECTED` whose message is the
//! CLI's error text for the bad field, or starts with "busy".

#[cfg(feature = "mcap")]
pub mod recorder;
pub mod request;
pub mod run;

use std::collections::{HashMap, VecDeque};
use std::future::Future;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::mpsc;

use crate::config::NodeConfig;
use crate::msgs::polypack_msgs::{Cancel, RunStatus};
use crate::msgs::RosMessage;
use crate::transport::{Body, Inbound, Outbound, Sink, Topic, TransportError, INBOUND_CAPACITY};
use crate::validate::ParamError;
use request::Job;

/// How often the node ticks its sinks (the recorder flushes when its interval has passed).
pub const TICK: Duration = Duration::from_millis(100);

/// Why the node cannot start.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// A configuration value the node cannot honour.
    #[error(transparent)]
    Config(#[from] ParamError),
    /// A transport could not be opened.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The recording could not be started.
    #[cfg(feature = "mcap")]
    #[error("recording: {0}")]
    Record(#[from] crate::record::RecordError),
}

/// Every sink of the session; a failing sink is logged and the others still get the message.
#[derive(Clone, Default)]
pub struct Sinks(Vec<Arc<dyn Sink>>);

impl Sinks {
    /// No sinks yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add one sink.
    pub fn push(&mut self, sink: Arc<dyn Sink>) {
        self.0.push(sink);
    }

    /// Send one message to every sink.
    pub fn publish(&self, body: Body<'_>) {
        let msg = Outbound::new(body);
        for s in &self.0 {
            if let Err(e) = s.publish(&msg) {
                tracing::error!(sink = s.name(), "{e}");
            }
        }
    }

    /// Send one status to every sink.
    pub fn status(&self, status: &RunStatus) {
        self.publish(Body::Status(status));
    }

    fn observe(&self, msg: &Inbound) {
        for s in &self.0 {
            if let Err(e) = s.observe(msg) {
                tracing::error!(sink = s.name(), "{e}");
            }
        }
    }

    fn tick(&self) {
        for s in &self.0 {
            if let Err(e) = s.tick() {
                tracing::error!(sink = s.name(), "{e}");
            }
        }
    }

    fn close(&self) {
        for s in &self.0 {
            if let Err(e) = s.close() {
                tracing::error!(sink = s.name(), "{e}");
            }
        }
    }
}

/// Open every sink `config` enables; inbound requests and cancels go to `inbound`.
pub async fn open_sinks(
    config: &NodeConfig,
    inbound: &mpsc::Sender<Inbound>,
) -> Result<Sinks, NodeError> {
    #[cfg_attr(
        not(any(
            feature = "mcap",
            feature = "zenoh",
            feature = "ros2",
            feature = "iceoryx2"
        )),
        allow(unused_mut)
    )]
    let mut sinks = Sinks::new();
    #[cfg(not(any(feature = "zenoh", feature = "ros2")))]
    let _ = inbound;
    #[cfg(feature = "mcap")]
    if config.recording.enabled {
        let rec = recorder::RecorderSink::create(&config.recording, &config.namespace)?;
        sinks.push(Arc::new(rec));
    }
    if config.zenoh.enabled {
        #[cfg(feature = "zenoh")]
        {
            use crate::transport::zenoh::{Role, ZenohTransport};
            let z = ZenohTransport::open(
                &config.zenoh,
                Role::Node,
                &config.namespace,
                Some(inbound.clone()),
            )
            .await?;
            sinks.push(Arc::new(z));
        }
        #[cfg(not(feature = "zenoh"))]
        return Err(not_built("zenoh.enabled", "zenoh").into());
    }
    if config.ros2.enabled {
        #[cfg(feature = "ros2")]
        {
            use crate::transport::ros2::Ros2Transport;
            let r = Ros2Transport::start(&config.ros2, &config.namespace, inbound.clone())
                .map_err(crate::transport::TransportError::from)?;
            sinks.push(Arc::new(r));
        }
        #[cfg(not(feature = "ros2"))]
        return Err(not_built("ros2.enabled", "ros2").into());
    }
    if config.iceoryx2.enabled {
        #[cfg(feature = "iceoryx2")]
        {
            use crate::transport::iceoryx2::IceoryxTransport;
            let batch = usize::try_from(config.batching.count).unwrap_or(usize::MAX);
            let x = IceoryxTransport::open(&config.iceoryx2, batch)
                .map_err(crate::transport::TransportError::from)?;
            sinks.push(Arc::new(x));
        }
        #[cfg(not(feature = "iceoryx2"))]
        return Err(not_built("iceoryx2.enabled", "iceoryx2").into());
    }
    #[cfg(not(feature = "mcap"))]
    if config.recording.enabled {
        return Err(not_built("recording.enabled", "MCAP recording (feature mcap)").into());
    }
    Ok(sinks)
}

#[cfg(not(all(
    feature = "zenoh",
    feature = "ros2",
    feature = "iceoryx2",
    feature = "mcap"
)))]
fn not_built(key: &str, what: &str) -> ParamError {
    ParamError::new(
        key,
        true,
        format!("false ({what} is not part of this build)"),
    )
}

struct Running {
    cancel: Arc<AtomicBool>,
}

struct Dispatcher {
    config: NodeConfig,
    sinks: Sinks,
    running: HashMap<String, Running>,
    queue: VecDeque<Job>,
    done_tx: mpsc::UnboundedSender<String>,
}

fn status(request_id: &str, state: u8, deposited: u64, total: u64, message: String) -> RunStatus {
    RunStatus {
        request_id: request_id.to_owned(),
        state,
        deposited,
        total,
        message,
    }
}

impl Dispatcher {
    /// Publish from the async dispatcher: sinks may block, so leave the worker thread first.
    fn say(&self, s: RunStatus) {
        tokio::task::block_in_place(|| self.sinks.status(&s));
    }

    fn on_inbound(&mut self, msg: Inbound) {
        tokio::task::block_in_place(|| self.sinks.observe(&msg));
        match msg.topic {
            Topic::Request => self.on_request(&msg.cdr),
            Topic::Cancel => self.on_cancel(&msg.cdr),
            other => tracing::warn!(topic = ?other, via = msg.via, "unexpected inbound topic"),
        }
    }

    fn reject(&self, request_id: &str, reason: String) {
        tracing::info!(request_id, "rejected: {reason}");
        self.say(status(request_id, RunStatus::REJECTED, 0, 0, reason));
    }

    fn on_request(&mut self, cdr: &[u8]) {
        let job = match request::parse_request(cdr, &self.config) {
            Ok(job) => job,
            Err(r) => return self.reject(&r.request_id, r.reason),
        };
        let id = job.request_id.clone();
        if self.running.contains_key(&id) || self.queue.iter().any(|j| j.request_id == id) {
            return self.reject(
                &id,
                ParamError::new(
                    "request_id",
                    format!("{id:?}"),
                    "an id not already queued or running",
                )
                .to_string(),
            );
        }
        let limits = self.config.limits;
        if self.running.len() < limits.concurrency as usize {
            self.start(job);
        } else if self.queue.len() < limits.queue as usize {
            let total = job.psd.n_particles();
            self.queue.push_back(job);
            self.say(status(
                &id,
                RunStatus::QUEUED,
                0,
                total,
                format!("position {}", self.queue.len()),
            ));
        } else {
            self.reject(
                &id,
                format!(
                    "busy: {} runs (limits.concurrency) and {} queued requests (limits.queue)",
                    self.running.len(),
                    self.queue.len()
                ),
            );
        }
    }

    fn start(&mut self, job: Job) {
        let id = job.request_id.clone();
        self.say(status(
            &id,
            RunStatus::ACCEPTED,
            0,
            job.psd.n_particles(),
            String::new(),
        ));
        let cancel = Arc::new(AtomicBool::new(false));
        self.running.insert(
            id.clone(),
            Running {
                cancel: cancel.clone(),
            },
        );
        let sinks = self.sinks.clone();
        let done = self.done_tx.clone();
        tokio::task::spawn_blocking(move || {
            let outcome = run::execute(&job, &sinks, &cancel);
            tracing::info!(request_id = %job.request_id, ?outcome, "run ended");
            // The dispatcher outlives every run (it waits for them before exiting).
            let _ = done.send(job.request_id);
        });
    }

    fn on_cancel(&mut self, cdr: &[u8]) {
        let cancel = match Cancel::decode(cdr) {
            Ok(c) => c,
            Err(e) => return tracing::warn!("undecodable cancel ({} bytes): {e}", cdr.len()),
        };
        let id = cancel.request_id;
        if let Some(r) = self.running.get(&id) {
            r.cancel.store(true, Ordering::Relaxed);
        } else if let Some(pos) = self.queue.iter().position(|j| j.request_id == id) {
            let job = self.queue.remove(pos).expect("position is in range");
            self.say(status(
                &id,
                RunStatus::CANCELLED,
                0,
                job.psd.n_particles(),
                "cancelled while queued, 0 discs".into(),
            ));
        } else {
            tracing::warn!(request_id = %id, "cancel for no queued or running request");
        }
    }

    fn on_done(&mut self, id: &str) {
        self.running.remove(id);
        while self.running.len() < self.config.limits.concurrency as usize {
            match self.queue.pop_front() {
                Some(job) => self.start(job),
                None => break,
            }
        }
    }

    /// Cancel everything, wait for the runs to end, finish every sink.
    async fn shut_down(mut self, done_rx: &mut mpsc::UnboundedReceiver<String>) {
        for job in std::mem::take(&mut self.queue) {
            self.say(status(
                &job.request_id,
                RunStatus::CANCELLED,
                0,
                job.psd.n_particles(),
                "node shutting down".into(),
            ));
        }
        for r in self.running.values() {
            r.cancel.store(true, Ordering::Relaxed);
        }
        while !self.running.is_empty() {
            match done_rx.recv().await {
                Some(id) => {
                    self.running.remove(&id);
                }
                None => break,
            }
        }
        tokio::task::block_in_place(|| self.sinks.close());
    }
}

/// Serve requests from `inbound` on `sinks` until `shutdown` completes. Needs a multi-threaded
/// tokio runtime.
pub async fn serve(
    config: NodeConfig,
    sinks: Sinks,
    mut inbound: mpsc::Receiver<Inbound>,
    shutdown: impl Future<Output = ()>,
) {
    let (done_tx, mut done_rx) = mpsc::unbounded_channel();
    let mut d = Dispatcher {
        config,
        sinks,
        running: HashMap::new(),
        queue: VecDeque::new(),
        done_tx,
    };
    let mut tick = tokio::time::interval(TICK);
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            () = &mut shutdown => break,
            Some(msg) = inbound.recv() => d.on_inbound(msg),
            Some(id) = done_rx.recv() => d.on_done(&id),
            _ = tick.tick() => {
                let sinks = d.sinks.clone();
                tokio::task::block_in_place(|| sinks.tick());
            }
        }
    }
    tracing::info!("shutting down");
    d.shut_down(&mut done_rx).await;
}

/// Open the sinks `config` enables and serve until `shutdown` completes.
pub async fn run(config: NodeConfig, shutdown: impl Future<Output = ()>) -> Result<(), NodeError> {
    let (tx, rx) = mpsc::channel(INBOUND_CAPACITY);
    let sinks = open_sinks(&config, &tx).await?;
    tracing::info!(namespace = %config.namespace, "node serving");
    serve(config, sinks, rx, shutdown).await;
    Ok(())
}
