//! The `psd` and `domain` commands run as a user runs them: the built binary, its stdout,
//! stderr, exit status and the files it leaves.

use std::path::Path;
use std::process::{Command, Output};

fn polypack(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_polypack"))
        .args(args)
        .output()
        .expect("run polypack")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn psd_table() {
    let o = polypack(&["psd", "--span", "0.97", "--a", "1", "--b", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines[0].contains("lo") && lines[0].contains("N_i") && lines[0].contains("median"));
    // Header, 10 classes, then N_p, d_min, d_max, C_u.
    assert_eq!(lines.len(), 15, "{out}");
    let counts: u64 = lines[1..11]
        .iter()
        .map(|l| l.split_whitespace().nth(4).unwrap().parse::<u64>().unwrap())
        .sum();
    assert_eq!(lines[11], format!("N_p = {counts}"));
    assert!(lines[12].starts_with("d_min = 0.0152284263959"));
    assert!(lines[14].starts_with("C_u = 5.33"));
}

#[test]
fn psd_json() {
    let o = polypack(&[
        "psd",
        "--span",
        "0.5",
        "--classes",
        "4",
        "--n-min",
        "1e3",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let classes = v["classes"].as_array().unwrap();
    assert_eq!(classes.len(), 4);
    let total: u64 = classes.iter().map(|c| c["count"].as_u64().unwrap()).sum();
    assert_eq!(v["n_particles"].as_u64(), Some(total));
    assert_eq!(v["params"]["n_min"].as_u64(), Some(1000));
    let f: f64 = classes
        .iter()
        .map(|c| c["volume_fraction"].as_f64().unwrap())
        .sum();
    assert!((f - 1.0).abs() < 1e-12);
    assert!(v["c_u_analytic"].as_f64().unwrap() > 1.0);
}

/// Each bad input exits 2 with exactly one line that names the parameter.
#[test]
fn psd_invalid_inputs() {
    let cases: &[(&[&str], &str)] = &[
        (&["--span", "1"], "invalid span = 1"),
        (&["--span", "-0.5"], "invalid span"),
        (&["--span", "nan"], "invalid span = NaN"),
        (&["--span", "0.5", "--a", "0"], "invalid a = 0"),
        (&["--span", "0.5", "--b", "inf"], "invalid b = inf"),
        (&["--span", "0.5", "--classes", "0"], "invalid classes = 0"),
        (
            &["--span", "0.5", "--per-class-min", "0"],
            "invalid per-class-min = 0",
        ),
        (&["--span", "0.5", "--n-min", "0"], "invalid n-min = 0"),
        (&["--span", "0.5", "--n-max", "0"], "invalid n-max = 0"),
        (
            &["--span", "0.5", "--n-min", "2e5"],
            "invalid n-min = 200000",
        ),
        (&["--span", "0.5", "--d-max", "-1"], "invalid d-max = -1"),
        (
            &["--span", "0.97", "--b", "5"],
            "not statistically accessible: it needs N_p = ",
        ),
    ];
    for (args, want) in cases {
        let mut all = vec!["psd"];
        all.extend_from_slice(args);
        let o = polypack(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = stderr(&o);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(o.stdout.is_empty());
    }
}

#[test]
fn domain_writes_csv_and_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dom");
    let o = polypack(&[
        "domain",
        "--span",
        "0.97",
        "--n-max",
        "1e5,1e6",
        "--steps",
        "8",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("domain.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("a,b,n_p_required,accessible_100000,accessible_1000000")
    );
    assert_eq!(lines.count(), 64);
    let svg = std::fs::read_to_string(out.join("domain.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
    assert_eq!(
        &std::fs::read(out.join("domain.png")).unwrap()[..8],
        b"\x89PNG\r\n\x1a\n"
    );
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 3);
}

fn assert_refused_and_empty(args: &[&str], out: &Path, want: &str) {
    let o = polypack(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}");
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(want), "{err}");
    assert!(!out.exists() || std::fs::read_dir(out).unwrap().count() == 0);
}

#[test]
fn domain_errors_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dom");
    let o = out.to_str().unwrap();
    let base = ["domain", "--span", "0.97", "--out", o];
    let with = |extra: &[&'static str]| {
        let mut v: Vec<&str> = base.to_vec();
        v.extend_from_slice(extra);
        v
    };
    assert_refused_and_empty(&with(&["--n-max", "0"]), &out, "invalid n-max = 0");
    assert_refused_and_empty(&with(&["--a-range", "5:1"]), &out, "invalid a-range");
    assert_refused_and_empty(&with(&["--b-range", "0:1"]), &out, "invalid b-range");
    assert_refused_and_empty(&with(&["--steps", "1"]), &out, "invalid steps = 1");
    assert_refused_and_empty(&with(&["--a", "2"]), &out, "invalid a = 2");
    let o = polypack(&["domain", "--span", "1.2", "--out", o]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists());
    // An --out below a plain file cannot be created.
    let file = dir.path().join("plain");
    std::fs::write(&file, b"x").unwrap();
    let bad = file.join("dom");
    assert_refused_and_empty(
        &[
            "domain",
            "--span",
            "0.5",
            "--steps",
            "2",
            "--out",
            bad.to_str().unwrap(),
        ],
        &bad,
        "invalid out = ",
    );
}
