//! `polypack node CONFIG`: run the streaming node until SIGINT or SIGTERM.

use std::path::PathBuf;

use crate::config::NodeConfig;

/// Arguments of `polypack node`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Launch configuration (TOML; see `launch_configs/`).
    pub config: PathBuf,
}

/// Completes on the first SIGINT or SIGTERM.
async fn signalled() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term.recv() => {}
                }
            }
            Err(e) => {
                tracing::warn!("no SIGTERM handler: {e}");
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// Load and check the configuration, then serve.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = NodeConfig::load(&args.config)?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start the async runtime: {e}"))?;
    rt.block_on(crate::node::run(config, signalled()))?;
    Ok(())
}
