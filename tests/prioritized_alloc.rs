//! A whole mode (b) control step (`Prioritized::step`: front end, mode (a)'s fallback torque, the QP's
//! input, the prioritised QPs) allocates nothing in the project's own code: every cycle's count of heap
//! allocations equals its number of Clarabel solves (from the telemetry) times what Clarabel itself is
//! measured to allocate per solve. Strict and weighted, with the active-set cascade (the controller as
//! it runs: a solver call is rare) and with Clarabel on every level (`LevelSolverKind::Clarabel`).

use nalgebra::{DVector, Vector3};
use tact::control::{Instrumented, InstrumentedController};
use tact_alloc_count::{CountingAllocator, count_allocations};
use tact_control::prioritized::PrioritizedParams;
use tact_control::{ControllerParams, CycleInput, HeadPose, HeadSample, Prioritized};
use tact_qp::{
    CycleInput as QpInput, LevelSolverKind, QpController, QpProblem, QpSettings, Resolution,
};
use tact_robot::{RobotData, crba, kinematics, rnea};
use tact_skill::Task;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

const DT: f64 = 1e-3;

/// Allocations per Clarabel solve, measured on a bare `tact_qp::QpController` with Clarabel on every
/// level, the robot's settings and a conflicting input.
fn clarabel_per_solve() -> u64 {
    // Complete solves only, whatever the machine's load: no cycle budget here.
    let settings = QpSettings {
        level_solver: LevelSolverKind::Clarabel,
        budget: None,
        ..PrioritizedParams::default().qp
    };
    let mut problem = QpProblem::new(7, 6);
    for i in 0..7 {
        problem.tau_min[i] = -20.0;
        problem.tau_max[i] = 20.0;
        problem.tau_rate_max[i] = 1.0 / problem.dt;
        problem.q_min[i] = -2.0;
        problem.q_max[i] = 2.0;
        problem.qdot_max[i] = 1.0;
    }
    let mut c = QpController::new(problem, settings).unwrap();
    let mut inp = QpInput::new(7, 6);
    for i in 0..7 {
        inp.mass[(i, i)] = 0.5 + 0.1 * i as f64;
        for j in 0..6 {
            inp.task.jacobian[(j, i)] = ((i * 7 + j) as f64).sin();
        }
        inp.safety.jacobian[(i % 3, i)] = 0.4;
    }
    inp.task.acc_des.fill(2.0);
    inp.safety
        .acc_des
        .copy_from(&DVector::from_column_slice(&[3.0, 0.0, 0.0]));
    inp.safety.activity = 0.8;
    c.solve(&inp);
    let mut total = (0, 0);
    for _ in 0..20 {
        let (allocs, calls) = count_allocations(|| {
            c.solve(&inp);
            u64::from(c.telemetry().solver_calls)
        });
        assert!(calls > 0);
        total = (total.0 + allocs, total.1 + calls);
    }
    assert_eq!(total.0 % total.1, 0, "{total:?}");
    total.0 / total.1
}

#[test]
fn a_mode_b_step_allocates_nothing_beyond_clarabel() {
    let per_solve = clarabel_per_solve();
    println!("Clarabel allocates {per_solve} heap block(s) per solve");
    let robot = tact_testkit::wam();
    let skill = tact_testkit::skill(Task::Tray, 6, 1);
    let setup =
        tact_sim::run::TaskSetup::from_skill(robot.clone(), Task::Tray, skill.clone()).unwrap();
    let (q0, tool_link) = (setup.q_start.clone(), setup.tool_link);
    // The bare model's light wrist: see tests/prioritized.rs.
    let params = ControllerParams {
        orientation_damping: 0.2,
        ..tact_testkit::wam_params()
    };
    // The deadline path too: a budget spent before any solve (1e-9 of the period) and one that
    // stops solves (30 µs); a budget needs a finite wall-clock limit, here one no solve reaches.
    // The last two walk at 1.6 m/s, which sets off the protective reaction (retreat, then hold).
    let (active_set, clarabel) = (LevelSolverKind::ActiveSet, LevelSolverKind::Clarabel);
    let mut all_table_cycles = 0;
    for (res, solver, budget, speed) in [
        (Resolution::Strict, active_set, None, 0.4),
        (Resolution::Weighted, active_set, None, 0.4),
        (Resolution::Strict, clarabel, None, 0.4),
        (Resolution::Weighted, clarabel, None, 0.4),
        (Resolution::Strict, clarabel, Some(1e-9), 0.4),
        (Resolution::Weighted, clarabel, Some(1e-9), 0.4),
        (Resolution::Strict, clarabel, Some(0.03), 0.4),
        (Resolution::Weighted, active_set, Some(0.03), 0.4),
        (Resolution::Strict, active_set, None, 1.6),
        (Resolution::Weighted, clarabel, None, 1.6),
    ] {
        let mut pp = PrioritizedParams {
            barrier: true,
            ..PrioritizedParams::default()
        };
        // A table 1 cm under the tray's lowest corner at the start, so that the corners' rows have work.
        let corners = tact_sim::scene::TaskObject::Tray.bottom_corners_in_tool();
        let mut start = RobotData::new(&robot);
        kinematics::forward_kinematics(&robot, &mut start, &q0);
        let tool_in_world = *start.link_in_world(tool_link);
        let lowest = corners
            .iter()
            .map(|c| (tool_in_world * nalgebra::Point3::from(*c)).z)
            .fold(f64::INFINITY, f64::min);
        let tool = tool_in_world.translation.vector;
        pp.protective.table = Some(tact_control::TableTop {
            centre: [tool.x, tool.y, lowest - 0.01],
            half_extents: [1.0, 1.0],
        });
        pp.object_points_in_tool = corners;
        pp.qp.resolution = res;
        pp.qp.budget = budget;
        pp.qp.solver.time_limit = if budget.is_some() { 1.0 } else { f64::INFINITY };
        let mut c = Prioritized::new(robot.clone(), skill.clone(), params.clone(), pp).unwrap();
        // With Clarabel as the primary solver every active level reaches it.
        c.qp_mut().set_level_solver(solver);
        let mut data = RobotData::new(&robot);
        let (mut q, mut qd) = (q0.clone(), vec![0.0; 7]);
        kinematics::forward_kinematics(&robot, &mut data, &q);
        let wrist = data.link_in_world(5).translation.vector;
        let outward = Vector3::new(wrist.x, wrist.y, 0.0).normalize();
        let (mut steps, mut solves, mut allocs, mut table_cycles) = (0u64, 0u64, 0u64, 0u64);
        let mut checksum = 0.0;
        for k in 0..3000 {
            let time = k as f64 * DT;
            // A user walks at `speed` (m/s), backwards, towards the wrist's start position (30 Hz
            // samples), so that the safety level, the barrier and the solver all have work.
            let head = wrist + (0.9 - (speed * time).min(0.7)) * outward;
            let sample = (k % 33 == 0)
                .then(|| HeadSample::new(time, HeadPose::looking_along(head, &outward)));
            let input = CycleInput {
                time,
                q: &q,
                qd: &qd,
                head: sample,
            };
            let (made, tau) = count_allocations(|| c.cycle(&input).to_vec().into_boxed_slice());
            // The boxed copy of the torque is the test's own allocation.
            let made = made - 1;
            let calls = u64::from(c.qp().telemetry().solver_calls);
            if k >= 100 {
                // (The first cycles are warm-up: nothing is allocated there either, but they are left
                // out of the count so that a lazily initialised global of a dependency could not count.)
                if c.telemetry().deadline.is_some() {
                    // A solve the deadline stops at its first check ends before Clarabel allocates
                    // its timer map: at most Clarabel's count.
                    assert!(
                        made <= calls * per_solve,
                        "{res:?} cycle {k}: {made} allocations, {calls} solves"
                    );
                } else {
                    assert_eq!(
                        made,
                        calls * per_solve,
                        "{res:?} cycle {k}: {made} allocations, {calls} solves"
                    );
                }
                steps += 1;
                solves += calls;
                allocs += made;
            }
            checksum += tau[1];
            let links = c.params().barrier_links;
            table_cycles += u64::from(
                c.qp_input().barrier.points[links..]
                    .iter()
                    .any(|p| p.enabled),
            );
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
        assert!(checksum.is_finite());
        println!("{res:?} at {speed} m/s: the table's rows had work in {table_cycles} cycles");
        all_table_cycles += table_cycles;
        let events = c.telemetry().deadline_events;
        let reactions = c.telemetry().protective_reactions;
        if speed > 1.0 {
            assert!(
                reactions >= 1,
                "{res:?}: the protective reaction never fired"
            );
        }
        if budget == Some(1e-9) {
            assert!(
                events > 100,
                "{res:?}: the run must reach the deadline ({events} events)"
            );
            assert_eq!(solves, 0);
        } else if budget.is_none() && solver == clarabel {
            assert!(
                solves > 1000,
                "{res:?}: the run must exercise the solver ({solves} solves)"
            );
        }
        println!(
            "{res:?}, {solver:?}, budget {budget:?}, head at {speed} m/s: {steps} steps, {solves} Clarabel \
             solves, {events} deadline events, {reactions} protective reaction(s), {allocs} allocations = solves × \
             {per_solve}; the project's own code: 0"
        );
        if budget.is_some() {
            assert!(allocs <= solves * per_solve);
        } else {
            assert_eq!(allocs, solves * per_solve);
        }
    }
    // The counted cycles include ones with the carried object's rows against the table.
    assert!(all_table_cycles > 0, "the table's rows never had work");
}
