//! Shared helpers of the node tests: free loopback ports, per-test configs, the node binary
//! copied out of the shared target directory, in-process nodes, zenoh clients.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use polypack::config::NodeConfig;
use polypack::msgs::polypack_msgs::{PackingRequest, RunStatus};
use polypack::msgs::RosMessage;
use polypack::transport::zenoh::{Role, ZenohTransport};
use polypack::transport::Topic;

/// A TCP port on 127.0.0.1 that was free a moment ago.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("bind 127.0.0.1:0")
}

/// A node config text: zenoh peer on its own port, its own namespace, recording to `bags`
/// (or off), extra TOML appended.
pub fn config_text(ns: &str, port: u16, bags: Option<&Path>, extra: &str) -> String {
    let rec = match bags {
        Some(dir) => format!(
            "[recording]\nenabled = true\ndir = {:?}\nflush_ms = 100\n",
            dir.display().to_string()
        ),
        None => "[recording]\nenabled = false\n".to_string(),
    };
    format!("namespace = {ns:?}\n[zenoh]\nlisten = [\"tcp/127.0.0.1:{port}\"]\n{rec}{extra}")
}

/// The polypack binary copied into `dir` (the shared target directory may be rebuilt by
/// other worktrees while a test runs).
pub fn binary(dir: &Path) -> PathBuf {
    let to = dir.join("polypack");
    std::fs::copy(env!("CARGO_BIN_EXE_polypack"), &to).expect("copy the binary");
    to
}

/// A multi-threaded runtime for zenoh.
pub fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime")
}

/// A node served in this process until the sender is dropped or fires.
pub fn spawn_node(
    rt: &tokio::runtime::Runtime,
    config: NodeConfig,
) -> (
    tokio::sync::oneshot::Sender<()>,
    tokio::task::JoinHandle<()>,
) {
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let handle = rt.spawn(async move {
        polypack::node::run(config, async {
            let _ = rx.await;
        })
        .await
        .expect("node runs");
    });
    (tx, handle)
}

/// A client session reaching the node of `config`, subscribed to all its topics, once the
/// node's request subscriber is visible.
pub async fn client(
    config: &NodeConfig,
) -> (
    ZenohTransport,
    zenoh::pubsub::Subscriber<()>,
    tokio::sync::mpsc::UnboundedReceiver<(String, Vec<u8>)>,
) {
    let z = ZenohTransport::open(&config.zenoh, Role::Tool, &config.namespace, None)
        .await
        .expect("client session");
    let (sub, rx) = z
        .subscribe(&polypack::transport::ros_name(&config.namespace, "*")[1..])
        .await
        .expect("subscribe");
    assert!(
        z.wait_for_subscriber(
            &Topic::Request.key(&config.namespace),
            Duration::from_secs(20)
        )
        .await
        .expect("matching"),
        "node not reachable"
    );
    (z, sub, rx)
}

/// Put raw bytes on a topic of the node, from a blocking context.
pub fn put(z: &ZenohTransport, ns: &str, topic: Topic, bytes: &[u8]) {
    tokio::task::block_in_place(|| z.put(&topic.key(ns), bytes)).expect("put");
}

/// A small valid request (a few hundred discs, box 10 d_max).
pub fn small_request(id: &str, n_min: u64) -> PackingRequest {
    PackingRequest {
        request_id: id.into(),
        protocol: "potential".into(),
        span: 0.5,
        a: 1.0,
        b: 1.0,
        classes: 5,
        spacing: "linear".into(),
        per_class_min: 1,
        n_min,
        n_max: 100_000,
        width: 10.0,
        seed: 7,
        batch_size: 50,
        batch_period_ms: 0,
    }
}

/// The statuses a client received, kept per request so that waiting for one request does
/// not lose the others'.
pub struct Inbox {
    rx: tokio::sync::mpsc::UnboundedReceiver<(String, Vec<u8>)>,
    ns: String,
    seen: Vec<RunStatus>,
}

impl Inbox {
    /// Statuses on namespace `ns` from `rx`.
    pub fn new(rx: tokio::sync::mpsc::UnboundedReceiver<(String, Vec<u8>)>, ns: &str) -> Self {
        Self {
            rx,
            ns: ns.to_string(),
            seen: Vec::new(),
        }
    }

    /// Every status of `id` received so far, up to the first that satisfies `end`; waits
    /// for it up to `timeout`.
    pub async fn until(
        &mut self,
        id: &str,
        end: impl Fn(&RunStatus) -> bool,
        timeout: Duration,
    ) -> Vec<RunStatus> {
        match self.try_until(id, end, timeout).await {
            Ok(mine) => mine,
            Err(mine) => panic!("no final status for {id:?} within {timeout:?}; got {mine:?}"),
        }
    }

    /// [`Inbox::until`], or after `timeout` the statuses of `id` received by then.
    pub async fn try_until(
        &mut self,
        id: &str,
        end: impl Fn(&RunStatus) -> bool,
        timeout: Duration,
    ) -> Result<Vec<RunStatus>, Vec<RunStatus>> {
        let start = Instant::now();
        loop {
            let mine: Vec<RunStatus> = self
                .seen
                .iter()
                .filter(|s| s.request_id == id)
                .cloned()
                .collect();
            if let Some(k) = mine.iter().position(&end) {
                return Ok(mine[..=k].to_vec());
            }
            if start.elapsed() >= timeout {
                return Err(mine);
            }
            if let Ok(Some((key, cdr))) =
                tokio::time::timeout(Duration::from_millis(200), self.rx.recv()).await
            {
                if Topic::from_name(&self.ns, &key) == Some(Topic::Status) {
                    self.seen
                        .push(RunStatus::decode(&cdr).expect("status decodes"));
                }
            }
        }
    }
}

/// Put a probe request the node rejects (span NaN, id "probe") until its rejection comes
/// back, for up to `timeout`: requests then reach the node and its statuses this client, so a
/// status published at once (a request rejected as soon as it comes) is not lost to a route
/// still being set up.
pub async fn round_trip(z: &ZenohTransport, inbox: &mut Inbox, timeout: Duration) {
    let mut probe = small_request("probe", 300);
    probe.span = f64::NAN;
    let start = Instant::now();
    loop {
        put(z, &inbox.ns, Topic::Request, &probe.encode());
        let back = inbox
            .try_until("probe", is_final, Duration::from_millis(500))
            .await;
        if back.is_ok() {
            return;
        }
        assert!(
            start.elapsed() < timeout,
            "no status back from the node within {timeout:?}"
        );
    }
}

/// True for a status that ends a request.
pub fn is_final(s: &RunStatus) -> bool {
    matches!(
        s.state,
        RunStatus::DONE | RunStatus::CANCELLED | RunStatus::FAILED | RunStatus::REJECTED
    )
}
