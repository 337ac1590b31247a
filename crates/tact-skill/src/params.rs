//! The parameters of learning, with docs/method.md §1's defaults.

use serde::{Deserialize, Serialize};

use crate::error::{Result, SkillError};

/// How the residual covariance (eq. 3) is normalised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum CovarianceNormalisation {
    /// Divide by N − 1, as the authors' code does (default).
    #[default]
    #[serde(rename = "n-1")]
    NMinusOne,
    /// Divide by N, as the paper's text does.
    #[serde(rename = "n")]
    N,
}

impl CovarianceNormalisation {
    /// "n-1" or "n".
    pub fn as_str(self) -> &'static str {
        match self {
            Self::NMinusOne => "n-1",
            Self::N => "n",
        }
    }

    /// Parses "n-1" or "n".
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "n-1" => Some(Self::NMinusOne),
            "n" => Some(Self::N),
            _ => None,
        }
    }
}

/// What the number ρ of W_i = (Σ_i^x + ρI)^{-1} is relative to.
///
/// The authors' code adds ρ = 1e-3 in squared units of its data, handwriting that spans about ±10 units
/// (the per-axis variance s² of its samples is 25 to 37 units² on PbDlib's letters C, G and S). In metres the
/// same number is (3.2 cm)², as large as the variances of a robot task, so it compresses the stiffness contrast
/// and makes the learned K_i^P depend on the unit of length. [`RegScale::Relative`] (the default) therefore
/// reads ρ relative to the data's own scale: ρ_abs = ρ·s², with s² the variance of every position sample
/// around their common mean, averaged over the D axes. The same demonstrations in millimetres then learn the
/// same K_i^P, μ × 1000 and Σ × 10⁶. The default relative ρ, 3e-5, is the authors' 1e-3 divided by their
/// handwriting's s² (2.7e-5 for C, 3.9e-5 for G, 3.2e-5 for S): the regularisation they chose, at their
/// data's scale, carried to any unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum RegScale {
    /// ρ_abs = ρ·s², s² the data's per-axis sample variance (default).
    #[default]
    #[serde(rename = "relative")]
    Relative,
    /// ρ_abs = ρ, in squared units of the data (the authors' form: ρ = 1e-3 equals their code).
    #[serde(rename = "absolute")]
    Absolute,
}

impl RegScale {
    /// "relative" or "absolute".
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Relative => "relative",
            Self::Absolute => "absolute",
        }
    }

    /// Parses "relative" or "absolute".
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "relative" => Some(Self::Relative),
            "absolute" => Some(Self::Absolute),
            _ => None,
        }
    }
}

/// The default relative regularisation: the authors' ρ = 1e-3 at their handwriting's scale (see [`RegScale`]).
pub const DEFAULT_RELATIVE_REG: f64 = 3e-5;
/// The authors' absolute regularisation, in squared units of the data.
pub const AUTHORS_REG: f64 = 1e-3;

/// Learning parameters. Symbols: K states, κ^P = `kp`, κ^V = `kv`, [κ_min, κ_max] = [`kp_min`, `kp_max`],
/// α = `alpha` (the training canonical system's rate), ρ = `reg` read as `reg_scale` says.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LearnParams {
    /// K, the number of states (≥ 1, ≤ the samples of every demonstration).
    pub states: usize,
    /// κ^P, the scalar stiffness of the regression target Y = ẍ/κ^P + ẋ κ^V/κ^P + x (default 150).
    pub kp: f64,
    /// κ^V, the scalar damping (default 20); also the damping of reproduction, eq. (1).
    pub kv: f64,
    /// κ_min of the stiffness rescale, eq. (4) (default 100).
    pub kp_min: f64,
    /// κ_max of the stiffness rescale, eq. (4) (default 200).
    pub kp_max: f64,
    /// α of the training canonical system s_n = s_{n−1}(1 − α dt) (default 2).
    pub alpha: f64,
    /// N − 1 (default) or N in eq. (3).
    pub cov_norm: CovarianceNormalisation,
    /// ρ in W_i = (Σ_i^x + ρI)^{-1}, read as `reg_scale` says (default 3e-5 relative; 0 is the
    /// paper-literal form).
    pub reg: f64,
    /// Whether `reg` is relative to the data's scale (default) or absolute (the authors' form).
    pub reg_scale: RegScale,
}

impl Default for LearnParams {
    fn default() -> Self {
        LearnParams {
            states: 6,
            kp: 150.0,
            kv: 20.0,
            kp_min: 100.0,
            kp_max: 200.0,
            alpha: 2.0,
            cov_norm: CovarianceNormalisation::NMinusOne,
            reg: DEFAULT_RELATIVE_REG,
            reg_scale: RegScale::Relative,
        }
    }
}

impl LearnParams {
    /// The defaults with `states` states.
    pub fn with_states(states: usize) -> Self {
        LearnParams {
            states,
            ..Self::default()
        }
    }

    /// The defaults with the authors' absolute ρ = 1e-3 (their code's learning, to round-off).
    pub fn authors(states: usize) -> Self {
        LearnParams {
            states,
            reg: AUTHORS_REG,
            reg_scale: RegScale::Absolute,
            ..Self::default()
        }
    }

    /// ρ in squared units of the data, for data whose per-axis sample variance is `data_scale` (s²).
    pub fn absolute_reg(&self, data_scale: f64) -> f64 {
        match self.reg_scale {
            RegScale::Relative => self.reg * data_scale,
            RegScale::Absolute => self.reg,
        }
    }

    /// Checks every parameter but K (K is checked against the demonstrations, with their file and line).
    pub fn validate(&self) -> Result<()> {
        let bad = |name, value, reason| {
            Err(SkillError::InvalidParameter {
                name,
                value,
                reason,
            })
        };
        if !(self.kp.is_finite() && self.kp > 0.0) {
            return bad("kp", self.kp, "κ^P must be positive and finite");
        }
        if !(self.kv.is_finite() && self.kv >= 0.0) {
            return bad("kv", self.kv, "κ^V must be non-negative and finite");
        }
        if !(self.kp_min.is_finite() && self.kp_min > 0.0) {
            return bad("kp_min", self.kp_min, "κ_min must be positive and finite");
        }
        if !(self.kp_max.is_finite() && self.kp_max >= self.kp_min) {
            return bad(
                "kp_max",
                self.kp_max,
                "κ_max must be finite and at least κ_min",
            );
        }
        if !(self.alpha.is_finite() && self.alpha > 0.0) {
            return bad("alpha", self.alpha, "α must be positive and finite");
        }
        if !(self.reg.is_finite() && self.reg >= 0.0) {
            return bad("reg", self.reg, "ρ must be non-negative and finite");
        }
        Ok(())
    }
}
