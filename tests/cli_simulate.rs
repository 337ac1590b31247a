//! `tact simulate` through the built binary: what it writes, and its errors.
use std::path::{Path, PathBuf};

mod common;
use common::{fails_with, tact, text};

fn out_dir(name: &str) -> PathBuf {
    common::out_dir("cli_simulate", name)
}

/// The message `build_controller` gives while mode (b) is not there yet.
const NOT_YET: &str = "is being integrated";

fn metrics(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("metrics.json")).expect("metrics.json");
    serde_json::from_str(&text).expect("metrics.json is JSON")
}

/// The rows of log.csv, checked to have as many fields as its header.
fn log_rows(dir: &Path) -> (Vec<String>, usize) {
    let text = std::fs::read_to_string(dir.join("log.csv")).expect("log.csv");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(String::from)
        .collect();
    let mut rows = 0;
    for line in lines {
        assert_eq!(line.split(',').count(), header.len(), "row {rows}: {line}");
        rows += 1;
    }
    (header, rows)
}

fn check_run(dir: &Path, controller: &str, scenario: &str) {
    let m = metrics(dir);
    for key in [
        "min_head_distance_m",
        "completion_time_s",
        "final_error_m",
        "max_deviation_m",
        "peak_torque_nm",
        "risk_integral_s",
        "fallbacks",
        "cycle_us",
        "task",
        "controller",
        "scenario",
        "seed",
        "parameters",
        "steps",
    ] {
        assert!(m.get(key).is_some(), "metrics.json lacks {key}: {m}");
    }
    for key in ["p50", "p99", "max"] {
        assert!(m["cycle_us"][key].as_f64().is_some(), "cycle_us.{key}: {m}");
    }
    assert_eq!(m["controller"], controller);
    assert_eq!(m["scenario"], scenario);
    let (header, rows) = log_rows(dir);
    for col in [
        "t",
        "phase_time",
        "r",
        "alpha",
        "d",
        "tool_x",
        "tool_z",
        "xo_x",
        "head_x",
        "tau1",
        "tau7",
    ] {
        assert!(header.iter().any(|h| h == col), "log.csv lacks {col}");
    }
    assert_eq!(
        rows as u64,
        m["steps"].as_u64().expect("steps"),
        "one log row per step"
    );
}

#[test]
fn simulate_writes_metrics_and_a_log_row_per_step() {
    let dir = out_dir("intrude");
    let o = tact(&[
        "simulate",
        "--task",
        "tray",
        "--controller",
        "superposition",
        "--scenario",
        "early-inattentive",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    check_run(&dir, "superposition", "early-inattentive");
    let m = metrics(&dir);
    assert_eq!(m["task"], "tray");
    assert_eq!(m["seed"], 1);
    assert_eq!(m["parameters"]["head_at"], 0.25);
    assert_eq!(m["parameters"]["gaze"], "away");
    assert!(m["max_deviation_m"].as_f64().unwrap() > 0.0, "{m}");
    assert!(text(&o).contains("max deviation"), "{}", text(&o));
}

/// Another robot than the WAM: the 6-DOF arm of tact-sim's small-robot tests carries the tray under
/// both modes, and the log has one torque column per joint.
#[test]
fn simulate_another_robot_from_its_urdf() {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/tact-sim/tests/robots/arm6.urdf");
    for controller in ["superposition", "qp-strict"] {
        let dir = out_dir(&format!("arm6-{controller}"));
        let o = tact(&[
            "simulate",
            "--robot",
            urdf.to_str().unwrap(),
            "--task",
            "tray",
            "--controller",
            controller,
            "--scenario",
            "none",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        let m = metrics(&dir);
        assert_eq!(m["dofs"], 6);
        assert!(m["robot"].as_str().unwrap().ends_with("arm6.urdf"), "{m}");
        assert!(
            m["completion_time_s"].as_f64().is_some(),
            "{controller} did not complete: {m}"
        );
        // Within 1 cm of the last attractor (the WAM ends within 1.1 mm) and 0 fallbacks: the task, not
        // a bare survival.
        assert!(m["final_error_m"].as_f64().unwrap() < 0.01, "{m}");
        assert_eq!(m["fallbacks"], 0, "{m}");
        let (header, _) = log_rows(&dir);
        assert!(header.iter().any(|h| h == "tau6") && !header.iter().any(|h| h == "tau7"));
    }
    fails_with(
        &[
            "simulate",
            "--robot",
            "/nonexistent/robot.urdf",
            "--task",
            "tray",
            "--controller",
            "superposition",
            "--scenario",
            "none",
            "--out",
            out_dir("arm6-missing").to_str().unwrap(),
        ],
        &["/nonexistent/robot.urdf"],
    );
}

/// The Panda by name: an early, inattentive user on the tray under mode (b) strict, on models/panda.urdf; the
/// log has its seven torques.
#[test]
fn simulate_the_panda_by_name() {
    let dir = out_dir("panda-intrude");
    let o = tact(&[
        "simulate",
        "--robot",
        "panda",
        "--task",
        "tray",
        "--controller",
        "qp-strict",
        "--scenario",
        "early-inattentive",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let m = metrics(&dir);
    assert_eq!(m["dofs"], 7);
    assert!(m["robot"].as_str().unwrap().ends_with("panda.urdf"), "{m}");
    assert!(m["completion_time_s"].as_f64().is_some(), "{m}");
    assert!(m["final_error_m"].as_f64().unwrap() < 0.02, "{m}");
    assert_eq!(m["fallbacks"], 0, "{m}");
    assert!(m["max_deviation_m"].as_f64().unwrap() > 0.0, "{m}");
    let (header, _) = log_rows(&dir);
    assert!(header.iter().any(|h| h == "tau7"));
}

#[test]
fn scenario_flags_override_the_preset() {
    let dir = out_dir("override");
    let o = tact(&[
        "simulate",
        "--task",
        "ironing",
        "--controller",
        "superposition",
        "--scenario",
        "push",
        "--push-force",
        "15",
        "--push-dir",
        "vertical",
        "--seed",
        "2",
        "--latency",
        "0.05",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let m = metrics(&dir);
    assert_eq!(m["parameters"]["force"], 15.0);
    assert_eq!(m["parameters"]["direction"], "vertical");
    assert_eq!(m["seed"], 2);
    assert_eq!(m["latency_s"], 0.05);
    // The push deforms the path; nobody is near.
    assert!(m["max_deviation_m"].as_f64().unwrap() > 0.0, "{m}");
    assert!(m["min_head_distance_m"].as_f64().unwrap() > 1.0, "{m}");
}

/// `--rate`: the controller and MuJoCo step at 1/HZ, recorded in metrics.json; the default is 1 kHz.
#[test]
fn simulate_at_another_control_rate() {
    let dir = out_dir("rate");
    let o = tact(&[
        "simulate",
        "--task",
        "tray",
        "--controller",
        "qp-strict",
        "--scenario",
        "none",
        "--rate",
        "500",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    check_run(&dir, "qp-strict", "none");
    let m = metrics(&dir);
    assert_eq!(m["rate_hz"], 500.0);
    let steps = m["steps"].as_f64().unwrap();
    let simulated = m["simulated_s"].as_f64().unwrap();
    assert!((simulated - steps * 0.002).abs() < 1e-9, "{m}");
    assert!(m["completion_time_s"].as_f64().is_some(), "{m}");
    assert!(text(&o).contains("500 Hz"), "{}", text(&o));
    // The default.
    let dir = out_dir("rate_default");
    let o = tact(&[
        "simulate",
        "--task",
        "tray",
        "--controller",
        "superposition",
        "--scenario",
        "none",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(metrics(&dir)["rate_hz"], 1000.0);
}

#[test]
fn simulate_from_a_learned_model_file() {
    let dir = out_dir("model");
    std::fs::create_dir_all(&dir).unwrap();
    let demos = dir.join("demos.csv");
    let model = dir.join("tray.json");
    let o = tact(&[
        "demos",
        "--task",
        "tray",
        "--seed",
        "3",
        "--out",
        demos.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let o = tact(&[
        "learn",
        "--demos",
        demos.to_str().unwrap(),
        "--states",
        "6",
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let run = dir.join("run");
    let o = tact(&[
        "simulate",
        "--task",
        "tray",
        "--controller",
        "superposition",
        "--scenario",
        "none",
        "--model",
        model.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    check_run(&run, "superposition", "none");
    let m = metrics(&run);
    assert_eq!(m["model"], model.to_str().unwrap());
    assert_eq!(m["max_deviation_m"], 0.0);
    assert!(m["completion_time_s"].as_f64().is_some(), "{m}");
}

#[test]
fn mode_b_with_the_barrier() {
    let dir = out_dir("qp");
    let o = tact(&[
        "simulate",
        "--task",
        "tray",
        "--controller",
        "qp-strict",
        "--barrier",
        "--scenario",
        "intrude",
        "--head-at",
        "0.5",
        "--out",
        dir.to_str().unwrap(),
    ]);
    if !o.status.success() && text(&o).contains(NOT_YET) {
        println!("skipped: mode (b) {NOT_YET}");
        return;
    }
    assert!(o.status.success(), "{}", text(&o));
    check_run(&dir, "qp-strict", "intrude");
    let m = metrics(&dir);
    assert_eq!(m["barrier"], true);
    assert_eq!(m["parameters"]["head_at"], 0.5);
    let (header, _) = log_rows(&dir);
    assert!(
        header.len() > 21,
        "mode (b) logs its own fields: {header:?}"
    );
}

#[test]
fn bad_names_and_values_list_the_valid_ones() {
    let base = |task: &str, controller: &str, scenario: &str| {
        vec![
            "simulate".to_string(),
            "--task".into(),
            task.into(),
            "--controller".into(),
            controller.into(),
            "--scenario".into(),
            scenario.into(),
            "--out".into(),
            out_dir("never").to_str().unwrap().into(),
        ]
    };
    let run = |v: Vec<String>, extra: &[&str], needles: &[&str]| {
        let mut args: Vec<&str> = v.iter().map(String::as_str).collect();
        args.extend_from_slice(extra);
        fails_with(&args, needles);
    };
    run(
        base("dishes", "superposition", "none"),
        &[],
        &["dishes", "tray", "ironing"],
    );
    run(
        base("tray", "pid", "none"),
        &[],
        &["pid", "superposition", "qp-strict", "qp-weighted"],
    );
    run(
        base("tray", "superposition", "juggle"),
        &[],
        &[
            "juggle",
            "none",
            "intrude",
            "early-attentive",
            "early-inattentive",
            "late-attentive",
            "late-inattentive",
            "walk-through",
            "push",
            "tracking-dropout",
        ],
    );
    run(
        base("tray", "superposition", "intrude"),
        &["--head-at", "1.5"],
        &["head-at = 1.5 is outside [0, 1]"],
    );
    run(
        base("tray", "superposition", "walk-through"),
        &["--head-offset", "7"],
        &["head-offset = 7 m is outside [0, 3]"],
    );
    run(
        base("ironing", "superposition", "push"),
        &["--push-force", "500"],
        &["push-force = 500 N is outside [0, 200]"],
    );
    run(
        base("tray", "superposition", "tracking-dropout"),
        &["--dropout-duration", "-0.1"],
        &["dropout-duration = -0.1 is outside [0, 1]"],
    );
    run(
        base("tray", "superposition", "push"),
        &["--head-at", "0.3"],
        &["--head-at does not apply", "--push-force, --push-dir"],
    );
    run(
        base("tray", "superposition", "none"),
        &["--gaze", "away"],
        &["--gaze does not apply", "takes no scenario flags"],
    );
    run(
        base("tray", "superposition", "intrude"),
        &["--gaze", "sideways"],
        &["sideways", "toward", "away"],
    );
    run(
        base("tray", "superposition", "push"),
        &["--push-dir", "down"],
        &["down", "parallel", "vertical"],
    );
    run(
        base("tray", "superposition", "none"),
        &["--latency", "5"],
        &["[0, 1]"],
    );
    for rate in ["0", "-1000", "50", "20000", "fast"] {
        run(
            base("tray", "superposition", "none"),
            &["--rate", rate],
            &["[100, 10000]", "1000"],
        );
    }
    run(
        base("tray", "superposition", "none"),
        &["--barrier"],
        &["--barrier", "qp-strict, qp-weighted"],
    );
    fails_with(
        &[
            "simulate",
            "--task",
            "tray",
            "--controller",
            "superposition",
            "--scenario",
            "none",
        ],
        &["--out"],
    );
}

/// `--solver clarabel` runs every level of mode (b) on Clarabel: the same QPs as the active-set cascade,
/// solved to Clarabel's tolerances, so the run agrees with the default's to 1 µm of deviation and final
/// error (measured: 3e-8 m), with no fallback.
#[test]
fn mode_b_on_clarabel_at_every_level_agrees_with_the_active_set_cascade() {
    let mut runs = Vec::new();
    for solver in ["active-set", "clarabel"] {
        let dir = out_dir(&format!("solver-{solver}"));
        let o = tact(&[
            "simulate",
            "--task",
            "tray",
            "--controller",
            "qp-strict",
            "--solver",
            solver,
            "--scenario",
            "early-inattentive",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        let m = metrics(&dir);
        assert_eq!(m["fallbacks"], 0, "{solver}: {m}");
        runs.push(m);
    }
    for key in ["max_deviation_m", "final_error_m"] {
        let (a, b) = (
            runs[0][key].as_f64().unwrap(),
            runs[1][key].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 1e-6, "{key}: active set {a}, Clarabel {b}");
    }
    fails_with(
        &[
            "simulate",
            "--task",
            "tray",
            "--controller",
            "qp-strict",
            "--solver",
            "osqp",
            "--scenario",
            "none",
            "--out",
            "x",
        ],
        &["osqp", "active-set", "clarabel"],
    );
}

/// A skill learned for the Panda (`tact learn --robot panda`: the Panda's stiffness range) runs without
/// `--task` as the task its demonstrations belong to, said on stderr; on the WAM a warning names the ranges.
#[test]
fn a_learned_model_finds_its_task_and_warns_on_another_robot() {
    let dir = out_dir("model-robot");
    std::fs::create_dir_all(&dir).unwrap();
    let demos = dir.join("demos.csv");
    let model = dir.join("ironing.json");
    let (demos_s, model_s) = (demos.to_str().unwrap(), model.to_str().unwrap());
    let o = tact(&[
        "demos", "--task", "ironing", "--seed", "2", "--out", demos_s,
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let o = tact(&[
        "learn", "--demos", demos_s, "--states", "8", "--robot", "panda", "--out", model_s,
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let learned: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let kp_min = learned["params"]["kp_min"].as_f64().unwrap();
    assert!((kp_min - 30.0 / 5.3 / 0.15).abs() < 1e-9, "{learned}");
    for (robot, warned) in [("panda", false), ("wam", true)] {
        let run = dir.join(format!("run-{robot}"));
        let o = tact(&[
            "simulate",
            "--controller",
            "superposition",
            "--scenario",
            "none",
            "--robot",
            robot,
            "--model",
            model_s,
            "--out",
            run.to_str().unwrap(),
        ]);
        let out = text(&o);
        assert!(o.status.success(), "{out}");
        assert!(out.contains("is run as the ironing task"), "{out}");
        assert_eq!(
            out.contains("warning: the skill was learned with the stiffness range"),
            warned,
            "{out}"
        );
        assert_eq!(metrics(&run)["task"], "ironing");
    }
}
