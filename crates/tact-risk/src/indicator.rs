//! The risk indicator r, the repulsive force f_O and the phase rate α (paper II.B, docs/method.md §2).
//!
//! From the head pose (x_U, R_U) and the robot's closest point x_O:
//!
//! - v = x_O − x_U, **from the head to the robot**. The paper prints x_U − x_O, but only x_O − x_U makes its
//!   own text hold (the risk peaks when the user is close and facing away, and f_O pushes the robot away
//!   from the user); docs/method.md §2 fixes this sign.
//! - d = |v|.
//! - u = R_U e_1, the gaze; ω = arccos(u·v/|v|) ∈ [0, π] (the cosine is clamped to [−1, 1] before the
//!   arccos): ω = 0 when the user looks straight at the robot, π when facing away.
//! - r = exp(−d²/(2σ_d²)) · exp(−(ω − π)²/(2σ_ω²)) ∈ [0, 1]: the paper's ratio of Gaussians
//!   N(d; 0, σ_d) N(ω; π, σ_ω) / (N(0; 0, σ_d) N(π; π, σ_ω)), with σ_d, σ_ω standard deviations.
//! - f_O = r f_max v/|v|: the repulsive force applied to the robot at x_O (away from the user).
//! - α = (1 − r) α_max: the phase rate of the movement's canonical system (see [`crate::clock`]).
//!
//! Degenerate inputs give defined, conservative results and never NaN (see [`RiskBasis`] and
//! [`DirectionSource`]).

use std::f64::consts::PI;

use nalgebra::Vector3;

use crate::error::{SettingsError, require_non_negative, require_positive};
use crate::numeric::{is_finite_quaternion, is_finite_vector, unit_and_norm};
use crate::pose::HeadPose;
use crate::tracking::HeadEstimate;

/// Parameters of the risk indicator, the repulsion and the phase rate.
///
/// The paper gives no values ("determined by the experimenter"); the defaults are those of docs/method.md
/// section 2.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiskParams {
    /// σ_d: standard deviation of the distance Gaussian, in m. Default 0.25 m (r = e^{−1/2} ≈ 0.61 at
    /// d = σ_d for a user facing away).
    pub sigma_distance: f64,
    /// σ_ω: standard deviation of the gaze-angle Gaussian (centred on ω = π), in rad. Default 1.0 rad.
    pub sigma_gaze: f64,
    /// f_max: magnitude of the repulsive force at r = 1, in N. Default 30 N.
    pub max_force: f64,
    /// α_max: phase rate of the canonical system at r = 0, in 1/s. Default 2.0 1/s: the decay the skill
    /// crate trains with (docs/method.md §1, s_n = s_{n−1}(1 − α dt) with α = 2), so that s here equals
    /// the training s at the same phase time. The phase time t = −ln(s)/α_max itself advances at
    /// (1 − r) of real time whatever α_max is; α_max only fixes the scale of s.
    pub max_phase_rate: f64,
    /// Below this head-to-robot distance, in m, the head counts as inside the robot's geometry (d = 0):
    /// ω and v/|v| are then undefined (or pure rounding noise), r = 1 and the direction comes from the
    /// caller's fallback. Default 1e-6 m, far below any motion-capture resolution.
    pub contact_distance: f64,
}

impl Default for RiskParams {
    fn default() -> Self {
        Self {
            sigma_distance: 0.25,
            sigma_gaze: 1.0,
            max_force: 30.0,
            max_phase_rate: 2.0,
            contact_distance: 1e-6,
        }
    }
}

impl RiskParams {
    /// Checks that σ_d, σ_ω and α_max are finite and > 0, and f_max and the contact distance finite
    /// and ≥ 0.
    pub fn validate(&self) -> Result<(), SettingsError> {
        require_positive("sigma_distance", self.sigma_distance)?;
        require_positive("sigma_gaze", self.sigma_gaze)?;
        require_non_negative("max_force", self.max_force)?;
        require_positive("max_phase_rate", self.max_phase_rate)?;
        require_non_negative("contact_distance", self.contact_distance)?;
        Ok(())
    }
}

/// The robot's point closest to the head, as the robot model computes it (an input of this crate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestPoint {
    /// x_O: the closest point of the robot's collision geometry to x_U, in the world frame, in m.
    pub position: Vector3<f64>,
    /// Direction in which to push the robot when the head is inside its geometry (d = 0), where
    /// v/|v| is undefined: e.g. the geometry's outward normal at x_O, or the last valid v/|v|. Need not
    /// be normalised. Unused while d > 0.
    pub fallback_direction: Vector3<f64>,
}

impl ClosestPoint {
    /// A closest point with its fallback direction.
    pub fn new(position: Vector3<f64>, fallback_direction: Vector3<f64>) -> Self {
        Self {
            position,
            fallback_direction,
        }
    }
}

/// The geometric quantities behind r, when a head pose and a closest point were available.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// v = x_O − x_U: from the head to the robot, in m.
    pub head_to_robot: Vector3<f64>,
    /// d = |v|, in m.
    pub distance: f64,
    /// u = R_U e_1, normalised (zero if the orientation was degenerate).
    pub gaze: Vector3<f64>,
    /// ω = arccos(u·v/|v|) ∈ [0, π], in rad. π (facing away, the conservative value) when v/|v| or u is
    /// undefined.
    pub gaze_angle: f64,
}

/// Why r has the value it has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum RiskBasis {
    /// r is the closed form evaluated on a fresh or held head pose.
    #[default]
    Measured,
    /// d ≤ `contact_distance` (head inside the robot's geometry): r = 1.
    Contact,
    /// The head pose is stale (no sample for the tracker's timeout): r = 1, repulsion from the last
    /// known head position.
    HeadStale,
    /// No head sample was ever received and the tracker's policy is maximal risk: r = 1, α = 0, and no
    /// force (there is no direction to push in).
    HeadNeverSeen,
    /// No head sample was ever received and the tracker's policy is "no user": r = 0, α = α_max, no
    /// force.
    NoUser,
    /// The head pose or x_O was not finite: r = 1.
    InvalidInput,
}

/// Where the direction of f_O came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum DirectionSource {
    /// v/|v|, from the head to the robot's closest point.
    #[default]
    HeadToRobot,
    /// The caller's [`ClosestPoint::fallback_direction`] (d = 0 or an invalid input).
    Fallback,
    /// −u, away from where the user looks, because the fallback direction was zero or not finite: with
    /// r = 1 the user is assumed to face away, i.e. the robot to be behind the head.
    OppositeGaze,
    /// No usable direction: f_O = 0.
    None,
}

/// Output of the risk indicator for one cycle. Every number is finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiskState {
    /// r ∈ [0, 1].
    pub risk: f64,
    /// f_O = r f_max n, in N, with n = [`Self::direction`]: the force to apply to the robot at x_O.
    pub force: Vector3<f64>,
    /// n: unit direction of f_O (v/|v| normally), or zero when there is none.
    pub direction: Vector3<f64>,
    /// α = (1 − r) α_max ∈ [0, α_max], in 1/s.
    pub phase_rate: f64,
    /// v, d, u and ω, when a head pose and a finite x_O were available.
    pub geometry: Option<Geometry>,
    /// Why r has this value.
    pub basis: RiskBasis,
    /// Where the direction came from.
    pub direction_source: DirectionSource,
}

/// The risk indicator with validated parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiskIndicator {
    params: RiskParams,
    /// 1/(2σ_d²)
    distance_weight: f64,
    /// 1/(2σ_ω²)
    gaze_weight: f64,
}

impl RiskIndicator {
    /// An indicator with the given parameters (checked with [`RiskParams::validate`]).
    pub fn new(params: RiskParams) -> Result<Self, SettingsError> {
        params.validate()?;
        let distance_weight = 0.5 / (params.sigma_distance * params.sigma_distance);
        let gaze_weight = 0.5 / (params.sigma_gaze * params.sigma_gaze);
        require_positive("1/(2 sigma_distance^2)", distance_weight)?;
        require_positive("1/(2 sigma_gaze^2)", gaze_weight)?;
        Ok(Self {
            params,
            distance_weight,
            gaze_weight,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &RiskParams {
        &self.params
    }

    /// The closed form r(d, ω) = exp(−d²/(2σ_d²)) exp(−(ω − π)²/(2σ_ω²)), e.g. to plot the risk
    /// function (paper Fig. 6, left). A NaN argument gives r = 1 (conservative); d = ±∞ gives 0.
    pub fn risk_at(&self, distance: f64, gaze_angle: f64) -> f64 {
        let off_axis = gaze_angle - PI;
        let exponent =
            distance * distance * self.distance_weight + off_axis * off_axis * self.gaze_weight;
        if exponent.is_nan() {
            1.0
        } else {
            (-exponent).exp().clamp(0.0, 1.0)
        }
    }

    /// α = (1 − r) α_max for a given r (r is clamped to [0, 1], NaN counts as 1).
    pub fn phase_rate_for(&self, risk: f64) -> f64 {
        let risk = if risk.is_nan() {
            1.0
        } else {
            risk.clamp(0.0, 1.0)
        };
        ((1.0 - risk) * self.params.max_phase_rate).max(0.0)
    }

    /// r, f_O and α for a head pose and the robot's closest point.
    ///
    /// - d > `contact_distance`: the closed form, direction v/|v| ([`RiskBasis::Measured`]).
    /// - d ≤ `contact_distance` (head inside the geometry): r = 1, ω reported as π, direction from the
    ///   fallback ([`RiskBasis::Contact`]).
    /// - a non-finite head pose or x_O: r = 1, direction from the fallback, no geometry
    ///   ([`RiskBasis::InvalidInput`]).
    ///
    /// The fallback chain for the direction is: the caller's fallback direction, then −u, then none
    /// (f_O = 0). A degenerate orientation (u = 0) counts as facing away (ω = π).
    pub fn evaluate(&self, head: &HeadPose, closest: &ClosestPoint) -> RiskState {
        let gaze = if is_finite_quaternion(&head.orientation) {
            unit_and_norm(&head.gaze()).map(|(u, _)| u)
        } else {
            None
        };
        if !is_finite_vector(&head.position) || !is_finite_vector(&closest.position) {
            return self.maximal(None, RiskBasis::InvalidInput, closest, gaze.as_ref());
        }
        let head_to_robot = closest.position - head.position;
        if !is_finite_vector(&head_to_robot) {
            // v overflowed (coordinates near f64::MAX).
            return self.maximal(None, RiskBasis::InvalidInput, closest, gaze.as_ref());
        }
        let gaze_or_zero = gaze.unwrap_or_else(Vector3::zeros);
        match unit_and_norm(&head_to_robot) {
            Some((direction, distance)) if distance > self.params.contact_distance => {
                let gaze_angle = match gaze {
                    Some(u) => u.dot(&direction).clamp(-1.0, 1.0).acos(),
                    None => PI,
                };
                let geometry = Geometry {
                    head_to_robot,
                    distance: distance.min(f64::MAX),
                    gaze: gaze_or_zero,
                    gaze_angle,
                };
                self.state(
                    self.risk_at(distance, gaze_angle),
                    direction,
                    Some(geometry),
                    RiskBasis::Measured,
                    DirectionSource::HeadToRobot,
                )
            }
            _ => {
                let geometry = Geometry {
                    head_to_robot,
                    distance: head_to_robot.norm(),
                    gaze: gaze_or_zero,
                    gaze_angle: PI,
                };
                self.maximal(Some(geometry), RiskBasis::Contact, closest, gaze.as_ref())
            }
        }
    }

    /// r, f_O and α for the tracker's head estimate, applying its verdict:
    ///
    /// - a fresh or held pose: [`Self::evaluate`];
    /// - a stale pose: r = 1, α = 0, f_O = f_max along v/|v| from the last known head position
    ///   ([`RiskBasis::HeadStale`]; the geometry is still reported);
    /// - never seen, maximal-risk policy: r = 1, α = 0, f_O = 0 ([`RiskBasis::HeadNeverSeen`]);
    /// - never seen, no-user policy: r = 0, α = α_max, f_O = 0 ([`RiskBasis::NoUser`]).
    ///
    /// `closest` is ignored when no head pose is known.
    pub fn assess(&self, head: &HeadEstimate, closest: &ClosestPoint) -> RiskState {
        match (&head.pose, head.assume_max_risk) {
            (Some(pose), false) => self.evaluate(pose, closest),
            (Some(pose), true) => {
                let evaluated = self.evaluate(pose, closest);
                let basis = match evaluated.basis {
                    RiskBasis::InvalidInput => RiskBasis::InvalidInput,
                    _ => RiskBasis::HeadStale,
                };
                self.state(
                    1.0,
                    evaluated.direction,
                    evaluated.geometry,
                    basis,
                    evaluated.direction_source,
                )
            }
            (None, true) => self.state(
                1.0,
                Vector3::zeros(),
                None,
                RiskBasis::HeadNeverSeen,
                DirectionSource::None,
            ),
            (None, false) => self.no_user(),
        }
    }

    /// The result with no user at all: r = 0, α = α_max, f_O = 0.
    pub fn no_user(&self) -> RiskState {
        self.state(
            0.0,
            Vector3::zeros(),
            None,
            RiskBasis::NoUser,
            DirectionSource::None,
        )
    }

    /// r = 1 with the direction from the fallback chain.
    fn maximal(
        &self,
        geometry: Option<Geometry>,
        basis: RiskBasis,
        closest: &ClosestPoint,
        gaze: Option<&Vector3<f64>>,
    ) -> RiskState {
        let (direction, source) = if let Some((n, _)) = unit_and_norm(&closest.fallback_direction) {
            (n, DirectionSource::Fallback)
        } else if let Some(u) = gaze {
            (-u, DirectionSource::OppositeGaze)
        } else {
            (Vector3::zeros(), DirectionSource::None)
        };
        self.state(1.0, direction, geometry, basis, source)
    }

    fn state(
        &self,
        risk: f64,
        direction: Vector3<f64>,
        geometry: Option<Geometry>,
        basis: RiskBasis,
        direction_source: DirectionSource,
    ) -> RiskState {
        RiskState {
            risk,
            force: direction * (risk * self.params.max_force),
            direction,
            phase_rate: self.phase_rate_for(risk),
            geometry,
            basis,
            direction_source,
        }
    }
}

impl Default for RiskIndicator {
    /// The indicator with [`RiskParams::default`].
    fn default() -> Self {
        let params = RiskParams::default();
        Self {
            params,
            distance_weight: 0.5 / (params.sigma_distance * params.sigma_distance),
            gaze_weight: 0.5 / (params.sigma_gaze * params.sigma_gaze),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_params() {
        for params in [
            RiskParams {
                sigma_distance: 0.0,
                ..Default::default()
            },
            RiskParams {
                sigma_gaze: f64::NAN,
                ..Default::default()
            },
            RiskParams {
                max_force: -1.0,
                ..Default::default()
            },
            RiskParams {
                max_phase_rate: 0.0,
                ..Default::default()
            },
            RiskParams {
                sigma_distance: 1e-200, // 1/(2σ²) overflows
                ..Default::default()
            },
        ] {
            assert!(RiskIndicator::new(params).is_err(), "{params:?}");
        }
        assert!(RiskIndicator::new(RiskParams::default()).is_ok());
    }

    #[test]
    fn default_indicator_uses_default_params() {
        let indicator = RiskIndicator::default();
        assert_eq!(*indicator.params(), RiskParams::default());
        assert_eq!(
            indicator.risk_at(0.25, PI),
            RiskIndicator::new(RiskParams::default())
                .unwrap()
                .risk_at(0.25, PI)
        );
    }

    #[test]
    fn risk_at_handles_non_finite_arguments() {
        let indicator = RiskIndicator::default();
        assert_eq!(indicator.risk_at(f64::NAN, 0.0), 1.0);
        assert_eq!(indicator.risk_at(0.0, f64::NAN), 1.0);
        assert_eq!(indicator.risk_at(f64::INFINITY, PI), 0.0);
        assert_eq!(indicator.phase_rate_for(f64::NAN), 0.0);
        assert_eq!(indicator.phase_rate_for(-3.0), 2.0);
    }
}
