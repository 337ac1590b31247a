//! The state targets (issue 14 item 2): both controllers' `step` on random, singular, boundary and
//! non-finite states and head samples, fed as consecutive cycles so that the torque-rate limit binds;
//! mode (b) with solver failures, time-outs and NaN outputs injected in 10 % of its cycles. Every
//! cycle's torque must be finite and within the effort limits, mode (b)'s within the rate limit of the
//! previous torque (fallback and held torques included), every injected fault caught and counted as
//! its kind, and no cycle may allocate outside Clarabel.
use std::sync::Arc;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use tact_control::prioritized::PrioritizedParams;
use tact_control::{
    ControllerParams, CycleInput, CycleOutcome, HeadPose, HeadSample, Prioritized, Superposition,
};
use tact_qp::{FallbackKind, FaultInjection, Resolution};
use tact_robot::{RobotData, RobotModel, kinematics};
use tact_skill::SkillModel;

use crate::mutate::Rng;
use crate::runner::{Outcome, Target, Worker};
use tact_control::InstrumentedController;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    A,
    B(Resolution),
}

pub struct StatesTarget {
    name: &'static str,
    mode: Mode,
    robot: Arc<RobotModel>,
    skill: Arc<SkillModel>,
    /// Fraction of mode (b)'s cycles run with an injected fault.
    fault_rate: f64,
}

pub fn target(mode: Mode) -> anyhow::Result<StatesTarget> {
    let robot = Arc::new(tact_robot::wam::model()?);
    let demos = tact_skill::synthetic::generate(tact_skill::Task::Tray, 7, 1)?;
    let params = tact_skill::LearnParams {
        states: tact_skill::Task::Tray.paper_states(),
        ..tact_skill::LearnParams::default()
    };
    let skill = Arc::new(tact_skill::learn(&demos, &params)?);
    let name = match mode {
        Mode::A => "states-mode-a",
        Mode::B(Resolution::Strict) => "states-mode-b-strict",
        Mode::B(Resolution::Weighted) => "states-mode-b-weighted",
    };
    Ok(StatesTarget {
        name,
        mode,
        robot,
        skill,
        fault_rate: 0.1,
    })
}

enum Ctl {
    A(Box<Superposition>),
    B(Box<Prioritized>),
}

impl Ctl {
    fn as_dyn(&mut self) -> &mut dyn InstrumentedController {
        match self {
            Ctl::A(c) => &mut **c,
            Ctl::B(c) => &mut **c,
        }
    }
}

/// Whether the global allocator counts (the `tact-fuzz` binary and its tests install
/// `tact_alloc_count::CountingAllocator`; a library user may not).
pub fn allocations_counted() -> bool {
    let (n, v) = tact_alloc_count::count_allocations(|| std::hint::black_box(vec![1u8; 8]));
    drop(v);
    n > 0
}

#[derive(Default)]
struct Counters {
    cycles: u64,
    injected: [u64; 3],
    caught: [u64; 3],
    /// Caught as the kind injected; the others fell back earlier in the cycle (an input the QP
    /// refuses, or a solve that failed or timed out before the NaN was injected after it).
    caught_as_injected: u64,
    fallbacks: u64,
    input_faults: u64,
    at_rate_limit: u64,
    at_effort_limit: u64,
    allocating_cycles: u64,
    solver_calls: u64,
    rebuilds: u64,
}

struct StatesWorker<'a> {
    target: &'a StatesTarget,
    ctl: Ctl,
    barrier: bool,
    data: RobotData,
    counting: bool,
    k: u64,
    time: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    prev: Vec<f64>,
    tau: Vec<f64>,
    effort: Vec<f64>,
    /// The largest torque change per cycle mode (b) allows [N·m].
    rate: Vec<f64>,
    fault: FaultInjection,
    head: Option<HeadSample>,
    fresh: bool,
    c: Counters,
}

const FAULTS: [(FaultInjection, FallbackKind); 3] = [
    (
        FaultInjection {
            force_solver_failure: true,
            force_timeout: false,
            force_nan_output: false,
        },
        FallbackKind::SolverStatus,
    ),
    (
        FaultInjection {
            force_solver_failure: false,
            force_timeout: true,
            force_nan_output: false,
        },
        FallbackKind::Timeout,
    ),
    (
        FaultInjection {
            force_solver_failure: false,
            force_timeout: false,
            force_nan_output: true,
        },
        FallbackKind::NonFiniteOutput,
    ),
];

impl StatesTarget {
    fn build(&self, barrier: bool) -> anyhow::Result<Ctl> {
        let (robot, skill) = (Arc::clone(&self.robot), Arc::clone(&self.skill));
        let params = ControllerParams::for_robot(&tact_control::RobotDescription::wam());
        Ok(match self.mode {
            Mode::A => Ctl::A(Box::new(Superposition::new(robot, skill, params)?)),
            Mode::B(resolution) => {
                let mut pp = PrioritizedParams {
                    barrier,
                    ..PrioritizedParams::default()
                };
                pp.qp.resolution = resolution;
                Ctl::B(Box::new(Prioritized::new(robot, skill, params, pp)?))
            }
        })
    }
}

impl Target for StatesTarget {
    fn name(&self) -> &'static str {
        self.name
    }

    fn worker(&self, _thread: usize) -> anyhow::Result<Box<dyn Worker + '_>> {
        let n = self.robot.dof_count();
        let effort: Vec<f64> = self.robot.limits().iter().map(|l| l.effort).collect();
        let p = ControllerParams::for_robot(&tact_control::RobotDescription::wam());
        let rate = tact_control::params::joint_rate_limits(&effort, p.torque_rate_limit)
            .iter()
            .map(|r| r * p.control_period)
            .collect();
        Ok(Box::new(StatesWorker {
            target: self,
            ctl: self.build(true)?,
            barrier: true,
            data: RobotData::new(&self.robot),
            counting: allocations_counted(),
            k: 0,
            time: 0.0,
            q: tact_robot::wam::HOME.to_vec(),
            qd: vec![0.0; n],
            prev: vec![0.0; n],
            tau: vec![0.0; n],
            effort,
            rate,
            fault: FaultInjection::default(),
            head: None,
            fresh: true,
            c: Counters::default(),
        }))
    }
}

impl StatesWorker<'_> {
    /// The next state: drawn anew in most cycles (the torque asked jumps, so the rate limit binds),
    /// continued from the last in some (warm starts and the tracker's history matter).
    fn draw_state(&mut self, rng: &mut Rng) -> &'static str {
        let lim = self.target.robot.limits();
        let n = lim.len();
        match rng.below(10) {
            0..=3 => {
                for (i, l) in lim.iter().enumerate() {
                    self.q[i] = rng.range(l.position_lower, l.position_upper);
                    self.qd[i] = 1.2 * l.velocity * rng.range(-1.0, 1.0);
                }
                "random"
            }
            4 => {
                // Straight up, elbow straight, or wrist aligned: the arm's singular configurations.
                match rng.below(3) {
                    0 => self.q.fill(0.0),
                    1 => self.q[3] = 0.0,
                    _ => self.q[5] = 0.0,
                }
                for v in &mut self.qd {
                    *v = 0.01 * rng.range(-1.0, 1.0);
                }
                "singular"
            }
            5 => {
                for (i, l) in lim.iter().enumerate() {
                    let beyond = *rng.pick(&[0.0, 0.0, 1e-9, -1e-9, 1e-3, 0.2]);
                    self.q[i] = if rng.chance(0.5) {
                        l.position_lower - beyond
                    } else {
                        l.position_upper + beyond
                    };
                    self.qd[i] = *rng.pick(&[0.0, l.velocity, -l.velocity, 2.0 * l.velocity]);
                }
                "boundary"
            }
            6 => {
                for i in 0..n {
                    self.q[i] = rng.range(-1e3, 1e3);
                    self.qd[i] = rng.range(-1e3, 1e3);
                }
                "huge"
            }
            7 => {
                let bad = *rng.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e308]);
                let i = rng.below(n);
                if rng.chance(0.5) {
                    self.q[i] = bad;
                } else {
                    self.qd[i] = bad;
                }
                "non-finite"
            }
            _ => {
                for (i, l) in lim.iter().enumerate() {
                    if !(self.q[i].is_finite() && self.qd[i].is_finite()) {
                        self.q[i] = 0.5 * (l.position_lower + l.position_upper);
                        self.qd[i] = 0.0;
                    }
                    self.q[i] += self.qd[i] * 1e-3;
                    self.qd[i] += rng.range(-0.05, 0.05);
                }
                "continued"
            }
        }
    }

    fn draw_head(&mut self, rng: &mut Rng) {
        let t = self.time;
        self.head = match rng.below(12) {
            0..=3 => None,
            4..=7 => Some(HeadSample::new(
                t - 0.02,
                HeadPose::looking_along(
                    Vector3::new(
                        rng.range(0.0, 0.9),
                        rng.range(-0.7, 0.7),
                        rng.range(0.0, 1.4),
                    ),
                    &Vector3::new(
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                    ),
                ),
            )),
            8 => {
                // At a link of the arm: inside the geometry.
                let finite = self.q.iter().all(|v| v.is_finite());
                let link = 1 + rng.below(self.target.robot.link_count() - 1);
                let p = if finite {
                    kinematics::forward_kinematics(&self.target.robot, &mut self.data, &self.q);
                    self.data.link_in_world(link).translation.vector
                } else {
                    Vector3::new(0.3, 0.0, 0.8)
                };
                Some(HeadSample::new(
                    t,
                    HeadPose::new(p, UnitQuaternion::identity()),
                ))
            }
            9 => {
                let bad = *rng.pick(&[f64::NAN, f64::INFINITY, 1e300, -1e6]);
                Some(HeadSample {
                    time: t,
                    position: Vector3::new(bad, 0.2, 1.0),
                    orientation: UnitQuaternion::identity(),
                })
            }
            10 => Some(HeadSample {
                time: t,
                position: Vector3::new(0.4, 0.1, 1.0),
                orientation: UnitQuaternion::new_unchecked(Quaternion::new(
                    *rng.pick(&[0.0, 2.0, f64::NAN, 1e-300]),
                    0.0,
                    0.0,
                    0.0,
                )),
            }),
            _ => Some(HeadSample::new(
                *rng.pick(&[f64::NAN, t + 1.0, t - 100.0, -1.0, f64::INFINITY]),
                HeadPose::new(Vector3::new(0.5, 0.0, 1.0), UnitQuaternion::identity()),
            )),
        };
    }

    /// The shared telemetry's fallbacks and input faults, and tact-qp's fallbacks.
    fn counted(&mut self) -> [u64; 3] {
        let qp = match &self.ctl {
            Ctl::B(c) => c.qp().telemetry().fallbacks.total(),
            Ctl::A(_) => 0,
        };
        let t = self.ctl.as_dyn().telemetry();
        [t.fallbacks, t.input_faults, qp]
    }

    fn set_fault(&mut self, f: FaultInjection) {
        if f != self.fault
            && let Ctl::B(c) = &mut self.ctl
        {
            c.qp_mut().set_fault_injection(f);
            self.fault = f;
        }
    }
}

impl Worker for StatesWorker<'_> {
    fn run(&mut self, rng: &mut Rng, index: u64) -> Outcome {
        // Barrier on and off, in blocks, so that both QP layouts see every kind of state.
        let barrier = (index / 50_000).is_multiple_of(2);
        if barrier != self.barrier && matches!(self.target.mode, Mode::B(_)) {
            match self.target.build(barrier) {
                Ok(c) => self.ctl = c,
                Err(e) => return Outcome::Bad(format!("rebuild: {e}")),
            }
            self.barrier = barrier;
            self.fault = FaultInjection::default();
            self.fresh = true;
            self.c.rebuilds += 1;
        }
        self.k += 1;
        self.time = self.k as f64 * 1e-3;
        let kind = self.draw_state(rng);
        self.draw_head(rng);
        let injected = match self.target.mode {
            Mode::B(_) if rng.chance(self.target.fault_rate) => Some(rng.below(3)),
            _ => None,
        };
        self.set_fault(injected.map_or(FaultInjection::default(), |i| FAULTS[i].0));
        let counted_before = self.counted();
        let ctl = self.ctl.as_dyn();
        self.prev.copy_from_slice(ctl.torques());
        let before = tact_alloc_count::allocations();
        let tau = ctl.cycle(&CycleInput {
            time: self.time,
            q: &self.q,
            qd: &self.qd,
            head: self.head,
        });
        let allocs = tact_alloc_count::allocations() - before;
        self.tau.copy_from_slice(tau);
        let outcome = ctl.telemetry().outcome;
        self.c.cycles += 1;
        // Each event counted once, as what it was, in the shared telemetry and in tact-qp's.
        let counted = self.counted();
        let step = [
            counted[0] - counted_before[0],
            counted[1] - counted_before[1],
            counted[2] - counted_before[2],
        ];
        let want = match outcome {
            CycleOutcome::Fallback(_) => [1, 0, u64::from(matches!(self.ctl, Ctl::B(_)))],
            CycleOutcome::InputFault(_) => [0, 1, 0],
            _ => [0, 0, 0],
        };
        if step != want {
            return Outcome::Bad(format!(
                "{outcome:?} counted as (fallbacks, input faults, tact-qp fallbacks) += {step:?}"
            ));
        }
        if outcome.is_fallback() {
            self.c.fallbacks += 1;
        }
        if outcome.input_fault().is_some() {
            self.c.input_faults += 1;
        }
        let calls = match &self.ctl {
            Ctl::B(c) => u64::from(c.qp().telemetry().solver_calls),
            Ctl::A(_) => 0,
        };
        self.c.solver_calls += calls;
        // Clarabel allocates inside its solves (measured by tests/prioritized_alloc.rs); the
        // project's own code never.
        if self.counting && allocs > 0 && calls == 0 {
            self.c.allocating_cycles += 1;
            return Outcome::Bad(format!("a {kind} cycle allocated {allocs} times"));
        }
        for i in 0..self.tau.len() {
            let t = self.tau[i];
            if !t.is_finite() {
                return Outcome::Bad(format!("a {kind} state: non-finite torque"));
            }
            if t.abs() > self.effort[i] * (1.0 + 1e-12) {
                return Outcome::Bad(format!("a {kind} state: torque beyond its effort limit"));
            }
            if t.abs() >= self.effort[i] * (1.0 - 1e-9) {
                self.c.at_effort_limit += 1;
            }
            if matches!(self.target.mode, Mode::B(_)) && !self.fresh {
                let d = (t - self.prev[i]).abs();
                if d > self.rate[i] * (1.0 + 1e-9) {
                    return Outcome::Bad(format!(
                        "a {kind} state ({outcome:?}): torque rate beyond its limit"
                    ));
                }
                if d >= self.rate[i] * (1.0 - 1e-9) {
                    self.c.at_rate_limit += 1;
                }
            }
        }
        // The rate limit binds from the first torque the controller output, the zero held on an unusable
        // first state included (mode (b) then rate-limits around it).
        self.fresh = false;
        if let Some(i) = injected {
            self.c.injected[i] += 1;
            let expected = FAULTS[i].1;
            match outcome {
                CycleOutcome::Fallback(k) => {
                    self.c.caught[i] += 1;
                    if k == expected {
                        self.c.caught_as_injected += 1;
                    }
                }
                // An unusable state is refused before the QP is posed: nothing to fail.
                CycleOutcome::InputFault(_) => self.c.caught[i] += 1,
                other => {
                    return Outcome::Bad(format!(
                        "injected {expected:?} on a {kind} state gave {other:?}"
                    ));
                }
            }
        }
        match outcome {
            CycleOutcome::Solved => Outcome::Ok,
            CycleOutcome::Fallback(k) => Outcome::Err(format!("fallback {k:?}")),
            CycleOutcome::InputFault(f) => Outcome::Err(format!("input fault {f:?}")),
            CycleOutcome::NoCycle => Outcome::Bad("no outcome after a cycle".into()),
        }
    }

    fn last_input(&self) -> Vec<u8> {
        format!(
            "cycle {} time {}\nq {:?}\nqd {:?}\nhead {:?}\nfault {:?}\nprevious torque {:?}\n",
            self.k, self.time, self.q, self.qd, self.head, self.fault, self.prev
        )
        .into_bytes()
    }

    fn recover(&mut self) {
        if let Ok(c) = self.target.build(self.barrier) {
            self.ctl = c;
        }
        self.fault = FaultInjection::default();
        self.fresh = true;
        self.c.rebuilds += 1;
    }

    fn counters(&self) -> Vec<(&'static str, u64)> {
        let c = &self.c;
        let mut v = vec![
            ("cycles", c.cycles),
            ("input faults", c.input_faults),
            ("at effort limit (joint-cycles)", c.at_effort_limit),
            ("cycles allocating outside Clarabel", c.allocating_cycles),
            ("allocation counting on", u64::from(self.counting)),
        ];
        if matches!(self.target.mode, Mode::B(_)) {
            v.extend([
                ("fallbacks", c.fallbacks),
                ("injected solver failures", c.injected[0]),
                ("injected time-outs", c.injected[1]),
                ("injected NaN outputs", c.injected[2]),
                ("injected faults caught", c.caught.iter().sum()),
                ("caught as the kind injected", c.caught_as_injected),
                ("at rate limit (joint-cycles)", c.at_rate_limit),
                ("Clarabel solves", c.solver_calls),
                ("controller rebuilds", c.rebuilds),
            ]);
        }
        v
    }
}
