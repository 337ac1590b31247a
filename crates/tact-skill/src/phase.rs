//! The canonical system ṡ = −α s and the phase time t = −ln(s)/α (paper II.A, docs/method.md §1).
//!
//! **Training.** s_0 = 1 and s_n = s_{n−1}(1 − α dt), and the n-th sample (n = 1..T, 1-based) gets the phase
//! time t_n = −ln(s_n)/α, so t_1 ≈ dt (this is what the authors' code does). The product is evaluated in log
//! space, ln s_n = n·ln(1 − α dt), which equals the product to round-off and never underflows (the product
//! reaches 0 after about 37 000 samples at α dt = 0.02, which would make t infinite). A demonstration of T_m
//! samples among demonstrations of mean length T̄ has its phase times rescaled linearly by T̄/T_m, so that its
//! duration equals the mean duration (the factor is exactly 1 when all lengths are equal).
//!
//! **One clock.** The training phase time is linear in the sample index: the 1-based n-th sample gets
//! t_n = c·n·dt, that is the 0-based sample j, recorded j·dt after the start, gets c·(j + 1)·dt (the first
//! sample, recorded at 0, has c·dt, not 0; before the rescaling by T̄/T_m), with c = −ln(1 − α dt)/(α dt)
//! ([`time_scale`], 1.0101 at α = 2/s and dt = 10 ms): phase time runs c times faster than the demonstrations'
//! own time. Every clock that reads the skill (reproduction here, the controllers' risk-modulated clock in
//! tact-risk) therefore advances its phase time by c per second, so that an undisturbed movement reaches the
//! last sample's phase time c·T̄·dt after T̄·dt at any control rate and any demonstration period.
//!
//! **Reproduction.** [`PhaseClock`]: the phase time of a step is read before it is advanced, so the 0-based step
//! k, at k·dt, reads c·k·dt: the first step has t = 0, and at the demonstrations' period step k reads the phase
//! time that training gave the 0-based sample k − 1 (the reproduction runs one period behind the samples in
//! phase). With a varying rate α (the risk-modulated α = (1 − r) α_max of docs/method.md §2) the phase time
//! advances by α/α_ref of a step, α_ref = α_max, so the movement's clock runs at α/α_max of its undisturbed rate.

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
    // A subnormal α (5e-324) times dt is 0, and the clock's rate ln(1 − α dt)/(α dt) is 0/0.
    if !(alpha * dt).is_normal() {
        return Err(SkillError::InvalidParameter {
            name: "alpha",
            value: alpha,
            reason: "alpha·dt underflows to 0 or a subnormal number",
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

/// The training clock's phase time per second of demonstration, c = −ln(1 − α dt)/(α dt) (≈ 1 + α dt/2:
/// 1.0101 at α = 2/s, dt = 10 ms). Training gives the 1-based n-th sample the phase time t_n = c·n·dt (the
/// 0-based sample j, recorded j·dt after the start, c·(j + 1)·dt), so a clock that is to describe the
/// demonstrations' own time must advance its phase time by c per second, at any step: this is how
/// [`PhaseClock::for_training`] and the controllers' clocks tick.
#[inline]
pub fn time_scale(alpha: f64, dt: f64) -> f64 {
    -log_decay(alpha, dt) / (alpha * dt)
}

/// The reproduction clock: the phase time t starts at 0 and advances by a fixed `step` per call, scaled by
/// α/α_ref when the rate α varies. Built with [`PhaseClock::for_training`] the step is c·dt (c of
/// [`time_scale`] for the training's α and period), so t describes the demonstrations' time at any
/// reproduction step dt; at the demonstrations' own period it is the authors' s ← s(1 − α dt),
/// t = −ln(s)/α. Copy, no allocation: meant for the control loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseClock {
    steps: f64,
    alpha_ref: f64,
    step: f64,
}

impl PhaseClock {
    /// The authors' discrete canonical system at its own step: s ← s(1 − α_ref dt), t = −ln(s)/α_ref, so the
    /// phase time advances by −ln(1 − α_ref dt)/α_ref per step.
    pub fn new(alpha_ref: f64, dt: f64) -> Result<Self> {
        check_rate(alpha_ref, dt)?;
        Ok(PhaseClock {
            steps: 0.0,
            alpha_ref,
            step: -log_decay(alpha_ref, dt) / alpha_ref,
        })
    }

    /// A clock of step `dt` on the time of demonstrations trained with rate `alpha` at period `training_dt`:
    /// the phase time advances by c·dt per step, c = [`time_scale`]`(alpha, training_dt)`.
    pub fn for_training(alpha: f64, training_dt: f64, dt: f64) -> Result<Self> {
        check_rate(alpha, training_dt)?;
        check_rate(alpha, dt)?;
        Ok(PhaseClock {
            steps: 0.0,
            alpha_ref: alpha,
            step: time_scale(alpha, training_dt) * dt,
        })
    }

    /// The current phase time t.
    #[inline]
    pub fn time(&self) -> f64 {
        self.steps * self.step
    }

    /// The current s = exp(−α_ref t).
    #[inline]
    pub fn s(&self) -> f64 {
        (-self.alpha_ref * self.time()).exp()
    }

    /// Advances by one step at the reference rate.
    #[inline]
    pub fn advance(&mut self) {
        self.steps += 1.0;
    }

    /// Advances by one step at rate `alpha`: the phase time moves by α/α_ref of a step (α clamped to
    /// [0, α_ref]; NaN and α = 0 stop the clock).
    #[inline]
    pub fn advance_at(&mut self, alpha: f64) {
        let a = if alpha.is_nan() {
            0.0
        } else {
            alpha.clamp(0.0, self.alpha_ref)
        };
        self.steps += a / self.alpha_ref;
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
        assert!((c.time() - training_time(100_001, 2.0, 0.01, 1.0)).abs() < 1e-9);
        assert!(c.time().is_finite());
        let before = c.time();
        c.advance_at(0.0);
        assert_eq!(c.time(), before);
    }

    #[test]
    fn a_training_clock_keeps_the_demonstrations_time_at_any_step() {
        let c = time_scale(2.0, 0.01);
        assert!((c - 1.010_135_365_875_92).abs() < 1e-12, "{c}");
        for dt in [0.01, 0.002, 0.001, 0.0005] {
            let mut clock = PhaseClock::for_training(2.0, 0.01, dt).unwrap();
            let steps = (3.0 / dt).round() as usize;
            for _ in 0..steps {
                clock.advance();
            }
            // 3 s of real time is the phase time of the sample 3 s after the start.
            let t = training_time(300, 2.0, 0.01, 1.0);
            assert!(
                (clock.time() - t).abs() < 1e-9 * t,
                "dt {dt}: {} vs {t}",
                clock.time()
            );
        }
        let mut half = PhaseClock::for_training(2.0, 0.01, 0.001).unwrap();
        half.advance_at(1.0);
        assert!((half.time() - 0.5 * c * 0.001).abs() < 1e-15);
    }

    #[test]
    fn bad_rates_are_errors() {
        assert!(PhaseClock::new(0.0, 0.01).is_err());
        assert!(PhaseClock::new(2.0, 0.5).is_err());
        assert!(PhaseClock::new(f64::NAN, 0.01).is_err());
    }
}
