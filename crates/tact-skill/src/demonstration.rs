//! One demonstration: T samples of the end-effector position x ∈ R^D (D = 2 or 3) at a sample period dt,
//! optionally with velocities ẋ, accelerations ẍ and the tool orientation (unit quaternion w, x, y, z).

use crate::derivatives::gradient;
use crate::error::{Origin, Result, SkillError};

/// One demonstration. Series are row-major T×D (`position[n*D + d]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// The demo's label (the `demo` column of a CSV file).
    pub label: String,
    /// Where it came from, for error messages.
    pub origin: Origin,
    dim: usize,
    dt: f64,
    position: Vec<f64>,
    velocity: Option<Vec<f64>>,
    acceleration: Option<Vec<f64>>,
    orientation: Option<Vec<[f64; 4]>>,
}

impl Demonstration {
    /// A demonstration from positions only (T×D row-major), at period `dt`.
    pub fn new(label: impl Into<String>, dim: usize, dt: f64, position: Vec<f64>) -> Result<Self> {
        Self::with_origin(label, Origin::memory(), dim, dt, position)
    }

    /// As [`Demonstration::new`], recording where the data came from.
    pub fn with_origin(
        label: impl Into<String>,
        origin: Origin,
        dim: usize,
        dt: f64,
        position: Vec<f64>,
    ) -> Result<Self> {
        let label = label.into();
        if !(dim == 2 || dim == 3) {
            return Err(SkillError::DimensionMismatch {
                file: origin.file,
                line: origin.line,
                demo: label,
                expected: 3,
                found: dim,
            });
        }
        if !position.len().is_multiple_of(dim) {
            return Err(SkillError::DimensionMismatch {
                file: origin.file,
                line: origin.line,
                demo: label,
                expected: dim,
                found: position.len() % dim,
            });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SkillError::InvalidParameter {
                name: "dt",
                value: dt,
                reason: "the sample period must be positive and finite",
            });
        }
        let d = Demonstration {
            label,
            origin,
            dim,
            dt,
            position,
            velocity: None,
            acceleration: None,
            orientation: None,
        };
        if d.samples() < 2 {
            return Err(SkillError::SingleSample {
                file: d.origin.file,
                line: d.origin.line,
                demo: d.label,
            });
        }
        d.check_finite(&d.position, "x")?;
        Ok(d)
    }

    fn check_finite(&self, series: &[f64], column: &str) -> Result<()> {
        if let Some(k) = series.iter().position(|v| !v.is_finite()) {
            let line = if self.origin.line > 0 {
                self.origin.line + k / self.dim
            } else {
                0
            };
            return Err(SkillError::NonFinite {
                file: self.origin.file.clone(),
                line,
                column: format!("{column}[{}]", k % self.dim),
                position: 0,
                value: series[k],
            });
        }
        Ok(())
    }

    fn check_len(&self, len: usize, what: &str) -> Result<()> {
        if len != self.position.len() {
            return Err(SkillError::DimensionMismatch {
                file: self.origin.file.clone(),
                line: self.origin.line,
                demo: format!("{} ({what})", self.label),
                expected: self.position.len(),
                found: len,
            });
        }
        Ok(())
    }

    /// Adds recorded velocities (T×D).
    pub fn with_velocity(mut self, velocity: Vec<f64>) -> Result<Self> {
        self.check_len(velocity.len(), "velocity")?;
        self.check_finite(&velocity, "v")?;
        self.velocity = Some(velocity);
        Ok(self)
    }

    /// Adds recorded accelerations (T×D).
    pub fn with_acceleration(mut self, acceleration: Vec<f64>) -> Result<Self> {
        self.check_len(acceleration.len(), "acceleration")?;
        self.check_finite(&acceleration, "a")?;
        self.acceleration = Some(acceleration);
        Ok(self)
    }

    /// Adds the tool orientation per sample as quaternions (w, x, y, z). Each must be within 0.01 of unit norm;
    /// it is normalised.
    pub fn with_orientation(mut self, orientation: Vec<[f64; 4]>) -> Result<Self> {
        if orientation.len() != self.samples() {
            return Err(SkillError::OrientationMismatch {
                file: self.origin.file.clone(),
                line: self.origin.line,
                demo: self.label.clone(),
                reason: format!(
                    "has {} orientations for {} samples",
                    orientation.len(),
                    self.samples()
                ),
            });
        }
        let mut out = Vec::with_capacity(orientation.len());
        for (n, q) in orientation.into_iter().enumerate() {
            let line = if self.origin.line > 0 {
                self.origin.line + n
            } else {
                0
            };
            if let Some(c) = q.iter().position(|v| !v.is_finite()) {
                return Err(SkillError::NonFinite {
                    file: self.origin.file.clone(),
                    line,
                    column: ["qw", "qx", "qy", "qz"][c].to_string(),
                    position: 0,
                    value: q[c],
                });
            }
            let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 0.01 {
                return Err(SkillError::NotUnitQuaternion {
                    file: self.origin.file.clone(),
                    line,
                    norm,
                });
            }
            out.push(q.map(|v| v / norm));
        }
        self.orientation = Some(out);
        Ok(self)
    }

    /// The dimension D.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The number of samples T.
    pub fn samples(&self) -> usize {
        self.position.len() / self.dim
    }

    /// The sample period dt.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The positions (T×D row-major).
    pub fn position(&self) -> &[f64] {
        &self.position
    }

    /// The recorded velocities, if any.
    pub fn recorded_velocity(&self) -> Option<&[f64]> {
        self.velocity.as_deref()
    }

    /// The recorded accelerations, if any.
    pub fn recorded_acceleration(&self) -> Option<&[f64]> {
        self.acceleration.as_deref()
    }

    /// The orientations, if any.
    pub fn orientation(&self) -> Option<&[[f64; 4]]> {
        self.orientation.as_deref()
    }

    /// The velocities: recorded, or the gradient of the positions.
    pub fn velocity(&self) -> Vec<f64> {
        match &self.velocity {
            Some(v) => v.clone(),
            None => gradient(&self.position, self.dim, self.dt),
        }
    }

    /// The accelerations: recorded, or the gradient of [`Demonstration::velocity`].
    pub fn acceleration(&self) -> Vec<f64> {
        match &self.acceleration {
            Some(a) => a.clone(),
            None => gradient(&self.velocity(), self.dim, self.dt),
        }
    }
}
