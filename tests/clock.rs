//! One clock in closed loop (issue 11): the controller's phase clock runs at the skill's training scale, so
//! an undisturbed movement on the simulated WAM completes (its phase time reaches the end of the mean
//! demonstration) after the demonstrations' mean duration, within 0.2 %, at 1 kHz and at 500 Hz. Before, the
//! training's phase times ran 1.0101 times faster than the controller's clock, and every movement took 1 %
//! longer than demonstrated.
use std::sync::Arc;

use tact::sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact::sim::run::{RunSettings, TaskSetup, run};
use tact::sim::scenario::ScenarioPlan;
use tact::skill::Task;

fn completion(setup: &TaskSetup, kind: ControllerKind) -> f64 {
    let mut controller = build_controller(kind, setup, &ControllerOptions::default()).unwrap();
    let plan = ScenarioPlan::undisturbed(setup.duration());
    let r = run(
        setup,
        controller.as_mut(),
        &plan,
        Default::default(),
        &RunSettings::default(),
    )
    .unwrap();
    r.metrics.completion_time_s.expect("the movement completes")
}

#[test]
fn an_undisturbed_movement_takes_the_demonstrations_mean_duration() {
    let robot = tact_testkit::wam();
    for task in [Task::Tray, Task::Ironing] {
        let setup = TaskSetup::synthetic(Arc::clone(&robot), task, 7, 3).unwrap();
        let duration = setup.duration();
        for (rate, kind) in [
            (1000.0, ControllerKind::Superposition),
            (1000.0, ControllerKind::QpStrict),
            (500.0, ControllerKind::Superposition),
            (500.0, ControllerKind::QpStrict),
        ] {
            let mut s = setup.clone();
            s.set_rate(rate).unwrap();
            let took = completion(&s, kind);
            println!(
                "{task:?}, {} at {rate} Hz: completes after {took:.4} s, the demonstrations' mean duration {duration:.4} s ({:+.3} %)",
                kind.name(),
                100.0 * (took / duration - 1.0)
            );
            assert!((took / duration - 1.0).abs() < 2e-3, "{task:?} {rate} Hz");
        }
    }
}
