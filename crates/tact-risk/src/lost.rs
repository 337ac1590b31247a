//! What the robot does about a head it no longer sees (docs/method.md §2.6), and the ramp that takes
//! r, f_O and α continuously between the tracked head's values and those.
//!
//! Once the tracker calls the head stale (or before it was ever seen, under the maximal-risk policy),
//! r = 1 and α = 0 whatever the [`LostTracking`] setting; the settings differ in the repulsion:
//!
//! | setting | f_O while the head is lost |
//! | --- | --- |
//! | [`LostTracking::MaximalRisk`] | f_max n from the last known position (the first behaviour) |
//! | [`LostTracking::ProtectiveStop`] | 0: the task held at its phase, no push from a pose no longer known |
//! | [`LostTracking::Blend`] | r_d(d) (1 − a/a_max)⁺ f_max n: from the last pose while it is young (age a) and near (r_d the distance factor of r) |
//!
//! The change between the tracked values and these is ramped: a weight w ∈ [0, 1] moves toward 1
//! while the head is lost and toward 0 while it is tracked, by dt/ramp_time per cycle, and the
//! monitor reports (1 − w)·tracked + w·lost for r, f_O and α. So the repulsion never steps (a step of
//! f_max at the wrist was 11 982 N·m/s of torque rate on the Panda, against its limit of 1000). The one
//! exception is the first sample of a head never seen: the measured values hold from it on at once
//! (there is no repulsion to ramp from; the movement waited for the tracking).
use nalgebra::Vector3;

use crate::error::{SettingsError, require_non_negative, require_positive};
use crate::indicator::{RiskIndicator, RiskState};
use crate::tracking::HeadEstimate;

/// The repulsion while the head is lost. Default [`LostTracking::ProtectiveStop`] (docs/method.md §2.6
/// has the measurements it was chosen by).
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum LostTracking {
    /// f_O = f_max n from the last known position.
    MaximalRisk,
    /// No repulsion: a protective stop in place (α = 0, the task holding the tool at its phase).
    #[default]
    ProtectiveStop,
    /// The last pose's repulsion faded out with its age and its distance: r_d(d)(1 − a/max_age)⁺ f_max n.
    Blend {
        /// The age at which the repulsion has faded out \[s\] (> 0).
        max_age: f64,
    },
}

impl LostTracking {
    /// Its name, as a settings file or the command line spells it.
    pub fn name(&self) -> &'static str {
        match self {
            Self::MaximalRisk => "maximal-risk",
            Self::ProtectiveStop => "protective-stop",
            Self::Blend { .. } => "blend",
        }
    }
}

/// Settings of the lost-tracking behaviour.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LostTrackingSettings {
    /// The repulsion while the head is lost. Default [`LostTracking::default`].
    pub policy: LostTracking,
    /// The time over which r, f_O and α pass between the tracked and the lost values \[s\]; 0 steps.
    /// Default 0.05.
    pub ramp_time: f64,
}

impl Default for LostTrackingSettings {
    fn default() -> Self {
        Self {
            policy: LostTracking::default(),
            ramp_time: 0.05,
        }
    }
}

impl LostTrackingSettings {
    /// Checks the ramp time (finite, ≥ 0) and the blend's age (finite, > 0).
    pub fn validate(&self) -> Result<(), SettingsError> {
        require_non_negative("lost_tracking.ramp_time", self.ramp_time)?;
        if let LostTracking::Blend { max_age } = self.policy {
            require_positive("lost_tracking.max_age", max_age)?;
        }
        Ok(())
    }

    /// r, f_O and α while `head` is lost, from `tracked`, the indicator's assessment of its pose as
    /// if it were tracked, and `stale`, its assessment under the tracker's verdict (r = 1).
    pub fn lost_state(
        &self,
        indicator: &RiskIndicator,
        head: &HeadEstimate,
        tracked: &RiskState,
        stale: &RiskState,
    ) -> RiskState {
        let f_max = indicator.params().max_force;
        let force = match self.policy {
            LostTracking::MaximalRisk => stale.force,
            LostTracking::ProtectiveStop => Vector3::zeros(),
            LostTracking::Blend { max_age } => {
                let near = tracked
                    .geometry
                    .map_or(0.0, |g| indicator.risk_at(g.distance, std::f64::consts::PI));
                let young = head
                    .age
                    .map_or(0.0, |a| (1.0 - a / max_age).clamp(0.0, 1.0));
                stale.direction * (near * young * f_max)
            }
        };
        RiskState {
            force: if force.iter().all(|v| v.is_finite()) {
                force
            } else {
                Vector3::zeros()
            },
            ..*stale
        }
    }
}

/// The ramp's weight w of the lost values (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LostRamp {
    weight: f64,
}

impl LostRamp {
    /// Starting at `lost` (1) or tracked (0).
    pub fn new(lost: bool) -> Self {
        Self {
            weight: if lost { 1.0 } else { 0.0 },
        }
    }

    /// w after a cycle of `step` seconds toward lost (1) or tracked (0), over `ramp_time`.
    pub fn advance(&mut self, lost: bool, step: f64, ramp_time: f64) -> f64 {
        let target = if lost { 1.0 } else { 0.0 };
        self.weight = if ramp_time > 0.0 {
            let change = (step.max(0.0) / ramp_time).min(1.0);
            let w = self.weight + (target - self.weight).clamp(-change, change);
            if w.is_finite() {
                w.clamp(0.0, 1.0)
            } else {
                target
            }
        } else {
            target
        };
        self.weight
    }

    /// The weight now.
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// (1 − w)·tracked + w·lost for r, f_O and α; the rest (direction, geometry, basis) from the one
    /// that weighs more.
    pub fn blend(&self, tracked: &RiskState, lost: &RiskState) -> RiskState {
        let w = self.weight;
        if w <= 0.0 {
            return *tracked;
        }
        if w >= 1.0 {
            return *lost;
        }
        let base = if w >= 0.5 { lost } else { tracked };
        RiskState {
            risk: ((1.0 - w) * tracked.risk + w * lost.risk).clamp(0.0, 1.0),
            force: (1.0 - w) * tracked.force + w * lost.force,
            phase_rate: ((1.0 - w) * tracked.phase_rate + w * lost.phase_rate).max(0.0),
            ..*base
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ramp_moves_by_the_step_over_the_ramp_time() {
        let mut ramp = LostRamp::new(false);
        for k in 1..=50 {
            let w = ramp.advance(true, 1e-3, 0.05);
            assert!((w - k as f64 / 50.0).abs() < 1e-12, "{k}: {w}");
        }
        assert_eq!(ramp.advance(true, 1e-3, 0.05), 1.0);
        assert!((ramp.advance(false, 1e-2, 0.05) - 0.8).abs() < 1e-12);
        assert_eq!(ramp.advance(false, 1e-3, 0.0), 0.0);
        assert_eq!(ramp.advance(true, f64::NAN, 0.05), 0.0);
    }

    #[test]
    fn settings_are_checked() {
        let bad = LostTrackingSettings {
            policy: LostTracking::Blend { max_age: 0.0 },
            ..Default::default()
        };
        assert!(bad.validate().is_err());
        let bad = LostTrackingSettings {
            ramp_time: f64::NAN,
            ..Default::default()
        };
        assert!(bad.validate().is_err());
        assert!(LostTrackingSettings::default().validate().is_ok());
    }
}
