//! ROS 2 transport through `ros2-client` (RustDDS): one DDS participant and one node
//! `/NS/polypack` per process, the topics `/NS/polypack/request` and `/NS/polypack/cancel`
//! subscribed and `/NS/polypack/particles`, `…/status`, `…/descriptors` published (names from
//! [`Topic::ros_name`]); all reliable, volatile, keep-all.
//!
//! Payloads are the CDR bytes of [`crate::msgs`] unchanged: [`RawCdr`] carries them through
//! RustDDS' serde-based CDR adapter byte for byte, and the DDS type names are the ROS 2 ones
//! (`polypack_msgs::msg::dds_::ParticleBatch_`, …), so ROS 2 tools see ordinary topics.
//!
//! Flow control: RustDDS admits a sample into a reliable writer only while the number of
//! samples not yet acknowledged by every matched reliable reader is below the writer's
//! resource limit. The particle writer's limit is `ros2.max_in_flight` batches, so
//! a burst of batches is paced by the acknowledgements of the slowest subscriber instead of
//! flooding the socket buffers (bursts beyond them were seen to lose their tail); a write
//! that finds no room within `ros2.write_timeout_ms` fails with
//! [`Ros2Error::Timeout`].

use std::io;
use std::marker::PhantomData;
use std::net::{IpAddr, Ipv4Addr};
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

use super::{deliver, Body, Inbound, InboundTx, Outbound, Sink, Topic, TransportError};
use crate::config::Ros2Config;
use crate::msgs::cdr::ENCAPSULATION_CDR_LE;
use crate::msgs::polypack_msgs::{Cancel, Descriptors, PackingRequest, ParticleBatch, RunStatus};
use crate::msgs::RosMessage;

/// The node's base name.
pub const NODE_NAME: &str = "polypack";

const NAME: &str = "ros2";

/// What went wrong in the ROS 2 transport.
#[derive(Debug, thiserror::Error)]
pub enum Ros2Error {
    /// The participant, node, topic or an endpoint could not be created.
    #[error("ROS 2 setup failed: {0}")]
    Setup(String),
    /// A publish found no room in the reliable window within the write timeout.
    #[error(
        "ROS 2 publish on {topic:?} timed out: the slowest subscriber acknowledges too slowly"
    )]
    Timeout {
        /// The topic written.
        topic: Topic,
    },
    /// A publish or take failed in RustDDS.
    #[error("ROS 2 {op} on {topic:?} failed: {reason}")]
    Io {
        /// `publish` or `take`.
        op: &'static str,
        /// The topic.
        topic: Topic,
        /// RustDDS' description.
        reason: String,
    },
    /// A received payload is not a valid message of the topic's type.
    #[error("undecodable message on {topic:?}: {source}")]
    Decode {
        /// The topic.
        topic: Topic,
        /// Why it could not be decoded.
        source: crate::msgs::CdrError,
    },
}

fn setup(what: impl std::fmt::Debug, e: impl std::fmt::Debug) -> Ros2Error {
    Ros2Error::Setup(format!("{what:?}: {e:?}"))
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

/// A participant and the node `/NS/polypack` on it.
pub struct Ros2Peer {
    node: Node,
    context: Context,
    namespace: String,
    write_timeout: Duration,
}

impl Ros2Peer {
    /// Joins `config.domain_id` (loopback only when `config.loopback_only`) and creates the
    /// node under `namespace` (as in the launch configuration: `""`, `lab`, `a/b`).
    pub fn new(config: &Ros2Config, namespace: &str) -> Result<Self, Ros2Error> {
        let domain = u16::try_from(config.domain_id).map_err(|e| setup("ros2.domain_id", e))?;
        let mut builder = DomainParticipantBuilder::new(domain);
        if config.loopback_only {
            builder = builder
                .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
                .same_host_loopback(true);
        }
        let participant = builder.build().map_err(|e| setup("DDS participant", e))?;
        let context =
            Context::from_domain_participant(participant).map_err(|e| setup("context", e))?;
        let name = NodeName::new(&node_namespace(namespace), NODE_NAME)
            .map_err(|e| setup("node name", e))?;
        let node = context
            .new_node(name, NodeOptions::new().enable_rosout(false))
            .map_err(|e| setup("node", e))?;
        Ok(Self {
            node,
            context,
            namespace: namespace.to_owned(),
            write_timeout: Duration::from_millis(config.write_timeout_ms),
        })
    }

    /// The node's fully qualified name, e.g. `/polypack`.
    pub fn node_name(&self) -> String {
        self.node.fully_qualified_name()
    }

    /// Creates the topic `topic` of type `M`; `limits` caps the samples a writer may have
    /// unacknowledged (and a reader's cache keeps) when given.
    fn topic<M: RosMessage>(
        &self,
        topic: Topic,
        limits: Option<i32>,
    ) -> Result<rustdds::Topic, Ros2Error> {
        // Absolute, so that the root namespace does not give `rt//polypack/…`.
        let name = Name::parse(&topic.ros_name(&self.namespace)).map_err(|e| setup(topic, e))?;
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
        topic: Topic,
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
        topic: Topic,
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
        topic: Topic,
    ) -> Result<Subscription<RawCdr>, Ros2Error> {
        let t = self.topic::<M>(topic, Some(i32::MAX))?;
        self.node
            .create_subscription(&t, None)
            .map_err(|e| setup(topic, e))
    }

    /// Subscriptions discovered on `topic` (other participants' readers).
    pub fn subscription_count(&self, topic: Topic) -> usize {
        self.node
            .subscription_count(&topic.ros_name(&self.namespace))
    }

    /// Publishers discovered on `topic`.
    pub fn publisher_count(&self, topic: Topic) -> usize {
        self.node.publisher_count(&topic.ros_name(&self.namespace))
    }
}

/// Publishes messages of type `M` as their CDR bytes.
pub struct CdrPublisher<M> {
    inner: Publisher<RawCdr>,
    topic: Topic,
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
    topic: Topic,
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

fn take_raw(sub: &Subscription<RawCdr>, topic: Topic) -> Result<Option<RawCdr>, Ros2Error> {
    sub.take()
        .map(|m| m.map(|(raw, _info)| raw))
        .map_err(|e| Ros2Error::Io {
            op: "take",
            topic,
            reason: e.to_string(),
        })
}

/// The ROS 2 node name's namespace for a launch-configuration namespace (`""` → `/`,
/// `lab/` → `/lab`).
fn node_namespace(namespace: &str) -> String {
    format!("/{}", namespace.trim_matches('/'))
}

/// The node's side of ROS 2: publishes particles, status and descriptors, and hands requests
/// and cancels to the node's inbound channel from a background thread.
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
    /// Starts the transport under `namespace`; inbound payloads go to `inbound` until the
    /// transport is dropped.
    pub fn start(
        config: &Ros2Config,
        namespace: &str,
        inbound: InboundTx,
    ) -> Result<Self, Ros2Error> {
        let mut peer = Ros2Peer::new(config, namespace)?;
        let particles = peer.publisher(Topic::Particles, config.max_in_flight)?;
        let status = peer.publisher(Topic::Status, 1024)?;
        let descriptors = peer.publisher(Topic::Descriptors, 64)?;
        let mut requests = peer.raw_subscription::<PackingRequest>(Topic::Request)?;
        let mut cancels = peer.raw_subscription::<Cancel>(Topic::Cancel)?;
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
}

impl Sink for Ros2Transport {
    fn name(&self) -> &'static str {
        NAME
    }

    /// Waits while `ros2.max_in_flight` particle batches are unacknowledged.
    fn publish(&self, msg: &Outbound<'_>) -> Result<(), TransportError> {
        let raw = RawCdr(msg.cdr().to_vec());
        match msg.body() {
            Body::Batch(_) => self.particles.publish_raw(raw),
            Body::Status(_) => self.status.publish_raw(raw),
            Body::Descriptors(_) => self.descriptors.publish_raw(raw),
        }
        .map_err(|e| TransportError::publish(NAME, msg.topic(), e))
    }
}

impl From<Ros2Error> for TransportError {
    fn from(e: Ros2Error) -> Self {
        TransportError::setup(NAME, e)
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

/// Forwards requests and cancels until woken through [`WAKE`].
fn listen(
    mut poll: mio1::Poll,
    requests: Subscription<RawCdr>,
    cancels: Subscription<RawCdr>,
    inbound: InboundTx,
) {
    let mut events = mio1::Events::with_capacity(16);
    loop {
        loop {
            let mut any = false;
            for (sub, topic) in [(&requests, Topic::Request), (&cancels, Topic::Cancel)] {
                match take_raw(sub, topic) {
                    Ok(Some(raw)) => {
                        any = true;
                        // RTPS may append up to 3 bytes of padding; decode accepts them.
                        deliver(
                            &inbound,
                            Inbound {
                                topic,
                                cdr: raw.0,
                                via: NAME,
                            },
                        );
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
