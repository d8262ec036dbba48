//! The shipped recording `bags/sample.mcap` (made by `polypack demo --n-min 2000 --width 20
//! --batch-size 250 --batch-period-ms 60000 --id sample`) stays readable: every topic is
//! there, the request decodes, every particle batch decodes and the batches add up to the run,
//! and its discs are, bit for bit, the bed this engine deposits for its request (re-record it
//! with that command when the engine's packings change).
#![cfg(feature = "mcap")]

use std::path::Path;

use polypack::deposit::Deposition;
use polypack::geometry::Particle;
use polypack::msgs::polypack_msgs::{Descriptors, PackingRequest, ParticleBatch, RunStatus};
use polypack::msgs::RosMessage;

fn sample() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/bags/sample.mcap"))
}

#[test]
fn sample_bag_is_small_and_complete() {
    let bytes = std::fs::metadata(sample()).expect("bags/sample.mcap").len();
    assert!(bytes < 1 << 20, "{bytes} bytes");
    let info = polypack::record::info(sample()).expect("info");
    assert_eq!(info.damage, None);
    for topic in [
        "/polypack/request",
        "/polypack/particles",
        "/polypack/status",
        "/polypack/descriptors",
        "/polypack/scene",
    ] {
        let t = info.topics.iter().find(|t| t.topic == topic);
        assert!(t.is_some_and(|t| t.count > 0), "{topic}: {:?}", info.topics);
    }
    assert!(info.duration().as_secs_f64() > 0.0);
}

#[test]
fn sample_bag_messages_decode() {
    let bytes = std::fs::read(sample()).expect("read");
    let (mut requests, mut batches, mut done, mut descriptors) = (Vec::new(), Vec::new(), 0, None);
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        assert_eq!(m.channel.message_encoding, "cdr");
        match m.channel.topic.as_str() {
            "/polypack/request" => requests.push(PackingRequest::decode(&m.data).expect("request")),
            "/polypack/particles" => batches.push(ParticleBatch::decode(&m.data).expect("batch")),
            "/polypack/status" => {
                let s = RunStatus::decode(&m.data).expect("status");
                done += usize::from(s.state == RunStatus::DONE);
            }
            "/polypack/descriptors" => {
                descriptors = Some(Descriptors::decode(&m.data).expect("descriptors"));
            }
            _ => {}
        }
    }
    assert_eq!(requests.len(), 1);
    let req = &requests[0];
    assert_eq!(
        (req.request_id.as_str(), req.n_min, req.width),
        ("sample", 2000, 20.0)
    );
    assert_eq!(done, 1);
    let mut discs = Vec::new();
    for (k, b) in batches.iter().enumerate() {
        assert_eq!(b.request_id, "sample");
        assert_eq!(b.sequence, k as u64, "batches in order, no gap");
        assert_eq!(b.first_id as usize, discs.len());
        for p in &b.particles {
            discs.push(Particle::try_from(p).expect("valid disc"));
        }
    }
    let spec = polypack::node::request::request_spec(req).expect("spec");
    let direct: Vec<Particle> = Deposition::new(&spec)
        .expect("deposition")
        .collect::<Result<_, _>>()
        .expect("deposits");
    assert!(
        discs == direct,
        "the recorded bed is not this engine's packing of its request: re-record bags/sample.mcap"
    );
    let d = descriptors.expect("descriptors recorded");
    assert_eq!(d.n_particles as usize, discs.len());
    assert!(discs.len() >= 1900, "{}", discs.len());
    assert!(
        d.solid_fraction > 0.7 && d.solid_fraction < 0.9,
        "{}",
        d.solid_fraction
    );
    for p in &discs {
        assert!(
            p.x >= 0.0 && p.x < req.width && p.y > 0.0 && p.diameter <= 1.0,
            "{p:?}"
        );
    }
}
