//! The first closed-loop check: a robot (the WAM, or any other from its URDF) held by gravity compensation
//! computed with tact-robot's RNEA, simulated by MuJoCo at 1 kHz.
use std::time::Instant;

use tact_robot::{RobotData, RobotModel, kinematics, rnea};

use crate::robot::SimError;

/// What [`hold_pose`] measured.
#[derive(Debug, Clone, PartialEq)]
pub struct HoldReport {
    /// Simulated time \[s\].
    pub seconds: f64,
    /// Control and simulation steps taken (1 kHz).
    pub steps: usize,
    /// Largest joint drift from the start pose under compensation \[rad\].
    pub max_joint_drift: f64,
    /// Largest drift of the tool link's origin from its start position under compensation \[m\].
    pub max_tool_drift: f64,
    /// Tool drift after the same time with no torque at all \[m\], for scale.
    pub uncompensated_tool_drop: f64,
    /// Largest |τ| commanded [N·m].
    pub peak_torque: f64,
    /// Largest |g_tact(q) − g_MuJoCo(q)| over the run [N·m].
    pub max_gravity_mismatch: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
}

/// Holds the robot `model` (read from `urdf`) at `q0` with τ = g(q) from tact-robot for `seconds` of
/// simulated time at 1 kHz; the tool drift is measured at the origin of link `tool`.
pub fn hold_pose(
    model: &RobotModel,
    urdf: &tact_robot::UrdfSource,
    tool: usize,
    q0: &[f64],
    seconds: f64,
) -> Result<HoldReport, SimError> {
    let mut mj = crate::robot::load_robot(urdf, model.armature())?;
    unsafe { mj.ffi_mut().opt.timestep = 0.001 };
    let steps = (seconds / 0.001).round() as usize;
    let mut data = RobotData::new(model);
    kinematics::forward_kinematics(model, &mut data, q0);
    let tool_start = data.link_in_world(tool).translation.vector;
    let tool_drift = |data: &mut RobotData, q: &[f64]| {
        kinematics::forward_kinematics(model, data, q);
        (data.link_in_world(tool).translation.vector - tool_start).norm()
    };

    let mut sim = mj.make_data();
    sim.qpos_mut().copy_from_slice(q0);
    let mut report = HoldReport {
        seconds,
        steps,
        max_joint_drift: 0.0,
        max_tool_drift: 0.0,
        uncompensated_tool_drop: 0.0,
        peak_torque: 0.0,
        max_gravity_mismatch: 0.0,
        real_time_factor: 0.0,
    };
    let start = Instant::now();
    for _ in 0..steps {
        sim.forward();
        let q: Vec<f64> = sim.qpos().to_vec();
        let g = rnea::gravity_torques(model, &mut data, &q);
        if sim.qvel().iter().all(|v| *v == 0.0) {
            let mismatch = g
                .iter()
                .zip(sim.qfrc_bias())
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            report.max_gravity_mismatch = report.max_gravity_mismatch.max(mismatch);
        }
        report.peak_torque = report.peak_torque.max(g.amax());
        sim.qfrc_applied_mut().copy_from_slice(g.as_slice());
        sim.step();
        let drift = sim
            .qpos()
            .iter()
            .zip(q0)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        report.max_joint_drift = report.max_joint_drift.max(drift);
        let qp: Vec<f64> = sim.qpos().to_vec();
        report.max_tool_drift = report.max_tool_drift.max(tool_drift(&mut data, &qp));
    }
    report.real_time_factor = seconds / start.elapsed().as_secs_f64().max(1e-9);

    let mut free = mj.make_data();
    free.qpos_mut().copy_from_slice(q0);
    for _ in 0..steps {
        free.step();
    }
    let qf: Vec<f64> = free.qpos().to_vec();
    report.uncompensated_tool_drop = tool_drift(&mut data, &qf);
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravity_compensation_holds_the_wam_still() {
        let model = tact_robot::wam::model().unwrap();
        let q0 = [0.3, 0.8, -0.5, 1.57, 0.4, -0.7, 0.2];
        let tool = model.link_index(tact_robot::wam::TOOL_LINK).unwrap();
        let urdf = tact_robot::RobotDescription::wam().urdf;
        let r = hold_pose(&model, &urdf, tool, &q0, 1.0).unwrap();
        // MuJoCo's own bias force at rest is the gravity torque: the two models agree to round-off,
        // so the arm stays put (drift only from integration round-off).
        assert!(r.max_gravity_mismatch < 1e-12, "{r:?}");
        assert!(r.max_joint_drift < 1e-9, "{r:?}");
        assert!(r.max_tool_drift < 1e-9, "{r:?}");
        // Without compensation the same second is a fall of many centimetres.
        assert!(r.uncompensated_tool_drop > 0.1, "{r:?}");
        assert!(r.peak_torque > 20.0 && r.peak_torque < 25.0, "{r:?}");
    }
}
