//! The canonical system ṡ = −α s and the phase time t = −ln(s)/α (paper II.A, SPEC.md section 1).
//!
//! **Training.** s_0 = 1 and s_n = s_{n−1}(1 − α dt), and the n-th sample (n = 1..T, 1-based) gets the phase
//! time t_n = −ln(s_n)/α, so t_1 ≈ dt (this is what the authors' code does). The product is evaluated in log
//! space, ln s_n = n·ln(1 − α dt), which equals the product to round-off and never underflows (the product
//! reaches 0 after about 37 000 samples at α dt = 0.02, which would make t infinite). A demonstration of T_m
//! samples among demonstrations of mean length T̄ has its phase times rescaled linearly by T̄/T_m, so that its
//! duration equals the mean duration (the factor is exactly 1 when all lengths are equal).
//!
//! **Reproduction.** [`PhaseClock`]: the phase time of a step is read before s is advanced, so the first step has
//! t = 0. With a varying rate α (the risk-modulated α = (1 − r) α_max of SPEC.md section 2) the time is read as
//! −ln(s)/α_ref with the fixed reference α_ref = α_max, so the movement's clock runs at α/α_max of real time.

use crate::error::{Result, SkillError};

/// Checks that α and dt give a decaying, positive s: α > 0, dt > 0, α dt < 1.
pub fn check_rate(alpha: f64, dt: f64) -> Result<()> {
    if !(alpha.is_finite() && alpha > 0.0) {
        return Err(SkillError::InvalidParameter {
            name: "alpha",
            value: alpha,
            reason: "the canonical system's rate must be positive and finite",
        });
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(SkillError::InvalidParameter {
            name: "dt",
            value: dt,
            reason: "the sample period must be positive and finite",
        });
    }
    if alpha * dt >= 1.0 {
        return Err(SkillError::InvalidParameter {
            name: "alpha",
            value: alpha,
            reason: "alpha·dt must be below 1, or s = s(1 − α dt) stops being positive",
        });
    }
    Ok(())
}

/// ln(1 − α dt), the per-step increment of ln s.
#[inline]
pub fn log_decay(alpha: f64, dt: f64) -> f64 {
    (-alpha * dt).ln_1p()
}

/// The training phase time of the n-th sample (1-based) of a demonstration: t_n = −ln(s_n)/α · scale, with
/// `scale` = T̄/T_m (see the module docs).
#[inline]
pub fn training_time(n: usize, alpha: f64, dt: f64, scale: f64) -> f64 {
    -(n as f64) * log_decay(alpha, dt) / alpha * scale
}

/// The training phase times t_1..t_T of a demonstration of `samples` samples, rescaled by `mean_samples/samples`.
pub fn training_times(samples: usize, mean_samples: f64, alpha: f64, dt: f64) -> Vec<f64> {
    let scale = mean_samples / samples as f64;
    (1..=samples)
        .map(|n| training_time(n, alpha, dt, scale))
        .collect()
}

/// The reproduction clock: s starts at 1, [`PhaseClock::time`] is −ln(s)/α_ref, [`PhaseClock::advance`] multiplies
/// s by (1 − α dt) for the α of that step. Copy, no allocation: meant for the control loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseClock {
    log_s: f64,
    alpha_ref: f64,
    dt: f64,
}

impl PhaseClock {
    /// A clock at s = 1 (t = 0) with reference rate `alpha_ref` (α_max) and step `dt`.
    pub fn new(alpha_ref: f64, dt: f64) -> Result<Self> {
        check_rate(alpha_ref, dt)?;
        Ok(PhaseClock {
            log_s: 0.0,
            alpha_ref,
            dt,
        })
    }

    /// The current phase time t = −ln(s)/α_ref.
    #[inline]
    pub fn time(&self) -> f64 {
        -self.log_s / self.alpha_ref
    }

    /// The current s.
    #[inline]
    pub fn s(&self) -> f64 {
        self.log_s.exp()
    }

    /// Advances s by one step at the reference rate: s ← s(1 − α_ref dt).
    #[inline]
    pub fn advance(&mut self) {
        self.log_s += log_decay(self.alpha_ref, self.dt);
    }

    /// Advances s by one step at rate `alpha` (clamped to [0, α_ref]; α = 0 stops the clock).
    #[inline]
    pub fn advance_at(&mut self, alpha: f64) {
        let a = if alpha.is_nan() {
            0.0
        } else {
            alpha.clamp(0.0, self.alpha_ref)
        };
        self.log_s += log_decay(a, self.dt);
    }

    /// Reads the phase time of this step, then advances at the reference rate (t = 0 on the first call).
    #[inline]
    pub fn tick(&mut self) -> f64 {
        let t = self.time();
        self.advance();
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn training_time_matches_the_product_form() {
        let (alpha, dt) = (2.0, 0.01);
        let mut s = 1.0f64;
        for n in 1..=500 {
            s *= 1.0 - alpha * dt;
            let t = training_time(n, alpha, dt, 1.0);
            assert!((t - (-s.ln() / alpha)).abs() < 1e-12 * n as f64, "n = {n}");
        }
        // t_1 ≈ dt: −ln(0.98)/2 = 0.0101013...
        assert!((training_time(1, alpha, dt, 1.0) - 0.010_101_353_658_759_2).abs() < 1e-15);
    }

    #[test]
    fn clock_starts_at_zero_and_does_not_underflow() {
        let mut c = PhaseClock::new(2.0, 0.01).unwrap();
        assert_eq!(c.tick(), 0.0);
        assert!((c.time() - training_time(1, 2.0, 0.01, 1.0)).abs() < 1e-15);
        for _ in 0..100_000 {
            c.advance();
        }
        assert!(c.time().is_finite());
        let before = c.time();
        c.advance_at(0.0);
        assert_eq!(c.time(), before);
    }

    #[test]
    fn bad_rates_are_errors() {
        assert!(PhaseClock::new(0.0, 0.01).is_err());
        assert!(PhaseClock::new(2.0, 0.5).is_err());
        assert!(PhaseClock::new(f64::NAN, 0.01).is_err());
    }
}
