//! Mode (b) under an artificially small cycle budget (`tact_qp::QpSettings::budget`): every cycle that
//! would need Clarabel ends at its deadline, each such event is counted once (in the controller's
//! telemetry and by cause in the QP's), and the torque stays within the effort and rate limits, whether
//! it is a finished level's optimum or the fallback. No timing is measured here (solver-bench reports how
//! far past its budget a cycle returns); a budget of 10⁻⁹ of the period is spent before any solve can
//! start, whatever the machine's load.

use nalgebra::{DVector, Vector3};
use tact::control::{Instrumented, InstrumentedController};
use tact_control::prioritized::PrioritizedParams;
use tact_control::{ControllerParams, CycleInput, CycleOutcome, HeadPose, HeadSample, Prioritized};
use tact_qp::{DeadlineCause, FallbackKind, LevelSolverKind, QpController, Resolution};
use tact_robot::{RobotData, crba, kinematics, rnea};
use tact_skill::Task;

const DT: f64 = 1e-3;

#[test]
fn every_deadline_event_is_caught_counted_and_within_limits() {
    let robot = tact_testkit::wam();
    let skill = tact_testkit::skill(Task::Tray, 6, 1);
    let q0 = tact_sim::run::TaskSetup::from_skill(robot.clone(), Task::Tray, skill.clone())
        .unwrap()
        .q_start;
    let params = ControllerParams {
        orientation_damping: 0.2,
        ..tact_testkit::wam_params()
    };
    let (active_set, clarabel) = (LevelSolverKind::ActiveSet, LevelSolverKind::Clarabel);
    for (res, solver) in [
        (Resolution::Strict, clarabel),
        (Resolution::Weighted, clarabel),
        (Resolution::Strict, active_set),
        (Resolution::Weighted, active_set),
    ] {
        let mut pp = PrioritizedParams {
            barrier: true,
            ..PrioritizedParams::default()
        };
        pp.qp.resolution = res;
        pp.qp.budget = Some(1e-9);
        // A finite wall-clock limit turns the budget on; no solve runs long enough to meet this one.
        pp.qp.solver.time_limit = 1.0;
        let mut c = Prioritized::new(robot.clone(), skill.clone(), params.clone(), pp).unwrap();
        c.qp_mut().set_level_solver(solver);
        // The same QP without a budget, on the same QP input: which cycles needed Clarabel.
        let mut settings = c.qp().settings().clone();
        settings.budget = None;
        let mut shadow = QpController::new(c.qp().problem().clone(), settings).unwrap();
        let problem = c.qp().problem().clone();
        let mut data = RobotData::new(&robot);
        let (mut q, mut qd) = (q0.clone(), vec![0.0; 7]);
        kinematics::forward_kinematics(&robot, &mut data, &q);
        let wrist = data.link_in_world(5).translation.vector;
        let outward = Vector3::new(wrist.x, wrist.y, 0.0).normalize();
        let (mut events, mut fell_back, mut needed) = (0u64, 0u64, 0u64);
        let mut answers = [0u64; 4];
        let mut prev: Option<Vec<f64>> = None;
        for k in 0..3000 {
            let time = k as f64 * DT;
            // A user walks towards the wrist (see tests/prioritized_alloc.rs): the safety level, the
            // barrier and the solver all have work.
            let head = wrist + (0.9 - (0.4 * time).min(0.7)) * outward;
            let sample = (k % 33 == 0)
                .then(|| HeadSample::new(time, HeadPose::looking_along(head, &outward)));
            let input = CycleInput {
                time,
                q: &q,
                qd: &qd,
                head: sample,
            };
            let tau = c.cycle(&input).to_vec();
            let qt = c.qp().telemetry();
            // No solve ran past the budget: each was refused before it started.
            assert_eq!(qt.solver_calls, 0, "{res:?} cycle {k}");
            let t = c.telemetry();
            assert_eq!(t.deadline, qt.deadline, "{res:?} cycle {k}");
            if let (LevelSolverKind::Clarabel, Some(p)) = (solver, &prev) {
                // With the fast paths off every active level is a Clarabel problem: the cycle ends at
                // its deadline exactly when the unbudgeted QP solves anything. (The input as the cycle
                // used it: the controller has already moved τ_prev on to this cycle's torque.)
                let mut used = c.qp_input().clone();
                used.tau_prev.copy_from_slice(p);
                shadow.solve(&used);
                let solved = shadow.telemetry().solver_calls > 0;
                needed += u64::from(solved);
                assert_eq!(qt.deadline.is_some(), solved, "{res:?} cycle {k}");
            }
            if let Some(e) = qt.deadline {
                events += 1;
                assert!(matches!(e.cause, DeadlineCause::BeforeSolve(_)), "{e:?}");
                match e.answer {
                    None => {
                        fell_back += 1;
                        assert_eq!(t.outcome, CycleOutcome::Fallback(FallbackKind::Deadline));
                    }
                    Some(level) => {
                        answers[level.index()] += 1;
                        assert_eq!(t.outcome, CycleOutcome::Solved);
                    }
                }
            } else {
                assert!(
                    !t.outcome.is_fallback(),
                    "{res:?} cycle {k}: {:?}",
                    t.outcome
                );
            }
            // Within the effort limits, and the rate limit from the last command.
            for i in 0..7 {
                assert!(tau[i].is_finite());
                assert!(
                    tau[i] >= problem.tau_min[i] - 1e-9 && tau[i] <= problem.tau_max[i] + 1e-9,
                    "{res:?} cycle {k}: joint {i} torque {} outside its effort limit",
                    tau[i]
                );
                if let Some(p) = &prev {
                    assert!(
                        (tau[i] - p[i]).abs() <= problem.dtau_max(i) + 1e-9,
                        "{res:?} cycle {k}: joint {i} torque step {} over {}",
                        tau[i] - p[i],
                        problem.dtau_max(i)
                    );
                }
            }
            prev = Some(tau.clone());
            // The plant: the controller's own model.
            let m = crba::mass_matrix(&robot, &mut data, &q).clone();
            let h = rnea::bias_forces(&robot, &mut data, &q, &qd).clone();
            let qdd = m
                .cholesky()
                .unwrap()
                .solve(&(DVector::from_column_slice(&tau) - h));
            for i in 0..7 {
                qd[i] += qdd[i] * DT;
                q[i] += qd[i] * DT;
            }
        }
        let qt = c.qp().telemetry();
        println!(
            "{res:?}, {solver:?}: {events} deadline events ({needed} cycles needed Clarabel), \
             answers by level {answers:?}, {fell_back} fallbacks"
        );
        if solver == clarabel {
            assert!(events > 100, "{res:?}: the run must reach the deadline");
        }
        assert_eq!(c.telemetry().deadline_events, events);
        assert_eq!(qt.deadline_events.total(), events);
        assert_eq!(qt.fallbacks.deadline, fell_back);
        assert_eq!(c.telemetry().fallbacks, fell_back);
        if solver == clarabel {
            // (The first cycle is not compared.)
            assert!(
                events >= needed && events <= needed + 1,
                "{events} {needed}"
            );
        }
    }
}
