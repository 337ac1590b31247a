//! The metrics of one run, as `metrics.json` carries them.
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use tact_control::{Controller, ProtectiveCounters, ProtectiveState, Telemetry};
use tact_robot::RobotModel;

use crate::quality::TaskQuality;

/// Percentiles of the controller's cycle time \[µs\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct CycleTimes {
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
}

/// The metrics of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Smallest distance from the head's centre to the robot's collision geometry (no margin) \[m\].
    pub min_head_distance_m: f64,
    /// Sim time at which the phase clock reached the movement's nominal duration \[s\]; `None` if it never
    /// did within the run's time limit.
    pub completion_time_s: Option<f64>,
    /// Distance from the tool's final position to the last attractor μ_K \[m\].
    pub final_error_m: f64,
    /// Largest distance from a point of this run's tool path to the undisturbed path (the same task,
    /// controller and seed with no user) \[m\]; 0 for the undisturbed run.
    pub max_deviation_m: f64,
    /// Largest |τ_i| over the run [N·m].
    pub peak_torque_nm: f64,
    /// ∫ r dt \[s\].
    pub risk_integral_s: f64,
    /// Lowest phase rate α over the run [1/s].
    pub min_phase_rate: f64,
    /// Time the movement stood still: the phase rate α below [`STOPPED_PHASE_RATE`] \[s\].
    #[serde(default)]
    pub stopped_s: f64,
    /// Cycles on which the controller fell back to its safe torque: the run's share of
    /// [`Telemetry::fallbacks`] (mode (b); always 0 in mode (a); input faults are not fallbacks).
    pub fallbacks: u64,
    /// Times mode (b)'s protective reaction fired in the run (`tact_control::protective`: the barrier
    /// could not be met; 0 without the barrier and in mode (a)).
    #[serde(default)]
    pub protective_reactions: u64,
    /// Time the protective reaction held the movement (retreat and hold) \[s\].
    #[serde(default)]
    pub protective_s: f64,
    /// The reaction's transitions in the run (`tact_control::ProtectiveCounters`, docs/method.md
    /// §4.10): entries into retreat (the firings and the re-entries from hold), ...
    #[serde(default)]
    pub protective_retreats: u64,
    /// ... entries into hold, ...
    #[serde(default)]
    pub protective_holds: u64,
    /// ... re-entries from hold into retreat, ...
    #[serde(default)]
    pub protective_re_entries: u64,
    /// ... retreats that failed (moving away no longer increased the distance), ...
    #[serde(default)]
    pub protective_failed_retreats: u64,
    /// ... resumes after which it fired again within its probation (a head that stays), ...
    #[serde(default)]
    pub protective_failed_resumes: u64,
    /// ... and escalations to a protective stop.
    #[serde(default)]
    pub protective_escalations: u64,
    /// Largest change of a joint torque between two cycles, per second, |τ_i(k) − τ_i(k−1)|/dt
    /// [N·m/s] (a real arm refuses more than its own limit: 1000 N·m/s on the Franka).
    #[serde(default)]
    pub max_torque_rate_nm_per_s: f64,
    /// Steps with at least one torque at its limit.
    pub saturated_steps: u64,
    /// Largest joint limit violation \[rad\] (0 when the limits held).
    pub joint_limit_violation_rad: f64,
    /// The speed at which the robot's point nearest the true head moved toward it at the closest
    /// approach \[m/s\] (negative: away; 0 when no head came near).
    pub approach_speed_at_closest_m_per_s: f64,
    /// Cycles with the true head's centre nearer the bare geometry than the protective distance
    /// (`RunSettings::protective_distance`: d_min plus the collision margin).
    pub cycles_inside_protective_distance: u64,
    /// Cycles in contact with the true head (its sphere touching or inside the bare geometry: the centre
    /// within the head's radius) while the robot's nearest point moved toward it faster than 1 cm/s.
    pub contact_while_approaching: u64,
    /// Controller cycle time.
    pub cycle_us: CycleTimes,
    /// Steps simulated.
    pub steps: usize,
    /// Whether the run stayed within what the task allows ([`crate::quality`]): the Mahalanobis
    /// deviation from the undisturbed run and the task's own success criteria.
    #[serde(flatten)]
    pub quality: TaskQuality,
}

/// The controller's running counts ([`Telemetry`]'s, which a reset need not clear) that a run's
/// metrics report as the run's share: the count at its end less the count at its start.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunCounters {
    pub fallbacks: u64,
    pub protective_reactions: u64,
    pub transitions: ProtectiveCounters,
}

impl RunCounters {
    /// The counts a controller's report carries.
    pub fn of(telemetry: &Telemetry) -> Self {
        Self {
            fallbacks: telemetry.fallbacks,
            protective_reactions: telemetry.protective_reactions,
            transitions: telemetry.protective_counters,
        }
    }

    /// The counts of `controller`'s report; zero for a controller that reports none.
    pub fn of_controller(controller: &(impl Controller + ?Sized)) -> Self {
        controller
            .instrumented()
            .map_or(Self::default(), |i| Self::of(i.telemetry()))
    }
}

impl Metrics {
    /// Sets every counter `metrics.json` reports from the controller's counts at the run's start
    /// (`before`) and end (`after`).
    pub fn set_counters(&mut self, before: &RunCounters, after: &RunCounters) {
        let (b, a) = (&before.transitions, &after.transitions);
        self.fallbacks = after.fallbacks.saturating_sub(before.fallbacks);
        self.protective_reactions = after
            .protective_reactions
            .saturating_sub(before.protective_reactions);
        self.protective_retreats = a.retreats.saturating_sub(b.retreats);
        self.protective_holds = a.holds.saturating_sub(b.holds);
        self.protective_re_entries = a.re_entries.saturating_sub(b.re_entries);
        self.protective_failed_retreats = a.failed_retreats.saturating_sub(b.failed_retreats);
        self.protective_failed_resumes = a.failed_resumes.saturating_sub(b.failed_resumes);
        self.protective_escalations = a.escalations.saturating_sub(b.escalations);
    }
}

/// Below this phase rate the movement counts as stopped \[1/s\]: 1 % of the default α_max (2 1/s), so
/// that a protective stop (α = 0) and the paper's near-halt (r → 1) both count.
pub const STOPPED_PHASE_RATE: f64 = 0.02;

/// The true head against the robot in one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadApproach {
    /// From the head's centre to the bare geometry \[m\] (0 inside).
    pub distance: f64,
    /// The velocity of the robot's nearest material point toward the head \[m/s\].
    pub speed_toward: f64,
}

impl HeadApproach {
    /// No head near.
    pub const FAR: Self = Self {
        distance: f64::INFINITY,
        speed_toward: 0.0,
    };
}

/// The approach speed above which contact counts as the robot approaching \[m/s\] (1 cm/s).
pub const APPROACHING: f64 = 0.01;

/// Accumulates [`Metrics`] step by step.
#[derive(Debug)]
pub struct MetricsRecorder {
    limits: Vec<(f64, f64)>,
    reference: Option<crate::nearest::NearestPath>,
    min_distance: f64,
    max_deviation: f64,
    peak_torque: f64,
    /// The previous step's torques, for the torque rate (empty before the first step).
    last_tau: Vec<f64>,
    max_torque_rate: f64,
    risk_integral: f64,
    min_phase_rate: f64,
    stopped: f64,
    protective: f64,
    saturated_steps: u64,
    limit_violation: f64,
    cycle_us: Vec<f64>,
    last_tool: Vector3<f64>,
    protective_distance: f64,
    head_radius: f64,
    speed_at_closest: f64,
    inside_protective: u64,
    contact_approaching: u64,
}

impl MetricsRecorder {
    /// A recorder for `robot`, sized for `steps`, with the undisturbed path to measure deviation from.
    pub fn new(robot: &RobotModel, steps: usize, reference: Option<Vec<Vector3<f64>>>) -> Self {
        Self {
            limits: robot
                .limits()
                .iter()
                .map(|l| (l.position_lower, l.position_upper))
                .collect(),
            reference: reference.map(|r| crate::nearest::NearestPath::new(&r)),
            min_distance: f64::INFINITY,
            max_deviation: 0.0,
            peak_torque: 0.0,
            last_tau: Vec::with_capacity(robot.dof_count()),
            max_torque_rate: 0.0,
            risk_integral: 0.0,
            min_phase_rate: f64::INFINITY,
            stopped: 0.0,
            protective: 0.0,
            saturated_steps: 0,
            limit_violation: 0.0,
            cycle_us: Vec::with_capacity(steps),
            last_tool: Vector3::zeros(),
            protective_distance: 0.17,
            head_radius: 0.1,
            speed_at_closest: 0.0,
            inside_protective: 0,
            contact_approaching: 0,
        }
    }

    /// With the protective distance of `cycles_inside_protective_distance` (on the head's centre) \[m\].
    pub fn with_protective_distance(mut self, distance: f64) -> Self {
        self.protective_distance = distance;
        self
    }

    /// With the radius of the head sphere, within which of the bare geometry its centre is in contact \[m\].
    pub fn with_head_radius(mut self, radius: f64) -> Self {
        self.head_radius = radius;
        self
    }

    /// One step.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        _t: f64,
        dt: f64,
        tool: &Vector3<f64>,
        tau: &[f64],
        head: HeadApproach,
        telemetry: &Telemetry,
        cycle_us: f64,
    ) {
        if head.distance < self.min_distance {
            self.min_distance = head.distance;
            self.speed_at_closest = head.speed_toward;
        }
        if head.distance < self.protective_distance {
            self.inside_protective += 1;
        }
        if head.distance <= self.head_radius && head.speed_toward > APPROACHING {
            self.contact_approaching += 1;
        }
        self.peak_torque = tau.iter().fold(self.peak_torque, |m, v| m.max(v.abs()));
        if self.last_tau.len() == tau.len() && dt > 0.0 {
            for (now, before) in tau.iter().zip(&self.last_tau) {
                self.max_torque_rate = self.max_torque_rate.max((now - before).abs() / dt);
            }
        }
        self.last_tau.clear();
        self.last_tau.extend_from_slice(tau);
        self.risk_integral += telemetry.risk * dt;
        self.min_phase_rate = self.min_phase_rate.min(telemetry.phase_rate);
        if telemetry.phase_rate < STOPPED_PHASE_RATE {
            self.stopped += dt;
        }
        if telemetry.protective != ProtectiveState::Monitoring {
            self.protective += dt;
        }
        if telemetry.saturated_joints > 0 {
            self.saturated_steps += 1;
        }
        if let Some(reference) = &mut self.reference {
            reference.record(tool);
            self.max_deviation = reference.max_distance();
        }
        self.cycle_us.push(cycle_us);
        self.last_tool = *tool;
    }

    /// Notes the joint positions of a step, for the limit metric.
    pub fn record_joints(&mut self, q: &[f64]) {
        for (v, (lo, hi)) in q.iter().zip(&self.limits) {
            self.limit_violation = self.limit_violation.max(lo - v).max(v - hi);
        }
    }

    /// The metrics, given when the movement completed and its goal.
    pub fn finish(mut self, completed_at: Option<f64>, goal: &Vector3<f64>) -> Metrics {
        let steps = self.cycle_us.len();
        self.cycle_us.sort_by(f64::total_cmp);
        let pct = |p: f64| {
            if steps == 0 {
                0.0
            } else {
                self.cycle_us[((steps - 1) as f64 * p).round() as usize]
            }
        };
        Metrics {
            min_head_distance_m: self.min_distance,
            completion_time_s: completed_at,
            final_error_m: (self.last_tool - goal).norm(),
            max_deviation_m: self.max_deviation,
            peak_torque_nm: self.peak_torque,
            risk_integral_s: self.risk_integral,
            min_phase_rate: if self.min_phase_rate.is_finite() {
                self.min_phase_rate
            } else {
                0.0
            },
            stopped_s: self.stopped,
            fallbacks: 0,
            protective_reactions: 0,
            protective_s: self.protective,
            protective_retreats: 0,
            protective_holds: 0,
            protective_re_entries: 0,
            protective_failed_retreats: 0,
            protective_failed_resumes: 0,
            protective_escalations: 0,
            max_torque_rate_nm_per_s: self.max_torque_rate,
            saturated_steps: self.saturated_steps,
            joint_limit_violation_rad: self.limit_violation.max(0.0),
            approach_speed_at_closest_m_per_s: if self.speed_at_closest.is_finite() {
                self.speed_at_closest
            } else {
                0.0
            },
            cycles_inside_protective_distance: self.inside_protective,
            contact_while_approaching: self.contact_approaching,
            cycle_us: CycleTimes {
                p50: pct(0.5),
                p99: pct(0.99),
                max: pct(1.0),
            },
            steps,
            quality: TaskQuality::default(),
        }
    }
}
