//! The `bench` command, behind the README's speed figures, run as a user runs it: one line per
//! timed run, then a summary line and the same summary as JSON, which names the build.

use std::process::{Command, Output};

fn polypack(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_polypack"))
        .args(args)
        .output()
        .expect("run polypack")
}

#[test]
fn bench_reports_every_run_and_a_summary_naming_the_build() {
    let o = polypack(&[
        "bench",
        "--protocol",
        "random",
        "--span",
        "0.5",
        "--per-class-min",
        "1",
        "--n-min",
        "2000",
        "--n-max",
        "2000",
        "--width",
        "20",
        "--repeat",
        "3",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let out = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 5, "{out}");
    for (i, l) in lines[..3].iter().enumerate() {
        assert!(l.starts_with(&format!("run {i}: ")), "{l}");
    }
    assert!(lines[3].starts_with("median "), "{}", lines[3]);
    let s: serde_json::Value = serde_json::from_str(lines[4]).expect("summary JSON");
    assert_eq!(s["protocol"], "random");
    assert_eq!(s["runs"], 3);
    let n = s["n_particles"].as_u64().unwrap();
    assert!((1900..=2100).contains(&n), "{n}");
    let (t, rate) = (
        s["median_s"].as_f64().unwrap(),
        s["discs_per_s"].as_f64().unwrap(),
    );
    assert!(
        t > 0.0 && (rate * t - n as f64).abs() < 1e-6 * n as f64,
        "{s}"
    );
    assert!(s["bytes_per_disc"].as_f64().unwrap() >= 0.0);
    assert_eq!(s["arch"], std::env::consts::ARCH);
    // The test is compiled with the binary's flags: both name the same extensions.
    let features: Vec<&str> = s["target_features"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(
        features.contains(&"sse4.2"),
        cfg!(target_feature = "sse4.2"),
        "{features:?}"
    );
    assert_eq!(
        features.contains(&"avx2"),
        cfg!(target_feature = "avx2"),
        "{features:?}"
    );
    assert!(
        lines[3].ends_with(&format!("build: {})", features.join(" "))),
        "{}",
        lines[3]
    );
}

#[test]
fn bench_without_runs_is_refused() {
    let o = polypack(&["bench", "--span", "0.5", "--repeat", "0"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("repeat") && err.contains('0') && err.contains("≥ 1"),
        "{err}"
    );
    assert!(o.stdout.is_empty());
}
