//! A node in another process (the built binary) streams a full packing to this process over
//! zenoh on loopback; every particle equals a direct `Deposition` of the same spec.

mod common;

use std::process::{Command, Stdio};
use std::time::Duration;

use polypack::config::NodeConfig;
use polypack::deposit::Deposition;
use polypack::msgs::polypack_msgs::RunStatus;

#[test]
fn streamed_packing_equals_direct_deposition() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bin = common::binary(dir.path());
    let port = common::free_port();
    let text = common::config_text(
        "stream_t",
        port,
        Some(&dir.path().join("bags")),
        "[batching]\ncount = 1000\nperiod_ms = 5\n",
    );
    let cfg_path = dir.path().join("node.toml");
    std::fs::write(&cfg_path, &text).expect("write config");
    let config = NodeConfig::parse(&text).expect("config");
    let mut node = Command::new(&bin)
        .arg("node")
        .arg(&cfg_path)
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start node");

    let mut req = common::small_request("full", 3000);
    req.batch_size = 0;
    req.protocol = "random".into();
    req.width = 30.0;
    let rt = common::runtime();
    let mut states = Vec::new();
    let got = rt
        .block_on(polypack::cli::request::send(
            &config,
            &req,
            Duration::from_secs(20),
            |s| states.push(s.state),
        ))
        .expect("request completes");

    let spec = polypack::node::request::request_spec(&req).expect("spec");
    let direct: Vec<_> = Deposition::new(&spec)
        .expect("deposition")
        .collect::<Result<_, _>>()
        .expect("deposits");
    assert_eq!(got.status.state, RunStatus::DONE, "{:?}", got.status);
    assert_eq!(got.status.deposited, direct.len() as u64);
    assert_eq!(
        got.particles, direct,
        "streamed discs differ from a direct run"
    );
    assert!(got.descriptors.is_some(), "descriptors published");
    assert_eq!(states.first(), Some(&RunStatus::ACCEPTED));
    assert!(states.iter().filter(|&&s| s == RunStatus::RUNNING).count() >= 2);

    // SIGTERM finishes the recording cleanly.
    let pid = node.id().to_string();
    Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .expect("kill");
    let status = node.wait().expect("node exits");
    assert!(status.success(), "{status:?}");
    let bags: Vec<_> = std::fs::read_dir(dir.path().join("bags"))
        .expect("bags dir")
        .map(|e| e.expect("entry").path())
        .collect();
    assert_eq!(bags.len(), 1, "{bags:?}");
    assert!(bags[0].extension().is_some_and(|e| e == "mcap"), "{bags:?}");
    let info = polypack::record::info(&bags[0]).expect("info");
    assert_eq!(info.damage, None);
}
