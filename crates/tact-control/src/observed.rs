//! A controller with an observer: [`Observed`] runs a [`Controller`] unchanged and shows each
//! cycle to a [`CycleObserver`] (before and after the step), for measuring, checking or recording
//! a closed loop without writing a wrapper that delegates every method.
//!
//! ```
//! use std::sync::Arc;
//! use tact_control::{
//!     Controller, ControllerParams, CycleInput, CycleObserver, Instrumented, Observed, Superposition,
//! };
//! use tact_robot::RobotDescription;
//! use tact_skill::{LearnParams, Task, learn, synthetic};
//!
//! /// The largest torque magnitude seen [N·m].
//! #[derive(Default)]
//! struct Peak(f64);
//!
//! impl<C: Controller> CycleObserver<C> for Peak {
//!     fn after(&mut self, _controller: &C, _input: &CycleInput<'_>, torques: &[f64]) {
//!         let peak = torques.iter().fold(0.0_f64, |m, t| m.max(t.abs()));
//!         self.0 = self.0.max(peak);
//!     }
//!     fn reset(&mut self) {
//!         self.0 = 0.0;
//!     }
//! }
//!
//! let wam = RobotDescription::wam();
//! let robot = Arc::new(wam.model().unwrap());
//! let demos = synthetic::generate(Task::Tray, 7, 3).unwrap();
//! let skill = Arc::new(learn(&demos, &LearnParams { states: 6, ..LearnParams::default() }).unwrap());
//! let mode_a = Superposition::new(robot, skill, ControllerParams::for_robot(&wam)).unwrap();
//! let mut c = Observed::new(mode_a, Peak::default());
//! let (q, qd) = ([0.0, 0.6, 0.0, 1.7, 0.0, 0.3, 0.0], [0.0; 7]);
//! let mut tau = [0.0; 7];
//! for k in 0..10 {
//!     c.step(&CycleInput { time: k as f64 * 1e-3, q: &q, qd: &qd, head: None }, &mut tau);
//! }
//! assert_eq!(c.mode(), "superposition");
//! assert!(c.observer().0 > 0.0); // gravity alone needs torque
//! assert_eq!(c.observer().0, c.torques().iter().fold(0.0_f64, |m, t| m.max(t.abs())));
//! ```
//!
//! The wrapper itself allocates nothing in its step (it calls the observer's `before`, the
//! controller's `step` and the observer's `after`); what the observer does is its own.
use crate::interface::{
    Controller, CycleInput, Instrumented, InstrumentedController, ModeValue, Telemetry,
};

/// What an [`Observed`] controller shows each cycle: the controller as it is before its step and
/// after it, with the cycle's input. An observer sees the controller only through `&C`, so it
/// cannot change what the controller does.
pub trait CycleObserver<C: ?Sized> {
    /// Before `controller` steps on `input`. Does nothing by default.
    fn before(&mut self, controller: &C, input: &CycleInput<'_>) {
        let _ = (controller, input);
    }

    /// After `controller` stepped on `input` and output `torques`: its telemetry and mode fields (when
    /// it has them) are this cycle's.
    fn after(&mut self, controller: &C, input: &CycleInput<'_>, torques: &[f64]);

    /// When the controller is reset (after its own reset). Does nothing by default.
    fn reset(&mut self) {}
}

/// A [`Controller`] that runs `C` and shows each cycle to the observer `O`. Every method but
/// [`Controller::step`] and [`Controller::reset`] is `C`'s (its [`Instrumented`] report too); `step` is
/// `O::before`, `C::step`, `O::after`; `reset` resets `C`, then `O`.
#[derive(Debug, Clone)]
pub struct Observed<C, O> {
    controller: C,
    observer: O,
}

impl<C, O> Observed<C, O> {
    /// `controller`, watched by `observer`.
    pub fn new(controller: C, observer: O) -> Self {
        Self {
            controller,
            observer,
        }
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The controller, to change its settings between cycles.
    pub fn controller_mut(&mut self) -> &mut C {
        &mut self.controller
    }

    /// The observer.
    pub fn observer(&self) -> &O {
        &self.observer
    }

    /// The observer, e.g. to take what it recorded.
    pub fn observer_mut(&mut self) -> &mut O {
        &mut self.observer
    }

    /// The controller and the observer.
    pub fn into_parts(self) -> (C, O) {
        (self.controller, self.observer)
    }
}

impl<C: Controller, O: CycleObserver<C>> Controller for Observed<C, O> {
    fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]) {
        self.observer.before(&self.controller, input);
        self.controller.step(input, torques);
        self.observer.after(&self.controller, input, torques);
    }

    fn reset(&mut self) {
        self.controller.reset();
        self.observer.reset();
    }

    fn instrumented(&self) -> Option<&dyn Instrumented> {
        self.controller.instrumented()
    }
}

impl<C: InstrumentedController, O: CycleObserver<C>> InstrumentedController for Observed<C, O> {
    fn cycle(&mut self, input: &CycleInput<'_>) -> &[f64] {
        self.observer.before(&self.controller, input);
        self.controller.cycle(input);
        self.observer
            .after(&self.controller, input, self.controller.torques());
        self.controller.torques()
    }
}

impl<C: Instrumented, O> Instrumented for Observed<C, O> {
    fn mode(&self) -> &'static str {
        self.controller.mode()
    }

    fn torques(&self) -> &[f64] {
        self.controller.torques()
    }

    fn telemetry(&self) -> &Telemetry {
        self.controller.telemetry()
    }

    fn visit_mode_fields(&self, visit: &mut dyn FnMut(&'static str, ModeValue)) {
        self.controller.visit_mode_fields(visit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Outputs the cycle's time on every joint.
    struct Clock {
        tau: [f64; 2],
        telemetry: Telemetry,
        resets: u32,
    }

    impl Controller for Clock {
        fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]) {
            self.tau = [input.time; 2];
            self.telemetry.time = input.time;
            torques.copy_from_slice(&self.tau);
        }
        fn reset(&mut self) {
            self.tau = [0.0; 2];
            self.resets += 1;
        }
        fn instrumented(&self) -> Option<&dyn Instrumented> {
            Some(self)
        }
    }

    impl InstrumentedController for Clock {
        fn cycle(&mut self, input: &CycleInput<'_>) -> &[f64] {
            self.tau = [input.time; 2];
            self.telemetry.time = input.time;
            &self.tau
        }
    }

    impl Instrumented for Clock {
        fn mode(&self) -> &'static str {
            "clock"
        }
        fn torques(&self) -> &[f64] {
            &self.tau
        }
        fn telemetry(&self) -> &Telemetry {
            &self.telemetry
        }
        fn visit_mode_fields(&self, visit: &mut dyn FnMut(&'static str, ModeValue)) {
            visit("resets", ModeValue::Count(u64::from(self.resets)));
        }
    }

    /// Each cycle's torque before and after the step, in a buffer of fixed size.
    #[derive(Default)]
    struct Log {
        seen: [(f64, f64); 4],
        cycles: usize,
        resets: u32,
    }

    impl CycleObserver<Clock> for Log {
        fn before(&mut self, c: &Clock, _input: &CycleInput<'_>) {
            self.seen[self.cycles].0 = c.torques()[0];
        }
        fn after(&mut self, c: &Clock, input: &CycleInput<'_>, torques: &[f64]) {
            assert_eq!(c.telemetry().time, input.time);
            assert_eq!(torques, c.torques());
            self.seen[self.cycles].1 = torques[0];
            self.cycles += 1;
        }
        fn reset(&mut self) {
            self.cycles = 0;
            self.resets += 1;
        }
    }

    #[test]
    fn observes_every_cycle_and_delegates_the_rest() {
        let clock = Clock {
            tau: [0.0; 2],
            telemetry: Telemetry::default(),
            resets: 0,
        };
        let mut c = Observed::new(clock, Log::default());
        let (q, qd) = ([0.0; 2], [0.0; 2]);
        let input = |time| CycleInput {
            time,
            q: &q,
            qd: &qd,
            head: None,
        };
        let mut tau = [0.0; 2];
        c.step(&input(1.0), &mut tau);
        assert_eq!(tau, [1.0, 1.0]);
        c.step(&input(2.0), &mut tau);
        assert_eq!(tau, [2.0, 2.0]);
        assert_eq!(c.observer().seen[..2], [(0.0, 1.0), (1.0, 2.0)]);
        assert_eq!(
            (c.mode(), c.torques(), c.telemetry().time),
            ("clock", &[2.0, 2.0][..], 2.0)
        );
        assert_eq!(c.instrumented().map(|i| i.mode()), Some("clock"));

        c.reset();
        assert_eq!((c.controller().resets, c.observer().resets), (1, 1));
        assert_eq!(c.observer().cycles, 0);
        let mut fields = Vec::new();
        c.visit_mode_fields(&mut |name, v| fields.push((name, v)));
        assert_eq!(fields, [("resets", ModeValue::Count(1))]);

        // Boxed, as tact-sim's factory returns controllers.
        let (clock, log) = c.into_parts();
        let mut b = Observed::new(
            Box::new(clock) as Box<dyn InstrumentedController + Send>,
            Peak(0.0),
        );
        b.step(&input(3.0), &mut tau);
        assert_eq!((b.torques(), b.observer().0), (&[3.0, 3.0][..], 3.0));
        assert_eq!(log.resets, 1);
    }

    struct Peak(f64);

    impl<C: Controller + ?Sized> CycleObserver<C> for Peak {
        fn after(&mut self, _c: &C, _input: &CycleInput<'_>, torques: &[f64]) {
            self.0 = torques.iter().fold(self.0, |m, t| m.max(*t));
        }
    }
}
