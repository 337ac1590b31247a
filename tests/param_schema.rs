//! The controllers' parameters through their front ends, one schema (`tact_control::schema`): a
//! scenario file's `[controller]`, `tact simulate --params FILE` (TOML and JSON) and `--param PATH=VALUE`
//! (whose flat names are Python's keywords) give the same struct and the same torques; each front end's
//! error for an unknown field and for a value out of range names the field and the range (the file and
//! line, or the flag). Python's own front end is python/tests/test_params.py.
use std::path::Path;
use std::process::Command;
use std::sync::Arc;

use serde_json::{Map, Value};
use tact::control::schema::{assignment, merge_tables, nested};
use tact::control::{CycleInput, InstrumentedController, ParamSet, Prioritized};
use tact::qp::Resolution;
use tact::risk::NeverSeenPolicy;
use tact::sim::controllers::{ControllerKind, ControllerOptions, controller_params};
use tact::sim::scenario::{ScenarioFile, read_params};
use tact::skill::Task;

/// One parameter set in every part of the tree (shared, risk monitor, mode (b), its QP and its
/// protective reaction), through a flat name where Python has one.
const SCENARIO: &str = r#"head = "absent"

[controller]
virtual_mass = 2.5
max_repulsion = 20.0
never_seen = "no-user"
barrier = true
barrier_gains = [90.0, 18.0]

[controller.monitor.risk]
sigma_gaze = 0.8

[controller.protective]
retreat_speed = 0.2

[controller.qp]
resolution = "weighted"
"#;

const PARAMS_JSON: &str = r#"{
  "virtual_mass": 2.5,
  "barrier": true,
  "barrier_gains": [90, 18],
  "monitor": {
    "risk": { "max_force": 20, "sigma_gaze": 0.8 },
    "tracker": { "never_seen": "no-user" }
  },
  "protective": { "retreat_speed": 0.2 },
  "qp": { "resolution": "weighted" }
}"#;

const FLAGS: [&str; 8] = [
    "virtual_mass=2.5",
    "max_repulsion=20",
    "never_seen=no-user",
    "barrier=true",
    "barrier_gains=[90, 18]",
    "monitor.risk.sigma_gaze=0.8",
    "protective.retreat_speed=0.2",
    "resolution=weighted",
];

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("tact-param-schema-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The scenario file's `[controller]` table as written below `[controller]`: a `--params` file.
fn params_toml() -> String {
    SCENARIO
        .split_once("[controller]\n")
        .unwrap()
        .1
        .replace("[controller.", "[")
}

/// The trees of the four front ends.
fn trees() -> Vec<(&'static str, Map<String, Value>)> {
    let scenario = ScenarioFile::parse(Path::new("my.toml"), SCENARIO.to_string()).unwrap();
    let toml_file = read_params(&temp_file("params.toml", &params_toml())).unwrap();
    let json_file = read_params(&temp_file("params.json", PARAMS_JSON)).unwrap();
    let mut flags = Map::new();
    for f in FLAGS {
        merge_tables(&mut flags, &assignment(f).unwrap());
    }
    vec![
        ("scenario [controller]", nested(&scenario.spec.controller)),
        ("--params FILE.toml", nested(&toml_file)),
        ("--params FILE.json", nested(&json_file)),
        ("--param PATH=VALUE", flags),
    ]
}

#[test]
fn every_front_end_gives_the_same_parameters() {
    let base = ParamSet::new(tact_testkit::wam_params());
    let sets: Vec<(&str, ParamSet)> = trees()
        .into_iter()
        .map(|(name, t)| (name, base.overlay(&Value::Object(t)).unwrap()))
        .collect();
    let (_, first) = &sets[0];
    assert_eq!(first.shared.virtual_mass, 2.5);
    assert_eq!(first.shared.monitor.risk.max_force, 20.0);
    assert_eq!(first.shared.monitor.risk.sigma_gaze, 0.8);
    assert_eq!(
        first.shared.monitor.tracker.never_seen,
        NeverSeenPolicy::NoUser
    );
    assert!(first.prioritized.barrier);
    assert_eq!(first.prioritized.barrier_gains, (90.0, 18.0));
    assert_eq!(first.prioritized.protective.retreat_speed, 0.2);
    assert_eq!(first.prioritized.qp.resolution, Resolution::Weighted);
    // Every field not given keeps the default.
    let mut expected = base.clone();
    expected.shared.virtual_mass = 2.5;
    expected.shared.monitor.risk.max_force = 20.0;
    expected.shared.monitor.risk.sigma_gaze = 0.8;
    expected.shared.monitor.tracker.never_seen = NeverSeenPolicy::NoUser;
    expected.prioritized.barrier = true;
    expected.prioritized.barrier_gains = (90.0, 18.0);
    expected.prioritized.protective.retreat_speed = 0.2;
    expected.prioritized.qp.resolution = Resolution::Weighted;
    for (name, set) in &sets {
        assert_eq!(set, &expected, "{name}");
    }
    // The serialised set is the overlay that gives it back (Python's `params`).
    assert_eq!(base.overlay(&first.to_value()).unwrap(), *first);
}

#[test]
fn every_front_end_gives_the_same_torques() {
    let robot = tact_testkit::wam();
    let skill = tact_testkit::tray_skill();
    let base = ParamSet::new(tact_testkit::wam_params());
    let run = |set: &ParamSet| -> Vec<f64> {
        let mut c = Prioritized::new(
            Arc::clone(&robot),
            Arc::clone(&skill),
            set.shared.clone(),
            set.prioritized.clone(),
        )
        .unwrap();
        let mut rng = tact_testkit::rng(3);
        let q = tact_testkit::random_q(&robot, &mut rng);
        let qd = vec![0.05; q.len()];
        let mut out = Vec::new();
        for k in 0..20 {
            let t = k as f64 * 1e-3;
            let head = (k % 5 == 0).then(|| tact_testkit::head_at(t, [0.6, 0.3, 0.9], 3.0));
            out.extend_from_slice(c.cycle(&CycleInput {
                time: t,
                q: &q,
                qd: &qd,
                head,
            }));
        }
        out
    };
    let torques: Vec<(&str, Vec<f64>)> = trees()
        .into_iter()
        .map(|(name, t)| (name, run(&base.overlay(&Value::Object(t)).unwrap())))
        .collect();
    assert!(torques[0].1.iter().all(|v| v.is_finite()));
    for (name, tau) in &torques[1..] {
        assert_eq!(tau, &torques[0].1, "{name}");
    }
    // The parameters reach the controller: the defaults' torques differ.
    assert_ne!(run(&base), torques[0].1);
}

#[test]
fn a_simulation_builds_its_controller_on_the_tree() {
    let setup = tact_testkit::sim::wam_setup(Task::Tray);
    let (_, mut table) = trees().remove(0);
    let options = ControllerOptions::default();
    // The controller's name says the resolution and the barrier: the tree may not.
    let e = controller_params(ControllerKind::QpStrict, &setup, &options, &table).unwrap_err();
    assert!(
        e.to_string()
            .contains("barrier: set by the controller's name"),
        "{e}"
    );
    table.remove("barrier");
    let e = controller_params(ControllerKind::QpStrict, &setup, &options, &table).unwrap_err();
    assert!(
        e.to_string()
            .contains("qp.resolution: set by the controller's name"),
        "{e}"
    );
    table.remove("qp");
    let (shared, p) =
        controller_params(ControllerKind::QpStrict, &setup, &options, &table).unwrap();
    assert_eq!(shared.virtual_mass, 2.5);
    assert_eq!(shared.monitor.risk.max_force, 20.0);
    assert_eq!(p.protective.retreat_speed, 0.2);
    // The set-up's own values stay where the tree says nothing: the task's controlled point, the
    // scene's table for the protective reaction.
    assert_eq!(shared.tool_point, setup.tool_point);
    assert!(p.protective.table.is_some());
    // Mode (b)'s fields are refused for mode (a), naming one.
    let e = tact::sim::controllers::build_controller_with(
        ControllerKind::Superposition,
        &setup,
        &options,
        &table,
    )
    .err()
    .expect("refused")
    .to_string();
    assert!(e.contains("a parameter of mode (b)"), "{e}");
}

/// `tact simulate`'s log of a run of mode (b) with `args`: its torque columns.
fn simulated_torques(args: &[&str]) -> Vec<String> {
    let out = std::env::temp_dir().join(format!(
        "tact-param-schema-{}-{}",
        std::process::id(),
        args.join("_").replace(['/', ' ', '='], "-")
    ));
    let o = Command::new(env!("CARGO_BIN_EXE_tact"))
        .args([
            "simulate",
            "--task",
            "tray",
            "--controller",
            "qp-strict+barrier",
        ])
        .arg("--out")
        .arg(&out)
        .args(args)
        .output()
        .expect("the tact binary runs");
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let tau: Vec<usize> = (0..header.len())
        .filter(|&i| header[i].starts_with("tau"))
        .collect();
    assert_eq!(tau.len(), 7, "{header:?}");
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            tau.iter().map(|&i| v[i]).collect::<Vec<_>>().join(",")
        })
        .collect()
}

#[test]
fn tact_simulate_runs_the_same_torques_from_every_front_end() {
    let table = "virtual_mass = 2.5\nmax_repulsion = 20.0\n\n[protective]\nretreat_speed = 0.2\n";
    let scenario = temp_file(
        "walk-params.toml",
        &format!(
            "{}\n[controller]\n{}",
            std::fs::read_to_string("scenarios/walk-through.toml").unwrap(),
            table.replace("[protective]", "[controller.protective]")
        ),
    );
    let params = temp_file("run-params.toml", table);
    let walk = ["--scenario", "walk-through"];
    let from_scenario = simulated_torques(&["--scenario", scenario.to_str().unwrap()]);
    let from_file =
        simulated_torques(&[&walk[..], &["--params", params.to_str().unwrap()]].concat());
    let from_flags = simulated_torques(
        &[
            &walk[..],
            &[
                "--param",
                "virtual_mass=2.5",
                "--param",
                "monitor.risk.max_force=20",
            ],
            &["--param", "protective.retreat_speed=0.2"],
        ]
        .concat(),
    );
    assert!(from_scenario.len() > 1000);
    assert_eq!(from_file, from_scenario);
    assert_eq!(from_flags, from_scenario);
    assert_ne!(simulated_torques(&walk), from_scenario);
}

#[test]
fn a_scenario_file_names_the_line_the_field_and_the_range() {
    let parse = |text: &str| {
        ScenarioFile::parse(Path::new("my.toml"), text.to_string())
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        parse("[controller]\nvirtual_mass = 2\nmax_repulsion = -1\n"),
        "my.toml:3: controller.max_repulsion: -1 is outside its range: expected a finite number >= 0"
    );
    let e = parse("[controller.monitor.risk]\nsigma_gaze = 0.5\nsigma_gaz = 0.5\n");
    assert!(
        e.starts_with("my.toml:3: controller.monitor.risk.sigma_gaz: unknown field"),
        "{e}"
    );
    assert!(e.contains("sigma_distance, sigma_gaze"), "{e}");
    let e = parse("[controller]\nbarrier_gains = [90, -1]\n");
    assert_eq!(
        e,
        "my.toml:2: controller.barrier_gains[1]: -1 is outside its range: expected a finite number >= 0"
    );
    let e = parse("[controller.qp]\nresolution = \"lexicographic\"\n");
    assert!(
        e.starts_with("my.toml:2: controller.qp.resolution: unknown variant `lexicographic`"),
        "{e}"
    );
}

#[test]
fn a_params_file_names_the_line_the_field_and_the_range() {
    let toml = temp_file(
        "bad.toml",
        "virtual_mass = 2\n\n[monitor.risk]\nsigma_gaze = 0\n",
    );
    let e = read_params(&toml).unwrap_err();
    assert_eq!(
        (e.line, e.key.as_deref()),
        (Some(4), Some("monitor.risk.sigma_gaze"))
    );
    assert_eq!(
        e.message,
        "0 is outside its range: expected a finite number > 0"
    );
    let json = temp_file(
        "bad.json",
        "{\n  \"virtual_mass\": 2,\n  \"virtual_mas\": 3\n}\n",
    );
    let e = read_params(&json).unwrap_err();
    assert_eq!((e.line, e.key.as_deref()), (Some(3), Some("virtual_mas")));
    assert!(
        e.message.starts_with("unknown field; the fields are: ")
            && e.message.contains("virtual_mass"),
        "{e}"
    );
}

#[test]
fn a_param_flag_names_the_flag_the_field_and_the_range() {
    let tact = |param: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_tact"))
            .args(["simulate", "--task", "tray", "--controller", "qp-strict"])
            .args(["--out", "/nonexistent/never-written", "--param", param])
            .output()
            .expect("the tact binary runs");
        assert!(!o.status.success(), "{param} was taken");
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let e = tact("virtual_mass=-1");
    assert!(
        e.contains("'--param <PATH=VALUE>'")
            && e.contains("virtual_mass: -1 is outside its range: expected a finite number > 0"),
        "{e}"
    );
    let e = tact("monitor.risk.sigma=1");
    assert!(
        e.contains("'--param <PATH=VALUE>'")
            && e.contains("monitor.risk.sigma: unknown field; the fields of `monitor.risk` are: "),
        "{e}"
    );
    let e = tact("solver_time_limit=-1");
    assert!(
        e.contains("qp.solver.time_limit: out of its range: expected a number >= 0 (inf for none)"),
        "{e}"
    );
}
