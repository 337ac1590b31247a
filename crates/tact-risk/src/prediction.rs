//! The head predicted from delayed samples (docs/method.md §2.6): where the head is *now*, not where the
//! motion capture last saw it.
//!
//! The motion capture delivers a pose every ~33 ms, ~20 ms after it was captured; held as it comes, the
//! pose a 1 kHz controller uses is up to ~55 ms old, and a head walking at 1.6 m/s (ISO 13855's walking
//! speed) is up to 9 cm nearer than that pose says. The [`HeadPredictor`] is a constant-velocity Kalman
//! filter per axis (white-noise acceleration of spectral density q): each accepted sample updates it *at its
//! capture time stamp* (so the latency is compensated, not filtered in), and every cycle the estimate is
//! extrapolated from the last sample's stamp to the controller's time, at most [`PredictorSettings::horizon`]
//! ahead (past that the tracker calls the head stale anyway). With the estimate comes its standard deviation
//! per axis, σ_p(τ) = √(P₀₀ + 2τP₀₁ + τ²P₁₁ + qτ³/3) after τ seconds of extrapolation; the tracker
//! reports it over the frame by default ([`PredictorSettings::sigma_over_frame`]), and the barrier adds
//! three of it to its margin.
//!
//! Defined behaviour under faults:
//! - a sample whose innovation exceeds [`PredictorSettings::jump_gate`] (a 1 m jump in 33 ms is 30 m/s) is
//!   set aside and counted; if the next sample agrees with the one set aside (within the gate), the head
//!   really moved and the filter restarts there (one frame, ~33 ms, later); otherwise the jump was an outlier;
//! - the velocity is clamped to [`PredictorSettings::max_speed`], so that no run of samples extrapolates a
//!   head faster than a person moves;
//! - out-of-order and duplicated stamps never reach the filter (the tracker drops them);
//! - nothing here allocates, and every output is finite whatever the input (non-finite samples never
//!   reach the filter either).
use nalgebra::{Matrix2, Vector2, Vector3};

use crate::error::{SettingsError, require_positive};

/// Settings of the head predictor.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictorSettings {
    /// Spectral density q of the head's acceleration noise \[m²/s³\]. Default 4: a head changes its
    /// velocity by √(q·t) ≈ 0.35 m/s in one 30 Hz frame, a walking start or stop.
    pub acceleration_noise: f64,
    /// Standard deviation of a sample's position \[m\]. Default 2 mm (an optical motion-capture marker).
    pub measurement_noise: f64,
    /// Standard deviation of the velocity when the first sample arrives \[m/s\]. Default 1.
    pub initial_speed: f64,
    /// The longest extrapolation \[s\]: the estimate of a cycle later than this after the last sample's
    /// stamp is the one at this horizon. Default 0.1 s, the tracker's default timeout.
    pub horizon: f64,
    /// The largest speed the head is believed to move at \[m/s\]. Default 2.5 (ISO 13855 takes 1.6 for
    /// walking, 2.0 for an approach by the upper body).
    pub max_speed: f64,
    /// A sample farther than this from the predicted position is a jump \[m\]. Default 0.3.
    pub jump_gate: f64,
    /// Report σ_p over the frame (the default; applied by [`crate::tracking::HeadTracker`], while
    /// [`HeadPredictor::predict`] always gives σ_p(τ)): from each sample's arrival on, the σ_p reported
    /// is at least the value σ_p(τ) reaches when the next sample is due (this sample's age on arrival
    /// plus the motion capture's frame interval, gaps left out), so that it is constant between frames
    /// while the motion capture keeps its rate and grows only once a frame is late: an upper bound of
    /// the estimate's standard deviation over the frame, not its value at the cycle. With `false`,
    /// σ_p(τ) at the cycle's own extrapolation τ: it rises about threefold within each frame and drops
    /// at the next, and a barrier that keeps 3σ_p sees that rise as a head approaching at 3 dσ_p/dτ
    /// (0.9 to 1.3 m/s at the defaults) that its velocity does not show, even when the head stands
    /// still.
    pub sigma_over_frame: bool,
}

impl Default for PredictorSettings {
    fn default() -> Self {
        Self {
            acceleration_noise: 4.0,
            measurement_noise: 0.002,
            initial_speed: 1.0,
            horizon: 0.1,
            max_speed: 2.5,
            jump_gate: 0.3,
            sigma_over_frame: true,
        }
    }
}

impl PredictorSettings {
    /// Checks that every value is finite and > 0.
    pub fn validate(&self) -> Result<(), SettingsError> {
        require_positive("acceleration_noise", self.acceleration_noise)?;
        require_positive("measurement_noise", self.measurement_noise)?;
        require_positive("initial_speed", self.initial_speed)?;
        require_positive("horizon", self.horizon)?;
        require_positive("max_speed", self.max_speed)?;
        require_positive("jump_gate", self.jump_gate)
    }
}

/// The predicted head at the controller's time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadPrediction {
    /// x̂_U, the predicted position \[m\].
    pub position: Vector3<f64>,
    /// The estimated velocity \[m/s\] (|v| ≤ `max_speed`).
    pub velocity: Vector3<f64>,
    /// σ_p, the standard deviation of each coordinate of `position` \[m\].
    pub sigma: f64,
    /// How far ahead of the last sample's stamp the estimate was extrapolated \[s\] (≤ `horizon`).
    pub extrapolated: f64,
}

/// Counters of the predictor since it was built or reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct PredictorCounters {
    /// Samples that updated the filter.
    pub updates: u64,
    /// Samples set aside as jumps.
    pub jumps: u64,
    /// Restarts at a confirmed jump.
    pub restarts: u64,
}

/// A constant-velocity Kalman filter of the head position, updated at the samples' capture times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadPredictor {
    settings: PredictorSettings,
    /// Per axis (position, velocity), all three axes in one matrix: column k is axis k.
    state: Option<[Vector2<f64>; 3]>,
    /// The covariance of (position, velocity), the same for every axis (same model, same measurements).
    covariance: Matrix2<f64>,
    /// The stamp of the last update \[s\].
    stamp: f64,
    /// A sample set aside as a jump: its position and stamp.
    pending_jump: Option<(Vector3<f64>, f64)>,
    counters: PredictorCounters,
}

impl HeadPredictor {
    /// A predictor that has seen no sample.
    pub fn new(settings: PredictorSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self {
            settings,
            state: None,
            covariance: Matrix2::zeros(),
            stamp: 0.0,
            pending_jump: None,
            counters: PredictorCounters::default(),
        })
    }

    /// Forget every sample and zero the counters.
    pub fn reset(&mut self) {
        self.state = None;
        self.pending_jump = None;
        self.counters = PredictorCounters::default();
    }

    /// The settings.
    pub fn settings(&self) -> &PredictorSettings {
        &self.settings
    }

    /// Counters since construction or the last reset.
    pub fn counters(&self) -> &PredictorCounters {
        &self.counters
    }

    /// Takes an accepted sample: `position` captured at `stamp` \[s\] (finite, and later than the last
    /// one: the tracker guarantees both).
    pub fn observe(&mut self, stamp: f64, position: &Vector3<f64>) {
        let Some(state) = self.state else {
            self.start(stamp, position);
            return;
        };
        let dt = (stamp - self.stamp).max(0.0);
        let (predicted, covariance) = self.propagate(&state, dt);
        let at = Vector3::new(predicted[0][0], predicted[1][0], predicted[2][0]);
        if (position - at).norm() > self.settings.jump_gate {
            self.counters.jumps += 1;
            let confirmed = self.pending_jump.is_some_and(|(p, s)| {
                (position - p).norm()
                    <= self.settings.jump_gate + self.settings.max_speed * (stamp - s)
            });
            if confirmed {
                self.counters.restarts += 1;
                self.start(stamp, position);
            } else {
                self.pending_jump = Some((*position, stamp));
            }
            return;
        }
        self.pending_jump = None;
        let r = self.settings.measurement_noise.powi(2);
        let innovation_variance = covariance[(0, 0)] + r;
        let gain = Vector2::new(covariance[(0, 0)], covariance[(1, 0)]) / innovation_variance;
        let mut updated = predicted;
        for (k, axis) in updated.iter_mut().enumerate() {
            *axis += gain * (position[k] - axis[0]);
        }
        // Joseph form keeps P symmetric positive semi-definite in floating point.
        let i_kh = Matrix2::new(1.0 - gain[0], 0.0, -gain[1], 1.0);
        let kkt = gain * gain.transpose() * r;
        self.covariance = i_kh * covariance * i_kh.transpose() + kkt;
        self.clamp_speed(&mut updated);
        self.state = Some(updated);
        self.stamp = stamp;
        self.counters.updates += 1;
    }

    /// The head at controller time `now` \[s\], or `None` before the first sample.
    pub fn predict(&self, now: f64) -> Option<HeadPrediction> {
        let state = self.state?;
        let tau = if now.is_finite() {
            (now - self.stamp).clamp(0.0, self.settings.horizon)
        } else {
            self.settings.horizon
        };
        let (ahead, covariance) = self.propagate(&state, tau);
        Some(HeadPrediction {
            position: Vector3::new(ahead[0][0], ahead[1][0], ahead[2][0]),
            velocity: Vector3::new(ahead[0][1], ahead[1][1], ahead[2][1]),
            sigma: covariance[(0, 0)].max(0.0).sqrt(),
            extrapolated: tau,
        })
    }

    fn start(&mut self, stamp: f64, position: &Vector3<f64>) {
        self.state = Some([0, 1, 2].map(|k| Vector2::new(position[k], 0.0)));
        self.covariance = Matrix2::new(
            self.settings.measurement_noise.powi(2),
            0.0,
            0.0,
            self.settings.initial_speed.powi(2),
        );
        self.stamp = stamp;
        self.pending_jump = None;
        self.counters.updates += 1;
    }

    /// The state and covariance `dt` seconds later under the constant-velocity model.
    fn propagate(&self, state: &[Vector2<f64>; 3], dt: f64) -> ([Vector2<f64>; 3], Matrix2<f64>) {
        let f = Matrix2::new(1.0, dt, 0.0, 1.0);
        let q = self.settings.acceleration_noise;
        let noise = Matrix2::new(
            q * dt.powi(3) / 3.0,
            q * dt.powi(2) / 2.0,
            q * dt.powi(2) / 2.0,
            q * dt,
        );
        (
            state.map(|axis| f * axis),
            f * self.covariance * f.transpose() + noise,
        )
    }

    fn clamp_speed(&self, state: &mut [Vector2<f64>; 3]) {
        let speed = Vector3::new(state[0][1], state[1][1], state[2][1]).norm();
        if speed > self.settings.max_speed {
            let scale = self.settings.max_speed / speed;
            for axis in state.iter_mut() {
                axis[1] *= scale;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples of a head walking at `v` along x from the origin, every `period` seconds, exactly on the
    /// line (the filter's own noise model is what is tested, not a noise generator).
    fn walk(predictor: &mut HeadPredictor, v: f64, period: f64, frames: usize) {
        for k in 0..frames {
            let t = k as f64 * period;
            predictor.observe(t, &Vector3::new(v * t, 0.0, 0.0));
        }
    }

    #[test]
    fn a_steady_walk_is_predicted_through_the_latency() {
        let mut p = HeadPredictor::new(PredictorSettings::default()).unwrap();
        walk(&mut p, 1.6, 1.0 / 30.0, 30);
        let last = 29.0 / 30.0;
        // 20 ms latency and half a frame since delivery: 37 ms after the last capture.
        let now = last + 0.037;
        let e = p.predict(now).unwrap();
        let truth = 1.6 * now;
        // Held, the pose would be 1.6 × 0.037 = 59 mm behind; predicted, under 1 mm.
        assert!(
            (e.position.x - truth).abs() < 1e-3,
            "{} vs {truth}",
            e.position.x
        );
        assert!((e.velocity.x - 1.6).abs() < 1e-2, "{}", e.velocity.x);
        // σ_p is at least the extrapolation's own √(qτ³/3) = 8.2 mm, and the filter has converged to
        // within 1.5 times that.
        let own = (4.0 * 0.037f64.powi(3) / 3.0).sqrt();
        assert!(
            e.sigma > own && e.sigma < 1.5 * own,
            "σ {} vs {own}",
            e.sigma
        );
        assert!((e.extrapolated - 0.037).abs() < 1e-12);
    }

    #[test]
    fn the_extrapolation_stops_at_the_horizon_and_grows_its_uncertainty() {
        let mut p = HeadPredictor::new(PredictorSettings::default()).unwrap();
        walk(&mut p, 1.0, 1.0 / 30.0, 30);
        let last = 29.0 / 30.0;
        let near = p.predict(last + 0.01).unwrap();
        let far = p.predict(last + 5.0).unwrap();
        let at_horizon = p.predict(last + 0.2).unwrap();
        assert_eq!(far, at_horizon);
        assert_eq!(far.extrapolated, 0.1);
        assert!((far.position.x - (last + 0.1)).abs() < 1e-3);
        // σ_p(τ)² − σ_p(0)² grows at least as qτ³/3.
        assert!(far.sigma > near.sigma);
        assert!(far.sigma.powi(2) >= 4.0 * 0.1f64.powi(3) / 3.0);
        // A non-finite clock is taken as the horizon, never NaN.
        let nan = p.predict(f64::NAN).unwrap();
        assert_eq!(nan, at_horizon);
    }

    #[test]
    fn a_jump_is_set_aside_once_and_followed_when_confirmed() {
        let mut p = HeadPredictor::new(PredictorSettings::default()).unwrap();
        walk(&mut p, 0.0, 1.0 / 30.0, 10);
        let t = 10.0 / 30.0;
        // An outlier 1 m away, then back: ignored.
        p.observe(t, &Vector3::new(1.0, 0.0, 0.0));
        assert!(p.predict(t).unwrap().position.norm() < 1e-9);
        p.observe(t + 1.0 / 30.0, &Vector3::zeros());
        assert_eq!(p.counters().jumps, 1);
        assert_eq!(p.counters().restarts, 0);
        // The head really is 1 m away: the second sample there restarts the filter at it.
        p.observe(t + 2.0 / 30.0, &Vector3::new(1.0, 0.0, 0.0));
        p.observe(t + 3.0 / 30.0, &Vector3::new(1.0, 0.0, 0.0));
        assert_eq!(p.counters().restarts, 1);
        let e = p.predict(t + 3.0 / 30.0).unwrap();
        assert!((e.position.x - 1.0).abs() < 1e-12 && e.velocity.norm() == 0.0);
    }

    #[test]
    fn the_speed_is_bounded() {
        let settings = PredictorSettings {
            jump_gate: 10.0,
            ..PredictorSettings::default()
        };
        let mut p = HeadPredictor::new(settings).unwrap();
        // 6 m/s, faster than anyone walks.
        walk(&mut p, 6.0, 1.0 / 30.0, 20);
        let e = p.predict(19.0 / 30.0).unwrap();
        assert!(e.velocity.norm() <= 2.5 + 1e-12, "{}", e.velocity.norm());
    }

    #[test]
    fn settings_are_checked() {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let s = PredictorSettings {
                horizon: bad,
                ..PredictorSettings::default()
            };
            assert!(HeadPredictor::new(s).is_err());
        }
        assert!(
            HeadPredictor::new(PredictorSettings::default())
                .unwrap()
                .predict(0.0)
                .is_none()
        );
    }
}
