//! tact in a control loop of your own, without a simulator: load a robot, learn a skill from
//! demonstrations, build both controllers with the robot's own parameters, and step them at 1 kHz.
//!
//! The loop integrates the arm's forward dynamics (`tact::robot::forward`) in place of a real robot, so
//! the example runs anywhere: a user's loop reads q, q̇ from the robot and sends the torques instead.
//!
//! ```sh
//! cargo run --release --example quickstart                 # the Panda
//! cargo run --release --example quickstart -- wam          # the WAM
//! cargo run --release --example quickstart -- my_arm.urdf  # any serial robot's URDF
//! ```
use std::sync::Arc;

use tact::control::{
    Controller, ControllerParams, CycleInput, HeadSample, NeverSeenPolicy, Prioritized,
    PrioritizedParams, RobotDescription, Superposition,
};
use tact::robot::{RobotData, forward, ik};
use tact::skill::{LearnParams, Task, learn, synthetic};

fn main() -> anyhow::Result<()> {
    // 1. The robot: a shipped description by name, or any URDF (its gains sized at its own postures).
    let which = std::env::args().nth(1).unwrap_or_else(|| "panda".into());
    let robot = match RobotDescription::by_name(&which) {
        Some(r) => r,
        None => RobotDescription::from_urdf(&which)?,
    };
    let model = Arc::new(robot.model()?);
    println!(
        "{}: {} joints, tool link {}",
        robot.name,
        model.dof_count(),
        robot.tool_link
    );

    // 2. The skill: 7 synthetic demonstrations of carrying a tray (read your own with
    //    `tact::skill::demos_io`), learned with the stiffness range sized to the robot.
    let demos = synthetic::generate(Task::Tray, 7, 1)?;
    let mut learning = LearnParams::with_states(Task::Tray.paper_states());
    learning.kp_min = robot.sizing.stiffness_min;
    learning.kp_max = robot.sizing.stiffness_max;
    let skill = Arc::new(learn(&demos, &learning)?);

    // 3. The controllers, with every per-robot value from the description (m_T, f_max, tool, rate
    //    limit). Nobody is tracked in this loop, so the head is never seen: the risk monitor's default
    //    for that (maximal risk, α = 0) would hold the arm at its start. Say that no user is present.
    let mut params = ControllerParams::for_robot(&robot);
    params.monitor.tracker.never_seen = NeverSeenPolicy::NoUser;
    let mut mode_a = Superposition::new(Arc::clone(&model), Arc::clone(&skill), params.clone())?;
    let mut mode_b = Prioritized::new(
        Arc::clone(&model),
        Arc::clone(&skill),
        params.clone(),
        PrioritizedParams::default(),
    )?;

    // 4. The start: the tool at the skill's first attractor, held as demonstrated, by inverse kinematics
    //    from the robot's seeds.
    let tool = model
        .link_index(&robot.tool_link)
        .expect("checked by model()");
    let start = skill.attractor(0);
    let target = nalgebra::Vector3::new(start[0], start[1], start[2]);
    let orientation = skill
        .state_orientation(0)
        .and_then(tact::control::orientation::quaternion_wxyz);
    let mut data = RobotData::new(&model);
    let q0 = robot
        .ik_seeds
        .iter()
        .map(|seed| {
            let o = orientation.as_ref();
            ik::solve(
                &model,
                &mut data,
                tool,
                &target,
                o,
                seed,
                &Default::default(),
            )
        })
        .find(|s| s.converged)
        .map(|s| s.q)
        .ok_or_else(|| anyhow::anyhow!("the skill's start is out of the robot's reach"))?;

    // 5. The loop, for each mode: a user's loop reads (q, q̇) and the latest head sample, steps, and
    //    sends τ.
    let dt = params.control_period;
    let steps = (skill.phase_duration() / dt).ceil() as usize + 500;
    for (name, controller) in [
        ("mode (a)", &mut mode_a as &mut dyn Controller),
        ("mode (b)", &mut mode_b as &mut dyn Controller),
    ] {
        let (mut q, mut qd) = (q0.clone(), vec![0.0; q0.len()]);
        let mut tau = vec![0.0; q0.len()];
        controller.reset();
        for k in 0..steps {
            let head: Option<HeadSample> = None;
            let input = CycleInput {
                time: k as f64 * dt,
                q: &q,
                qd: &qd,
                head,
            };
            controller.step(&input, &mut tau);
            // The stand-in for the robot: semi-implicit Euler on q̈ = M⁻¹(τ − h).
            let qdd = forward::forward_dynamics(&model, &mut data, &q, &qd, &tau)
                .ok_or_else(|| anyhow::anyhow!("singular mass matrix"))?;
            for i in 0..q.len() {
                qd[i] += dt * qdd[i];
                q[i] += dt * qd[i];
            }
        }
        tact::robot::kinematics::forward_kinematics(&model, &mut data, &q);
        let end = skill.attractor(skill.states() - 1);
        let tool_at = data.point_in_world(tool, &nalgebra::Point3::origin());
        let error = (tool_at.coords - nalgebra::Vector3::new(end[0], end[1], end[2])).norm();
        println!(
            "{name}: {steps} cycles, the tool ends {:.1} mm from the goal",
            error * 1e3
        );
    }
    Ok(())
}
