//! A skill with one constant stiffness: the `impedance` baseline, the same task controller without the
//! stiffness learning (docs/method.md §1.6). Only K_i^P changes; the attractors, the covariances and the
//! time basis stay the learned ones, so the movement's path and timing are the same.
use crate::error::{Result, SkillError};
use crate::model::SkillModel;

impl SkillModel {
    /// This skill with K_i^P = κ I in every state, κ = `stiffness` (finite, > 0) \[s⁻²\].
    ///
    /// ```
    /// use tact_skill::{LearnParams, learn, synthetic};
    /// let demos = synthetic::generate(tact_skill::Task::Tray, 3, 1).unwrap();
    /// let skill = learn(&demos, &LearnParams::with_states(6)).unwrap();
    /// let mean = 0.5 * (skill.params().kp_min + skill.params().kp_max);
    /// let impedance = skill.with_uniform_stiffness(mean).unwrap();
    /// assert_eq!(impedance.state_stiffness(2), &[mean, 0.0, 0.0, 0.0, mean, 0.0, 0.0, 0.0, mean]);
    /// assert_eq!(impedance.attractor(2), skill.attractor(2));
    /// ```
    pub fn with_uniform_stiffness(&self, stiffness: f64) -> Result<SkillModel> {
        if !(stiffness.is_finite() && stiffness > 0.0) {
            return Err(SkillError::InvalidParameter {
                name: "stiffness",
                value: stiffness,
                reason: "a constant stiffness must be finite and > 0",
            });
        }
        let dim = self.dim;
        let mut out = self.clone();
        for state in out.stiffness.chunks_exact_mut(dim * dim) {
            state.fill(0.0);
            for d in 0..dim {
                state[d * dim + d] = stiffness;
            }
        }
        Ok(out)
    }

    /// The mean of the learned stiffness range, (κ_min + κ_max)/2: the `impedance` baseline's default.
    pub fn mean_stiffness(&self) -> f64 {
        0.5 * (self.params.kp_min + self.params.kp_max)
    }
}

#[cfg(test)]
mod tests {
    use crate::{LearnParams, Task, learn, synthetic};

    #[test]
    fn refuses_a_stiffness_that_is_not_positive() {
        let demos = synthetic::generate(Task::Tray, 2, 1).unwrap();
        let skill = learn(&demos, &LearnParams::with_states(4)).unwrap();
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(skill.with_uniform_stiffness(bad).is_err(), "{bad}");
        }
        let k = skill
            .with_uniform_stiffness(skill.mean_stiffness())
            .unwrap();
        let mut out = [0.0; 9];
        k.stiffness_at(1.234, &mut out).unwrap();
        assert!(
            (out[0] - 150.0).abs() < 1e-9 && out[1].abs() < 1e-12,
            "{out:?}"
        );
    }
}
