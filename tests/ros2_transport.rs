//! ROS 2 transport on loopback: CDR bytes and type names, inbound requests, and every batch
//! of a 10^5-disc run received by a subscriber in another process.
#![cfg(feature = "ros2")]

mod child;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use polypack::config::{NodeConfig, Ros2Config};
use polypack::geometry::{self, Support};
use polypack::msgs::polypack_msgs::{
    Cancel, Descriptors, PackingRequest, Particle, ParticleBatch, RunStatus,
};
use polypack::msgs::RosMessage;
use polypack::transport::ros2::{message_type_name, RawCdr, Ros2Peer, Ros2Transport};
use polypack::transport::{Batch, Body, Outbound, Sink, Topic};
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
fn domain(k: u32) -> u32 {
    10 + (std::process::id() % 100) * 2 + k
}

/// The namespace the tests run under (topics `/t/polypack/…`).
const NS: &str = "t";

fn config(domain_id: u32) -> Ros2Config {
    Ros2Config {
        enabled: true,
        domain_id,
        ..Ros2Config::default()
    }
}

/// Disc `i` of the synthetic run (every field depends on `i`).
fn geometry_disc(i: u32) -> geometry::Particle {
    let f = f64::from(i);
    geometry::Particle {
        id: i,
        x: (f * 0.618_033_988_75) % 100.0,
        y: f * 1e-3,
        diameter: 0.5 + f64::from(i % 7) * 0.07,
        supports: [
            Some(i.checked_sub(1).map_or(Support::Floor, Support::Disc)),
            i.is_multiple_of(3).then_some(Support::Floor),
        ],
    }
}

fn disc(i: u32) -> Particle {
    (&geometry_disc(i)).into()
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
fn bad_ros2_settings_are_refused_with_their_key() {
    for (text, key) in [
        ("[ros2]\ndomain_id = 233", "ros2.domain_id"),
        ("[ros2]\nmax_in_flight = 0", "ros2.max_in_flight"),
        ("[ros2]\nwrite_timeout_ms = 0", "ros2.write_timeout_ms"),
    ] {
        let c: NodeConfig = toml::from_str(text).unwrap();
        let e = c.validate().unwrap_err().to_string();
        assert!(e.starts_with(&format!("invalid {key} = ")), "{e}");
    }
    let unknown = toml::from_str::<NodeConfig>("[ros2]\nbogus = 1\n").unwrap_err();
    assert!(unknown.to_string().contains("bogus"), "{unknown}");
    let ok: NodeConfig =
        toml::from_str("[ros2]\nenabled = true\ndomain_id = 7\nloopback_only = true").unwrap();
    ok.validate().unwrap();
}

#[test]
fn requests_and_cancels_reach_the_inbound_channel_as_sent() {
    let cfg = config(domain(0));
    let (tx, mut rx) = tokio::sync::mpsc::channel(16);
    let transport = Ros2Transport::start(&cfg, NS, tx).unwrap();
    assert_eq!(transport.peer().node_name(), "/t/polypack");
    let mut client = Ros2Peer::new(&cfg, NS).unwrap();
    let requests = client
        .publisher::<PackingRequest>(Topic::Request, 16)
        .unwrap();
    let cancels = client.publisher::<Cancel>(Topic::Cancel, 16).unwrap();
    wait_until("the node's subscriptions", Duration::from_secs(20), || {
        client.subscription_count(Topic::Request) >= 1
            && client.subscription_count(Topic::Cancel) >= 1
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
    let t0 = Instant::now();
    while got.len() < 2 {
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "inbound: got only {got:?}"
        );
        match rx.try_recv() {
            Ok(m) => got.push(m),
            Err(_) => std::thread::sleep(Duration::from_millis(10)),
        }
    }
    got.sort_by_key(|m| m.topic == Topic::Cancel);
    assert_eq!(
        (got[0].topic, got[1].topic),
        (Topic::Request, Topic::Cancel)
    );
    assert!(got.iter().all(|m| m.via == "ros2"));
    // RTPS pads a payload to a multiple of 4 bytes; the padding arrives too.
    let (r, c) = (&got[0].cdr, &got[1].cdr);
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
    let (tx, _rx) = tokio::sync::mpsc::channel(16);
    let transport = Ros2Transport::start(&cfg, NS, tx).unwrap();
    let child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "ros2_child", "--nocapture", "--test-threads=1"])
        .env(CHILD_DOMAIN, cfg.domain_id.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    wait_until("the subscriber process", Duration::from_secs(30), || {
        transport.peer().subscription_count(Topic::Particles) >= 1
            && transport.peer().subscription_count(Topic::Status) >= 1
    });
    std::thread::sleep(Duration::from_millis(300));
    let t0 = Instant::now();
    for seq in 0..u64::from(RUN_DISCS / BATCH) {
        let first = u32::try_from(seq).unwrap() * BATCH;
        let discs: Vec<_> = (first..first + BATCH).map(geometry_disc).collect();
        let b = Batch {
            request_id: "big",
            sequence: seq,
            first_id: first,
            particles: &discs,
        };
        transport.publish(&Outbound::new(Body::Batch(b))).unwrap();
    }
    let publish_time = t0.elapsed();
    let done = RunStatus {
        request_id: "big".to_owned(),
        state: RunStatus::DONE,
        deposited: u64::from(RUN_DISCS),
        total: u64::from(RUN_DISCS),
        message: String::new(),
    };
    transport
        .publish(&Outbound::new(Body::Status(&done)))
        .unwrap();
    let line = child::received_summary(child);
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
    let mut peer = Ros2Peer::new(&cfg, NS).unwrap();
    let mut particles = peer
        .subscription::<ParticleBatch>(Topic::Particles)
        .unwrap();
    let mut status = peer.subscription::<RunStatus>(Topic::Status).unwrap();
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
