//! The baseline strategies a study compares the paper's with (docs/method.md §3.4). Each is mode (a)'s
//! force superposition, τ = h + J_Tᵀ F_T + J_Oᵀ F_O, with one part changed:
//!
//! | strategy | K_i^P | f_O, α | source |
//! | --- | --- | --- | --- |
//! | `impedance` | κ I in every state (default (κ_min + κ_max)/2) | the paper's | Hogan's impedance control, no learning |
//! | `distance-only` | learned | from r_d = exp(−d²/(2σ_d²)), no gaze | the paper with a gaze-blind sensor |
//! | `ssm` | learned | f_O = 0; α = k α_max, k from ISO/TS 15066's S_p | [`tact_risk::separation`] |
//! | `task-only` | learned | f_O = 0, α = α_max | no safety: the task alone |
//!
//! ```
//! use std::sync::Arc;
//! use tact_control::baselines::{Baseline, BaselineController};
//! use tact_control::{Controller, ControllerParams, CycleInput, Instrumented, RobotDescription};
//! let wam = RobotDescription::wam();
//! let robot = Arc::new(wam.model().unwrap());
//! let demos = tact_skill::synthetic::generate(tact_skill::Task::Tray, 3, 1).unwrap();
//! let skill = Arc::new(tact_skill::learn(&demos, &tact_skill::LearnParams::with_states(6)).unwrap());
//! let params = ControllerParams::for_robot(&wam);
//! let mut ssm = BaselineController::new(Baseline::ssm(), robot, skill, params).unwrap();
//! assert_eq!(ssm.mode(), "ssm");
//! let q = [0.0, 0.6, 0.0, 1.8, 0.0, 0.4, 0.0];
//! let mut tau = [0.0; 7];
//! ssm.step(&CycleInput { time: 0.0, q: &q, qd: &[0.0; 7], head: None }, &mut tau);
//! assert!(tau.iter().all(|t| t.is_finite()));
//! ```
use std::sync::Arc;

use tact_risk::{SafetyPolicy, SeparationParams};
use tact_robot::RobotModel;
use tact_skill::{ReproduceOptions, SkillModel};

use crate::error::ControlError;
use crate::interface::{
    Controller, CycleInput, Instrumented, InstrumentedController, ModeValue, Telemetry,
};
use crate::params::ControllerParams;
use crate::superposition::Superposition;

/// A baseline strategy and its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Baseline {
    /// One constant stiffness κ \[s⁻²\] for the whole movement; `None`: the mean of the skill's learned
    /// range.
    Impedance { stiffness: Option<f64> },
    /// The paper's reaction with a risk from the distance alone.
    DistanceOnly,
    /// Speed and separation monitoring (ISO/TS 15066) with these constants; v_max `None` is taken from
    /// the skill's reference.
    SpeedSeparation(SeparationParams),
    /// No safety at all.
    TaskOnly,
}

impl Baseline {
    /// Speed and separation monitoring with the documented constants.
    pub fn ssm() -> Self {
        Baseline::SpeedSeparation(SeparationParams::default())
    }

    /// Its name, as the command line spells it.
    pub fn name(&self) -> &'static str {
        match self {
            Baseline::Impedance { .. } => "impedance",
            Baseline::DistanceOnly => "distance-only",
            Baseline::SpeedSeparation(_) => "ssm",
            Baseline::TaskOnly => "task-only",
        }
    }
}

/// A baseline as a [`Controller`]: mode (a) on the changed skill or with the changed policy.
#[derive(Debug, Clone)]
pub struct BaselineController {
    baseline: Baseline,
    inner: Superposition,
}

impl BaselineController {
    /// `baseline` for `skill` on `robot`. `params.monitor.policy` is replaced by the baseline's.
    pub fn new(
        baseline: Baseline,
        robot: Arc<RobotModel>,
        skill: Arc<SkillModel>,
        mut params: ControllerParams,
    ) -> Result<Self, ControlError> {
        let (skill, policy, baseline) = match baseline {
            Baseline::Impedance { stiffness } => {
                let kappa = stiffness.unwrap_or_else(|| skill.mean_stiffness());
                let uniform =
                    skill
                        .with_uniform_stiffness(kappa)
                        .map_err(|_| ControlError::Parameter {
                            name: "stiffness",
                            value: kappa,
                        })?;
                let resolved = Baseline::Impedance {
                    stiffness: Some(kappa),
                };
                (Arc::new(uniform), SafetyPolicy::Paper, resolved)
            }
            Baseline::DistanceOnly => (skill, SafetyPolicy::DistanceOnly, baseline),
            Baseline::TaskOnly => (skill, SafetyPolicy::Ignore, baseline),
            Baseline::SpeedSeparation(mut p) => {
                if p.max_robot_speed.is_none() {
                    p.max_robot_speed = Some(reference_top_speed(&skill)?);
                }
                (
                    skill,
                    SafetyPolicy::SpeedSeparation(p),
                    Baseline::SpeedSeparation(p),
                )
            }
        };
        params.monitor.policy = policy;
        Ok(Self {
            baseline,
            inner: Superposition::new(robot, skill, params)?,
        })
    }

    /// The baseline with every parameter resolved (the impedance's κ, the separation's v_max).
    pub fn baseline(&self) -> &Baseline {
        &self.baseline
    }

    /// The force superposition underneath.
    pub fn superposition(&self) -> &Superposition {
        &self.inner
    }
}

/// v_max of speed and separation monitoring: the highest speed of the skill's kinematic reproduction,
/// eq. (1) from the demonstrations' mean start at full phase rate \[m/s\].
pub fn reference_top_speed(skill: &SkillModel) -> Result<f64, ControlError> {
    let refused = ControlError::Parameter {
        name: "max_robot_speed",
        value: f64::NAN,
    };
    let path = skill
        .reproduce(&ReproduceOptions::default())
        .map_err(|_| refused.clone())?;
    let top = path
        .velocity
        .chunks_exact(path.dim)
        .map(|v| v.iter().map(|c| c * c).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    if top.is_finite() && top > 0.0 {
        Ok(top)
    } else {
        Err(refused)
    }
}

impl Controller for BaselineController {
    fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]) {
        self.inner.step(input, torques)
    }
    fn reset(&mut self) {
        self.inner.reset()
    }
    fn instrumented(&self) -> Option<&dyn Instrumented> {
        Some(self)
    }
}

impl InstrumentedController for BaselineController {
    fn cycle(&mut self, input: &CycleInput<'_>) -> &[f64] {
        self.inner.cycle(input)
    }
}

impl Instrumented for BaselineController {
    fn mode(&self) -> &'static str {
        self.baseline.name()
    }
    fn torques(&self) -> &[f64] {
        self.inner.torques()
    }
    fn telemetry(&self) -> &Telemetry {
        self.inner.telemetry()
    }
    fn visit_mode_fields(&self, visit: &mut dyn FnMut(&'static str, ModeValue)) {
        self.inner.visit_mode_fields(visit)
    }
}
