//! What runs in the robot's 1 kHz callback, apart from the network: tact's controller on the measured
//! q and q̇ and the latest head sample, its torque turned into the robot's convention and kept within the
//! robot's torque-rate limit, and the cycle recorded into memory allocated before the run.
//!
//! The robot's convention: the arm's controller adds the gravity torque g(q) of its own model to every
//! command, so the command is τ_c = τ − g(q), with τ tact's full joint torque (which holds the arm
//! against gravity itself, as in simulation) and g(q) from tact's model of the arm. The robot refuses a
//! command whose rate exceeds τ̇_max (1000 N·m/s on a Franka) and expects the first command to be 0, so
//! each cycle's command moves at most τ̇_max·T from the previous one (T = 1 ms, the nominal period, also
//! after a missed cycle: the robot differences consecutive commands), starting from 0.
//!
//! Nothing here allocates once [`TorqueCycle::new`] returned, takes a lock, or blocks: the head arrives
//! through a [`HeadSlot`], whose reader never waits.
use std::sync::Arc;
use std::time::Instant;

use tact_control::{Controller, CycleInput, ModeValue, Telemetry};
use tact_risk::HeadSample;
use tact_robot::{RobotData, RobotModel, rnea};
use tact_sim::metrics::RunCounters;

use crate::slot::{HeadSlot, SharedClock};

/// The arm's joints.
pub const DOF: usize = 7;

/// The robot's control period \[s\].
pub const PERIOD: f64 = 1e-3;

/// How many of a mode's own log fields a cycle records (mode (b) has the most, fewer than this).
pub const MODE_FIELDS: usize = 32;

/// What one callback did, recorded for the run's log and metrics (written out after the run).
#[derive(Debug, Clone, Copy)]
pub struct CycleSample {
    /// Controller time: the robot's periods summed from the first callback \[s\].
    pub time: f64,
    /// The robot's period before this callback (0 for the first) \[s\].
    pub period: f64,
    /// Measured joint positions \[rad\].
    pub q: [f64; DOF],
    /// Measured joint velocities [rad/s].
    pub qd: [f64; DOF],
    /// tact's joint torques τ, gravity included [N·m].
    pub tau: [f64; DOF],
    /// The command sent, τ − g(q) after the rate limit [N·m].
    pub command: [f64; DOF],
    /// The head sample the controller received this cycle, if one arrived.
    pub head: Option<HeadSample>,
    /// The controller's report of the cycle.
    pub telemetry: Telemetry,
    /// The mode's own fields ([`tact_control::Instrumented::visit_mode_fields`]), the first
    /// [`CycleSample::mode_fields`] of them.
    pub mode: [f64; MODE_FIELDS],
    pub mode_fields: usize,
    /// Time the callback's work took (controller, gravity, limit, record) \[µs\].
    pub compute_us: f64,
    /// Whether the rate limit changed the command this cycle.
    pub rate_limited: bool,
}

/// The counts a run reports besides its samples.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CycleCounts {
    /// Callbacks run.
    pub cycles: u64,
    /// Cycles the robot skipped: Σ (period/T − 1) over periods longer than T.
    pub missed_cycles: u64,
    /// Cycles whose command the rate limit changed.
    pub rate_limited_cycles: u64,
    /// The largest |τ_c(k) − τ_c(k−1)|/T sent [N·m/s].
    pub peak_command_rate: f64,
    /// The largest rate tact's own torque asked for, before the limit [N·m/s].
    pub peak_requested_rate: f64,
    /// Cycles whose torque was not finite (the last command was held instead).
    pub non_finite: u64,
    /// Cycles not recorded because the preallocated record was full.
    pub unrecorded: u64,
}

/// A controller in the robot's callback: tact's own (whose report, [`Controller::instrumented`], is
/// recorded each cycle) or a user's.
pub struct TorqueCycle<C: Controller> {
    controller: C,
    robot: Arc<RobotModel>,
    data: RobotData,
    head: Arc<HeadSlot>,
    head_seen: u64,
    clock: Option<Arc<SharedClock>>,
    rate_limit: f64,
    time: f64,
    first: bool,
    command: [f64; DOF],
    unlimited: [f64; DOF],
    samples: Vec<CycleSample>,
    counts: CycleCounts,
    counters_at_start: RunCounters,
}

impl<C: Controller> TorqueCycle<C> {
    /// A cycle of `controller` on `robot` (7 dofs: a Franka), with the head from `head`, commands kept
    /// within `rate_limit` [N·m/s], and room for `capacity` cycles of record. The controller is reset.
    pub fn new(
        mut controller: C,
        robot: Arc<RobotModel>,
        head: Arc<HeadSlot>,
        rate_limit: f64,
        capacity: usize,
    ) -> Self {
        controller.reset();
        let counters_at_start = RunCounters::of_controller(&controller);
        let data = RobotData::new(&robot);
        Self {
            controller,
            robot,
            data,
            head,
            head_seen: 0,
            clock: None,
            rate_limit,
            time: 0.0,
            first: true,
            command: [0.0; DOF],
            unlimited: [0.0; DOF],
            samples: Vec::with_capacity(capacity),
            counts: CycleCounts::default(),
            counters_at_start,
        }
    }

    /// With `clock` set to the controller time at the start of every cycle (for a head source that
    /// stamps samples on the controller's clock).
    pub fn with_clock(mut self, clock: Arc<SharedClock>) -> Self {
        self.clock = Some(clock);
        self
    }

    /// The controller time of the last cycle \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// One callback: the robot's `period` since the last one \[s\] (0 at the first), the measured
    /// state; returns the command τ − g(q), rate-limited.
    pub fn step(&mut self, period: f64, q: &[f64; DOF], qd: &[f64; DOF]) -> [f64; DOF] {
        let started = Instant::now();
        if self.first {
            self.first = false;
        } else {
            self.time += period;
            let periods = (period / PERIOD).round();
            if periods > 1.0 {
                self.counts.missed_cycles += periods as u64 - 1;
            }
        }
        self.counts.cycles += 1;
        if let Some(clock) = &self.clock {
            clock.set(self.time);
        }
        let head = self.head.read_newer(self.head_seen).map(|(n, s)| {
            self.head_seen = n;
            s
        });
        let input = CycleInput {
            time: self.time,
            q,
            qd,
            head,
        };
        let mut tau = [0.0; DOF];
        self.controller.step(&input, &mut tau);
        let gravity = rnea::gravity_torques(&self.robot, &mut self.data, q);
        let step = self.rate_limit * PERIOD;
        let mut limited = false;
        let finite = tau.iter().all(|t| t.is_finite());
        if !finite {
            self.counts.non_finite += 1;
        }
        let mut peak_requested = 0.0f64;
        let mut peak_sent = 0.0f64;
        for i in 0..DOF {
            let wanted = if finite {
                tau[i] - gravity[i]
            } else {
                self.command[i]
            };
            peak_requested = peak_requested.max((wanted - self.unlimited[i]).abs() / PERIOD);
            self.unlimited[i] = wanted;
            let sent = wanted.clamp(self.command[i] - step, self.command[i] + step);
            limited |= sent != wanted;
            peak_sent = peak_sent.max((sent - self.command[i]).abs() / PERIOD);
            self.command[i] = sent;
        }
        // The first request is measured from 0 like the first command, so it is not a rate of tact's.
        if self.counts.cycles > 1 {
            self.counts.peak_requested_rate = self.counts.peak_requested_rate.max(peak_requested);
        }
        self.counts.peak_command_rate = self.counts.peak_command_rate.max(peak_sent);
        if limited {
            self.counts.rate_limited_cycles += 1;
        }
        if self.samples.len() < self.samples.capacity() {
            let mut mode = [0.0; MODE_FIELDS];
            let mut fields = 0;
            let telemetry = match self.controller.instrumented() {
                Some(i) => {
                    i.visit_mode_fields(&mut |_, v: ModeValue| {
                        if fields < MODE_FIELDS {
                            mode[fields] = v.code();
                            fields += 1;
                        }
                    });
                    *i.telemetry()
                }
                // A controller that reports nothing: its phase taken as real time, as tact-sim's loop
                // records it.
                None => Telemetry {
                    time: self.time,
                    phase_time: self.time,
                    risk: f64::NAN,
                    phase_rate: f64::NAN,
                    outcome: tact_control::CycleOutcome::Solved,
                    ..Telemetry::default()
                },
            };
            self.samples.push(CycleSample {
                time: self.time,
                period,
                q: *q,
                qd: *qd,
                tau,
                command: self.command,
                head,
                telemetry,
                mode,
                mode_fields: fields,
                compute_us: started.elapsed().as_secs_f64() * 1e6,
                rate_limited: limited,
            });
        } else {
            self.counts.unrecorded += 1;
        }
        self.command
    }

    /// The controller's own counts (fallbacks, the protective reaction's transitions) when the run
    /// started, after its reset: the run's metrics report what it added to them.
    pub fn counters_at_start(&self) -> RunCounters {
        self.counters_at_start
    }

    /// The counts so far.
    pub fn counts(&self) -> CycleCounts {
        self.counts
    }

    /// The recorded cycles, the counts and the controller, after the run.
    pub fn finish(self) -> (Vec<CycleSample>, CycleCounts, C) {
        (self.samples, self.counts, self.controller)
    }
}
