//! Task quality (docs/method.md §6.6): whether a run stayed within what the task allows, as opposed to how
//! far it moved. Two families of measures:
//!
//! - the deviation in the demonstrations' own units (SPEC.md §2): each cycle, the Mahalanobis distance
//!   d_M = √(eᵀ (Σ̂(t) + ρI)⁻¹ e) of e = x − x_ref(t), the controlled point's offset from the undisturbed
//!   run's point at the same phase time t, under the learned covariance Σ̂(t) = Σ_i h_i(t) Σ_i^x
//!   regularised by the ρ the learning added (`SkillModel::absolute_reg`);
//! - the task's own success criteria ([`TaskCriteria`]): the tray kept level and delivered, the iron kept
//!   on the table and on the napkin and brought to its end.
//!
//! A run succeeds only if its task's criteria hold; one that leaves the task fails whatever its deviation.
use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};
use tact_skill::{SkillModel, Task};

use crate::scene::SceneSpec;

/// The undisturbed run a disturbed one is measured against: its controlled point at each control cycle and
/// the phase time of each of those points (non-decreasing: the phase rate is never negative).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ReferencePath<'a> {
    pub points: &'a [Vector3<f64>],
    /// One per point; empty when only the points are known (then no Mahalanobis distance is measured).
    pub phase_times: &'a [f64],
}

impl<'a> ReferencePath<'a> {
    /// Points with their phase times.
    pub fn new(points: &'a [Vector3<f64>], phase_times: &'a [f64]) -> Self {
        Self {
            points,
            phase_times,
        }
    }

    /// Points only, with no phase times: the deviation is measured, the Mahalanobis distance is not.
    pub fn points_only(points: &'a [Vector3<f64>]) -> Self {
        Self {
            points,
            phase_times: &[],
        }
    }

    /// No path at all (the undisturbed run itself).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Whether every point has its phase time.
    pub fn has_phase_times(&self) -> bool {
        !self.points.is_empty() && self.phase_times.len() == self.points.len()
    }
}

/// χ²₃ at 0.95: a 3-D Gaussian puts 95 % of its mass within this squared Mahalanobis distance
/// (`scipy.stats.chi2.ppf(0.95, 3)` = 7.814727903251178).
pub const CHI2_3_95: f64 = 7.814_727_903_251_178;

/// The success criteria of a task, judged on the simulated run. The numbers are set from what the task
/// means, before any run was measured against them (docs/method.md §6.6 gives the reasons).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "task", rename_all = "kebab-case")]
pub enum TaskCriteria {
    /// Carry the tray level and put it down where the demonstrations did.
    Tray {
        /// Largest angle of the tray's normal from the vertical \[deg\].
        max_tilt_deg: f64,
        /// Largest distance of the tray's centre from the last attractor μ_K at the end \[m\].
        max_final_error_m: f64,
    },
    /// Iron the napkin: the sole on the table, over the napkin, to the stroke's end.
    Ironing {
        /// The sole is in contact while its centre is at most this far above the table top \[m\].
        contact_tolerance_m: f64,
        /// The smallest fraction of the movement (its cycles until completion) in contact.
        min_contact_fraction: f64,
        /// Largest distance of the sole's centre outside the napkin's area, in the table plane \[m\].
        max_off_napkin_m: f64,
        /// Largest distance of the sole from the last attractor at the end \[m\].
        max_final_error_m: f64,
        /// The table top's height \[m\].
        table_top_z: f64,
        /// The napkin's centre (x, y) and half extents \[m\].
        napkin_centre: [f64; 2],
        napkin_half_extents: [f64; 2],
    },
}

/// Largest tilt of a carried tray \[deg\]: a cup 8 cm wide filled to 7 mm under its rim spills at
/// atan(0.7/4) = 10°.
pub const TRAY_MAX_TILT_DEG: f64 = 10.0;
/// Largest final error of either task \[m\]: the claims' 2 cm.
pub const MAX_FINAL_ERROR_M: f64 = 0.02;
/// The iron is in contact within 5 mm of the table (the napkin is 1 mm thick; a sole 5 mm up no longer
/// presses the cloth).
pub const IRON_CONTACT_TOLERANCE_M: f64 = 0.005;
/// The iron must be in contact for 90 % of the movement.
pub const IRON_MIN_CONTACT_FRACTION: f64 = 0.9;

impl TaskCriteria {
    /// The defaults of `task` in `scene` (the table and napkin where the scene puts them).
    pub fn for_task(task: Task, scene: &SceneSpec) -> Self {
        match task {
            Task::Tray => Self::Tray {
                max_tilt_deg: TRAY_MAX_TILT_DEG,
                max_final_error_m: MAX_FINAL_ERROR_M,
            },
            Task::Ironing => Self::Ironing {
                contact_tolerance_m: IRON_CONTACT_TOLERANCE_M,
                min_contact_fraction: IRON_MIN_CONTACT_FRACTION,
                max_off_napkin_m: 0.0,
                max_final_error_m: MAX_FINAL_ERROR_M,
                table_top_z: scene.table_centre[2],
                napkin_centre: [scene.table_centre[0], scene.table_centre[1]],
                napkin_half_extents: crate::scene::NAPKIN_HALF_EXTENTS,
            },
        }
    }
}

/// The task-quality measures of a run, as `metrics.json` carries them (docs/method.md §6.6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct TaskQuality {
    /// Largest Mahalanobis distance d_M from the undisturbed run at the same phase time (dimensionless:
    /// the demonstrations' own standard deviations); 0 for the undisturbed run, `None` when the reference
    /// carried no phase times.
    pub mahalanobis_max: Option<f64>,
    /// ∫ d_M dt over the run \[s\].
    pub mahalanobis_integral_s: Option<f64>,
    /// Fraction of the run's cycles outside the 95 % envelope (d_M² > χ²₃(0.95) = 7.81).
    pub outside_envelope_fraction: Option<f64>,
    /// Tray: the largest angle of the tray's normal from the vertical \[deg\].
    pub tray_max_tilt_deg: Option<f64>,
    /// Ironing: the fraction of the movement's cycles with the sole in contact.
    pub iron_contact_fraction: Option<f64>,
    /// Ironing: the sole's largest height above the table top over the movement \[m\].
    pub iron_max_lift_m: Option<f64>,
    /// Ironing: the largest distance of the sole's centre outside the napkin's area \[m\] (0: always on it).
    pub iron_off_napkin_m: Option<f64>,
    /// Whether every criterion of the task held (and the movement completed).
    pub task_success: bool,
    /// The criteria that failed, by name (`completion`, `final_error`, `tilt`, `contact`, `napkin`).
    pub task_failures: Vec<String>,
}

/// Accumulates [`TaskQuality`] cycle by cycle, borrowing the reference it measures from. Never allocates.
#[derive(Debug)]
pub struct QualityRecorder<'a> {
    criteria: TaskCriteria,
    /// The reference, when it carries its phase times.
    reference: Option<ReferencePath<'a>>,
    /// No reference at all: this run is the undisturbed one, its own reference (d_M = 0).
    undisturbed: bool,
    cursor: usize,
    reg: f64,
    mahalanobis_max: f64,
    mahalanobis_integral: f64,
    outside: u64,
    cycles: u64,
    movement_cycles: u64,
    max_tilt: f64,
    contact_cycles: u64,
    max_lift: f64,
    off_napkin: f64,
    covariance: [f64; 9],
}

impl<'a> QualityRecorder<'a> {
    /// A recorder judging against `criteria`, measuring the Mahalanobis distance from `reference` (if it
    /// carries phase times) under the covariance of `skill`.
    pub fn new(criteria: TaskCriteria, skill: &SkillModel, reference: ReferencePath<'a>) -> Self {
        let reg = skill.absolute_reg();
        Self {
            criteria,
            reference: reference.has_phase_times().then_some(reference),
            undisturbed: reference.is_empty(),
            cursor: 0,
            // A hand-built model records no ρ: then none is added (the learned Σ_i^x alone).
            reg: if reg.is_finite() && reg > 0.0 {
                reg
            } else {
                0.0
            },
            mahalanobis_max: 0.0,
            mahalanobis_integral: 0.0,
            outside: 0,
            cycles: 0,
            movement_cycles: 0,
            max_tilt: 0.0,
            contact_cycles: 0,
            max_lift: f64::NEG_INFINITY,
            off_napkin: 0.0,
            covariance: [0.0; 9],
        }
    }

    /// The reference's point at phase time `phase` (linear between its cycles; its last point past its end).
    fn reference_at(&mut self, phase: f64) -> Option<Vector3<f64>> {
        let ReferencePath {
            points,
            phase_times: times,
        } = self.reference?;
        let last = points.len() - 1;
        // The phase time never decreases, so the cursor only moves forward.
        while self.cursor < last && times[self.cursor + 1] <= phase {
            self.cursor += 1;
        }
        let i = self.cursor;
        if i == last || phase <= times[i] {
            return Some(points[i]);
        }
        let span = times[i + 1] - times[i];
        let w = if span > 0.0 {
            ((phase - times[i]) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        Some(points[i] + (points[i + 1] - points[i]) * w)
    }

    /// One cycle: the controlled point `tool` at `phase` (the controller's phase time) with the tool link's
    /// rotation `tool_rotation`; `moving` is true until the movement completed.
    pub fn record(
        &mut self,
        skill: &SkillModel,
        dt: f64,
        phase: f64,
        tool: &Vector3<f64>,
        tool_rotation: &Rotation3<f64>,
        moving: bool,
    ) {
        self.cycles += 1;
        if let Some(reference) = self.reference_at(phase) {
            let d = self.mahalanobis(skill, phase, &(tool - reference));
            self.mahalanobis_max = self.mahalanobis_max.max(d);
            self.mahalanobis_integral += d * dt;
            if d * d > CHI2_3_95 {
                self.outside += 1;
            }
        }
        if moving {
            self.movement_cycles += 1;
        }
        match self.criteria {
            TaskCriteria::Tray { .. } => {
                let normal = tool_rotation * Vector3::z();
                let tilt = normal.z.abs().clamp(0.0, 1.0).acos().to_degrees();
                self.max_tilt = self.max_tilt.max(tilt);
            }
            TaskCriteria::Ironing {
                contact_tolerance_m,
                table_top_z,
                napkin_centre,
                napkin_half_extents,
                ..
            } => {
                if moving {
                    let lift = tool.z - table_top_z;
                    self.max_lift = self.max_lift.max(lift);
                    if lift <= contact_tolerance_m {
                        self.contact_cycles += 1;
                    }
                }
                let outside = |v: f64, c: f64, h: f64| ((v - c).abs() - h).max(0.0);
                let dx = outside(tool.x, napkin_centre[0], napkin_half_extents[0]);
                let dy = outside(tool.y, napkin_centre[1], napkin_half_extents[1]);
                self.off_napkin = self.off_napkin.max(dx.hypot(dy));
            }
        }
    }

    /// √(eᵀ (Σ̂(t) + ρI)⁻¹ e); a covariance that cannot be factored (a hand-built degenerate model) gives
    /// the distance under its diagonal's largest entry, never NaN.
    fn mahalanobis(&mut self, skill: &SkillModel, phase: f64, e: &Vector3<f64>) -> f64 {
        if skill.dim() != 3 || skill.covariance_at(phase, &mut self.covariance).is_err() {
            return 0.0;
        }
        let sigma = Matrix3::from_row_slice(&self.covariance) + Matrix3::identity() * self.reg;
        match sigma.cholesky() {
            Some(c) => e.dot(&c.solve(e)).max(0.0).sqrt(),
            None => {
                let scale = sigma.diagonal().max();
                if scale > 0.0 {
                    e.norm() / scale.sqrt()
                } else {
                    0.0
                }
            }
        }
    }

    /// The measures, given whether and where the movement ended: `completed` and its `final_error` \[m\].
    pub fn finish(self, completed: bool, final_error: f64) -> TaskQuality {
        let measured = self.reference.is_some() || self.undisturbed;
        let cycles = self.cycles.max(1) as f64;
        let mut failures = Vec::new();
        if !completed {
            failures.push("completion".to_string());
        }
        let mut q = TaskQuality {
            mahalanobis_max: measured.then_some(self.mahalanobis_max),
            mahalanobis_integral_s: measured.then_some(self.mahalanobis_integral),
            outside_envelope_fraction: measured.then_some(self.outside as f64 / cycles),
            ..TaskQuality::default()
        };
        match self.criteria {
            TaskCriteria::Tray {
                max_tilt_deg,
                max_final_error_m,
            } => {
                q.tray_max_tilt_deg = Some(self.max_tilt);
                if final_error > max_final_error_m {
                    failures.push("final_error".to_string());
                }
                if self.max_tilt > max_tilt_deg {
                    failures.push("tilt".to_string());
                }
            }
            TaskCriteria::Ironing {
                min_contact_fraction,
                max_off_napkin_m,
                max_final_error_m,
                ..
            } => {
                let fraction = self.contact_cycles as f64 / self.movement_cycles.max(1) as f64;
                q.iron_contact_fraction = Some(fraction);
                q.iron_max_lift_m = Some(if self.max_lift.is_finite() {
                    self.max_lift
                } else {
                    0.0
                });
                q.iron_off_napkin_m = Some(self.off_napkin);
                if final_error > max_final_error_m {
                    failures.push("final_error".to_string());
                }
                if fraction < min_contact_fraction {
                    failures.push("contact".to_string());
                }
                if self.off_napkin > max_off_napkin_m {
                    failures.push("napkin".to_string());
                }
            }
        }
        q.task_success = failures.is_empty();
        q.task_failures = failures;
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// χ²₃(0.95) from its closed form: P(χ²₃ ≤ x) = erf(√(x/2)) − √(2x/π) e^{−x/2}.
    #[test]
    fn chi2_quantile_is_the_95th_percentile() {
        let x = CHI2_3_95;
        let p = erf((x / 2.0).sqrt()) - (2.0 * x / std::f64::consts::PI).sqrt() * (-x / 2.0).exp();
        assert!((p - 0.95).abs() < 1e-9, "{p}");
    }

    /// erf by its Taylor series (converges everywhere; enough terms for |x| < 3).
    fn erf(x: f64) -> f64 {
        let mut term = x;
        let mut sum = x;
        for n in 1..200 {
            term *= -x * x / n as f64;
            sum += term / (2 * n + 1) as f64;
        }
        sum * 2.0 / std::f64::consts::PI.sqrt()
    }
}
