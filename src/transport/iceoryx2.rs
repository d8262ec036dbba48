//! iceoryx2 transport for consumers on the same machine: every particle batch is one
//! shared-memory sample, a `[IoxParticle]` slice with an [`IoxBatchHeader`] user header,
//! written in place (zero copy on the receiving side). Only particles go over iceoryx2;
//! status and descriptors stay on the other transports.
//!
//! **Slow consumers.** iceoryx2's default (buffer 2, safe overflow) silently overwrites
//! unread batches. Here the service is created without overflow and with a buffer of
//! `iceoryx2.buffer` batches per subscriber; when a subscriber's buffer is full, a publish
//! waits up to `iceoryx2.slow_consumer_wait_ms` for it, then that subscriber misses the
//! batch. While its buffer stays full it misses every further batch without any waiting, so a
//! stuck consumer costs the run one wait, not one per batch. Every missed delivery is counted
//! ([`IceoryxTransport::missed_deliveries`]) and logged; the subscriber sees the gap in the
//! header's `sequence` ([`IceoryxSubscriber`] reports it as [`IceoryxError::Gap`]).
//!
//! **Waking consumers.** Beside the batches, the service name carries an iceoryx2 event
//! service: the publisher notifies it after every batch, and
//! [`IceoryxSubscriber::recv_timeout`] sleeps on it instead of polling, so a waiting consumer
//! burns no CPU and is woken by the kernel as soon as a batch is out.
//!
//! **Signals.** iceoryx2 nodes are created with `SignalHandlingMode::Disabled`: iceoryx2
//! installs no SIGINT/SIGTERM handler, the node's tokio runtime handles them and shuts the
//! transports down.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use iceoryx2::prelude::{
    ipc_threadsafe, AllocationStrategy, BackpressureStrategy, Config, FileName, Node, NodeBuilder,
    Path, PortFactory as _, SemanticString, ServiceName, SignalHandlingMode, ZeroCopySend,
};
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

use super::{Body, Outbound, Sink, TransportError};
use crate::config::Iceoryx2Config;
use crate::geometry::Particle;
use crate::msgs::polypack_msgs;

const NAME: &str = "iceoryx2";

/// Bytes of the request id kept in a header; longer ids are cut (the hash tells them apart).
pub const REQUEST_ID_BYTES: usize = 64;

/// One disc in shared memory: the fields of `polypack_msgs/Particle`, lengths in units of
/// d_max. Supports: a disc id ≥ 0, −1 (floor) or −2 (none), as on the wire.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("polypack::IoxParticle")]
pub struct IoxParticle {
    /// Centre abscissa in [0, width).
    pub x: f64,
    /// Centre height above the floor.
    pub y: f64,
    /// Diameter.
    pub diameter: f64,
    /// First support.
    pub support_a: i64,
    /// Second support.
    pub support_b: i64,
    /// Index in deposition order.
    pub id: u32,
}

impl From<&Particle> for IoxParticle {
    fn from(p: &Particle) -> Self {
        let m = polypack_msgs::Particle::from(p);
        Self {
            x: m.x,
            y: m.y,
            diameter: m.diameter,
            support_a: m.support_a,
            support_b: m.support_b,
            id: m.id,
        }
    }
}

impl From<&IoxParticle> for polypack_msgs::Particle {
    fn from(p: &IoxParticle) -> Self {
        Self {
            id: p.id,
            x: p.x,
            y: p.y,
            diameter: p.diameter,
            support_a: p.support_a,
            support_b: p.support_b,
        }
    }
}

/// The user header of one batch sample.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("polypack::IoxBatchHeader")]
pub struct IoxBatchHeader {
    /// FNV-1a 64 of the full request id ([`request_hash`]).
    pub request_hash: u64,
    /// Batch number within the run, 0-based, without gaps when nothing was missed.
    pub sequence: u64,
    /// Publication time, ns since the Unix epoch (for delivery latency on this machine).
    pub published_ns: u64,
    /// Id of the first disc of the batch (ids are consecutive).
    pub first_id: u32,
    /// Discs in the batch (the slice length).
    pub count: u32,
    /// Bytes of `request_id` in use.
    pub request_id_len: u32,
    /// The request id's first [`REQUEST_ID_BYTES`] bytes (UTF-8, zero padded).
    pub request_id: [u8; REQUEST_ID_BYTES],
}

impl Default for IoxBatchHeader {
    fn default() -> Self {
        Self {
            request_hash: 0,
            sequence: 0,
            published_ns: 0,
            first_id: 0,
            count: 0,
            request_id_len: 0,
            request_id: [0; REQUEST_ID_BYTES],
        }
    }
}

impl IoxBatchHeader {
    /// The (possibly cut) request id.
    pub fn request_id(&self) -> &[u8] {
        let n = usize::try_from(self.request_id_len)
            .unwrap_or(REQUEST_ID_BYTES)
            .min(REQUEST_ID_BYTES);
        &self.request_id[..n]
    }
}

/// FNV-1a 64-bit hash of a request id (stable across processes and builds).
pub fn request_hash(request_id: &str) -> u64 {
    request_id.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// What went wrong in the iceoryx2 transport.
#[derive(Debug, thiserror::Error)]
pub enum IceoryxError {
    /// The node, service or a port could not be created.
    #[error("iceoryx2 setup failed: {0}")]
    Setup(String),
    /// Loaning or sending a sample failed.
    #[error("iceoryx2 publish failed: {0}")]
    Publish(String),
    /// Receiving failed.
    #[error("iceoryx2 receive failed: {0}")]
    Receive(String),
    /// Batches of a run were missed: `expected` was due, `got` arrived.
    #[error("iceoryx2 batches missed: expected sequence {expected}, got {got}")]
    Gap {
        /// The sequence number due.
        expected: u64,
        /// The one that arrived.
        got: u64,
    },
}

fn setup(what: &str, e: impl std::fmt::Debug) -> IceoryxError {
    IceoryxError::Setup(format!("{what}: {e:?}"))
}

type Service = ipc_threadsafe::Service;
type Factory = PortFactory<Service, [IoxParticle], IoxBatchHeader>;
type EventFactory = iceoryx2::service::port_factory::event::PortFactory<Service>;

/// The iceoryx2 configuration of `config` (root directory and prefix).
fn iox_config(config: &Iceoryx2Config) -> Result<Config, IceoryxError> {
    let mut c = Config::default();
    if !config.root_dir.is_empty() {
        let root = Path::new(config.root_dir.as_bytes()).map_err(|e| setup("root_dir", e))?;
        c.global.set_root_path(&root);
    }
    c.global.prefix = FileName::new(config.prefix.as_bytes()).map_err(|e| setup("prefix", e))?;
    Ok(c)
}

/// A node without signal handlers, the batch service of `config` and its event service (same
/// name).
fn open_service(
    config: &Iceoryx2Config,
) -> Result<(Node<Service>, Factory, EventFactory), IceoryxError> {
    let node = NodeBuilder::new()
        .config(&iox_config(config)?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Service>()
        .map_err(|e| setup("node", e))?;
    let name = ServiceName::new(&config.service).map_err(|e| setup("service name", e))?;
    let buffer = usize::try_from(config.buffer).unwrap_or(usize::MAX);
    let subscribers = usize::try_from(config.max_subscribers).unwrap_or(usize::MAX);
    let service = node
        .service_builder(&name)
        .publish_subscribe::<[IoxParticle]>()
        .user_header::<IoxBatchHeader>()
        .enable_safe_overflow(false)
        .subscriber_max_buffer_size(buffer)
        .history_size(0)
        .max_subscribers(subscribers)
        .open_or_create()
        .map_err(|e| setup("service", e))?;
    let event = node
        .service_builder(&name)
        .event()
        .max_listeners(subscribers)
        .open_or_create()
        .map_err(|e| setup("event service", e))?;
    Ok((node, service, event))
}

/// The slow-consumer policy as a backpressure handler: wait up to `wait` for a full
/// subscriber, then skip it for this batch and every following one while it stays full.
struct SlowConsumers {
    wait: Duration,
    /// Incremented before every send.
    send: AtomicU64,
    /// Per subscriber port: the send at which it last missed a batch.
    last_miss: Mutex<HashMap<u128, u64>>,
    missed: AtomicU64,
}

impl SlowConsumers {
    fn on_full(&self, info: &BackpressureInfo) -> BackpressureAction {
        let send = self.send.load(Ordering::Acquire);
        let mut last = self
            .last_miss
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        // Still full since it missed the previous (or this) send: no new wait.
        let lagging = last
            .get(&info.receiver_port_id)
            .is_some_and(|&s| s + 1 >= send);
        if !lagging && info.elapsed_time < self.wait {
            drop(last);
            std::thread::sleep(Duration::from_micros(50));
            return BackpressureAction::Retry;
        }
        last.insert(info.receiver_port_id, send);
        let n = self.missed.fetch_add(1, Ordering::AcqRel) + 1;
        tracing::warn!(
            subscriber = info.receiver_port_id,
            missed_total = n,
            "iceoryx2: slow subscriber misses a batch (buffer full)"
        );
        BackpressureAction::DiscardData
    }
}

/// Publishes particle batches on the service `iceoryx2.service`.
pub struct IceoryxTransport {
    publisher: Mutex<iceoryx2::port::publisher::Publisher<Service, [IoxParticle], IoxBatchHeader>>,
    notifier: iceoryx2::port::notifier::Notifier<Service>,
    policy: Arc<SlowConsumers>,
    service: Factory,
    _event: EventFactory,
    _node: Node<Service>,
}

impl IceoryxTransport {
    /// Creates (or opens) the service; `batch_len` is the usual batch size (larger batches
    /// grow the shared memory when they come).
    pub fn open(config: &Iceoryx2Config, batch_len: usize) -> Result<Self, IceoryxError> {
        let (node, service, event) = open_service(config)?;
        let notifier = event
            .notifier_builder()
            .create()
            .map_err(|e| setup("notifier", e))?;
        let policy = Arc::new(SlowConsumers {
            wait: Duration::from_millis(config.slow_consumer_wait_ms.into()),
            send: AtomicU64::new(0),
            last_miss: Mutex::new(HashMap::new()),
            missed: AtomicU64::new(0),
        });
        let handler = Arc::clone(&policy);
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(batch_len.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(move |info: &BackpressureInfo| handler.on_full(info))
            .create()
            .map_err(|e| setup("publisher", e))?;
        Ok(Self {
            publisher: Mutex::new(publisher),
            notifier,
            policy,
            service,
            _event: event,
            _node: node,
        })
    }

    /// Subscribers connected to the service now.
    pub fn subscriber_count(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }

    /// Deliveries missed by slow subscribers since the transport was opened.
    pub fn missed_deliveries(&self) -> u64 {
        self.policy.missed.load(Ordering::Acquire)
    }

    /// Publishes one batch of run `request_id` and wakes the waiting subscribers; returns the
    /// subscribers that received it.
    pub fn publish_batch(
        &self,
        request_id: &str,
        sequence: u64,
        first_id: u32,
        particles: &[Particle],
    ) -> Result<usize, IceoryxError> {
        let count = u32::try_from(particles.len()).map_err(|_| {
            IceoryxError::Publish(format!("{} discs in one batch", particles.len()))
        })?;
        let publisher = self
            .publisher
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let mut sample = publisher
            .loan_slice_uninit(particles.len())
            .map_err(|e| IceoryxError::Publish(format!("loan: {e:?}")))?;
        let id = request_id.as_bytes();
        let kept = id.len().min(REQUEST_ID_BYTES);
        let mut header = IoxBatchHeader {
            request_hash: request_hash(request_id),
            sequence,
            first_id,
            count,
            request_id_len: u32::try_from(kept).unwrap_or(0),
            ..IoxBatchHeader::default()
        };
        header.request_id[..kept].copy_from_slice(&id[..kept]);
        *sample.user_header_mut() = header;
        let mut sample = sample.write_from_fn(|i| IoxParticle::from(&particles[i]));
        self.policy.send.fetch_add(1, Ordering::AcqRel);
        sample.user_header_mut().published_ns = now_ns();
        let delivered = sample
            .send()
            .map_err(|e| IceoryxError::Publish(format!("send: {e:?}")))?;
        // The batch is out either way; a consumer missing the wake-up finds it at its next
        // receive or when its wait times out.
        if let Err(e) = self.notifier.notify() {
            tracing::warn!("iceoryx2: cannot wake the subscribers: {e:?}");
        }
        Ok(delivered)
    }
}

impl Sink for IceoryxTransport {
    fn name(&self) -> &'static str {
        NAME
    }

    /// Particle batches only; status and descriptors are not carried over iceoryx2.
    fn publish(&self, msg: &Outbound<'_>) -> Result<(), TransportError> {
        let Body::Batch(b) = msg.body() else {
            return Ok(());
        };
        self.publish_batch(b.request_id, b.sequence, b.first_id, b.particles)
            .map(drop)
            .map_err(|e| TransportError::publish(NAME, msg.topic(), e))
    }
}

impl From<IceoryxError> for TransportError {
    fn from(e: IceoryxError) -> Self {
        TransportError::setup(NAME, e)
    }
}

/// One received batch, copied out of shared memory.
#[derive(Debug, Clone, PartialEq)]
pub struct ReceivedBatch {
    /// The header as published.
    pub header: IoxBatchHeader,
    /// The discs.
    pub particles: Vec<IoxParticle>,
    /// Time from publication to receipt (same machine clock).
    pub latency: Duration,
}

/// A local consumer of the batch service; checks that sequences have no gaps per run.
pub struct IceoryxSubscriber {
    subscriber: iceoryx2::port::subscriber::Subscriber<Service, [IoxParticle], IoxBatchHeader>,
    listener: iceoryx2::port::listener::Listener<Service>,
    next: HashMap<u64, u64>,
    _service: Factory,
    _event: EventFactory,
    _node: Node<Service>,
}

impl IceoryxSubscriber {
    /// Opens (or creates) the service of `config` and subscribes with a buffer of
    /// `iceoryx2.buffer` batches.
    pub fn open(config: &Iceoryx2Config) -> Result<Self, IceoryxError> {
        let (node, service, event) = open_service(config)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(usize::try_from(config.buffer).unwrap_or(usize::MAX))
            .create()
            .map_err(|e| setup("subscriber", e))?;
        let listener = event
            .listener_builder()
            .create()
            .map_err(|e| setup("listener", e))?;
        Ok(Self {
            subscriber,
            listener,
            next: HashMap::new(),
            _service: service,
            _event: event,
            _node: node,
        })
    }

    /// The next batch if one is waiting. A batch after a gap in its run's sequence gives
    /// [`IceoryxError::Gap`] (and counting continues after it).
    pub fn try_recv(&mut self) -> Result<Option<ReceivedBatch>, IceoryxError> {
        let Some(sample) = self
            .subscriber
            .receive()
            .map_err(|e| IceoryxError::Receive(format!("{e:?}")))?
        else {
            return Ok(None);
        };
        let header = *sample.user_header();
        let latency = Duration::from_nanos(now_ns().saturating_sub(header.published_ns));
        let particles = sample.payload().to_vec();
        drop(sample);
        let expected = self.next.entry(header.request_hash).or_insert(0);
        let due = *expected;
        *expected = header.sequence + 1;
        if header.sequence != due {
            return Err(IceoryxError::Gap {
                expected: due,
                got: header.sequence,
            });
        }
        Ok(Some(ReceivedBatch {
            header,
            particles,
            latency,
        }))
    }

    /// The next batch, sleeping on the service's event until one comes, for up to `timeout`;
    /// `None` when none came.
    pub fn recv_timeout(
        &mut self,
        timeout: Duration,
    ) -> Result<Option<ReceivedBatch>, IceoryxError> {
        let t0 = Instant::now();
        loop {
            if let Some(b) = self.try_recv()? {
                return Ok(Some(b));
            }
            let Some(left) = timeout.checked_sub(t0.elapsed()).filter(|d| !d.is_zero()) else {
                return Ok(None);
            };
            // A batch sent before this wait left its notification pending: no wake-up is lost.
            self.listener
                .timed_wait(drop, left)
                .map_err(|e| IceoryxError::Receive(format!("wait: {e:?}")))?;
        }
    }
}

/// The `q`-quantile (0 ≤ q ≤ 1, nearest rank) of delivery latencies; `None` when empty.
pub fn latency_quantile(latencies: &mut [Duration], q: f64) -> Option<Duration> {
    if latencies.is_empty() {
        return None;
    }
    latencies.sort_unstable();
    let last = latencies.len() - 1;
    // Nearest rank: ceil(q·n) − 1, clamped to the slice.
    let rank = (q.clamp(0.0, 1.0) * latencies.len() as f64).ceil() as usize;
    Some(latencies[rank.saturating_sub(1).min(last)])
}
