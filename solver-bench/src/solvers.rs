//! Clarabel and OSQP on the exported QPs: the OSQP configurations, the agreement tolerance, a
//! solver per exported QP, and the comparison of OSQP's answers with Clarabel's.
use std::borrow::Cow;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, SupportedConeT};
use serde::Serialize;

use crate::format::{ConeBlock, Qp};

/// An OSQP configuration compared with Clarabel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OsqpConfig {
    /// Row prefix, e.g. `osqp`.
    pub id: &'static str,
    /// Label in the table.
    pub label: &'static str,
    /// eps_abs = eps_rel.
    pub eps: f64,
}

/// OSQP at a tight tolerance (for agreement) and at its default tolerance (for speed).
pub const OSQP_CONFIGS: [OsqpConfig; 2] = [
    OsqpConfig {
        id: "osqp",
        label: "OSQP (eps 1e-6)",
        eps: 1e-6,
    },
    OsqpConfig {
        id: "osqp-1e-3",
        label: "OSQP (eps 1e-3)",
        eps: 1e-3,
    },
];

/// OSQP's settings in this bench: eps_abs = eps_rel = `eps`, polishing on, at most 10 000
/// iterations, cold-started like Clarabel (the QPs of one problem come from cycles 20 ms apart,
/// and warm starts from there measured slower), OSQP's defaults otherwise (adaptive ρ, 10
/// scaling iterations), no time limit.
pub fn osqp_settings(eps: f64) -> osqp::Settings {
    osqp::Settings::default()
        .verbose(false)
        .eps_abs(eps)
        .eps_rel(eps)
        .polish(true)
        .max_iter(10_000)
        .warm_start(false)
}

/// When an OSQP answer agrees with Clarabel's on a QP.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerance {
    /// |f_osqp − f_clarabel| ≤ objective_abs + objective_rel·|f_clarabel|.
    pub objective_abs: f64,
    pub objective_rel: f64,
    /// OSQP's largest constraint violation (rows of l ≤ A x ≤ u).
    pub violation: f64,
    /// ‖x_osqp − x_clarabel‖∞ where P is positive definite (unique solution; x: scaled torques
    /// u ∈ [−1, 1], 1e-3 is 0.1 % of each joint's torque box, and slacks). Problems with a
    /// singular P (levels 1-3, whose optimum is a set) are compared by objective and
    /// feasibility alone.
    pub solution: f64,
}

pub const TOLERANCE: Tolerance = Tolerance {
    objective_abs: 1e-6,
    objective_rel: 1e-5,
    violation: 1e-5,
    solution: 1e-3,
};

/// Agreement of one OSQP configuration with Clarabel on one problem.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Agreement {
    /// `osqp` or `osqp-1e-3`.
    pub solver: String,
    pub problem: String,
    pub qps: usize,
    /// QPs whose P is positive definite (solution compared too).
    pub strictly_convex: usize,
    /// Clarabel's statuses on the replay, e.g. `("Solved", 410)`.
    pub clarabel_status: Vec<(String, usize)>,
    pub osqp_status: Vec<(String, usize)>,
    /// Largest ‖Δx‖∞ over the QPs with P ≻ 0, and over all.
    pub max_dx_strictly_convex: f64,
    pub max_dx: f64,
    /// Largest |Δτ| of the torque part (w ∘ Δu) [N·m], over all QPs.
    pub max_dtau_nm: f64,
    /// Largest |Δf|.
    pub max_dobjective: f64,
    pub max_violation_osqp: f64,
    pub max_violation_clarabel: f64,
    /// QPs outside [`TOLERANCE`], and why (a QP may count under several): no solution from
    /// OSQP (infeasibility or non-convexity claimed), objective off, constraints violated, and
    /// solution off while objective and feasibility agree (P ≻ 0 only: a flat, ill-conditioned
    /// objective).
    pub disagreements: usize,
    pub no_solution: usize,
    pub objective_off: usize,
    pub violation_off: usize,
    pub solution_off_only: usize,
}

/// One QP on which an OSQP configuration and Clarabel disagree beyond [`TOLERANCE`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Disagreement {
    pub solver: String,
    pub recording: String,
    pub cycle: usize,
    pub problem: String,
    pub clarabel_status: String,
    pub osqp_status: String,
    pub dx: f64,
    pub dobjective: f64,
    pub objective_clarabel: f64,
    pub violation_osqp: f64,
    pub strictly_convex: bool,
}

/// A Clarabel solver for an exported QP (its pattern and data), with the given settings.
pub fn clarabel_solver(
    qp: &Qp,
    settings: &DefaultSettings<f64>,
) -> anyhow::Result<DefaultSolver<f64>> {
    let mat = |m: &crate::format::SparseMatrix| {
        CscMatrix::new(
            m.nrows,
            m.ncols,
            m.colptr.clone(),
            m.rowval.clone(),
            m.nzval.clone(),
        )
    };
    let cones: Vec<SupportedConeT<f64>> = qp
        .cones
        .iter()
        .map(|c| match *c {
            ConeBlock::Zero(k) => SupportedConeT::ZeroConeT(k),
            ConeBlock::Nonnegative(k) => SupportedConeT::NonnegativeConeT(k),
        })
        .collect();
    DefaultSolver::new(
        &mat(&qp.P),
        &qp.q,
        &mat(&qp.A),
        &qp.b,
        &cones,
        settings.clone(),
    )
    .map_err(|e| anyhow::anyhow!("Clarabel refused an exported QP: {e}"))
}

/// An exported sparse matrix as OSQP's, borrowed.
pub fn osqp_csc(m: &crate::format::SparseMatrix) -> osqp::CscMatrix<'_> {
    osqp::CscMatrix {
        nrows: m.nrows,
        ncols: m.ncols,
        indptr: Cow::Borrowed(&m.colptr),
        indices: Cow::Borrowed(&m.rowval),
        data: Cow::Borrowed(&m.nzval),
    }
}

/// An OSQP problem for an exported QP with [`osqp_settings`]`(eps)`.
pub fn osqp_problem(qp: &Qp, eps: f64) -> anyhow::Result<osqp::Problem> {
    osqp::Problem::new(
        osqp_csc(&qp.P),
        &qp.q,
        osqp_csc(&qp.A),
        &qp.l,
        &qp.u,
        &osqp_settings(eps),
    )
    .map_err(|e| anyhow::anyhow!("OSQP refused an exported QP: {e:?}"))
}

/// One solver's answer on one QP.
#[derive(Debug, Clone)]
pub(crate) struct Answer {
    pub(crate) status: String,
    pub(crate) x: Vec<f64>,
}

pub(crate) fn osqp_answer(s: &osqp::Status<'_>) -> Answer {
    use osqp::Status as S;
    let (status, x) = match s {
        S::Solved(sol) => ("Solved", sol.x().to_vec()),
        S::SolvedInaccurate(sol) => ("SolvedInaccurate", sol.x().to_vec()),
        S::MaxIterationsReached(sol) => ("MaxIterationsReached", sol.x().to_vec()),
        S::TimeLimitReached(sol) => ("TimeLimitReached", sol.x().to_vec()),
        S::PrimalInfeasible(_) | S::PrimalInfeasibleInaccurate(_) => ("PrimalInfeasible", vec![]),
        S::DualInfeasible(_) | S::DualInfeasibleInaccurate(_) => ("DualInfeasible", vec![]),
        S::NonConvex(_) => ("NonConvex", vec![]),
        _ => ("Unknown", vec![]),
    };
    Answer {
        status: status.to_string(),
        x,
    }
}

pub(crate) fn tally(v: &[String]) -> Vec<(String, usize)> {
    let mut out: Vec<(String, usize)> = Vec::new();
    for s in v {
        match out.iter_mut().find(|(k, _)| k == s) {
            Some((_, c)) => *c += 1,
            None => out.push((s.clone(), 1)),
        }
    }
    out
}

/// Agreement of one OSQP configuration's answers with Clarabel's on the QPs of one problem.
pub(crate) fn compare(
    solver: &str,
    problem: &str,
    qps: &[(&str, usize, &[f64], &Qp)],
    clarabel: &[Answer],
    osqp: &[Answer],
) -> (Agreement, Vec<Disagreement>) {
    let status = |v: &[Answer]| tally(&v.iter().map(|x| x.status.clone()).collect::<Vec<_>>());
    let mut a = Agreement {
        solver: solver.to_string(),
        problem: problem.to_string(),
        qps: qps.len(),
        strictly_convex: 0,
        clarabel_status: status(clarabel),
        osqp_status: status(osqp),
        max_dx_strictly_convex: 0.0,
        max_dx: 0.0,
        max_dtau_nm: 0.0,
        max_dobjective: 0.0,
        max_violation_osqp: 0.0,
        max_violation_clarabel: 0.0,
        disagreements: 0,
        no_solution: 0,
        objective_off: 0,
        violation_off: 0,
        solution_off_only: 0,
    };
    let mut out = Vec::new();
    let mut scratch = Vec::new();
    let t = TOLERANCE;
    for (((rec, k, half_width, qp), c), o) in qps.iter().zip(clarabel).zip(osqp) {
        let convex = qp.strictly_convex();
        a.strictly_convex += usize::from(convex);
        let fc = qp.objective_at(&c.x);
        a.max_violation_clarabel = a
            .max_violation_clarabel
            .max(qp.violation_at(&c.x, &mut scratch));
        let (dx, dtau, dobj, viol) = if o.x.len() == qp.n {
            let dx =
                c.x.iter()
                    .zip(&o.x)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
            let dtau = half_width
                .iter()
                .enumerate()
                .map(|(i, w)| w * (c.x[i] - o.x[i]).abs())
                .fold(0.0, f64::max);
            let fo = qp.objective_at(&o.x);
            (
                dx,
                dtau,
                (fo - fc).abs(),
                qp.violation_at(&o.x, &mut scratch),
            )
        } else {
            (f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY)
        };
        a.max_dx = a.max_dx.max(dx);
        a.max_dtau_nm = a.max_dtau_nm.max(dtau);
        if convex {
            a.max_dx_strictly_convex = a.max_dx_strictly_convex.max(dx);
        }
        a.max_dobjective = a.max_dobjective.max(dobj);
        a.max_violation_osqp = a.max_violation_osqp.max(viol);
        let objective_ok = dobj <= t.objective_abs + t.objective_rel * fc.abs();
        let violation_ok = viol <= t.violation;
        let solution_ok = !convex || dx <= t.solution;
        if !(objective_ok && violation_ok && solution_ok) {
            a.disagreements += 1;
            if o.x.len() != qp.n {
                a.no_solution += 1;
            } else {
                a.objective_off += usize::from(!objective_ok);
                a.violation_off += usize::from(!violation_ok);
                a.solution_off_only += usize::from(objective_ok && violation_ok);
            }
            out.push(Disagreement {
                solver: solver.to_string(),
                recording: rec.to_string(),
                cycle: *k,
                problem: problem.to_string(),
                clarabel_status: c.status.clone(),
                osqp_status: o.status.clone(),
                dx,
                dobjective: dobj,
                objective_clarabel: fc,
                violation_osqp: viol,
                strictly_convex: convex,
            });
        }
    }
    (a, out)
}
