//! `tact sensitivity` and `tact_study::sensitivity`: the claims' margins with one design choice varied.
mod common;
use common::{fails_with, tact, text};
use tact::sim::RobotSpec;
use tact::study::Silent;
use tact::study::sensitivity::{Choice, markdown, run, variations};
use tact::study::{Disturbance, run_paired};

/// Mode (a)'s early/late deviation ratio on the WAM's tray at the presets' set-up, seed 1.
fn early_late_ratio(robot: &RobotSpec) -> f64 {
    use tact::sim::controllers::{ControllerKind, build_controller};
    use tact::sim::run::{RunSettings, TaskSetup};
    let setup = TaskSetup::synthetic_for(robot, tact::skill::Task::Tray, 7, 1).unwrap();
    let scene = setup.build_scene().unwrap();
    let settings = RunSettings {
        seed: 1,
        keep_log: false,
        ..RunSettings::default()
    };
    let dev = |preset: &str| {
        let mut c =
            build_controller(ControllerKind::Superposition, &setup, &Default::default()).unwrap();
        let d = Disturbance::from(tact::sim::scenario::Scenario::preset(preset).unwrap());
        run_paired(&scene, &setup, c.as_mut(), &d, &settings)
            .unwrap()
            .run()
            .run
            .metrics
            .max_deviation_m
    };
    dev("early-inattentive") / dev("late-inattentive")
}

/// At the defaults on the WAM every claim holds under both modes at the presets' set-up, as the claims
/// tests find on their set-ups. A varied κ^V gives its own row.
#[test]
fn the_defaults_row_is_the_claims_and_a_choice_gets_its_row() {
    let robot = RobotSpec::wam();
    let vs = variations(&robot, &[(Choice::Damping, Some(vec![15.0, 20.0]))]);
    // 20 is κ^V's default: not repeated.
    assert_eq!(vs.len(), 2, "{vs:?}");
    let rows = run(&robot, &vs, 2, &Silent).unwrap();
    let d = &rows[0];
    println!("{}", markdown(&rows));
    assert!(d.is_default && d.choice == "defaults");
    for (name, m) in d.columns() {
        assert!(m >= 1.0, "{name}: {m}");
    }
    // Claim 4's margin is the early/late deviation ratio over 2, as `tact simulate` measures the two runs
    // (the same paired machinery, the motion capture's jitter from seed 1): equal to round-off.
    let ratio = early_late_ratio(&robot);
    assert!(
        (d.claim4_a * 2.0 / ratio - 1.0).abs() < 1e-12,
        "{} vs {ratio}",
        d.claim4_a * 2.0
    );
    assert_eq!(d.fallbacks, 0);
    assert_eq!((rows[1].choice, rows[1].value), ("kv", 15.0));
    assert!(
        rows[1]
            .columns()
            .iter()
            .all(|(_, m)| m.is_finite() && *m >= 0.0)
    );
}

#[test]
fn bad_choices_name_what_is_expected() {
    fails_with(
        &[
            "sensitivity",
            "--vary",
            "stiffness",
            "--out",
            "/nonexistent",
        ],
        &["`stiffness` is not a design choice", "reg-rel", "kv"],
    );
    fails_with(
        &["sensitivity", "--vary", "kv=-1", "--out", "/nonexistent"],
        &["`-1` is not a positive finite value of kv"],
    );
    let o = tact(&["sensitivity", "--help"]);
    assert!(text(&o).contains("sensitivity.md"), "{}", text(&o));
}
