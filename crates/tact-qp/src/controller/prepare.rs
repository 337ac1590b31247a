use super::*;

impl QpController {
    pub(super) fn prepare(&mut self, inp: &CycleInput) -> Result<(), FallbackKind> {
        let s = &self.settings;
        let pr = &mut self.pr;
        let (n, mt) = (pr.n, pr.mt);
        pr.oneside = false;
        pr.s2_star = 0.0;
        pr.kappa_per_sigma = s.tolerances.violation_margin / s.tolerances.soft_margin;
        if !inp.has_shape(n, mt) {
            return Err(FallbackKind::InvalidInput);
        }
        let fv = |v: &DVector<f64>| v.iter().all(|x| x.is_finite());
        let fm = |v: &DMatrix<f64>| v.iter().all(|x| x.is_finite());
        let nn = |v: &DVector<f64>| v.iter().all(|x| !x.is_nan());
        let finite = inp.dt.is_finite()
            && fm(&inp.mass)
            && fv(&inp.bias)
            && fv(&inp.q)
            && fv(&inp.qdot)
            && fv(&inp.tau_prev)
            && nn(&inp.tau_min)
            && nn(&inp.tau_max)
            && nn(&inp.dtau_max)
            && nn(&inp.q_min)
            && nn(&inp.q_max)
            && nn(&inp.qdot_max)
            && fm(&inp.task.jacobian)
            && fv(&inp.task.jdot_qdot)
            && fv(&inp.task.acc_des)
            && fm(&inp.task.weight)
            && fm(&inp.safety.jacobian)
            && fv(&inp.safety.jdot_qdot)
            && fv(&inp.safety.acc_des)
            && fv(&inp.safety.direction)
            && inp.safety.activity.is_finite()
            && fv(&inp.posture.q_rest)
            && fv(&inp.posture.stiffness)
            && fv(&inp.posture.damping);
        let b = &inp.barrier;
        let bfinite = !b.enabled
            || (b.distance.is_finite()
                && fv(&b.normal)
                && b.d_min.is_finite()
                && b.k0.is_finite()
                && b.k1.is_finite()
                && fv(&b.head_velocity));
        if !finite || !bfinite {
            return Err(FallbackKind::NonFiniteInput);
        }
        let bad = FallbackKind::InvalidInput;
        if inp.dt <= 0.0 {
            return Err(bad);
        }
        for i in 0..n {
            let (tmin, tmax) = (inp.tau_min[i], inp.tau_max[i]);
            let (qmin, qmax) = (inp.q_min[i], inp.q_max[i]);
            if tmin == f64::INFINITY || tmax == f64::NEG_INFINITY || tmin > tmax {
                return Err(bad);
            }
            if qmin == f64::INFINITY || qmax == f64::NEG_INFINITY || qmin > qmax {
                return Err(bad);
            }
            if inp.qdot_max[i] < 0.0 || inp.dtau_max[i] < 0.0 {
                return Err(bad);
            }
        }
        // Dynamics: M = L Lᵀ, M⁻¹.
        let mscale = (0..n).fold(0.0f64, |a, i| a.max(inp.mass[(i, i)].abs()));
        if !is_symmetric(&inp.mass, n, 1e-8) || mscale <= 0.0 {
            return Err(bad);
        }
        pr.chol_m.copy_from(&inp.mass);
        if !cholesky(&mut pr.chol_m, n) {
            return Err(bad);
        }
        pr.minv.fill(0.0);
        for j in 0..n {
            pr.minv[(j, j)] = 1.0;
            let col = &mut pr.minv.as_mut_slice()[j * n..(j + 1) * n];
            cholesky_solve(&pr.chol_m, n, col);
        }
        // Task weight W_T = L Lᵀ.
        if !is_symmetric(&inp.task.weight, mt, 1e-8) {
            return Err(bad);
        }
        pr.lw.copy_from(&inp.task.weight);
        if !cholesky(&mut pr.lw, mt) {
            return Err(bad);
        }
        // Torque box ∩ rate box, and the scaling τ = c + w u.
        for i in 0..n {
            let (tmin, tmax) = (inp.tau_min[i], inp.tau_max[i]);
            let (tp, d) = (inp.tau_prev[i], inp.dtau_max[i]);
            let (mut lo, mut hi) = (tmin.max(tp - d), tmax.min(tp + d));
            if lo > hi {
                // τ_prev is outside the torque box by more than Δτ_max: the torque box wins.
                self.tel.rate_limit_relaxed = true;
                if tp > tmax {
                    (lo, hi) = (tmax, tmax);
                } else {
                    (lo, hi) = (tmin, tmin);
                }
            }
            pr.lo[i] = lo;
            pr.hi[i] = hi;
            match (lo.is_finite(), hi.is_finite()) {
                (true, true) => {
                    pr.c[i] = 0.5 * (lo + hi);
                    pr.w[i] = 0.5 * (hi - lo);
                    pr.ulb[i] = -1.0;
                    pr.uub[i] = 1.0;
                }
                (true, false) => {
                    pr.c[i] = lo;
                    pr.w[i] = s.torque_scale;
                    pr.ulb[i] = 0.0;
                    pr.uub[i] = f64::INFINITY;
                }
                (false, true) => {
                    pr.c[i] = hi;
                    pr.w[i] = s.torque_scale;
                    pr.ulb[i] = f64::NEG_INFINITY;
                    pr.uub[i] = 0.0;
                }
                (false, false) => {
                    pr.c[i] = inp.bias[i];
                    pr.w[i] = s.torque_scale;
                    pr.ulb[i] = f64::NEG_INFINITY;
                    pr.uub[i] = f64::INFINITY;
                }
            }
        }
        for i in 0..n {
            for j in 0..n {
                pr.t[(i, j)] = pr.minv[(i, j)] * pr.w[j];
            }
        }
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..n {
                acc += pr.minv[(i, j)] * (pr.c[j] - inp.bias[j]);
            }
            pr.d0[i] = acc;
        }
        // Next-step joint limits on q̈: q̇⁺ = q̇ + q̈ dt, q⁺ = q + q̇⁺ dt (and the damper).
        let dt = inp.dt;
        let (damper, speed_damper) = match s.joint_limits {
            JointLimitForm::NextStep => (None, None),
            JointLimitForm::Damper { gain, speed_gain } => (Some(gain), Some(speed_gain)),
        };
        for i in 0..n {
            let (q, qd, vmax) = (inp.q[i], inp.qdot[i], inp.qdot_max[i]);
            let mut lo = f64::NEG_INFINITY;
            let mut hi = f64::INFINITY;
            if vmax.is_finite() {
                lo = lo.max((-vmax - qd) / dt);
                hi = hi.min((vmax - qd) / dt);
                let kv = match speed_damper {
                    Some(Some(k)) => k,
                    // √(j / (2 q̇_max)), j = Δτ_max (M⁻¹)_ii / dt.
                    Some(None) if vmax > 0.0 => {
                        (inp.dtau_max[i] * pr.minv[(i, i)] / dt / (2.0 * vmax)).sqrt()
                    }
                    _ => f64::INFINITY,
                };
                if kv.is_finite() {
                    // q̈ ≤ k_v (q̇_max − q̇): the speed limit is approached exponentially.
                    lo = lo.max(kv * (-vmax - qd));
                    hi = hi.min(kv * (vmax - qd));
                }
            }
            if inp.q_min[i].is_finite() {
                lo = lo.max((inp.q_min[i] - q - qd * dt) / (dt * dt));
                if let Some(k) = damper {
                    // q̇⁺ ≥ −k (q⁺ − q_min), q⁺ = q + q̇⁺ dt.
                    lo = lo.max((-k * (q + qd * dt - inp.q_min[i]) - qd) / (dt * (1.0 + k * dt)));
                }
            }
            if inp.q_max[i].is_finite() {
                hi = hi.min((inp.q_max[i] - q - qd * dt) / (dt * dt));
                if let Some(k) = damper {
                    // q̇⁺ ≤ k (q_max − q⁺).
                    hi = hi.min((k * (inp.q_max[i] - q - qd * dt) - qd) / (dt * (1.0 + k * dt)));
                }
            }
            pr.acc_lo[i] = lo;
            pr.acc_hi[i] = hi;
        }
        // Level-1 rows over u, normalised, with the rows the box makes redundant dropped.
        // Extreme values of a row a·u over the box.
        let range = |pr: &Prepared, row: &dyn Fn(usize) -> f64| -> (f64, f64) {
            let (mut mn, mut mx) = (0.0, 0.0);
            for j in 0..pr.n {
                let a = row(j);
                if a > 0.0 {
                    mx += a * pr.uub[j];
                    mn += a * pr.ulb[j];
                } else if a < 0.0 {
                    mx += a * pr.ulb[j];
                    mn += a * pr.uub[j];
                }
            }
            (mn, mx)
        };
        for i in 0..n {
            let nu = (0..n).map(|j| pr.t[(i, j)].powi(2)).sum::<f64>().sqrt();
            let (mn, mx) = range(pr, &|j| pr.t[(i, j)]);
            let up_b = pr.acc_hi[i] - pr.d0[i];
            let lo_b = pr.acc_lo[i] - pr.d0[i];
            let up_on = nu > 0.0 && up_b.is_finite() && !(mx <= up_b);
            let lo_on = nu > 0.0 && lo_b.is_finite() && !(mn >= lo_b);
            pr.soft_on[i] = up_on;
            pr.soft_on[n + i] = lo_on;
            for j in 0..n {
                pr.soft_a[(i, j)] = if up_on { pr.t[(i, j)] / nu } else { 0.0 };
                pr.soft_a[(n + i, j)] = if lo_on { -pr.t[(i, j)] / nu } else { 0.0 };
            }
            pr.soft_b[i] = if up_on { up_b / nu } else { 1.0 };
            pr.soft_b[n + i] = if lo_on { -lo_b / nu } else { 1.0 };
        }
        // Barrier: h = d − d_min, ḣ = nᵀ(J_O q̇ − ẋ_U), ḧ ≈ nᵀ(J_O q̈ + J̇_O q̇) ≥ −k1 ḣ − k0 h.
        let rb = 2 * n;
        pr.soft_on[rb] = false;
        pr.soft_b[rb] = 1.0;
        for j in 0..n {
            pr.soft_a[(rb, j)] = 0.0;
        }
        if b.enabled {
            let nn2 = b.normal.norm();
            if !(nn2 > 1e-9) || b.k0 < 0.0 || b.k1 < 0.0 {
                return Err(bad);
            }
            let nrm = [b.normal[0] / nn2, b.normal[1] / nn2, b.normal[2] / nn2];
            let jo = &inp.safety.jacobian;
            for j in 0..n {
                pr.bar_a[j] = (0..NS).map(|k| nrm[k] * jo[(k, j)]).sum();
            }
            let mut hdot = 0.0;
            for k in 0..NS {
                let mut v = -b.head_velocity[k];
                for j in 0..n {
                    v += jo[(k, j)] * inp.qdot[j];
                }
                hdot += nrm[k] * v;
            }
            let ndj: f64 = (0..NS).map(|k| nrm[k] * inp.safety.jdot_qdot[k]).sum();
            let beta = -(ndj + b.k1 * hdot + b.k0 * (b.distance - b.d_min));
            // a·q̈ ≥ β  ⇔  −(a T) u ≤ −(β − a·d0).
            let a_d0: f64 = (0..n).map(|j| pr.bar_a[j] * pr.d0[j]).sum();
            let bound = beta - a_d0;
            let mut nu: f64 = 0.0;
            for j in 0..n {
                let v: f64 = (0..n).map(|i| pr.bar_a[i] * pr.t[(i, j)]).sum();
                pr.soft_a[(rb, j)] = v;
                nu += v * v;
            }
            let nu = nu.sqrt();
            let (mn, _) = range(pr, &|j| pr.soft_a[(rb, j)]);
            if nu > 0.0 && !(mn >= bound) {
                pr.soft_on[rb] = true;
                for j in 0..n {
                    pr.soft_a[(rb, j)] /= -nu;
                }
                pr.soft_b[rb] = -bound / nu;
            } else {
                for j in 0..n {
                    pr.soft_a[(rb, j)] = 0.0;
                }
            }
        }
        // Levels over q̈.
        let r = inp.safety.activity.clamp(0.0, 1.0);
        pr.activity = r;
        let jo = &inp.safety.jacobian;
        pr.a2.fill(0.0);
        pr.c2.iter_mut().for_each(|v| *v = 0.0);
        let mut safety_on = r > s.safety_activation && s.lowest_level >= Level::Safety;
        // The direction â: the input's, else a_O*'s.
        let dir = if inp.safety.direction.norm() > 0.0 {
            &inp.safety.direction
        } else {
            &inp.safety.acc_des
        };
        let dn = dir.norm();
        match s.safety_axes {
            SafetyAxes::Full => {
                for k in 0..NS {
                    for j in 0..n {
                        pr.a2[(k, j)] = jo[(k, j)];
                    }
                    pr.c2[k] = inp.safety.acc_des[k] - inp.safety.jdot_qdot[k];
                }
            }
            SafetyAxes::Normal | SafetyAxes::OneSided => {
                if dn > 0.0 {
                    let e = [dir[0] / dn, dir[1] / dn, dir[2] / dn];
                    for j in 0..n {
                        pr.a2[(0, j)] = (0..NS).map(|k| e[k] * jo[(k, j)]).sum();
                    }
                    pr.c2[0] = (0..NS)
                        .map(|k| e[k] * (inp.safety.acc_des[k] - inp.safety.jdot_qdot[k]))
                        .sum::<f64>();
                } else {
                    safety_on = false;
                }
            }
        }
        if !(pr.a2.norm() > 0.0) {
            safety_on = false;
        }
        pr.safety_on = safety_on;
        // Task: residual Lᵀ(J q̈ + J̇q̇ − ẍ*), W = L Lᵀ.
        let jt = &inp.task.jacobian;
        for i in 0..mt {
            for j in 0..n {
                let mut v = 0.0;
                for k in i..mt {
                    v += pr.lw[(k, i)] * jt[(k, j)];
                }
                pr.a3[(i, j)] = v;
            }
            let mut v = 0.0;
            for k in i..mt {
                v += pr.lw[(k, i)] * (inp.task.acc_des[k] - inp.task.jdot_qdot[k]);
            }
            pr.c3[i] = v;
        }
        for j in 0..n {
            pr.c4[j] = inp.posture.stiffness[j] * (inp.posture.q_rest[j] - inp.q[j])
                - inp.posture.damping[j] * inp.qdot[j];
        }
        // The same over u.
        let rows_u = |a: &DMatrix<f64>,
                      c: &[f64],
                      r: &mut DMatrix<f64>,
                      t: &mut [f64],
                      k: usize,
                      pr_t: &DMatrix<f64>,
                      d0: &[f64]| {
            for i in 0..k {
                let mut ad0 = 0.0;
                for j in 0..n {
                    let mut v = 0.0;
                    for l in 0..n {
                        v += a[(i, l)] * pr_t[(l, j)];
                    }
                    r[(i, j)] = v;
                    ad0 += a[(i, j)] * d0[j];
                }
                t[i] = c[i] - ad0;
            }
        };
        rows_u(&pr.a2, &pr.c2, &mut pr.r2, &mut pr.t2, NS, &pr.t, &pr.d0);
        // The one-sided row over u, normalised: a2 q̈ ≥ c2 with q̈ = d0 + T u.
        pr.oneside = false;
        pr.s2_star = 0.0;
        if safety_on && s.safety_axes == SafetyAxes::OneSided {
            let nu = (0..n).map(|j| pr.r2[(0, j)].powi(2)).sum::<f64>().sqrt();
            if nu > 0.0 && nu.is_finite() {
                pr.oneside = true;
                pr.snorm = nu;
                for j in 0..n {
                    pr.srow[j] = pr.r2[(0, j)] / nu;
                }
                pr.sbound = pr.t2[0] / nu;
            } else {
                // x_O cannot be moved along â by any torque: nothing to prescribe.
                pr.safety_on = false;
            }
        }
        rows_u(&pr.a3, &pr.c3, &mut pr.r3, &mut pr.t3, mt, &pr.t, &pr.d0);
        for j in 0..n {
            pr.t4[j] = pr.c4[j] - pr.d0[j];
        }
        pr.posture_inertia = s.posture_metric == PostureMetric::Inertia;
        pr.mass.copy_from(&inp.mass);
        pr.rho = s.task_damping;
        pr.hreg_ok = false;
        if pr.rho > 0.0 {
            for i in 0..n {
                for j in 0..n {
                    let mut v = 0.0;
                    for k in i..n {
                        v += pr.chol_m[(k, i)] * pr.t[(k, j)];
                    }
                    pr.rreg[(i, j)] = v;
                }
            }
        }
        if pr.posture_inertia {
            // ½‖Lᵀ(q̈ − c4)‖², M = L Lᵀ: rows Lᵀ T, targets Lᵀ t4.
            for i in 0..n {
                for j in 0..n {
                    let mut v = 0.0;
                    for k in i..n {
                        v += pr.chol_m[(k, i)] * pr.t[(k, j)];
                    }
                    pr.r4[(i, j)] = v;
                }
                let mut v = 0.0;
                for k in i..n {
                    v += pr.chol_m[(k, i)] * pr.t4[k];
                }
                pr.t4w[i] = v;
            }
        } else {
            pr.r4.copy_from(&pr.t);
            pr.t4w.copy_from_slice(&pr.t4);
        }
        pr.s_star.iter_mut().for_each(|v| *v = 0.0);
        pr.tau_prev.copy_from_slice(inp.tau_prev.as_slice());
        pr.bias.copy_from_slice(inp.bias.as_slice());
        Ok(())
    }
}
