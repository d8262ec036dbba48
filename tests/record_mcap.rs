//! Recording to real MCAP files in a temporary directory: read back, simulated kill,
//! truncation and recovery, rotation, the Foxglove scene.
#![cfg(feature = "mcap")]

use std::path::{Path, PathBuf};
use std::time::Duration;

use mcap::records::Record;
use polypack::msgs::foxglove_msgs::SceneUpdate;
use polypack::msgs::polypack_msgs::{Particle, ParticleBatch, RunStatus};
use polypack::msgs::RosMessage;
use polypack::record::scene::{batch_scene, time_from_ns, DISC_THICKNESS};
use polypack::record::{info, recover, RecordError, Recorder, RecorderConfig};

fn batch(seq: u64, n: u32) -> ParticleBatch {
    ParticleBatch {
        request_id: "req".into(),
        sequence: seq,
        first_id: seq as u32 * n,
        particles: (0..n)
            .map(|i| {
                let id = seq as u32 * n + i;
                let h = f64::from(id.wrapping_mul(2_654_435_761) % 1000) / 1000.0;
                Particle {
                    id,
                    x: 100.0 * h,
                    y: f64::from(id) * 0.01 + h,
                    diameter: 0.03 + 0.97 * h,
                    support_a: Particle::SUPPORT_FLOOR,
                    support_b: i64::from(id) - 1,
                }
            })
            .collect(),
    }
}

/// Topic and payload of every message of a complete file, in file order.
fn read_messages(path: &Path) -> Vec<(String, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            (m.channel.topic.clone(), m.data.into_owned())
        })
        .collect()
}

/// Records `n` batches on one topic, flushing every `every` batches, and returns the file and
/// the payloads.
fn record_batches(dir: &Path, n: u64, every: u64) -> (std::path::PathBuf, Vec<Vec<u8>>) {
    let mut rec = Recorder::create(RecorderConfig::new(dir, "src")).unwrap();
    let t = rec
        .add_topic_for::<ParticleBatch>("/polypack/particles")
        .unwrap();
    let mut payloads = Vec::new();
    for s in 0..n {
        let b = batch(s, 8);
        rec.write(t, 1_000 + s, &b).unwrap();
        payloads.push(b.encode());
        if (s + 1) % every == 0 {
            rec.flush().unwrap();
        }
    }
    let files = rec.finish().unwrap();
    assert_eq!(files.len(), 1);
    (files[0].clone(), payloads)
}

#[test]
fn written_messages_read_back_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let mut rec = Recorder::create(RecorderConfig::new(dir.path(), "session")).unwrap();
    let particles = rec
        .add_topic_for::<ParticleBatch>("/polypack/particles")
        .unwrap();
    let status = rec.add_topic_for::<RunStatus>("/polypack/status").unwrap();
    let scene = rec.add_topic_for::<SceneUpdate>("/polypack/scene").unwrap();
    assert_eq!(rec.current_path(), dir.path().join("session_0000.mcap"));
    assert!(dir.path().join("session_0000.mcap.part").exists());
    let mut expected = Vec::new();
    for s in 0..5u64 {
        let b = batch(s, 3);
        let st = RunStatus {
            request_id: "req".into(),
            state: RunStatus::RUNNING,
            deposited: (s + 1) * 3,
            total: 15,
            message: String::new(),
        };
        let sc = batch_scene(&b, time_from_ns(s), "polypack");
        rec.write(particles, 10 * s, &b).unwrap();
        rec.write(status, 10 * s + 1, &st).unwrap();
        rec.write(scene, 10 * s + 2, &sc).unwrap();
        expected.push(("/polypack/particles".to_string(), b.encode()));
        expected.push(("/polypack/status".to_string(), st.encode()));
        expected.push(("/polypack/scene".to_string(), sc.encode()));
    }
    let files = rec.finish().unwrap();
    assert_eq!(files, vec![dir.path().join("session_0000.mcap")]);
    assert!(!dir.path().join("session_0000.mcap.part").exists());
    assert_eq!(read_messages(&files[0]), expected);

    let bytes = std::fs::read(&files[0]).unwrap();
    let mut profile = None;
    let mut compressions = Vec::new();
    let mut schemas = Vec::new();
    for r in mcap::read::LinearReader::new(&bytes).unwrap() {
        match r.unwrap() {
            Record::Header(h) => profile = Some(h.profile),
            Record::Chunk { header, .. } => compressions.push(header.compression),
            Record::Schema { header, data } => schemas.push((header.name, header.encoding, data)),
            _ => {}
        }
    }
    assert_eq!(profile.as_deref(), Some("ros2"));
    assert!(!compressions.is_empty() && compressions.iter().all(|c| c == "zstd"));
    assert!(schemas
        .iter()
        .any(|(name, enc, data)| name == "foxglove_msgs/msg/SceneUpdate"
            && enc == "ros2msg"
            && data.as_ref() == SceneUpdate::MSG_DEFINITION.as_bytes()));

    let i = info(&files[0]).unwrap();
    assert_eq!(i.damage, None);
    assert_eq!(i.messages, 15);
    assert_eq!(i.duration(), Duration::from_nanos(42));
    let names: Vec<_> = i
        .topics
        .iter()
        .map(|t| (t.topic.as_str(), t.schema_name.as_str(), t.count))
        .collect();
    assert_eq!(
        names,
        vec![
            ("/polypack/particles", "polypack_msgs/msg/ParticleBatch", 5),
            ("/polypack/scene", "foxglove_msgs/msg/SceneUpdate", 5),
            ("/polypack/status", "polypack_msgs/msg/RunStatus", 5),
        ]
    );
    assert!(i.topics.iter().all(|t| t.message_encoding == "cdr"));
}

#[test]
fn killed_recording_is_readable_up_to_the_last_timed_flush() {
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = RecorderConfig::new(dir.path(), "killed");
    cfg.flush_interval = Duration::from_millis(50);
    let mut rec = Recorder::create(cfg).unwrap();
    let t = rec
        .add_topic_for::<ParticleBatch>("/polypack/particles")
        .unwrap();
    for s in 0..10 {
        rec.write(t, s, &batch(s, 4)).unwrap();
    }
    std::thread::sleep(Duration::from_millis(60));
    rec.write(t, 10, &batch(10, 4)).unwrap(); // the interval has passed: this write flushes
    rec.write(t, 11, &batch(11, 4)).unwrap(); // still in memory
                                              // What a SIGKILL now leaves on disk is the .part file as it stands.
    let killed = dir.path().join("copy.mcap");
    std::fs::copy(dir.path().join("killed_0000.mcap.part"), &killed).unwrap();
    let damaged = info(&killed).unwrap();
    assert_eq!(damaged.messages, 11);
    assert!(damaged.damage.is_some());
    let out = dir.path().join("recovered.mcap");
    let r = recover(&killed, &out).unwrap();
    assert_eq!(r.messages, 11);
    let good = info(&out).unwrap();
    assert_eq!((good.messages, good.damage), (11, None));
    let expected: Vec<_> = (0..11).map(|s| batch(s, 4).encode()).collect();
    let got: Vec<_> = read_messages(&out).into_iter().map(|(_, d)| d).collect();
    assert_eq!(got, expected);
    drop(rec);
}

#[test]
fn truncated_files_recover_to_a_prefix() {
    let dir = tempfile::tempdir().unwrap();
    let (file, payloads) = record_batches(dir.path(), 120, 10);
    let bytes = std::fs::read(&file).unwrap();
    let cut_path = dir.path().join("cut.mcap");
    let out = dir.path().join("out.mcap");
    let mut last = 0;
    let mut offsets: Vec<usize> = (0..40).map(|k| k * bytes.len() / 40).collect();
    offsets.extend([9, bytes.len() - 1, bytes.len()]);
    offsets.sort_unstable();
    for cut in offsets {
        std::fs::write(&cut_path, &bytes[..cut]).unwrap();
        match recover(&cut_path, &out) {
            Ok(r) => {
                let got: Vec<_> = read_messages(&out).into_iter().map(|(_, d)| d).collect();
                assert_eq!(got.len() as u64, r.messages);
                assert_eq!(got[..], payloads[..got.len()], "cut at {cut}");
                assert!(
                    got.len() >= last,
                    "cut at {cut} kept fewer than a shorter cut"
                );
                last = got.len();
                assert_eq!(info(&out).unwrap().damage, None);
                // Past the data end record only the summary is lost, which recovery rebuilds.
                assert!(
                    r.damage.is_some() || got.len() == payloads.len(),
                    "cut at {cut}"
                );
                assert!(r.damage.is_none() || cut < bytes.len(), "cut at {cut}");
            }
            Err(RecordError::NotMcap { .. }) => assert!(cut < 8, "cut at {cut}"),
            Err(e) => panic!("cut at {cut}: {e}"),
        }
    }
    assert_eq!(last, payloads.len());
}

#[test]
fn corrupt_chunk_stops_recovery_at_the_damage() {
    let dir = tempfile::tempdir().unwrap();
    let (file, payloads) = record_batches(dir.path(), 40, 10);
    let mut bytes = std::fs::read(&file).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0xFF;
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let out = dir.path().join("out.mcap");
    let r = recover(&bad, &out).unwrap();
    assert!(r.damage.is_some());
    assert!(r.messages < 40);
    let got: Vec<_> = read_messages(&out).into_iter().map(|(_, d)| d).collect();
    let first_bad = got.iter().zip(&payloads).position(|(a, b)| a != b);
    assert_eq!(first_bad, None, "{} kept, {:?}", got.len(), r.damage);
}

/// Records `payloads` on one topic into files `stem_NNNN.mcap` of at most about `limit` bytes.
fn record_sized(dir: &Path, stem: &str, limit: u64, payloads: &[ParticleBatch]) -> Vec<PathBuf> {
    let mut cfg = RecorderConfig::new(dir, stem);
    cfg.max_file_bytes = Some(limit);
    assert!(cfg.zstd_threads > 0);
    let mut rec = Recorder::create(cfg).unwrap();
    let t = rec
        .add_topic_for::<ParticleBatch>("/polypack/particles")
        .unwrap();
    for (s, b) in payloads.iter().enumerate() {
        rec.write(t, s as u64, b).unwrap();
    }
    rec.finish().unwrap()
}

#[test]
fn rotation_by_size_and_duration_gives_valid_files() {
    let dir = tempfile::tempdir().unwrap();
    let payloads: Vec<_> = (0..200).map(|s| batch(s, 10)).collect();
    let files = record_sized(dir.path(), "big", 8192, &payloads);
    assert!(files.len() >= 3, "{} files", files.len());
    let mut all = Vec::new();
    for f in &files {
        assert_eq!(info(f).unwrap().damage, None);
        all.extend(read_messages(f).into_iter().map(|(_, d)| d));
    }
    let expected: Vec<_> = payloads.iter().map(RosMessage::encode).collect();
    assert_eq!(all, expected);

    let mut cfg = RecorderConfig::new(dir.path(), "timed");
    cfg.max_file_duration = Some(Duration::from_millis(30));
    let mut rec = Recorder::create(cfg).unwrap();
    let t = rec.add_topic_for::<RunStatus>("/polypack/status").unwrap();
    rec.write(t, 1, &RunStatus::default()).unwrap();
    std::thread::sleep(Duration::from_millis(40));
    rec.write(t, 2, &RunStatus::default()).unwrap();
    let files = rec.finish().unwrap();
    assert_eq!(
        files,
        vec![
            dir.path().join("timed_0000.mcap"),
            dir.path().join("timed_0001.mcap")
        ]
    );
    for f in &files {
        assert_eq!(info(f).unwrap().messages, 1);
    }
}

#[test]
fn bad_settings_and_existing_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let e = Recorder::create(RecorderConfig::new(dir.path(), "../x"))
        .err()
        .unwrap();
    assert!(e.to_string().starts_with("invalid stem = ../x"), "{e}");
    let mut cfg = RecorderConfig::new(dir.path(), "s");
    cfg.max_file_bytes = Some(10);
    assert!(matches!(Recorder::create(cfg), Err(RecordError::Config(_))));
    for (level, threads, bad) in [
        (0, 0, "zstd_level = 0"),
        (20, 0, "zstd_level = 20"),
        (-11, 0, "zstd_level = -11"),
        (1, 9, "zstd_threads = 9"),
    ] {
        let mut cfg = RecorderConfig::new(dir.path(), "z");
        (cfg.zstd_level, cfg.zstd_threads) = (level, threads);
        let e = Recorder::create(cfg).err().unwrap();
        assert!(e.to_string().starts_with(&format!("invalid {bad}")), "{e}");
    }
    std::fs::write(dir.path().join("s_0000.mcap.part"), b"left by a killed run").unwrap();
    assert!(matches!(
        Recorder::create(RecorderConfig::new(dir.path(), "s")),
        Err(RecordError::Io { .. })
    ));
    let not = dir.path().join("not.mcap");
    std::fs::write(&not, b"hello world, not an mcap").unwrap();
    assert!(matches!(info(&not), Err(RecordError::NotMcap { .. })));
}

#[test]
fn scene_shows_each_disc_as_a_flat_cylinder() {
    let b = batch(7, 2);
    let s = batch_scene(&b, time_from_ns(3_000_000_005), "bed");
    assert!(s.deletions.is_empty());
    assert_eq!(s.entities.len(), 1);
    let e = &s.entities[0];
    assert_eq!(e.id, "req/7");
    assert_eq!(e.frame_id, "bed");
    assert_eq!((e.timestamp.sec, e.timestamp.nanosec), (3, 5));
    assert_eq!((e.lifetime.sec, e.lifetime.nanosec), (0, 0));
    assert_eq!(e.cylinders.len(), 2);
    for (c, p) in e.cylinders.iter().zip(&b.particles) {
        assert_eq!(
            (c.pose.position.x, c.pose.position.y, c.pose.position.z),
            (p.x, p.y, 0.0)
        );
        assert_eq!(c.pose.orientation.w, 1.0);
        assert_eq!(
            (c.size.x, c.size.y, c.size.z),
            (p.diameter, p.diameter, DISC_THICKNESS * p.diameter)
        );
        assert_eq!(c.color.a, 1.0);
    }
    assert_eq!(SceneUpdate::decode(&s.encode()), Ok(s.clone()));
    assert_eq!(time_from_ns(u64::MAX).sec, i32::MAX);
}

/// Size rotation with the default compression threads: every file but the last ends near the
/// limit (within a chunk), and every message is kept in order.
#[test]
fn size_rotation_ends_files_near_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let limit = 4 << 20;
    let payloads: Vec<_> = (0..800).map(|s| batch(s, 1000)).collect();
    let files = record_sized(dir.path(), "sized", limit, &payloads);
    let sizes: Vec<u64> = files
        .iter()
        .map(|f| std::fs::metadata(f).unwrap().len())
        .collect();
    assert!(sizes.len() >= 3, "{sizes:?}");
    for &size in &sizes[..sizes.len() - 1] {
        assert!(
            size > limit - (1 << 19) && size < limit + (1 << 20),
            "{sizes:?}"
        );
    }
    let all: Vec<_> = files
        .iter()
        .flat_map(|f| read_messages(f).into_iter().map(|(_, d)| d))
        .collect();
    assert!(all == payloads.iter().map(RosMessage::encode).collect::<Vec<_>>());
}

/// A limit below the size of the declarations still gives files of at least one message (no
/// empty file).
#[test]
fn tiny_size_limit_gives_one_message_per_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = RecorderConfig::new(dir.path(), "tiny");
    cfg.max_file_bytes = Some(4096);
    let mut rec = Recorder::create(cfg).unwrap();
    for name in ["particles", "status", "scene"] {
        rec.add_topic(&format!("/polypack/{name}"), "pkg/msg/T", &"x".repeat(2000))
            .unwrap();
    }
    let t = rec.add_topic_for::<RunStatus>("/polypack/run").unwrap();
    for s in 0..5 {
        rec.write(t, s, &RunStatus::default()).unwrap();
    }
    let files = rec.finish().unwrap();
    assert_eq!(files.len(), 5);
    for f in &files {
        assert_eq!(info(f).unwrap().messages, 1);
    }
}
