//! Config refusals, row round trips, and a tiny sweep end to end with resume.

use super::config::{ConfigError, SweepConfig};
use super::results::{header, parse_results, Row, RESULTS_FILE};
use super::*;
use crate::plot::{plot_all, Study};

fn refusal(text: &str) -> String {
    match SweepConfig::parse(text).and_then(|c| c.plan()) {
        Ok(p) => panic!("accepted: {text}\n{p:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_refusal_names_its_key() {
    let ok = "seeds = [1, 2]\n[[points]]\nspan = 0.5\n";
    assert!(SweepConfig::parse(ok).unwrap().plan().is_ok());
    let cases = [
        ("seeds = [1]\n[[points]]\nspan = 0.5\n", "seeds"),
        ("seeds = [1, 1]\n[[points]]\nspan = 0.5\n", "seeds[1]"),
        ("seeds = [1, 2]\npoints = []\n", "points"),
        ("seeds = [1, 2]\n[[points]]\na = 1\n", "points[0].span"),
        (
            "seeds = [1, 2]\n[[points]]\nspan = 0.5\n[[points]]\nspan = [0.2, 1.0]\n",
            "points[1].span",
        ),
        (
            "seeds = [1, 2]\n[[points]]\nspan = -0.1\n",
            "points[0].span",
        ),
        ("seeds = [1, 2]\n[[points]]\nspan = []\n", "points[0].span"),
        (
            "seeds = [1, 2]\n[[points]]\nspan = 0.5\na = 0\n",
            "points[0].a",
        ),
        (
            "seeds = [1, 2]\n[[points]]\nspan = 0.5\nb = [1, -2]\n",
            "points[0].b",
        ),
        (
            "seeds = [1, 2]\n[[points]]\nspan = 0.5\nclasses = 0\n",
            "points[0].classes",
        ),
        (
            "seeds = [1, 2]\n[[points]]\nspan = 0.5\nwidth = 1\n",
            "points[0].width",
        ),
        (
            "seeds = [1, 2]\n[[points]]\nspan = 0.5\nn-min = 0\n",
            "points[0].n-min",
        ),
        (
            "seeds = [1, 2]\n[[points]]\nspan = 0.5\nn-min = 200\nn-max = 100\n",
            "points[0].n-min",
        ),
        (
            "seeds = [1, 2]\n[[points]]\nspan = 0.5\nper-class-min = 0\n",
            "points[0].per-class-min",
        ),
        (
            "seeds = [1, 2]\n[[points]]\nspan = { from = 0.1, to = 0.9, steps = 1 }\n",
            "points[0].span.steps",
        ),
        (
            "seeds = [1, 2]\n[[points]]\nspan = { from = 0.9, to = 0.1, steps = 3 }\n",
            "points[0].span.to",
        ),
        (
            "seeds = [1, 2]\n[defaults]\nwidth = 0.5\n[[points]]\nspan = 0.5\n",
            "points[0].width",
        ),
    ];
    for (text, key) in cases {
        let msg = refusal(text);
        assert!(
            msg.starts_with(&format!("invalid {key} = ")),
            "{key}: {msg}"
        );
    }
    for (text, word) in [
        (
            "seeds = [1, 2]\n[[points]]\nspan = 0.5\ncolour = 3\n",
            "colour",
        ),
        (
            "seeds = [1, 2]\nextra = 1\n[[points]]\nspan = 0.5\n",
            "extra",
        ),
        (
            "seeds = [1, 2]\n[[points]]\nspan = 0.5\nprotocol = \"magic\"\n",
            "magic",
        ),
        (
            "seeds = [1, 2]\n[[points]]\nspan = { from = 0.1, to = 0.9, steps = 3, by = 2 }\n",
            "span",
        ),
    ] {
        let msg = refusal(text);
        assert!(msg.contains(word), "{word}: {msg}");
    }
    let msg = refusal("seeds = [1, 2]\n[[points]]\nspan = 0.97\nb = 3\n");
    assert!(
        msg.contains("points[0]") && msg.contains("3506400"),
        "{msg}"
    );
    let plan = SweepConfig::parse(
        "seeds = [1, 2]\n[[points]]\nspan = [0.5, 0.97]\nb = 3\nskip-inaccessible = true\n",
    )
    .unwrap()
    .plan()
    .unwrap();
    assert_eq!((plan.runs.len(), plan.skipped.len()), (2, 1));
}

#[test]
fn grid_expands_and_deduplicates() {
    let text = r#"
seeds = [7, 8]
[defaults]
n-min = 500
[[points]]
span = { from = 0.02, to = 0.97, steps = 6 }
a = [1, 3]
snapshot = true
[[points]]
span = 0.02
protocol = "random"
width = [10, 20]
[[points]]
span = 0.21
"#;
    let plan = SweepConfig::parse(text).unwrap().plan().unwrap();
    assert_eq!(plan.runs.len(), 6 * 2 * 2 + 2 * 2);
    let spans: Vec<f64> = plan
        .runs
        .iter()
        .step_by(4)
        .take(6)
        .map(|r| r.spec.psd.span)
        .collect();
    assert_eq!(spans, [0.02, 0.21, 0.4, 0.59, 0.78, 0.97]);
    assert!(plan.runs.iter().all(|r| r.spec.psd.n_min == 500));
    assert_eq!(plan.runs.iter().filter(|r| r.snapshot).count(), 12);
    assert!(plan
        .runs
        .iter()
        .filter(|r| r.snapshot)
        .all(|r| r.spec.seed == 7));
}

#[test]
fn rows_round_trip() {
    let spec = PackSpec {
        psd: crate::psd::PsdParams {
            span: 0.1 + 0.2,
            ..Default::default()
        },
        protocol: crate::deposit::Protocol::Random,
        width: 33.3,
        seed: 9,
    };
    let mut p_k = [0.0; P_K_COLUMNS];
    p_k[4] = 0.75;
    p_k[16] = 0.25;
    let good = Row {
        spec,
        n_particles: 123,
        deposit_s: 0.5,
        describe_s: 0.25,
        scalars: Some(Scalars {
            solid_fraction: 0.8123456789012345,
            coordination: 4.0,
            anisotropy: 0.1,
            anisotropy_half: 0.7,
            psi4: 0.4,
            psi6: 0.05,
            contact_distance_ratio: 1.01,
            n_contacts: 99,
            window: [2.0, 30.5],
            c_u_analytic: 1.2,
            c_u_sample: None,
            p_k,
        }),
        error: None,
    };
    let bad = Row {
        scalars: None,
        error: Some("descriptors failed: empty window, y0 = 2,\nsecond line".into()),
        ..good.clone()
    };
    for row in [&good, &bad] {
        let line = row.to_line();
        assert_eq!(line.matches('\n').count(), 1);
        let back = Row::parse(line.trim_end_matches('\n')).unwrap();
        let want = Row {
            error: row.error.as_ref().map(|e| e.replace('\n', " ")),
            ..(*row).clone()
        };
        assert_eq!(back, want);
    }
    let text = format!("{}\n{}{}", header(), good.to_line(), &bad.to_line()[..20]);
    let (rows, end) = parse_results(&text, std::path::Path::new("r.csv")).unwrap();
    assert_eq!(rows, vec![good.clone()]);
    assert_eq!(end, header().len() + 1 + good.to_line().len());
    let tampered = text.replacen("|seed=9", "|seed=8", 1);
    assert!(parse_results(&tampered, std::path::Path::new("r.csv")).is_err());
}

const TINY: &str = r#"
seeds = [1, 2]
[defaults]
n-min = 600
per-class-min = 2
width = 10
[[points]]
span = [0.02, 0.3]
snapshot = true
[[points]]
span = 0.3
protocol = "random"
"#;

fn results_text(dir: &std::path::Path) -> String {
    std::fs::read_to_string(dir.join(RESULTS_FILE)).unwrap()
}

#[test]
fn tiny_sweep_resumes_without_redoing() {
    let dir = tempfile::tempdir().unwrap();
    let plan = SweepConfig::parse(TINY).unwrap().plan().unwrap();
    let opts = RunOptions {
        threads: 2,
        progress: false,
    };
    let first = run(&plan, dir.path(), opts).unwrap();
    assert_eq!((first.planned, first.already_done, first.ran), (6, 0, 6));
    assert!(first.failed.is_empty(), "{:?}", first.failed);
    let text = results_text(dir.path());
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 7);
    let study = Study::load(dir.path()).unwrap();
    assert_eq!(study.rows.len(), 6);
    assert_eq!(study.curves.len(), 6);
    assert_eq!(study.snapshots.len(), 2);
    for r in &study.rows {
        let s = r.scalars.as_ref().unwrap();
        assert!(s.solid_fraction > 0.7 && s.solid_fraction < 0.95, "{s:?}");
        assert!((s.p_k.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    }

    // Run again: nothing to do, nothing rewritten.
    let again = run(&plan, dir.path(), opts).unwrap();
    assert_eq!((again.already_done, again.ran), (6, 0));
    assert_eq!(results_text(dir.path()), text);

    // Kill simulation: header + 1 row, and half of a third line.
    let cut = format!("{}\n{}\n{}", lines[0], lines[1], &lines[2][..40]);
    std::fs::write(dir.path().join(RESULTS_FILE), cut).unwrap();
    let resumed = run(&plan, dir.path(), opts).unwrap();
    assert_eq!((resumed.already_done, resumed.ran), (1, 5));
    let after = results_text(dir.path());
    let new_lines: Vec<&str> = after.lines().collect();
    assert_eq!(new_lines.len(), 7);
    assert_eq!(new_lines[1], lines[1], "the kept row is untouched");
    // Same results apart from wall times (columns 14, 15), in some order.
    let strip = |l: &str| {
        let mut f: Vec<&str> = l.split(',').collect();
        f.drain(13..15);
        f.join(",")
    };
    let mut want: Vec<String> = lines[1..].iter().map(|l| strip(l)).collect();
    let mut got: Vec<String> = new_lines[1..].iter().map(|l| strip(l)).collect();
    want.sort();
    got.sort();
    assert_eq!(got, want);
    let study = Study::load(dir.path()).unwrap();
    assert_eq!(study.curves.len(), 6);

    let figs = dir.path().join("figures");
    let written = plot_all(&study, &figs).unwrap();
    for name in [
        "fig06", "fig07", "fig09", "fig11", "fig13", "fig15", "fig17", "fig18", "fig20",
    ] {
        let w = written.iter().find(|w| w.figure == name).unwrap();
        assert!(!w.files.is_empty(), "{name} not drawn");
        for f in &w.files {
            assert!(
                std::fs::metadata(f).unwrap().len() > 1000,
                "{}",
                f.display()
            );
        }
    }
}

#[test]
fn a_foreign_results_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join(RESULTS_FILE), "id,x,y\n1,2,3\n").unwrap();
    let plan = SweepConfig::parse(TINY).unwrap().plan().unwrap();
    let opts = RunOptions {
        threads: 1,
        progress: false,
    };
    assert!(matches!(
        run(&plan, dir.path(), opts),
        Err(SweepError::Output(_))
    ));
    assert!(matches!(
        SweepConfig::parse("seeds = ["),
        Err(ConfigError::Syntax(_))
    ));
}

#[test]
fn shipped_sweep_configs_plan() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs");
    for name in ["paper.toml", "quick.toml"] {
        let text = std::fs::read_to_string(dir.join(name)).expect("readable");
        let plan = SweepConfig::parse(&text).and_then(|c| c.plan());
        assert!(plan.is_ok(), "{name}: {:?}", plan.err());
    }
}
