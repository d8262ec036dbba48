//! ROS 2 transport on loopback: CDR bytes and type names, inbound requests, and every batch
//! of a 10^5-disc run received by a subscriber in another process.
#![cfg(feature = "ros2")]

use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use polypack::msgs::polypack_msgs::{
    Cancel, Descriptors, PackingRequest, Particle, ParticleBatch, RunStatus,
};
use polypack::msgs::RosMessage;
use polypack::transport::ros2::{
    message_type_name, Inbound, RawCdr, Ros2Config, Ros2Peer, Ros2Transport, TOPIC_CANCEL,
    TOPIC_PARTICLES, TOPIC_REQUEST, TOPIC_STATUS,
};
use ros2_client::dds::rustdds::no_key::SerializerAdapter;
use ros2_client::dds::rustdds::serialization::deserialize_from_cdr_with_rep_id;
use ros2_client::dds::rustdds::{CDRSerializerAdapter, RepresentationIdentifier};

/// Environment variable that turns [`ros2_child`] into the subscriber of
/// [`every_batch_of_a_1e5_disc_run_reaches_another_process`]: the domain id.
const CHILD_DOMAIN: &str = "POLYPACK_TEST_ROS2_CHILD_DOMAIN";
const RUN_DISCS: u32 = 100_000;
const BATCH: u32 = 1_000;

/// A domain id of this test process for test number `k` (0..2), distinct from other
/// concurrently running test processes with high probability.
fn domain(k: u16) -> u16 {
    let pid = u16::try_from(std::process::id() % 100).unwrap_or(0);
    10 + pid * 2 + k
}

fn config(domain_id: u16) -> Ros2Config {
    Ros2Config {
        enabled: true,
        domain_id,
        ..Ros2Config::default()
    }
}

/// Disc `i` of the synthetic run (every field depends on `i`).
fn disc(i: u32) -> Particle {
    let f = f64::from(i);
    Particle {
        id: i,
        x: (f * 0.618_033_988_75) % 100.0,
        y: f * 1e-3,
        diameter: 0.5 + f64::from(i % 7) * 0.07,
        support_a: i64::from(i) - 1,
        support_b: if i % 3 == 0 { -1 } else { -2 },
    }
}

fn batch(request_id: &str, sequence: u64) -> ParticleBatch {
    let first = u32::try_from(sequence).unwrap_or(u32::MAX) * BATCH;
    ParticleBatch {
        request_id: request_id.to_owned(),
        sequence,
        first_id: first,
        particles: (first..first + BATCH).map(disc).collect(),
    }
}

fn wait_until(what: &str, timeout: Duration, mut ok: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !ok() {
        assert!(t0.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn raw_cdr_serialises_to_our_bytes_and_back() {
    let msg = batch("req-7", 3);
    let ours = msg.encode();
    let dds = CDRSerializerAdapter::<RawCdr>::to_bytes(&RawCdr(ours.clone())).unwrap();
    assert_eq!(&dds[..], &ours[4..], "RustDDS body differs from our CDR");
    assert_eq!(
        CDRSerializerAdapter::<RawCdr>::output_encoding(),
        RepresentationIdentifier::CDR_LE
    );
    let (back, used) =
        deserialize_from_cdr_with_rep_id::<RawCdr>(&ours[4..], RepresentationIdentifier::CDR_LE)
            .unwrap();
    assert_eq!(back.0, ours);
    assert_eq!(used, ours.len() - 4);
    assert_eq!(ParticleBatch::decode(&back.0).unwrap(), msg);
}

#[test]
fn dds_type_names_are_the_ros2_ones() {
    fn check<M: RosMessage>() {
        assert_eq!(message_type_name::<M>().dds_msg_type(), M::DDS_TYPE_NAME);
    }
    check::<PackingRequest>();
    check::<Cancel>();
    check::<Particle>();
    check::<ParticleBatch>();
    check::<RunStatus>();
    check::<Descriptors>();
    assert_eq!(
        ParticleBatch::DDS_TYPE_NAME,
        "polypack_msgs::msg::dds_::ParticleBatch_"
    );
}

#[test]
fn bad_config_values_are_refused_with_their_key() {
    let bad = [
        Ros2Config {
            domain_id: 233,
            ..Ros2Config::default()
        },
        Ros2Config {
            namespace: "no_slash".to_owned(),
            ..Ros2Config::default()
        },
        Ros2Config {
            max_in_flight: 0,
            ..Ros2Config::default()
        },
        Ros2Config {
            write_timeout_ms: 0,
            ..Ros2Config::default()
        },
    ];
    let keys = [
        "ros2.domain_id",
        "ros2.namespace",
        "ros2.max_in_flight",
        "ros2.write_timeout_ms",
    ];
    for (c, key) in bad.iter().zip(keys) {
        let e = c.validate().unwrap_err().to_string();
        assert!(e.starts_with(&format!("invalid {key} = ")), "{e}");
    }
    Ros2Config::default().validate().unwrap();
    let unknown = toml::from_str::<Ros2Config>("domain_id = 3\nbogus = 1\n").unwrap_err();
    assert!(unknown.to_string().contains("bogus"), "{unknown}");
}

#[test]
fn requests_and_cancels_reach_the_inbound_channel_as_sent() {
    let cfg = config(domain(0));
    let (tx, rx) = mpsc::channel();
    let transport = Ros2Transport::start(&cfg, tx).unwrap();
    assert_eq!(transport.peer().node_name(), "/polypack");
    let mut client = Ros2Peer::new(&cfg).unwrap();
    let requests = client
        .publisher::<PackingRequest>(TOPIC_REQUEST, 16)
        .unwrap();
    let cancels = client.publisher::<Cancel>(TOPIC_CANCEL, 16).unwrap();
    wait_until("the node's subscriptions", Duration::from_secs(20), || {
        client.subscription_count(TOPIC_REQUEST) >= 1
            && client.subscription_count(TOPIC_CANCEL) >= 1
    });
    // Matching follows discovery closely; give the reliable endpoints a moment to pair.
    std::thread::sleep(Duration::from_millis(300));
    let req = PackingRequest {
        request_id: "r1".to_owned(),
        protocol: "potential".to_owned(),
        span: 0.5,
        a: 1.0,
        b: 1.0,
        classes: 10,
        spacing: "linear".to_owned(),
        per_class_min: 10,
        n_min: 100,
        n_max: 1000,
        width: 20.0,
        seed: 1,
        batch_size: 0,
        batch_period_ms: 0,
    };
    let cancel = Cancel {
        request_id: "r1".to_owned(),
    };
    requests.publish(&req).unwrap();
    cancels.publish(&cancel).unwrap();
    let mut got = Vec::new();
    while got.len() < 2 {
        got.push(
            rx.recv_timeout(Duration::from_secs(10))
                .expect("inbound message"),
        );
    }
    got.sort_by_key(|m| matches!(m, Inbound::Cancel(_)));
    // RTPS pads a payload to a multiple of 4 bytes; the padding arrives too.
    let (Inbound::Request(r), Inbound::Cancel(c)) = (&got[0], &got[1]) else {
        panic!("expected one request and one cancel, got {got:?}");
    };
    assert!(r.starts_with(&req.encode()) && r.len() - req.encode().len() < 4);
    assert!(c.starts_with(&cancel.encode()) && c.len() - cancel.encode().len() < 4);
    assert_eq!(PackingRequest::decode(r).unwrap(), req);
    assert_eq!(Cancel::decode(c).unwrap(), cancel);
}

#[test]
fn every_batch_of_a_1e5_disc_run_reaches_another_process() {
    // A window far below the 100 batches: the publisher must wait for acknowledgements.
    let cfg = Ros2Config {
        max_in_flight: 4,
        ..config(domain(1))
    };
    let (tx, _rx) = mpsc::channel();
    let mut transport = Ros2Transport::start(&cfg, tx).unwrap();
    let child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "ros2_child", "--nocapture", "--test-threads=1"])
        .env(CHILD_DOMAIN, cfg.domain_id.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    wait_until("the subscriber process", Duration::from_secs(30), || {
        transport.peer().subscription_count(TOPIC_PARTICLES) >= 1
            && transport.peer().subscription_count(TOPIC_STATUS) >= 1
    });
    std::thread::sleep(Duration::from_millis(300));
    let t0 = Instant::now();
    for seq in 0..u64::from(RUN_DISCS / BATCH) {
        transport.publish_particles(&batch("big", seq)).unwrap();
    }
    let publish_time = t0.elapsed();
    transport
        .publish_status(&RunStatus {
            request_id: "big".to_owned(),
            state: RunStatus::DONE,
            deposited: u64::from(RUN_DISCS),
            total: u64::from(RUN_DISCS),
            message: String::new(),
        })
        .unwrap();
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "subscriber failed:\n{stdout}");
    let line = stdout
        .lines()
        .find_map(|l| l.find("RECEIVED").map(|i| &l[i..]))
        .unwrap_or_else(|| panic!("no summary from the subscriber:\n{stdout}"));
    eprintln!("publish of {RUN_DISCS} discs took {publish_time:?}; subscriber: {line}");
    assert!(line.starts_with(&format!(
        "RECEIVED {} batches {RUN_DISCS} discs",
        RUN_DISCS / BATCH
    )));
}

/// The subscriber process of the test above; does nothing unless [`CHILD_DOMAIN`] is set.
#[test]
fn ros2_child() {
    let Ok(domain_id) = std::env::var(CHILD_DOMAIN) else {
        return;
    };
    let cfg = config(domain_id.parse().unwrap());
    let mut peer = Ros2Peer::new(&cfg).unwrap();
    let mut particles = peer.subscription::<ParticleBatch>(TOPIC_PARTICLES).unwrap();
    let mut status = peer.subscription::<RunStatus>(TOPIC_STATUS).unwrap();
    let n_batches = u64::from(RUN_DISCS / BATCH);
    let mut next = 0;
    let mut t_first = None;
    while next < n_batches {
        let b = particles
            .recv_timeout(Duration::from_secs(60))
            .unwrap()
            .unwrap_or_else(|| panic!("batch {next} never arrived"));
        t_first.get_or_insert_with(Instant::now);
        assert_eq!(b.sequence, next, "batches out of order or missing");
        assert_eq!(b, batch("big", next), "batch {next} differs");
        next += 1;
    }
    let elapsed = t_first.map(|t| t.elapsed()).unwrap_or_default();
    let done = status
        .recv_timeout(Duration::from_secs(30))
        .unwrap()
        .expect("final status");
    assert_eq!(done.state, RunStatus::DONE);
    println!(
        "RECEIVED {n_batches} batches {} discs in {elapsed:?}",
        n_batches * u64::from(BATCH)
    );
}
