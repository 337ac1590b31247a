//! tact's shared test fixtures, so that every test builds its robots, skills and controllers the same
//! way: the shipped robots as `Arc`s, the synthetic skills of the two tasks, random states within the
//! joint limits, controllers with each robot's own parameters, and (with the `sim` feature) the MuJoCo
//! task set-ups. Dev-only: no library depends on it.
//!
//! The counting allocator of the no-allocation tests is re-exported as [`alloc`]; a test binary still
//! installs it itself (`#[global_allocator] static A: tact_testkit::alloc::CountingAllocator = ...`).
use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use tact_control::{ControllerParams, HeadPose, HeadSample, Superposition};
use tact_robot::{RobotDescription, RobotModel};
use tact_skill::{LearnParams, SkillModel, Task, learn, synthetic};

pub use tact_alloc_count as alloc;

pub mod franka_sim;

/// The number of synthetic demonstrations every fixture skill is learned from.
pub const DEMOS: usize = 7;

/// The WAM's model with its armature.
pub fn wam() -> Arc<RobotModel> {
    Arc::new(
        RobotDescription::wam()
            .model()
            .expect("the shipped WAM loads"),
    )
}

/// The Panda's model with its armature.
pub fn panda() -> Arc<RobotModel> {
    Arc::new(
        RobotDescription::panda()
            .model()
            .expect("the shipped Panda loads"),
    )
}

/// `task`'s skill with `states` Gaussians, learned from [`DEMOS`] synthetic demonstrations of `seed`
/// with the learning's defaults (the WAM's stiffness range).
pub fn skill(task: Task, states: usize, seed: u64) -> Arc<SkillModel> {
    let demos = synthetic::generate(task, DEMOS, seed).expect("synthetic demonstrations");
    let params = LearnParams {
        states,
        ..LearnParams::default()
    };
    Arc::new(learn(&demos, &params).expect("the synthetic skill learns"))
}

/// The tray skill the controller tests share: 6 states, seed 3.
pub fn tray_skill() -> Arc<SkillModel> {
    skill(Task::Tray, 6, 3)
}

/// `task`'s skill with the paper's number of states ([`Task::paper_states`]), seed `seed`.
pub fn paper_skill(task: Task, seed: u64) -> Arc<SkillModel> {
    skill(task, task.paper_states(), seed)
}

/// The WAM's controller parameters ([`ControllerParams::for_robot`]).
pub fn wam_params() -> ControllerParams {
    ControllerParams::for_robot(&RobotDescription::wam())
}

/// Mode (a) on the WAM with the [`tray_skill`] and `params`.
pub fn wam_superposition(params: ControllerParams) -> Superposition {
    Superposition::new(wam(), tray_skill(), params).expect("mode (a) on the WAM")
}

/// A generator of the fixtures' random states, seeded.
pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// Joint positions drawn uniformly within `model`'s position limits.
pub fn random_q(model: &RobotModel, rng: &mut StdRng) -> Vec<f64> {
    model
        .limits()
        .iter()
        .map(|l| rng.random_range(l.position_lower..=l.position_upper))
        .collect()
}

/// A head sample at `time` anywhere in a 2 m × 2 m × 1.6 m box in front of the robot, looking anywhere.
pub fn random_head(rng: &mut StdRng, time: f64) -> HeadSample {
    let position = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(0.0..1.6),
    );
    let orientation = UnitQuaternion::from_euler_angles(
        rng.random_range(-3.0..3.0),
        rng.random_range(-1.5..1.5),
        rng.random_range(-3.0..3.0),
    );
    HeadSample::new(time, HeadPose::new(position, orientation))
}

/// A head at `position` looking along the yaw `yaw` \[rad\] (level gaze), sampled at `time`.
pub fn head_at(time: f64, position: [f64; 3], yaw: f64) -> HeadSample {
    HeadSample::new(
        time,
        HeadPose::new(
            Vector3::from(position),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        ),
    )
}

/// The MuJoCo set-ups: a task on a shipped robot as tact-sim builds it.
#[cfg(feature = "sim")]
pub mod sim {
    use tact_sim::{RobotSpec, TaskSetup};
    use tact_skill::Task;

    /// `task` on the WAM from [`super::DEMOS`] synthetic demonstrations of seed 1.
    pub fn wam_setup(task: Task) -> TaskSetup {
        TaskSetup::synthetic(super::wam(), task, super::DEMOS, 1).expect("the WAM's set-up")
    }

    /// `task` on `spec`'s robot, sized to it, from [`super::DEMOS`] demonstrations of `seed`.
    pub fn setup_for(spec: &RobotSpec, task: Task, seed: u64) -> TaskSetup {
        TaskSetup::synthetic_for(spec, task, super::DEMOS, seed).expect("the set-up")
    }
}
