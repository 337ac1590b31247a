//! The closed loop in MuJoCo: how much faster than real time a whole undisturbed tray run (1 kHz
//! control, MuJoCo at 1 ms, tact-sim's run loop as the CLI runs it, without its log) goes under each
//! mode, and the controller's share of it (tact-sim's own per-cycle clock around `step`).
use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;
use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact_sim::run::{RunSettings, TaskSetup, run_in_scene};
use tact_sim::scenario::ScenarioPlan;
use tact_sim::scene::Scene;
use tact_skill::Task;

/// One mode's runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClosedLoop {
    pub mode: String,
    pub simulated_s: f64,
    /// Wall time of each run \[s\] and the real-time factor of their median.
    pub wall_s: Vec<f64>,
    pub real_time_factor: f64,
    /// The controller's median cycle (tact-sim's clock around `step`) \[µs\], and the median
    /// run's wall time per step less that (MuJoCo, the metrics, the motion capture) \[µs\].
    pub cycle_p50_us: f64,
    pub rest_per_step_us: f64,
}

/// The undisturbed tray run of [`measure`] (the synthetic task, 7 demonstrations, seed 1): its
/// setup, scene, plan and run settings (no log).
pub fn undisturbed_tray() -> anyhow::Result<(TaskSetup, Scene, ScenarioPlan, RunSettings)> {
    let robot = Arc::new(tact_robot::wam::model()?);
    let setup = TaskSetup::synthetic(Arc::clone(&robot), Task::Tray, 7, 1)?;
    let scene = setup.build_scene()?;
    let plan = ScenarioPlan::undisturbed(setup.duration());
    let settings = RunSettings {
        keep_log: false,
        ..RunSettings::default()
    };
    Ok((setup, scene, plan, settings))
}

/// `runs` undisturbed tray runs under each mode ([`undisturbed_tray`]).
pub fn measure(runs: usize) -> anyhow::Result<Vec<ClosedLoop>> {
    let (setup, scene, plan, settings) = undisturbed_tray()?;
    let mut out = Vec::new();
    for kind in [
        ControllerKind::Superposition,
        ControllerKind::QpStrict,
        ControllerKind::QpWeighted,
    ] {
        let mut controller = build_controller(kind, &setup, &ControllerOptions::default())?;
        let mut walls = Vec::new();
        let mut results = Vec::new();
        for _ in 0..runs.max(1) {
            let start = Instant::now();
            let r = run_in_scene(
                &scene,
                &setup,
                controller.as_mut(),
                &plan,
                Default::default(),
                &settings,
            )?;
            walls.push(start.elapsed().as_secs_f64());
            results.push(r.metrics);
        }
        let mut order: Vec<usize> = (0..walls.len()).collect();
        order.sort_by(|&a, &b| walls[a].total_cmp(&walls[b]));
        let median = order[order.len() / 2];
        let m = &results[median];
        let simulated = m.steps as f64 * setup.scene.timestep;
        let wall = walls[median];
        out.push(ClosedLoop {
            mode: kind.name().to_string(),
            simulated_s: simulated,
            real_time_factor: simulated / wall,
            cycle_p50_us: m.cycle_us.p50,
            rest_per_step_us: wall / m.steps.max(1) as f64 * 1e6 - m.cycle_us.p50,
            wall_s: walls,
        });
    }
    Ok(out)
}
