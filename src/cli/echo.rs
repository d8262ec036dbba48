//! `polypack echo TOPIC`: print every message published on one of the node's topics, decoded,
//! one JSON object per line (like `ros2 topic echo`).

use anyhow::Context;

use super::tool::ConfigArg;
use crate::msgs::polypack_msgs as m;
use crate::msgs::RosMessage;
use crate::transport::Topic;

/// Arguments of `polypack echo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Topic: its ROS 2 name (`/polypack/status`), zenoh key (`polypack/status`) or last
    /// element (`status`), under the configured namespace.
    pub topic: String,
    /// Where the node is.
    #[command(flatten)]
    pub config: ConfigArg,
    /// Exit after this many messages (default: run until interrupted).
    #[arg(long)]
    pub count: Option<u64>,
}

/// The message decoded as one line of JSON.
pub fn to_json(topic: Topic, cdr: &[u8]) -> anyhow::Result<String> {
    fn j<M: RosMessage + serde::Serialize>(cdr: &[u8]) -> anyhow::Result<String> {
        let msg = M::decode(cdr).with_context(|| format!("undecodable {}", M::ROS_TYPE_NAME))?;
        Ok(serde_json::to_string(&msg)?)
    }
    match topic {
        Topic::Request => j::<m::PackingRequest>(cdr),
        Topic::Cancel => j::<m::Cancel>(cdr),
        Topic::Particles => j::<m::ParticleBatch>(cdr),
        Topic::Status => j::<m::RunStatus>(cdr),
        Topic::Descriptors => j::<m::Descriptors>(cdr),
    }
}

/// Subscribe and print until interrupted (or `--count` messages).
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = args.config.load()?;
    let ns = &config.namespace;
    let topic = Topic::from_name(ns, &args.topic)
        .or_else(|| Topic::from_leaf(&args.topic))
        .ok_or_else(|| {
            crate::validate::ParamError::new(
                "TOPIC",
                &args.topic,
                format!("one of {}", Topic::ALL.map(|t| t.ros_name(ns)).join(", ")),
            )
        })?;
    let rt = super::tool::runtime()?;
    rt.block_on(async {
        let z = super::tool::session(&config).await?;
        let (_sub, mut rx) = z.subscribe(&topic.key(ns)).await?;
        let mut seen = 0u64;
        while args.count.is_none_or(|n| seen < n) {
            tokio::select! {
                got = rx.recv() => match got {
                    Some((_, cdr)) => {
                        match to_json(topic, &cdr) {
                            Ok(line) => println!("{line}"),
                            Err(e) => eprintln!("polypack: {e:#}"),
                        }
                        seen += 1;
                    }
                    None => break,
                },
                _ = tokio::signal::ctrl_c() => break,
            }
        }
        anyhow::Ok(())
    })
}
