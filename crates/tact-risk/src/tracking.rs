//! Head tracking between motion-capture samples.
//!
//! A motion-capture system delivers head poses at about 30 Hz, with jitter and dropouts, while the
//! controller runs at 1 kHz. The [`HeadTracker`] is called every control cycle with the sample that
//! arrived since the last cycle, if any, and returns a [`HeadEstimate`]:
//!
//! - between samples the head is predicted from the samples so far ([`crate::prediction`]: a
//!   constant-velocity filter updated at the capture stamps and extrapolated to the controller's time),
//!   or, with [`TrackerSettings::prediction`] off, the last pose is held ([`TrackingStatus::Holding`]);
//!   the estimate's σ_p is by default its largest until the next sample is due, one frame interval
//!   (gaps left out) after the last one's arrival ([`PredictorSettings::sigma_over_frame`]);
//! - once `timeout` (default 0.1 s) has passed since the last sample's time stamp, the user is treated
//!   as at maximal risk ([`TrackingStatus::Stale`]): r = 1, α = 0, repulsion from the last known head
//!   position;
//! - a new valid sample restores normal tracking at once ([`TrackingStatus::Tracking`]);
//! - before the first sample ([`TrackingStatus::NeverSeen`]) the [`NeverSeenPolicy`] decides.
//!
//! Samples are rejected (and counted) when a value is not finite, when the orientation quaternion is
//! degenerate, or when the time stamp lies more than `timeout` ahead of the controller's time; a
//! rejected sample is treated like a missing one. A sample not newer than the last accepted one (out of
//! order or duplicated) is ignored and counted. The tracker assumes the samples' time stamps and the
//! controller's time are on the same clock; the age of a sample is measured from its time stamp (so
//! transport latency counts against the timeout), and a stamp slightly in the future counts as age 0.

use nalgebra::{UnitQuaternion, Vector3};

use crate::error::{SettingsError, require_positive};
use crate::numeric::{is_finite_quaternion, is_finite_vector};
use crate::pose::HeadPose;
use crate::prediction::{HeadPredictor, PredictorSettings};

/// One head pose as the motion-capture system delivers it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadSample {
    /// Time stamp of the capture, in s, on the controller's clock.
    pub time: f64,
    /// x_U, in m, in the world frame.
    pub position: Vector3<f64>,
    /// R_U (renormalised on acceptance).
    pub orientation: UnitQuaternion<f64>,
}

impl HeadSample {
    /// A sample from a time stamp and a pose.
    pub fn new(time: f64, pose: HeadPose) -> Self {
        Self {
            time,
            position: pose.position,
            orientation: pose.orientation,
        }
    }

    /// The pose of this sample.
    pub fn pose(&self) -> HeadPose {
        HeadPose::new(self.position, self.orientation)
    }
}

/// What to assume before the first head sample has been received.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum NeverSeenPolicy {
    /// The default, fail-safe: a user may be anywhere, so r = 1 and α = 0 (the movement waits for the
    /// tracking to come up), with no repulsive force since there is no direction to push in.
    #[default]
    MaximalRisk,
    /// No user is present until one is seen: r = 0, α = α_max, no force (for runs without a user).
    NoUser,
}

/// Settings of the head tracker.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerSettings {
    /// Time without a valid sample after which the head pose is stale, in s. Default 0.1 s (three
    /// frames at 30 Hz).
    pub timeout: f64,
    /// What to assume before the first sample. Default [`NeverSeenPolicy::MaximalRisk`].
    pub never_seen: NeverSeenPolicy,
    /// The head predicted to the controller's time from the delayed samples (the default), or `None`
    /// to hold the last sample's pose as it came.
    pub prediction: Option<PredictorSettings>,
}

impl Default for TrackerSettings {
    fn default() -> Self {
        Self {
            timeout: 0.1,
            never_seen: NeverSeenPolicy::MaximalRisk,
            prediction: Some(PredictorSettings::default()),
        }
    }
}

/// An interval between samples longer than this many frame intervals is a gap (dropped frames), not a
/// new frame rate: 1.5, between a frame's jitter and two frames.
const GAP_FACTOR: f64 = 1.5;

/// Two successive intervals within this fraction of each other are the motion capture's rate.
const SAME_INTERVAL: f64 = 0.1;

/// The frame interval after an `interval` between samples that followed one of `last` (0: none), with
/// the frame interval `frame` so far (0: none): `interval` unless it is a gap (longer than
/// [`GAP_FACTOR`] frames); a gap too once the interval before it was the same (within
/// [`SAME_INTERVAL`]), since two alike are the rate. So one early or late stamp moves the frame interval
/// for at most two samples, and a motion capture that slows for good is followed after two frames.
fn frame_interval_after(frame: f64, last: f64, interval: f64) -> f64 {
    let gap = frame > 0.0 && interval > GAP_FACTOR * frame;
    let same = last > 0.0 && (interval - last).abs() <= SAME_INTERVAL * interval;
    if !gap || same { interval } else { frame }
}

/// How long a head may go unseen past the motion capture's own latency before it is stale \[s\]: the
/// default timeout (0.1 s) less the default latency (tact-sim's 20 ms), 2.4 frames at 30 Hz.
pub const STALE_PAST_LATENCY: f64 = 0.08;

impl TrackerSettings {
    /// These settings for a motion capture that delivers each frame `latency` seconds after its capture
    /// (the configured latency): the timeout becomes at least `latency` + [`STALE_PAST_LATENCY`], and the
    /// predictor's horizon at least the timeout, so that the age every frame arrives with counts against
    /// neither. Without it a latency of 0.1 s or more leaves every frame stale on arrival: r = 1 and α = 0
    /// for good. At the default latency (20 ms) nothing changes; a latency that is not a finite number ≥ 0
    /// changes nothing either.
    pub fn covering_latency(mut self, latency: f64) -> Self {
        if !(latency.is_finite() && latency >= 0.0) {
            return self;
        }
        self.timeout = self.timeout.max(latency + STALE_PAST_LATENCY);
        if let Some(p) = &mut self.prediction {
            p.horizon = p.horizon.max(self.timeout);
        }
        self
    }

    /// Checks that `timeout` is finite and > 0, and the predictor's settings.
    pub fn validate(&self) -> Result<(), SettingsError> {
        require_positive("timeout", self.timeout)?;
        self.prediction
            .as_ref()
            .map_or(Ok(()), PredictorSettings::validate)
    }
}

/// State of the head tracking in a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum TrackingStatus {
    /// No sample has been accepted yet.
    #[default]
    NeverSeen,
    /// A fresh sample was accepted in this cycle.
    Tracking,
    /// The last sample's pose is held; it is younger than the timeout.
    Holding,
    /// The last sample is at least `timeout` old (or the controller's time was not finite): maximal
    /// risk, repulsion from the last known position.
    Stale,
}

/// The head pose to use in one cycle, with the tracker's verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadEstimate {
    /// State of the tracking.
    pub status: TrackingStatus,
    /// The pose to use: the position predicted to the controller's time (or the latest accepted
    /// sample's, without prediction) and the latest sample's orientation; `None` before the first sample.
    pub pose: Option<HeadPose>,
    /// The head's estimated velocity \[m/s\] (zero without prediction).
    pub velocity: Vector3<f64>,
    /// σ_p, the standard deviation of each coordinate of the position \[m\]: by default its largest
    /// value until the next sample is due ([`PredictorSettings::sigma_over_frame`]), else its value at
    /// the cycle (zero without prediction: a held pose has no model of its error).
    pub sigma: f64,
    /// Time since the latest accepted sample's time stamp, in s (≥ 0), `None` before the first sample.
    pub age: Option<f64>,
    /// Whether the risk must be taken as maximal (r = 1, α = 0) whatever the geometry: when stale, or
    /// never seen under [`NeverSeenPolicy::MaximalRisk`].
    pub assume_max_risk: bool,
}

impl HeadEstimate {
    /// x_U to give to the robot's closest-point query, if a head pose is known.
    pub fn position(&self) -> Option<&Vector3<f64>> {
        self.pose.as_ref().map(|pose| &pose.position)
    }
}

/// Counters of the tracker since it was built or reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct TrackerCounters {
    /// Samples accepted.
    pub accepted: u64,
    /// Samples rejected for a non-finite time, position or orientation, or a degenerate quaternion.
    pub rejected_non_finite: u64,
    /// Samples rejected for a time stamp more than `timeout` ahead of the controller's time.
    pub rejected_future: u64,
    /// Samples ignored because they were not newer than the last accepted one.
    pub ignored_out_of_order: u64,
    /// Cycles whose controller time was not finite (treated as stale; their sample is dropped).
    pub invalid_times: u64,
    /// Transitions into [`TrackingStatus::Stale`].
    pub stale_episodes: u64,
}

/// Holds the latest head pose between motion-capture samples and judges its freshness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadTracker {
    settings: TrackerSettings,
    predictor: Option<HeadPredictor>,
    /// The latest accepted pose and its time stamp.
    last: Option<(HeadPose, f64)>,
    /// σ_p when the sample after the latest is due ([`PredictorSettings::sigma_over_frame`]); 0
    /// without it.
    sigma_when_due: f64,
    /// The motion capture's frame interval \[s\] ([`frame_interval_after`]); 0 before the second
    /// sample.
    frame_interval: f64,
    /// The last interval between accepted samples \[s\]; 0 before the second sample.
    last_interval: f64,
    estimate: HeadEstimate,
    counters: TrackerCounters,
}

impl HeadTracker {
    /// A tracker that has seen no sample yet.
    pub fn new(settings: TrackerSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        let predictor = settings.prediction.map(HeadPredictor::new).transpose()?;
        let mut tracker = Self {
            settings,
            predictor,
            last: None,
            sigma_when_due: 0.0,
            frame_interval: 0.0,
            last_interval: 0.0,
            estimate: HeadEstimate {
                status: TrackingStatus::NeverSeen,
                pose: None,
                velocity: Vector3::zeros(),
                sigma: 0.0,
                age: None,
                assume_max_risk: true,
            },
            counters: TrackerCounters::default(),
        };
        tracker.reset();
        Ok(tracker)
    }

    /// Forget every sample and zero the counters.
    pub fn reset(&mut self) {
        self.last = None;
        self.sigma_when_due = 0.0;
        self.frame_interval = 0.0;
        self.last_interval = 0.0;
        if let Some(p) = &mut self.predictor {
            p.reset();
        }
        self.counters = TrackerCounters::default();
        self.estimate = self.never_seen();
    }

    /// One control cycle at controller time `now` (s), with the sample received since the last cycle,
    /// if any. Never allocates.
    pub fn update(&mut self, now: f64, sample: Option<HeadSample>) -> HeadEstimate {
        if !now.is_finite() {
            self.counters.invalid_times += 1;
            let estimate = match self.last {
                Some(_) => HeadEstimate {
                    status: TrackingStatus::Stale,
                    assume_max_risk: true,
                    ..self.estimate
                },
                None => HeadEstimate {
                    assume_max_risk: true,
                    ..self.never_seen()
                },
            };
            return self.set(estimate);
        }

        let accepted = sample.is_some_and(|sample| self.accept(now, sample));
        let estimate = match self.last {
            None => self.never_seen(),
            Some((pose, time)) => {
                let age = (now - time).max(0.0);
                let status = if age >= self.settings.timeout {
                    TrackingStatus::Stale
                } else if accepted {
                    TrackingStatus::Tracking
                } else {
                    TrackingStatus::Holding
                };
                let (pose, velocity, sigma) = self.predicted(now, pose);
                HeadEstimate {
                    status,
                    pose: Some(pose),
                    velocity,
                    sigma,
                    age: Some(age),
                    assume_max_risk: status == TrackingStatus::Stale,
                }
            }
        };
        self.set(estimate)
    }

    /// Checks a sample and keeps it if valid and newer. Returns whether it was kept.
    fn accept(&mut self, now: f64, sample: HeadSample) -> bool {
        let norm = sample.orientation.coords.norm();
        let valid = sample.time.is_finite()
            && is_finite_vector(&sample.position)
            && is_finite_quaternion(&sample.orientation)
            && norm.is_finite()
            && norm > 1e-6;
        if !valid {
            self.counters.rejected_non_finite += 1;
            return false;
        }
        if sample.time > now + self.settings.timeout {
            self.counters.rejected_future += 1;
            return false;
        }
        if let Some((_, last_time)) = self.last
            && sample.time <= last_time
        {
            self.counters.ignored_out_of_order += 1;
            return false;
        }
        let orientation = UnitQuaternion::new_unchecked(sample.orientation.into_inner() / norm);
        let previous = self.last.map(|(_, time)| time);
        self.last = Some((HeadPose::new(sample.position, orientation), sample.time));
        if let Some(interval) = previous.map(|t| sample.time - t) {
            self.frame_interval =
                frame_interval_after(self.frame_interval, self.last_interval, interval);
            self.last_interval = interval;
        }
        if let Some(p) = &mut self.predictor {
            p.observe(sample.time, &sample.position);
            // The next sample is due one frame interval after this one's arrival (`now`), with the
            // same age: σ_p is taken there (the predictor clamps it to its horizon). The interval is
            // the frame's, not the last gap's: after dropped frames the next one is due a frame
            // later, and a gap's σ_p would hold the barrier's margin at its largest for a frame.
            // Before the second sample there is no interval: σ_p at the cycle.
            self.sigma_when_due = if p.settings().sigma_over_frame {
                p.predict(now + self.frame_interval)
                    .map_or(0.0, |e| e.sigma)
            } else {
                0.0
            };
        }
        self.counters.accepted += 1;
        true
    }

    /// The last sample's `pose` with its position predicted to `now`, the velocity and σ_p.
    fn predicted(&self, now: f64, pose: HeadPose) -> (HeadPose, Vector3<f64>, f64) {
        match self.predictor.as_ref().and_then(|p| p.predict(now)) {
            Some(e) => (
                HeadPose::new(e.position, pose.orientation),
                e.velocity,
                e.sigma.max(self.sigma_when_due),
            ),
            None => (pose, Vector3::zeros(), 0.0),
        }
    }

    /// The head predictor, when prediction is on.
    pub fn predictor(&self) -> Option<&HeadPredictor> {
        self.predictor.as_ref()
    }

    fn set(&mut self, estimate: HeadEstimate) -> HeadEstimate {
        if estimate.status == TrackingStatus::Stale && self.estimate.status != TrackingStatus::Stale
        {
            self.counters.stale_episodes += 1;
        }
        self.estimate = estimate;
        estimate
    }

    fn never_seen(&self) -> HeadEstimate {
        HeadEstimate {
            status: TrackingStatus::NeverSeen,
            pose: None,
            velocity: Vector3::zeros(),
            sigma: 0.0,
            age: None,
            assume_max_risk: self.settings.never_seen == NeverSeenPolicy::MaximalRisk,
        }
    }

    /// The estimate of the last cycle.
    pub fn estimate(&self) -> &HeadEstimate {
        &self.estimate
    }

    /// State of the tracking at the last cycle.
    pub fn status(&self) -> TrackingStatus {
        self.estimate.status
    }

    /// Counters since construction or the last reset.
    pub fn counters(&self) -> &TrackerCounters {
        &self.counters
    }

    /// The settings.
    pub fn settings(&self) -> &TrackerSettings {
        &self.settings
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Quaternion;

    fn sample(time: f64, x: f64) -> HeadSample {
        HeadSample::new(
            time,
            HeadPose::new(Vector3::new(x, 0.0, 0.0), UnitQuaternion::identity()),
        )
    }

    #[test]
    fn rejects_bad_settings() {
        for timeout in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(
                HeadTracker::new(TrackerSettings {
                    timeout,
                    ..Default::default()
                })
                .is_err()
            );
        }
    }

    #[test]
    fn never_seen_policies() {
        let mut tracker = HeadTracker::new(TrackerSettings::default()).unwrap();
        let estimate = tracker.update(0.0, None);
        assert_eq!(estimate.status, TrackingStatus::NeverSeen);
        assert!(estimate.assume_max_risk);
        assert!(estimate.position().is_none());

        let mut tracker = HeadTracker::new(TrackerSettings {
            never_seen: NeverSeenPolicy::NoUser,
            ..Default::default()
        })
        .unwrap();
        let estimate = tracker.update(0.0, None);
        assert_eq!(estimate.status, TrackingStatus::NeverSeen);
        assert!(!estimate.assume_max_risk);
        // Once seen, a stale pose is at maximal risk under either policy.
        tracker.update(0.01, Some(sample(0.01, 1.0)));
        let estimate = tracker.update(0.2, None);
        assert_eq!(estimate.status, TrackingStatus::Stale);
        assert!(estimate.assume_max_risk);
    }

    #[test]
    fn rejects_and_ignores_bad_samples() {
        let mut tracker = HeadTracker::new(TrackerSettings::default()).unwrap();
        tracker.update(1.0, Some(sample(1.0, 1.0)));
        // Out of order and duplicate.
        tracker.update(1.001, Some(sample(0.9, 2.0)));
        tracker.update(1.002, Some(sample(1.0, 2.0)));
        // Non-finite values, zero quaternion.
        tracker.update(1.003, Some(sample(f64::NAN, 2.0)));
        tracker.update(1.004, Some(sample(1.004, f64::INFINITY)));
        let mut zero = sample(1.005, 2.0);
        zero.orientation = UnitQuaternion::new_unchecked(Quaternion::new(0.0, 0.0, 0.0, 0.0));
        tracker.update(1.005, Some(zero));
        let mut nan_q = sample(1.006, 2.0);
        nan_q.orientation = UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
        tracker.update(1.006, Some(nan_q));
        // From the future.
        let estimate = tracker.update(1.007, Some(sample(5.0, 2.0)));
        assert_eq!(estimate.status, TrackingStatus::Holding);
        assert_eq!(estimate.position(), Some(&Vector3::new(1.0, 0.0, 0.0)));
        let counters = *tracker.counters();
        assert_eq!(counters.accepted, 1);
        assert_eq!(counters.ignored_out_of_order, 2);
        assert_eq!(counters.rejected_non_finite, 4);
        assert_eq!(counters.rejected_future, 1);
        // A non-finite controller time is stale.
        let estimate = tracker.update(f64::NAN, Some(sample(1.008, 2.0)));
        assert_eq!(estimate.status, TrackingStatus::Stale);
        assert!(estimate.assume_max_risk);
        assert_eq!(tracker.counters().invalid_times, 1);
        assert_eq!(tracker.counters().stale_episodes, 1);
        tracker.reset();
        assert_eq!(*tracker.counters(), TrackerCounters::default());
        assert_eq!(tracker.status(), TrackingStatus::NeverSeen);
    }

    #[test]
    fn renormalises_orientation() {
        let mut tracker = HeadTracker::new(TrackerSettings::default()).unwrap();
        let mut s = sample(0.0, 0.0);
        s.orientation = UnitQuaternion::new_unchecked(Quaternion::new(2.0, 0.0, 0.0, 0.0));
        let estimate = tracker.update(0.0, Some(s));
        let q = estimate.pose.unwrap().orientation;
        assert!((q.coords.norm() - 1.0).abs() < 1e-15);
    }

    /// At 30 Hz with 100 ms of latency every frame arrives 0.1 s old: the default settings call the
    /// head stale on every cycle, the covering ones never (the prediction reaches the controller's time).
    #[test]
    fn covering_the_latency_keeps_a_delayed_head_tracked() {
        let covered = TrackerSettings::default().covering_latency(0.1);
        assert!((covered.timeout - 0.18).abs() < 1e-15);
        assert_eq!(covered.prediction.map(|p| p.horizon), Some(covered.timeout));
        assert_eq!(
            TrackerSettings::default().covering_latency(0.02),
            TrackerSettings::default()
        );
        assert_eq!(
            TrackerSettings::default().covering_latency(f64::NAN),
            TrackerSettings::default()
        );
        let stale_cycles = |settings: TrackerSettings| {
            let mut tracker = HeadTracker::new(settings).unwrap();
            let (mut stale, mut last_error) = (0, 0.0f64);
            for k in 0..2000 {
                let now = k as f64 * 1e-3;
                // A head walking at 1 m/s along x, captured every 1/30 s, delivered 0.1 s later.
                let frame = ((now - 0.1) * 30.0).floor();
                let due = frame >= 0.0 && ((now - 1e-3 - 0.1) * 30.0).floor() < frame;
                let captured = frame / 30.0;
                let s = due.then(|| sample(captured, captured));
                let e = tracker.update(now, s);
                if k > 200 {
                    stale += usize::from(e.status == TrackingStatus::Stale);
                    last_error = (e.position().unwrap().x - now).abs();
                }
            }
            (stale, last_error)
        };
        let (stale_default, _) = stale_cycles(TrackerSettings::default());
        let (stale_covered, error) = stale_cycles(covered);
        assert!(stale_default > 1700, "{stale_default}");
        assert_eq!(stale_covered, 0);
        // The predicted head is where it is now, not where it was captured 0.1 to 0.133 s ago.
        assert!(error < 0.01, "{error}");
    }

    #[test]
    fn latency_counts_against_timeout() {
        let mut tracker = HeadTracker::new(TrackerSettings::default()).unwrap();
        // A sample delivered 0.15 s after capture is accepted (its pose is the latest) but stale.
        let estimate = tracker.update(1.15, Some(sample(1.0, 1.0)));
        assert_eq!(estimate.status, TrackingStatus::Stale);
        assert_eq!(estimate.position(), Some(&Vector3::new(1.0, 0.0, 0.0)));
        assert!((estimate.age.unwrap() - 0.15).abs() < 1e-12);
    }

    /// A standing head seen at 30 Hz, each frame 20 ms after its capture, by a 1 kHz loop: σ_p per
    /// cycle for `cycles` cycles, with the frames captured from `frames_until` on and the frames
    /// numbered in `dropped` missing.
    fn sigmas(
        sigma_over_frame: bool,
        frames_until: f64,
        dropped: &[usize],
        cycles: usize,
    ) -> Vec<f64> {
        let settings = TrackerSettings {
            prediction: Some(PredictorSettings {
                sigma_over_frame,
                ..PredictorSettings::default()
            }),
            ..TrackerSettings::default()
        };
        let mut tracker = HeadTracker::new(settings).unwrap();
        let (period, latency, dt) = (1.0 / 30.0, 0.02, 1e-3);
        let mut next = 0;
        (0..cycles)
            .map(|k| {
                let now = k as f64 * dt;
                let capture = next as f64 * period;
                let due = capture + latency <= now + 1e-12 && capture < frames_until;
                let s = due
                    .then(|| {
                        next += 1;
                        (!dropped.contains(&(next - 1))).then(|| sample(capture, 1.0))
                    })
                    .flatten();
                tracker.update(now, s).sigma
            })
            .collect()
    }

    #[test]
    fn sigma_over_the_frame_is_constant_between_frames_and_grows_once_one_is_late() {
        // Frames captured up to 2 s, so the filter has settled; cycles to 2.2 s.
        let (over, now) = (sigmas(true, 2.0, &[], 2200), sigmas(false, 2.0, &[], 2200));
        // The settled frame at 1.5 s (capture) arrives at 1.52 s; the next at 1.5533 s.
        let frame = 1520..1553;
        let (lo, hi) = frame.clone().fold((f64::INFINITY, 0.0_f64), |(lo, hi), k| {
            (lo.min(over[k]), hi.max(over[k]))
        });
        // Constant over the frame, to round-off, and never below σ_p(τ).
        assert!(hi - lo <= 1e-12 * hi, "{lo} to {hi}");
        for k in frame.clone() {
            assert!(
                over[k] >= now[k] * (1.0 - 1e-12),
                "{k}: {} < {}",
                over[k],
                now[k]
            );
        }
        // σ_p(τ) itself rises within the frame: from 20 to 53 ms of extrapolation, more than twice
        // (about threefold at the settled covariance).
        let (first, last) = (now[frame.start], now[frame.end - 1]);
        assert!(last > 2.0 * first, "{first} to {last}");
        // σ over the frame is σ_p(τ) at the frame's end (the next frame due a cycle later).
        assert!(
            (hi - now[frame.end]).abs() <= 0.02 * hi,
            "{hi} against {}",
            now[frame.end]
        );
        // Frames stop after the one captured at 1.9667 s (arrives 1.9867 s): from the next frame's
        // due time (2.02 s) on, σ grows as σ_p(τ) does, up to the horizon.
        assert!(
            over[2100] > 1.5 * hi && over[2100] == now[2100],
            "{} {}",
            over[2100],
            now[2100]
        );
        // Between the missing frame's due time and the horizon (at 2.04 s, 73 ms after the last
        // capture) it is σ_p(τ), already above the frame's value.
        assert!(
            over[2040] == now[2040] && over[2040] > hi,
            "{} {}",
            over[2040],
            now[2040]
        );
    }

    #[test]
    fn after_dropped_frames_sigma_over_the_frame_is_the_frame_intervals_again() {
        // Frames 45 and 46 (captured at 1.5 and 1.533 s) are dropped; frame 47 (1.5667 s) arrives at
        // 1.5867 s, frame 48 at 1.62 s.
        let (over, now) = (
            sigmas(true, 3.0, &[45, 46], 2000),
            sigmas(false, 3.0, &[45, 46], 2000),
        );
        let regular = sigmas(true, 3.0, &[], 2000);
        // Through the gap σ grows past the frame's value (the head is unseen for longer).
        assert!(
            over[1580] > 1.5 * regular[1580],
            "{} {}",
            over[1580],
            regular[1580]
        );
        // In frame 47's frame σ is constant and is σ_p(τ) when frame 48 is due, one frame interval
        // after frame 47's arrival, not one gap (100 ms) later.
        let frame = 1587..1620;
        let (lo, hi) = frame.clone().fold((f64::INFINITY, 0.0_f64), |(lo, hi), k| {
            (lo.min(over[k]), hi.max(over[k]))
        });
        assert!(hi - lo <= 1e-12 * hi, "{lo} to {hi}");
        // Against σ_p(τ) 1.4 ms short of the frame's due time (below it, and nearer to it than to the
        // σ_p through the gap, 119 ms out, about which a gap's interval would hold it).
        let (frame_end, through_gap) = (now[1619], now[1586]);
        assert!(hi >= frame_end, "{hi} against {frame_end}");
        assert!(
            hi - frame_end < through_gap - hi,
            "{hi} against {frame_end} and {through_gap}"
        );
    }

    #[test]
    fn the_frame_interval_skips_gaps_recovers_from_an_odd_stamp_and_follows_a_new_rate() {
        let follow = |intervals: &[f64]| {
            let (mut frame, mut last) = (0.0, 0.0);
            intervals
                .iter()
                .map(|&i| {
                    frame = frame_interval_after(frame, last, i);
                    last = i;
                    frame
                })
                .collect::<Vec<f64>>()
        };
        let t = 1.0 / 30.0;
        // Two dropped frames (a 100 ms gap) leave it at the frame's.
        assert_eq!(follow(&[t, t, 3.0 * t, t]), vec![t, t, t, t]);
        // One stamp 12 ms early: a short interval, then a long one; two regular ones bring it back.
        let early = [t, t - 0.012, t + 0.012, t, t];
        let f = follow(&early);
        assert_eq!(f[1], t - 0.012);
        assert_eq!(f[4], t, "{f:?}");
        // 60 Hz, then 20 Hz for good: followed from the second 20 Hz interval on.
        let slow = follow(&[t / 2.0, t / 2.0, 1.5 * t, 1.5 * t, 1.5 * t]);
        assert_eq!(slow, vec![t / 2.0, t / 2.0, t / 2.0, 1.5 * t, 1.5 * t]);
    }
}
