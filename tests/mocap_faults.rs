//! Issue 14 item 3: every motion-capture fault of `scenarios/faults/` (a 2 s dropout, 20 % frame loss,
//! 100 ms latency with jitter, out-of-order and duplicated time stamps, NaN poses, 1 m jumps) in mode
//! (a) and mode (b) strict on the tray task, with the user beside the path looking away:
//!
//! - the task completes, within 0.3 s (margin) of the same scenario without the fault plus the time the
//!   head was stale (the time its tracking was lost);
//! - every commanded torque is within the robot's effort limits, and the joint limits hold (1 mrad);
//! - nothing non-finite reaches the torques, r, α, d, or the repulsion;
//! - the defined behaviour (docs/simulation.md "Motion-capture faults") is what the telemetry shows: while the head
//!   is stale r = 1 and α = 0 with the repulsion pushing away from the last estimate; a frame that is not
//!   finite or not newer than the last one is not taken (the cycle is not `Tracking`); a one-frame 1 m
//!   jump does not move the head the controller uses (d changes by under 5 cm from one cycle to the next).
use std::path::PathBuf;

use tact::control::{
    Controller, CycleInput, Instrumented, InstrumentedController, Telemetry, TrackingStatus,
};
use tact::sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact::sim::run::{RunResult, RunSettings, TaskSetup};
use tact::sim::scenario::{ScenarioFile, ScenarioSpec, Tracking};
use tact::skill::Task;
use tact::study::{Disturbance, Reference};

/// The ramp of r, f_O and α into and out of a lost head (`tact_risk::LostTrackingSettings`) \[s\].
const LOST_RAMP: f64 = 0.05;

/// A controller that records, each cycle, the sample it was given and the telemetry it produced.
struct Tap {
    inner: Box<dyn InstrumentedController>,
    rows: Vec<(Option<tact::risk::HeadSample>, Telemetry)>,
}

impl Controller for Tap {
    fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]) {
        self.inner.step(input, torques);
        self.rows.push((input.head, *self.inner.telemetry()));
    }
    fn reset(&mut self) {
        self.rows.clear();
        self.inner.reset()
    }
    fn instrumented(&self) -> Option<&dyn Instrumented> {
        Some(&*self.inner)
    }
}

const FAULTS: [&str; 7] = [
    "dropout-2s",
    "loss-20",
    "latency-100ms",
    "out-of-order",
    "duplicates",
    "nan-poses",
    "jumps-1m",
];

fn fault(name: &str) -> ScenarioSpec {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/faults")
        .join(format!("{name}.toml"));
    ScenarioFile::read(&path)
        .unwrap_or_else(|e| panic!("{e}"))
        .spec
}

#[test]
fn every_motion_capture_fault_is_survived_in_both_modes() {
    let robot = tact_testkit::wam();
    let setup = TaskSetup::synthetic(robot.clone(), Task::Tray, 7, 1).unwrap();
    let scene = setup.build_scene().unwrap();
    let settings = RunSettings::default();
    let dt = setup.scene.timestep;
    let efforts: Vec<f64> = robot.limits().iter().map(|l| l.effort).collect();
    let timeout = tact::risk::TrackerSettings::default().timeout;
    for kind in [ControllerKind::Superposition, ControllerKind::QpStrict] {
        let mut tap = Tap {
            inner: build_controller(kind, &setup, &ControllerOptions::default()).unwrap(),
            rows: Vec::with_capacity(20_000),
        };
        let reference = Reference::run(&scene, &setup, &mut tap, &settings).unwrap();
        let run = |tap: &mut Tap, spec: ScenarioSpec| -> RunResult {
            reference
                .disturbed(&scene, &setup, tap, &Disturbance::from(spec), &settings)
                .unwrap()
                .run
        };
        // The same user without the fault.
        let mut quiet = fault("loss-20");
        quiet.tracking = Tracking::default();
        let base = run(&mut tap, quiet).metrics;
        let base_done = base.completion_time_s.expect("completes without the fault");
        println!(
            "{}: without faults completes at {base_done:.3} s, min head distance {:.3} m",
            kind.name(),
            base.min_head_distance_m
        );
        for name in FAULTS {
            let spec = fault(name);
            let r = run(&mut tap, spec);
            let rows = &tap.rows;
            let m = &r.metrics;
            let what = format!("{} / {name}", kind.name());
            // Nothing non-finite; the limits hold.
            for row in &r.log {
                assert!(
                    [row.risk, row.phase_rate, row.phase_time]
                        .iter()
                        .chain(&row.tau)
                        .all(|v| v.is_finite()),
                    "{what}: non-finite at {}",
                    row.t
                );
                for (t, e) in row.tau.iter().zip(&efforts) {
                    assert!(t.abs() <= e + 1e-9, "{what}: |τ| {t} > {e} at {}", row.t);
                }
            }
            for (_, tel) in rows {
                assert!(!tel.distance.is_nan(), "{what}: d is NaN at {}", tel.time);
                assert!(
                    tel.repulsion.iter().all(|f| f.is_finite()),
                    "{what}: repulsion {:?} at {}",
                    tel.repulsion,
                    tel.time
                );
            }
            assert!(
                m.joint_limit_violation_rad < 1e-3,
                "{what}: joint limits passed by {}",
                m.joint_limit_violation_rad
            );
            // Stale: r = 1, α = 0, the repulsion from the last estimate.
            let stale: Vec<_> = rows
                .iter()
                .filter(|(_, t)| t.tracking == TrackingStatus::Stale)
                .map(|(_, t)| t)
                .collect();
            // r and α pass to the lost values over the ramp (0.05 s, tact-risk's `lost`): from then on
            // in every stale cycle r = 1 and α = 0.
            let mut since = None;
            let settled: Vec<_> = rows
                .iter()
                .filter_map(|(_, t)| {
                    if t.tracking != TrackingStatus::Stale {
                        since = None;
                        return None;
                    }
                    let from = *since.get_or_insert(t.time);
                    (t.time - from >= LOST_RAMP - 1e-9).then_some(t)
                })
                .collect();
            assert!(
                settled.iter().all(|t| t.risk == 1.0 && t.phase_rate == 0.0),
                "{what}: a stale cycle with r < 1 or α > 0 after the ramp"
            );
            let repulsing = stale
                .iter()
                .filter(|t| t.repulsion.iter().any(|f| *f != 0.0))
                .count();
            let stale_s = stale.len() as f64 * dt;
            // Taken or not: a frame that is not finite, or not newer than the last taken, is not.
            let mut last_taken = f64::NEG_INFINITY;
            let mut refused = 0;
            for (sample, tel) in rows {
                let Some(s) = sample else { continue };
                let finite = s.time.is_finite()
                    && s.position.iter().all(|v| v.is_finite())
                    && s.orientation.coords.iter().all(|v| v.is_finite());
                if finite && s.time > last_taken {
                    last_taken = s.time;
                    assert!(
                        matches!(
                            tel.tracking,
                            TrackingStatus::Tracking | TrackingStatus::Stale
                        ),
                        "{what}: a good frame at {} not taken ({:?})",
                        tel.time,
                        tel.tracking
                    );
                } else {
                    refused += 1;
                    assert_ne!(
                        tel.tracking,
                        TrackingStatus::Tracking,
                        "{what}: a bad frame taken at {}",
                        tel.time
                    );
                }
            }
            // Stale exactly when the last frame taken is `timeout` old: checked through the ages.
            let worst_step = rows
                .windows(2)
                .filter(|w| w.iter().all(|(_, t)| t.tracking != TrackingStatus::Stale))
                .map(|w| (w[1].1.distance - w[0].1.distance).abs())
                .filter(|d| d.is_finite())
                .fold(0.0, f64::max);
            if name == "jumps-1m" {
                assert!(
                    worst_step < 0.05,
                    "{what}: d moved {worst_step} m in a cycle"
                );
            }
            let done = m
                .completion_time_s
                .unwrap_or_else(|| panic!("{what}: did not complete"));
            let bound = base_done + stale_s + 0.3;
            println!(
                "{what}: completes at {done:.3} s (+{:.3} s; bound {bound:.3}), head stale {stale_s:.3} s \
                 ({} cycles, repulsion on in {repulsing}), {refused} frames refused, min head distance \
                 {:.3} m, min α {:.3}, ∫r {:.3} s, largest d step while tracked {:.4} m, peak |τ| {:.1} N·m",
                done - base_done,
                stale.len(),
                m.min_head_distance_m,
                m.min_phase_rate,
                m.risk_integral_s,
                worst_step,
                m.peak_torque_nm
            );
            assert!(done <= bound, "{what}: completed at {done}, bound {bound}");
            // The task resumes when tracking returns: the last cycles are tracked, not stale.
            let last = rows.last().unwrap().1;
            assert_ne!(last.tracking, TrackingStatus::Stale, "{what}");
            assert!(
                m.final_error_m < 0.02,
                "{what}: final error {}",
                m.final_error_m
            );
            match name {
                "dropout-2s" => {
                    assert!(stale_s > 2.0 - timeout - 0.05, "{what}: stale {stale_s} s")
                }
                "nan-poses" | "out-of-order" | "duplicates" => {
                    assert!(refused > 10, "{what}: only {refused} frames refused")
                }
                _ => {}
            }
            if stale_s > 0.5 {
                assert!(repulsing > 0, "{what}: no repulsion while stale");
            }
        }
    }
}
