//! The phase clock: the canonical system ṡ = −α s with a varying phase rate α (docs/method.md §2).
//!
//! The movement's phase s starts at s = 1 and decays with ṡ = −α s, where α = (1 − r) α_max follows the
//! risk. The skill is indexed by the phase time
//!
//!   t = −ln(s) / α_max
//!
//! (not −ln(s)/α, which would jump whenever α changes), so that ṫ = α/α_max = 1 − r: the movement's clock
//! runs at (1 − r) of real time, at real time when r = 0, and stops when r = 1.
//!
//! # Integration
//!
//! A step of length dt with α held constant is integrated exactly: s ← s·exp(−α dt), which in phase time
//! is t ← t + (α/α_max)·dt. With a constant r the phase time therefore advances by exactly (1 − r)·dt per
//! step (to rounding), whatever dt is. [`ClockSettings::time_scale`] c multiplies that step: the skill's
//! training clock gives the 0-based sample j, recorded j periods after the start, the phase time
//! c·(j + 1)·dt_demo (c = 1.0101 at α = 2/s and 10 ms samples), so with c set from the skill the undisturbed movement takes the demonstrations'
//! own duration at any control rate. The clock stores t, i.e. −ln(s)/α_max, rather than s: s underflows
//! to zero at t ≈ 745/α_max (≈ 6 min at α_max = 2), but t does not, and no −ln(0) is ever taken.
//! [`PhaseClock::phase`] returns s = exp(−α_max t), which may be 0.
//!
//! t is clamped to [0, `max_phase_time`]; α is clamped to [0, α_max] (the clock never runs backwards nor
//! faster than at r = 0); a negative or non-finite dt or α counts as 0.

use crate::error::{SettingsError, require_positive};

/// Settings of the phase clock.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClockSettings {
    /// Largest phase time, in s: the clock saturates there ([`ClockStatus::Saturated`]). Default 1e9 s,
    /// beyond any movement (at that magnitude a 1 ms step is still resolved to 1e-7 relative). Set it to
    /// the movement's duration to hold the clock at the end of the movement.
    pub max_phase_time: f64,
    /// Phase time per second of real time at r = 0: the skill's training clock scale
    /// c = −ln(1 − α dt)/(α dt) (`tact_skill::phase::time_scale`), so that the phase time describes the
    /// demonstrations' own time whatever the control period. Default 1 (phase time is real time); the
    /// controllers set it from their skill.
    pub time_scale: f64,
}

impl Default for ClockSettings {
    fn default() -> Self {
        Self {
            max_phase_time: 1e9,
            time_scale: 1.0,
        }
    }
}

impl ClockSettings {
    /// Checks that `max_phase_time` and `time_scale` are finite and > 0.
    pub fn validate(&self) -> Result<(), SettingsError> {
        require_positive("max_phase_time", self.max_phase_time)?;
        require_positive("time_scale", self.time_scale)
    }
}

/// What the clock did at its last step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ClockStatus {
    /// Advancing (at the rate α/α_max of the last step; before any step: just started).
    #[default]
    Running,
    /// The last step had α = 0 (r = 1): the movement is held.
    Stopped,
    /// The phase time reached `max_phase_time`.
    Saturated,
}

/// The phase clock s, t = −ln(s)/α_max.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseClock {
    max_phase_rate: f64,
    settings: ClockSettings,
    phase_time: f64,
    last_rate: f64,
    status: ClockStatus,
}

impl PhaseClock {
    /// A clock at s = 1 (t = 0) for the phase rate α_max (`max_phase_rate`, in 1/s, finite and > 0).
    pub fn new(max_phase_rate: f64, settings: ClockSettings) -> Result<Self, SettingsError> {
        require_positive("max_phase_rate", max_phase_rate)?;
        settings.validate()?;
        Ok(Self {
            max_phase_rate,
            settings,
            phase_time: 0.0,
            last_rate: 1.0,
            status: ClockStatus::Running,
        })
    }

    /// Back to s = 1, t = 0.
    pub fn reset(&mut self) {
        self.start_at(0.0);
    }

    /// Restart at phase time `phase_time` (clamped to [0, `max_phase_time`]; NaN counts as 0), i.e. at
    /// s = exp(−α_max t).
    pub fn start_at(&mut self, phase_time: f64) {
        let phase_time = if phase_time.is_nan() { 0.0 } else { phase_time };
        self.phase_time = phase_time.clamp(0.0, self.settings.max_phase_time);
        self.last_rate = 1.0;
        self.status = if self.phase_time >= self.settings.max_phase_time {
            ClockStatus::Saturated
        } else {
            ClockStatus::Running
        };
    }

    /// One step of length `dt` (s) with phase rate `phase_rate` = α (1/s) held over it:
    /// s ← s·exp(−α dt), i.e. t ← t + (α/α_max) dt. Returns the new phase time.
    pub fn advance(&mut self, phase_rate: f64, dt: f64) -> f64 {
        let rate = if phase_rate.is_finite() {
            (phase_rate / self.max_phase_rate).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let dt = if dt.is_finite() { dt.max(0.0) } else { 0.0 };
        self.advance_by(rate * dt * self.settings.time_scale, rate)
    }

    /// One step of length `dt` at the risk `risk` = r: α = (1 − r) α_max, so t ← t + (1 − r)·c·dt, c the
    /// settings' `time_scale`.
    /// r is clamped to [0, 1]; NaN counts as 1 (the clock stops).
    pub fn advance_at_risk(&mut self, risk: f64, dt: f64) -> f64 {
        let rate = if risk.is_nan() {
            0.0
        } else {
            1.0 - risk.clamp(0.0, 1.0)
        };
        let dt = if dt.is_finite() { dt.max(0.0) } else { 0.0 };
        self.advance_by(rate * dt * self.settings.time_scale, rate)
    }

    fn advance_by(&mut self, phase_step: f64, rate: f64) -> f64 {
        self.phase_time = (self.phase_time + phase_step).min(self.settings.max_phase_time);
        self.last_rate = rate;
        self.status = if self.phase_time >= self.settings.max_phase_time {
            ClockStatus::Saturated
        } else if rate == 0.0 {
            ClockStatus::Stopped
        } else {
            ClockStatus::Running
        };
        self.phase_time
    }

    /// t = −ln(s)/α_max, in s.
    pub fn phase_time(&self) -> f64 {
        self.phase_time
    }

    /// s = exp(−α_max t) ∈ [0, 1] (underflows to 0 for t beyond ≈ 745/α_max).
    pub fn phase(&self) -> f64 {
        (-self.max_phase_rate * self.phase_time).exp()
    }

    /// α/α_max = 1 − r of the last step: the speed of the phase time relative to real time.
    pub fn relative_rate(&self) -> f64 {
        self.last_rate
    }

    /// α_max, in 1/s.
    pub fn max_phase_rate(&self) -> f64 {
        self.max_phase_rate
    }

    /// What the last step did.
    pub fn status(&self) -> ClockStatus {
        self.status
    }

    /// The settings.
    pub fn settings(&self) -> &ClockSettings {
        &self.settings
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_settings() {
        assert!(PhaseClock::new(0.0, ClockSettings::default()).is_err());
        assert!(PhaseClock::new(f64::INFINITY, ClockSettings::default()).is_err());
        assert!(
            PhaseClock::new(
                2.0,
                ClockSettings {
                    max_phase_time: f64::NAN,
                    ..ClockSettings::default()
                }
            )
            .is_err()
        );
    }

    #[test]
    fn exact_step_matches_exponential_decay_of_s() {
        // s <- s exp(-alpha dt): after one step of 0.1 s at alpha = 1.5, s = exp(-0.15).
        let mut clock = PhaseClock::new(2.0, ClockSettings::default()).unwrap();
        clock.advance(1.5, 0.1);
        assert!((clock.phase() - (-0.15f64).exp()).abs() < 1e-15);
        assert!((clock.phase_time() - 0.075).abs() < 1e-15);
    }

    #[test]
    fn the_time_scale_multiplies_every_step() {
        let settings = ClockSettings {
            time_scale: 1.0101,
            ..ClockSettings::default()
        };
        let mut clock = PhaseClock::new(2.0, settings).unwrap();
        clock.advance_at_risk(0.25, 0.002);
        assert!((clock.phase_time() - 0.75 * 0.002 * 1.0101).abs() < 1e-18);
        let bad = ClockSettings {
            time_scale: 0.0,
            ..ClockSettings::default()
        };
        assert!(PhaseClock::new(2.0, bad).is_err());
    }

    #[test]
    fn degenerate_steps_do_not_move_the_clock() {
        let mut clock = PhaseClock::new(2.0, ClockSettings::default()).unwrap();
        clock.advance(2.0, 0.5);
        for (alpha, dt) in [
            (f64::NAN, 0.1),
            (-1.0, 0.1),
            (2.0, -0.1),
            (2.0, f64::NAN),
            (2.0, f64::INFINITY),
        ] {
            clock.advance(alpha, dt);
            assert_eq!(clock.phase_time(), 0.5, "alpha {alpha}, dt {dt}");
        }
        // alpha above alpha_max is clamped: never faster than real time.
        clock.advance(10.0, 0.5);
        assert_eq!(clock.phase_time(), 1.0);
    }

    #[test]
    fn saturates_and_restarts() {
        let mut clock = PhaseClock::new(
            2.0,
            ClockSettings {
                max_phase_time: 1.0,
                ..ClockSettings::default()
            },
        )
        .unwrap();
        clock.advance_at_risk(0.0, 0.75);
        assert_eq!(clock.status(), ClockStatus::Running);
        clock.advance_at_risk(0.0, 0.75);
        assert_eq!(clock.phase_time(), 1.0);
        assert_eq!(clock.status(), ClockStatus::Saturated);
        clock.start_at(0.25);
        assert_eq!(clock.phase_time(), 0.25);
        assert_eq!(clock.status(), ClockStatus::Running);
        clock.start_at(f64::NAN);
        assert_eq!(clock.phase_time(), 0.0);
        clock.start_at(5.0);
        assert_eq!(clock.status(), ClockStatus::Saturated);
        clock.reset();
        assert_eq!(clock.phase_time(), 0.0);
        assert_eq!(clock.phase(), 1.0);
    }

    #[test]
    fn s_underflows_without_breaking_the_phase_time() {
        let mut clock = PhaseClock::new(2.0, ClockSettings::default()).unwrap();
        clock.advance(2.0, 1000.0);
        assert_eq!(clock.phase(), 0.0);
        assert_eq!(clock.phase_time(), 1000.0);
        clock.advance(2.0, 0.001);
        assert!((clock.phase_time() - 1000.001).abs() < 1e-9);
    }
}
