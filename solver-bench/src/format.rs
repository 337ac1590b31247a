//! The recording format (`tact-solver-bench/2`): one JSON document per simulated run. See
//! `solver-bench/README.md` for the layout with every field; this module is its definition.
//!
//! Numbers are JSON numbers written with the shortest representation that reads back to the same
//! `f64` (the bench parses them back exactly), except in the fields of [`Ext`] type (limits of the
//! QP problem), which may be infinite and then hold the strings `"inf"` or `"-inf"`. OSQP's lower
//! bounds `l` write −∞ as −1e30 (OSQP's `OSQP_INFTY`).
use std::path::Path;

use anyhow::Context;
use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tact_qp::{ClarabelProblem, Cone, Csc, ExportedQp};
use tact_risk::{HeadPose, HeadSample};

/// The format's name and version, the document's `format` field.
pub const FORMAT: &str = "tact-solver-bench/2";

/// −∞ in OSQP's bounds.
pub const OSQP_INFTY: f64 = 1e30;

/// A number that may be ±∞ (written as `"inf"` / `"-inf"`) or NaN (`"nan"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ext(pub f64);

impl Serialize for Ext {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let v = self.0;
        if v.is_finite() {
            s.serialize_f64(v)
        } else if v == f64::INFINITY {
            s.serialize_str("inf")
        } else if v == f64::NEG_INFINITY {
            s.serialize_str("-inf")
        } else {
            s.serialize_str("nan")
        }
    }
}

impl<'de> Deserialize<'de> for Ext {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Repr {
            Num(f64),
            Str(String),
        }
        match Repr::deserialize(d)? {
            Repr::Num(v) => Ok(Ext(v)),
            Repr::Str(s) => match s.as_str() {
                "inf" => Ok(Ext(f64::INFINITY)),
                "-inf" => Ok(Ext(f64::NEG_INFINITY)),
                "nan" => Ok(Ext(f64::NAN)),
                other => Err(serde::de::Error::custom(format!(
                    "expected a number, \"inf\", \"-inf\" or \"nan\", got \"{other}\""
                ))),
            },
        }
    }
}

fn ext(v: &DVector<f64>) -> Vec<Ext> {
    v.iter().map(|&x| Ext(x)).collect()
}

fn unext(v: &[Ext]) -> DVector<f64> {
    DVector::from_iterator(v.len(), v.iter().map(|x| x.0))
}

/// A dense matrix as rows.
fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

fn unrows(r: &[Vec<f64>], ncols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r.len(), ncols, |i, j| r[i][j])
}

fn vecf(v: &DVector<f64>) -> Vec<f64> {
    v.as_slice().to_vec()
}

/// How the run was made: enough to rebuild its task and controllers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// The recording's name (also its file stem), e.g. `tray-early-inattentive`.
    pub name: String,
    /// `tray` or `ironing`.
    pub task: String,
    /// The scenario's name, e.g. `early-inattentive` or `push`.
    pub scenario: String,
    /// tact-sim's scenario with its parameters (its serde form).
    pub scenario_parameters: serde_json::Value,
    /// The closed-loop controller: `qp-strict` (mode (b), strict).
    pub controller: String,
    /// Whether mode (b)'s distance barrier was on.
    pub barrier: bool,
    /// Synthetic demonstrations the skill was learned from, and their seed.
    pub demos: usize,
    pub seed: u64,
    /// Seed of the motion capture's jitter.
    pub mocap_seed: u64,
    /// Control period \[s\].
    pub dt: f64,
    /// Nominal duration of the movement \[s\].
    pub duration_s: f64,
    /// Every `qp_stride`-th cycle carries its QPs (`qp_cycles`), and so does every cycle where a
    /// constraint binds (see [`QpCycle::binding`]).
    pub qp_stride: usize,
}

/// A head sample as the controller received it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Head {
    /// Capture time stamp on the controller's clock \[s\].
    pub time: f64,
    /// x_U, world frame \[m\].
    pub position: [f64; 3],
    /// R_U as a unit quaternion (w, x, y, z).
    pub orientation_wxyz: [f64; 4],
}

impl Head {
    pub fn from_sample(s: &HeadSample) -> Self {
        let q = s.orientation.quaternion();
        Self {
            time: s.time,
            position: [s.position.x, s.position.y, s.position.z],
            orientation_wxyz: [q.w, q.i, q.j, q.k],
        }
    }

    /// The sample, bit for bit.
    pub fn sample(&self) -> HeadSample {
        let [w, i, j, k] = self.orientation_wxyz;
        let pose = HeadPose::new(
            Vector3::from(self.position),
            UnitQuaternion::new_unchecked(Quaternion::new(w, i, j, k)),
        );
        HeadSample::new(self.time, pose)
    }
}

/// Which constraints bound the closed-loop torque of a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Active {
    /// Some joint's torque at its effort limit (within 1e-6 of the box half-width).
    pub effort: bool,
    /// Some joint's torque at its torque-rate limit |τ − τ_prev| = Δτ_max.
    pub rate: bool,
    /// Barrier enabled this cycle (a head is known).
    pub barrier_enabled: bool,
    /// Barrier row binding or violated: ḧ + k1 ḣ + k0 h ≤ 1e-3 m/s² at the closed-loop torque.
    pub barrier: bool,
    /// ḧ + k1 ḣ + k0 h at the closed-loop torque [m/s²] (`null` when the barrier is off).
    pub barrier_margin: Option<f64>,
    /// Minimal violation s* of the level-1 rows (0: joint limits and barrier satisfiable).
    pub hard_violation: f64,
    /// Safety level active (r above the activation threshold).
    pub safety: bool,
    /// Clarabel solves in the closed-loop cycle (0: every level took its fast path).
    pub solver_calls: u32,
}

/// One control cycle as the controller saw it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cycle {
    /// Index from 0.
    pub k: usize,
    /// Controller time \[s\].
    pub time: f64,
    /// q \[rad\] and q̇ [rad/s].
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// The head sample that arrived in this cycle, if any.
    pub head: Option<Head>,
    /// The torque the closed loop applied [N·m].
    pub tau: Vec<f64>,
    /// What bound it.
    pub active: Active,
}

/// tact-qp's `QpProblem`, field for field: the constants of every cycle of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QpProblemRecord {
    /// Control period \[s\].
    pub dt: f64,
    pub tau_min: Vec<Ext>,
    pub tau_max: Vec<Ext>,
    /// Torque-rate limit τ̇_max [N·m/s] (Δτ_max = τ̇_max·dt per cycle).
    pub tau_rate_max: Vec<Ext>,
    pub q_min: Vec<Ext>,
    pub q_max: Vec<Ext>,
    pub qdot_max: Vec<Ext>,
    pub barrier_d_min: f64,
    pub barrier_k0: f64,
    pub barrier_k1: f64,
    pub posture_stiffness: Vec<f64>,
    pub posture_damping: Vec<f64>,
}

impl QpProblemRecord {
    pub fn from_problem(p: &tact_qp::QpProblem) -> Self {
        Self {
            dt: p.dt,
            tau_min: ext(&p.tau_min),
            tau_max: ext(&p.tau_max),
            tau_rate_max: ext(&p.tau_rate_max),
            q_min: ext(&p.q_min),
            q_max: ext(&p.q_max),
            qdot_max: ext(&p.qdot_max),
            barrier_d_min: p.barrier.d_min,
            barrier_k0: p.barrier.k0,
            barrier_k1: p.barrier.k1,
            posture_stiffness: vecf(&p.posture.stiffness),
            posture_damping: vecf(&p.posture.damping),
        }
    }

    /// The tact-qp problem for `task_dim` (n is the length of the limits).
    pub fn to_problem(&self, task_dim: usize) -> tact_qp::QpProblem {
        let dv = DVector::from_column_slice;
        let mut p = tact_qp::QpProblem::new(self.tau_min.len(), task_dim);
        p.dt = self.dt;
        p.tau_min = unext(&self.tau_min);
        p.tau_max = unext(&self.tau_max);
        p.tau_rate_max = unext(&self.tau_rate_max);
        p.q_min = unext(&self.q_min);
        p.q_max = unext(&self.q_max);
        p.qdot_max = unext(&self.qdot_max);
        p.barrier.d_min = self.barrier_d_min;
        p.barrier.k0 = self.barrier_k0;
        p.barrier.k1 = self.barrier_k1;
        p.posture.stiffness = dv(&self.posture_stiffness);
        p.posture.damping = dv(&self.posture_damping);
        p
    }
}

/// tact-qp's `CycleInput`, field for field (matrices as rows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QpInput {
    pub mass: Vec<Vec<f64>>,
    pub bias: Vec<f64>,
    pub q: Vec<f64>,
    pub qdot: Vec<f64>,
    pub tau_prev: Vec<f64>,
    pub task_jacobian: Vec<Vec<f64>>,
    pub task_jdot_qdot: Vec<f64>,
    pub task_acc_des: Vec<f64>,
    pub task_weight: Vec<Vec<f64>>,
    pub safety_jacobian: Vec<Vec<f64>>,
    pub safety_jdot_qdot: Vec<f64>,
    pub safety_acc_des: Vec<f64>,
    pub safety_direction: Vec<f64>,
    pub safety_activity: f64,
    pub barrier_enabled: bool,
    pub barrier_distance: f64,
    pub barrier_normal: Vec<f64>,
    pub barrier_head_velocity: Vec<f64>,
    pub posture_q_rest: Vec<f64>,
    pub tau_fallback: Vec<f64>,
}

impl QpInput {
    pub fn from_input(i: &tact_qp::CycleInput) -> Self {
        Self {
            mass: rows(&i.mass),
            bias: vecf(&i.bias),
            q: vecf(&i.q),
            qdot: vecf(&i.qdot),
            tau_prev: vecf(&i.tau_prev),
            task_jacobian: rows(&i.task.jacobian),
            task_jdot_qdot: vecf(&i.task.jdot_qdot),
            task_acc_des: vecf(&i.task.acc_des),
            task_weight: rows(&i.task.weight),
            safety_jacobian: rows(&i.safety.jacobian),
            safety_jdot_qdot: vecf(&i.safety.jdot_qdot),
            safety_acc_des: vecf(&i.safety.acc_des),
            safety_direction: vecf(&i.safety.direction),
            safety_activity: i.safety.activity,
            barrier_enabled: i.barrier.enabled,
            barrier_distance: i.barrier.distance,
            barrier_normal: vecf(&i.barrier.normal),
            barrier_head_velocity: vecf(&i.barrier.head_velocity),
            posture_q_rest: vecf(&i.posture.q_rest),
            tau_fallback: vecf(&i.tau_fallback),
        }
    }

    /// Writes this input into `out` (made by `CycleInput::new(n, task_dim)`).
    pub fn write_into(&self, out: &mut tact_qp::CycleInput) {
        let n = self.q.len();
        let dv = DVector::from_column_slice;
        out.mass = unrows(&self.mass, n);
        out.bias = dv(&self.bias);
        out.q = dv(&self.q);
        out.qdot = dv(&self.qdot);
        out.tau_prev = dv(&self.tau_prev);
        out.task.jacobian = unrows(&self.task_jacobian, n);
        out.task.jdot_qdot = dv(&self.task_jdot_qdot);
        out.task.acc_des = dv(&self.task_acc_des);
        out.task.weight = unrows(&self.task_weight, self.task_acc_des.len());
        out.safety.jacobian = unrows(&self.safety_jacobian, n);
        out.safety.jdot_qdot = dv(&self.safety_jdot_qdot);
        out.safety.acc_des = dv(&self.safety_acc_des);
        out.safety.direction = dv(&self.safety_direction);
        out.safety.activity = self.safety_activity;
        out.barrier.enabled = self.barrier_enabled;
        out.barrier.distance = self.barrier_distance;
        out.barrier.normal = dv(&self.barrier_normal);
        out.barrier.head_velocity = dv(&self.barrier_head_velocity);
        out.posture.q_rest = dv(&self.posture_q_rest);
        out.tau_fallback = dv(&self.tau_fallback);
    }

    /// A new tact-qp input holding this one.
    pub fn to_input(&self) -> tact_qp::CycleInput {
        let mut out = tact_qp::CycleInput::new(self.q.len(), self.task_acc_des.len());
        self.write_into(&mut out);
        out
    }
}

/// A sparse matrix, compressed sparse columns, 0-based.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SparseMatrix {
    pub nrows: usize,
    pub ncols: usize,
    pub colptr: Vec<usize>,
    pub rowval: Vec<usize>,
    pub nzval: Vec<f64>,
}

impl From<&Csc> for SparseMatrix {
    fn from(c: &Csc) -> Self {
        Self {
            nrows: c.nrows,
            ncols: c.ncols,
            colptr: c.colptr.clone(),
            rowval: c.rowval.clone(),
            nzval: c.nzval.clone(),
        }
    }
}

impl SparseMatrix {
    /// y += M x.
    pub fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        for (j, xj) in x.iter().enumerate().take(self.ncols) {
            for k in self.colptr[j]..self.colptr[j + 1] {
                y[self.rowval[k]] += self.nzval[k] * xj;
            }
        }
    }

    /// Same pattern as `other`.
    pub fn same_pattern(&self, other: &SparseMatrix) -> bool {
        self.nrows == other.nrows
            && self.ncols == other.ncols
            && self.colptr == other.colptr
            && self.rowval == other.rowval
    }
}

/// A block of the cone layout: `zero` rows are A x = b, `nonnegative` rows are A x ≤ b.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "type", content = "dim", rename_all = "lowercase")]
pub enum ConeBlock {
    Zero(usize),
    Nonnegative(usize),
}

impl ConeBlock {
    pub fn dim(self) -> usize {
        match self {
            ConeBlock::Zero(d) | ConeBlock::Nonnegative(d) => d,
        }
    }
}

/// Clarabel's result of the solve in the recording run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClarabelResult {
    /// Clarabel's status, e.g. `Solved`.
    pub status: String,
    pub iterations: u32,
    /// Clarabel's own solve time in the recording run \[s\] (not used by the bench).
    pub solve_time_s: f64,
    /// Primal solution x.
    pub x: Vec<f64>,
    /// ½ xᵀ P x + qᵀ x.
    pub objective: f64,
}

/// One QP as Clarabel solved it: min ½ xᵀPx + qᵀx s.t. A x + s = b, s ∈ cones; the same in
/// OSQP's form: l ≤ A x ≤ u with the same P (upper triangle), q and A.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct Qp {
    /// `hard`, `safety`, `task`, `posture` or `weighted`.
    pub problem: String,
    /// Variables and constraint rows.
    pub n: usize,
    pub m: usize,
    /// Upper triangle.
    pub P: SparseMatrix,
    pub q: Vec<f64>,
    pub A: SparseMatrix,
    pub b: Vec<f64>,
    pub cones: Vec<ConeBlock>,
    /// OSQP bounds: zero rows l = u = b; nonnegative rows l = −1e30, u = b.
    pub l: Vec<f64>,
    pub u: Vec<f64>,
    pub clarabel: ClarabelResult,
}

impl Qp {
    pub fn from_export(e: &ExportedQp) -> Self {
        let (l, u) = e.osqp_bounds();
        Self {
            problem: e.problem.name().to_string(),
            n: e.n(),
            m: e.m(),
            P: (&e.p).into(),
            q: e.q.clone(),
            A: (&e.a).into(),
            b: e.b.clone(),
            cones: e
                .cones
                .iter()
                .map(|c| match *c {
                    Cone::Zero(k) => ConeBlock::Zero(k),
                    Cone::Nonnegative(k) => ConeBlock::Nonnegative(k),
                })
                .collect(),
            l: l.into_iter().map(|v| v.max(-OSQP_INFTY)).collect(),
            u: u.into_iter().map(|v| v.min(OSQP_INFTY)).collect(),
            clarabel: ClarabelResult {
                status: format!("{:?}", e.status),
                iterations: e.iterations,
                solve_time_s: e.solve_time,
                x: e.x.clone(),
                objective: e.objective,
            },
        }
    }

    /// ½ xᵀ P x + qᵀ x (P from its upper triangle).
    pub fn objective_at(&self, x: &[f64]) -> f64 {
        let p = &self.P;
        let mut v = 0.0;
        for j in 0..p.ncols {
            for k in p.colptr[j]..p.colptr[j + 1] {
                let i = p.rowval[k];
                let pij = p.nzval[k];
                v += if i == j {
                    0.5 * pij * x[i] * x[i]
                } else {
                    pij * x[i] * x[j]
                };
            }
        }
        v + self.q.iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
    }

    /// Largest constraint violation max(l − Ax, Ax − u, 0) over rows.
    pub fn violation_at(&self, x: &[f64], scratch: &mut Vec<f64>) -> f64 {
        scratch.clear();
        scratch.resize(self.m, 0.0);
        self.A.mul_add(x, scratch);
        let mut worst: f64 = 0.0;
        for (r, ax) in scratch.iter().enumerate() {
            worst = worst.max(self.l[r] - ax).max(ax - self.u[r]);
        }
        worst
    }

    /// Whether the objective is strictly convex (P positive definite, by Cholesky of the dense
    /// symmetric P), so that the solution is unique.
    pub fn strictly_convex(&self) -> bool {
        let n = self.n;
        let mut m = DMatrix::zeros(n, n);
        for j in 0..n {
            for k in self.P.colptr[j]..self.P.colptr[j + 1] {
                let i = self.P.rowval[k];
                m[(i, j)] = self.P.nzval[k];
                m[(j, i)] = self.P.nzval[k];
            }
        }
        let dmax = (0..n).fold(0.0f64, |a, i| a.max(m[(i, i)]));
        if dmax <= 0.0 {
            return false;
        }
        // Positive definite with a margin relative to the largest diagonal.
        let shifted = m.map(|v| v / dmax);
        match shifted.cholesky() {
            Some(c) => (0..n).all(|i| c.l()[(i, i)] > 1e-6),
            None => false,
        }
    }
}

/// A cycle with its QPs: the QP input of the closed-loop cycle, and every level's QP as Clarabel
/// solved it with the fast paths off (strict cascade and weighted QP).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QpCycle {
    /// Index into `cycles`.
    pub k: usize,
    /// A constraint binds in this cycle (torque limit, barrier, or s* > 0). Such cycles carry
    /// their QPs besides every `qp_stride`-th one: all where a torque limit binds or s* > 0,
    /// every fifth where only the barrier binds.
    pub binding: bool,
    /// The QP input mode (b) built in this cycle.
    pub input: QpInput,
    /// τ = centre + half_width ∘ u: the map from the QPs' scaled torques u (the first n
    /// variables) to torques [N·m].
    pub torque_centre: Vec<f64>,
    pub torque_half_width: Vec<f64>,
    /// The strict cascade's QPs in the order solved (level 1, 2, 3, 4; inactive levels absent).
    pub strict: Vec<Qp>,
    /// The weighted resolution's QPs (level 1, weighted).
    pub weighted: Vec<Qp>,
    /// Torques of both with the fast paths off [N·m].
    pub strict_tau: Vec<f64>,
    pub weighted_tau: Vec<f64>,
}

/// One recorded run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// [`FORMAT`].
    pub format: String,
    pub run: RunInfo,
    /// Joints and task dimension.
    pub n: usize,
    pub task_dim: usize,
    /// The QP problem of mode (b), the same in every cycle: control period, limits, rate limit,
    /// barrier and posture constants.
    pub problem: QpProblemRecord,
    /// Every cycle of the run.
    pub cycles: Vec<Cycle>,
    /// Every `run.qp_stride`-th cycle's QPs.
    pub qp_cycles: Vec<QpCycle>,
}

impl Recording {
    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        let file =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let mut w = std::io::BufWriter::new(file);
        serde_json::to_writer(&mut w, self)
            .with_context(|| format!("writing {}", path.display()))?;
        use std::io::Write;
        w.flush()?;
        Ok(())
    }

    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let r: Recording = serde_json::from_slice(&text)
            .with_context(|| format!("parsing {} (format {FORMAT})", path.display()))?;
        anyhow::ensure!(
            r.format == FORMAT,
            "{}: format {} is not {FORMAT}; rerun `solver-bench record`",
            path.display(),
            r.format
        );
        Ok(r)
    }
}

/// The problem names of tact-qp, for checks.
pub fn problem_names() -> Vec<&'static str> {
    ClarabelProblem::ALL.iter().map(|p| p.name()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extended_numbers_round_trip() {
        let v = vec![
            Ext(1.5),
            Ext(f64::INFINITY),
            Ext(f64::NEG_INFINITY),
            Ext(-0.1),
        ];
        let text = serde_json::to_string(&v).unwrap();
        assert_eq!(text, r#"[1.5,"inf","-inf",-0.1]"#);
        let back: Vec<Ext> = serde_json::from_str(&text).unwrap();
        assert_eq!(back, v);
        assert!(serde_json::from_str::<Ext>(r#""big""#).is_err());
    }

    #[test]
    fn qp_input_and_head_round_trip_bit_for_bit() {
        let mut inp = tact_qp::CycleInput::new(3, 6);
        for i in 0..3 {
            inp.q[i] = 0.1 * (i as f64 + 1.0) / 3.0;
            inp.mass[(i, i)] = 1.0 / 7.0 + i as f64;
            inp.task.jacobian[(5, i)] = std::f64::consts::PI * i as f64;
        }
        inp.barrier.enabled = true;
        let rec = QpInput::from_input(&inp);
        let back: QpInput = serde_json::from_str(&serde_json::to_string(&rec).unwrap()).unwrap();
        assert_eq!(back, rec);
        let out = back.to_input();
        assert_eq!(out.mass, inp.mass);
        assert_eq!(out.task.jacobian, inp.task.jacobian);
        assert!(out.barrier.enabled);
        assert!(out.has_shape(3, 6));

        let mut p = tact_qp::QpProblem::new(3, 6);
        p.dt = 1.0 / 3.0 * 1e-2;
        p.tau_max[1] = 12.345_678_901_234_567;
        p.tau_rate_max[2] = 1e3 / 7.0;
        p.posture.damping[0] = 0.1;
        let rec = QpProblemRecord::from_problem(&p);
        let text = serde_json::to_string(&rec).unwrap();
        let back: QpProblemRecord = serde_json::from_str(&text).unwrap();
        assert_eq!(back, rec);
        assert_eq!(back.to_problem(6), p);
        assert_eq!(back.to_problem(6).tau_min[0], f64::NEG_INFINITY);

        let pose = HeadPose::new(
            Vector3::new(0.3, -1.0 / 3.0, 1.7),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        );
        let s = HeadSample::new(0.123, pose);
        let h: Head =
            serde_json::from_str(&serde_json::to_string(&Head::from_sample(&s)).unwrap()).unwrap();
        let t = h.sample();
        assert_eq!(t.position, s.position);
        assert_eq!(t.orientation, s.orientation);
        assert_eq!(t.time, s.time);
    }
}
