//! Speed and separation monitoring after ISO/TS 15066:2016, clause 5.5.4 (docs/method.md §2.7).
//!
//! The protective separation distance at the current instant is
//!
//! S_p = S_h + S_r + S_s + C + Z_d + Z_r,
//!
//! - S_h = v_h (T_r + T_s): the human's travel while the robot reacts and stops (v_h the human's speed
//!   toward the robot);
//! - S_r = v_r T_r: the robot's travel during its reaction time;
//! - S_s = v_r T_s / 2: its travel while it stops, at a constant deceleration over the stopping time;
//! - C: the intrusion distance (how far a body part reaches beyond its tracked point);
//! - Z_d, Z_r: the position uncertainties of the human's sensing and of the robot.
//!
//! The standard asks that the separation S stay at least S_p. Solving S_p(v_r) = S for v_r gives the
//! highest robot speed the separation allows,
//!
//! v_allowed = (S − v_h (T_r + T_s) − C − Z_d − Z_r) / (T_r + T_s/2), clamped to [0, v_max],
//!
//! and the movement runs at the speed override k = v_allowed / v_max (its phase rate k α_max), with v_max
//! the movement's fastest speed at full phase rate. k = 0 is a protective stop (the standard's stop
//! category 2: the phase halts, the controller stays on).
use crate::error::{SettingsError, require_non_negative, require_positive};

/// The human's speed toward the robot, v_h.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HumanSpeed {
    /// The tracked head's speed toward the robot's closest point, from the tracker's velocity estimate
    /// (zero when it moves away; zero without prediction). ISO/TS 15066 allows a measured v_h.
    Measured,
    /// A constant speed \[m/s\]: ISO 13855's 1.6 m/s (walking) is the standard's value when the speed is
    /// not measured.
    Constant(f64),
}

/// The constants of speed and separation monitoring. `Default` gives the documented values.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeparationParams {
    /// v_h. Default [`HumanSpeed::Measured`].
    pub human_speed: HumanSpeed,
    /// T_r, the time from the human's move to the robot's reaction \[s\]. Default 0.06: the motion
    /// capture's 20 ms latency, one 30 Hz frame (33 ms) and a control period, rounded up.
    pub reaction_time: f64,
    /// T_s, the robot's stopping time \[s\]. Default 0.3: the controlled WAM's stop from the tray's top
    /// speed once the phase halts, measured in `tests/baselines.rs` (it prints the value) and rounded up.
    pub stopping_time: f64,
    /// C, the intrusion distance \[m\]. Default 0.1: the head's radius, since the tracked point is its
    /// centre (the metrics' head is a 0.1 m sphere).
    pub intrusion_distance: f64,
    /// Z_d, the uncertainty of the head's position \[m\]. Default 0.02 (the motion capture and its
    /// prediction over the latency).
    pub human_uncertainty: f64,
    /// Z_r, the uncertainty of the robot's position \[m\]. Default 0.01.
    pub robot_uncertainty: f64,
    /// v_max, the movement's fastest speed at full phase rate \[m/s\]; `None` (the default) lets the
    /// controller take it from its skill's reference path. Must be set before a monitor is built.
    pub max_robot_speed: Option<f64>,
}

impl Default for SeparationParams {
    fn default() -> Self {
        Self {
            human_speed: HumanSpeed::Measured,
            reaction_time: 0.06,
            stopping_time: 0.3,
            intrusion_distance: 0.1,
            human_uncertainty: 0.02,
            robot_uncertainty: 0.01,
            max_robot_speed: None,
        }
    }
}

impl SeparationParams {
    /// The defaults with v_max set.
    pub fn with_max_robot_speed(max_robot_speed: f64) -> Self {
        Self {
            max_robot_speed: Some(max_robot_speed),
            ..Self::default()
        }
    }

    /// Checks every constant (finite; times and v_max > 0, distances ≥ 0; v_max set).
    pub fn validate(&self) -> Result<(), SettingsError> {
        if let HumanSpeed::Constant(v) = self.human_speed {
            require_non_negative("human_speed", v)?;
        }
        require_positive("reaction_time", self.reaction_time)?;
        require_non_negative("stopping_time", self.stopping_time)?;
        require_non_negative("intrusion_distance", self.intrusion_distance)?;
        require_non_negative("human_uncertainty", self.human_uncertainty)?;
        require_non_negative("robot_uncertainty", self.robot_uncertainty)?;
        require_positive("max_robot_speed", self.max_robot_speed.unwrap_or(f64::NAN))
    }

    /// v_h for a measured speed toward the robot \[m/s\] (negative: moving away).
    pub fn human_speed_for(&self, measured_toward_robot: f64) -> f64 {
        match self.human_speed {
            HumanSpeed::Measured if measured_toward_robot.is_finite() => {
                measured_toward_robot.max(0.0)
            }
            // A speed that cannot be read is taken as the walking speed the standard assumes.
            HumanSpeed::Measured => 1.6,
            HumanSpeed::Constant(v) => v,
        }
    }

    /// S_p \[m\] at robot speed `robot_speed` and human speed `human_speed` toward each other \[m/s\].
    pub fn protective_distance(&self, robot_speed: f64, human_speed: f64) -> f64 {
        let (tr, ts) = (self.reaction_time, self.stopping_time);
        human_speed * (tr + ts) + robot_speed * (tr + 0.5 * ts) + self.constant_terms()
    }

    /// The highest robot speed at which S_p ≤ `separation`, in [0, v_max] \[m/s\].
    pub fn allowed_speed(&self, separation: f64, human_speed: f64) -> f64 {
        let (tr, ts) = (self.reaction_time, self.stopping_time);
        let max = self.max_robot_speed.unwrap_or(0.0);
        let free = separation - human_speed * (tr + ts) - self.constant_terms();
        let v = free / (tr + 0.5 * ts);
        if v.is_nan() { 0.0 } else { v.clamp(0.0, max) }
    }

    /// k = v_allowed / v_max ∈ [0, 1] for separation `separation` \[m\] and the head's measured speed
    /// toward the robot \[m/s\].
    pub fn speed_override(&self, separation: f64, measured_toward_robot: f64) -> f64 {
        let max = self.max_robot_speed.unwrap_or(0.0);
        if max.is_finite() && max > 0.0 {
            let human = self.human_speed_for(measured_toward_robot);
            (self.allowed_speed(separation, human) / max).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    fn constant_terms(&self) -> f64 {
        self.intrusion_distance + self.human_uncertainty + self.robot_uncertainty
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_allowed_speed_makes_the_separation_the_protective_distance() {
        let p = SeparationParams::with_max_robot_speed(2.0);
        for (s, vh) in [(0.5, 0.0), (0.8, 0.9), (1.0, 1.6)] {
            let v = p.allowed_speed(s, vh);
            assert!(v > 0.0 && v < 2.0, "{v}");
            assert!((p.protective_distance(v, vh) - s).abs() < 1e-12);
        }
    }

    #[test]
    fn closed_form_of_the_defaults() {
        let p = SeparationParams::with_max_robot_speed(1.0);
        // S_p(0.5 m/s, 1.0 m/s) = 1.0·0.36 + 0.5·0.21 + 0.13.
        assert!((p.protective_distance(0.5, 1.0) - (0.36 + 0.105 + 0.13)).abs() < 1e-15);
        // Inside the constant terms the robot stops; far away it runs at full speed.
        assert_eq!(p.speed_override(0.12, 0.0), 0.0);
        assert_eq!(p.speed_override(5.0, 0.0), 1.0);
        // A head walking away does not slow the robot more than a still one.
        assert_eq!(p.speed_override(0.3, -1.0), p.speed_override(0.3, 0.0));
        // An unreadable speed is the standard's walking speed.
        assert_eq!(p.human_speed_for(f64::NAN), 1.6);
        assert_eq!(p.speed_override(f64::NAN, 0.0), 0.0);
    }

    #[test]
    fn unset_or_bad_constants_are_refused() {
        assert!(SeparationParams::default().validate().is_err());
        assert!(
            SeparationParams::with_max_robot_speed(0.5)
                .validate()
                .is_ok()
        );
        let bad = SeparationParams {
            reaction_time: f64::NAN,
            ..SeparationParams::with_max_robot_speed(0.5)
        };
        assert!(bad.validate().is_err());
    }
}
