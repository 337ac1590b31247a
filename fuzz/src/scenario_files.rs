//! The scenario-file target: the shipped TOML scenarios and a user's own, mutated, parsed as
//! `--scenario PATH.toml` reads them, planned, and run through the faulty motion capture.
use std::path::Path;

use crate::files::{FileTarget, all_finite, text};
use crate::mutate::Syntax;
use crate::runner::Outcome;

/// The shipped scenario files (compiled in, so the target needs no checkout at run time).
const SCENARIO_FILES: [&str; 6] = [
    include_str!("../../scenarios/walk-through.toml"),
    include_str!("../../scenarios/push-vertical.toml"),
    include_str!("../../scenarios/tracking-dropout.toml"),
    include_str!("../../scenarios/faults/latency-100ms.toml"),
    include_str!("../../scenarios/faults/jumps-1m.toml"),
    include_str!("../../scenarios/faults/nan-poses.toml"),
];

/// A user's file with waypoints, a push and every kind of tracking fault.
const WAYPOINTS_FILE: &str = r#"times = "seconds"
gaze = { toward-point = [0.5, 0.0, 0.8] }

[[head.waypoints]]
t = 0.0
position = [1.2, 0.8, 1.0]

[[head.waypoints]]
t = 2.0
position = [0.7, -0.4, 1.1]

[[push]]
force = 12.0
direction = [0.0, 1.0, 0.0]
from = 0.5
to = 1.5

[tracking]
dropouts = [[1.0, 0.5]]
loss = 0.1
latency = 0.05
latency-jitter = 0.01
out-of-order = 0.1
duplicates = 0.1
nan-poses = 0.05
jumps = 0.05
jump-size = 1.0
"#;

pub fn scenario_file() -> FileTarget {
    let mut seeds: Vec<Vec<u8>> = SCENARIO_FILES
        .iter()
        .map(|t| t.as_bytes().to_vec())
        .collect();
    seeds.push(WAYPOINTS_FILE.as_bytes().to_vec());
    FileTarget {
        name: "scenario-file",
        syntax: Syntax::Csv,
        seeds,
        exec: exec_scenario_file,
    }
}

/// The file parsed as `--scenario PATH.toml` reads it, planned on a path, sampled as the simulator
/// samples it, and its faults run through the simulated motion capture (whose NaN poses are the
/// fault itself, so only the plan must stay finite).
pub fn exec_scenario_file(bytes: &[u8], points: usize, _: &Path) -> Outcome {
    use nalgebra::Vector3;
    use tact_sim::mocap::{MocapSettings, MotionCapture};
    let file = match tact_sim::scenario::ScenarioFile::parse(
        Path::new("fuzz.toml"),
        text(bytes).into_owned(),
    ) {
        Ok(f) => f,
        Err(e) => return Outcome::err(e),
    };
    let points = [0usize, 2, 300][points % 3];
    let path: Vec<Vector3<f64>> = (0..points)
        .map(|k| {
            let s = k as f64 / points.max(2) as f64;
            Vector3::new(0.5 + 0.1 * s, 0.4 - 0.8 * s, 0.5)
        })
        .collect();
    let (duration, step) = (3.0, 1e-3);
    let plan = tact_sim::scenario::ScenarioPlan::from_spec(&file.spec, duration, &path, step);
    let mut mocap = MotionCapture::with_faults(MocapSettings::default(), 1, plan.faults);
    for k in 0..=400 {
        let t = duration * 1.25 * k as f64 / 400.0;
        let pose = plan.head_pose(t);
        let visible = plan.visible(t);
        if !all_finite(pose.position.iter())
            || !all_finite(pose.orientation.coords.iter())
            || !all_finite(plan.push_at(t).iter())
        {
            return Outcome::Bad(format!("the plan at t = {t}"));
        }
        let _ = mocap.poll(t, &pose, visible);
    }
    Outcome::Ok
}
