//! The tray's load in both modes' model, in closed loop on the WAM: with the head never seen the phase
//! clock stays at 0 and both modes hold the tool at the task's start; with the tray's 0.3 kg in the
//! model the hold does not sag, without it the tray's weight pulls the tool down by a centimetre.
use tact::robot::Payload;
use tact::sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact::sim::run::{RunResult, RunSettings, TaskSetup, run};
use tact::sim::scenario::{Dropout, ScenarioPlan, ScenarioSpec, Tracking};
use tact::skill::Task;

/// One second with the motion capture blind from the start: the monitor's never-seen policy (r = 1,
/// α = 0, no repulsion) holds the movement at phase 0.
fn blind_hold(setup: &TaskSetup, kind: ControllerKind) -> RunResult {
    let spec = ScenarioSpec {
        tracking: Tracking {
            dropouts: vec![Dropout {
                start: 0.0,
                duration: 4.0,
            }],
            ..Tracking::default()
        },
        ..ScenarioSpec::default()
    };
    let plan = ScenarioPlan::from_spec(&spec, setup.duration(), &[], setup.scene.timestep);
    let mut c = build_controller(kind, setup, &ControllerOptions::default()).unwrap();
    let settings = RunSettings {
        max_time_factor: 1.0 / setup.duration(),
        settle_time: 0.0,
        ..RunSettings::default()
    };
    run(setup, c.as_mut(), &plan, Default::default(), &settings).unwrap()
}

/// The tool's fall over the second (start height minus lowest) \[m\] and its largest speed \[m/s\].
fn sag(r: &RunResult, dt: f64) -> (f64, f64) {
    let z0 = r.log[0].tool[2];
    let d = |a: &[f64; 3], b: &[f64; 3]| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt();
    let fall = r.log.iter().map(|l| z0 - l.tool[2]).fold(0.0, f64::max);
    let fastest = r
        .log
        .windows(2)
        .map(|w| d(&w[1].tool, &w[0].tool) / dt)
        .fold(0.0, f64::max);
    (fall, fastest)
}

#[test]
fn both_modes_hold_the_tray_without_sagging() {
    let loaded = tact_testkit::sim::wam_setup(Task::Tray);
    let bare = loaded.clone().with_payload(Payload::none()).unwrap();
    let dt = loaded.scene.timestep;
    for kind in [ControllerKind::Superposition, ControllerKind::QpStrict] {
        let with = blind_hold(&loaded, kind);
        let without = blind_hold(&bare, kind);
        assert!(with.log.iter().all(|l| l.phase_time == 0.0));
        let (fall_with, v_with) = sag(&with, dt);
        let (fall_without, v_without) = sag(&without, dt);
        println!(
            "{}: held 1 s at the start; fall {:.4} mm with the tray in the model, {:.3} mm without; \
             fastest {v_with:.4} m/s with, {v_without:.4} without",
            kind.name(),
            fall_with * 1e3,
            fall_without * 1e3
        );
        // Without the load its 2.9 N settle against the task's stiffness at phase 0: millimetres
        // (f/(m_T κ), docs/method.md §5.3). With it nothing pulls the tool down that the model does not
        // hold: the task's own motion toward μ and the orientation PD, the same in both runs, are left,
        // and they do not lower the tool by a tenth of a millimetre.
        assert!(fall_without > 0.005, "{fall_without}");
        assert!(fall_with < 1e-4, "{fall_with}");
    }
}
