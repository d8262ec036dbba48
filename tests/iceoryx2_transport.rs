//! iceoryx2 transport: every batch of a 10^5-disc run received equal by a subscriber in
//! another process (with its delivery latency), the slow-consumer policy, the quantile helper.
#![cfg(feature = "iceoryx2")]

mod child;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use polypack::config::Iceoryx2Config;
use polypack::geometry::{Particle, Support};
use polypack::transport::iceoryx2::{
    latency_quantile, request_hash, IceoryxError, IceoryxSubscriber, IceoryxTransport, IoxParticle,
    REQUEST_ID_BYTES,
};

/// Set in the subscriber process of [`every_batch_reaches_another_process`]: root dir,
/// prefix and service, separated by newlines.
const CHILD: &str = "POLYPACK_TEST_IOX_CHILD";
const RUN_DISCS: u32 = 100_000;
const BATCH: u32 = 1_000;

/// A configuration of its own for test `k`: own root directory and service name. The prefix
/// is shared by the tests (iceoryx2 keeps one small management segment per prefix in
/// /dev/shm); the shared-memory objects of a service are named after the service.
fn config(root: &std::path::Path, k: u32) -> Iceoryx2Config {
    Iceoryx2Config {
        enabled: true,
        service: format!("polypack/test/{}/{k}", std::process::id()),
        root_dir: root.to_str().unwrap().to_owned(),
        prefix: "polypack_test_".to_owned(),
        ..Iceoryx2Config::default()
    }
}

fn disc(i: u32) -> Particle {
    let f = f64::from(i);
    Particle {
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

fn discs(seq: u32) -> Vec<Particle> {
    (seq * BATCH..(seq + 1) * BATCH).map(disc).collect()
}

#[test]
fn every_batch_reaches_another_process() {
    let root = tempfile::tempdir().unwrap();
    let cfg = Iceoryx2Config {
        // A subscriber that falls behind makes the publisher wait rather than miss batches.
        slow_consumer_wait_ms: 10_000,
        ..config(root.path(), 0)
    };
    let tx = IceoryxTransport::open(&cfg, BATCH as usize).unwrap();
    let child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "iceoryx2_child",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(
            CHILD,
            format!("{}\n{}\n{}", cfg.root_dir, cfg.prefix, cfg.service),
        )
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while tx.subscriber_count() == 0 {
        assert!(t0.elapsed() < Duration::from_secs(30), "no subscriber came");
        std::thread::sleep(Duration::from_millis(5));
    }
    let t0 = Instant::now();
    for seq in 0..RUN_DISCS / BATCH {
        let delivered = tx
            .publish_batch("big", u64::from(seq), seq * BATCH, &discs(seq))
            .unwrap();
        assert_eq!(delivered, 1, "batch {seq}");
        // Paced like a deposition run (~100 batches in a fraction of a second), so that the
        // latency is that of delivery, not of a backlog in the subscriber's buffer.
        std::thread::sleep(Duration::from_micros(500));
    }
    let elapsed = t0.elapsed();
    let line = child::received_summary(child);
    eprintln!("published {RUN_DISCS} discs in {elapsed:?}; subscriber: {line}");
    assert!(line.starts_with(&format!("RECEIVED {} batches", RUN_DISCS / BATCH)));
    assert_eq!(tx.missed_deliveries(), 0);
}

/// The subscriber process of the test above; does nothing unless [`CHILD`] is set.
#[test]
fn iceoryx2_child() {
    let Ok(spec) = std::env::var(CHILD) else {
        return;
    };
    let mut parts = spec.lines();
    let root = std::path::PathBuf::from(parts.next().unwrap());
    let prefix = parts.next().unwrap().to_owned();
    let service = parts.next().unwrap().to_owned();
    let cfg = Iceoryx2Config {
        service,
        prefix,
        ..config(&root, 0)
    };
    let mut rx = IceoryxSubscriber::open(&cfg).unwrap();
    let mut latencies = Vec::new();
    for seq in 0..RUN_DISCS / BATCH {
        let b = rx
            .recv_timeout(Duration::from_secs(30))
            .unwrap()
            .unwrap_or_else(|| panic!("batch {seq} never arrived"));
        assert_eq!(b.header.sequence, u64::from(seq));
        assert_eq!(b.header.first_id, seq * BATCH);
        assert_eq!(b.header.count, BATCH);
        assert_eq!(b.header.request_id(), b"big");
        assert_eq!(b.header.request_hash, request_hash("big"));
        let want: Vec<IoxParticle> = discs(seq).iter().map(IoxParticle::from).collect();
        assert_eq!(b.particles, want, "batch {seq} differs");
        latencies.push(b.latency);
    }
    let p50 = latency_quantile(&mut latencies, 0.5).unwrap();
    let p99 = latency_quantile(&mut latencies, 0.99).unwrap();
    println!(
        "RECEIVED {} batches, latency p50 {p50:?} p99 {p99:?}",
        RUN_DISCS / BATCH
    );
}

#[test]
fn a_full_subscriber_costs_one_bounded_wait_then_misses_counted_batches() {
    let root = tempfile::tempdir().unwrap();
    let cfg = Iceoryx2Config {
        buffer: 4,
        slow_consumer_wait_ms: 50,
        ..config(root.path(), 1)
    };
    let tx = IceoryxTransport::open(&cfg, 8).unwrap();
    let mut rx = IceoryxSubscriber::open(&cfg).unwrap();
    let batch: Vec<Particle> = (0..8).map(disc).collect();
    let send = |seq: u64| tx.publish_batch("slow", seq, 0, &batch).unwrap();
    for seq in 0..4 {
        assert_eq!(send(seq), 1, "batch {seq} fits in the buffer");
    }
    let t0 = Instant::now();
    assert_eq!(send(4), 0, "buffer full: batch 4 is missed after the wait");
    let waited = t0.elapsed();
    assert!(
        waited >= Duration::from_millis(50),
        "waited only {waited:?}"
    );
    let t1 = Instant::now();
    for seq in 5..10 {
        assert_eq!(send(seq), 0, "still full: batch {seq} is missed");
    }
    let again = t1.elapsed();
    assert!(again < Duration::from_millis(25), "waited again: {again:?}");
    assert_eq!(tx.missed_deliveries(), 6);
    for seq in 0..4 {
        let b = rx.try_recv().unwrap().expect("buffered batch");
        assert_eq!(b.header.sequence, seq);
    }
    assert!(rx.try_recv().unwrap().is_none());
    // Drained: the next batch is delivered, and the subscriber sees the gap.
    assert_eq!(send(10), 1);
    match rx.try_recv() {
        Err(IceoryxError::Gap { expected, got }) => assert_eq!((expected, got), (4, 10)),
        other => panic!("expected a gap, got {other:?}"),
    }
    assert_eq!(send(11), 1);
    assert_eq!(rx.try_recv().unwrap().unwrap().header.sequence, 11);
}

#[test]
fn long_request_ids_are_cut_and_told_apart_by_hash() {
    let root = tempfile::tempdir().unwrap();
    let cfg = config(root.path(), 2);
    let tx = IceoryxTransport::open(&cfg, 1).unwrap();
    let mut rx = IceoryxSubscriber::open(&cfg).unwrap();
    let long = "x".repeat(REQUEST_ID_BYTES + 10);
    tx.publish_batch(&long, 0, 5, &[disc(5)]).unwrap();
    let b = rx.try_recv().unwrap().unwrap();
    assert_eq!(b.header.request_id(), &long.as_bytes()[..REQUEST_ID_BYTES]);
    assert_eq!(b.header.request_hash, request_hash(&long));
    assert_ne!(request_hash(&long), request_hash(&long[..REQUEST_ID_BYTES]));
    assert_eq!(b.particles, vec![IoxParticle::from(&disc(5))]);
    // Wire form and shared-memory form carry the same fields.
    let wire = polypack::msgs::polypack_msgs::Particle::from(&disc(5));
    assert_eq!(
        polypack::msgs::polypack_msgs::Particle::from(&b.particles[0]),
        wire
    );
}

#[test]
fn latency_quantiles_by_nearest_rank() {
    let mut v: Vec<Duration> = (1..=100).rev().map(Duration::from_micros).collect();
    assert_eq!(
        latency_quantile(&mut v, 0.99),
        Some(Duration::from_micros(99))
    );
    assert_eq!(
        latency_quantile(&mut v, 0.5),
        Some(Duration::from_micros(50))
    );
    assert_eq!(
        latency_quantile(&mut v, 1.0),
        Some(Duration::from_micros(100))
    );
    assert_eq!(
        latency_quantile(&mut v, 0.0),
        Some(Duration::from_micros(1))
    );
    assert_eq!(latency_quantile(&mut [], 0.99), None);
    // FNV-1a 64 reference values.
    assert_eq!(request_hash(""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(request_hash("a"), 0xaf63_dc4c_8601_ec8c);
}
