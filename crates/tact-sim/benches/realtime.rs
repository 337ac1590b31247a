//! How much faster than real time a whole tray run (undisturbed, 1 kHz control, MuJoCo at 1 ms) runs under
//! each control mode. Criterion reports the wall time of one run; the real-time factor printed beside it is
//! the simulated time divided by that median.
use std::sync::Arc;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact_sim::run::{RunSettings, TaskSetup, run_in_scene};
use tact_sim::scenario::ScenarioPlan;
use tact_sim::scene::build_scene;
use tact_skill::Task;

fn realtime(c: &mut Criterion) {
    let robot = Arc::new(tact_robot::wam::model().unwrap());
    let setup = TaskSetup::synthetic(Arc::clone(&robot), Task::Tray, 7, 1).unwrap();
    let scene = build_scene(&robot, &setup.scene).unwrap();
    let plan = ScenarioPlan::undisturbed(setup.duration());
    let settings = RunSettings {
        keep_log: false,
        ..RunSettings::default()
    };
    let mut group = c.benchmark_group("tray run");
    group.sample_size(10);
    for kind in [
        ControllerKind::Superposition,
        ControllerKind::QpStrict,
        ControllerKind::QpWeighted,
    ] {
        let mut controller = build_controller(kind, &setup, &ControllerOptions::default()).unwrap();
        let mut simulated = 0.0;
        let mut walls = Vec::new();
        group.bench_function(kind.name(), |b| {
            b.iter(|| {
                let start = Instant::now();
                let r = run_in_scene(
                    &scene,
                    &setup,
                    controller.as_mut(),
                    &plan,
                    Default::default(),
                    &settings,
                )
                .unwrap();
                walls.push(start.elapsed().as_secs_f64());
                simulated = r.metrics.steps as f64 * setup.scene.timestep;
            })
        });
        walls.sort_by(f64::total_cmp);
        let median = walls[walls.len() / 2];
        println!(
            "{}: {simulated:.2} s simulated, median wall {median:.3} s, {:.0}x real time",
            kind.name(),
            simulated / median
        );
    }
    group.finish();
}

criterion_group!(benches, realtime);
criterion_main!(benches);
