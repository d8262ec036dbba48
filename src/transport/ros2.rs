//! ROS 2 transport through `ros2-client` (RustDDS): one DDS participant and one node
//! `/<namespace>/polypack` per process, the topics `polypack/request` and `polypack/cancel`
//! subscribed and `polypack/particles`, `polypack/status`, `polypack/descriptors` published,
//! all relative to the node namespace (namespace `/` gives `/polypack/particles`, …).
//!
//! Payloads are the CDR bytes of [`crate::msgs`] unchanged: [`RawCdr`] carries them through
//! RustDDS' serde-based CDR adapter byte for byte, and the DDS type names are the ROS 2 ones
//! (`polypack_msgs::msg::dds_::ParticleBatch_`, …), so ROS 2 tools see ordinary topics.
//!
//! Flow control: RustDDS admits a sample into a reliable writer only while the number of
//! samples not yet acknowledged by every matched reliable reader is below the writer's
//! resource limit. The particle writer's limit is [`Ros2Config::max_in_flight`] batches, so
//! a burst of batches is paced by the acknowledgements of the slowest subscriber instead of
//! flooding the socket buffers (bursts beyond them were seen to lose their tail); a write
//! that finds no room within [`Ros2Config::write_timeout_ms`] fails with
//! [`Ros2Error::Timeout`].

use std::io;
use std::marker::PhantomData;
use std::net::{IpAddr, Ipv4Addr};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use ros2_client::dds::rustdds::{
    self, mio1, policy, DomainParticipantBuilder, QosPolicies, QosPolicyBuilder, TopicKind,
};
use ros2_client::qos::{History, Reliability, WhenFull};
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile,
    Subscription,
};
use serde::de::{SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::msgs::cdr::ENCAPSULATION_CDR_LE;
use crate::msgs::polypack_msgs::{Cancel, Descriptors, PackingRequest, ParticleBatch, RunStatus};
use crate::msgs::RosMessage;
use crate::validate::ParamError;

/// Topic of incoming packing requests (relative to the node namespace).
pub const TOPIC_REQUEST: &str = "polypack/request";
/// Topic of incoming cancels.
pub const TOPIC_CANCEL: &str = "polypack/cancel";
/// Topic of the streamed particle batches.
pub const TOPIC_PARTICLES: &str = "polypack/particles";
/// Topic of run progress.
pub const TOPIC_STATUS: &str = "polypack/status";
/// Topic of the final descriptors of a run.
pub const TOPIC_DESCRIPTORS: &str = "polypack/descriptors";
/// The node's base name.
pub const NODE_NAME: &str = "polypack";

/// Highest DDS domain id whose RTPS ports (7400 + 250·id + …) fit in 16 bits.
pub const MAX_DOMAIN_ID: u16 = 232;

/// The `[ros2]` section of a launch configuration.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ros2Config {
    /// Whether the node serves ROS 2 at all.
    pub enabled: bool,
    /// DDS domain id (ROS_DOMAIN_ID), 0..=232.
    pub domain_id: u16,
    /// Node namespace, `/` or `/a/b` (the topics live under it).
    pub namespace: String,
    /// Use only the loopback interface (127.0.0.1) for discovery and data.
    pub loopback_only: bool,
    /// Particle batches that may be unacknowledged by the slowest subscriber before a
    /// publish waits, 1..=4096.
    pub max_in_flight: u32,
    /// Longest wait of one publish for room in the reliable window, ms, 1..=600000.
    pub write_timeout_ms: u64,
}

impl Default for Ros2Config {
    fn default() -> Self {
        Self {
            enabled: false,
            domain_id: 0,
            namespace: "/".to_owned(),
            loopback_only: true,
            max_in_flight: 32,
            write_timeout_ms: 10_000,
        }
    }
}

impl Ros2Config {
    /// Checks every field; the error names it as `ros2.<field>`.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.domain_id > MAX_DOMAIN_ID {
            return Err(ParamError::new("ros2.domain_id", self.domain_id, "0..=232"));
        }
        if NodeName::new(&self.namespace, NODE_NAME).is_err() {
            return Err(ParamError::new(
                "ros2.namespace",
                &self.namespace,
                "\"/\" or /name[/name…] of letters, digits and _",
            ));
        }
        if !(1..=4096).contains(&self.max_in_flight) {
            return Err(ParamError::new(
                "ros2.max_in_flight",
                self.max_in_flight,
                "1..=4096",
            ));
        }
        if !(1..=600_000).contains(&self.write_timeout_ms) {
            return Err(ParamError::new(
                "ros2.write_timeout_ms",
                self.write_timeout_ms,
                "1..=600000",
            ));
        }
        Ok(())
    }
}

/// What went wrong in the ROS 2 transport.
#[derive(Debug, thiserror::Error)]
pub enum Ros2Error {
    /// The participant, node, topic or an endpoint could not be created.
    #[error("ROS 2 setup failed: {0}")]
    Setup(String),
    /// A publish found no room in the reliable window within the write timeout.
    #[error("ROS 2 publish on {topic} timed out: the slowest subscriber acknowledges too slowly")]
    Timeout {
        /// The topic written.
        topic: &'static str,
    },
    /// A publish or take failed in RustDDS.
    #[error("ROS 2 {op} on {topic} failed: {reason}")]
    Io {
        /// `publish` or `take`.
        op: &'static str,
        /// The topic.
        topic: &'static str,
        /// RustDDS' description.
        reason: String,
    },
    /// A received payload is not a valid message of the topic's type.
    #[error("undecodable message on {topic}: {source}")]
    Decode {
        /// The topic.
        topic: &'static str,
        /// Why it could not be decoded.
        source: crate::msgs::CdrError,
    },
}

fn setup(what: &str, e: impl std::fmt::Debug) -> Ros2Error {
    Ros2Error::Setup(format!("{what}: {e:?}"))
}

/// One message payload as it is on the wire: the 4-byte encapsulation header then the CDR
/// body. Serialised through RustDDS' CDR adapter it gives exactly these body bytes (the
/// adapter writes the header itself); deserialised it takes every byte it is given.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawCdr(pub Vec<u8>);

impl Serialize for RawCdr {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let body = self.0.get(ENCAPSULATION_CDR_LE.len()..).unwrap_or_default();
        let mut t = serializer.serialize_tuple(body.len())?;
        for b in body {
            t.serialize_element(b)?;
        }
        t.end()
    }
}

/// Collects every byte of a CDR stream (a "tuple" of unknown length ended by the input).
struct RawVisitor;

impl<'de> Visitor<'de> for RawVisitor {
    type Value = RawCdr;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("the bytes of a CDR payload")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawCdr, A::Error> {
        let mut bytes = ENCAPSULATION_CDR_LE.to_vec();
        // The CDR deserializer reports the end of its input as an error; nothing else can
        // fail when reading single bytes.
        while let Ok(Some(b)) = seq.next_element::<u8>() {
            bytes.push(b);
        }
        Ok(RawCdr(bytes))
    }
}

impl<'de> Deserialize<'de> for RawCdr {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_tuple(usize::MAX, RawVisitor)
    }
}

/// The ROS type name of `M` for `ros2-client` (its DDS spelling is `M::DDS_TYPE_NAME`).
pub fn message_type_name<M: RosMessage>() -> MessageTypeName {
    let mut parts = M::ROS_TYPE_NAME.split('/');
    let package = parts.next().unwrap_or_default();
    let name = parts.next_back().unwrap_or_default();
    MessageTypeName::new(package, name)
}

/// Reliable, volatile, keep-all: the QoS of every polypack topic.
fn reliable_qos(write_timeout: Duration) -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::Wait(write_timeout),
        })
        .history(History::KeepAll)
}

/// A participant and the node `/<namespace>/polypack` on it.
pub struct Ros2Peer {
    node: Node,
    context: Context,
    write_timeout: Duration,
}

impl Ros2Peer {
    /// Joins `config.domain_id` (loopback only when `config.loopback_only`) and creates the
    /// node. `config` must be valid ([`Ros2Config::validate`]).
    pub fn new(config: &Ros2Config) -> Result<Self, Ros2Error> {
        let mut builder = DomainParticipantBuilder::new(config.domain_id);
        if config.loopback_only {
            builder = builder
                .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
                .same_host_loopback(true);
        }
        let participant = builder.build().map_err(|e| setup("DDS participant", e))?;
        let context =
            Context::from_domain_participant(participant).map_err(|e| setup("context", e))?;
        let name =
            NodeName::new(&config.namespace, NODE_NAME).map_err(|e| setup("node name", e))?;
        let node = context
            .new_node(name, NodeOptions::new().enable_rosout(false))
            .map_err(|e| setup("node", e))?;
        Ok(Self {
            node,
            context,
            write_timeout: Duration::from_millis(config.write_timeout_ms),
        })
    }

    /// The node's fully qualified name, e.g. `/polypack`.
    pub fn node_name(&self) -> String {
        self.node.fully_qualified_name()
    }

    /// The fully qualified ROS name of `topic` (relative to the node namespace).
    pub fn topic_name(&self, topic: &str) -> String {
        match self.node.namespace() {
            "/" => format!("/{topic}"),
            ns => format!("{ns}/{topic}"),
        }
    }

    /// Creates the topic `topic` of type `M`; `limits` caps the samples a writer may have
    /// unacknowledged (and a reader's cache keeps) when given.
    fn topic<M: RosMessage>(
        &self,
        topic: &'static str,
        limits: Option<i32>,
    ) -> Result<rustdds::Topic, Ros2Error> {
        // Absolute, so that the root namespace does not give `rt//polypack/…`.
        let name = Name::parse(&self.topic_name(topic)).map_err(|e| setup(topic, e))?;
        let node = NodeName::new(self.node.namespace(), NODE_NAME).map_err(|e| setup(topic, e))?;
        let dds_name = name.to_dds_name("rt", &node, "");
        let mut qos = QosPolicies::from(&reliable_qos(self.write_timeout));
        if let Some(max_samples) = limits {
            qos = qos.modify_by(
                &QosPolicyBuilder::new()
                    .resource_limits(policy::ResourceLimits {
                        max_samples,
                        max_instances: 1,
                        max_samples_per_instance: max_samples,
                    })
                    .build(),
            );
        }
        self.context
            .domain_participant()
            .create_topic(
                dds_name,
                message_type_name::<M>().dds_msg_type(),
                &qos,
                TopicKind::NoKey,
            )
            .map_err(|e| setup(topic, e))
    }

    /// A publisher of `M` on `topic`; at most `max_in_flight` samples unacknowledged.
    pub fn publisher<M: RosMessage>(
        &mut self,
        topic: &'static str,
        max_in_flight: u32,
    ) -> Result<CdrPublisher<M>, Ros2Error> {
        let limit = i32::try_from(max_in_flight).unwrap_or(i32::MAX);
        let t = self.topic::<M>(topic, Some(limit))?;
        let inner = self
            .node
            .create_publisher(&t, None)
            .map_err(|e| setup(topic, e))?;
        Ok(CdrPublisher {
            inner,
            topic,
            _m: PhantomData,
        })
    }

    /// A subscription to `M` on `topic` (reliable, keep-all, unbounded cache).
    pub fn subscription<M: RosMessage>(
        &mut self,
        topic: &'static str,
    ) -> Result<CdrSubscription<M>, Ros2Error> {
        let mut inner = self.raw_subscription::<M>(topic)?;
        let poll = mio1::Poll::new().map_err(|e| setup("poll", e))?;
        poll.registry()
            .register(&mut inner, mio1::Token(0), mio1::Interest::READABLE)
            .map_err(|e| setup("poll registration", e))?;
        Ok(CdrSubscription {
            inner,
            topic,
            poll,
            _m: PhantomData,
        })
    }

    fn raw_subscription<M: RosMessage>(
        &mut self,
        topic: &'static str,
    ) -> Result<Subscription<RawCdr>, Ros2Error> {
        let t = self.topic::<M>(topic, Some(i32::MAX))?;
        self.node
            .create_subscription(&t, None)
            .map_err(|e| setup(topic, e))
    }

    /// Subscriptions discovered on `topic` (other participants' readers).
    pub fn subscription_count(&self, topic: &str) -> usize {
        self.node.subscription_count(&self.topic_name(topic))
    }

    /// Publishers discovered on `topic`.
    pub fn publisher_count(&self, topic: &str) -> usize {
        self.node.publisher_count(&self.topic_name(topic))
    }
}

/// Publishes messages of type `M` as their CDR bytes.
pub struct CdrPublisher<M> {
    inner: Publisher<RawCdr>,
    topic: &'static str,
    _m: PhantomData<fn(&M)>,
}

impl<M: RosMessage> CdrPublisher<M> {
    /// Publishes `msg`, waiting for room in the reliable window up to the write timeout.
    pub fn publish(&self, msg: &M) -> Result<(), Ros2Error> {
        self.publish_raw(RawCdr(msg.encode()))
    }

    /// Publishes a payload that is already CDR (header included).
    pub fn publish_raw(&self, payload: RawCdr) -> Result<(), Ros2Error> {
        match self.inner.publish(payload) {
            Ok(()) => Ok(()),
            Err(ros2_client::WriteError::WouldBlock { .. }) => {
                Err(Ros2Error::Timeout { topic: self.topic })
            }
            Err(e) => Err(Ros2Error::Io {
                op: "publish",
                topic: self.topic,
                reason: e.to_string(),
            }),
        }
    }
}

/// Receives messages of type `M` (or their raw bytes).
pub struct CdrSubscription<M> {
    inner: Subscription<RawCdr>,
    topic: &'static str,
    poll: mio1::Poll,
    _m: PhantomData<fn() -> M>,
}

impl<M: RosMessage> CdrSubscription<M> {
    /// The next payload if one has arrived, without waiting.
    pub fn try_take_raw(&self) -> Result<Option<RawCdr>, Ros2Error> {
        take_raw(&self.inner, self.topic)
    }

    /// The next payload, waiting up to `timeout`; `None` when none arrived.
    pub fn recv_raw_timeout(&mut self, timeout: Duration) -> Result<Option<RawCdr>, Ros2Error> {
        let deadline = Instant::now() + timeout;
        let mut events = mio1::Events::with_capacity(4);
        loop {
            if let Some(raw) = self.try_take_raw()? {
                return Ok(Some(raw));
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(None);
            }
            poll_interrupted_ok(self.poll.poll(&mut events, Some(left))).map_err(|e| {
                Ros2Error::Io {
                    op: "take",
                    topic: self.topic,
                    reason: e.to_string(),
                }
            })?;
        }
    }

    /// The next message, waiting up to `timeout`; `None` when none arrived.
    pub fn recv_timeout(&mut self, timeout: Duration) -> Result<Option<M>, Ros2Error> {
        match self.recv_raw_timeout(timeout)? {
            None => Ok(None),
            Some(raw) => M::decode(&raw.0)
                .map(Some)
                .map_err(|source| Ros2Error::Decode {
                    topic: self.topic,
                    source,
                }),
        }
    }
}

fn poll_interrupted_ok(r: io::Result<()>) -> io::Result<()> {
    match r {
        Err(e) if e.kind() == io::ErrorKind::Interrupted => Ok(()),
        other => other,
    }
}

fn take_raw(sub: &Subscription<RawCdr>, topic: &'static str) -> Result<Option<RawCdr>, Ros2Error> {
    sub.take()
        .map(|m| m.map(|(raw, _info)| raw))
        .map_err(|e| Ros2Error::Io {
            op: "take",
            topic,
            reason: e.to_string(),
        })
}

/// A request or cancel received by the node, as the CDR bytes that arrived.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Inbound {
    /// A payload from `polypack/request` (a `PackingRequest` if well formed; RTPS may append
    /// up to 3 bytes of padding, which [`RosMessage::decode`] accepts).
    Request(Vec<u8>),
    /// A payload from `polypack/cancel` (a `Cancel` if well formed).
    Cancel(Vec<u8>),
}

/// The node's side of ROS 2: publishes particles, status and descriptors, and forwards
/// requests and cancels to a channel from a background thread.
pub struct Ros2Transport {
    particles: CdrPublisher<ParticleBatch>,
    status: CdrPublisher<RunStatus>,
    descriptors: CdrPublisher<Descriptors>,
    waker: mio1::Waker,
    listener: Option<JoinHandle<()>>,
    peer: Ros2Peer,
}

const REQUESTS: mio1::Token = mio1::Token(0);
const CANCELS: mio1::Token = mio1::Token(1);
const WAKE: mio1::Token = mio1::Token(2);

impl Ros2Transport {
    /// Starts the transport; inbound payloads go to `inbound` until the transport is
    /// dropped or the receiver hangs up.
    pub fn start(config: &Ros2Config, inbound: mpsc::Sender<Inbound>) -> Result<Self, Ros2Error> {
        let mut peer = Ros2Peer::new(config)?;
        let particles = peer.publisher(TOPIC_PARTICLES, config.max_in_flight)?;
        let status = peer.publisher(TOPIC_STATUS, 1024)?;
        let descriptors = peer.publisher(TOPIC_DESCRIPTORS, 64)?;
        let mut requests = peer.raw_subscription::<PackingRequest>(TOPIC_REQUEST)?;
        let mut cancels = peer.raw_subscription::<Cancel>(TOPIC_CANCEL)?;
        let poll = mio1::Poll::new().map_err(|e| setup("poll", e))?;
        for (sub, token) in [(&mut requests, REQUESTS), (&mut cancels, CANCELS)] {
            poll.registry()
                .register(sub, token, mio1::Interest::READABLE)
                .map_err(|e| setup("poll registration", e))?;
        }
        let waker = mio1::Waker::new(poll.registry(), WAKE).map_err(|e| setup("waker", e))?;
        let listener = std::thread::Builder::new()
            .name("ros2-inbound".to_owned())
            .spawn(move || listen(poll, requests, cancels, inbound))
            .map_err(|e| setup("inbound thread", e))?;
        Ok(Self {
            particles,
            status,
            descriptors,
            waker,
            listener: Some(listener),
            peer,
        })
    }

    /// The participant and node this transport runs on.
    pub fn peer(&self) -> &Ros2Peer {
        &self.peer
    }

    /// Publishes one batch; waits while `max_in_flight` batches are unacknowledged.
    pub fn publish_particles(&mut self, batch: &ParticleBatch) -> Result<(), Ros2Error> {
        self.particles.publish(batch)
    }

    /// Publishes a progress report.
    pub fn publish_status(&mut self, status: &RunStatus) -> Result<(), Ros2Error> {
        self.status.publish(status)
    }

    /// Publishes the descriptors of a finished run.
    pub fn publish_descriptors(&mut self, d: &Descriptors) -> Result<(), Ros2Error> {
        self.descriptors.publish(d)
    }
}

impl Drop for Ros2Transport {
    fn drop(&mut self) {
        if self.waker.wake().is_ok() {
            if let Some(h) = self.listener.take() {
                if h.join().is_err() {
                    tracing::error!("ROS 2 inbound thread panicked");
                }
            }
        }
    }
}

/// Forwards requests and cancels until woken through [`WAKE`] or the receiver is gone.
fn listen(
    mut poll: mio1::Poll,
    requests: Subscription<RawCdr>,
    cancels: Subscription<RawCdr>,
    inbound: mpsc::Sender<Inbound>,
) {
    let mut events = mio1::Events::with_capacity(16);
    loop {
        loop {
            let got = [
                take_raw(&requests, TOPIC_REQUEST).map(|r| r.map(|r| Inbound::Request(r.0))),
                take_raw(&cancels, TOPIC_CANCEL).map(|r| r.map(|r| Inbound::Cancel(r.0))),
            ];
            let mut any = false;
            for r in got {
                match r {
                    Ok(Some(msg)) => {
                        any = true;
                        if inbound.send(msg).is_err() {
                            return;
                        }
                    }
                    Ok(None) => {}
                    Err(e) => tracing::warn!("ROS 2 inbound: {e}"),
                }
            }
            if !any {
                break;
            }
        }
        if let Err(e) = poll_interrupted_ok(poll.poll(&mut events, None)) {
            tracing::error!("ROS 2 inbound: poll failed: {e}");
            return;
        }
        if events.iter().any(|e| e.token() == WAKE) {
            return;
        }
    }
}
