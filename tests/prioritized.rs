//! Mode (b) on the robot (`Prioritized`, strict and weighted) on the WAM model: consistency with mode (a),
//! torque and rate limits on random states, a kinematic closed loop with a user walking into the arm,
//! and injected faults. The closed loops here integrate the controller's own model (q̈ = M⁻¹(τ − h),
//! semi-implicit Euler at 1 kHz, the discretisation the QP's next-step rows assume).
#![allow(clippy::needless_range_loop)]
use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Point3, UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use tact::control::{Instrumented, InstrumentedController};
use tact_control::prioritized::{PrioritizedParams, TaskTarget};
use tact_control::{
    Controller, ControllerParams, CycleInput, CycleOutcome, HeadPose, HeadSample, InputFault,
    Prioritized, Superposition,
};
use tact_qp::{FallbackKind, FaultInjection, LevelStatus, Outcome, Resolution};
use tact_risk::NeverSeenPolicy;
use tact_robot::{RobotData, RobotModel, crba, jacobian, kinematics, rnea};
use tact_skill::{SkillModel, Task};

const DT: f64 = 1e-3;

fn robot() -> Arc<RobotModel> {
    tact_testkit::wam()
}

fn skill(task: Task) -> Arc<SkillModel> {
    tact_testkit::paper_skill(task, 1)
}

/// `params` with each joint's torque allowed to change by its whole effort per millisecond (the
/// strongest joint's effort × 1000 /s, shared in proportion to the efforts).
fn full_rate(mut params: ControllerParams) -> ControllerParams {
    let strongest = robot()
        .limits()
        .iter()
        .map(|l| l.effort)
        .fold(0.0, f64::max);
    params.torque_rate_limit = Some(strongest * 1e3);
    params
}

/// The task's start configuration, as the simulator places it (tact-sim's `TaskSetup`).
fn start(robot: &Arc<RobotModel>, skill: &Arc<SkillModel>, task: Task) -> Vec<f64> {
    tact_sim::run::TaskSetup::from_skill(Arc::clone(robot), task, Arc::clone(skill))
        .unwrap()
        .q_start
}

/// Mode (b)'s defaults, with only Clarabel's iteration limit (a wall-clock limit would make the outcome
/// depend on how loaded the test machine is; the timeout path has its own test).
fn mode_b(res: Resolution) -> PrioritizedParams {
    let mut p = PrioritizedParams::default();
    p.qp.resolution = res;
    p.qp.solver.time_limit = f64::INFINITY;
    p
}

/// The shared parameters for the closed loops on the bare model: the WAM's wrist roll (J7) has 0.38 g·m²
/// without the tray that the simulated scene carries, and the default orientation damping of 1 N·m·s/rad
/// would be a 2600/s pole there, beyond what a 1 kHz loop integrates (mode (a) itself chatters); 0.2
/// N·m·s/rad keeps it at 530/s.
fn params() -> ControllerParams {
    ControllerParams {
        orientation_damping: 0.2,
        ..tact_testkit::wam_params()
    }
}

fn no_user_params() -> ControllerParams {
    let mut p = params();
    p.monitor.tracker.never_seen = NeverSeenPolicy::NoUser;
    p
}

/// M(q) and h(q, q̇) of the model.
fn dynamics(
    robot: &RobotModel,
    data: &mut RobotData,
    q: &[f64],
    qd: &[f64],
) -> (DMatrix<f64>, DVector<f64>) {
    let m = crba::mass_matrix(robot, data, q).clone();
    let h = rnea::bias_forces(robot, data, q, qd).clone();
    (m, h)
}

/// The tool's acceleration (linear, angular) under τ: J_T M⁻¹(τ − h) + J̇_T q̇.
fn tool_acceleration(robot: &RobotModel, q: &[f64], qd: &[f64], tau: &[f64]) -> [f64; 6] {
    let mut data = RobotData::new(robot);
    let (m, h) = dynamics(robot, &mut data, q, qd);
    let qdd = m
        .cholesky()
        .unwrap()
        .solve(&(DVector::from_column_slice(tau) - h));
    kinematics::forward_velocities(robot, &mut data, q, qd);
    let tool = robot.link_index(tact_robot::wam::TOOL_LINK).unwrap();
    let mut j = DMatrix::zeros(6, robot.dof_count());
    jacobian::jacobian_at_point(robot, &data, tool, &Point3::origin(), &mut j);
    let (bl, ba) = jacobian::point_bias_acceleration(&data, tool, &Point3::origin());
    let a = j * qdd;
    [
        a[0] + bl.x,
        a[1] + bl.y,
        a[2] + bl.z,
        a[3] + ba.x,
        a[4] + ba.y,
        a[5] + ba.z,
    ]
}

/// The plant: the controller's own model, integrated semi-implicitly.
struct Plant {
    robot: Arc<RobotModel>,
    data: RobotData,
    q: Vec<f64>,
    qd: Vec<f64>,
}

impl Plant {
    fn new(robot: &Arc<RobotModel>, q: Vec<f64>) -> Self {
        let n = q.len();
        Self {
            robot: Arc::clone(robot),
            data: RobotData::new(robot),
            q,
            qd: vec![0.0; n],
        }
    }

    fn step(&mut self, tau: &[f64]) {
        let (m, h) = dynamics(&self.robot, &mut self.data, &self.q, &self.qd);
        let qdd = m
            .cholesky()
            .unwrap()
            .solve(&(DVector::from_column_slice(tau) - h));
        for i in 0..self.q.len() {
            self.qd[i] += qdd[i] * DT;
            self.q[i] += self.qd[i] * DT;
        }
    }

    /// Distance from a point to the robot's geometry inflated by `margin`.
    fn distance(&mut self, p: &Vector3<f64>, margin: f64) -> f64 {
        kinematics::forward_kinematics(&self.robot, &mut self.data, &self.q);
        tact_robot::collision::closest_point(&self.robot, &mut self.data, &Point3::from(*p), margin)
            .map_or(f64::INFINITY, |c| c.distance)
    }
}

/// No inequality (limit, barrier, one-sided safety row) shaped the torque: it is the closed-form optimum
/// of the levels without inequalities (telemetry).
fn free_cycle(c: &Prioritized) -> bool {
    let t = c.qp().telemetry();
    t.outcome == Outcome::Optimal && t.unconstrained
}

/// States (time, q, q̇) of the tray task's kinematic closed loop under strict mode (b), every `every`
/// cycles, no user.
fn tray_trajectory(every: usize) -> Vec<(f64, Vec<f64>, Vec<f64>)> {
    let robot = robot();
    let skill = skill(Task::Tray);
    let q0 = start(&robot, &skill, Task::Tray);
    let mut b = Prioritized::new(
        robot.clone(),
        skill.clone(),
        no_user_params(),
        mode_b(Resolution::Strict),
    )
    .unwrap();
    let mut plant = Plant::new(&robot, q0);
    let steps = ((skill.mean_samples() * skill.dt() + 0.5) / DT) as usize;
    let mut out = Vec::new();
    for k in 0..steps {
        let time = k as f64 * DT;
        let (q, qd) = (plant.q.clone(), plant.qd.clone());
        if k % every == 0 {
            out.push((time, q.clone(), qd.clone()));
        }
        let tau = b
            .cycle(&CycleInput {
                time,
                q: &q,
                qd: &qd,
                head: None,
            })
            .to_vec();
        plant.step(&tau);
    }
    out
}

/// Consistency with mode (a) (issue 5): with no user and no active limit, the tool's acceleration under
/// mode (b) equals the one mode (a) realises. Random states: the states of the tray task's closed loop
/// (3464 cycles), each perturbed at random (q by up to ±0.01 rad, q̇ by up to ±0.05 rad/s per joint;
/// the bare model's wrist is so light that larger orientation errors ask accelerations beyond its speed
/// dampers), fed in time order, with the rate limit at 100 % of the effort (consecutive perturbed states
/// ask torques that jump). A state where a limit binds (telemetry: a solver call or a level-1
/// violation; mode (a) saturating; in the middle of the transport the speed limits bind) is left out and
/// counted. Stated tolerances, relative to 1 + |a| (largest component): strict 1e-9 (the closed form is
/// exact; measured 1.5e-14); weighted, which trades the task against the posture with weight 10⁻², a
/// median of 5 % and at most 50 % (measured 2.0 % and 35 %, the worst where the wrist's light
/// rotations meet a large posture error).
#[test]
fn tool_acceleration_matches_mode_a_on_random_states() {
    let robot = robot();
    let skill = skill(Task::Tray);
    let states = tray_trajectory(1);
    for res in [Resolution::Strict, Resolution::Weighted] {
        let pp = mode_b(res);
        let mut b = Prioritized::new(
            robot.clone(),
            skill.clone(),
            full_rate(no_user_params()),
            pp,
        )
        .unwrap();
        let mut a = Superposition::new(robot.clone(), skill.clone(), no_user_params()).unwrap();
        let mut rng = StdRng::seed_from_u64(11);
        let (mut worst_lin, mut worst_ang, mut worst_rel): (f64, f64, f64) = (0.0, 0.0, 0.0);
        let (mut compared, mut skipped) = (0, 0);
        let mut rels = Vec::new();
        for (time, q0, qd0) in &states {
            let q: Vec<f64> = q0
                .iter()
                .map(|v| v + 0.01 * (2.0 * rng.random::<f64>() - 1.0))
                .collect();
            let qd: Vec<f64> = qd0
                .iter()
                .map(|v| v + 0.05 * (2.0 * rng.random::<f64>() - 1.0))
                .collect();
            let input = CycleInput {
                time: *time,
                q: &q,
                qd: &qd,
                head: None,
            };
            let ta = a.cycle(&input).to_vec();
            let tb = b.cycle(&input).to_vec();
            if !free_cycle(&b) || a.telemetry().saturated_joints > 0 {
                skipped += 1;
                continue;
            }
            compared += 1;
            let (xa, xb) = (
                tool_acceleration(&robot, &q, &qd, &ta),
                tool_acceleration(&robot, &q, &qd, &tb),
            );
            let scale = 1.0 + xa.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let mut rel: f64 = 0.0;
            for i in 0..6 {
                let d = (xa[i] - xb[i]).abs();
                if i < 3 {
                    worst_lin = worst_lin.max(d);
                } else {
                    worst_ang = worst_ang.max(d);
                }
                rel = rel.max(d / scale);
            }
            worst_rel = worst_rel.max(rel);
            rels.push(rel);
        }
        rels.sort_by(f64::total_cmp);
        let median = rels[rels.len() / 2];
        println!(
            "{res:?}: tool acceleration mode (b) − mode (a) over {compared} free random states ({skipped} with a \
             limit active left out): linear {worst_lin:.2e} m/s², angular {worst_ang:.2e} rad/s², relative \
             {worst_rel:.2e} (median {median:.2e})"
        );
        assert!(compared > 1500, "{res:?}: {compared} states compared");
        match res {
            Resolution::Strict => assert!(worst_rel <= 1e-9, "{worst_rel}"),
            Resolution::Weighted => {
                assert!(worst_rel <= 0.5 && median <= 0.05, "{worst_rel} {median}")
            }
        }
    }
}

/// The same in closed loop: the tray task in the kinematic closed loop under strict mode (b), with mode (a)
/// evaluated at every cycle's state. In the cycles with no active limit (most of the movement: the WAM's
/// speed limits bind in the middle of the transport, where mode (b) must carry the tray slower than mode
/// (a) would), the tool accelerations agree to 1e-9 (relative to 1 + |a|); the movement ends within 2 cm
/// of the goal.
#[test]
fn tool_acceleration_matches_mode_a_in_closed_loop() {
    let robot = robot();
    let skill = skill(Task::Tray);
    let q0 = start(&robot, &skill, Task::Tray);
    let mut b = Prioritized::new(
        robot.clone(),
        skill.clone(),
        no_user_params(),
        mode_b(Resolution::Strict),
    )
    .unwrap();
    let mut a = Superposition::new(robot.clone(), skill.clone(), no_user_params()).unwrap();
    let mut plant = Plant::new(&robot, q0);
    let duration = skill.mean_samples() * skill.dt();
    let steps = ((duration + 0.5) / DT) as usize;
    let (mut worst, mut free, mut limited) = (0.0f64, 0usize, 0usize);
    for k in 0..steps {
        let (q, qd) = (plant.q.clone(), plant.qd.clone());
        let input = CycleInput {
            time: k as f64 * DT,
            q: &q,
            qd: &qd,
            head: None,
        };
        let ta = a.cycle(&input).to_vec();
        let tb = b.cycle(&input).to_vec();
        assert!(matches!(b.qp().telemetry().outcome, Outcome::Optimal));
        if free_cycle(&b) && a.telemetry().saturated_joints == 0 {
            free += 1;
            let (xa, xb) = (
                tool_acceleration(&robot, &q, &qd, &ta),
                tool_acceleration(&robot, &q, &qd, &tb),
            );
            let scale = 1.0 + xa.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..6 {
                worst = worst.max((xa[i] - xb[i]).abs() / scale);
            }
        } else {
            limited += 1;
        }
        plant.step(&tb);
    }
    let last = skill.attractor(skill.states() - 1);
    let tool = b.telemetry().tool_position;
    let err =
        ((tool[0] - last[0]).powi(2) + (tool[1] - last[1]).powi(2) + (tool[2] - last[2]).powi(2))
            .sqrt();
    println!(
        "closed loop: {free} free cycles, worst relative tool-acceleration difference {worst:.2e}; \
         {limited} cycles with a limit active; final error {:.1} mm",
        err * 1e3
    );
    assert!(free > steps / 2, "{free} of {steps}");
    assert!(worst <= 1e-9, "{worst}");
    assert!(err < 0.02, "{err}");
}

/// With the exact-x̂̈ option the task is the stiff one: the tool's acceleration is x̂̈ itself (to 1e-9).
#[test]
fn exact_acceleration_option_tracks_the_reproduction() {
    let robot = robot();
    let skill = skill(Task::Tray);
    let q0 = start(&robot, &skill, Task::Tray);
    let pp = PrioritizedParams {
        task_target: TaskTarget::Acceleration,
        ..mode_b(Resolution::Strict)
    };
    let mut b = Prioritized::new(
        robot.clone(),
        skill.clone(),
        full_rate(no_user_params()),
        pp,
    )
    .unwrap();
    let qd = vec![0.0; 7];
    let tau = b
        .cycle(&CycleInput {
            time: 0.0,
            q: &q0,
            qd: &qd,
            head: None,
        })
        .to_vec();
    assert!(free_cycle(&b));
    let x = tool_acceleration(&robot, &q0, &qd, &tau);
    let want = b.front().task().desired_acceleration();
    for i in 0..3 {
        assert!(
            (x[i] - want[i]).abs() < 1e-9 * (1.0 + want.amax()),
            "{x:?} vs {want:?}"
        );
    }
}

fn effort(robot: &RobotModel) -> Vec<f64> {
    robot.limits().iter().map(|l| l.effort).collect()
}

/// Torque and rate limits (issue 5): on 10⁴ random robot states per resolution, fed as consecutive cycles
/// (so the torque each asks jumps, and the 5 %-of-effort-per-cycle rate limit binds in most cycles), with
/// a head near the arm in most of them and the barrier on in half, every torque lies within the effort
/// limits and within 5 % of each effort limit of the previous cycle's torque (exactly: the QP's answer is
/// clamped onto the exact box after the solver's tolerance, and the fallback torque is saturated and
/// rate-limited).
#[test]
fn torque_and_rate_limits_hold_on_random_states() {
    let robot = robot();
    let skill = skill(Task::Tray);
    let n = robot.dof_count();
    let eff = effort(&robot);
    for res in [Resolution::Strict, Resolution::Weighted] {
        let mut runs = Vec::new();
        for barrier in [false, true] {
            let pp = PrioritizedParams {
                barrier,
                ..mode_b(res)
            };
            runs.push(Prioritized::new(robot.clone(), skill.clone(), params(), pp).unwrap());
        }
        let mut rng = StdRng::seed_from_u64(7);
        let (mut box_v, mut rate_v): (f64, f64) = (0.0, 0.0);
        let (mut at_rate, mut solves, mut fallbacks) = (0usize, 0u64, 0u64);
        for (r, c) in runs.iter_mut().enumerate() {
            let mut prev: Option<Vec<f64>> = None;
            for k in 0..5000 {
                let mut q = vec![0.0; n];
                let mut qd = vec![0.0; n];
                for (i, l) in robot.limits().iter().enumerate() {
                    let span = l.position_upper - l.position_lower;
                    q[i] = l.position_lower + span * rng.random::<f64>();
                    qd[i] = l.velocity * 0.9 * (2.0 * rng.random::<f64>() - 1.0);
                }
                let time = k as f64 * DT;
                let head = (rng.random::<f64>() < 0.8).then(|| {
                    let p = Vector3::new(
                        0.2 + 0.6 * rng.random::<f64>(),
                        -0.6 + 1.2 * rng.random::<f64>(),
                        0.1 + 0.9 * rng.random::<f64>(),
                    );
                    let gaze = Vector3::new(
                        rng.random::<f64>() - 0.5,
                        rng.random::<f64>() - 0.5,
                        rng.random::<f64>() - 0.5,
                    );
                    HeadSample::new(time, HeadPose::looking_along(p, &gaze))
                });
                let tau = c
                    .cycle(&CycleInput {
                        time,
                        q: &q,
                        qd: &qd,
                        head,
                    })
                    .to_vec();
                let t = c.qp().telemetry();
                solves += u64::from(t.solver_calls);
                assert!(tau.iter().all(|v| v.is_finite()));
                for i in 0..n {
                    box_v = box_v.max(tau[i].abs() - eff[i]);
                    if let Some(p) = &prev {
                        let d = (tau[i] - p[i]).abs() - 0.05 * eff[i];
                        rate_v = rate_v.max(d);
                        if d > -1e-5 * 0.05 * eff[i] {
                            at_rate += 1;
                        }
                    }
                }
                prev = Some(tau);
            }
            fallbacks += c.qp().telemetry().fallbacks.total();
            println!(
                "{res:?} barrier {}: fallbacks {:?}",
                r == 1,
                c.qp().telemetry().fallbacks
            );
            let _ = r;
        }
        println!(
            "{res:?}: 10⁴ states: torque limit excess {box_v:.2e} N·m, rate limit excess {rate_v:.2e} N·m, \
             {at_rate} joint-cycles at the rate limit, {solves} Clarabel solves, {fallbacks} fallbacks"
        );
        assert!(box_v <= 1e-12, "{res:?}: torque {box_v}");
        assert!(rate_v <= 1e-9, "{res:?}: rate {rate_v}");
        assert!(at_rate > 10_000, "the rate limit must bind in these states");
    }
}

/// Kinematic closed loop (issue 5): while the tray task runs, a user walks straight at the arm at
/// 0.5 m/s, backwards (looking away from it, the riskiest gaze): from 0.8 m outside the point where the
/// forearm is at t = 1.2 s without a user, aiming to arrive there at that time, and stops there. Head
/// poses reach the controller as a 30 Hz motion capture delivers them (20 ms late). Strict and weighted,
/// barrier on (d_min = 0.15 m on the distance to the geometry inflated by the collision margin, the d of
/// the risk indicator): the joint position and speed limits hold at every cycle, and the distance never
/// drops below d_min. Level 1 stays feasible (its minimal violation at the solver's tolerance, ≤ 1e-8)
/// in every cycle but ones in which a sample arrives: there the predicted head moves by the filter's
/// innovation at once, the barrier's h steps with it, and so does its demand (a claim that does not
/// hold in every cycle: in the weighted run, one cycle, the sample after the head stopped bringing the
/// predicted head 1 cm nearer while joint 2 is at its speed limit). With
/// `PredictorSettings::sigma_over_frame = false` σ_p falls at every arrival by more than such an
/// innovation, and h rises there.
#[test]
fn user_walking_into_the_arm_keeps_joint_limits_and_distance() {
    let robot = robot();
    let skill = skill(Task::Tray);
    let q0 = start(&robot, &skill, Task::Tray);
    let margin = tact_testkit::wam_params().collision_margin;
    // Where the forearm (between the elbow and the wrist) is at t = 1.2 s without a user.
    let (t_meet, speed, run_up) = (1.2, 0.5, 0.8);
    let traj = tray_trajectory(1);
    let (_, q_meet, _) = &traj[(t_meet / DT) as usize];
    let mut probe = Plant::new(&robot, q_meet.clone());
    kinematics::forward_kinematics(&robot, &mut probe.data, q_meet);
    let target = 0.5
        * (probe.data.link_in_world(4).translation.vector
            + probe.data.link_in_world(5).translation.vector);
    let outward = Vector3::new(target.x, target.y, 0.0).normalize();
    let from = target + run_up * outward;
    let t_start = t_meet - run_up / speed;
    for res in [Resolution::Strict, Resolution::Weighted] {
        let pp = PrioritizedParams {
            barrier: true,
            ..mode_b(res)
        };
        let d_min = pp.barrier_distance;
        let mut c = Prioritized::new(robot.clone(), skill.clone(), params(), pp).unwrap();
        let mut plant = Plant::new(&robot, q0.clone());
        let (mut min_d, mut pos_v, mut vel_v): (f64, f64, f64) = (f64::INFINITY, 0.0, 0.0);
        let (mut close, mut next_capture) = (0usize, 0.0);
        // Cycles in which level 1 was infeasible: the time, whether a sample arrived, the violation.
        let mut infeasible: Vec<(f64, bool, f64)> = Vec::new();
        let mut in_flight: Vec<(f64, HeadSample)> = Vec::new();
        for k in 0..4000 {
            let time = k as f64 * DT;
            let walked = (speed * (time - t_start)).clamp(0.0, run_up);
            let head = from - walked * outward;
            let pose = HeadPose::looking_along(head, &outward);
            if time + 1e-12 >= next_capture {
                in_flight.push((time + 0.02, HeadSample::new(time, pose)));
                next_capture += 1.0 / 30.0;
            }
            let sample = in_flight
                .iter()
                .position(|(at, _)| *at <= time + 1e-12)
                .map(|i| in_flight.remove(i).1);
            let arrived = sample.is_some();
            let (q, qd) = (plant.q.clone(), plant.qd.clone());
            let tau = c
                .cycle(&CycleInput {
                    time,
                    q: &q,
                    qd: &qd,
                    head: sample,
                })
                .to_vec();
            let t = c.qp().telemetry();
            assert_eq!(
                t.outcome,
                Outcome::Optimal,
                "{res:?} at {time}: {:?}",
                t.levels
            );
            if t.hard_violation > 1e-8 {
                infeasible.push((time, arrived, t.hard_violation));
            }
            plant.step(&tau);
            for (i, l) in robot.limits().iter().enumerate() {
                pos_v = pos_v
                    .max(plant.q[i] - l.position_upper)
                    .max(l.position_lower - plant.q[i]);
                vel_v = vel_v.max(plant.qd[i].abs() - l.velocity);
            }
            let d = plant.distance(&head, margin);
            if d < 0.25 {
                close += 1;
            }
            min_d = min_d.min(d);
        }
        let mut free_d = f64::INFINITY;
        for (time, q, _) in &traj {
            let walked = (speed * (time - t_start)).clamp(0.0, run_up);
            let mut p = Plant::new(&robot, q.clone());
            free_d = free_d.min(p.distance(&(from - walked * outward), margin));
        }
        println!(
            "{res:?}: user walking into the arm: min distance {min_d:.3} m (d_min {d_min}; {free_d:.3} m without \
             the user's effect on the arm), joint position excess {pos_v:.2e} rad, speed excess {vel_v:.2e} rad/s, \
             level 1 infeasible in {infeasible:?} (time, sample arrived, violation), {close} cycles within \
             0.25 m"
        );
        assert!(free_d < 0.05, "the user must walk into the undisturbed arm");
        assert!(close > 300, "the user must come close");
        // The known infeasible cycles: none in strict, one in weighted, at a sample's arrival.
        let known = match res {
            Resolution::Strict => 0,
            Resolution::Weighted => 1,
        };
        assert!(
            infeasible.len() == known && infeasible.iter().all(|(_, arrived, _)| *arrived),
            "{res:?}: level 1 infeasible in {infeasible:?}, known: {known} cycles at a sample's arrival"
        );
        assert!(pos_v <= 1e-9, "{res:?}: position {pos_v}");
        assert!(vel_v <= 1e-9, "{res:?}: speed {vel_v}");
        assert!(min_d >= d_min, "{res:?}: {min_d}");
    }
}

/// Injected faults (issue 5): a solver failure, a timeout and a non-finite solution each give the fallback
/// torque (mode (a)'s, saturated to the effort limits and rate-limited around the previous torque):
/// finite, within the limits, counted by kind; a non-finite state (NaN q̇) holds the last torque and is
/// counted too. Strict and weighted, while a user stands by the arm (so every level reaches Clarabel).
#[test]
fn injected_faults_give_the_fallback_torque() {
    let robot = robot();
    let skill = skill(Task::Tray);
    let q0 = start(&robot, &skill, Task::Tray);
    let eff = effort(&robot);
    let mut data = RobotData::new(&robot);
    kinematics::forward_kinematics(&robot, &mut data, &q0);
    let near = data.link_in_world(5).translation.vector + Vector3::new(0.25, 0.0, 0.0);
    for res in [Resolution::Strict, Resolution::Weighted] {
        let mut c = Prioritized::new(robot.clone(), skill.clone(), params(), mode_b(res)).unwrap();
        let mut plant = Plant::new(&robot, q0.clone());
        let head = HeadPose::new(near, UnitQuaternion::identity());
        let mut k = 0usize;
        let mut cycle = |c: &mut Prioritized, plant: &mut Plant, qd_override: Option<f64>| {
            let time = k as f64 * DT;
            k += 1;
            let (q, mut qd) = (plant.q.clone(), plant.qd.clone());
            if let Some(v) = qd_override {
                qd[0] = v;
            }
            let prev = c.torques().to_vec();
            let sample = (k % 33 == 1).then(|| HeadSample::new(time, head));
            let tau = c
                .cycle(&CycleInput {
                    time,
                    q: &q,
                    qd: &qd,
                    head: sample,
                })
                .to_vec();
            plant.step(&tau);
            (prev, tau)
        };
        for _ in 0..300 {
            cycle(&mut c, &mut plant, None);
        }
        assert_eq!(c.qp().telemetry().fallbacks.total(), 0);
        assert_eq!(c.telemetry().outcome, CycleOutcome::Solved);
        assert_eq!(c.telemetry().fallbacks, 0);
        let cases = [
            (
                FaultInjection {
                    force_solver_failure: true,
                    ..Default::default()
                },
                FallbackKind::SolverStatus,
            ),
            (
                FaultInjection {
                    force_timeout: true,
                    ..Default::default()
                },
                FallbackKind::Timeout,
            ),
            (
                FaultInjection {
                    force_nan_output: true,
                    ..Default::default()
                },
                FallbackKind::NonFiniteOutput,
            ),
        ];
        for (fault, kind) in cases {
            c.qp_mut().set_fault_injection(fault);
            let before = c.qp().telemetry().fallbacks;
            let before_typed = c.telemetry().fallbacks;
            for _ in 0..50 {
                let (prev, tau) = cycle(&mut c, &mut plant, None);
                let t = c.qp().telemetry();
                assert_eq!(t.outcome, Outcome::Fallback(kind), "{res:?} {fault:?}");
                assert_eq!(c.telemetry().outcome, CycleOutcome::Fallback(kind));
                if kind != FallbackKind::NonFiniteOutput {
                    let failed = t
                        .levels
                        .iter()
                        .chain([&t.weighted])
                        .any(|l| matches!(l.status, LevelStatus::Failed(_)));
                    assert!(failed, "{res:?}: {:?}", t.levels);
                }
                let fb = c.qp_input().tau_fallback.clone();
                for i in 0..7 {
                    assert!(tau[i].is_finite());
                    let lo = (-eff[i]).max(prev[i] - 0.05 * eff[i]);
                    let hi = eff[i].min(prev[i] + 0.05 * eff[i]);
                    assert!(tau[i] >= lo && tau[i] <= hi, "{res:?} {kind:?} joint {i}");
                    assert_eq!(
                        tau[i],
                        fb[i].max(lo).min(hi),
                        "{res:?} {kind:?}: mode (a) saturated"
                    );
                }
            }
            let after = c.qp().telemetry().fallbacks;
            assert_eq!(after.get(kind), before.get(kind) + 50);
            assert_eq!(after.total(), before.total() + 50);
            assert_eq!(c.telemetry().fallbacks, before_typed + 50);
            assert_eq!(c.telemetry().input_faults, 0);
        }
        // Three kinds of 50 injected fallbacks each, counted once in the shared telemetry.
        assert_eq!(c.telemetry().fallbacks, 150);
        assert_eq!(c.qp().telemetry().fallbacks.total(), 150);
        c.qp_mut().set_fault_injection(FaultInjection::default());
        // NaN state: the last torque is held, counted once, as an input fault and not as a fallback.
        let (prev, tau) = cycle(&mut c, &mut plant, Some(f64::NAN));
        assert_eq!(tau, prev);
        let t = c.telemetry();
        assert_eq!(
            t.outcome,
            CycleOutcome::InputFault(InputFault::NotFinite),
            "{res:?}"
        );
        assert_eq!(t.input_faults, 1);
        assert_eq!(t.fallbacks, 150);
        assert_eq!(c.qp().telemetry().fallbacks.total(), 150);
        // The mode's log columns no longer carry the shared outcome or counts.
        c.visit_mode_fields(&mut |name, _| {
            assert!(name != "fallbacks" && name != "outcome", "{name}");
        });
        // And the controller recovers.
        for _ in 0..100 {
            cycle(&mut c, &mut plant, None);
        }
        assert_eq!(c.qp().telemetry().outcome, Outcome::Optimal, "{res:?}");
        assert_eq!(c.telemetry().outcome, CycleOutcome::Solved);
        assert_eq!(
            (c.telemetry().fallbacks, c.telemetry().input_faults),
            (150, 1)
        );
        // A reset starts both counts again.
        c.reset();
        assert_eq!(c.telemetry().outcome, CycleOutcome::NoCycle);
        assert_eq!(
            (c.telemetry().fallbacks, c.telemetry().input_faults),
            (0, 0)
        );
        // A NaN first cycle after the reset holds 0 N·m; that was a command, so the next torque is
        // rate-limited around it (5 % of each effort per 1 ms cycle), not around mode (a)'s torque.
        let (_, held) = cycle(&mut c, &mut plant, Some(f64::NAN));
        assert!(held.iter().all(|&t| t == 0.0), "{held:?}");
        let (_, tau) = cycle(&mut c, &mut plant, None);
        for i in 0..7 {
            assert!(
                tau[i].abs() <= 0.05 * eff[i] * (1.0 + 1e-9),
                "{res:?} joint {i}: {}",
                tau[i]
            );
        }
        c.reset();
        println!(
            "{res:?}: fallbacks {:?}, input faults 1",
            c.qp().telemetry().fallbacks,
        );
    }
}
