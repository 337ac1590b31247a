//! Claim 4 off the set-ups it was first measured on: over seeds 1-3, head offsets 0.15, 0.25 and 0.35 m
//! and three (early, late) phase pairs, both modes, on the WAM and the Panda, the early user looking away
//! deviates the tray at least twice as far as the late one (the claim's margin) on at least 90 % of the
//! set-ups, every run ends within 2 cm of its goal, and no mode (b) cycle falls back.
//!
//! Where the 90 % does not hold the test asserts the measured share instead, lists it in the `known` argument of `check`,
//! and docs/results.md and papers/calinon2010 say why: a change either way fails the test.
mod claim_checks;

use tact::sim::RobotSpec;
use tact::sim::controllers::ControllerKind;
use tact::sim::run::{RunSettings, TaskSetup};
use tact::sim::scenario::{Gaze, Scenario};
use tact::skill::Task;

const OFFSETS: [f64; 3] = [0.15, 0.25, 0.35];
const PHASES: [(f64, f64); 3] = [(0.2, 0.75), (0.25, 0.8), (0.3, 0.85)];

/// The share of set-ups on which claim 4 holds, per mode; asserts the final errors and fallbacks.
fn sweep(robot: &RobotSpec) -> Vec<(ControllerKind, usize, usize)> {
    let mut out = Vec::new();
    for kind in claim_checks::MODES {
        let (mut held, mut total) = (0, 0);
        for seed in claim_checks::SEEDS {
            let s = TaskSetup::synthetic_for(robot, Task::Tray, 7, seed).unwrap();
            let settings = RunSettings {
                seed,
                keep_log: false,
                ..RunSettings::default()
            };
            let reference =
                claim_checks::run_with(&s, kind, &Scenario::None.into(), None, &settings);
            for offset in OFFSETS {
                for (early, late) in PHASES {
                    let m = |head_at| {
                        let scenario = Scenario::Intrude {
                            head_at,
                            head_offset: offset,
                            gaze: Gaze::Away,
                        };
                        claim_checks::run_with(
                            &s,
                            kind,
                            &scenario.into(),
                            Some(&reference),
                            &settings,
                        )
                        .metrics
                    };
                    let (e, l) = (m(early), m(late));
                    for (when, r) in [("early", &e), ("late", &l)] {
                        assert!(
                            r.final_error_m < 0.02,
                            "{} seed {seed} offset {offset} {when}: final error {:.1} mm",
                            kind.name(),
                            r.final_error_m * 1e3
                        );
                    }
                    let ratio = e.max_deviation_m / l.max_deviation_m;
                    total += 1;
                    if ratio >= 2.0 {
                        held += 1;
                    } else {
                        println!(
                            "{} {}: claim 4 fails at seed {seed}, offset {offset} m, early {early}, late {late}: {ratio:.2}",
                            claim_checks::robot_name(robot),
                            kind.name()
                        );
                    }
                }
            }
        }
        println!(
            "{} {}: claim 4 holds on {held} of {total} set-ups",
            claim_checks::robot_name(robot),
            kind.name()
        );
        out.push((kind, held, total));
    }
    out
}

/// Asserts ≥ 90 % for every mode but those of `known`, which hold on exactly the share given.
fn check(robot: RobotSpec, known: &[(ControllerKind, usize)]) {
    for (kind, held, total) in sweep(&robot) {
        match known.iter().find(|(k, _)| *k == kind) {
            Some((_, expected)) => assert_eq!(
                held,
                *expected,
                "{}: claim 4 holds on {held} of {total}, listed as {expected}",
                kind.name()
            ),
            None => assert!(
                held * 10 >= total * 9,
                "{}: claim 4 holds on {held} of {total} set-ups, under 90 %",
                kind.name()
            ),
        }
    }
}

#[test]
fn wam_claim4_holds_on_nine_tenths_of_the_sweep() {
    check(RobotSpec::wam(), &[]);
}

#[test]
fn panda_claim4_holds_on_nine_tenths_of_the_sweep() {
    check(RobotSpec::panda(), &[]);
}
