//! The parameters' serde form, the one schema of the CLI, Python and scenario files: every value survives
//! a round trip through JSON and TOML, a missing field takes its default, and an unknown key, variant or
//! type is refused naming it and what was expected.
use tact_control::prioritized::{SafetyReference, TaskMetric, TaskTarget};
use tact_control::{
    ControllerParams, NeverSeenPolicy, PrioritizedParams, ProtectiveParams, RobotDescription,
    TaskWeight,
};
use tact_qp::{JointLimitForm, Resolution};
use tact_risk::{HumanSpeed, PredictorSettings, SafetyPolicy, SeparationParams};
use tact_skill::Blend;

/// The Panda's parameters with a value off its default in every part.
fn controller() -> ControllerParams {
    let mut p = ControllerParams::for_robot(&RobotDescription::panda());
    p.damping = Some(12.5);
    p.blend = Blend::Mixed;
    p.tool_point = [0.01, -0.02, 0.105];
    p.monitor.tracker.never_seen = NeverSeenPolicy::NoUser;
    p.monitor.tracker.prediction = Some(PredictorSettings {
        horizon: 0.05,
        ..PredictorSettings::default()
    });
    p.monitor.risk.sigma_gaze = 0.7;
    p.monitor.clock.max_phase_time = 3.5;
    p.monitor.policy = SafetyPolicy::SpeedSeparation(SeparationParams {
        human_speed: HumanSpeed::Constant(1.6),
        ..SeparationParams::default()
    });
    p
}

fn prioritized() -> PrioritizedParams {
    let mut p = PrioritizedParams::default();
    p.qp.resolution = Resolution::Weighted;
    p.qp.joint_limits = JointLimitForm::Damper {
        gain: 8.0,
        speed_gain: Some(2.0),
    };
    p.qp.solver.time_limit = 1e-3;
    p.task_target = TaskTarget::Acceleration;
    p.safety_reference = SafetyReference::VirtualMass;
    p.task_metric = TaskMetric::Plain;
    p.task_weight = TaskWeight::Precision;
    p.barrier = true;
    p.barrier_gains = (90.0, 18.0);
    p.protective.retreat_speed = 0.2;
    p
}

#[test]
fn every_parameter_survives_a_round_trip_through_json_and_toml() {
    let c = controller();
    let json: ControllerParams = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
    assert_eq!(json, c);
    let toml_text = toml::to_string(&c).unwrap();
    assert_eq!(toml::from_str::<ControllerParams>(&toml_text).unwrap(), c);
    let p = prioritized();
    let json: PrioritizedParams =
        serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(json, p);
    assert_eq!(
        toml::from_str::<PrioritizedParams>(&toml::to_string(&p).unwrap()).unwrap(),
        p
    );
    // The names a user writes: the variants in kebab case, as the CLI and Python spell them.
    let value = serde_json::to_value(&c).unwrap();
    assert_eq!(value["monitor"]["tracker"]["never_seen"], "no-user");
    assert_eq!(value["blend"], "mixed");
    assert_eq!(
        serde_json::to_value(&p).unwrap()["safety_reference"],
        "virtual-mass"
    );
}

#[test]
fn a_missing_field_takes_its_default() {
    let p: PrioritizedParams =
        toml::from_str("barrier = true\n[protective]\nretreat_speed = 0.2\n").unwrap();
    let expected = PrioritizedParams {
        barrier: true,
        protective: ProtectiveParams {
            retreat_speed: 0.2,
            ..ProtectiveParams::default()
        },
        ..PrioritizedParams::default()
    };
    assert_eq!(p, expected);
    // ControllerParams has no robot-independent default: every field must be given (a user's keys are laid
    // over `ControllerParams::for_robot`'s, as the Python bindings do).
    let e = serde_json::from_str::<ControllerParams>(r#"{"virtual_mass": 2.0}"#).unwrap_err();
    assert!(e.to_string().contains("missing field"), "{e}");
}

#[test]
fn an_unknown_key_variant_or_type_is_refused_naming_it() {
    let refused = |text: &str| {
        serde_json::from_str::<PrioritizedParams>(text)
            .unwrap_err()
            .to_string()
    };
    let e = refused(r#"{"barier": true}"#);
    assert!(
        e.contains("unknown field `barier`") && e.contains("`barrier`, `barrier_distance`"),
        "{e}"
    );
    let e = refused(r#"{"protective": {"speed": 0.2}}"#);
    assert!(
        e.contains("unknown field `speed`") && e.contains("`retreat_speed`"),
        "{e}"
    );
    let e = refused(r#"{"task_target": "force"}"#);
    assert!(
        e.contains("unknown variant `force`, expected `wrench` or `acceleration`"),
        "{e}"
    );
    let e = refused(r#"{"barrier_distance": "far"}"#);
    assert!(
        e.contains(r#"invalid type: string "far", expected f64"#),
        "{e}"
    );
    let mut c = serde_json::to_value(controller()).unwrap();
    c["monitor"]["tracker"]["never_seen"] = "nobody".into();
    let e = serde_json::from_value::<ControllerParams>(c)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unknown variant `nobody`, expected `maximal-risk` or `no-user`"),
        "{e}"
    );
}
