//! The time basis h(t) (paper eq. 2, docs/method.md §1).
//!
//! K Gaussians N(t; μ_i^T, Σ^T) with centres μ_i^T = linspace(0, T·dt, K) (both ends included; K = 1 gives the
//! single centre 0, as numpy's linspace does) and one common VARIANCE Σ^T = 0.08·T·dt/K, where T is the mean
//! number of samples of the demonstrations. The weights are
//! h_i(t) = N(t; μ_i^T, Σ^T) / Σ_k N(t; μ_k^T, Σ^T).
//!
//! Σ^T is used as a variance of t, in s² (the exponents below divide s² by it), but the formula that sets it is
//! linear in the duration T·dt \[s\]: read in s², its factor 0.08 carries the unit s. So the Gaussians' standard
//! deviation √Σ^T grows as the square root of the duration while their spacing T·dt/(K − 1) grows linearly:
//! relative to the spacing, a longer demonstration gets narrower Gaussians (K = 6: σ/spacing = 0.33 at 3 s,
//! 0.17 at 12 s), and the basis is not invariant to the unit of time. The numbers are the specification's.
//!
//! The normalising constants of the Gaussians cancel (the variance is common), and the weights are evaluated as a
//! softmax of the exponents e_i = −(t − μ_i^T)²/(2Σ^T) with the largest exponent subtracted, so at least one term
//! is exp(0) = 1 and the weights never become 0/0, however far t is from every centre. Times further than
//! 1000·(span + σ) from the centres are clamped to that distance (h is one-hot there to double precision), so
//! ±∞ give the first or last state. A NaN time gives NaN weights.

use serde::{Deserialize, Serialize};

/// The centres and the common variance of the K time Gaussians.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeBasis {
    centres: Vec<f64>,
    variance: f64,
    t_low: f64,
    t_high: f64,
}

/// `numpy.linspace(start, stop, num)` with the endpoint included.
pub fn linspace(start: f64, stop: f64, num: usize) -> Vec<f64> {
    match num {
        0 => Vec::new(),
        1 => vec![start],
        _ => {
            let step = (stop - start) / (num - 1) as f64;
            let mut v: Vec<f64> = (0..num).map(|i| start + i as f64 * step).collect();
            v[num - 1] = stop;
            v
        }
    }
}

impl TimeBasis {
    /// The basis of `states` Gaussians for demonstrations of mean length `mean_samples` at period `dt`.
    /// `states` ≥ 1, `mean_samples·dt` > 0 (checked by the learner).
    pub fn new(states: usize, mean_samples: f64, dt: f64) -> Self {
        let duration = mean_samples * dt;
        Self::from_parts(
            linspace(0.0, duration, states),
            0.08 * duration / states as f64,
        )
    }

    /// A basis from explicit centres and variance (used when loading a model). Centres non-empty and finite,
    /// variance positive and finite: the model loader checks this.
    pub fn from_parts(centres: Vec<f64>, variance: f64) -> Self {
        let lo = centres.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = centres.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let margin = 1000.0 * ((hi - lo) + variance.sqrt());
        TimeBasis {
            centres,
            variance,
            t_low: lo - margin,
            t_high: hi + margin,
        }
    }

    /// Number of states K.
    pub fn states(&self) -> usize {
        self.centres.len()
    }

    /// The centres μ_i^T.
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }

    /// The common variance Σ^T \[s²\] (0.08·T·dt/K from [`TimeBasis::new`]: see the module docs for its unit).
    pub fn variance(&self) -> f64 {
        self.variance
    }

    #[inline]
    fn exponent(&self, t: f64, i: usize) -> f64 {
        let d = t - self.centres[i];
        -d * d / (2.0 * self.variance)
    }

    /// Calls `f(i, h_i(t))` for every state, in order, without allocating.
    #[inline]
    pub fn for_each_weight(&self, t: f64, mut f: impl FnMut(usize, f64)) {
        let t = if t.is_nan() {
            t
        } else {
            t.clamp(self.t_low, self.t_high)
        };
        let k = self.centres.len();
        let mut max = f64::NEG_INFINITY;
        for i in 0..k {
            max = max.max(self.exponent(t, i));
        }
        if t.is_nan() {
            max = f64::NAN;
        }
        if max == f64::NEG_INFINITY {
            // Every exponent underflowed (a variance near 0, as a model file may hold): the softmax's
            // limit, all the weight on the nearest centres.
            self.nearest_weights(t, f);
            return;
        }
        let mut sum = 0.0;
        for i in 0..k {
            sum += (self.exponent(t, i) - max).exp();
        }
        for i in 0..k {
            f(i, (self.exponent(t, i) - max).exp() / sum);
        }
    }

    fn nearest_weights(&self, t: f64, mut f: impl FnMut(usize, f64)) {
        let distance = |i: usize| (t - self.centres[i]).abs();
        let k = self.centres.len();
        let nearest = (0..k).map(distance).fold(f64::INFINITY, f64::min);
        let ties = (0..k).filter(|&i| distance(i) == nearest).count() as f64;
        for i in 0..k {
            f(
                i,
                if distance(i) == nearest {
                    1.0 / ties
                } else {
                    0.0
                },
            );
        }
    }

    /// Writes h(t) into `out` (length K), without allocating.
    ///
    /// # Panics
    /// If `out.len() != K` (the checked form is [`crate::SkillModel::weights_into`]).
    #[inline]
    pub fn weights_into(&self, t: f64, out: &mut [f64]) {
        assert_eq!(out.len(), self.centres.len(), "weights buffer length");
        self.for_each_weight(t, |i, h| out[i] = h);
    }

    /// h(t) as a new vector (allocates; for plots and tests).
    pub fn weights(&self, t: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.centres.len()];
        self.weights_into(t, &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_matches_numpy() {
        assert_eq!(linspace(0.0, 1.0, 5), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(linspace(0.0, 3.0, 1), vec![0.0]);
    }

    #[test]
    fn weights_equal_the_closed_form_and_sum_to_one() {
        let b = TimeBasis::new(4, 200.0, 0.01);
        assert_eq!(b.centres(), &[0.0, 2.0 / 3.0, 4.0 / 3.0, 2.0]);
        assert!((b.variance() - 0.08 * 2.0 / 4.0).abs() < 1e-15);
        for &t in &[0.0, 0.3, 1.0, 1.9, 2.2] {
            let h = b.weights(t);
            let g: Vec<f64> = b
                .centres()
                .iter()
                .map(|c| {
                    (-(t - c) * (t - c) / (2.0 * 0.04)).exp()
                        / (2.0 * std::f64::consts::PI * 0.04).sqrt()
                })
                .collect();
            let sg: f64 = g.iter().sum();
            for i in 0..4 {
                assert!((h[i] - g[i] / sg).abs() < 1e-14, "t = {t}, i = {i}");
            }
            assert!((h.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn weights_are_finite_far_from_every_centre() {
        let b = TimeBasis::new(6, 300.0, 0.01);
        for &t in &[-1e3, 50.0, 1e6, 1e300, f64::INFINITY, f64::NEG_INFINITY] {
            let h = b.weights(t);
            assert!(h.iter().all(|v| v.is_finite()), "t = {t}: {h:?}");
            assert!((h.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        }
        assert_eq!(b.weights(1e6)[5], 1.0);
        assert_eq!(b.weights(f64::NEG_INFINITY)[0], 1.0);
        assert!(b.weights(f64::NAN)[0].is_nan());
    }
}
