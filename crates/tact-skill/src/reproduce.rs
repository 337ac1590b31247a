//! Reproduction (eq. 1): the desired acceleration for the control loop, kinematic and stochastic reproduction.
//!
//! # Control-loop API (no allocation)
//! [`SkillModel::desired_acceleration`] evaluates, at phase time t, position x and velocity ẋ (slices of length
//! D), the per-state form of eq. (1)
//!
//! x̂̈ = Σ_i h_i(t) [K_i^P (μ_i^x − x) − κ^V ẋ]
//!
//! into a caller buffer; [`SkillModel::desired_acceleration_with`] also offers the authors' blended form
//! [`Blend::Mixed`], (Σ_i h_i K_i^P)(Σ_i h_i μ_i^x − x) − κ^V ẋ. Neither allocates: the weights are recomputed
//! in three passes over the K states ([`crate::TimeBasis::for_each_weight`]). [`SkillModel::weights_into`],
//! [`SkillModel::stiffness_at`], [`SkillModel::covariance_at`], [`SkillModel::attractor_at`] and
//! [`SkillModel::orientation_at`] are the other per-cycle reads. The phase time comes from a
//! [`crate::PhaseClock`]. A buffer of the wrong length is a [`BufferLengthError`], not a panic.
//!
//! # Kinematic reproduction
//! The clock is [`PhaseClock::for_training`]: its phase time advances by c·dt per step (c = −ln(1 − α dt_d)/(α dt_d)
//! of the demonstrations' period dt_d), so a reproduction at any step describes the demonstrations' time, and at
//! their own period it is the authors' s ← s(1 − α dt), t = −ln(s)/α.
//! From a start point with zero velocity, per step n = 0, 1, …: t = the clock's phase time (read before s is
//! advanced, so t = 0 first), a = x̂̈(t, x, v), record (n·dt, t, x, v, a), then v += a·dt, x += v·dt
//! (semi-implicit Euler), then s advances.
//!
//! # Stochastic reproduction
//! Each run draws its own attractors μ̃_i ~ N(μ_i^x, Σ_i^x) (μ̃_i = μ_i + V_i Λ_i^{1/2} z, z ~ N(0, I), from the
//! eigendecomposition of Σ_i^x so that singular covariances are fine) from one RNG seeded with the given seed,
//! runs in order, then reproduces kinematically with them.

use rand::RngExt;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::StandardNormal;

use crate::error::{BufferLengthError, Result, SkillError};
use crate::learn::symmetric_eigen;
use crate::model::SkillModel;
use crate::phase::PhaseClock;

/// Which form of eq. (1) to evaluate.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Blend {
    /// Σ_i h_i [K_i^P (μ_i − x) − κ^V ẋ], the paper's eq. (1) (default).
    #[default]
    PerState,
    /// (Σ_i h_i K_i^P)(Σ_i h_i μ_i − x) − κ^V ẋ, the authors' code.
    Mixed,
}

impl Blend {
    /// "per-state" or "mixed".
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "per-state" => Some(Self::PerState),
            "mixed" => Some(Self::Mixed),
            _ => None,
        }
    }
}

fn check(buffer: &'static str, expected: usize, found: usize) -> Result<(), BufferLengthError> {
    if expected == found {
        Ok(())
    } else {
        Err(BufferLengthError {
            buffer,
            expected,
            found,
        })
    }
}

impl SkillModel {
    /// h(t) into `out` (length K). No allocation.
    pub fn weights_into(&self, t: f64, out: &mut [f64]) -> Result<(), BufferLengthError> {
        check("weights", self.states(), out.len())?;
        self.basis.weights_into(t, out);
        Ok(())
    }

    /// Eq. (1), per-state form, at phase time `t`, position `x`, velocity `xd`, into `out` (all length D).
    /// No allocation.
    pub fn desired_acceleration(
        &self,
        t: f64,
        x: &[f64],
        xd: &[f64],
        out: &mut [f64],
    ) -> Result<(), BufferLengthError> {
        self.desired_acceleration_with(Blend::PerState, t, x, xd, out)
    }

    /// Eq. (1) in the chosen form. No allocation.
    pub fn desired_acceleration_with(
        &self,
        blend: Blend,
        t: f64,
        x: &[f64],
        xd: &[f64],
        out: &mut [f64],
    ) -> Result<(), BufferLengthError> {
        check("x", self.dim, x.len())?;
        check("xd", self.dim, xd.len())?;
        check("out", self.dim, out.len())?;
        accel(self, &self.mu, blend, t, x, xd, out);
        Ok(())
    }

    /// A kinematic reproduction with the model's attractors.
    pub fn reproduce(&self, opts: &ReproduceOptions) -> Result<Trajectory> {
        self.reproduce_with_attractors(&self.mu, opts)
    }

    /// A kinematic reproduction with attractors `mu` (K×D row-major) in place of μ^x.
    pub fn reproduce_with_attractors(
        &self,
        mu: &[f64],
        opts: &ReproduceOptions,
    ) -> Result<Trajectory> {
        let dim = self.dim;
        if mu.len() != self.mu.len() {
            return Err(SkillError::InvalidParameter {
                name: "attractors",
                value: mu.len() as f64,
                reason: "must hold K×D numbers",
            });
        }
        let dt = opts.dt.unwrap_or(self.dt);
        let mut clock = PhaseClock::for_training(self.params.alpha, self.dt, dt)?;
        let steps = opts.steps.unwrap_or(self.mean_samples.ceil() as usize);
        let start = match &opts.start {
            Some(s) => {
                if s.len() != dim {
                    return Err(SkillError::InvalidParameter {
                        name: "start",
                        value: s.len() as f64,
                        reason: "the start point must have the model's dimension",
                    });
                }
                if s.iter().any(|v| !v.is_finite()) {
                    return Err(SkillError::InvalidParameter {
                        name: "start",
                        value: f64::NAN,
                        reason: "the start point must be finite",
                    });
                }
                s.clone()
            }
            None => self.mean_start.clone(),
        };
        let mut traj = Trajectory {
            dim,
            dt,
            time: Vec::with_capacity(steps),
            phase: Vec::with_capacity(steps),
            position: Vec::with_capacity(steps * dim),
            velocity: Vec::with_capacity(steps * dim),
            acceleration: Vec::with_capacity(steps * dim),
        };
        let mut x = start;
        let mut v = vec![0.0; dim];
        let mut a = vec![0.0; dim];
        for n in 0..steps {
            let t = clock.time();
            accel(self, mu, opts.blend, t, &x, &v, &mut a);
            traj.time.push(n as f64 * dt);
            traj.phase.push(t);
            traj.position.extend_from_slice(&x);
            traj.velocity.extend_from_slice(&v);
            traj.acceleration.extend_from_slice(&a);
            for d in 0..dim {
                v[d] += a[d] * dt;
                x[d] += v[d] * dt;
            }
            clock.advance();
        }
        Ok(traj)
    }

    /// Draws one set of attractors μ̃_i ~ N(μ_i^x, Σ_i^x) (K×D row-major).
    pub fn sample_attractors(&self, rng: &mut impl rand::Rng) -> Result<Vec<f64>> {
        let factors = self.covariance_factors()?;
        Ok(self.sample_with(&factors, rng))
    }

    /// `count` stochastic reproductions, each with its own attractors, from an RNG seeded with `seed`.
    pub fn reproduce_stochastic(
        &self,
        opts: &ReproduceOptions,
        count: usize,
        seed: u64,
    ) -> Result<Vec<Trajectory>> {
        let factors = self.covariance_factors()?;
        let mut rng = StdRng::seed_from_u64(seed);
        (0..count)
            .map(|_| {
                let mu = self.sample_with(&factors, &mut rng);
                self.reproduce_with_attractors(&mu, opts)
            })
            .collect()
    }

    /// V_i Λ_i^{1/2} per state (negative round-off eigenvalues clamped to 0).
    fn covariance_factors(&self) -> Result<Vec<f64>> {
        let (k, dim) = (self.states(), self.dim);
        let dd = dim * dim;
        let mut out = vec![0.0; k * dd];
        for i in 0..k {
            let (vals, vecs) = symmetric_eigen(self.covariance(i), dim)?;
            for a in 0..dim {
                for c in 0..dim {
                    out[i * dd + a * dim + c] = vecs[a * dim + c] * vals[c].max(0.0).sqrt();
                }
            }
        }
        Ok(out)
    }

    fn sample_with(&self, factors: &[f64], rng: &mut impl rand::Rng) -> Vec<f64> {
        let (k, dim) = (self.states(), self.dim);
        let dd = dim * dim;
        let mut mu = self.mu.clone();
        let mut z = vec![0.0; dim];
        for i in 0..k {
            for zc in z.iter_mut() {
                *zc = rng.sample(StandardNormal);
            }
            for a in 0..dim {
                for c in 0..dim {
                    mu[i * dim + a] += factors[i * dd + a * dim + c] * z[c];
                }
            }
        }
        mu
    }
}

/// Eq. (1) with attractors `mu`; all lengths already checked. No allocation.
#[inline]
fn accel(m: &SkillModel, mu: &[f64], blend: Blend, t: f64, x: &[f64], xd: &[f64], out: &mut [f64]) {
    let dim = m.dim;
    let dd = dim * dim;
    let kv = m.params.kv;
    out.iter_mut().for_each(|v| *v = 0.0);
    match blend {
        Blend::PerState => {
            m.basis.for_each_weight(t, |i, h| {
                let k = &m.stiffness[i * dd..(i + 1) * dd];
                for a in 0..dim {
                    let mut f = 0.0;
                    for b in 0..dim {
                        f += k[a * dim + b] * (mu[i * dim + b] - x[b]);
                    }
                    out[a] += h * (f - kv * xd[a]);
                }
            });
        }
        Blend::Mixed => {
            // Σ h K and Σ h μ in fixed stack buffers (D ≤ 3).
            let mut kb = [0.0f64; 9];
            let mut mb = [0.0f64; 3];
            m.basis.for_each_weight(t, |i, h| {
                for c in 0..dd {
                    kb[c] += h * m.stiffness[i * dd + c];
                }
                for d in 0..dim {
                    mb[d] += h * mu[i * dim + d];
                }
            });
            for a in 0..dim {
                let mut f = 0.0;
                for b in 0..dim {
                    f += kb[a * dim + b] * (mb[b] - x[b]);
                }
                out[a] = f - kv * xd[a];
            }
        }
    }
}

/// Options of a kinematic reproduction. `None` fields take the model's values.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReproduceOptions {
    /// Number of steps (default ⌈T̄⌉, the mean demonstration length).
    pub steps: Option<usize>,
    /// Step (default the demonstrations' dt).
    pub dt: Option<f64>,
    /// Start point (default the mean start of the demonstrations); the start velocity is zero.
    pub start: Option<Vec<f64>>,
    /// Form of eq. (1).
    pub blend: Blend,
}

/// A reproduced trajectory; series are steps×D row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub dim: usize,
    pub dt: f64,
    /// Clock time n·dt of each step.
    pub time: Vec<f64>,
    /// Phase time t of each step (the argument of h).
    pub phase: Vec<f64>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
}

impl Trajectory {
    /// The number of steps.
    pub fn steps(&self) -> usize {
        self.time.len()
    }

    /// The position at step n.
    pub fn position_at(&self, n: usize) -> &[f64] {
        &self.position[n * self.dim..(n + 1) * self.dim]
    }
}
