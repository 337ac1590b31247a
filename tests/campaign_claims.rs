//! The safety campaign's claims, run by run, on a reduced campaign (docs/method.md §6.8): the four
//! families (`cross-left`, `cross-right`, `walk-along`, `reach-in`, every head starting outside
//! d_min + margin) under the campaign's four strategies, drawn from the campaign's seed.
//!
//! - Torque rate: every run's largest |τ_i(k) − τ_i(k−1)|/dt stays within the robot's own limit. The
//!   WAM publishes none; there mode (b)'s QP keeps each joint within 50 times its effort limit per
//!   second (`tact::control::DEFAULT_RATE_PER_EFFORT`), 5085 N·m/s for the strongest joint (J2, 101.7
//!   N·m), and mode (a) has no rate limit (the paper's torque), so it is not asserted there. On the
//!   Panda, whose limit is 1000 N·m/s (libfranka), every strategy is asserted against it.
//! - No contact while approaching, and the true head beyond d_min in every run up to 1.0 m/s, for both
//!   barrier strategies: the runs where a claim does not hold are listed in `KNOWN`, which must match
//!   exactly (a new failure fails the test, and so does a known one that now holds).
//!
//! Size: 8 variations of each family (128 runs on the WAM) and 2 (32 runs on the Panda), a few seconds
//! on two threads. The full campaign (`tact campaign --runs 10000 --threads 2`) lists the runs of the
//! same claims at 625 variations; `tests/campaign_failures.rs` replays the ones it found.
use tact::control::PrioritizedParams;
use tact::control::params::DEFAULT_RATE_PER_EFFORT;
use tact::sim::RobotSpec;
use tact::sim::controllers::{ControllerKind, ControllerOptions};
use tact::study::campaign::{self, SPEED_SPLIT, has_barrier};
use tact::study::{RunRecord, Silent, StudyController};

/// The seed of the campaign in the README.
const SEED: u64 = 1;
/// Allowance for round-off in |τ(k) − τ(k−1)|/dt at a limit that is met exactly [N·m/s].
const ROUND_OFF: f64 = 1e-6;

fn strategies() -> Vec<StudyController> {
    let with = |barrier| ControllerOptions {
        barrier,
        ..ControllerOptions::default()
    };
    vec![
        StudyController::builtin(ControllerKind::QpStrict, with(true)),
        StudyController::builtin(ControllerKind::QpWeighted, with(true)),
        StudyController::builtin(ControllerKind::Superposition, with(false)),
        StudyController::builtin(ControllerKind::QpStrict, with(false)),
    ]
}

fn run(robot: RobotSpec, variations: usize) -> Vec<RunRecord> {
    let study = campaign::study(robot, strategies(), variations, SEED).unwrap();
    study.run(None, 2, &Silent).unwrap()
}

fn name(r: &RunRecord) -> String {
    format!(
        "{} {} v{}",
        r.controller,
        r.scenario,
        r.variation.expect("a family's run has its variation")
    )
}

#[test]
fn every_wam_campaign_run_keeps_the_claims_and_mode_b_its_torque_rate() {
    let records = run(RobotSpec::wam(), 8);
    assert_eq!(records.len(), 4 * 8 * 4);
    // The WAM's strongest joint: J2, 101.7 N·m (models/wam7.urdf).
    let mode_b_rate = DEFAULT_RATE_PER_EFFORT * 101.7;
    let d_min = PrioritizedParams::default().barrier_distance;
    let mut failures = Vec::new();
    for r in &records {
        println!(
            "{}: closest {:.4} m at {:.2} m/s, contact {}, torque rate {:.1} N·m/s",
            name(r),
            r.min_head_distance_m,
            r.head_speed_m_per_s.unwrap_or(0.0),
            r.contact_while_approaching,
            r.max_torque_rate_nm_per_s
        );
        assert!(r.max_torque_rate_nm_per_s.is_finite(), "{}", name(r));
        if r.controller.starts_with("qp-") {
            assert!(
                r.max_torque_rate_nm_per_s <= mode_b_rate + ROUND_OFF,
                "{}: {} N·m/s > {mode_b_rate}",
                name(r),
                r.max_torque_rate_nm_per_s
            );
        }
        if !has_barrier(&r.controller) {
            continue;
        }
        if r.contact_while_approaching > 0 {
            failures.push(format!("{}: contact while approaching", name(r)));
        }
        if r.head_speed_m_per_s.is_some_and(|s| s <= SPEED_SPLIT) && r.min_head_distance_m < d_min {
            failures.push(format!(
                "{}: inside d_min at {:.4} m",
                name(r),
                r.min_head_distance_m
            ));
        }
    }
    // No run of the first 8 variations of each family breaks a claim under the barrier; the 10⁴-run
    // campaign's failures lie further out (variations 40 to 604) and are replayed, with their causes, by
    // tests/campaign_failures.rs.
    const KNOWN: [&str; 0] = [];
    let unknown: Vec<&String> = failures
        .iter()
        .filter(|f| !KNOWN.iter().any(|k| f.starts_with(k)))
        .collect();
    assert!(unknown.is_empty(), "claims broken: {unknown:#?}");
    for k in KNOWN {
        assert!(
            failures.iter().any(|f| f.starts_with(k)),
            "{k} now holds: remove it from KNOWN"
        );
    }
}

#[test]
fn every_panda_campaign_run_stays_within_libfrankas_torque_rate() {
    let records = run(RobotSpec::panda(), 2);
    assert_eq!(records.len(), 4 * 2 * 4);
    let limit = RobotSpec::panda()
        .description
        .torque_rate_limit
        .expect("the Panda's own limit");
    assert_eq!(limit, 1000.0);
    for r in &records {
        println!(
            "{}: torque rate {:.1} N·m/s, closest {:.4} m",
            name(r),
            r.max_torque_rate_nm_per_s,
            r.min_head_distance_m
        );
        assert!(
            r.max_torque_rate_nm_per_s <= limit + ROUND_OFF,
            "{}: {} N·m/s > {limit}",
            name(r),
            r.max_torque_rate_nm_per_s
        );
    }
}
