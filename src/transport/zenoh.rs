//! zenoh adapter: key expression = ROS 2 topic name without its leading slash, payload = the
//! CDR bytes (so a zenoh-bridge-ros2dds deployment sees ROS 2 topics). Multicast scouting is
//! always off, so a session only meets the endpoints its configuration lists. Publishers use
//! the reliable channel (zenoh's default) and `CongestionControl::Block`, so a slow subscriber
//! slows the node down instead of losing particles.
//!
//! The blocking methods ([`Sink::publish`], [`ZenohTransport::put`]) must run on a thread of a
//! multi-threaded tokio runtime's blocking pool or outside any runtime (zenoh refuses the
//! current-thread flavour).

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use zenoh::qos::CongestionControl;
use zenoh::Wait;

use super::{deliver, Inbound, InboundTx, Outbound, Sink, Topic, TransportError};
use crate::config::{ZenohConfig, ZenohMode};

const NAME: &str = "zenoh";

/// How long a tool's session tries to reach the node's endpoints before giving up, ms.
pub const TOOL_CONNECT_TIMEOUT_MS: i64 = 10_000;

fn setup(e: impl std::fmt::Display) -> TransportError {
    TransportError::setup(NAME, e)
}

/// Which side of the node a session is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The node: listens and connects exactly as configured.
    Node,
    /// A tool (`request`, `echo`, `replay`) reaching the node configured in the same file: in
    /// peer or router mode it listens nowhere and connects to the node's `listen` and
    /// `connect` endpoints; in client mode it connects to the router like the node does.
    Tool,
}

/// The zenoh session configuration for `role` under `config`.
fn session_config(config: &ZenohConfig, role: Role) -> Result<zenoh::Config, TransportError> {
    let (mode, listen, connect): (&str, Vec<String>, Vec<String>) = match (role, config.mode) {
        (_, ZenohMode::Client) => ("client", Vec::new(), config.connect.clone()),
        (Role::Node, ZenohMode::Peer) => ("peer", config.listen.clone(), config.connect.clone()),
        (Role::Node, ZenohMode::Router) => {
            ("router", config.listen.clone(), config.connect.clone())
        }
        (Role::Tool, _) => (
            "peer",
            Vec::new(),
            config
                .listen
                .iter()
                .chain(&config.connect)
                .cloned()
                .collect(),
        ),
    };
    // A tool fails after 10 s when the node is unreachable; a node never waits for peers
    // (it keeps retrying them in the background) but fails at once without its router.
    let (timeout_ms, exit_on_failure) = match (role, config.mode) {
        (Role::Tool, _) => (TOOL_CONNECT_TIMEOUT_MS, true),
        (Role::Node, ZenohMode::Client) => (0, true),
        (Role::Node, _) => (0, false),
    };
    let json = |v: &[String]| serde_json::to_string(v).map_err(setup);
    let mut zc = zenoh::Config::default();
    for (key, value) in [
        ("mode", format!("\"{mode}\"")),
        ("scouting/multicast/enabled", "false".to_owned()),
        ("listen/endpoints", json(&listen)?),
        ("connect/endpoints", json(&connect)?),
        ("connect/timeout_ms", timeout_ms.to_string()),
        ("connect/exit_on_failure", exit_on_failure.to_string()),
    ] {
        zc.insert_json5(key, &value).map_err(setup)?;
    }
    Ok(zc)
}

/// A zenoh session carrying the topics of one namespace.
pub struct ZenohTransport {
    session: zenoh::Session,
    namespace: String,
    publishers: Mutex<HashMap<String, zenoh::pubsub::Publisher<'static>>>,
    _inbound: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl ZenohTransport {
    /// Open a session as `config` says for `role`, for topics under `namespace`. With
    /// `inbound`, every request and cancel received is handed to it (the node's side).
    pub async fn open(
        config: &ZenohConfig,
        role: Role,
        namespace: &str,
        inbound: Option<InboundTx>,
    ) -> Result<Self, TransportError> {
        let session = zenoh::open(session_config(config, role)?)
            .await
            .map_err(setup)?;
        let mut subscribers = Vec::new();
        if let Some(tx) = inbound {
            for topic in [Topic::Request, Topic::Cancel] {
                let tx = tx.clone();
                let sub = session
                    .declare_subscriber(topic.key(namespace))
                    .callback(move |sample| {
                        deliver(
                            &tx,
                            Inbound {
                                topic,
                                cdr: sample.payload().to_bytes().into_owned(),
                                via: NAME,
                            },
                        )
                    })
                    .await
                    .map_err(setup)?;
                subscribers.push(sub);
            }
        }
        Ok(Self {
            session,
            namespace: namespace.to_owned(),
            publishers: Mutex::new(HashMap::new()),
            _inbound: subscribers,
        })
    }

    /// The namespace the topics live under.
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    fn publisher<'a>(
        pubs: &'a mut HashMap<String, zenoh::pubsub::Publisher<'static>>,
        session: &zenoh::Session,
        key: &str,
    ) -> Result<&'a zenoh::pubsub::Publisher<'static>, zenoh::Error> {
        if !pubs.contains_key(key) {
            let p = session
                .declare_publisher(key.to_owned())
                .congestion_control(CongestionControl::Block)
                .wait()?;
            pubs.insert(key.to_owned(), p);
        }
        Ok(&pubs[key])
    }

    /// Send `payload` on the zenoh key `key` (blocking while the network is congested).
    pub fn put(&self, key: &str, payload: &[u8]) -> Result<(), zenoh::Error> {
        let mut pubs = self
            .publishers
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        Self::publisher(&mut pubs, &self.session, key)?
            .put(payload.to_vec())
            .wait()
    }

    /// Wait up to `timeout` until some subscriber matches `key` (so that a put is not lost
    /// because the remote side's declarations have not arrived yet); false on timeout.
    pub async fn wait_for_subscriber(
        &self,
        key: &str,
        timeout: Duration,
    ) -> Result<bool, TransportError> {
        let publisher = self
            .session
            .declare_publisher(key.to_owned())
            .await
            .map_err(setup)?;
        let start = Instant::now();
        loop {
            if publisher.matching_status().await.map_err(setup)?.matching() {
                return Ok(true);
            }
            if start.elapsed() >= timeout {
                return Ok(false);
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    /// Receive every payload published on key expression `key` from now on, with the key it
    /// came on. Nothing is dropped (the channel is unbounded); dropping the returned
    /// subscriber ends it.
    pub async fn subscribe(
        &self,
        key: &str,
    ) -> Result<
        (
            zenoh::pubsub::Subscriber<()>,
            tokio::sync::mpsc::UnboundedReceiver<(String, Vec<u8>)>,
        ),
        TransportError,
    > {
        let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
        let sub = self
            .session
            .declare_subscriber(key.to_owned())
            .callback(move |sample| {
                // A closed receiver means the caller stopped listening; nothing to do.
                let _ = tx.send((
                    sample.key_expr().as_str().to_owned(),
                    sample.payload().to_bytes().into_owned(),
                ));
            })
            .await
            .map_err(setup)?;
        Ok((sub, rx))
    }
}

impl Sink for ZenohTransport {
    fn name(&self) -> &'static str {
        NAME
    }

    fn publish(&self, msg: &Outbound<'_>) -> Result<(), TransportError> {
        let topic = msg.topic();
        self.put(&topic.key(&self.namespace), msg.cdr())
            .map_err(|e| TransportError::publish(NAME, topic, e))
    }

    fn close(&self) -> Result<(), TransportError> {
        self.session.close().wait().map_err(setup)
    }
}
