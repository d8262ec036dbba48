//! What the zenoh tools (`request`, `echo`, `replay`) share: the `--config` flag, a
//! multi-threaded runtime, and a session that reaches the node that file configures.

use std::path::PathBuf;

use anyhow::Context;

use crate::config::NodeConfig;
use crate::transport::zenoh::{Role, ZenohTransport};

/// The launch configuration the tool reads to find the node.
#[derive(Debug, Clone, clap::Args)]
pub struct ConfigArg {
    /// The node's launch configuration (namespace and zenoh endpoints); default: the built-in
    /// one (peer on tcp/127.0.0.1:7447, empty namespace).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

impl ConfigArg {
    /// The configuration, checked.
    pub fn load(&self) -> anyhow::Result<NodeConfig> {
        match &self.config {
            Some(p) => Ok(NodeConfig::load(p)?),
            None => Ok(NodeConfig::default()),
        }
    }
}

/// A multi-threaded tokio runtime (zenoh refuses the current-thread flavour).
pub fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the async runtime")
}

/// A zenoh session reaching the node `config` describes.
pub async fn session(config: &NodeConfig) -> anyhow::Result<ZenohTransport> {
    Ok(ZenohTransport::open(&config.zenoh, Role::Tool, &config.namespace, None).await?)
}
