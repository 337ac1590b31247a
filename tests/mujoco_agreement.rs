//! The project's kinematics and dynamics against MuJoCo's own, on the same `models/wam7.urdf`.
//!
//! Errors are norm-wise relative: ‖ours − mujoco‖∞ / ‖mujoco‖∞ over each quantity's entries.
use nalgebra::Vector3;
use tact::robot::{RobotData, kinematics, rnea, wam};
use tact::sim::agreement::agree_with_mujoco;

const STATES: usize = 1000;
const TOLERANCE: f64 = 1e-9;

/// Kinematics, Jacobians, J̇q̇, M, h, g and RNEA with wrenches on 1000 random states, each to 1e-9 of
/// MuJoCo's ([`tact::sim::agreement`]).
#[test]
fn kinematics_and_dynamics_agree_with_mujoco() {
    let model = wam::model().unwrap();
    let mj = tact::sim::load_wam().unwrap();
    let a = agree_with_mujoco(&model, &mj, &wam::ARMATURE, STATES, 2010).unwrap();
    print!("{a}");
    assert_eq!(a.states, STATES);
    assert_eq!(a.quantities.len(), 8);
    for q in &a.quantities {
        assert!(
            q.max_relative_error <= TOLERANCE,
            "{}: relative error {:.3e} > {TOLERANCE:e}",
            q.name,
            q.max_relative_error
        );
    }
}

/// Gravity torques at the reference poses of section 8, to the printed precision of each value.
#[test]
fn gravity_matches_the_reference_values() {
    let cases: [([f64; 7], [&str; 7]); 4] = [
        ([0.0; 7], ["0", "-0.147", "0", "1.212", "0", "0", "0"]),
        (
            wam::HOME,
            [
                "0", "17.335", "0.055", "-4.056", "-0.056", "-0.126", "0.00005",
            ],
        ),
        (
            [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0],
            [
                "0", "-27.960", "-0.060", "-5.057", "-0.062", "-0.140", "0.00005",
            ],
        ),
        (
            [0.3, 0.8, -0.5, 1.57, 0.4, -0.7, 0.2],
            [
                "0", "-21.208", "-2.283", "-4.302", "-0.044", "-0.140", "0.00007",
            ],
        ),
    ];
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    for (q, printed) in cases {
        let g = rnea::gravity_torques(&model, &mut data, &q).clone();
        for (i, text) in printed.iter().enumerate() {
            let value: f64 = text.parse().unwrap();
            let decimals = text.split('.').nth(1).map_or(0, str::len).max(3);
            let half_ulp = 0.5 * 10f64.powi(-(decimals as i32));
            assert!(
                (g[i] - value).abs() <= half_ulp,
                "q = {q:?}: J{} gravity torque {:.6} does not round to the printed {text}",
                i + 1,
                g[i]
            );
        }
    }
}

#[test]
fn tool_plate_is_1_2569_m_up_at_zero() {
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    kinematics::forward_kinematics(&model, &mut data, &[0.0; 7]);
    let tool = model.link_index(wam::TOOL_LINK).unwrap();
    let p = data.link_in_world(tool).translation.vector;
    assert!((p - Vector3::new(0.0, 0.0, 1.2569)).norm() < 1e-12, "{p}");
}
