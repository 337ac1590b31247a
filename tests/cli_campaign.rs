//! `tact campaign` and `tact study --randomize` through the built binary: a tiny campaign runs end to
//! end and writes its files, a variation's scenario file replays its run with `tact simulate`, and bad
//! input is refused naming the flag.
use std::path::Path;

mod common;
use common::{fails_with, tact, text};

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

fn rows(path: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(path).expect("runs.csv");
    r.deserialize().map(|row| row.expect("a row")).collect()
}

#[test]
fn a_tiny_campaign_writes_everything_and_a_variation_replays() {
    let out = common::out_dir("cli_campaign", "tiny");
    // The default scenarios, the four families; 8 runs over 4 families and 2 strategies: 1 variation each.
    let o = tact(&[
        "campaign",
        "--runs",
        "8",
        "--controllers",
        "superposition,qp-strict+barrier",
        "--threads",
        "2",
        "--seed",
        "4",
        "--out",
        s(&out),
    ]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(
        t.contains("1 variations each of cross-left, cross-right, walk-along, reach-in (seed 4)"),
        "{t}"
    );
    assert!(t.contains("8 runs in"), "{t}");
    for section in [
        "## Completion against latency",
        "## Runs where a claim does not hold",
        "## Where the time went",
        "a ratio of",
    ] {
        assert!(t.contains(section), "{section}: {t}");
    }
    let profile: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("profile.json")).unwrap()).unwrap();
    assert_eq!(profile["runs"], 8);
    assert_eq!(profile["study"]["references"], 2);
    // The campaign costs at least MuJoCo's step and the controller's cycle.
    assert!(
        profile["ratio_to_floor"].as_f64().unwrap() >= 1.0,
        "{profile}"
    );
    assert!(profile["runs_profile"]["mujoco_s"].as_f64().unwrap() > 0.0);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("campaign.json")).unwrap()).unwrap();
    // Every family's head starts outside d_min + margin.
    for k in 0..2 {
        assert_eq!(
            json["strategies"][k]["started_inside_protective"], 0,
            "{json}"
        );
    }
    assert_eq!(json["family_ranges"]["speed_m_per_s"]["hi"], 2.0);
    assert_eq!(
        json["completion_by_latency"][0]["bins"]
            .as_array()
            .map(|b| b.iter().map(|x| x["runs"].as_u64().unwrap()).sum::<u64>()),
        Some(4)
    );
    // The presets as before: 2 variations each of walk-through and intrude.
    let families_out = out.clone();
    let out = common::out_dir("cli_campaign", "tiny-presets");
    let o = tact(&[
        "campaign",
        "--variations",
        "2",
        "--scenarios",
        "walk-through,intrude",
        "--controllers",
        "superposition,qp-strict+barrier",
        "--threads",
        "2",
        "--seed",
        "4",
        "--out",
        s(&out),
    ]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(
        t.contains("2 variations each of walk-through, intrude (seed 4)"),
        "{t}"
    );
    assert!(t.contains("8 runs in"), "{t}");
    for f in [
        "campaign.md",
        "campaign.json",
        "runs.csv",
        "runs.json",
        "study.json",
        "summary.md",
        "figures/closest-vs-speed.svg",
        "figures/closest-vs-speed.png",
        "figures/closest-cdf-fast.svg",
        "figures/closest-cdf-fast.png",
        "figures/intrude-closest-vs-offset.svg",
        "figures/intrude-closest-vs-offset.png",
        "variations/walk-through-s4-v0001.toml",
        "variations/intrude-s4-v0000.toml",
    ] {
        let len = std::fs::metadata(out.join(f)).map_or(0, |m| m.len());
        assert!(len > 0, "{f} missing or empty");
    }
    let md = std::fs::read_to_string(out.join("campaign.md")).unwrap();
    assert!(md.contains("| qp-strict+barrier | 4 |"), "{md}");
    assert!(md.contains("no contact while approaching"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("campaign.json")).unwrap()).unwrap();
    assert_eq!(json["d_min_m"], 0.15);
    assert_eq!(json["variations"], 2);
    assert_eq!(json["strategies"][1]["controller"], "qp-strict+barrier");
    assert_eq!(json["strategies"][1]["runs"], 4);
    assert_eq!(json["ranges"]["walk_speed_m_per_s"]["hi"], 1.6);
    let study: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    assert_eq!(study["randomize"], 2);
    assert_eq!(study["variations"].as_array().map(Vec::len), Some(4));

    let runs = rows(&out.join("runs.csv"));
    assert_eq!(runs.len(), 8);
    for col in [
        "variation",
        "head_speed_m_per_s",
        "head_offset_m",
        "gaze",
        "walk_at",
        "head_at",
        "latency_s",
        "latency_jitter_s",
        "loss",
        "initial_head_distance_m",
    ] {
        assert!(runs[0].contains_key(col), "runs.csv has no {col}");
    }
    // The same variation for both controllers.
    for (a, b) in runs[..4].iter().zip(&runs[4..]) {
        for col in [
            "scenario",
            "variation",
            "head_offset_m",
            "latency_s",
            "loss",
        ] {
            assert_eq!(a[col], b[col], "{col}");
        }
    }
    // Walk-through variation 1 and a family's variation, replayed from their scenario files: exactly
    // under mode (a); under mode (b) to 1e-12 (`tact simulate` resets the controller of its undisturbed
    // run, a study builds a fresh one, and mode (b)'s solver state differs in the last digits, as for
    // any preset).
    let families = rows(&families_out.join("runs.csv"));
    for (controller, tolerance, runs, dir, file) in [
        (
            "superposition",
            0.0,
            &runs,
            &out,
            "walk-through-s4-v0001.toml",
        ),
        (
            "qp-strict+barrier",
            1e-12,
            &runs,
            &out,
            "walk-through-s4-v0001.toml",
        ),
        (
            "superposition",
            0.0,
            &families,
            &families_out,
            "walk-along-s4-v0000.toml",
        ),
    ] {
        let (scenario, variation) = if file.starts_with("walk-through") {
            ("walk-through", "1")
        } else {
            ("walk-along", "0")
        };
        let run = runs
            .iter()
            .find(|r| {
                r["controller"] == controller
                    && r["scenario"] == scenario
                    && r["variation"] == variation
            })
            .expect("the run");
        let replay = common::out_dir("cli_campaign", &format!("replay-{controller}"));
        let o = tact(&[
            "simulate",
            "--task",
            "tray",
            "--controller",
            controller,
            "--seed",
            "4",
            "--scenario",
            s(&dir.join("variations").join(file)),
            "--out",
            s(&replay),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(replay.join("metrics.json")).unwrap())
                .unwrap();
        for key in ["min_head_distance_m", "max_deviation_m", "risk_integral_s"] {
            let study: f64 = run[key].parse().unwrap();
            let simulate = m[key].as_f64().unwrap();
            assert!(
                (study - simulate).abs() <= tolerance,
                "{controller} {key}: study {study}, simulate {simulate}"
            );
        }
    }
}

#[test]
fn randomize_refuses_what_it_cannot_vary() {
    fails_with(
        &[
            "study",
            "--tasks",
            "tray",
            "--controllers",
            "superposition",
            "--scenarios",
            "walk-through,late-attentive",
            "--randomize",
            "2",
            "--out",
            "/tmp/never",
        ],
        &[
            "--randomize applies to the scenarios walk-through and intrude only",
            "late-attentive",
        ],
    );
    fails_with(
        &[
            "study",
            "--controllers",
            "superposition",
            "--scenarios",
            "intrude",
            "--randomize",
            "0",
            "--out",
            "/tmp/never",
        ],
        &["--randomize", "0"],
    );
    fails_with(&["campaign", "--variations", "0"], &["--variations", "0"]);
    fails_with(
        &["campaign", "--controllers", "qp-nothing"],
        &["--controllers", "qp-strict+barrier"],
    );
}

/// Per-controller barrier selection in one study: mode (b) with and without it side by side, and the
/// old `--barrier` still turning it on for every mode (b) controller.
#[test]
fn the_barrier_per_controller() {
    let out = common::out_dir("cli_campaign", "barrier");
    let o = tact(&[
        "study",
        "--tasks",
        "tray",
        "--controllers",
        "superposition,qp-strict,qp-strict+barrier",
        "--scenarios",
        "walk-through",
        "--randomize",
        "1",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let runs = rows(&out.join("runs.csv"));
    let labels: Vec<&str> = runs.iter().map(|r| r["controller"].as_str()).collect();
    assert_eq!(labels, ["superposition", "qp-strict", "qp-strict+barrier"]);
    let study: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    let barrier = |k: usize| study["strategies"][k]["params"]["barrier"].clone();
    assert_eq!(barrier(1), false);
    assert_eq!(barrier(2), true);
    fails_with(
        &[
            "study",
            "--tasks",
            "tray",
            "--controllers",
            "qp-strict,qp-strict+barrier",
            "--scenarios",
            "none",
            "--barrier",
            "--out",
            s(&out),
        ],
        &["controller `qp-strict+barrier` is listed twice"],
    );
}
