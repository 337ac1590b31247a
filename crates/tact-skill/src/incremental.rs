//! Incremental learning: demonstrations added one at a time (the paper's "either incrementally or in a batch
//! mode").
//!
//! # What is kept, and why
//! The time basis depends on the mean length T̄ of ALL demonstrations (centres linspace(0, T̄·dt, K), variance
//! 0.08·T̄·dt/K) and each demonstration's phase times are rescaled by T̄/T_m, so adding a demonstration of a new
//! length changes H for every sample already seen. Sufficient statistics of a fixed basis (HᵀH, HᵀY, or a
//! running QR factor of [H Y]) would therefore be wrong as soon as T̄ changes. The learner keeps, per
//! demonstration, what does not depend on the others: the regression target Y (N×D, computed once on
//! [`IncrementalLearner::add`] from x, ẋ, ẍ with κ^P and κ^V), the orientations, the start point, the length
//! and dt; [`IncrementalLearner::model`] rebuilds the basis from the current T̄ and runs the same streaming
//! least squares as batch learning. Memory O(N·D); each `model()` costs O(N(K + D)²), as batch learning does.
//! After the last demonstration the model equals the batch model (bit for bit when added in the same order;
//! to round-off in another order).
//!
//! `add` checks each demonstration on arrival (dimension and orientation columns as the first one, K ≤ its
//! samples), so a bad one is refused with its file and line and the learner stays usable.

use crate::demonstration::Demonstration;
use crate::error::Result;
use crate::learn::{Prepared, check, fit, prepare};
use crate::model::SkillModel;
use crate::params::LearnParams;

/// Learns from demonstrations added one at a time.
#[derive(Debug, Clone)]
pub struct IncrementalLearner {
    params: LearnParams,
    demos: Vec<Prepared>,
}

impl IncrementalLearner {
    /// An empty learner with the given parameters.
    pub fn new(params: LearnParams) -> Result<Self> {
        params.validate()?;
        Ok(IncrementalLearner {
            params,
            demos: Vec::new(),
        })
    }

    /// Adds one demonstration (refused, with its file and line, if it does not fit the ones already added).
    pub fn add(&mut self, demo: &Demonstration) -> Result<()> {
        let p = prepare(demo, &self.params);
        check(&p, &self.params, self.demos.first())?;
        self.demos.push(p);
        Ok(())
    }

    /// The number of demonstrations added.
    pub fn len(&self) -> usize {
        self.demos.len()
    }

    /// True before the first demonstration.
    pub fn is_empty(&self) -> bool {
        self.demos.is_empty()
    }

    /// The parameters.
    pub fn params(&self) -> &LearnParams {
        &self.params
    }

    /// The model of the demonstrations added so far.
    pub fn model(&self) -> Result<SkillModel> {
        fit(&self.demos, &self.params)
    }
}
