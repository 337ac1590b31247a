//! What the controllers do about a head they no longer see (tact-risk's `lost` module, docs/method.md
//! §2.6): today's maximal risk (r = 1, α = 0, f_max from the last known pose), a protective stop in
//! place (r = 1, α = 0, no repulsion) and a blend (the last pose's repulsion faded out with its age and
//! distance), on the tray task on the WAM, modes (a) and (b) strict with the barrier.
//!
//! `lost_tracking_compared_on_randomised_dropouts` (ignored: 120 runs, a few minutes) is the
//! measurement the default was chosen by:
//! `cargo test --release --test lost_tracking -- --ignored --nocapture`.
use std::sync::Arc;

use tact::control::{Controller, ControllerParams, Prioritized, PrioritizedParams, Superposition};
use tact::qp::Resolution;
use tact::risk::{LostTracking, LostTrackingSettings};
use tact::sim::controllers::{scene_table, task_params};
use tact::sim::metrics::Metrics;
use tact::sim::run::{RunSettings, TaskSetup};
use tact::sim::scenario::Scenario;
use tact::sim::scenario::spec::Dropout;
use tact::skill::Task;
use tact::study::{Disturbance, Reference, Variation, Varied};

const SETTINGS: [LostTracking; 3] = [
    LostTracking::MaximalRisk,
    LostTracking::ProtectiveStop,
    LostTracking::Blend { max_age: 0.3 },
];

fn params(s: &TaskSetup, lost: LostTracking) -> ControllerParams {
    let mut p = task_params(s);
    p.monitor.lost_tracking = LostTrackingSettings {
        policy: lost,
        ..LostTrackingSettings::default()
    };
    p
}

fn controller(s: &TaskSetup, mode_b: bool, lost: LostTracking) -> Box<dyn Controller> {
    let (robot, skill) = (Arc::clone(&s.robot), Arc::clone(&s.skill));
    if !mode_b {
        return Box::new(Superposition::new(robot, skill, params(s, lost)).unwrap());
    }
    let mut p = PrioritizedParams {
        barrier: true,
        ..PrioritizedParams::default()
    };
    p.protective.table = Some(scene_table(s));
    p.qp.resolution = Resolution::Strict;
    p.qp.solver.time_limit = f64::INFINITY;
    Box::new(Prioritized::new(robot, skill, params(s, lost), p).unwrap())
}

/// Runs each disturbance under each setting, every setting's runs placed on one undisturbed run.
fn compare(s: &TaskSetup, mode_b: bool, disturbances: &[Disturbance]) -> Vec<Vec<Metrics>> {
    let scene = s.build_scene().unwrap();
    let settings = RunSettings::default();
    let mut first = controller(s, mode_b, SETTINGS[0]);
    let reference = Reference::run(&scene, s, first.as_mut(), &settings).unwrap();
    SETTINGS
        .iter()
        .map(|&lost| {
            let mut c = controller(s, mode_b, lost);
            disturbances
                .iter()
                .map(|d| {
                    reference
                        .disturbed(&scene, s, c.as_mut(), d, &settings)
                        .unwrap()
                        .run
                        .metrics
                })
                .collect()
        })
        .collect()
}

fn summary(runs: &[Metrics]) -> String {
    let n = runs.len() as f64;
    let mean = |f: &dyn Fn(&Metrics) -> f64| runs.iter().map(f).sum::<f64>() / n;
    let max = |f: &dyn Fn(&Metrics) -> f64| runs.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    let min = |f: &dyn Fn(&Metrics) -> f64| runs.iter().map(f).fold(f64::INFINITY, f64::min);
    format!(
        "| {:.4} | {:.4} | {:.4} | {} | {} of {} | {:.2} |",
        mean(&|m| m.max_deviation_m),
        max(&|m| m.max_deviation_m),
        min(&|m| m.min_head_distance_m),
        runs.iter()
            .filter(|m| m.contact_while_approaching > 0)
            .count(),
        runs.iter()
            .filter(|m| m.completion_time_s.is_some())
            .count(),
        runs.len(),
        {
            let done: Vec<f64> = runs.iter().filter_map(|m| m.completion_time_s).collect();
            done.iter().sum::<f64>() / done.len().max(1) as f64
        },
    )
}

#[test]
fn the_default_does_not_swerve_the_tray_while_nobody_knows_where_the_user_is() {
    // The tracking-dropout preset: the head beside the path, lost for 15 % of the movement. Under the
    // maximal-risk behaviour the tray left its path by 12 cm (mode (a)) and 19 cm (mode (b)).
    let s = tact_testkit::sim::wam_setup(Task::Tray);
    // The same head tracked throughout (the preset's head is early-inattentive's): what the tray does
    // for a user it knows; losing the user must add no more than 5 mm to it. A stronger claim, half of
    // the maximal-risk behaviour's deviation, does not hold in mode (a): 0.0695 m against a 0.063 m
    // bound (`cargo test --release --test lost_tracking -- --nocapture`), because the repulsion from
    // the head while it is still seen already takes the tray 0.070 m off its path.
    let d = [
        Disturbance::from(Scenario::preset("tracking-dropout").unwrap()),
        Disturbance::from(Scenario::preset("early-inattentive").unwrap()),
    ];
    for mode_b in [false, true] {
        let runs = compare(&s, mode_b, &d);
        let mode = if mode_b { "b" } else { "a" };
        for (lost, r) in SETTINGS.iter().zip(&runs) {
            println!(
                "mode ({mode}) {}: deviation {:.4} m (tracked throughout {:.4} m), closest {:.3} m, \
                 completed at {:?} s",
                lost.name(),
                r[0].max_deviation_m,
                r[1].max_deviation_m,
                r[0].min_head_distance_m,
                r[0].completion_time_s
            );
        }
        let default = SETTINGS
            .iter()
            .position(|l| *l == LostTracking::default())
            .unwrap();
        let (chosen, tracked) = (&runs[default][0], &runs[default][1]);
        assert!(
            chosen.max_deviation_m <= tracked.max_deviation_m + 0.005,
            "mode ({mode}): {} against {} tracked",
            chosen.max_deviation_m,
            tracked.max_deviation_m
        );
        assert!(chosen.max_deviation_m < runs[0][0].max_deviation_m);
        assert_eq!(chosen.contact_while_approaching, 0);
        assert!(chosen.completion_time_s.is_some());
    }
}

#[test]
#[ignore = "the measurement behind the default: 120 runs"]
fn lost_tracking_compared_on_randomised_dropouts() {
    // The campaign's variations (tact-study's randomize: speed, offset, gaze, placement, latency 0 to
    // 0.1 s, jitter, loss 0 to 20 %) of both scenarios, seed 1, 10 each, each with a dropout of 10 % of
    // the movement starting at the head's placement (when the head is near the path).
    let s = tact_testkit::sim::wam_setup(Task::Tray);
    let mut disturbances = Vec::new();
    for varied in [Varied::WalkThrough, Varied::Intrude] {
        for v in Variation::draw_many(varied, 1, 10) {
            let mut spec = v.spec();
            spec.tracking.dropouts.push(Dropout {
                start: (v.at - 0.05).max(0.0),
                duration: 0.1,
            });
            disturbances.push(Disturbance::from(spec));
        }
    }
    println!(
        "| mode | lost tracking | mean deviation \\[m\\] | max deviation \\[m\\] | closest \\[m\\] | runs with contact while approaching | completed | mean completion of those \\[s\\] |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for mode_b in [false, true] {
        let runs = compare(&s, mode_b, &disturbances);
        for (lost, r) in SETTINGS.iter().zip(&runs) {
            println!(
                "| {} | {} {}",
                if mode_b {
                    "(b) strict + barrier"
                } else {
                    "(a)"
                },
                lost.name(),
                summary(r)
            );
        }
    }
}
