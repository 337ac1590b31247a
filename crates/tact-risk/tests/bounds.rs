//! r ∈ [0, 1] and every output finite, over random and degenerate poses (proptest).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use proptest::prelude::*;
use tact_risk::{
    ClosestPoint, HeadPose, HeadSample, MonitorSettings, RiskIndicator, RiskMonitor, RiskParams,
    RiskState,
};

fn coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -3.0..3.0f64,
        1 => -1e-8..1e-8f64,
        1 => Just(0.0),
        1 => prop::num::f64::ANY,
    ]
}

fn vector() -> impl Strategy<Value = Vector3<f64>> {
    (coordinate(), coordinate(), coordinate()).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

fn quaternion() -> impl Strategy<Value = UnitQuaternion<f64>> {
    prop_oneof![
        4 => (coordinate(), coordinate(), coordinate(), coordinate()).prop_map(|(w, i, j, k)| {
            // Deliberately unchecked: degenerate (zero, NaN, non-unit) quaternions included.
            UnitQuaternion::new_unchecked(Quaternion::new(w, i, j, k))
        }),
        4 => (-4.0..4.0f64, -4.0..4.0f64, -4.0..4.0f64)
            .prop_map(|(r, p, y)| UnitQuaternion::from_euler_angles(r, p, y)),
    ]
}

fn assert_sound(state: &RiskState, max_force: f64) {
    assert!((0.0..=1.0).contains(&state.risk), "r = {}", state.risk);
    assert!(state.force.iter().all(|c| c.is_finite()));
    assert!(state.direction.iter().all(|c| c.is_finite()));
    // f_O = r f_max n with |n| ≤ 1 (compared per component: the squares in a norm of ~1e-162 N
    // would underflow).
    let expected = state.direction * (state.risk * max_force);
    assert!(
        (state.force - expected).amax() <= 1e-12 * max_force,
        "{state:?}"
    );
    assert!(state.phase_rate.is_finite() && (0.0..=2.0).contains(&state.phase_rate));
    assert!((state.phase_rate - (1.0 - state.risk) * 2.0).abs() < 1e-15);
    if let Some(g) = &state.geometry {
        assert!(g.distance.is_finite() && g.distance >= 0.0);
        assert!(g.gaze_angle.is_finite() && (0.0..=std::f64::consts::PI).contains(&g.gaze_angle));
        assert!(g.head_to_robot.iter().all(|c| c.is_finite()));
        assert!(g.gaze.iter().all(|c| c.is_finite()));
    }
    let n = state.direction.norm();
    assert!(n == 0.0 || (n - 1.0).abs() < 1e-12, "|n| = {n}");
}

/// The monitor's output: sound as the indicator's, except that f_O need not be r f_max n: the lost head's
/// repulsion is the lost-tracking setting's (none under the default protective stop), and between the
/// tracked and the lost values r and f_O are ramped, so |f_O| ≤ r f_max is what holds (α = (1 − r) α_max
/// still does: the ramp is linear in both).
fn assert_sound_monitored(state: &RiskState, max_force: f64) {
    let lost = RiskState {
        force: state.direction * (state.risk * max_force),
        ..*state
    };
    assert_sound(&lost, max_force);
    assert!(state.force.iter().all(|c| c.is_finite()));
    assert!(
        state.force.norm() <= state.risk * max_force * (1.0 + 1e-12) + 1e-12,
        "{state:?}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 4000,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn risk_in_unit_interval(
        x_u in vector(), q in quaternion(), x_o in vector(), fallback in vector()
    ) {
        let indicator = RiskIndicator::new(RiskParams::default()).unwrap();
        let state = indicator.evaluate(&HeadPose::new(x_u, q), &ClosestPoint::new(x_o, fallback));
        assert_sound(&state, 30.0);
    }

    #[test]
    fn monitor_outputs_finite(
        steps in prop::collection::vec(
            (prop::option::of((vector(), quaternion(), -0.05..0.05f64)), vector(), vector()),
            1..60,
        )
    ) {
        let mut monitor = RiskMonitor::new(MonitorSettings::default()).unwrap();
        for (k, (sample, x_o, fallback)) in steps.into_iter().enumerate() {
            let now = k as f64 * 0.01;
            let sample = sample.map(|(x, q, lag)| HeadSample {
                time: now - lag,
                position: x,
                orientation: q,
            });
            let out = monitor.update(now, sample, ClosestPoint::new(x_o, fallback));
            assert_sound_monitored(&out.risk, 30.0);
            prop_assert!(out.phase_time.is_finite() && out.phase_time >= 0.0);
            prop_assert!((0.0..=1.0).contains(&out.phase));
            prop_assert!(out.phase_time <= now + 1e-12);
        }
    }
}
