//! Seeded random WAM-sized states shared by the integration tests and the bench.
#![allow(dead_code)]

use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use tact_qp::{CycleInput, QpProblem, QpSettings, Resolution};

/// WAM 7-DOF figures (shared/reference/wam7-parameters.md): armature, link diag(M) at q = 0,
/// continuous torque limits, joint ranges, OWD speed limits, gravity torque scale.
pub const ARMATURE: [f64; 7] = [0.1639, 0.1483, 0.0526, 0.0301, 0.00277, 0.00277, 0.000301];
pub const LINK_DIAG: [f64; 7] = [0.140, 1.885, 0.0071, 0.126, 0.0008, 0.0008, 0.0001];
pub const TAU_MAX: [f64; 7] = [62.6, 84.2, 50.1, 26.8, 6.9, 6.9, 1.36];
pub const Q_MIN: [f64; 7] = [-2.6, -2.0, -2.8, -0.9, -4.76, -1.6, -3.0];
pub const Q_MAX: [f64; 7] = [2.6, 2.0, 2.8, 3.1, 1.24, 1.6, 3.0];
pub const QD_MAX: [f64; 7] = [0.75, 0.75, 2.0, 2.0, 2.5, 2.5, 2.5];
pub const GRAVITY: [f64; 7] = [2.0, 28.1, 6.6, 5.2, 0.15, 0.14, 0.05];

fn w7(a: &[f64; 7], i: usize) -> f64 {
    a[i % 7]
}

/// What kind of state to draw.
#[derive(Debug, Clone, Copy)]
pub struct Scenario {
    /// Task dimension (3 or 6).
    pub task_dim: usize,
    /// Probability that the user is present (safety active, r ∈ [0.05, 1]); else r = 0.
    pub p_user: f64,
    /// Probability that a joint starts near a position limit moving towards it.
    pub p_near_limit: f64,
    /// Torque-rate limit per 1 ms cycle as a fraction of the torque limit.
    pub rate_fraction: f64,
    /// Spread of the previous torque around h, as a fraction of the torque limit.
    pub prev_spread: f64,
    /// Desired task acceleration scale [m/s²].
    pub acc_scale: f64,
    /// Barrier enabled.
    pub barrier: bool,
}

impl Scenario {
    /// Mostly free motion: what a controller sees most of the time.
    pub fn nominal() -> Self {
        Self {
            task_dim: 6,
            p_user: 0.3,
            p_near_limit: 0.02,
            rate_fraction: 0.05,
            prev_spread: 0.02,
            acc_scale: 1.0,
            barrier: false,
        }
    }
    /// Conflicting, limit-heavy states: user present, joints near limits, tight rates.
    pub fn hard() -> Self {
        Self {
            task_dim: 6,
            p_user: 1.0,
            p_near_limit: 0.15,
            rate_fraction: 0.02,
            prev_spread: 0.1,
            acc_scale: 4.0,
            barrier: false,
        }
    }
}

/// The problem of a scenario's states: the WAM's torque, position and speed limits, 1 kHz, the
/// scenario's rate limit, the posture gains 25 and 10, the barrier's defaults (d_min 0.15 m,
/// k0 100, k1 20).
pub fn problem(sc: &Scenario, n: usize) -> QpProblem {
    let mut p = QpProblem::new(n, sc.task_dim);
    p.dt = 1e-3;
    for i in 0..n {
        let lim = w7(&TAU_MAX, i);
        p.tau_min[i] = -lim;
        p.tau_max[i] = lim;
        p.tau_rate_max[i] = sc.rate_fraction * lim / p.dt;
        p.q_min[i] = w7(&Q_MIN, i);
        p.q_max[i] = w7(&Q_MAX, i);
        p.qdot_max[i] = w7(&QD_MAX, i);
        p.posture.stiffness[i] = 25.0;
        p.posture.damping[i] = 10.0;
    }
    p.barrier.d_min = 0.15;
    p.barrier.k0 = 100.0;
    p.barrier.k1 = 20.0;
    p
}

/// The problem of [`record`]'s closed loop: the WAM's torque and position limits, speed limits of
/// 2 rad/s, a rate limit of 0.1 of the torque limit per 1 ms cycle.
pub fn record_problem(n: usize, mt: usize) -> QpProblem {
    let mut p = QpProblem::new(n, mt);
    p.dt = 1e-3;
    for i in 0..n {
        let lim = w7(&TAU_MAX, i);
        p.tau_min[i] = -lim;
        p.tau_max[i] = lim;
        p.tau_rate_max[i] = 0.1 * lim / p.dt;
        p.q_min[i] = w7(&Q_MIN, i);
        p.q_max[i] = w7(&Q_MAX, i);
        p.qdot_max[i] = 2.0;
    }
    p
}

pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

fn normal(r: &mut StdRng) -> f64 {
    // Box-Muller
    let u1: f64 = r.random::<f64>().max(1e-300);
    let u2: f64 = r.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn random_orthogonal(r: &mut StdRng, n: usize) -> DMatrix<f64> {
    let a = DMatrix::from_fn(n, n, |_, _| normal(r));
    a.qr().q()
}

/// A random SPD matrix with eigenvalues in [lo, hi] (log-uniform).
pub fn random_spd(r: &mut StdRng, n: usize, lo: f64, hi: f64) -> DMatrix<f64> {
    let q = random_orthogonal(r, n);
    let d = DVector::from_fn(n, |_, _| {
        (lo.ln() + r.random::<f64>() * (hi / lo).ln()).exp()
    });
    let m = &q * DMatrix::from_diagonal(&d) * q.transpose();
    (&m + m.transpose()) * 0.5
}

/// WAM-like inertia: diagonal armature + link inertia with random coupling.
pub fn random_mass(r: &mut StdRng, n: usize) -> DMatrix<f64> {
    let b = DMatrix::from_fn(n, n, |_, _| normal(r));
    let g = &b * b.transpose();
    let rho = 0.8 * r.random::<f64>();
    let s = DVector::from_fn(n, |i, _| {
        (w7(&ARMATURE, i) + w7(&LINK_DIAG, i) * (0.5 + r.random::<f64>())).sqrt()
    });
    let mut m = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            let c = g[(i, j)] / (g[(i, i)] * g[(j, j)]).sqrt();
            let v = if i == j { 1.0 } else { rho * c };
            m[(i, j)] = s[i] * s[j] * v;
        }
    }
    (&m + m.transpose()) * 0.5
}

/// Fills `inp` with a random state of the scenario (its limits are [`problem`]'s).
pub fn fill(r: &mut StdRng, inp: &mut CycleInput, sc: &Scenario) {
    let n = inp.n();
    let mt = inp.task_dim();
    inp.mass.copy_from(&random_mass(r, n));
    for i in 0..n {
        let lim = w7(&TAU_MAX, i);
        inp.bias[i] = w7(&GRAVITY, i) * (2.0 * r.random::<f64>() - 1.0);
        let (qmin, qmax, vmax) = (w7(&Q_MIN, i), w7(&Q_MAX, i), w7(&QD_MAX, i));
        if r.random::<f64>() < sc.p_near_limit {
            // Near a limit, moving towards it.
            let up = r.random::<bool>();
            let v = vmax * (0.3 + 0.7 * r.random::<f64>());
            let gap = 1e-3 * r.random::<f64>();
            if up {
                inp.q[i] = qmax - gap;
                inp.qdot[i] = v;
            } else {
                inp.q[i] = qmin + gap;
                inp.qdot[i] = -v;
            }
        } else {
            inp.q[i] = qmin + (qmax - qmin) * (0.05 + 0.9 * r.random::<f64>());
            inp.qdot[i] = vmax * 0.8 * (2.0 * r.random::<f64>() - 1.0);
        }
        let tp = inp.bias[i] + sc.prev_spread * lim * normal(r);
        inp.tau_prev[i] = tp.clamp(-lim, lim);
        inp.tau_fallback[i] = inp.bias[i] + 0.5 * sc.prev_spread * lim * normal(r);
        inp.posture.q_rest[i] = qmin + (qmax - qmin) * (0.2 + 0.6 * r.random::<f64>());
    }
    for i in 0..mt {
        let scale = if i < 3 { 0.5 } else { 1.0 };
        for j in 0..n {
            inp.task.jacobian[(i, j)] = scale * normal(r);
        }
        inp.task.jdot_qdot[i] = 0.3 * normal(r);
        inp.task.acc_des[i] = sc.acc_scale * normal(r);
    }
    inp.task.weight.copy_from(&random_spd(r, mt, 0.1, 1.0));
    // Closest point on link k: columns after k are zero.
    let k = 2 + (r.random::<f64>() * (n.saturating_sub(1)) as f64) as usize;
    for i in 0..3 {
        for j in 0..n {
            inp.safety.jacobian[(i, j)] = if j < k { 0.5 * normal(r) } else { 0.0 };
        }
        inp.safety.jdot_qdot[i] = 0.2 * normal(r);
    }
    let present = r.random::<f64>() < sc.p_user;
    let act = if present {
        0.05 + 0.95 * r.random::<f64>()
    } else {
        0.0
    };
    inp.safety.activity = act;
    let mut dir = [normal(r), normal(r), normal(r)];
    let dn = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
    dir.iter_mut().for_each(|v| *v /= dn);
    // f_max = 30 N, m_T = 5 kg.
    for i in 0..3 {
        inp.safety.acc_des[i] = act * 6.0 * dir[i];
        inp.barrier.normal[i] = dir[i];
        inp.barrier.head_velocity[i] = 0.2 * normal(r);
    }
    inp.barrier.enabled = sc.barrier;
    inp.barrier.distance = 0.1 + 0.9 * r.random::<f64>();
}

/// q̈ = M⁻¹(τ − h).
pub fn qdd(inp: &CycleInput, tau: &DVector<f64>) -> DVector<f64> {
    inp.mass
        .clone()
        .cholesky()
        .unwrap()
        .solve(&(tau - &inp.bias))
}

/// Largest violation of the next-step joint limits [rad/s² of q̈] by a torque.
pub fn joint_limit_violation(p: &QpProblem, inp: &CycleInput, tau: &DVector<f64>) -> f64 {
    let a = qdd(inp, tau);
    let dt = p.dt;
    let mut worst: f64 = 0.0;
    for i in 0..inp.n() {
        let v = inp.qdot[i] + a[i] * dt;
        let q = inp.q[i] + v * dt;
        worst = worst.max((v.abs() - p.qdot_max[i]) / dt);
        worst = worst.max((q - p.q_max[i]) / (dt * dt));
        worst = worst.max((p.q_min[i] - q) / (dt * dt));
    }
    worst
}

/// Barrier value ḧ + k1 ḣ + k0 h (must be ≥ 0).
pub fn barrier_value(p: &QpProblem, inp: &CycleInput, tau: &DVector<f64>) -> f64 {
    let a = qdd(inp, tau);
    let (b, g) = (&inp.barrier, &p.barrier);
    let nrm = &b.normal / b.normal.norm();
    let jo = &inp.safety.jacobian;
    let hdot = nrm.dot(&(jo * &inp.qdot - &b.head_velocity));
    let hdd = nrm.dot(&(jo * &a + &inp.safety.jdot_qdot));
    hdd + g.k1 * hdot + g.k0 * (b.distance - g.d_min)
}

/// The torque box ∩ rate box of joint `i` [N·m].
pub fn torque_box(p: &QpProblem, inp: &CycleInput, i: usize) -> (f64, f64) {
    let d = p.dtau_max(i);
    (
        p.tau_min[i].max(inp.tau_prev[i] - d),
        p.tau_max[i].min(inp.tau_prev[i] + d),
    )
}

/// Largest violation of the torque box ∩ rate box [N·m].
pub fn box_violation(p: &QpProblem, inp: &CycleInput, tau: &DVector<f64>) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..inp.n() {
        let (lo, hi) = torque_box(p, inp, i);
        worst = worst.max(lo - tau[i]).max(tau[i] - hi);
    }
    worst
}

/// Safety residual J_O q̈ + J̇_O q̇ − a_O*.
pub fn safety_residual(inp: &CycleInput, tau: &DVector<f64>) -> DVector<f64> {
    let a = qdd(inp, tau);
    &inp.safety.jacobian * a + &inp.safety.jdot_qdot - &inp.safety.acc_des
}

/// Task residual J_T q̈ + J̇_T q̇ − ẍ*.
pub fn task_residual(inp: &CycleInput, tau: &DVector<f64>) -> DVector<f64> {
    let a = qdd(inp, tau);
    &inp.task.jacobian * a + &inp.task.jdot_qdot - &inp.task.acc_des
}

/// W_T-weighted task objective ½ eᵀ W e.
pub fn task_objective(inp: &CycleInput, tau: &DVector<f64>) -> f64 {
    let e = task_residual(inp, tau);
    0.5 * e.dot(&(&inp.task.weight * &e))
}

/// A synthetic WAM-sized model whose M(q), h(q, q̇), J_T(q), J_O(q) are smooth in q, so that a
/// closed loop on it produces consistent state sequences ("recorded" states).
pub struct SynthModel {
    n: usize,
    mt: usize,
    s: Vec<f64>,
    phi: DMatrix<f64>,
    grav: Vec<f64>,
    psi: Vec<f64>,
    ja: DMatrix<f64>,
    jphi: DMatrix<f64>,
    oa: DMatrix<f64>,
    ophi: DMatrix<f64>,
}

impl SynthModel {
    pub fn new(r: &mut StdRng, n: usize, mt: usize) -> Self {
        let s = (0..n)
            .map(|i| (w7(&ARMATURE, i) + w7(&LINK_DIAG, i) * (0.5 + r.random::<f64>())).sqrt())
            .collect();
        let k = 2 + (r.random::<f64>() * (n - 2) as f64) as usize;
        Self {
            n,
            mt,
            s,
            phi: DMatrix::from_fn(n, n, |_, _| std::f64::consts::TAU * r.random::<f64>()),
            grav: (0..n).map(|i| w7(&GRAVITY, i)).collect(),
            psi: (0..n)
                .map(|_| std::f64::consts::TAU * r.random::<f64>())
                .collect(),
            ja: DMatrix::from_fn(
                mt,
                n,
                |i, _| if i < 3 { 0.4 } else { 0.8 } * (0.5 + r.random::<f64>()),
            ),
            jphi: DMatrix::from_fn(mt, n, |_, _| std::f64::consts::TAU * r.random::<f64>()),
            oa: DMatrix::from_fn(3, n, |_, j| {
                if j < k {
                    0.3 * (0.5 + r.random::<f64>())
                } else {
                    0.0
                }
            }),
            ophi: DMatrix::from_fn(3, n, |_, _| std::f64::consts::TAU * r.random::<f64>()),
        }
    }

    /// Writes M, h, J_T, J̇_T q̇, J_O, J̇_O q̇ at (q, q̇) into `inp`.
    pub fn fill_model(&self, inp: &mut CycleInput) {
        let (n, mt) = (self.n, self.mt);
        let rho = 0.6 / (n - 1) as f64;
        for i in 0..n {
            for j in 0..n {
                let k = if i == j {
                    1.0
                } else {
                    rho * (inp.q[i] + inp.q[j] + self.phi[(i.min(j), i.max(j))]).sin()
                };
                inp.mass[(i, j)] = self.s[i] * self.s[j] * k;
            }
        }
        for i in 0..n {
            let prev = if i > 0 { inp.q[i - 1] } else { 0.0 };
            let coriolis = 0.05 * self.s[i] * self.s[i] * inp.qdot[i] * inp.qdot[(i + 1) % n];
            inp.bias[i] = self.grav[i] * (inp.q[i] + self.psi[i]).sin() * prev.cos() + coriolis;
        }
        for i in 0..mt {
            let mut jd = 0.0;
            for j in 0..n {
                let a = inp.q[j] + self.jphi[(i, j)];
                inp.task.jacobian[(i, j)] = self.ja[(i, j)] * a.cos();
                jd -= self.ja[(i, j)] * a.sin() * inp.qdot[j] * inp.qdot[j];
            }
            inp.task.jdot_qdot[i] = jd;
        }
        for i in 0..3 {
            let mut jd = 0.0;
            for j in 0..n {
                let a = inp.q[j] + self.ophi[(i, j)];
                inp.safety.jacobian[(i, j)] = self.oa[(i, j)] * a.cos();
                jd -= self.oa[(i, j)] * a.sin() * inp.qdot[j] * inp.qdot[j];
            }
            inp.safety.jdot_qdot[i] = jd;
        }
    }
}

/// Runs `steps` cycles of a closed loop on a synthetic model with `ctrl` (built with
/// [`record_problem`], or any problem of the same dimensions: the step is the problem's),
/// tracking a smooth task reference, with a user passing by (activity peaking mid-run) and, if
/// asked, the barrier on; returns every cycle's input.
pub fn record(
    seed: u64,
    steps: usize,
    ctrl: &mut tact_qp::QpController,
    barrier: bool,
) -> Vec<CycleInput> {
    let mut r = rng(seed);
    let (n, mt) = (ctrl.n(), ctrl.task_dim());
    let model = SynthModel::new(&mut r, n, mt);
    let mut inp = CycleInput::new(n, mt);
    let dt = ctrl.problem().dt;
    for i in 0..n {
        let (qmin, qmax) = (w7(&Q_MIN, i), w7(&Q_MAX, i));
        inp.q[i] = qmin + (qmax - qmin) * (0.3 + 0.4 * r.random::<f64>());
        inp.posture.q_rest[i] = inp.q[i];
    }
    model.fill_model(&mut inp);
    inp.tau_prev.copy_from(&inp.bias);
    let wq = random_orthogonal(&mut r, mt);
    let amp: Vec<f64> = (0..mt)
        .map(|i| if i < 3 { 0.05 } else { 0.1 } * (0.5 + r.random::<f64>()))
        .collect();
    let ph: Vec<f64> = (0..mt)
        .map(|_| std::f64::consts::TAU * r.random::<f64>())
        .collect();
    let mut dir = [normal(&mut r), normal(&mut r), normal(&mut r)];
    let dn = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
    dir.iter_mut().for_each(|v| *v /= dn);
    let mut x = DVector::<f64>::zeros(mt);
    let mut out = Vec::with_capacity(steps);
    let t_total = steps as f64 * dt;
    for k in 0..steps {
        let t = k as f64 * dt;
        model.fill_model(&mut inp);
        let xd = &inp.task.jacobian * &inp.qdot;
        let w = std::f64::consts::TAU * 0.5;
        for i in 0..mt {
            let xr = amp[i] * ((w * t + ph[i]).sin() - ph[i].sin());
            let vr = amp[i] * w * (w * t + ph[i]).cos();
            let ar = -amp[i] * w * w * (w * t + ph[i]).sin();
            inp.task.acc_des[i] = ar + 100.0 * (xr - x[i]) + 20.0 * (vr - xd[i]);
        }
        let lam = DVector::from_fn(mt, |i, _| {
            0.3 + 0.7 * (0.5 + 0.5 * (3.0 * t + i as f64).sin())
        });
        let wt = &wq * DMatrix::from_diagonal(&lam) * wq.transpose();
        inp.task.weight.copy_from(&((&wt + wt.transpose()) * 0.5));
        let act = (-((t - 0.5 * t_total) / (0.15 * t_total)).powi(2)).exp();
        inp.safety.activity = act;
        for i in 0..3 {
            inp.safety.acc_des[i] = act * 6.0 * dir[i];
            inp.barrier.normal[i] = dir[i];
        }
        inp.barrier.enabled = barrier;
        inp.barrier.distance = 0.6 - 0.4 * act;
        inp.tau_fallback.copy_from(&inp.bias);
        out.push(inp.clone());
        let tau = ctrl.solve(&inp).clone();
        let a = qdd(&inp, &tau);
        for i in 0..n {
            inp.qdot[i] += a[i] * dt;
            inp.q[i] += inp.qdot[i] * dt;
        }
        x += &inp.task.jacobian * &inp.qdot * dt;
        inp.tau_prev.copy_from(&tau);
    }
    out
}

/// Test settings: no wall-clock limit (the iteration limit still applies), so that a loaded test
/// machine cannot turn a preempted solve into a timeout; the timeout path has its own test.
pub fn settings(res: Resolution) -> QpSettings {
    let mut s = QpSettings::default();
    s.resolution = res;
    s.solver.time_limit = f64::INFINITY;
    s
}

pub fn in_box(p: &QpProblem, inp: &CycleInput, tau: &DVector<f64>) -> bool {
    tau.iter().all(|v| v.is_finite()) && box_violation(p, inp, tau) <= 0.0
}
