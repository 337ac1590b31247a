//! Batch learning of the attractors μ_i^x, the residual covariances Σ_i^x and the stiffness matrices K_i^P
//! (paper II.A, eqs. 1–4; docs/method.md §1).
//!
//! 1. Per demonstration: ẋ and ẍ (recorded, or [`crate::derivatives::gradient`]), the regression target
//!    Y = ẍ/κ^P + ẋ κ^V/κ^P + x, and the training phase times t_n ([`crate::phase`], n 1-based: the 0-based
//!    sample j gets t_{j+1} = c·(j + 1)·dt before the rescaling by T̄/T_m) with the common dt: the mean of the
//!    demonstrations' periods, which must agree within 1 %.
//! 2. The basis h(t) ([`crate::basis`]) over the mean length T̄ and the common period dt, and H ∈ R^{N×K}.
//! 3. Attractors μ^x = H^† Y. H is never formed whole and HᵀH is never formed: the rows [h(t_j) | Y_j] are
//!    streamed through a tall-skinny QR (Householder QR, via faer, of the running triangular factor stacked on
//!    the next 4096 rows), which gives [H Y] = Q [R₁₁ z; 0 r]. Then H = Q₁R₁₁ with Q₁ orthonormal, so
//!    H^† Y = R₁₁^† z, and R₁₁^† comes from faer's SVD of the K×K factor with singular values below
//!    max(N, K)·ε·s_max treated as zero (MATLAB's `pinv` tolerance). Cost O(N(K + D)²) time and O((K + D)²)
//!    memory beyond the data: linear in N.
//! 4. Residual covariances, eq. (3): e_j = H_{j,i}(Y_j − μ_i) for every sample j; Σ_i^x is their covariance,
//!    centred on their own mean (two passes) and divided by N − 1 (default) or N.
//! 5. Stiffness, eq. (4): ρ in squared units of the data is `reg` itself ([`crate::RegScale::Absolute`], the
//!    authors' form) or `reg`·s² ([`crate::RegScale::Relative`], the default), s² the per-axis variance of all
//!    position samples around their mean, so that the learned K_i^P do not depend on the unit of length. Then
//!    W_i = (Σ_i^x + ρI)^{-1} = V_i Λ_i V_iᵀ (faer's symmetric eigendecomposition of
//!    Σ_i^x + ρI, whose eigenvalues invert to Λ_i), one global [λ_min, λ_max] over all eigenvalues of all states,
//!    D_i = κ_min + (κ_max − κ_min)(Λ_i − λ_min)/(λ_max − λ_min), K_i^P = V_i D_i V_iᵀ (computed on and above
//!    the diagonal and mirrored, so exactly symmetric). When λ_max − λ_min ≤ 1e-12·λ_max every eigenvalue maps
//!    to κ_max and [`SkillModel::stiffness_range_degenerate`] is true; so it is, with K_i^P = κ_max I, when
//!    the demonstrations never move and a relative ρ has no scale to be relative to.
//! 6. Orientation, when every demonstration carries one: per state i, the quaternion q_ref of the sample with
//!    the largest h_i, then q̄_i = normalise(Σ_j H_{j,i} sign(q_j·q_ref) q_j) (sign-aligned, h-weighted mean).

use faer::{Mat, Side};

use crate::basis::TimeBasis;
use crate::demonstration::Demonstration;
use crate::error::{Origin, Result, SkillError};
use crate::model::SkillModel;
use crate::params::{CovarianceNormalisation, LearnParams, RegScale};
use crate::phase;

/// Rows streamed through one QR step.
const CHUNK_ROWS: usize = 4096;

/// What learning keeps of a demonstration: the regression target Y and the orientations. Y does not depend on
/// the other demonstrations (the time basis does, through T̄), so it is computed once.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Prepared {
    pub label: String,
    pub origin: Origin,
    pub dim: usize,
    pub samples: usize,
    pub dt: f64,
    pub target: Vec<f64>,
    pub orientation: Option<Vec<[f64; 4]>>,
    pub start: Vec<f64>,
    /// Per axis, the mean of the positions and the sum of their squared deviations from it (for the data's
    /// scale s², combined over demonstrations without cancellation).
    pub position_mean: Vec<f64>,
    pub position_scatter: Vec<f64>,
}

/// The regression target Y = ẍ/κ^P + ẋ κ^V/κ^P + x of one demonstration.
pub fn regression_target(demo: &Demonstration, kp: f64, kv: f64) -> Vec<f64> {
    let x = demo.position();
    let v = demo.velocity();
    let a = demo.acceleration();
    (0..x.len())
        .map(|k| a[k] / kp + v[k] * kv / kp + x[k])
        .collect()
}

pub(crate) fn prepare(demo: &Demonstration, params: &LearnParams) -> Prepared {
    let (dim, samples) = (demo.dim(), demo.samples());
    let x = demo.position();
    let position_mean: Vec<f64> = (0..dim)
        .map(|d| (0..samples).map(|n| x[n * dim + d]).sum::<f64>() / samples as f64)
        .collect();
    let position_scatter = (0..dim)
        .map(|d| {
            (0..samples)
                .map(|n| (x[n * dim + d] - position_mean[d]).powi(2))
                .sum()
        })
        .collect();
    Prepared {
        label: demo.label.clone(),
        origin: demo.origin.clone(),
        dim: demo.dim(),
        samples: demo.samples(),
        dt: demo.dt(),
        target: regression_target(demo, params.kp, params.kv),
        orientation: demo.orientation().map(|o| o.to_vec()),
        start: demo.position()[..demo.dim()].to_vec(),
        position_mean,
        position_scatter,
    }
}

/// The data's scale s²: the variance of every position sample of every demonstration around their common
/// mean, averaged over the axes (Chan's pairwise combination of the per-demonstration scatters). A scale
/// below round-off of the positions themselves (demonstrations that never move) is 0.
pub(crate) fn data_scale(demos: &[Prepared]) -> f64 {
    let dim = demos.first().map_or(0, |p| p.dim);
    let (mut count, mut mean, mut scatter) = (0.0, vec![0.0; dim], vec![0.0; dim]);
    for p in demos {
        let n = p.samples as f64;
        let total = count + n;
        for d in 0..dim {
            let delta = p.position_mean[d] - mean[d];
            mean[d] += delta * n / total;
            scatter[d] += p.position_scatter[d] + delta * delta * count * n / total;
        }
        count = total;
    }
    let scale = scatter.iter().sum::<f64>() / (count * dim as f64);
    let magnitude = mean.iter().map(|m| m * m).sum::<f64>() / dim as f64;
    if scale > 1e-24 * magnitude {
        scale
    } else {
        0.0
    }
}

/// Checks a demonstration against the parameters and, if given, the first demonstration (dimension,
/// orientation present or not). The sample period is checked in [`fit`], where the mean is known.
pub(crate) fn check(p: &Prepared, params: &LearnParams, first: Option<&Prepared>) -> Result<()> {
    if params.states < 1 {
        return Err(SkillError::TooFewStates {
            file: p.origin.file.clone(),
            states: params.states,
        });
    }
    if p.samples < 2 {
        return Err(SkillError::SingleSample {
            file: p.origin.file.clone(),
            line: p.origin.line,
            demo: p.label.clone(),
        });
    }
    if params.states > p.samples {
        return Err(SkillError::TooManyStates {
            file: p.origin.file.clone(),
            line: p.origin.line,
            demo: p.label.clone(),
            states: params.states,
            samples: p.samples,
        });
    }
    phase::check_rate(params.alpha, p.dt)?;
    if let Some(f) = first {
        if f.dim != p.dim {
            return Err(SkillError::DimensionMismatch {
                file: p.origin.file.clone(),
                line: p.origin.line,
                demo: p.label.clone(),
                expected: f.dim,
                found: p.dim,
            });
        }
        if f.orientation.is_some() != p.orientation.is_some() {
            return Err(SkillError::OrientationMismatch {
                file: p.origin.file.clone(),
                line: p.origin.line,
                demo: p.label.clone(),
                reason: if p.orientation.is_some() {
                    format!("has orientations but demo `{}` has none", f.label)
                } else {
                    format!("has no orientations but demo `{}` has", f.label)
                },
            });
        }
    }
    Ok(())
}

/// Learns a model from demonstrations in batch mode.
pub fn learn(demos: &[Demonstration], params: &LearnParams) -> Result<SkillModel> {
    params.validate()?;
    let prepared: Vec<Prepared> = demos.iter().map(|d| prepare(d, params)).collect();
    fit(&prepared, params)
}

/// Learns from prepared demonstrations (shared by batch and incremental learning).
pub(crate) fn fit(demos: &[Prepared], params: &LearnParams) -> Result<SkillModel> {
    params.validate()?;
    let first = demos.first().ok_or(SkillError::NoDemonstrations)?;
    for p in demos {
        check(p, params, Some(first))?;
    }
    let dim = first.dim;
    let k = params.states;
    let m = demos.len();
    let n_total: usize = demos.iter().map(|p| p.samples).sum();
    let mean_samples = n_total as f64 / m as f64;
    let dt = demos.iter().map(|p| p.dt).sum::<f64>() / m as f64;
    for p in demos {
        if (p.dt - dt).abs() > 0.01 * dt {
            return Err(SkillError::InconsistentSamplePeriod {
                file: p.origin.file.clone(),
                line: p.origin.line,
                demo: p.label.clone(),
                dt: p.dt,
                expected: dt,
            });
        }
    }
    phase::check_rate(params.alpha, dt)?;
    let basis = TimeBasis::new(k, mean_samples, dt);
    let samples = SampleIter {
        demos,
        alpha: params.alpha,
        dt,
        mean_samples,
    };

    // Pass 1: streaming QR of [H | Y]; the sample of largest h_i per state (orientation reference).
    let width = k + dim;
    let mut r = Mat::<f64>::zeros(0, width);
    let mut chunk: Vec<f64> = Vec::with_capacity(CHUNK_ROWS * width);
    let mut best = vec![(f64::NEG_INFINITY, [1.0, 0.0, 0.0, 0.0]); k];
    let mut h = vec![0.0; k];
    let flush = |r: &mut Mat<f64>, chunk: &mut Vec<f64>| {
        let rows = chunk.len() / width;
        let top = r.nrows();
        let stacked = Mat::<f64>::from_fn(top + rows, width, |i, j| {
            if i < top {
                r[(i, j)]
            } else {
                chunk[(i - top) * width + j]
            }
        });
        *r = stacked.qr().thin_R().to_owned();
        chunk.clear();
    };
    samples.for_each(|t, y, q| {
        basis.weights_into(t, &mut h);
        chunk.extend_from_slice(&h);
        chunk.extend_from_slice(y);
        if let Some(q) = q {
            for i in 0..k {
                if h[i] > best[i].0 {
                    best[i] = (h[i], *q);
                }
            }
        }
        if chunk.len() == CHUNK_ROWS * width {
            flush(&mut r, &mut chunk);
        }
    });
    if !chunk.is_empty() {
        flush(&mut r, &mut chunk);
    }
    let mu = solve_pinv(&r, k, dim, n_total)?;

    // Pass 2: mean of the residuals e_j = H_{j,i}(Y_j − μ_i); sign-aligned, h-weighted quaternion sums.
    let mut e_mean = vec![0.0; k * dim];
    let mut q_sum = vec![[0.0f64; 4]; k];
    samples.for_each(|t, y, q| {
        basis.weights_into(t, &mut h);
        for i in 0..k {
            for d in 0..dim {
                e_mean[i * dim + d] += h[i] * (y[d] - mu[i * dim + d]);
            }
            if let Some(q) = q {
                let r = best[i].1;
                let dot: f64 = (0..4).map(|c| q[c] * r[c]).sum();
                let sign = if dot < 0.0 { -1.0 } else { 1.0 };
                for c in 0..4 {
                    q_sum[i][c] += h[i] * sign * q[c];
                }
            }
        }
    });
    e_mean.iter_mut().for_each(|v| *v /= n_total as f64);

    // Pass 3: the centred scatter of the residuals, eq. (3).
    let mut sigma = vec![0.0; k * dim * dim];
    let mut e = vec![0.0; dim];
    samples.for_each(|t, y, _| {
        basis.weights_into(t, &mut h);
        for i in 0..k {
            for d in 0..dim {
                e[d] = h[i] * (y[d] - mu[i * dim + d]) - e_mean[i * dim + d];
            }
            let s = &mut sigma[i * dim * dim..(i + 1) * dim * dim];
            for a in 0..dim {
                for b in a..dim {
                    s[a * dim + b] += e[a] * e[b];
                }
            }
        }
    });
    let denom = match params.cov_norm {
        CovarianceNormalisation::NMinusOne => (n_total - 1) as f64,
        CovarianceNormalisation::N => n_total as f64,
    };
    for i in 0..k {
        let s = &mut sigma[i * dim * dim..(i + 1) * dim * dim];
        for a in 0..dim {
            for b in a..dim {
                s[a * dim + b] /= denom;
                s[b * dim + a] = s[a * dim + b];
            }
        }
    }

    let scale = data_scale(demos);
    let reg = params.absolute_reg(scale);
    // Demonstrations that never move have no scale for a relative ρ, and no variability: nothing says where
    // to yield, so every direction holds at κ_max (the degenerate range).
    let unscaled = params.reg_scale == RegScale::Relative && params.reg > 0.0 && scale <= 0.0;
    let stiff = if unscaled {
        Stiffness::uniform(k, dim, params.kp_max)
    } else {
        stiffness_from_covariances(&sigma, k, dim, params, reg)?
    };

    let orientation = first.orientation.as_ref().map(|_| {
        (0..k)
            .map(|i| {
                let s = q_sum[i];
                let norm = s.iter().map(|v| v * v).sum::<f64>().sqrt();
                if norm > 1e-12 {
                    s.map(|v| v / norm)
                } else {
                    best[i].1
                }
            })
            .collect::<Vec<_>>()
    });

    let mut mean_start = vec![0.0; dim];
    for p in demos {
        for d in 0..dim {
            mean_start[d] += p.start[d];
        }
    }
    mean_start.iter_mut().for_each(|v| *v /= m as f64);

    let model = SkillModel {
        dim,
        mu,
        sigma,
        stiffness: stiff.matrices,
        orientation,
        basis,
        params: *params,
        dt,
        mean_samples,
        demos: m,
        samples: n_total,
        mean_start,
        lambda_min: stiff.lambda_min,
        lambda_max: stiff.lambda_max,
        stiffness_range_degenerate: stiff.degenerate,
        reg_absolute: reg,
    };
    model.check_finite()?;
    Ok(model)
}

/// Iterates over every sample of every demonstration with its training phase time.
struct SampleIter<'a> {
    demos: &'a [Prepared],
    alpha: f64,
    dt: f64,
    mean_samples: f64,
}

impl SampleIter<'_> {
    fn for_each(&self, mut f: impl FnMut(f64, &[f64], Option<&[f64; 4]>)) {
        for p in self.demos {
            let scale = self.mean_samples / p.samples as f64;
            for n in 0..p.samples {
                // The 0-based sample n is the authors' 1-based n + 1: t = −ln(s_{n+1})/α, so the first
                // sample's phase time is one step of the clock, not 0.
                let t = phase::training_time(n + 1, self.alpha, self.dt, scale);
                let y = &p.target[n * p.dim..(n + 1) * p.dim];
                f(t, y, p.orientation.as_ref().map(|o| &o[n]));
            }
        }
    }
}

/// μ = R₁₁^† z from the triangular factor of [H | Y].
fn solve_pinv(r: &Mat<f64>, k: usize, dim: usize, n: usize) -> Result<Vec<f64>> {
    let r11 = r.get(0..k, 0..k).to_owned();
    let z = r.get(0..k, k..k + dim);
    let svd = r11
        .svd()
        .map_err(|e| SkillError::Numerical(format!("SVD of the basis factor: {e:?}")))?;
    let (u, s, v) = (svd.U(), svd.S().column_vector(), svd.V());
    let s_max = (0..k).map(|i| s[i]).fold(0.0, f64::max);
    let tol = n.max(k) as f64 * f64::EPSILON * s_max;
    let mut mu = vec![0.0; k * dim];
    for c in 0..k {
        if s[c].is_nan() || s[c] <= tol {
            continue;
        }
        for d in 0..dim {
            let proj: f64 = (0..k).map(|a| u[(a, c)] * z[(a, d)]).sum::<f64>() / s[c];
            for i in 0..k {
                mu[i * dim + d] += v[(i, c)] * proj;
            }
        }
    }
    Ok(mu)
}

/// The stiffness matrices of eq. (4) and the global eigenvalue range.
pub(crate) struct Stiffness {
    pub matrices: Vec<f64>,
    pub lambda_min: f64,
    pub lambda_max: f64,
    pub degenerate: bool,
}

impl Stiffness {
    /// κ I for every state, flagged degenerate.
    fn uniform(k: usize, dim: usize, kappa: f64) -> Self {
        let mut matrices = vec![0.0; k * dim * dim];
        for i in 0..k {
            for d in 0..dim {
                matrices[i * dim * dim + d * dim + d] = kappa;
            }
        }
        Stiffness {
            matrices,
            lambda_min: f64::NAN,
            lambda_max: f64::NAN,
            degenerate: true,
        }
    }
}

/// The symmetric eigendecomposition of a D×D row-major symmetric matrix: (eigenvalues ascending, eigenvectors
/// as columns, row-major D×D).
pub fn symmetric_eigen(a: &[f64], dim: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    let m = Mat::<f64>::from_fn(dim, dim, |i, j| a[i * dim + j]);
    let evd = m
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| SkillError::Numerical(format!("symmetric eigendecomposition: {e:?}")))?;
    let s = evd.S().column_vector();
    let u = evd.U();
    let values = (0..dim).map(|i| s[i]).collect();
    let vectors = (0..dim * dim).map(|k| u[(k / dim, k % dim)]).collect();
    Ok((values, vectors))
}

/// Eq. (4) with one global eigenvalue range over all states; `reg` is ρ in squared units of the data.
pub(crate) fn stiffness_from_covariances(
    sigma: &[f64],
    k: usize,
    dim: usize,
    params: &LearnParams,
    reg: f64,
) -> Result<Stiffness> {
    let dd = dim * dim;
    let mut lambdas = Vec::with_capacity(k * dim);
    let mut vectors = Vec::with_capacity(k * dd);
    for i in 0..k {
        let mut a = sigma[i * dd..(i + 1) * dd].to_vec();
        for d in 0..dim {
            a[d * dim + d] += reg;
        }
        let (vals, vecs) = symmetric_eigen(&a, dim)?;
        let largest = vals.iter().copied().fold(0.0, f64::max);
        for &v in &vals {
            if v.is_nan() || v <= f64::EPSILON * largest.max(f64::MIN_POSITIVE) {
                return Err(SkillError::SingularCovariance {
                    state: i,
                    eigenvalue: v,
                });
            }
            lambdas.push(1.0 / v);
        }
        vectors.extend(vecs);
    }
    let lambda_min = lambdas.iter().copied().fold(f64::INFINITY, f64::min);
    let lambda_max = lambdas.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let range = lambda_max - lambda_min;
    let degenerate = range.is_nan() || range <= 1e-12 * lambda_max;
    let mut matrices = vec![0.0; k * dd];
    for i in 0..k {
        let v = &vectors[i * dd..(i + 1) * dd];
        let gains: Vec<f64> = (0..dim)
            .map(|c| {
                if degenerate {
                    params.kp_max
                } else {
                    params.kp_min
                        + (params.kp_max - params.kp_min) * (lambdas[i * dim + c] - lambda_min)
                            / range
                }
            })
            .collect();
        let out = &mut matrices[i * dd..(i + 1) * dd];
        for a in 0..dim {
            for b in a..dim {
                let val: f64 = (0..dim)
                    .map(|c| v[a * dim + c] * gains[c] * v[b * dim + c])
                    .sum();
                out[a * dim + b] = val;
                out[b * dim + a] = val;
            }
        }
    }
    Ok(Stiffness {
        matrices,
        lambda_min,
        lambda_max,
        degenerate,
    })
}
