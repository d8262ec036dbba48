//! `polypack demo` as a process: its own ports, namespace, iceoryx2 service and bag
//! directory; the packing it writes and records equals a direct deposition of the same spec.
#![cfg(all(feature = "zenoh", feature = "iceoryx2", feature = "mcap"))]

mod common;

use std::process::Command;

use polypack::deposit::{Deposition, PackSpec, Protocol};
use polypack::geometry::Particle;
use polypack::msgs::polypack_msgs::ParticleBatch;
use polypack::msgs::RosMessage;
use polypack::psd::PsdParams;

/// The spec of the demo's flags below (d_max 1, the other PSD flags at their defaults).
fn spec() -> PackSpec {
    PackSpec {
        psd: PsdParams {
            n_min: 1500,
            ..PsdParams::default()
        },
        protocol: Protocol::Potential,
        width: 15.0,
        seed: 3,
    }
}

/// Every disc recorded on the particles topic of `bag`, in batch order.
fn recorded(bag: &std::path::Path) -> Vec<Particle> {
    let bytes = std::fs::read(bag).expect("read bag");
    let mut batches: Vec<ParticleBatch> = mcap::MessageStream::new(&bytes)
        .expect("mcap")
        .map(|m| m.expect("message"))
        .filter(|m| m.channel.topic.ends_with("/polypack/particles"))
        .map(|m| ParticleBatch::decode(&m.data).expect("batch decodes"))
        .collect();
    batches.sort_by_key(|b| b.sequence);
    batches
        .iter()
        .flat_map(|b| b.particles.iter())
        .map(|p| Particle::try_from(p).expect("valid disc"))
        .collect()
}

#[test]
fn demo_streams_records_and_writes_the_packing() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let bin = common::binary(tmp.path());
    let bags = tmp.path().join("bags");
    let ns = format!("demo{}", std::process::id());
    let iox = format!(
        "[iceoryx2]\nenabled = true\nservice = \"polypack/test/demo/{}\"\nroot_dir = {:?}\nprefix = \"polypack_test_\"\n",
        std::process::id(),
        tmp.path().display().to_string()
    );
    let cfg = tmp.path().join("demo.toml");
    std::fs::write(
        &cfg,
        common::config_text(&ns, common::free_port(), Some(&bags), &iox),
    )
    .expect("config");
    let out_dir = tmp.path().join("out");
    let t0 = std::time::Instant::now();
    let out = Command::new(&bin)
        .current_dir(tmp.path())
        .args(["demo", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out_dir)
        .args([
            "--span", "0.5", "--n-min", "1500", "--width", "15", "--seed", "3",
        ])
        .args([
            "--batch-size",
            "200",
            "--batch-period-ms",
            "60000",
            "--id",
            "demo-test",
        ])
        .output()
        .expect("run polypack demo");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "exit {:?}\nstdout:\n{stdout}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!("demo took {:?}:\n{stdout}", t0.elapsed());

    for f in [
        "particles.csv",
        "packing.json",
        "descriptors.json",
        "snapshot.svg",
    ] {
        assert!(out_dir.join(f).is_file(), "{f} missing");
    }
    let direct: Vec<Particle> = Deposition::new(&spec())
        .expect("spec")
        .collect::<Result<_, _>>()
        .expect("deposition");
    let written =
        polypack::output::particles_csv::read(&out_dir.join("particles.csv")).expect("csv");
    assert_eq!(written.len(), direct.len());
    for (w, d) in written.iter().zip(&direct) {
        assert_eq!((w.id, w.x, w.y, w.diameter), (d.id, d.x, d.y, d.diameter));
    }
    assert!(stdout.contains("solid fraction 0."), "{stdout}");
    assert!(stdout.contains("coordination"), "{stdout}");
    let batches = direct.len().div_ceil(200);
    assert!(
        stdout.contains(&format!(
            "{batches} batches ({} discs) received over iceoryx2",
            direct.len()
        )),
        "{stdout}"
    );

    let finished: Vec<_> = std::fs::read_dir(&bags)
        .expect("bag dir")
        .map(|e| e.expect("entry").path())
        .collect();
    assert_eq!(finished.len(), 1, "{finished:?}");
    let bag = &finished[0];
    assert_eq!(bag.extension().and_then(|e| e.to_str()), Some("mcap"));
    assert!(
        stdout.contains(&format!("recording {}", bag.display())),
        "{stdout}"
    );
    let info = polypack::record::info(bag).expect("bag info");
    assert_eq!(info.damage, None);
    let count = |suffix: &str| {
        info.topics
            .iter()
            .find(|t| t.topic.ends_with(suffix))
            .map_or(0, |t| t.count)
    };
    assert_eq!(count("/polypack/request"), 1);
    assert_eq!(count("/polypack/particles"), batches as u64);
    assert_eq!(count("/polypack/descriptors"), 1);
    assert_eq!(recorded(bag), direct, "recorded discs, supports included");
}
