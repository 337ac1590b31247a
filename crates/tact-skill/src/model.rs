//! The learned model: attractors μ_i^x (K×D), residual covariances Σ_i^x (K×D×D), stiffness matrices K_i^P
//! (K×D×D), the time basis, an optional demonstrated orientation per state, and every parameter it was learned
//! with; Σ̂(t) = Σ_i h_i(t) Σ_i^x and K̂(t) = Σ_i h_i(t) K_i^P along the movement; JSON input and output.
//!
//! # JSON
//! ```json
//! { "format": "tact-skill-model", "version": 1, "dim": 3, "states": 6,
//!   "mu": [[x, y, z], ...], "sigma": [[[..], [..], [..]], ...], "stiffness": [[[..], ..], ...],
//!   "orientation": [[w, x, y, z], ...] or null,
//!   "time_centres": [...], "time_variance": v, "dt": 0.01, "mean_samples": 300.0,
//!   "demos": 7, "samples": 2100, "mean_start": [x, y, z],
//!   "params": {"states": 6, "kp": 150.0, "kv": 20.0, "kp_min": 100.0, "kp_max": 200.0, "alpha": 2.0,
//!              "cov_norm": "n-1", "reg": 3e-5, "reg_scale": "relative"},
//!   "reg_absolute": 1.1e-6, "lambda_min": .., "lambda_max": .., "stiffness_range_degenerate": false }
//! ```
//!
//! `params.reg_scale` says how `params.reg` was read ("relative" to the data's scale, or "absolute", the
//! authors' form); `reg_absolute` is the ρ that was added, in squared units of the data (null for a model
//! built by hand). A file without `reg_scale` (written before it existed) was learned with an absolute ρ and
//! reads as "absolute".
//!
//! Numbers are written in serde_json's shortest round-trip form and read back with its exact
//! (`float_roundtrip`) parser, so a saved and reloaded model is the same controller bit for bit. On load every
//! shape is checked against `dim` and `states`, every number must be finite, `sigma` and `stiffness` must be
//! symmetric (|A_ab − A_ba| ≤ 1e-9·max(1, |A|)), `sigma` positive semi-definite (eigenvalues ≥ −1e-9·max(1, |Σ|)),
//! orientations of unit norm (within 1e-6); an error names the file and the field.

use std::path::Path;

use serde::Serialize;
use serde_json::Value;

use crate::basis::TimeBasis;
use crate::error::{Result, SkillError};
use crate::learn::symmetric_eigen;
use crate::params::{CovarianceNormalisation, LearnParams, RegScale};

/// A learned skill. Read-only after construction ([`crate::learn()`], [`SkillModel::from_parts`] or
/// [`SkillModel::load`]); the evaluation API used every control cycle is in [`crate::reproduce`].
#[derive(Debug, Clone, PartialEq)]
pub struct SkillModel {
    pub(crate) dim: usize,
    pub(crate) mu: Vec<f64>,
    pub(crate) sigma: Vec<f64>,
    pub(crate) stiffness: Vec<f64>,
    pub(crate) orientation: Option<Vec<[f64; 4]>>,
    pub(crate) basis: TimeBasis,
    pub(crate) params: LearnParams,
    pub(crate) dt: f64,
    pub(crate) mean_samples: f64,
    pub(crate) demos: usize,
    pub(crate) samples: usize,
    pub(crate) mean_start: Vec<f64>,
    pub(crate) lambda_min: f64,
    pub(crate) lambda_max: f64,
    pub(crate) stiffness_range_degenerate: bool,
    /// ρ as added to Σ_i^x, in squared units of the data (NaN for a hand-built model).
    pub(crate) reg_absolute: f64,
}

/// The parts of a model built by hand (e.g. a known model in a test). Matrices are row-major and flattened:
/// `mu[i*D + d]`, `sigma[i*D*D + a*D + b]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelParts {
    pub dim: usize,
    pub mu: Vec<f64>,
    pub sigma: Vec<f64>,
    pub stiffness: Vec<f64>,
    pub orientation: Option<Vec<[f64; 4]>>,
    pub time_centres: Vec<f64>,
    pub time_variance: f64,
    pub params: LearnParams,
    pub dt: f64,
    pub mean_samples: f64,
    pub mean_start: Vec<f64>,
}

impl ModelParts {
    /// A model of `mu.len()/dim` states with the basis of [`TimeBasis::new`] for `mean_samples` samples at
    /// `dt`, identity-free defaults for the rest (no orientation, start at the first attractor).
    pub fn new(
        dim: usize,
        mu: Vec<f64>,
        sigma: Vec<f64>,
        stiffness: Vec<f64>,
        mean_samples: f64,
        dt: f64,
    ) -> Self {
        let k = mu.len() / dim.max(1);
        let basis = TimeBasis::new(k, mean_samples, dt);
        ModelParts {
            dim,
            mean_start: mu[..dim.min(mu.len())].to_vec(),
            mu,
            sigma,
            stiffness,
            orientation: None,
            time_centres: basis.centres().to_vec(),
            time_variance: basis.variance(),
            params: LearnParams::with_states(k),
            dt,
            mean_samples,
        }
    }
}

impl SkillModel {
    /// A validated model from its parts (same checks as [`SkillModel::load`], reported for file `<memory>`).
    pub fn from_parts(parts: ModelParts) -> Result<Self> {
        let file = "<memory>";
        let model = SkillModel {
            dim: parts.dim,
            mu: parts.mu,
            sigma: parts.sigma,
            stiffness: parts.stiffness,
            orientation: parts.orientation,
            basis: TimeBasis::from_parts(parts.time_centres, parts.time_variance),
            params: parts.params,
            dt: parts.dt,
            mean_samples: parts.mean_samples,
            demos: 0,
            samples: 0,
            mean_start: parts.mean_start,
            lambda_min: f64::NAN,
            lambda_max: f64::NAN,
            stiffness_range_degenerate: false,
            reg_absolute: f64::NAN,
        };
        model.validate(file)?;
        Ok(model)
    }

    /// D, the dimension of x.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// K, the number of states.
    pub fn states(&self) -> usize {
        self.basis.states()
    }
    /// The attractors μ^x, K×D row-major.
    pub fn mu(&self) -> &[f64] {
        &self.mu
    }
    /// The attractor μ_i^x of state i.
    pub fn attractor(&self, i: usize) -> &[f64] {
        &self.mu[i * self.dim..(i + 1) * self.dim]
    }
    /// The residual covariances Σ^x, K×D×D row-major.
    pub fn sigma(&self) -> &[f64] {
        &self.sigma
    }
    /// Σ_i^x of state i, D×D row-major.
    pub fn covariance(&self, i: usize) -> &[f64] {
        let dd = self.dim * self.dim;
        &self.sigma[i * dd..(i + 1) * dd]
    }
    /// The stiffness matrices K^P, K×D×D row-major.
    pub fn stiffness(&self) -> &[f64] {
        &self.stiffness
    }
    /// K_i^P of state i, D×D row-major.
    pub fn state_stiffness(&self, i: usize) -> &[f64] {
        let dd = self.dim * self.dim;
        &self.stiffness[i * dd..(i + 1) * dd]
    }
    /// The demonstrated orientation per state (unit quaternions w, x, y, z), if the demonstrations had one.
    pub fn orientations(&self) -> Option<&[[f64; 4]]> {
        self.orientation.as_deref()
    }
    /// The demonstrated orientation of state i (w, x, y, z), if any.
    pub fn state_orientation(&self, i: usize) -> Option<[f64; 4]> {
        self.orientation.as_ref().map(|o| o[i])
    }
    /// The time basis h(t).
    pub fn basis(&self) -> &TimeBasis {
        &self.basis
    }
    /// The learning parameters (κ^P, κ^V, κ range, α, normalisation, ρ, K).
    pub fn params(&self) -> &LearnParams {
        &self.params
    }
    /// κ^V, the damping of eq. (1).
    pub fn kv(&self) -> f64 {
        self.params.kv
    }
    /// α of the canonical system the model was learned with.
    pub fn alpha(&self) -> f64 {
        self.params.alpha
    }
    /// The sample period of the demonstrations (the mean over them).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// T̄, the mean number of samples of the demonstrations.
    pub fn mean_samples(&self) -> f64 {
        self.mean_samples
    }
    /// M, the number of demonstrations (0 for a hand-built model).
    pub fn demos(&self) -> usize {
        self.demos
    }
    /// N, the total number of samples (0 for a hand-built model).
    pub fn samples(&self) -> usize {
        self.samples
    }
    /// The mean first position of the demonstrations.
    pub fn mean_start(&self) -> &[f64] {
        &self.mean_start
    }
    /// λ_min and λ_max of eq. (4), over all eigenvalues of all W_i (NaN for a hand-built model).
    pub fn lambda_range(&self) -> (f64, f64) {
        (self.lambda_min, self.lambda_max)
    }
    /// The mean duration of the demonstrations, T̄·dt \[s\]: what an undisturbed reproduction takes.
    pub fn duration(&self) -> f64 {
        self.mean_samples * self.dt
    }
    /// Phase time per second of the demonstrations' time, c = −ln(1 − α dt)/(α dt)
    /// ([`crate::phase::time_scale`]): the rate at which every clock that reads this skill advances.
    pub fn phase_time_scale(&self) -> f64 {
        crate::phase::time_scale(self.params.alpha, self.dt)
    }
    /// The phase time at the end of the mean demonstration, c·T̄·dt: the movement is complete there.
    pub fn phase_duration(&self) -> f64 {
        self.phase_time_scale() * self.duration()
    }
    /// ρ as it was added to Σ_i^x in eq. (4), in squared units of the data (NaN for a hand-built model).
    pub fn absolute_reg(&self) -> f64 {
        self.reg_absolute
    }
    /// True when λ_max − λ_min was too small to divide by and every eigenvalue of every K_i^P is κ_max.
    pub fn stiffness_range_degenerate(&self) -> bool {
        self.stiffness_range_degenerate
    }

    /// Σ̂(t) = Σ_i h_i(t) Σ_i^x into `out` (D×D row-major). No allocation.
    pub fn covariance_at(&self, t: f64, out: &mut [f64]) -> Result<(), crate::BufferLengthError> {
        blend_matrices(&self.basis, &self.sigma, self.dim, t, out, "covariance")
    }

    /// K̂(t) = Σ_i h_i(t) K_i^P into `out` (D×D row-major). No allocation.
    pub fn stiffness_at(&self, t: f64, out: &mut [f64]) -> Result<(), crate::BufferLengthError> {
        blend_matrices(&self.basis, &self.stiffness, self.dim, t, out, "stiffness")
    }

    /// Σ_i h_i(t) μ_i^x into `out` (length D). No allocation.
    pub fn attractor_at(&self, t: f64, out: &mut [f64]) -> Result<(), crate::BufferLengthError> {
        check_len("attractor", self.dim, out.len())?;
        out.iter_mut().for_each(|v| *v = 0.0);
        let dim = self.dim;
        self.basis.for_each_weight(t, |i, h| {
            for d in 0..dim {
                out[d] += h * self.mu[i * dim + d];
            }
        });
        Ok(())
    }

    /// The demonstrated orientation at phase time t: the h(t)-weighted mean of the per-state quaternions, each
    /// sign-aligned with the state of largest h_i before averaging, normalised. `None` without orientations.
    /// No allocation.
    pub fn orientation_at(&self, t: f64) -> Option<[f64; 4]> {
        let o = self.orientation.as_ref()?;
        let mut best = (f64::NEG_INFINITY, 0usize);
        self.basis.for_each_weight(t, |i, h| {
            if h > best.0 {
                best = (h, i);
            }
        });
        let r = o[best.1];
        let mut acc = [0.0f64; 4];
        self.basis.for_each_weight(t, |i, h| {
            let q = o[i];
            let dot: f64 = (0..4).map(|c| q[c] * r[c]).sum();
            let sign = if dot < 0.0 { -1.0 } else { 1.0 };
            for c in 0..4 {
                acc[c] += h * sign * q[c];
            }
        });
        let norm = acc.iter().map(|v| v * v).sum::<f64>().sqrt();
        Some(if norm > 1e-12 && norm.is_finite() {
            acc.map(|v| v / norm)
        } else {
            r
        })
    }

    pub(crate) fn check_finite(&self) -> Result<()> {
        let all = self
            .mu
            .iter()
            .chain(&self.sigma)
            .chain(&self.stiffness)
            .chain(&self.mean_start);
        if all.clone().any(|v| !v.is_finite()) {
            return Err(SkillError::Numerical(
                "learning produced non-finite numbers".to_string(),
            ));
        }
        Ok(())
    }

    /// The model as pretty-printed JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&Wire::from_model(self)).expect("a model serialises")
    }

    /// Writes the model as JSON.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        std::fs::write(path, self.to_json() + "\n").map_err(|e| SkillError::Io {
            file: path.display().to_string(),
            source: e,
        })
    }

    /// Reads a model written by [`SkillModel::save`], checking every shape.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SkillError::Io {
            file: file.clone(),
            source: e,
        })?;
        Self::from_json(&text, &file)
    }

    /// Parses a model from JSON text; `file` names the source in errors.
    pub fn from_json(text: &str, file: &str) -> Result<Self> {
        let v: Value = serde_json::from_str(text).map_err(|e| SkillError::ModelJson {
            file: file.to_string(),
            source: e,
        })?;
        let r = Reader { file };
        let fmt = r.field(&v, "format")?;
        if fmt.as_str() != Some(FORMAT) {
            return Err(r.shape("format", format!("\"{FORMAT}\""), fmt.to_string()));
        }
        let version = r.usize(&v, "version")?;
        if version != 1 {
            return Err(r.shape("version", "1".into(), version.to_string()));
        }
        let dim = r.usize(&v, "dim")?;
        if !(dim == 2 || dim == 3) {
            return Err(r.shape("dim", "2 or 3".into(), dim.to_string()));
        }
        let states = r.usize(&v, "states")?;
        if states < 1 {
            return Err(r.shape("states", "at least 1".into(), "0".into()));
        }
        let mu = r.matrix(r.field(&v, "mu")?, "mu", &[states, dim])?;
        let sigma = r.matrix(r.field(&v, "sigma")?, "sigma", &[states, dim, dim])?;
        let stiffness = r.matrix(r.field(&v, "stiffness")?, "stiffness", &[states, dim, dim])?;
        let orientation = match r.field(&v, "orientation")? {
            Value::Null => None,
            o => {
                let flat = r.matrix(o, "orientation", &[states, 4])?;
                Some(flat.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect())
            }
        };
        let time_centres = r.matrix(r.field(&v, "time_centres")?, "time_centres", &[states])?;
        let time_variance = r.number(r.field(&v, "time_variance")?, "time_variance")?;
        let dt = r.number(r.field(&v, "dt")?, "dt")?;
        let mean_samples = r.number(r.field(&v, "mean_samples")?, "mean_samples")?;
        let demos = r.usize(&v, "demos")?;
        let samples = r.usize(&v, "samples")?;
        let mean_start = r.matrix(r.field(&v, "mean_start")?, "mean_start", &[dim])?;
        let p = r.field(&v, "params")?;
        let cov_norm_v = r
            .field(p, "cov_norm")
            .map_err(|_| r.missing("params.cov_norm"))?;
        let cov_norm = cov_norm_v
            .as_str()
            .and_then(CovarianceNormalisation::parse)
            .ok_or_else(|| {
                r.shape(
                    "params.cov_norm",
                    "\"n-1\" or \"n\"".into(),
                    cov_norm_v.to_string(),
                )
            })?;
        let pnum = |name: &str| -> Result<f64> {
            let full = format!("params.{name}");
            let x = p.get(name).ok_or_else(|| r.missing(&full))?;
            r.number(x, &full)
        };
        let params = LearnParams {
            states: {
                let s = pnum("states")?;
                if s != states as f64 {
                    return Err(r.shape("params.states", states.to_string(), s.to_string()));
                }
                states
            },
            kp: pnum("kp")?,
            kv: pnum("kv")?,
            kp_min: pnum("kp_min")?,
            kp_max: pnum("kp_max")?,
            alpha: pnum("alpha")?,
            cov_norm,
            reg: pnum("reg")?,
            reg_scale: match p.get("reg_scale") {
                None => RegScale::Absolute,
                Some(x) => x.as_str().and_then(RegScale::parse).ok_or_else(|| {
                    r.shape(
                        "params.reg_scale",
                        "\"relative\" or \"absolute\"".into(),
                        x.to_string(),
                    )
                })?,
            },
        };
        params.validate().map_err(|e| SkillError::ModelInvalid {
            file: file.to_string(),
            field: "params".to_string(),
            reason: e.to_string(),
        })?;
        let opt_num = |name: &str| -> Result<f64> {
            match v.get(name) {
                None | Some(Value::Null) => Ok(f64::NAN),
                Some(x) => r.number(x, name),
            }
        };
        let lambda_min = opt_num("lambda_min")?;
        let lambda_max = opt_num("lambda_max")?;
        let reg_absolute = opt_num("reg_absolute")?;
        let stiffness_range_degenerate = match r.field(&v, "stiffness_range_degenerate")? {
            Value::Bool(b) => *b,
            o => {
                return Err(r.shape(
                    "stiffness_range_degenerate",
                    "true or false".into(),
                    o.to_string(),
                ));
            }
        };
        let model = SkillModel {
            dim,
            mu,
            sigma,
            stiffness,
            orientation,
            basis: TimeBasis::from_parts(time_centres, time_variance),
            params,
            dt,
            mean_samples,
            demos,
            samples,
            mean_start,
            lambda_min,
            lambda_max,
            stiffness_range_degenerate,
            reg_absolute,
        };
        model.validate(file)?;
        Ok(model)
    }

    /// Shape and value checks shared by loading and [`SkillModel::from_parts`].
    fn validate(&self, file: &str) -> Result<()> {
        let (k, dim) = (self.basis.states(), self.dim);
        let dd = dim * dim;
        let r = Reader { file };
        if !(dim == 2 || dim == 3) {
            return Err(r.shape("dim", "2 or 3".into(), dim.to_string()));
        }
        if k < 1 {
            return Err(r.shape("time_centres", "at least 1 state".into(), "0".into()));
        }
        for (name, len, want) in [
            ("mu", self.mu.len(), k * dim),
            ("sigma", self.sigma.len(), k * dd),
            ("stiffness", self.stiffness.len(), k * dd),
            ("mean_start", self.mean_start.len(), dim),
        ] {
            if len != want {
                return Err(r.shape(name, format!("{want} numbers"), format!("{len}")));
            }
        }
        if self.params.states != k {
            return Err(r.shape(
                "params.states",
                k.to_string(),
                self.params.states.to_string(),
            ));
        }
        for (name, vals) in [
            ("mu", &self.mu),
            ("sigma", &self.sigma),
            ("stiffness", &self.stiffness),
            ("mean_start", &self.mean_start),
            ("time_centres", &self.basis.centres().to_vec()),
        ] {
            if let Some(p) = vals.iter().position(|v| !v.is_finite()) {
                return Err(SkillError::ModelNonFinite {
                    file: file.to_string(),
                    field: format!("{name}[{p}]"),
                });
            }
        }
        for (name, x) in [
            ("time_variance", self.basis.variance()),
            ("dt", self.dt),
            ("mean_samples", self.mean_samples),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(SkillError::ModelInvalid {
                    file: file.to_string(),
                    field: name.to_string(),
                    reason: format!("must be positive and finite, found {x}"),
                });
            }
        }
        // The basis squares phase-time differences and pads the centres' span: a finite 1e308 there
        // overflows to ∞ − ∞. Phase times beyond 1e9 s (31 years) are no skill's.
        let span = self
            .basis
            .centres()
            .iter()
            .map(|c| c.abs())
            .fold(0.0, f64::max);
        if span > 1e9 || self.basis.variance() > 1e18 {
            return Err(SkillError::ModelInvalid {
                file: file.to_string(),
                field: "time_centres".to_string(),
                reason: format!(
                    "phase times up to {span:e} s with variance {:e} s²: beyond 1e9 s and 1e18 s²",
                    self.basis.variance()
                ),
            });
        }
        // Training checked α·dt < 1; a file must too, or the phase clock's rate is NaN.
        crate::phase::check_rate(self.params.alpha, self.dt).map_err(|e| {
            SkillError::ModelInvalid {
                file: file.to_string(),
                field: "params.alpha".to_string(),
                reason: e.to_string(),
            }
        })?;
        for (name, mats) in [("sigma", &self.sigma), ("stiffness", &self.stiffness)] {
            for i in 0..k {
                let m = &mats[i * dd..(i + 1) * dd];
                let scale = m.iter().fold(1.0f64, |a, v| a.max(v.abs()));
                let mut asym = 0.0f64;
                for a in 0..dim {
                    for b in 0..dim {
                        asym = asym.max((m[a * dim + b] - m[b * dim + a]).abs());
                    }
                }
                if asym > 1e-9 * scale {
                    return Err(SkillError::ModelNotSymmetric {
                        file: file.to_string(),
                        field: format!("{name}[{i}]"),
                        state: i,
                        asymmetry: asym,
                    });
                }
                if name == "sigma" {
                    let (vals, _) = symmetric_eigen(m, dim)?;
                    if vals[0] < -1e-9 * scale {
                        return Err(SkillError::ModelInvalid {
                            file: file.to_string(),
                            field: format!("sigma[{i}]"),
                            reason: format!(
                                "not positive semi-definite (eigenvalue {:e})",
                                vals[0]
                            ),
                        });
                    }
                }
            }
        }
        if let Some(o) = &self.orientation {
            if o.len() != k {
                return Err(r.shape(
                    "orientation",
                    format!("{k} quaternions"),
                    o.len().to_string(),
                ));
            }
            for (i, q) in o.iter().enumerate() {
                if q.iter().any(|v| !v.is_finite()) {
                    return Err(SkillError::ModelNonFinite {
                        file: file.to_string(),
                        field: format!("orientation[{i}]"),
                    });
                }
                let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                if (norm - 1.0).abs() > 1e-6 {
                    return Err(SkillError::ModelInvalid {
                        file: file.to_string(),
                        field: format!("orientation[{i}]"),
                        reason: format!("not a unit quaternion (norm {norm})"),
                    });
                }
            }
        }
        Ok(())
    }
}

fn check_len(
    buffer: &'static str,
    expected: usize,
    found: usize,
) -> Result<(), crate::BufferLengthError> {
    if expected != found {
        return Err(crate::BufferLengthError {
            buffer,
            expected,
            found,
        });
    }
    Ok(())
}

fn blend_matrices(
    basis: &TimeBasis,
    mats: &[f64],
    dim: usize,
    t: f64,
    out: &mut [f64],
    name: &'static str,
) -> Result<(), crate::BufferLengthError> {
    let dd = dim * dim;
    check_len(name, dd, out.len())?;
    out.iter_mut().for_each(|v| *v = 0.0);
    basis.for_each_weight(t, |i, h| {
        for c in 0..dd {
            out[c] += h * mats[i * dd + c];
        }
    });
    Ok(())
}

const FORMAT: &str = "tact-skill-model";

#[derive(Serialize)]
struct Wire {
    format: &'static str,
    version: u32,
    dim: usize,
    states: usize,
    mu: Vec<Vec<f64>>,
    sigma: Vec<Vec<Vec<f64>>>,
    stiffness: Vec<Vec<Vec<f64>>>,
    orientation: Option<Vec<[f64; 4]>>,
    time_centres: Vec<f64>,
    time_variance: f64,
    dt: f64,
    mean_samples: f64,
    demos: usize,
    samples: usize,
    mean_start: Vec<f64>,
    params: LearnParams,
    reg_absolute: Option<f64>,
    lambda_min: Option<f64>,
    lambda_max: Option<f64>,
    stiffness_range_degenerate: bool,
}

fn rows(v: &[f64], n: usize) -> Vec<Vec<f64>> {
    v.chunks(n.max(1)).map(|c| c.to_vec()).collect()
}

fn mats(v: &[f64], dim: usize) -> Vec<Vec<Vec<f64>>> {
    v.chunks((dim * dim).max(1)).map(|m| rows(m, dim)).collect()
}

impl Wire {
    fn from_model(m: &SkillModel) -> Wire {
        let finite = |x: f64| x.is_finite().then_some(x);
        Wire {
            format: FORMAT,
            version: 1,
            dim: m.dim,
            states: m.states(),
            mu: rows(&m.mu, m.dim),
            sigma: mats(&m.sigma, m.dim),
            stiffness: mats(&m.stiffness, m.dim),
            orientation: m.orientation.clone(),
            time_centres: m.basis.centres().to_vec(),
            time_variance: m.basis.variance(),
            dt: m.dt,
            mean_samples: m.mean_samples,
            demos: m.demos,
            samples: m.samples,
            mean_start: m.mean_start.clone(),
            params: m.params,
            reg_absolute: finite(m.reg_absolute),
            lambda_min: finite(m.lambda_min),
            lambda_max: finite(m.lambda_max),
            stiffness_range_degenerate: m.stiffness_range_degenerate,
        }
    }
}

/// Field extraction with errors naming the file and the field.
struct Reader<'a> {
    file: &'a str,
}

impl Reader<'_> {
    fn shape(&self, field: &str, expected: String, found: String) -> SkillError {
        SkillError::ModelShape {
            file: self.file.to_string(),
            field: field.to_string(),
            expected,
            found,
        }
    }

    fn missing(&self, field: &str) -> SkillError {
        self.shape(
            field,
            "a value".into(),
            "nothing (the field is missing)".into(),
        )
    }

    fn field<'v>(&self, v: &'v Value, name: &str) -> Result<&'v Value> {
        v.get(name).ok_or_else(|| self.missing(name))
    }

    fn usize(&self, v: &Value, name: &str) -> Result<usize> {
        let x = self.field(v, name)?;
        x.as_u64()
            .map(|u| u as usize)
            .ok_or_else(|| self.shape(name, "a non-negative integer".into(), x.to_string()))
    }

    fn number(&self, v: &Value, field: &str) -> Result<f64> {
        match v {
            Value::Number(n) => {
                n.as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| SkillError::ModelNonFinite {
                        file: self.file.to_string(),
                        field: field.to_string(),
                    })
            }
            Value::Null => Err(SkillError::ModelNonFinite {
                file: self.file.to_string(),
                field: field.to_string(),
            }),
            o => Err(self.shape(field, "a number".into(), short(o))),
        }
    }

    /// A nested array of the given shape, flattened row-major.
    fn matrix(&self, v: &Value, field: &str, shape: &[usize]) -> Result<Vec<f64>> {
        // Not sized from `shape`: the file states it, and a huge `states` would overflow the product.
        let mut out = Vec::new();
        self.walk(v, field, shape, &mut out)?;
        Ok(out)
    }

    fn walk(&self, v: &Value, path: &str, shape: &[usize], out: &mut Vec<f64>) -> Result<()> {
        if shape.is_empty() {
            out.push(self.number(v, path)?);
            return Ok(());
        }
        let arr = v
            .as_array()
            .ok_or_else(|| self.shape(path, format!("an array of {}", shape[0]), short(v)))?;
        if arr.len() != shape[0] {
            let dims: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
            return Err(self.shape(
                path,
                format!("{} entries (shape {})", shape[0], dims.join("×")),
                format!("{} entries", arr.len()),
            ));
        }
        for (i, x) in arr.iter().enumerate() {
            self.walk(x, &format!("{path}[{i}]"), &shape[1..], out)?;
        }
        Ok(())
    }
}

fn short(v: &Value) -> String {
    let s = v.to_string();
    if s.len() > 40 {
        format!(
            "{}…",
            &s[..s.char_indices().nth(40).map(|c| c.0).unwrap_or(s.len())]
        )
    } else {
        s
    }
}
