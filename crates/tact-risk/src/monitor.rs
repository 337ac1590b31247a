//! The per-cycle combination of tracker, indicator and clock.

use nalgebra::Vector3;

use crate::clock::{ClockSettings, PhaseClock};
use crate::error::SettingsError;
use crate::indicator::{ClosestPoint, RiskIndicator, RiskParams, RiskState};
use crate::lost::{LostRamp, LostTrackingSettings};
use crate::policy::SafetyPolicy;
use crate::tracking::{HeadEstimate, HeadSample, HeadTracker, TrackerSettings};

/// Settings of a [`RiskMonitor`]; every default is documented on its field's struct.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MonitorSettings {
    /// σ_d, σ_ω, f_max, α_max and the contact distance.
    pub risk: RiskParams,
    /// Timeout and never-seen policy of the head tracking.
    pub tracker: TrackerSettings,
    /// Saturation of the phase clock.
    pub clock: ClockSettings,
    /// What the robot does about the user: the paper's reaction (default) or a baseline's.
    pub policy: SafetyPolicy,
    /// The repulsion while the head is lost, and the ramp into and out of it.
    pub lost_tracking: LostTrackingSettings,
}

impl MonitorSettings {
    /// Checks every part.
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.risk.validate()?;
        self.tracker.validate()?;
        self.clock.validate()?;
        self.lost_tracking.validate()?;
        self.policy.validate()
    }
}

/// Everything the monitor computed in one cycle. Every number is finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiskOutput {
    /// Controller time of the cycle, in s (as given; the only field that may be non-finite, if the
    /// caller gave a non-finite time).
    pub time: f64,
    /// The head pose used and the tracker's verdict.
    pub head: HeadEstimate,
    /// The closest point used (zero when no head pose was known and the closest point was not asked
    /// for).
    pub closest_point: ClosestPoint,
    /// r, f_O, α and the geometry.
    pub risk: RiskState,
    /// Real time by which the clock was advanced in this cycle (time since the previous cycle; 0 in the
    /// first cycle and when the time did not increase), in s.
    pub step: f64,
    /// Phase time t = −ln(s)/α_max to evaluate the skill at in this cycle, in s.
    pub phase_time: f64,
    /// Phase s = exp(−α_max t) ∈ [0, 1].
    pub phase: f64,
}

/// Tracker + indicator + phase clock, updated once per control cycle without allocating.
///
/// In each cycle, [`RiskMonitor::update_with`]:
/// 1. passes the head sample (if any) to the [`HeadTracker`], which gives the head pose to use (fresh,
///    held or stale) and its verdict;
/// 2. asks the caller for the robot's closest point x_O to that head position (the closest point depends
///    on the head, hence the closure), unless no head pose is known;
/// 3. evaluates the [`RiskIndicator`]: r, f_O, α, and lets the [`SafetyPolicy`] choose the f_O and α
///    to act on (the paper's by default), for the head as tracked and as lost ([`crate::lost`]),
///    ramped between the two;
/// 4. advances the [`PhaseClock`] by the time elapsed since the previous cycle, with this cycle's α held
///    over that interval (so the clock stops as soon as the risk reaches 1, and the first cycle has phase
///    time 0), and reports the phase time at which to evaluate the skill.
///
/// The three parts are public and can be driven separately instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiskMonitor {
    tracker: HeadTracker,
    indicator: RiskIndicator,
    clock: PhaseClock,
    policy: SafetyPolicy,
    lost_tracking: LostTrackingSettings,
    ramp: LostRamp,
    /// Whether the head was lost before it was ever seen (the lost state then pushes nowhere).
    lost_unseen: bool,
    last_time: Option<f64>,
    non_monotonic_times: u64,
    clock_held: bool,
    output: RiskOutput,
}

impl RiskMonitor {
    /// A monitor with no head seen yet and the clock at t = 0.
    pub fn new(settings: MonitorSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        let tracker = HeadTracker::new(settings.tracker)?;
        let indicator = RiskIndicator::new(settings.risk)?;
        let clock = PhaseClock::new(settings.risk.max_phase_rate, settings.clock)?;
        let head = *tracker.estimate();
        let closest_point = ClosestPoint::new(Vector3::zeros(), Vector3::zeros());
        let risk =
            settings
                .policy
                .apply(&indicator, &head, indicator.assess(&head, &closest_point));
        Ok(Self {
            tracker,
            indicator,
            clock,
            policy: settings.policy,
            lost_tracking: settings.lost_tracking,
            ramp: LostRamp::new(head.assume_max_risk),
            lost_unseen: head.pose.is_none(),
            last_time: None,
            non_monotonic_times: 0,
            clock_held: false,
            output: RiskOutput {
                time: 0.0,
                head,
                closest_point,
                risk,
                step: 0.0,
                phase_time: clock.phase_time(),
                phase: clock.phase(),
            },
        })
    }

    /// One cycle when x_O does not depend on the head position (e.g. a point robot). See
    /// [`Self::update_with`].
    pub fn update(
        &mut self,
        time: f64,
        sample: Option<HeadSample>,
        closest_point: ClosestPoint,
    ) -> &RiskOutput {
        self.update_with(time, sample, |_| closest_point)
    }

    /// One cycle at controller time `time` (s) with the head sample received since the last cycle, if
    /// any. `closest_point_to` maps the head position x_U the indicator will use (fresh, held or last
    /// known) to the robot's closest point x_O and a fallback direction; it is called once, and not at
    /// all when no head pose is known. Never allocates (as long as the closure does not).
    pub fn update_with<F>(
        &mut self,
        time: f64,
        sample: Option<HeadSample>,
        closest_point_to: F,
    ) -> &RiskOutput
    where
        F: FnOnce(&Vector3<f64>) -> ClosestPoint,
    {
        let head = self.tracker.update(time, sample);
        let closest_point = match head.position() {
            Some(position) => closest_point_to(position),
            None => ClosestPoint::new(Vector3::zeros(), Vector3::zeros()),
        };
        let step = match self.last_time {
            _ if !time.is_finite() => 0.0,
            Some(last) if time < last => {
                self.non_monotonic_times += 1;
                0.0
            }
            Some(last) => time - last,
            None => 0.0,
        };
        if time.is_finite() && self.last_time.is_none_or(|last| time >= last) {
            self.last_time = Some(time);
        }
        let risk = self.assess(&head, &closest_point, step);
        let phase_time = self.clock.advance(risk.phase_rate, step);

        self.output = RiskOutput {
            time,
            head,
            closest_point,
            risk,
            step,
            phase_time,
            phase: self.clock.phase(),
        };
        &self.output
    }

    /// r, f_O and α of a cycle of `step` seconds: the policy's for the head as tracked and as lost,
    /// ramped between the two ([`crate::lost`]), and α = 0 while the clock is held.
    fn assess(
        &mut self,
        head: &HeadEstimate,
        closest_point: &ClosestPoint,
        step: f64,
    ) -> RiskState {
        let indicator = &self.indicator;
        let lost = head.assume_max_risk;
        if lost {
            self.lost_unseen = head.pose.is_none();
        } else if self.lost_unseen && head.pose.is_some() {
            // The first sample after a head never seen: the measured values at once (there was no
            // repulsion to ramp from, and the movement waited for the tracking; a step of the torque is
            // the controllers' rate limit's).
            self.lost_unseen = false;
            self.ramp = LostRamp::new(false);
        }
        let weight = self.ramp.advance(lost, step, self.lost_tracking.ramp_time);
        let mut risk = match head.pose {
            Some(pose) if weight > 0.0 => {
                let as_tracked = HeadEstimate {
                    assume_max_risk: false,
                    ..*head
                };
                let as_lost = HeadEstimate {
                    assume_max_risk: true,
                    ..*head
                };
                let tracked = indicator.evaluate(&pose, closest_point);
                let stale = indicator.assess(&as_lost, closest_point);
                let mut lost_state = self
                    .lost_tracking
                    .lost_state(indicator, head, &tracked, &stale);
                if self.lost_unseen {
                    lost_state.force = nalgebra::Vector3::zeros();
                }
                let lost_state = self.policy.apply(indicator, &as_lost, lost_state);
                let tracked = self.policy.apply(indicator, &as_tracked, tracked);
                self.ramp.blend(&tracked, &lost_state)
            }
            // Tracked and ramped in, or lost before the first sample (nothing to blend with).
            _ => {
                let assessed = indicator.assess(head, closest_point);
                self.policy.apply(indicator, head, assessed)
            }
        };
        if self.clock_held {
            risk.phase_rate = 0.0;
        }
        risk
    }

    /// Holds the phase clock (α = 0 from the next cycle on, whatever r) until released: a controller's
    /// protective stop (tact-control's mode (b) when its barrier cannot be met). r and f_O are
    /// assessed as usual. [`Self::reset`] releases it.
    pub fn set_clock_held(&mut self, held: bool) {
        self.clock_held = held;
    }

    /// Whether the phase clock is held ([`Self::set_clock_held`]).
    pub fn clock_held(&self) -> bool {
        self.clock_held
    }

    /// The output of the last cycle.
    pub fn output(&self) -> &RiskOutput {
        &self.output
    }

    /// Restart the movement: the clock back to t = 0, and the next cycle is a first one (step 0). The
    /// head tracking is kept.
    pub fn restart_clock(&mut self) {
        self.clock.reset();
        self.last_time = None;
        self.output.phase_time = self.clock.phase_time();
        self.output.phase = self.clock.phase();
    }

    /// Restart everything: clock, tracking and counters.
    pub fn reset(&mut self) {
        self.tracker.reset();
        self.ramp = LostRamp::new(self.tracker.estimate().assume_max_risk);
        self.lost_unseen = self.tracker.estimate().pose.is_none();
        self.non_monotonic_times = 0;
        self.clock_held = false;
        self.restart_clock();
    }

    /// Cycles whose time was earlier than the previous cycle's (the clock did not move in them).
    pub fn non_monotonic_times(&self) -> u64 {
        self.non_monotonic_times
    }

    /// The head tracker.
    pub fn tracker(&self) -> &HeadTracker {
        &self.tracker
    }

    /// The risk indicator.
    pub fn indicator(&self) -> &RiskIndicator {
        &self.indicator
    }

    /// The phase clock.
    pub fn clock(&self) -> &PhaseClock {
        &self.clock
    }

    /// The phase clock, e.g. to start the movement at another phase time.
    pub fn clock_mut(&mut self) -> &mut PhaseClock {
        &mut self.clock
    }
}
