//! `polypack bag info FILE` and `polypack bag recover IN OUT`: inspect and repair recordings.

use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::msgs::polypack_msgs::PackingRequest;
use crate::msgs::RosMessage;
use crate::record;

/// Arguments of `polypack bag`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// What to do with the file.
    #[command(subcommand)]
    pub command: BagCommand,
}

/// The `bag` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum BagCommand {
    /// Topics, message counts, duration and the packing requests a recording holds.
    Info {
        /// The MCAP file (complete, or a damaged `.part`: read up to the damage).
        file: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Rewrite a damaged recording (e.g. of a killed node) into a valid MCAP file.
    Recover {
        /// The damaged file.
        input: PathBuf,
        /// The valid file to write (written to a temporary name, then renamed).
        output: PathBuf,
    },
}

/// One recorded request, as `bag info` lists it.
#[derive(Debug, serde::Serialize)]
pub struct RecordedRequest {
    /// Log time, ns since the Unix epoch.
    pub log_time_ns: u64,
    /// The decoded request, or `None` if its bytes do not decode.
    pub request: Option<PackingRequest>,
}

/// Every message on a `…/polypack/request` topic of `path`, in file order, up to any damage.
pub fn requests(path: &Path) -> anyhow::Result<Vec<RecordedRequest>> {
    let bytes = std::fs::read(path).with_context(|| path.display().to_string())?;
    let mut out = Vec::new();
    let stream = mcap::MessageStream::new(&bytes).with_context(|| path.display().to_string())?;
    for m in stream {
        let Ok(m) = m else { break };
        if m.channel.topic.ends_with("/polypack/request") {
            out.push(RecordedRequest {
                log_time_ns: m.log_time,
                request: PackingRequest::decode(&m.data).ok(),
            });
        }
    }
    Ok(out)
}

/// Run `bag info` or `bag recover`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        BagCommand::Info { file, json } => {
            let info = record::info(&file)?;
            let reqs = requests(&file).unwrap_or_default();
            if json {
                let v = serde_json::json!({ "info": info, "duration_s": info.duration().as_secs_f64(), "requests": reqs });
                println!("{}", serde_json::to_string_pretty(&v)?);
                return Ok(());
            }
            println!("file: {}", file.display());
            println!("messages: {}", info.messages);
            println!("duration: {:.3} s", info.duration().as_secs_f64());
            if let Some(d) = &info.damage {
                println!("damaged: {d}");
            }
            println!("topics:");
            for t in &info.topics {
                println!("  {} [{}] {} messages", t.topic, t.schema_name, t.count);
            }
            println!("requests: {}", reqs.len());
            for r in &reqs {
                match &r.request {
                    Some(q) => println!(
                        "  {:?}: protocol {} span {} a {} b {} classes {} spacing {} per-class-min {} n-min {} n-max {} width {} seed {}",
                        q.request_id, q.protocol, q.span, q.a, q.b, q.classes, q.spacing,
                        q.per_class_min, q.n_min, q.n_max, q.width, q.seed
                    ),
                    None => println!("  (undecodable request)"),
                }
            }
            Ok(())
        }
        BagCommand::Recover { input, output } => {
            let r = record::recover(&input, &output)?;
            println!("{}: {} messages", output.display(), r.messages);
            if let Some(d) = r.damage {
                println!("input damaged: {d}");
            }
            Ok(())
        }
    }
}
