//! Mode (a) against its Jacobian form, on random and degenerate states, and without allocation.
use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Point3, UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use tact_control::{
    ControllerParams, CycleInput, CycleOutcome, HeadPose, HeadSample, InputFault, Superposition,
};
use tact_control::{Instrumented, InstrumentedController};
use tact_robot::{RobotData, jacobian, kinematics, rnea, wam};

use tact_testkit::{random_head, random_q, tray_skill};

#[test]
fn rnea_form_equals_the_jacobian_form() {
    let robot = tact_testkit::wam();
    let params = ControllerParams {
        saturate: false,
        ..tact_testkit::wam_params()
    };
    let mut controller = Superposition::new(Arc::clone(&robot), tray_skill(), params).unwrap();
    let mut data = RobotData::new(&robot);
    let n = robot.dof_count();
    let tool = robot.link_index(wam::TOOL_LINK).unwrap();
    let mut j_tool = DMatrix::zeros(6, n);
    let mut j_point = DMatrix::zeros(6, n);
    let mut rng = StdRng::seed_from_u64(4);
    let (mut worst, mut with_repulsion) = (0.0f64, 0);
    for k in 0..2000 {
        let q = random_q(&robot, &mut rng);
        let qd: Vec<f64> = robot
            .limits()
            .iter()
            .map(|l| rng.random_range(-l.velocity..l.velocity))
            .collect();
        let time = k as f64 * 1e-3;
        controller.cycle(&CycleInput {
            time,
            q: &q,
            qd: &qd,
            head: Some(random_head(&mut rng, time)),
        });
        let t = *controller.telemetry();

        let h = rnea::bias_forces(&robot, &mut data, &q, &qd).clone();
        kinematics::forward_kinematics(&robot, &mut data, &q);
        jacobian::jacobian_at_point(&robot, &data, tool, &Point3::origin(), &mut j_tool);
        let wrench = DVector::from_iterator(6, t.task_force.iter().chain(&t.task_moment).copied());
        let mut expected = h + j_tool.transpose() * wrench;
        if let Some(c) = controller.task().closest() {
            // While f_O passes from an old closest point to this one (a change of link), the old
            // point carries its share 1 − w of f_O and this one w.
            let f = Vector3::from(t.repulsion);
            let old = controller.task().link_switch().map(|(p, s)| (*p, s));
            let share = old.map_or(0.0, |(_, s)| s);
            jacobian::jacobian_at_point(&robot, &data, c.link, &c.point_in_link, &mut j_point);
            expected += j_point.fixed_rows::<3>(0).transpose() * (f * (1.0 - share));
            if let Some((p, share)) = old {
                jacobian::jacobian_at_point(&robot, &data, p.link, &p.point_in_link, &mut j_point);
                expected += j_point.fixed_rows::<3>(0).transpose() * (f * share);
            }
            if f.norm() > 1e-3 {
                with_repulsion += 1;
            }
        }
        let got = controller.unsaturated_torques();
        let scale = expected.amax().max(1.0);
        let err = got
            .iter()
            .zip(expected.iter())
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / scale;
        worst = worst.max(err);
    }
    println!("max relative difference {worst:.2e}; {with_repulsion} states with |f_O| > 1 mN");
    assert!(
        worst <= 1e-10,
        "RNEA and Jacobian forms differ by {worst:e}"
    );
    assert!(
        with_repulsion > 200,
        "too few states exercise the repulsion: {with_repulsion}"
    );
}

#[test]
fn every_torque_is_finite_on_degenerate_and_random_states() {
    let robot = tact_testkit::wam();
    let mut controller =
        Superposition::new(Arc::clone(&robot), tray_skill(), tact_testkit::wam_params()).unwrap();
    let mut rng = StdRng::seed_from_u64(5);
    let lim = robot.limits().to_vec();
    let n = robot.dof_count();
    let mut faults = 0;
    for k in 0..100_000 {
        let time = k as f64 * 1e-3;
        let q: Vec<f64> = match k % 5 {
            0 => vec![0.0; n], // straight up: singular
            1 => lim
                .iter()
                .map(|l| {
                    if rng.random_bool(0.5) {
                        l.position_lower
                    } else {
                        l.position_upper
                    }
                })
                .collect(),
            _ => random_q(&robot, &mut rng),
        };
        let mut qd: Vec<f64> = lim
            .iter()
            .map(|l| rng.random_range(-2.0 * l.velocity..2.0 * l.velocity))
            .collect();
        let head = match k % 7 {
            0 => None,
            1 => {
                // A head inside the arm: at the tool.
                let mut d = RobotData::new(&robot);
                kinematics::forward_kinematics(&robot, &mut d, &q);
                let tool = robot
                    .link_index(&tact_testkit::wam_params().tool_link)
                    .unwrap();
                let p = d.link_in_world(tool).translation.vector;
                Some(HeadSample::new(
                    time,
                    HeadPose::new(p, UnitQuaternion::identity()),
                ))
            }
            2 => Some(HeadSample {
                time,
                position: Vector3::new(f64::NAN, 0.0, 1.0),
                orientation: UnitQuaternion::identity(),
            }),
            3 => Some(HeadSample::new(
                time,
                HeadPose::new(Vector3::new(1e6, -1e6, 1e6), UnitQuaternion::identity()),
            )),
            _ => Some(random_head(&mut rng, time)),
        };
        if k % 1000 == 999 {
            qd[0] = f64::NAN;
        }
        let tau = controller.cycle(&CycleInput {
            time,
            q: &q,
            qd: &qd,
            head,
        });
        assert!(
            tau.iter().all(|t| t.is_finite()),
            "non-finite torque at state {k}: {tau:?}"
        );
        for (t, l) in tau.iter().zip(&lim) {
            assert!(
                t.abs() <= l.effort,
                "torque {t} beyond its limit {}",
                l.effort
            );
        }
        faults = controller.telemetry().input_faults;
        // Mode (a) has two outcomes, and never falls back.
        let expected = if k % 1000 == 999 {
            CycleOutcome::InputFault(InputFault::NotFinite)
        } else {
            CycleOutcome::Solved
        };
        assert_eq!(controller.telemetry().outcome, expected, "state {k}");
        assert_eq!(controller.telemetry().fallbacks, 0);
        let r = controller.telemetry().risk;
        assert!((0.0..=1.0).contains(&r), "risk {r}");
    }
    assert_eq!(
        faults, 100,
        "each NaN velocity is counted as an input fault"
    );
}

/// A head within the collision margin of the robot (outside its bare shapes, inside the inflated ones) or
/// inside a shape is in contact: r = 1 whatever the gaze, and the repulsion pushes the robot away from the
/// head with the full f_max (SPEC: d = 0 gives r = 1). Before, the indicator re-measured d to the bare
/// surface and a head 1 cm from the arm, watching it, got r ≈ 0.007.
#[test]
fn a_head_within_the_margin_is_in_contact() {
    let robot = tact_testkit::wam();
    let params = tact_testkit::wam_params();
    let margin = params.collision_margin;
    let q = [0.0, 0.6, 0.0, 1.8, 0.0, 0.4, 0.0];
    let mut data = RobotData::new(&robot);
    kinematics::forward_kinematics(&robot, &mut data, &q);
    // A far point, its closest point on the bare geometry and the outward direction there.
    let far = Point3::new(1.5, 0.3, 0.6);
    let bare = tact_robot::collision::closest_point(&robot, &mut data, &far, 0.0).unwrap();
    let outward = -bare.direction.into_inner();
    for (depth, what) in [
        (0.5 * margin, "within the margin"),
        (-0.01, "inside a shape"),
    ] {
        let head = bare.point_in_world.coords + depth * outward;
        let mut c = Superposition::new(robot.clone(), tray_skill(), params.clone()).unwrap();
        // Looking straight at the robot: far away this gaze gives r ≈ 0.007.
        let pose = HeadPose::looking_along(head, &(-outward));
        let sample = HeadSample::new(0.0, pose);
        c.cycle(&CycleInput {
            time: 0.0,
            q: &q,
            qd: &[0.0; 7],
            head: Some(sample),
        });
        let t = c.telemetry();
        let f = Vector3::from(t.repulsion);
        println!(
            "{what}: r = {}, |f_O| = {:.2} N, f_O·outward = {:.2} N",
            t.risk,
            f.norm(),
            f.dot(&outward)
        );
        assert_eq!(t.risk, 1.0, "{what}");
        assert!((f.norm() - 30.0).abs() < 1e-9, "{what}: {f:?}");
        // The robot is pushed away from the head: against the outward normal (v = x_O − x_U points from
        // the head into the robot), for a head outside the bare shape.
        if depth > 0.0 {
            assert!(f.dot(&outward) < -0.9 * 30.0, "{what}: {f:?}");
        }
    }
}

/// Building errors carry their sources as types: the QP's refusal in mode (b), the risk monitor's in
/// both modes (through the shared front end).
#[test]
fn building_errors_carry_their_typed_sources() {
    use std::error::Error;
    use tact_control::{ControlError, Prioritized, PrioritizedParams};
    let robot = tact_testkit::wam();
    let mut qp = PrioritizedParams::default();
    qp.qp.safety_activation = -1.0;
    let err = Prioritized::new(
        Arc::clone(&robot),
        tray_skill(),
        tact_testkit::wam_params(),
        qp,
    )
    .unwrap_err();
    assert_eq!(
        err,
        ControlError::Qp(tact_qp::BuildError::BadSetting("safety_activation"))
    );
    let source = err.source().expect("a source").to_string();
    assert_eq!(source, "setting out of range: safety_activation");

    let mut params = tact_testkit::wam_params();
    params.monitor.risk.sigma_distance = 0.0;
    let err = Superposition::new(Arc::clone(&robot), tray_skill(), params).unwrap_err();
    assert_eq!(
        err,
        ControlError::Risk(tact_risk::SettingsError::NotPositive {
            name: "sigma_distance",
            value: 0.0
        })
    );
    assert!(err.source().is_some(), "{err}");
}
