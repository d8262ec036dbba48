//! Middleware-neutral transport of the node's topics.
//!
//! The node talks to every middleware adapter (zenoh, ROS 2, iceoryx2) and to the recorder
//! through one trait, [`Sink`]: it hands each outbound message ([`Outbound`]: a batch of
//! deposited discs, a [`RunStatus`], or the final [`Descriptors`]) to every sink in turn.
//! Inbound traffic (requests and cancels, as CDR bytes) reaches the node through an
//! [`InboundTx`] channel given to each adapter when it is opened; adapters call [`deliver`]
//! from their middleware callbacks.
//!
//! Topic names follow ROS 2: `/NS/polypack/request`, `/NS/polypack/cancel`,
//! `/NS/polypack/particles`, `/NS/polypack/status`, `/NS/polypack/descriptors` (see
//! [`Topic::ros_name`]); zenoh keys are the same names without the leading slash
//! ([`Topic::key`]). Every CDR payload is the same bytes on every middleware.

#[cfg(feature = "iceoryx2")]
pub mod iceoryx2;
#[cfg(feature = "ros2")]
pub mod ros2;
#[cfg(feature = "zenoh")]
pub mod zenoh;

use std::cell::OnceCell;

use crate::geometry::Particle;
use crate::msgs::polypack_msgs::{Descriptors, ParticleBatch, RunStatus};
use crate::msgs::RosMessage;

/// Inbound messages the node's channel buffers; past it, adapters drop (and log) new ones.
pub const INBOUND_CAPACITY: usize = 1024;

/// One of the node's topics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Topic {
    /// Incoming `PackingRequest`s.
    Request,
    /// Incoming `Cancel`s.
    Cancel,
    /// Outgoing `ParticleBatch`es.
    Particles,
    /// Outgoing `RunStatus` updates.
    Status,
    /// Outgoing `Descriptors` of finished runs.
    Descriptors,
}

impl Topic {
    /// Every topic, in a fixed order.
    pub const ALL: [Topic; 5] = [
        Topic::Request,
        Topic::Cancel,
        Topic::Particles,
        Topic::Status,
        Topic::Descriptors,
    ];

    /// The last path element of the topic name (`request`, `cancel`, …).
    pub fn leaf(self) -> &'static str {
        match self {
            Topic::Request => "request",
            Topic::Cancel => "cancel",
            Topic::Particles => "particles",
            Topic::Status => "status",
            Topic::Descriptors => "descriptors",
        }
    }

    /// The topic with this leaf name, if any.
    pub fn from_leaf(leaf: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.leaf() == leaf)
    }

    /// The topic whose ROS 2 name ([`ros_name`](Self::ros_name)) or zenoh key
    /// ([`key`](Self::key)) under `namespace` is `name`, if any.
    pub fn from_name(namespace: &str, name: &str) -> Option<Topic> {
        let name = name.strip_prefix('/').unwrap_or(name);
        Topic::ALL.into_iter().find(|t| t.key(namespace) == name)
    }

    /// The ROS 2 type name of the messages on this topic (`polypack_msgs/msg/…`).
    pub fn ros_type(self) -> &'static str {
        use crate::msgs::polypack_msgs as m;
        match self {
            Topic::Request => m::PackingRequest::ROS_TYPE_NAME,
            Topic::Cancel => m::Cancel::ROS_TYPE_NAME,
            Topic::Particles => m::ParticleBatch::ROS_TYPE_NAME,
            Topic::Status => m::RunStatus::ROS_TYPE_NAME,
            Topic::Descriptors => m::Descriptors::ROS_TYPE_NAME,
        }
    }

    /// The ROS 2 topic name: `/NS/polypack/LEAF`, or `/polypack/LEAF` for an empty namespace.
    /// Leading and trailing slashes of `namespace` are ignored.
    pub fn ros_name(self, namespace: &str) -> String {
        ros_name(namespace, self.leaf())
    }

    /// The zenoh key expression: the ROS 2 name without its leading slash.
    pub fn key(self, namespace: &str) -> String {
        self.ros_name(namespace)[1..].to_owned()
    }
}

/// The ROS 2 name of the node's topic `leaf` under `namespace`: `/NS/polypack/LEAF` (also used
/// for the recorder-only `scene` channel).
pub fn ros_name(namespace: &str, leaf: &str) -> String {
    let ns = namespace.trim_matches('/');
    if ns.is_empty() {
        format!("/polypack/{leaf}")
    } else {
        format!("/{ns}/polypack/{leaf}")
    }
}

/// Why a transport operation failed.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The middleware refused to open a session or declare an entity.
    #[error("{middleware}: cannot set up: {reason}")]
    Setup {
        /// Which middleware (or `recorder`).
        middleware: &'static str,
        /// Its error message.
        reason: String,
    },
    /// The middleware failed to send (or the recorder to write) a message.
    #[error("{middleware}: cannot publish on {topic:?}: {reason}")]
    Publish {
        /// Which middleware (or `recorder`).
        middleware: &'static str,
        /// The topic.
        topic: Topic,
        /// Its error message.
        reason: String,
    },
}

impl TransportError {
    /// [`TransportError::Setup`] of `middleware` with the message of `e`.
    pub fn setup(middleware: &'static str, e: impl std::fmt::Display) -> Self {
        Self::Setup {
            middleware,
            reason: e.to_string(),
        }
    }

    /// [`TransportError::Publish`] of `middleware` on `topic` with the message of `e`.
    pub fn publish(middleware: &'static str, topic: Topic, e: impl std::fmt::Display) -> Self {
        Self::Publish {
            middleware,
            topic,
            reason: e.to_string(),
        }
    }
}

/// Consecutive deposited discs of one run, as the node streams them.
#[derive(Clone, Copy, Debug)]
pub struct Batch<'a> {
    /// The run (client-chosen `request_id`).
    pub request_id: &'a str,
    /// Batch number within the run, 0-based, without gaps.
    pub sequence: u64,
    /// Id of the first disc (ids are consecutive in deposition order).
    pub first_id: u32,
    /// The discs, in deposition order; lengths in units of d_max.
    pub particles: &'a [Particle],
}

impl Batch<'_> {
    /// The wire message of this batch.
    pub fn to_msg(&self) -> ParticleBatch {
        ParticleBatch {
            request_id: self.request_id.to_owned(),
            sequence: self.sequence,
            first_id: self.first_id,
            particles: self.particles.iter().map(Into::into).collect(),
        }
    }
}

/// What an [`Outbound`] message carries.
#[derive(Clone, Copy, Debug)]
pub enum Body<'a> {
    /// Discs on [`Topic::Particles`].
    Batch(Batch<'a>),
    /// Progress on [`Topic::Status`].
    Status(&'a RunStatus),
    /// Final measurements on [`Topic::Descriptors`].
    Descriptors(&'a Descriptors),
}

/// One message the node sends, with its CDR encoding computed at most once however many
/// sinks ask for it.
#[derive(Debug)]
pub struct Outbound<'a> {
    body: Body<'a>,
    cdr: OnceCell<Vec<u8>>,
}

impl<'a> Outbound<'a> {
    /// A message carrying `body`.
    pub fn new(body: Body<'a>) -> Self {
        Self {
            body,
            cdr: OnceCell::new(),
        }
    }

    /// What the message carries.
    pub fn body(&self) -> Body<'a> {
        self.body
    }

    /// The topic it goes out on.
    pub fn topic(&self) -> Topic {
        match self.body {
            Body::Batch(_) => Topic::Particles,
            Body::Status(_) => Topic::Status,
            Body::Descriptors(_) => Topic::Descriptors,
        }
    }

    /// The CDR payload (encapsulation header included), as every middleware carries it.
    pub fn cdr(&self) -> &[u8] {
        self.cdr.get_or_init(|| match self.body {
            Body::Batch(b) => b.to_msg().encode(),
            Body::Status(s) => s.encode(),
            Body::Descriptors(d) => d.encode(),
        })
    }
}

/// One received message for the node: a `PackingRequest` or `Cancel` as CDR bytes, still
/// undecoded (the node validates it and answers bad bytes with a rejection).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Inbound {
    /// [`Topic::Request`] or [`Topic::Cancel`].
    pub topic: Topic,
    /// The CDR payload as received.
    pub cdr: Vec<u8>,
    /// Name of the middleware it came through (for logs).
    pub via: &'static str,
}

/// The node's inbound channel, given to each adapter when it is opened.
pub type InboundTx = tokio::sync::mpsc::Sender<Inbound>;

/// Hand a received message to the node without blocking the middleware's thread (safe to call
/// from inside any async runtime). When the channel is full the message is dropped with a
/// warning; the sender sees no status for it.
pub fn deliver(tx: &InboundTx, inbound: Inbound) {
    if let Err(e) = tx.try_send(inbound) {
        let (why, m) = match e {
            tokio::sync::mpsc::error::TrySendError::Full(m) => ("inbound queue full", m),
            tokio::sync::mpsc::error::TrySendError::Closed(m) => ("node stopped", m),
        };
        tracing::warn!(via = m.via, topic = ?m.topic, bytes = m.cdr.len(), "dropped: {why}");
    }
}

/// Where the node's traffic goes: every middleware adapter and the recorder implement this.
///
/// The node calls these methods from blocking threads or inside `tokio::task::block_in_place`
/// (never straight from an async task), possibly
/// from several runs at once; a sink that needs exclusive access locks internally. A sink that
/// blocks (e.g. congestion control) slows the deposition down instead of losing messages.
pub trait Sink: Send + Sync {
    /// Short name for logs (`zenoh`, `ros2`, `iceoryx2`, `recorder`).
    fn name(&self) -> &'static str;

    /// Send one outbound message.
    fn publish(&self, msg: &Outbound<'_>) -> Result<(), TransportError>;

    /// See an inbound message the node received on any middleware (the recorder records it;
    /// transports ignore it, the default).
    fn observe(&self, _msg: &Inbound) -> Result<(), TransportError> {
        Ok(())
    }

    /// Periodic housekeeping, called at least once a second (the recorder flushes its chunk
    /// when due). Default: nothing.
    fn tick(&self) -> Result<(), TransportError> {
        Ok(())
    }

    /// Finish cleanly before the node exits (the recorder writes its summary and index).
    /// Called once; nothing is published after it. Default: nothing.
    fn close(&self) -> Result<(), TransportError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Support;

    #[test]
    fn names_follow_ros_conventions() {
        assert_eq!(Topic::Request.ros_name(""), "/polypack/request");
        assert_eq!(Topic::Status.ros_name("/lab/"), "/lab/polypack/status");
        assert_eq!(Topic::Particles.key("lab"), "lab/polypack/particles");
        assert_eq!(Topic::Descriptors.key(""), "polypack/descriptors");
        assert_eq!(ros_name("a/b", "scene"), "/a/b/polypack/scene");
        for t in Topic::ALL {
            assert_eq!(Topic::from_leaf(t.leaf()), Some(t));
            assert_eq!(Topic::from_name("x", &t.ros_name("x")), Some(t));
            assert_eq!(Topic::from_name("x", &t.key("x")), Some(t));
        }
        assert_eq!(Topic::from_leaf("nope"), None);
        assert_eq!(Topic::from_name("x", "/polypack/request"), None);
    }

    #[test]
    fn outbound_cdr_is_the_wire_message() {
        let discs = [Particle {
            id: 7,
            x: 1.5,
            y: 0.5,
            diameter: 1.0,
            supports: [Some(Support::Floor), None],
        }];
        let batch = Batch {
            request_id: "r",
            sequence: 3,
            first_id: 7,
            particles: &discs,
        };
        let out = Outbound::new(Body::Batch(batch));
        assert_eq!(out.topic(), Topic::Particles);
        let back = ParticleBatch::decode(out.cdr()).expect("decodes");
        assert_eq!(back, batch.to_msg());
        assert_eq!(back.particles[0], (&discs[0]).into());
        assert_eq!(back.first_id, 7);
        let status = RunStatus {
            request_id: "r".into(),
            state: RunStatus::DONE,
            ..Default::default()
        };
        let out = Outbound::new(Body::Status(&status));
        assert_eq!(out.topic(), Topic::Status);
        assert_eq!(RunStatus::decode(out.cdr()).expect("decodes"), status);
    }

    #[tokio::test]
    async fn deliver_drops_when_full_without_blocking() {
        let (tx, mut rx) = tokio::sync::mpsc::channel(1);
        let msg = Inbound {
            topic: Topic::Cancel,
            cdr: vec![0, 1, 0, 0],
            via: "test",
        };
        deliver(&tx, msg.clone());
        deliver(&tx, msg.clone());
        assert_eq!(rx.recv().await, Some(msg));
        assert!(rx.try_recv().is_err());
    }
}
