//! The paper's Fig. 1 behaviour in 2-D: a point mass driven by the learned mixture of PD systems plus the
//! human-aware repulsion, with no robot (paper II.B, docs/method.md §1, §2 and §7, claims 4 to 6).
//!
//! # The model
//!
//! The "robot" is a point of mass m at x ∈ R², so its point closest to the user is itself, x_O = x. Each step
//! of length dt, at real time n·dt (n = 0, 1, ...):
//!
//! 1. the phase time t of the step is read from the clock **before** it is advanced (the first step has
//!    t = 0, as in the skill crate's reproduction);
//! 2. the risk indicator of `tact-risk` gives, from the head pose and x_O = x, the risk r, the repulsion
//!    f_O = r f_max v/|v| with v = x_O − x_U (from the head to the point) and the phase rate
//!    α = (1 − r) α_max (docs/method.md §2);
//! 3. the acceleration is ẍ = x̂̈(t, x, ẋ) + f_O/m, with x̂̈ eq. (1) of the learned
//!    [`SkillModel`] ([`SkillModel::desired_acceleration_with`], per-state form by default);
//! 4. semi-implicit Euler, as the skill crate's kinematic reproduction: ẋ += ẍ dt, then x += ẋ dt;
//! 5. the clock advances by dt with this step's α held over it.
//!
//! tact-risk works in 3-D: the plane is embedded as z = 0, the head lies in it and looks along an in-plane
//! gaze u, so every force it returns has z = 0.
//!
//! # The clock
//!
//! [`PhaseIntegration::Exact`] (the default) is `tact_risk::PhaseClock`: ṡ = −α s integrated exactly over a
//! step, t = −ln(s)/α_max, at the skill's training scale c = −ln(1 − α dt_d)/(α dt_d) (dt_d the
//! demonstrations' period): t advances by exactly (1 − r)·c·dt, so the phase time describes the
//! demonstrations' own time (docs/method.md §1.14). [`PhaseIntegration::Discrete`] is the skill crate's
//! reproduction clock, `tact_skill::PhaseClock::for_training`, which advances by the same c·dt per step
//! scaled by α/α_max; with no user it reproduces the skill crate's kinematic reproduction bit for bit, and
//! the two clocks differ only by rounding.
//!
//! # Fig. 1
//!
//! [`Fig1Demos`] (tact-skill's `synthetic`, beside the tray and ironing) builds a Fig.-1-like
//! demonstration set (a curved 2-D path whose demonstrations spread widely at the start and agree at the
//! end; every number is documented there); [`Fig1Learn::learn`] (and the shorthand [`fig1_model`]) learns
//! it with the planar point's stiffness range ([`fig1_sizing`]), and [`head_beside_path`] places a head
//! beside a point of an undisturbed run, watching that point or looking away from it.
//! [`PlanarRun::path_deviation`] measures how far a run strays from another run's path.

use std::fmt::Write as _;

use nalgebra::{Vector2, Vector3};
use tact_risk::{
    ClockSettings, ClosestPoint, HeadPose, PhaseClock, RiskIndicator, RiskParams, RiskState,
    SettingsError,
};
use tact_skill::synthetic::{FIG1_STATES, Fig1Demos};
use tact_skill::{Blend, BufferLengthError, LearnParams, SkillError, SkillModel};

/// What can go wrong when setting up a planar run.
#[derive(Debug, thiserror::Error)]
pub enum PlanarError {
    /// The skill crate refused (learning, a demonstration, a clock rate).
    #[error(transparent)]
    Skill(#[from] SkillError),
    /// The risk crate refused the settings (σ_d, σ_ω, f_max, α_max).
    #[error(transparent)]
    Risk(#[from] SettingsError),
    /// A buffer of the wrong length was passed to the skill model (cannot happen once the model is 2-D).
    #[error(transparent)]
    Buffer(#[from] BufferLengthError),
    /// The model is not 2-D.
    #[error("the planar example needs a 2-D skill model, this one has D = {0}")]
    Dimension(usize),
    /// A parameter of the scenario is out of range.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's field name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
}

/// The user's head in the plane: its position x_U and its gaze u (the head's e_1 axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarHead {
    /// x_U, in m.
    pub position: Vector2<f64>,
    /// u, the gaze direction (need not be normalised; a zero gaze counts as e_1, as
    /// [`HeadPose::looking_along`] does).
    pub gaze: Vector2<f64>,
}

impl PlanarHead {
    /// A head at `position` looking along `gaze`.
    pub fn new(position: Vector2<f64>, gaze: Vector2<f64>) -> Self {
        Self { position, gaze }
    }

    /// A head at `position` whose gaze makes the angle `angle` (rad, counter-clockwise) with the x axis.
    pub fn with_angle(position: Vector2<f64>, angle: f64) -> Self {
        Self::new(position, Vector2::new(angle.cos(), angle.sin()))
    }

    /// A head at `position` looking at `target` (ω = 0 for a point at `target`).
    pub fn looking_at(position: Vector2<f64>, target: Vector2<f64>) -> Self {
        Self::new(position, target - position)
    }

    /// A head at `position` looking straight away from `target` (ω = π for a point at `target`).
    pub fn looking_away_from(position: Vector2<f64>, target: Vector2<f64>) -> Self {
        Self::new(position, position - target)
    }

    /// The 3-D head pose of tact-risk: the plane is z = 0, the gaze in the plane.
    pub fn pose(&self) -> HeadPose {
        HeadPose::looking_along(
            Vector3::new(self.position.x, self.position.y, 0.0),
            &Vector3::new(self.gaze.x, self.gaze.y, 0.0),
        )
    }
}

/// How the phase clock is integrated over a step (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PhaseIntegration {
    /// `tact_risk::PhaseClock`: s ← s·exp(−α dt), t advances by exactly (1 − r)·c·dt, c the skill's
    /// training scale (default; docs/method.md §2).
    #[default]
    Exact,
    /// `tact_skill::PhaseClock::for_training`: the skill crate's reproduction clock, c·dt per step scaled by
    /// the phase rate (at the demonstrations' own period, the authors' s ← s(1 − α dt)).
    Discrete,
}

/// A planar run's settings. Every field has a documented default ([`PlanarScenario::default`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarScenario {
    /// The user's head; `None` (default): no user, r = 0, α = α_max, f_O = 0.
    pub head: Option<PlanarHead>,
    /// m, the point's mass, in kg: ẍ = x̂̈ + f_O/m. Default 1 kg. The paper gives no value; with a unit mass
    /// the learned stiffnesses ([`fig1_sizing`]: κ_min..κ_max = 200..3000 1/s²) are also N/m, so a full
    /// repulsion (f_max = 30 N) holds the point 1 to 15 cm off its attractor.
    pub mass: f64,
    /// f_max, in N. Default 30 N (docs/method.md §2).
    pub max_force: f64,
    /// σ_d, standard deviation of the distance Gaussian, in m. Default 0.25 m (docs/method.md §2).
    pub sigma_distance: f64,
    /// σ_ω, standard deviation of the gaze-angle Gaussian, in rad. Default 1.0 rad (docs/method.md §2).
    pub sigma_gaze: f64,
    /// α_max, in 1/s. Default 2/s, the rate the skill is trained with (docs/method.md §1).
    pub max_phase_rate: f64,
    /// Length of the run in real time, in s. `None` (default): twice the movement's duration (the phase
    /// time of the model's last state), which leaves room for the slowing near the user. The run has
    /// round(duration/dt) steps (at least one).
    pub duration: Option<f64>,
    /// The step, in s. Default 1 ms (the controllers' 1 kHz rate).
    pub dt: f64,
    /// The start point, at rest. `None` (default): the mean start of the demonstrations.
    pub start: Option<Vector2<f64>>,
    /// Which form of eq. (1). Default the paper's per-state form.
    pub blend: Blend,
    /// How the phase clock is integrated. Default [`PhaseIntegration::Exact`] (tact-risk's clock).
    pub clock: PhaseIntegration,
}

impl Default for PlanarScenario {
    fn default() -> Self {
        Self {
            head: None,
            mass: 1.0,
            max_force: 30.0,
            sigma_distance: 0.25,
            sigma_gaze: 1.0,
            max_phase_rate: 2.0,
            duration: None,
            dt: 1e-3,
            start: None,
            blend: Blend::PerState,
            clock: PhaseIntegration::Exact,
        }
    }
}

impl PlanarScenario {
    /// The default scenario with a user's head.
    pub fn with_head(head: PlanarHead) -> Self {
        Self {
            head: Some(head),
            ..Self::default()
        }
    }

    /// The risk parameters of tact-risk for these settings (its default contact distance).
    pub fn risk_params(&self) -> RiskParams {
        RiskParams {
            sigma_distance: self.sigma_distance,
            sigma_gaze: self.sigma_gaze,
            max_force: self.max_force,
            max_phase_rate: self.max_phase_rate,
            ..RiskParams::default()
        }
    }
}

/// One step of a planar run. Every number is finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarSample {
    /// Real time n·dt, in s.
    pub time: f64,
    /// Phase time t = −ln(s)/α_max at which eq. (1) was evaluated in this step, in s.
    pub phase_time: f64,
    /// x, in m.
    pub position: Vector2<f64>,
    /// ẋ, in m/s.
    pub velocity: Vector2<f64>,
    /// ẍ = x̂̈ + f_O/m applied in this step, in m/s².
    pub acceleration: Vector2<f64>,
    /// r ∈ [0, 1].
    pub risk: f64,
    /// f_O, in N.
    pub force: Vector2<f64>,
    /// α = (1 − r) α_max, in 1/s.
    pub phase_rate: f64,
    /// d = |x_O − x_U|, in m (`None` without a user).
    pub distance: Option<f64>,
    /// ω ∈ [0, π], in rad (`None` without a user).
    pub gaze_angle: Option<f64>,
}

impl PlanarSample {
    /// |f_O|, in N.
    pub fn force_norm(&self) -> f64 {
        self.force.norm()
    }
}

/// A planar run: one sample per step.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarRun {
    /// The step, in s.
    pub dt: f64,
    /// α_max, in 1/s.
    pub max_phase_rate: f64,
    /// The steps, in order.
    pub samples: Vec<PlanarSample>,
}

/// Runs `scenario` with the 2-D skill `model` (see the module docs for the equations and the order of a
/// step).
pub fn run(model: &SkillModel, scenario: &PlanarScenario) -> Result<PlanarRun, PlanarError> {
    if model.dim() != 2 {
        return Err(PlanarError::Dimension(model.dim()));
    }
    let positive = |name: &'static str, value: f64| {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(PlanarError::InvalidParameter {
                name,
                value,
                reason: "must be finite and > 0",
            })
        }
    };
    positive("mass", scenario.mass)?;
    positive("dt", scenario.dt)?;
    let duration = scenario
        .duration
        .unwrap_or_else(|| 2.0 * movement_duration(model));
    positive("duration", duration)?;
    let steps = ((duration / scenario.dt).round() as usize).max(1);
    let indicator = RiskIndicator::new(scenario.risk_params())?;
    let mut clock = Clock::new(scenario.clock, model, scenario.max_phase_rate, scenario.dt)?;
    let pose = scenario.head.as_ref().map(PlanarHead::pose);
    if let Some(p) = &pose {
        let finite = p.position.iter().all(|c| c.is_finite());
        if !finite {
            return Err(PlanarError::InvalidParameter {
                name: "head.position",
                value: f64::NAN,
                reason: "must be finite",
            });
        }
    }
    let mut x = match scenario.start {
        Some(s) => s,
        None => Vector2::new(model.mean_start()[0], model.mean_start()[1]),
    };
    if !x.iter().all(|c| c.is_finite()) {
        return Err(PlanarError::InvalidParameter {
            name: "start",
            value: f64::NAN,
            reason: "must be finite",
        });
    }
    let mut v = Vector2::zeros();
    let mut task = [0.0f64; 2];
    // The direction to push in if the head is ever exactly at the point (d = 0): the last valid v/|v|.
    let mut fallback = Vector3::zeros();
    let mut samples = Vec::with_capacity(steps);
    for n in 0..steps {
        let t = clock.time();
        let risk: RiskState = match &pose {
            Some(p) => {
                let closest = ClosestPoint::new(Vector3::new(x.x, x.y, 0.0), fallback);
                let state = indicator.evaluate(p, &closest);
                if state.direction_source == tact_risk::DirectionSource::HeadToRobot {
                    fallback = state.direction;
                }
                state
            }
            None => indicator.no_user(),
        };
        let force = Vector2::new(risk.force.x, risk.force.y);
        model.desired_acceleration_with(
            scenario.blend,
            t,
            x.as_slice(),
            v.as_slice(),
            &mut task,
        )?;
        let a = Vector2::new(task[0], task[1]) + force / scenario.mass;
        samples.push(PlanarSample {
            time: n as f64 * scenario.dt,
            phase_time: t,
            position: x,
            velocity: v,
            acceleration: a,
            risk: risk.risk,
            force,
            phase_rate: risk.phase_rate,
            distance: risk.geometry.map(|g| g.distance),
            gaze_angle: risk.geometry.map(|g| g.gaze_angle),
        });
        v += a * scenario.dt;
        x += v * scenario.dt;
        clock.advance(risk.phase_rate);
    }
    Ok(PlanarRun {
        dt: scenario.dt,
        max_phase_rate: scenario.max_phase_rate,
        samples,
    })
}

/// The movement's duration in phase time: the centre of the model's last state, T̄·dt.
pub fn movement_duration(model: &SkillModel) -> f64 {
    model.basis().centres().iter().copied().fold(0.0, f64::max)
}

enum Clock {
    Exact(PhaseClock, f64),
    /// The skill crate's clock and the ratio α_model/α_max that turns a phase rate into its own.
    Discrete(tact_skill::PhaseClock, f64),
}

impl Clock {
    fn new(
        kind: PhaseIntegration,
        model: &SkillModel,
        max_phase_rate: f64,
        dt: f64,
    ) -> Result<Self, PlanarError> {
        Ok(match kind {
            PhaseIntegration::Exact => {
                let settings = ClockSettings {
                    time_scale: model.phase_time_scale(),
                    ..ClockSettings::default()
                };
                Clock::Exact(PhaseClock::new(max_phase_rate, settings)?, dt)
            }
            PhaseIntegration::Discrete => Clock::Discrete(
                tact_skill::PhaseClock::for_training(model.alpha(), model.dt(), dt)?,
                model.alpha() / max_phase_rate,
            ),
        })
    }

    fn time(&self) -> f64 {
        match self {
            Clock::Exact(c, _) => c.phase_time(),
            Clock::Discrete(c, _) => c.time(),
        }
    }

    fn advance(&mut self, phase_rate: f64) {
        match self {
            Clock::Exact(c, dt) => {
                c.advance(phase_rate, *dt);
            }
            Clock::Discrete(c, ratio) => c.advance_at(phase_rate * *ratio),
        }
    }
}

impl PlanarRun {
    /// The number of steps.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether the run has no step (never, for a run made by [`run`]).
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The last step.
    pub fn last(&self) -> &PlanarSample {
        self.samples.last().expect("a run has at least one step")
    }

    /// The position at phase time `phase_time`, linearly interpolated between steps (clamped to the run's
    /// first and last phase times). Steps at which the clock stood still are skipped.
    pub fn position_at_phase(&self, phase_time: f64) -> Vector2<f64> {
        self.interpolate_at_phase(phase_time, |s| s.position)
    }

    /// The velocity at phase time `phase_time`, interpolated as [`Self::position_at_phase`].
    pub fn velocity_at_phase(&self, phase_time: f64) -> Vector2<f64> {
        self.interpolate_at_phase(phase_time, |s| s.velocity)
    }

    fn interpolate_at_phase(
        &self,
        phase_time: f64,
        f: impl Fn(&PlanarSample) -> Vector2<f64>,
    ) -> Vector2<f64> {
        let s = &self.samples;
        let k = s.partition_point(|p| p.phase_time < phase_time);
        if k == 0 {
            return f(&s[0]);
        }
        if k == s.len() {
            return f(&s[s.len() - 1]);
        }
        let (a, b) = (&s[k - 1], &s[k]);
        let span = b.phase_time - a.phase_time;
        let w = if span > 0.0 {
            (phase_time - a.phase_time) / span
        } else {
            1.0
        };
        f(a) * (1.0 - w) + f(b) * w
    }

    /// The largest distance from a point of this run to the path of `reference` (the polyline through its
    /// positions), in m: how far this run strays from the other's path, whatever the timing.
    pub fn path_deviation(&self, reference: &PlanarRun) -> f64 {
        let path = reference.polyline(1e-5);
        self.samples
            .iter()
            .map(|s| distance_to_polyline(&s.position, &path))
            .fold(0.0, f64::max)
    }

    /// The largest |x(t) − x_ref(t)| over the run at equal phase time t (x_ref interpolated on
    /// `reference` at the phase time of each step), in m.
    pub fn phase_aligned_deviation(&self, reference: &PlanarRun) -> f64 {
        self.samples
            .iter()
            .map(|s| (s.position - reference.position_at_phase(s.phase_time)).norm())
            .fold(0.0, f64::max)
    }

    /// The positions of the run with consecutive points closer than `tol` merged (the path at rest).
    fn polyline(&self, tol: f64) -> Vec<Vector2<f64>> {
        let mut out: Vec<Vector2<f64>> = Vec::with_capacity(self.samples.len());
        for s in &self.samples {
            if out.last().is_none_or(|p| (s.position - p).norm() >= tol) {
                out.push(s.position);
            }
        }
        let last = self.last().position;
        if out.last() != Some(&last) {
            out.push(last);
        }
        out
    }

    /// The step of smallest α and that α.
    pub fn min_phase_rate(&self) -> (usize, f64) {
        self.samples
            .iter()
            .enumerate()
            .map(|(i, s)| (i, s.phase_rate))
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
    }

    /// The step of largest |f_O| and that |f_O|.
    pub fn max_force(&self) -> (usize, f64) {
        self.samples
            .iter()
            .enumerate()
            .map(|(i, s)| (i, s.force_norm()))
            .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a })
    }

    /// The step closest to the head and its distance d (`None` without a user).
    pub fn closest_approach(&self) -> Option<(usize, f64)> {
        self.samples
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.distance.map(|d| (i, d)))
            .fold(None, |a: Option<(usize, f64)>, b| match a {
                Some(a) if a.1 <= b.1 => Some(a),
                _ => Some(b),
            })
    }

    /// How far the phase time lags real time at the end of the run: time − phase time of the last step,
    /// i.e. ∫ r dt with the exact clock, in s.
    pub fn phase_lag(&self) -> f64 {
        let l = self.last();
        l.time - l.phase_time
    }

    /// The run as CSV: a header `time,phase_time,x,y,vx,vy,risk,force,fx,fy,alpha,distance,gaze_angle`
    /// and one line per step (distance and gaze angle empty without a user).
    pub fn to_csv(&self) -> String {
        let mut out =
            String::from("time,phase_time,x,y,vx,vy,risk,force,fx,fy,alpha,distance,gaze_angle\n");
        for s in &self.samples {
            let opt = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                s.time,
                s.phase_time,
                s.position.x,
                s.position.y,
                s.velocity.x,
                s.velocity.y,
                s.risk,
                s.force_norm(),
                s.force.x,
                s.force.y,
                s.phase_rate,
                opt(s.distance),
                opt(s.gaze_angle),
            );
        }
        out
    }
}

/// The distance from `p` to the polyline `path` (a point if it has one vertex).
pub fn distance_to_polyline(p: &Vector2<f64>, path: &[Vector2<f64>]) -> f64 {
    match path {
        [] => f64::INFINITY,
        [a] => (p - a).norm(),
        _ => path
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0], w[1]);
                let ab = b - a;
                let len2 = ab.norm_squared();
                let s = if len2 > 0.0 {
                    ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (p - (a + ab * s)).norm()
            })
            .fold(f64::INFINITY, f64::min),
    }
}

/// Where the head looks, relative to the path point it stands beside.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gaze {
    /// At the path point: a point passing there has ω = 0 (the user watches the movement).
    Watching,
    /// Straight away from the path point: ω = π there (the user looks away).
    LookingAway,
}

/// A head beside the path of `reference` (typically the undisturbed run): at the point p the run passes at
/// phase time `phase_time`, moved by `offset` metres along the left normal of the direction of motion there
/// (the velocity rotated by +90°; a negative offset is on the right), watching p or looking straight away
/// from it. A zero `offset` puts the head on the path, gazing along the left normal for
/// [`Gaze::LookingAway`] and along the right normal for [`Gaze::Watching`].
pub fn head_beside_path(
    reference: &PlanarRun,
    phase_time: f64,
    offset: f64,
    gaze: Gaze,
) -> PlanarHead {
    let p = reference.position_at_phase(phase_time);
    let v = reference.velocity_at_phase(phase_time);
    let tangent = if v.norm() > 0.0 {
        v.normalize()
    } else {
        Vector2::x()
    };
    let left = Vector2::new(-tangent.y, tangent.x);
    let head = p + left * offset;
    // The unit vector from p to the head (the left normal for a zero offset).
    let outward = if offset < 0.0 { -left } else { left };
    match gaze {
        Gaze::Watching => PlanarHead::new(head, -outward),
        Gaze::LookingAway => PlanarHead::new(head, outward),
    }
}

// ---------------------------------------------------------------------------------------------------------
// Fig. 1 model
// ---------------------------------------------------------------------------------------------------------

/// The planar point's sizing ([`tact_control::sizing`]): its default mass (1 kg) as m_T and docs/method.md's
/// f_max = 30 N, so κ ∈ [200, 3000] 1/s²: the full repulsion moves the stiffest phase 1 cm and the softest
/// 15 cm.
pub fn fig1_sizing() -> tact_control::sizing::TaskSizing {
    let s = PlanarScenario::default();
    tact_control::sizing::TaskSizing::from_mass_and_force(s.mass, s.max_force)
}

/// docs/method.md §1's defaults with [`FIG1_STATES`] = 6 states and the stiffness range sized to the planar
/// point ([`fig1_sizing`]).
pub fn fig1_learn_params() -> LearnParams {
    let sizing = fig1_sizing();
    LearnParams {
        kp_min: sizing.stiffness_min,
        kp_max: sizing.stiffness_max,
        ..LearnParams::with_states(FIG1_STATES)
    }
}

/// Learning a Fig. 1 demonstration set for the planar point. [`Fig1Demos`] is tact-skill's (beside the tray
/// and ironing generators), which cannot know tact-control's sizing, so the method that learns it with the
/// planar point's stiffness range is added here.
pub trait Fig1Learn {
    /// The demonstrations learned with [`fig1_learn_params`].
    fn learn(&self) -> Result<SkillModel, PlanarError>;
}

impl Fig1Learn for Fig1Demos {
    fn learn(&self) -> Result<SkillModel, PlanarError> {
        let demos = self.generate()?;
        Ok(tact_skill::learn(&demos, &fig1_learn_params())?)
    }
}

/// [`Fig1Demos::new`]`(count, seed)`[`.learn()`](Fig1Learn::learn).
pub fn fig1_model(count: usize, seed: u64) -> Result<SkillModel, PlanarError> {
    Fig1Demos::new(count, seed).learn()
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use tact_skill::synthetic::FIG1_DEMOS;

    #[test]
    fn distance_to_polyline_is_the_segment_distance() {
        let path = [
            Vector2::new(0.0, 0.0),
            Vector2::new(1.0, 0.0),
            Vector2::new(1.0, 1.0),
        ];
        assert_eq!(distance_to_polyline(&Vector2::new(0.5, 0.3), &path), 0.3);
        assert!((distance_to_polyline(&Vector2::new(2.0, 0.5), &path) - 1.0).abs() < 1e-15);
        assert!((distance_to_polyline(&Vector2::new(-3.0, 4.0), &path) - 5.0).abs() < 1e-15);
        assert_eq!(
            distance_to_polyline(&Vector2::new(1.0, 1.0), &path[..1]),
            2f64.sqrt()
        );
    }

    #[test]
    fn heads_are_placed_beside_the_path() {
        let model = fig1_model(FIG1_DEMOS, 1).unwrap();
        let reference = run(&model, &PlanarScenario::default()).unwrap();
        let t = 0.2 * movement_duration(&model);
        let p = reference.position_at_phase(t);
        let head = head_beside_path(&reference, t, 0.1, Gaze::Watching);
        assert!(((head.position - p).norm() - 0.1).abs() < 1e-12);
        // Perpendicular to the motion, on its left, looking back at p.
        let v = reference.velocity_at_phase(t);
        assert!((head.position - p).dot(&v).abs() < 1e-12);
        assert!(v.perp(&(head.position - p)) > 0.0);
        assert!((head.gaze.normalize() - (p - head.position).normalize()).norm() < 1e-12);
        let away = head_beside_path(&reference, t, -0.1, Gaze::LookingAway);
        assert!(v.perp(&(away.position - p)) < 0.0);
        assert!((away.gaze.normalize() - (away.position - p).normalize()).norm() < 1e-12);
    }

    #[test]
    fn the_head_pose_stays_in_the_plane() {
        for angle in [0.0, 1.0, PI, -2.5] {
            let head = PlanarHead::with_angle(Vector2::new(0.3, -0.2), angle);
            let g = head.pose().gaze();
            assert!(g.z.abs() < 1e-15);
            assert!((g.x - angle.cos()).abs() < 1e-12 && (g.y - angle.sin()).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_scenarios_are_errors() {
        let model = fig1_model(FIG1_DEMOS, 1).unwrap();
        for s in [
            PlanarScenario {
                mass: 0.0,
                ..Default::default()
            },
            PlanarScenario {
                dt: f64::NAN,
                ..Default::default()
            },
            PlanarScenario {
                duration: Some(-1.0),
                ..Default::default()
            },
            PlanarScenario {
                sigma_distance: 0.0,
                ..Default::default()
            },
            PlanarScenario {
                start: Some(Vector2::new(f64::INFINITY, 0.0)),
                ..Default::default()
            },
            PlanarScenario {
                head: Some(PlanarHead::new(Vector2::new(f64::NAN, 0.0), Vector2::x())),
                ..Default::default()
            },
        ] {
            assert!(run(&model, &s).is_err(), "{s:?}");
        }
    }
}
