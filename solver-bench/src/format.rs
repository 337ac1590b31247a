//! The recording format (`tact-solver-bench/3`): one JSON document per simulated run. See
//! `solver-bench/README.md` for the layout with every field; this module is its definition.
//!
//! Numbers are JSON numbers written with the shortest representation that reads back to the same
//! `f64` (the bench parses them back exactly). The QP problem and the QP inputs are tact-qp's own
//! [`tact_qp::QpProblem`] and [`tact_qp::CycleInput`] in their serde form (tact-qp's `serde`
//! feature, [`tact_qp::serde_form`]: field by field, matrices as rows, ±∞ as `"inf"` / `"-inf"`).
//! OSQP's lower bounds `l` write −∞ as −1e30 (OSQP's `OSQP_INFTY`).
use std::path::Path;

use anyhow::Context;
use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tact_qp::{ClarabelProblem, Cone, Csc, ExportedQp};
use tact_risk::{HeadPose, HeadSample};

/// The format's name and version, the document's `format` field.
pub const FORMAT: &str = "tact-solver-bench/3";

/// −∞ in OSQP's bounds.
pub const OSQP_INFTY: f64 = 1e30;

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
    /// q \[rad\] and q̇ [rad/s] (as the QP input holds them, so that they compare).
    #[serde(with = "tact_qp::serde_form::vector")]
    pub q: DVector<f64>,
    #[serde(with = "tact_qp::serde_form::vector")]
    pub qd: DVector<f64>,
    /// The head sample that arrived in this cycle, if any.
    pub head: Option<Head>,
    /// The torque the closed loop applied [N·m].
    pub tau: Vec<f64>,
    /// What bound it.
    pub active: Active,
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

    /// Checks that the matrix is a well-formed `nrows × ncols` CSC matrix: `colptr` of `ncols + 1`
    /// non-decreasing offsets from 0 to the number of entries, and every row index below `nrows`.
    pub fn check(&self, nrows: usize, ncols: usize) -> Result<(), String> {
        if (self.nrows, self.ncols) != (nrows, ncols) {
            return Err(format!(
                "is {} × {}, expected {nrows} × {ncols}",
                self.nrows, self.ncols
            ));
        }
        let nnz = self.rowval.len();
        if self.colptr.len() != ncols + 1
            || self.colptr.first() != Some(&0)
            || self.colptr.last() != Some(&nnz)
            || self.colptr.windows(2).any(|w| w[0] > w[1])
            || self.nzval.len() != nnz
        {
            return Err("has column offsets that do not describe its entries".into());
        }
        if self.rowval.iter().any(|&r| r >= nrows) {
            return Err("has a row index beyond its rows".into());
        }
        Ok(())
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

    /// Checks every size against `n` and `m`, so that the evaluations below cannot index out of
    /// range: P is n × n, A is m × n, q and x have n entries, b, l and u have m, and the cones cover m.
    pub fn check(&self) -> Result<(), String> {
        let (n, m) = (self.n, self.m);
        self.P.check(n, n).map_err(|e| format!("P {e}"))?;
        self.A.check(m, n).map_err(|e| format!("A {e}"))?;
        for (name, len, want) in [
            ("q", self.q.len(), n),
            ("clarabel.x", self.clarabel.x.len(), n),
            ("b", self.b.len(), m),
            ("l", self.l.len(), m),
            ("u", self.u.len(), m),
            (
                "cones",
                self.cones
                    .iter()
                    .map(|c| c.dim())
                    .fold(0usize, usize::saturating_add),
                m,
            ),
        ] {
            if len != want {
                return Err(format!("{name} has {len} entries, expected {want}"));
            }
        }
        Ok(())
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
    /// The QP input mode (b) built in this cycle, tact-qp's own (its τ_prev: the command of the
    /// cycle before).
    pub input: tact_qp::CycleInput,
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
    pub problem: tact_qp::QpProblem,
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

    /// Reads a recording of [`FORMAT`]; a file of another format (an older layout does not parse
    /// as this one) is an error naming both formats.
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        Self::from_slice(&text, path)
    }

    /// [`Recording::load`] on the bytes of a file; `path` names it in errors.
    pub fn from_slice(text: &[u8], path: &Path) -> anyhow::Result<Self> {
        let stale = |format: &str| {
            anyhow::anyhow!(
                "{}: format {format}, expected {FORMAT}; rerun `solver-bench record`",
                path.display()
            )
        };
        let r: Recording = match serde_json::from_slice(text) {
            Ok(r) => r,
            Err(e) => {
                #[derive(Deserialize)]
                struct Format {
                    format: String,
                }
                return Err(match serde_json::from_slice::<Format>(text) {
                    Ok(f) if f.format != FORMAT => stale(&f.format),
                    _ => anyhow::Error::new(e)
                        .context(format!("parsing {} (format {FORMAT})", path.display())),
                });
            }
        };
        if r.format != FORMAT {
            return Err(stale(&r.format));
        }
        let (n, m) = (r.n, r.task_dim);
        anyhow::ensure!(
            (r.problem.n(), r.problem.task_dim()) == (n, m),
            "{}: the problem is for {} joints and a task of dimension {}, the recording for {n} and {m}",
            path.display(),
            r.problem.n(),
            r.problem.task_dim()
        );
        if let Some(c) = r.qp_cycles.iter().find(|c| !c.input.has_shape(n, m)) {
            anyhow::bail!(
                "{}: the QP input of cycle {} is not of {n} joints and a task of dimension {m}",
                path.display(),
                c.k
            );
        }
        // The bench indexes these by the sizes they state: a file that lies about one is refused here.
        for c in &r.qp_cycles {
            anyhow::ensure!(
                c.k < r.cycles.len(),
                "{}: QP cycle {} names a cycle beyond the {} recorded",
                path.display(),
                c.k,
                r.cycles.len()
            );
            let lens = [
                c.torque_centre.len(),
                c.torque_half_width.len(),
                c.strict_tau.len(),
                c.weighted_tau.len(),
            ];
            anyhow::ensure!(
                lens.iter().all(|&l| l == n),
                "{}: the torques of QP cycle {} are not of {n} joints",
                path.display(),
                c.k
            );
            for (i, qp) in c.strict.iter().chain(&c.weighted).enumerate() {
                qp.check().map_err(|e| {
                    anyhow::anyhow!("{}: QP {i} of cycle {}: {e}", path.display(), c.k)
                })?;
            }
        }
        if let Some(c) = r
            .cycles
            .iter()
            .find(|c| c.q.len() != n || c.qd.len() != n || c.tau.len() != n)
        {
            anyhow::bail!("{}: cycle {} is not of {n} joints", path.display(), c.k);
        }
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

    fn recording(format: &str) -> Recording {
        let mut input = tact_qp::CycleInput::new(3, 6);
        input.q[1] = 1.0 / 3.0;
        input.mass[(0, 2)] = 0.1;
        let mut problem = tact_qp::QpProblem::new(3, 6);
        problem.tau_max[1] = 12.345_678_901_234_567;
        Recording {
            format: format.to_string(),
            run: RunInfo {
                name: "test".into(),
                task: "tray".into(),
                scenario: "none".into(),
                scenario_parameters: serde_json::Value::Null,
                controller: "qp-strict".into(),
                barrier: true,
                demos: 7,
                seed: 1,
                mocap_seed: 0,
                dt: 1e-3,
                duration_s: 3.0,
                qp_stride: 20,
            },
            n: 3,
            task_dim: 6,
            problem,
            cycles: vec![Cycle {
                k: 0,
                time: 0.0,
                q: input.q.clone(),
                qd: input.qdot.clone(),
                head: None,
                tau: vec![0.5, f64::MIN_POSITIVE, -1.0],
                active: Active::default(),
            }],
            qp_cycles: vec![QpCycle {
                k: 0,
                binding: false,
                input,
                torque_centre: vec![0.0; 3],
                torque_half_width: vec![1.0; 3],
                strict: Vec::new(),
                weighted: Vec::new(),
                strict_tau: vec![0.0; 3],
                weighted_tau: vec![0.0; 3],
            }],
        }
    }

    /// Found by tact-fuzz (issue 14): a QP whose sizes disagree with its matrices loaded, and the
    /// bench's evaluations then indexed out of range (a panic).
    #[test]
    fn qps_whose_sizes_disagree_are_refused() {
        let m = SparseMatrix {
            nrows: 2,
            ncols: 2,
            colptr: vec![0, 1, 2],
            rowval: vec![0, 1],
            nzval: vec![1.0, 1.0],
        };
        let qp = Qp {
            problem: "hard".into(),
            n: 2,
            m: 2,
            P: m.clone(),
            q: vec![0.0; 2],
            A: m,
            b: vec![0.0; 2],
            cones: vec![ConeBlock::Nonnegative(2)],
            l: vec![0.0; 2],
            u: vec![0.0; 2],
            clarabel: ClarabelResult {
                status: "Solved".into(),
                iterations: 1,
                solve_time_s: 0.0,
                x: vec![0.0; 2],
                objective: 0.0,
            },
        };
        let mut rec = recording(FORMAT);
        rec.qp_cycles[0].strict.push(qp.clone());
        let load = |r: &Recording| {
            Recording::from_slice(&serde_json::to_vec(r).unwrap(), Path::new("r.json"))
        };
        assert!(load(&rec).is_ok());
        let mut bad = rec.clone();
        bad.qp_cycles[0].strict[0].A.colptr = vec![0, 2, 3];
        let e = load(&bad).unwrap_err().to_string();
        assert!(e.contains("A has column offsets"), "{e}");
        let mut bad = rec.clone();
        bad.qp_cycles[0].strict[0].m = 0;
        let e = load(&bad).unwrap_err().to_string();
        assert!(
            e.contains("QP 0 of cycle 0: A is 2 × 2, expected 0 × 2"),
            "{e}"
        );
        let mut bad = rec;
        bad.qp_cycles[0].k = 5;
        assert!(load(&bad).is_err());
    }

    #[test]
    fn recordings_round_trip_and_other_formats_are_named() {
        let dir = std::env::temp_dir().join(format!("solver-bench-format-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("r.json");
        let rec = recording(FORMAT);
        rec.save(&path).unwrap();
        let back = Recording::load(&path).unwrap();
        assert_eq!(back, rec);
        assert_eq!(back.problem.tau_min[0], f64::NEG_INFINITY);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.contains(r#""tau_max":["inf",12.345678901234567,"inf"]"#),
            "{text}"
        );
        assert!(text.contains(r#""mass":[[1.0,0.0,0.1],[0.0,1.0,0.0],[0.0,0.0,1.0]]"#));

        // The previous format's QP input was flat: it does not parse, and the error says why.
        let old = text
            .replace(FORMAT, "tact-solver-bench/2")
            .replace(r#""task":{"#, r#""task_flat":{"#);
        std::fs::write(&path, old).unwrap();
        let e = Recording::load(&path).unwrap_err().to_string();
        assert!(
            e.ends_with(
                "format tact-solver-bench/2, expected tact-solver-bench/3; rerun `solver-bench record`"
            ),
            "{e}"
        );
        recording("tact-solver-bench/4").save(&path).unwrap();
        let e = Recording::load(&path).unwrap_err().to_string();
        assert!(e.contains("format tact-solver-bench/4, expected"), "{e}");
        std::fs::write(&path, "{}").unwrap();
        let e = format!("{:#}", Recording::load(&path).unwrap_err());
        assert!(
            e.contains("(format tact-solver-bench/3): missing field"),
            "{e}"
        );
        let mut bad = recording(FORMAT);
        bad.qp_cycles[0].input.q = DVector::zeros(2);
        bad.save(&path).unwrap();
        let e = Recording::load(&path).unwrap_err().to_string();
        assert!(
            e.contains("the QP input of cycle 0 is not of 3 joints"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn heads_round_trip_bit_for_bit() {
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
