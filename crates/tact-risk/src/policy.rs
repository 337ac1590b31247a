//! What the robot does about the user: the paper's reaction, or one of the baselines a study compares it
//! with (docs/method.md §2.7).
//!
//! Every policy reports the same r, the paper's (so that a study measures every strategy's exposure with
//! one yardstick, the risk integral); the policies differ in the repulsion f_O and the phase rate α that
//! they act on:
//!
//! | policy | f_O | α |
//! | --- | --- | --- |
//! | [`SafetyPolicy::Paper`] | r f_max n | (1 − r) α_max |
//! | [`SafetyPolicy::DistanceOnly`] | r_d f_max n | (1 − r_d) α_max, r_d = exp(−d²/(2σ_d²)) |
//! | [`SafetyPolicy::Ignore`] | 0 | α_max |
//! | [`SafetyPolicy::SpeedSeparation`] | 0 | k α_max, k the speed override of [`crate::separation`] |
//!
//! r_d is the paper's r with the gaze term at its maximum: every user is taken as facing away, which is
//! the conservative reading of a sensor that cannot see the gaze.
use crate::error::SettingsError;
use crate::indicator::{RiskBasis, RiskIndicator, RiskState};
use crate::separation::SeparationParams;
use crate::tracking::HeadEstimate;

/// What the robot does about the user. Default: [`SafetyPolicy::Paper`].
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SafetyPolicy {
    /// The paper (II.B): repulsion and slow-down from the risk of distance and gaze.
    #[default]
    Paper,
    /// The paper's repulsion and slow-down with a risk from the distance alone (no gaze).
    DistanceOnly,
    /// No reaction at all (the task alone): the reference every safety strategy pays against.
    Ignore,
    /// Speed and separation monitoring after ISO/TS 15066: no repulsion; the movement is slowed so that
    /// the separation stays above the protective separation distance, and stopped where it cannot.
    SpeedSeparation(SeparationParams),
}

impl SafetyPolicy {
    /// Its name, as the command line spells the strategy.
    pub fn name(&self) -> &'static str {
        match self {
            SafetyPolicy::Paper => "paper",
            SafetyPolicy::DistanceOnly => "distance-only",
            SafetyPolicy::Ignore => "task-only",
            SafetyPolicy::SpeedSeparation(_) => "ssm",
        }
    }

    /// Checks the separation monitoring's constants (the other policies have none).
    pub fn validate(&self) -> Result<(), SettingsError> {
        match self {
            SafetyPolicy::SpeedSeparation(p) => p.validate(),
            _ => Ok(()),
        }
    }

    /// The policy's f_O and α from the paper's assessment `paper` of `head`. r is left as the paper's.
    pub fn apply(
        &self,
        indicator: &RiskIndicator,
        head: &HeadEstimate,
        paper: RiskState,
    ) -> RiskState {
        let max_rate = indicator.params().max_phase_rate;
        match self {
            SafetyPolicy::Paper => paper,
            SafetyPolicy::Ignore => RiskState {
                force: nalgebra::Vector3::zeros(),
                phase_rate: max_rate,
                ..paper
            },
            SafetyPolicy::DistanceOnly => {
                let acted = match (paper.basis, paper.geometry) {
                    (RiskBasis::Measured, Some(g)) => {
                        indicator.risk_at(g.distance, std::f64::consts::PI)
                    }
                    // Stale, contact, invalid: the paper's verdict (r = 1, or 0 with no user) stands.
                    _ => paper.risk,
                };
                RiskState {
                    force: paper.direction * (acted * indicator.params().max_force),
                    phase_rate: indicator.phase_rate_for(acted),
                    ..paper
                }
            }
            SafetyPolicy::SpeedSeparation(p) => {
                let override_factor = match (paper.basis, paper.geometry) {
                    (RiskBasis::Measured, Some(g)) => {
                        let toward_robot = if g.distance > 0.0 {
                            head.velocity.dot(&g.head_to_robot) / g.distance
                        } else {
                            0.0
                        };
                        p.speed_override(g.distance, toward_robot)
                    }
                    (RiskBasis::NoUser, _) => 1.0,
                    // Stale, never seen under the maximal-risk policy, contact, invalid: stop.
                    _ => 0.0,
                };
                RiskState {
                    force: nalgebra::Vector3::zeros(),
                    phase_rate: override_factor * max_rate,
                    ..paper
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::indicator::ClosestPoint;
    use crate::pose::HeadPose;
    use crate::tracking::TrackingStatus;
    use nalgebra::{UnitQuaternion, Vector3};

    fn estimate(position: Vector3<f64>, velocity: Vector3<f64>) -> HeadEstimate {
        HeadEstimate {
            status: TrackingStatus::Tracking,
            pose: Some(HeadPose::new(position, UnitQuaternion::identity())),
            velocity,
            sigma: 0.0,
            age: Some(0.0),
            assume_max_risk: false,
        }
    }

    /// The head at the origin looking along +x, the robot 0.3 m away along +x: the user looks at it.
    fn attentive() -> (RiskIndicator, HeadEstimate, RiskState) {
        let indicator = RiskIndicator::default();
        let head = estimate(Vector3::zeros(), Vector3::zeros());
        let closest = ClosestPoint::new(Vector3::new(0.3, 0.0, 0.0), Vector3::zeros());
        let paper = indicator.assess(&head, &closest);
        (indicator, head, paper)
    }

    #[test]
    fn distance_only_ignores_the_gaze() {
        let (indicator, head, paper) = attentive();
        let acted = SafetyPolicy::DistanceOnly.apply(&indicator, &head, paper);
        let r_d = (-0.3f64.powi(2) / (2.0 * 0.25f64.powi(2))).exp();
        assert_eq!(acted.risk, paper.risk, "r stays the paper's");
        assert!(
            paper.risk < 1e-2 * r_d,
            "the attentive user's r is exp(-π²/2) of r_d"
        );
        assert!((acted.force.norm() - 30.0 * r_d).abs() < 1e-12);
        assert!((acted.phase_rate - 2.0 * (1.0 - r_d)).abs() < 1e-12);
    }

    #[test]
    fn task_only_neither_pushes_nor_slows() {
        let (indicator, head, mut paper) = attentive();
        paper.risk = 1.0;
        let acted = SafetyPolicy::Ignore.apply(&indicator, &head, paper);
        assert_eq!(acted.force, Vector3::zeros());
        assert_eq!(acted.phase_rate, 2.0);
    }

    #[test]
    fn separation_monitoring_stops_when_stale_and_runs_without_user() {
        let indicator = RiskIndicator::default();
        let policy = SafetyPolicy::SpeedSeparation(SeparationParams::with_max_robot_speed(0.5));
        let head = estimate(Vector3::zeros(), Vector3::zeros());
        let stale = HeadEstimate {
            assume_max_risk: true,
            status: TrackingStatus::Stale,
            ..head
        };
        let closest = ClosestPoint::new(Vector3::new(2.0, 0.0, 0.0), Vector3::zeros());
        let acted = policy.apply(&indicator, &stale, indicator.assess(&stale, &closest));
        assert_eq!(acted.phase_rate, 0.0);
        let acted = policy.apply(&indicator, &head, indicator.no_user());
        assert_eq!(acted.phase_rate, 2.0);
    }
}
