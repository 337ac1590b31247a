//! Runs the undisturbed tray closed loop in MuJoCo repeatedly (for a profiler):
//! `cargo run --release -p solver-bench --example closed_loop_profile -- [superposition|qp-strict] [runs]`
use std::time::Instant;

use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact_sim::run::run_in_scene;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let kind = if args.get(1).map(String::as_str) == Some("qp-strict") {
        ControllerKind::QpStrict
    } else {
        ControllerKind::Superposition
    };
    let runs: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let (setup, scene, plan, settings) = solver_bench::closed_loop::undisturbed_tray()?;
    let mut controller = build_controller(kind, &setup, &ControllerOptions::default())?;
    for _ in 0..runs {
        let start = Instant::now();
        let r = run_in_scene(
            &scene,
            &setup,
            controller.as_mut(),
            &plan,
            Default::default(),
            &settings,
        )?;
        let wall = start.elapsed().as_secs_f64();
        println!(
            "{} steps, {:.1} µs per step, cycle p50 {:.2} µs",
            r.metrics.steps,
            wall / r.metrics.steps as f64 * 1e6,
            r.metrics.cycle_us.p50
        );
    }
    Ok(())
}
