//! Recording: a node killed with SIGKILL mid-run leaves a file that `polypack bag recover`
//! makes valid; record → `polypack replay` → re-record gives the same payloads in order.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use polypack::config::NodeConfig;
use polypack::msgs::RosMessage;
use polypack::transport::zenoh::{Role, ZenohTransport};
use polypack::transport::Topic;

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").path())
        .collect();
    v.sort();
    v
}

/// (topic, payload) of every message of an MCAP file, in file order.
fn messages(path: &Path) -> Vec<(String, Vec<u8>)> {
    let bytes = std::fs::read(path).expect("read");
    mcap::MessageStream::new(&bytes)
        .expect("mcap")
        .map(|m| {
            let m = m.expect("message");
            (m.channel.topic.clone(), m.data.into_owned())
        })
        .collect()
}

/// Schema name and text of every channel of an MCAP file, by topic.
fn schemas(path: &Path) -> std::collections::HashMap<String, (String, String)> {
    let bytes = std::fs::read(path).expect("read");
    let mut out = std::collections::HashMap::new();
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        if let Some(s) = &m.channel.schema {
            out.insert(
                m.channel.topic.clone(),
                (
                    s.name.clone(),
                    String::from_utf8_lossy(&s.data).into_owned(),
                ),
            );
        }
    }
    out
}

#[test]
fn sigkill_mid_recording_leaves_a_recoverable_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bin = common::binary(dir.path());
    let bags = dir.path().join("bags");
    let port = common::free_port();
    let text = common::config_text("kill_t", port, Some(&bags), "");
    let cfg_path = dir.path().join("node.toml");
    std::fs::write(&cfg_path, &text).expect("config");
    let config = NodeConfig::parse(&text).expect("config");
    let mut node = Command::new(&bin)
        .arg("node")
        .arg(&cfg_path)
        .stdout(Stdio::null())
        .spawn()
        .expect("node");
    let rt = common::runtime();
    rt.block_on(async {
        let (z, _sub, rx) = common::client(&config).await;
        let mut inbox = common::Inbox::new(rx, &config.namespace);
        let mut long = common::small_request("long", 300_000);
        long.n_max = 1_000_000;
        long.width = 300.0;
        common::put(&z, &config.namespace, Topic::Request, &long.encode());
        inbox
            .until("long", |s| s.deposited >= 2000, Duration::from_secs(30))
            .await;
        // Past several flush intervals (100 ms) of streamed batches.
        tokio::time::sleep(Duration::from_millis(600)).await;
    });
    node.kill().expect("SIGKILL");
    node.wait().expect("reaped");
    let part = files(&bags);
    assert_eq!(part.len(), 1, "{part:?}");
    assert!(
        part[0].to_string_lossy().ends_with(".mcap.part"),
        "{part:?}"
    );
    let out = dir.path().join("recovered.mcap");
    let status = Command::new(&bin)
        .args(["bag", "recover"])
        .arg(&part[0])
        .arg(&out)
        .status()
        .expect("recover");
    assert!(status.success());
    let info = polypack::record::info(&out).expect("info");
    assert_eq!(info.damage, None, "recovered file is complete");
    let batches = info
        .topics
        .iter()
        .find(|t| t.topic == "/kill_t/polypack/particles")
        .map_or(0, |t| t.count);
    assert!(batches >= 2, "{info:?}");
    let reqs = info
        .topics
        .iter()
        .find(|t| t.topic == "/kill_t/polypack/request")
        .map_or(0, |t| t.count);
    assert_eq!(reqs, 1, "{info:?}");
    // Every recovered batch decodes and the ids run on without gaps.
    let mut next = 0u32;
    for (topic, data) in messages(&out) {
        if topic.ends_with("/particles") {
            let b = polypack::msgs::polypack_msgs::ParticleBatch::decode(&data).expect("batch");
            assert_eq!(b.first_id, next);
            next += b.particles.len() as u32;
        }
    }
    assert!(next >= 2000, "{next}");
}

#[test]
fn record_replay_rerecord_keeps_payloads_and_order() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bin = common::binary(dir.path());
    let ns = "replay_t";
    let bags = dir.path().join("bags");
    // 1. Record a session of an in-process node.
    let config = NodeConfig::parse(&common::config_text(
        ns,
        common::free_port(),
        Some(&bags),
        "",
    ))
    .expect("config");
    let rt = common::runtime();
    let (stop, node) = common::spawn_node(&rt, config.clone());
    rt.block_on(async {
        let (z, _sub, rx) = common::client(&config).await;
        let mut inbox = common::Inbox::new(rx, ns);
        common::put(
            &z,
            ns,
            Topic::Request,
            &common::small_request("rec", 2000).encode(),
        );
        let s = inbox
            .until("rec", common::is_final, Duration::from_secs(30))
            .await;
        assert_eq!(
            s.last().map(|s| s.state),
            Some(polypack::msgs::polypack_msgs::RunStatus::DONE)
        );
    });
    stop.send(()).expect("stop");
    rt.block_on(node).expect("node ends");
    let original = files(&bags);
    assert_eq!(original.len(), 1, "{original:?}");
    let recorded = messages(&original[0]);
    let schemas = schemas(&original[0]);
    assert!(recorded.len() > 10, "{}", recorded.len());

    // 2. Listen where the replay tool will connect, and re-record what arrives.
    let port = common::free_port();
    let text = common::config_text(ns, port, None, "");
    let cfg_path = dir.path().join("replay.toml");
    std::fs::write(&cfg_path, &text).expect("config");
    let listen = NodeConfig::parse(&text).expect("config");
    let received = rt.block_on(async {
        let z = ZenohTransport::open(&listen.zenoh, Role::Node, ns, None)
            .await
            .expect("listener");
        let (_sub, mut rx) = z.subscribe(&format!("{ns}/**")).await.expect("subscribe");
        let (bin, file, cfg) = (bin.clone(), original[0].clone(), cfg_path.clone());
        let replay = tokio::task::spawn_blocking(move || {
            Command::new(&bin)
                .arg("replay")
                .arg(&file)
                .args(["--rate", "0", "--wait", "10", "--config"])
                .arg(&cfg)
                .status()
        });
        let status = replay.await.expect("joined").expect("replay runs");
        assert!(status.success(), "{status:?}");
        let mut got = Vec::new();
        while got.len() < recorded.len() {
            match tokio::time::timeout(Duration::from_secs(5), rx.recv()).await {
                Ok(Some((key, data))) => got.push((format!("/{key}"), data)),
                _ => break,
            }
        }
        got
    });
    let mut rec = polypack::record::Recorder::create(polypack::record::RecorderConfig::new(
        dir.path().join("again"),
        "again",
    ))
    .expect("recorder");
    let mut ids = std::collections::HashMap::new();
    for (topic, data) in &received {
        let id = match ids.get(topic) {
            Some(&id) => id,
            None => {
                let (name, text) = &schemas[topic];
                let id = rec.add_topic(topic, name, text).expect("topic");
                ids.insert(topic.clone(), id);
                id
            }
        };
        rec.write_cdr(id, 1, 1, data).expect("write");
    }
    let again = rec.finish().expect("finish");
    let rerecorded = messages(&again[0]);
    assert_eq!(rerecorded.len(), recorded.len());
    assert!(
        rerecorded == recorded,
        "payloads or order differ after replay"
    );
}
