//! The node's launch configuration: one TOML file (see `launch_configs/`), every key known
//! (unknown keys are refused) and every value range-checked at start-up by
//! [`NodeConfig::load`], which names the offending key (`section.key`) in a [`ParamError`].
//! Every section and key is optional; [`NodeConfig::default`] is the embedded loopback setup.

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Deserialize;

use crate::validate::ParamError;

/// Why a launch configuration cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid TOML for this schema (syntax, unknown key, wrong type).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (names the key and line).
        message: String,
    },
    /// A value is out of range.
    #[error("{path}: {source}")]
    Param {
        /// The file.
        path: PathBuf,
        /// The key, value and allowed range.
        source: ParamError,
    },
}

/// The whole launch configuration.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NodeConfig {
    /// ROS 2 namespace of the topics (`""`: `/polypack/…`; `"lab"`: `/lab/polypack/…`):
    /// segments of letters, digits and `_`, separated by `/`.
    pub namespace: String,
    /// Request admission and size limits.
    pub limits: Limits,
    /// How deposited discs are grouped into streamed batches.
    pub batching: Batching,
    /// The zenoh transport.
    pub zenoh: ZenohConfig,
    /// The ROS 2 transport (filled in by its adapter).
    pub ros2: Ros2Config,
    /// The iceoryx2 transport (filled in by its adapter).
    pub iceoryx2: Iceoryx2Config,
    /// MCAP recording of the session.
    pub recording: RecordingConfig,
}

/// Request admission and size limits.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    /// Runs depositing at the same time, in `[1, 64]`.
    pub concurrency: u32,
    /// Accepted requests waiting for a free run slot, in `[0, 4096]`; a request arriving when
    /// the queue is full is rejected with "busy".
    pub queue: u32,
    /// Ceiling on a request's `n_max` (the most discs one run may deposit), in
    /// `[1, 10^9]`.
    pub max_particles: u64,
    /// Largest request or cancel payload accepted, bytes, in `[64, 1048576]`.
    pub max_payload_bytes: u32,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            concurrency: 2,
            queue: 16,
            max_particles: 1_000_000,
            max_payload_bytes: 4096,
        }
    }
}

/// How deposited discs are grouped into batches: a batch goes out when it holds `count` discs
/// or `period_ms` has passed since the previous one, whichever comes first. A request may ask
/// for its own values (its `batch_size`, `batch_period_ms`; 0 = these).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Batching {
    /// Discs per batch, in `[1, 1000000]`.
    pub count: u32,
    /// Longest time between two batches, ms, in `[1, 60000]`.
    pub period_ms: u32,
}

impl Default for Batching {
    fn default() -> Self {
        Self {
            count: 1000,
            period_ms: 20,
        }
    }
}

/// Largest batch a request or the configuration may ask for, discs.
pub const MAX_BATCH: u32 = 1_000_000;
/// Longest batch period a request or the configuration may ask for, ms.
pub const MAX_BATCH_PERIOD_MS: u32 = 60_000;

/// Role of the zenoh session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ZenohMode {
    /// Embedded peer: talks directly to the endpoints it listens on or connects to.
    Peer,
    /// Client of a zenoh router (`connect` names the router).
    Client,
    /// The node is itself a zenoh router.
    Router,
}

/// The zenoh transport. Multicast scouting is always off: a session only meets the endpoints
/// listed here, so nodes on one machine never cross-talk by accident.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ZenohConfig {
    /// Publish and subscribe over zenoh.
    pub enabled: bool,
    /// Session role.
    pub mode: ZenohMode,
    /// Endpoints the node listens on (`tcp/HOST:PORT` or `udp/HOST:PORT`); tools
    /// (`request`, `echo`, `replay`) in peer mode connect to them.
    pub listen: Vec<String>,
    /// Endpoints to connect to (a router in client mode, other peers in peer mode).
    pub connect: Vec<String>,
}

impl Default for ZenohConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            mode: ZenohMode::Peer,
            listen: vec!["tcp/127.0.0.1:7447".to_string()],
            connect: Vec::new(),
        }
    }
}

/// The ROS 2 transport (`ros2-client`, RustDDS): node `polypack` under the node namespace.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ros2Config {
    /// Publish and subscribe over ROS 2 (DDS).
    pub enabled: bool,
    /// DDS domain id (ROS_DOMAIN_ID), in `[0, 232]`.
    pub domain_id: u32,
    /// Use only the loopback interface (127.0.0.1) for discovery and data.
    pub loopback_only: bool,
    /// Particle batches the slowest subscriber may leave unacknowledged before a publish
    /// waits, in `[1, 4096]`.
    pub max_in_flight: u32,
    /// Longest wait of one publish for room in that window, ms, in `[1, 600000]`; past it the
    /// batch is reported as not sent.
    pub write_timeout_ms: u64,
}

impl Default for Ros2Config {
    fn default() -> Self {
        Self {
            enabled: false,
            domain_id: 0,
            loopback_only: true,
            max_in_flight: 32,
            write_timeout_ms: 10_000,
        }
    }
}

/// Largest DDS domain id (RTPS port arithmetic).
pub const MAX_DOMAIN_ID: u32 = 232;

/// The iceoryx2 transport (zero-copy particle batches for local consumers).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Iceoryx2Config {
    /// Publish particle batches over iceoryx2 shared memory.
    pub enabled: bool,
    /// iceoryx2 service name of the particle batches (non-empty, at most 255 bytes).
    pub service: String,
    /// Batches a subscriber can hold unread, in `[1, 1024]`.
    pub buffer: u32,
    /// Subscribers the service admits at once, in `[1, 64]`.
    pub max_subscribers: u32,
    /// How long a publish waits for a subscriber whose buffer is full, ms, in `[0, 10000]`;
    /// then that subscriber misses the batch (counted and logged), and misses every further
    /// batch while its buffer stays full, without waiting again.
    pub slow_consumer_wait_ms: u32,
    /// Directory of iceoryx2's service and node files (absolute; `""`: iceoryx2's default
    /// `/tmp/iceoryx2/`). Node and consumers must agree on it and on `prefix`.
    pub root_dir: String,
    /// Prefix of every shared-memory object and file name (letters, digits, `_`, `-`, `.`;
    /// 1 to 32 bytes).
    pub prefix: String,
}

impl Default for Iceoryx2Config {
    fn default() -> Self {
        Self {
            enabled: false,
            service: "polypack/particles".to_string(),
            buffer: 16,
            max_subscribers: 8,
            slow_consumer_wait_ms: 100,
            root_dir: String::new(),
            prefix: "iox2_".to_string(),
        }
    }
}

/// MCAP recording of every topic of the session.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecordingConfig {
    /// Record the session.
    pub enabled: bool,
    /// Directory of the recordings (created if missing; relative to the working directory).
    pub dir: PathBuf,
    /// Start a new file past this many bytes, in `[4096, 2^50]`; 0 = no size limit.
    pub max_file_bytes: u64,
    /// Start a new file after this many seconds, in `[1, 604800]`; 0 = no time limit.
    pub max_file_seconds: u64,
    /// Longest time recorded messages stay unflushed, ms, in `[10, 1000]`: after a SIGKILL
    /// the file is readable up to the last flush.
    pub flush_ms: u32,
    /// zstd level of the chunks, in `[-10, 19]` other than 0 (negative: zstd's fast levels).
    pub zstd_level: i32,
    /// Threads compressing chunks beside the one writing the messages, in `[0, 8]`.
    pub zstd_threads: u32,
}

/// The recorder's default zstd level (see `bench-stream record` in the README).
pub const DEFAULT_ZSTD_LEVEL: i32 = -2;

/// The recorder's default number of threads compressing chunks.
pub const DEFAULT_ZSTD_THREADS: u32 = 2;

/// Require a zstd level in `[-10, 19]` other than 0 and at most 8 compression threads; `prefix`
/// goes before the setting names in the error (e.g. `recording.`).
pub fn check_zstd(prefix: &str, level: i32, threads: u32) -> Result<(), ParamError> {
    if !(-10..=19).contains(&level) || level == 0 {
        return Err(ParamError::new(
            format!("{prefix}zstd_level"),
            level,
            "an integer in [-10, 19] other than 0",
        ));
    }
    check_int(&format!("{prefix}zstd_threads"), threads.into(), 0, 8)
}

impl Default for RecordingConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            dir: PathBuf::from("bags"),
            max_file_bytes: 0,
            max_file_seconds: 0,
            flush_ms: 1000,
            zstd_level: DEFAULT_ZSTD_LEVEL,
            zstd_threads: DEFAULT_ZSTD_THREADS,
        }
    }
}

/// Require `lo ≤ value ≤ hi` for an integer setting `name`.
fn check_int(name: &str, value: u64, lo: u64, hi: u64) -> Result<(), ParamError> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ParamError::new(
            name,
            value,
            format!("an integer in [{lo}, {hi}]"),
        ))
    }
}

/// Require `value` to be 0 or in `[lo, hi]`.
fn check_zero_or(name: &str, value: u64, lo: u64, hi: u64) -> Result<(), ParamError> {
    if value == 0 || (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ParamError::new(
            name,
            value,
            format!("0 (no limit) or an integer in [{lo}, {hi}]"),
        ))
    }
}

/// Check a zenoh endpoint: `tcp/HOST:PORT` or `udp/HOST:PORT` with a numeric port.
fn check_endpoint(name: &str, e: &str) -> Result<(), ParamError> {
    let allowed = "tcp/HOST:PORT or udp/HOST:PORT (PORT in [0, 65535])";
    let ok = e
        .strip_prefix("tcp/")
        .or_else(|| e.strip_prefix("udp/"))
        .and_then(|rest| rest.rsplit_once(':'))
        .is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok());
    if ok {
        Ok(())
    } else {
        Err(ParamError::new(name, e, allowed))
    }
}

/// Check a ROS 2 namespace: empty, or segments of letters, digits and `_` (not starting with a
/// digit) separated by `/`, with optional leading and trailing `/`.
pub fn check_namespace(ns: &str) -> Result<(), ParamError> {
    let inner = ns.trim_matches('/');
    let ok = inner.is_empty()
        || inner.split('/').all(|seg| {
            seg.chars().next().is_some_and(|c| !c.is_ascii_digit())
                && seg.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        });
    if ok {
        Ok(())
    } else {
        Err(ParamError::new(
            "namespace",
            format!("{ns:?}"),
            "empty or '/'-separated segments of letters, digits and '_', not starting with a digit",
        ))
    }
}

impl NodeConfig {
    /// Read, parse and check `path`.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text).map_err(|e| match e {
            ConfigError::Parse { message, .. } => ConfigError::Parse {
                path: path.to_path_buf(),
                message,
            },
            ConfigError::Param { source, .. } => ConfigError::Param {
                path: path.to_path_buf(),
                source,
            },
            other => other,
        })
    }

    /// Parse and check a configuration text (errors carry an empty path).
    pub fn parse(text: &str) -> Result<Self, ConfigError> {
        let config: NodeConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: PathBuf::new(),
            message: e.to_string(),
        })?;
        config.validate().map_err(|source| ConfigError::Param {
            path: PathBuf::new(),
            source,
        })?;
        Ok(config)
    }

    /// Check every value; the error names the key as `section.key`.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_namespace(&self.namespace)?;
        let l = &self.limits;
        check_int("limits.concurrency", l.concurrency.into(), 1, 64)?;
        check_int("limits.queue", l.queue.into(), 0, 4096)?;
        check_int(
            "limits.max_particles",
            l.max_particles,
            1,
            crate::psd::MAX_N_MAX,
        )?;
        check_int(
            "limits.max_payload_bytes",
            l.max_payload_bytes.into(),
            64,
            1 << 20,
        )?;
        let b = &self.batching;
        check_int("batching.count", b.count.into(), 1, MAX_BATCH.into())?;
        check_int(
            "batching.period_ms",
            b.period_ms.into(),
            1,
            MAX_BATCH_PERIOD_MS.into(),
        )?;
        let z = &self.zenoh;
        for e in &z.listen {
            check_endpoint("zenoh.listen", e)?;
        }
        for e in &z.connect {
            check_endpoint("zenoh.connect", e)?;
        }
        if z.enabled && z.mode == ZenohMode::Client && z.connect.is_empty() {
            return Err(ParamError::new(
                "zenoh.connect",
                "[]",
                "at least one router endpoint in client mode",
            ));
        }
        if z.enabled && z.mode != ZenohMode::Client && z.listen.is_empty() && z.connect.is_empty() {
            return Err(ParamError::new(
                "zenoh.listen",
                "[]",
                "at least one endpoint in listen or connect in peer and router mode",
            ));
        }
        check_int(
            "ros2.domain_id",
            self.ros2.domain_id.into(),
            0,
            MAX_DOMAIN_ID.into(),
        )?;
        check_int(
            "ros2.max_in_flight",
            self.ros2.max_in_flight.into(),
            1,
            4096,
        )?;
        check_int(
            "ros2.write_timeout_ms",
            self.ros2.write_timeout_ms,
            1,
            600_000,
        )?;
        let service = &self.iceoryx2.service;
        if service.is_empty() || service.len() > 255 {
            return Err(ParamError::new(
                "iceoryx2.service",
                format!("{service:?}"),
                "a non-empty name of at most 255 bytes",
            ));
        }
        let ix = &self.iceoryx2;
        check_int("iceoryx2.buffer", ix.buffer.into(), 1, 1024)?;
        check_int("iceoryx2.max_subscribers", ix.max_subscribers.into(), 1, 64)?;
        check_int(
            "iceoryx2.slow_consumer_wait_ms",
            ix.slow_consumer_wait_ms.into(),
            0,
            10_000,
        )?;
        if !ix.root_dir.is_empty() && !ix.root_dir.starts_with('/') {
            return Err(ParamError::new(
                "iceoryx2.root_dir",
                format!("{:?}", ix.root_dir),
                "\"\" or an absolute directory path",
            ));
        }
        let prefix_ok = |c: char| c.is_ascii_alphanumeric() || "_-.".contains(c);
        if ix.prefix.is_empty() || ix.prefix.len() > 32 || !ix.prefix.chars().all(prefix_ok) {
            return Err(ParamError::new(
                "iceoryx2.prefix",
                format!("{:?}", ix.prefix),
                "1 to 32 letters, digits, _, - or .",
            ));
        }
        let r = &self.recording;
        if r.dir.as_os_str().is_empty() {
            return Err(ParamError::new(
                "recording.dir",
                "\"\"",
                "a non-empty directory path",
            ));
        }
        check_zero_or("recording.max_file_bytes", r.max_file_bytes, 4096, 1 << 50)?;
        check_zero_or("recording.max_file_seconds", r.max_file_seconds, 1, 604_800)?;
        check_int("recording.flush_ms", r.flush_ms.into(), 10, 1000)?;
        check_zstd("recording.", r.zstd_level, r.zstd_threads)?;
        Ok(())
    }
}

impl Batching {
    /// Longest time between two batches.
    pub fn period(&self) -> Duration {
        Duration::from_millis(self.period_ms.into())
    }
}

impl RecordingConfig {
    /// Longest time recorded messages stay unflushed.
    pub fn flush_interval(&self) -> Duration {
        Duration::from_millis(self.flush_ms.into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn param_err(text: &str) -> ParamError {
        match NodeConfig::parse(text) {
            Err(ConfigError::Param { source, .. }) => source,
            other => panic!("expected a range error, got {other:?}"),
        }
    }

    #[test]
    fn empty_file_is_the_default() {
        assert_eq!(NodeConfig::parse("").expect("valid"), NodeConfig::default());
        NodeConfig::default().validate().expect("default valid");
    }

    #[test]
    fn shipped_node_configs_are_valid() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs");
        for name in ["default.toml", "remote.toml", "ros2.toml"] {
            NodeConfig::load(&dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }

    #[test]
    fn unknown_keys_are_refused_with_their_name() {
        for (text, key) in [
            ("namespaec = \"x\"", "namespaec"),
            ("[limits]\nconcurency = 2", "concurency"),
            ("[zenoh]\nmodes = \"peer\"", "modes"),
            ("[recorder]\ndir = \"x\"", "recorder"),
        ] {
            match NodeConfig::parse(text) {
                Err(ConfigError::Parse { message, .. }) => {
                    assert!(message.contains(key), "{message}")
                }
                other => panic!("{text}: {other:?}"),
            }
        }
        assert!(matches!(
            NodeConfig::parse("[zenoh]\nmode = \"server\""),
            Err(ConfigError::Parse { .. })
        ));
    }

    #[test]
    fn out_of_range_values_name_the_key() {
        for (text, key) in [
            ("namespace = \"9lab\"", "namespace"),
            ("namespace = \"a b\"", "namespace"),
            ("[limits]\nconcurrency = 0", "limits.concurrency"),
            ("[limits]\nqueue = 5000", "limits.queue"),
            ("[limits]\nmax_particles = 0", "limits.max_particles"),
            (
                "[limits]\nmax_payload_bytes = 10",
                "limits.max_payload_bytes",
            ),
            ("[batching]\ncount = 0", "batching.count"),
            ("[batching]\nperiod_ms = 0", "batching.period_ms"),
            ("[zenoh]\nlisten = [\"127.0.0.1:7447\"]", "zenoh.listen"),
            ("[zenoh]\nconnect = [\"tcp/h:99999\"]", "zenoh.connect"),
            ("[zenoh]\nmode = \"client\"", "zenoh.connect"),
            ("[zenoh]\nlisten = []", "zenoh.listen"),
            ("[ros2]\ndomain_id = 233", "ros2.domain_id"),
            ("[iceoryx2]\nservice = \"\"", "iceoryx2.service"),
            ("[recording]\ndir = \"\"", "recording.dir"),
            (
                "[recording]\nmax_file_bytes = 100",
                "recording.max_file_bytes",
            ),
            (
                "[recording]\nmax_file_seconds = 1000000",
                "recording.max_file_seconds",
            ),
            ("[recording]\nflush_ms = 2000", "recording.flush_ms"),
            ("[recording]\nzstd_level = 0", "recording.zstd_level"),
            ("[recording]\nzstd_level = 20", "recording.zstd_level"),
            ("[recording]\nzstd_threads = 9", "recording.zstd_threads"),
        ] {
            assert_eq!(param_err(text).name, key, "{text}");
        }
    }

    #[test]
    fn good_values_pass() {
        let c = NodeConfig::parse(
            "namespace = \"/lab/bed_1/\"\n[zenoh]\nmode = \"client\"\nconnect = [\"tcp/10.0.0.1:7447\"]\nlisten = []\n[recording]\nmax_file_bytes = 4096\nmax_file_seconds = 1\nflush_ms = 10",
        )
        .expect("valid");
        assert_eq!(c.zenoh.mode, ZenohMode::Client);
        assert_eq!(c.recording.flush_interval(), Duration::from_millis(10));
        assert_eq!(c.batching.period(), Duration::from_millis(20));
    }
}
