use super::*;

impl Prepared {
    /// Records q̈⁰ = x (the closed-form hierarchy without inequalities) for the damped task level and
    /// builds its rows over u, and the factor of A3ᵀA3 + ρM.
    pub(super) fn set_damping_reference(&mut self, x: &[f64]) {
        let n = self.n;
        self.xref.copy_from_slice(x);
        for i in 0..n {
            let mut v = 0.0;
            for k in i..n {
                v += self.chol_m[(k, i)] * (x[k] - self.d0[k]);
            }
            self.treg[i] = v;
        }
        for i in 0..n {
            for j in 0..n {
                let mut h = self.rho * self.mass[(i, j)];
                for k in 0..self.mt {
                    h += self.a3[(k, i)] * self.a3[(k, j)];
                }
                self.hreg[(i, j)] = h;
            }
        }
        self.hreg_ok = cholesky(&mut self.hreg, n);
    }

    /// The damped task level's optimum with the one-sided safety row as an equality, from its
    /// unconstrained optimum q̈⁰ = x: x + λ H⁻¹cᵀ with c x = β (a rank-one step). False when H
    /// could not be factored.
    pub(super) fn damped_row_step(&self, x: &mut [f64], v: &mut [f64]) -> bool {
        let n = self.n;
        if !self.hreg_ok {
            return false;
        }
        for j in 0..n {
            v[j] = self.a2[(0, j)];
        }
        cholesky_solve(&self.hreg, n, v);
        let cv: f64 = (0..n).map(|j| self.a2[(0, j)] * v[j]).sum();
        if !(cv > 0.0) {
            return false;
        }
        let lambda = -self.qdd_safety_margin(x) / cv;
        for j in 0..n {
            x[j] += lambda * v[j];
        }
        true
    }

    /// Builds the closed-form hierarchy's null-space chain (strict mode), with the safety rows
    /// on top (as equalities) or without them.
    pub(super) fn build_chain(&mut self, rank: f64, with_safety: bool) {
        let (n, mt) = (self.n, self.mt);
        self.k2 = 0;
        self.k3 = 0;
        self.chain_safety = with_safety && self.safety_on;
        if self.chain_safety {
            self.b2.copy_from(&self.a2);
            jacobi_svd(&mut self.b2, NS, n, &mut self.v2, &mut self.s2);
            self.thr2 = rank * self.a2.norm();
            let mut r = 0;
            for k in 0..n {
                if self.s2[k] > self.thr2 {
                    for i in 0..n {
                        self.keep[(i, self.k2)] = self.v2[(i, k)];
                    }
                    self.k2 += 1;
                } else {
                    for i in 0..n {
                        self.z2[(i, r)] = self.v2[(i, k)];
                    }
                    r += 1;
                }
            }
            self.r2dim = r;
        } else {
            self.z2.fill(0.0);
            for i in 0..n {
                self.z2[(i, i)] = 1.0;
            }
            self.r2dim = n;
        }
        let r2 = self.r2dim;
        for i in 0..mt {
            for k in 0..r2 {
                let mut s = 0.0;
                for j in 0..n {
                    s += self.a3[(i, j)] * self.z2[(j, k)];
                }
                self.b3[(i, k)] = s;
            }
        }
        jacobi_svd(&mut self.b3, mt, r2, &mut self.v3, &mut self.s3);
        self.thr3 = rank * self.a3.norm();
        let mut r = 0;
        for k in 0..r2 {
            let range = self.s3[k] > self.thr3;
            let col = if range { self.k2 + self.k3 } else { r };
            for i in 0..n {
                let mut s = 0.0;
                for l in 0..r2 {
                    s += self.z2[(i, l)] * self.v3[(l, k)];
                }
                if range {
                    self.keep[(i, col)] = s;
                } else {
                    self.z3[(i, col)] = s;
                }
            }
            if range {
                self.k3 += 1;
            } else {
                r += 1;
            }
        }
        self.r3dim = r;
        if self.posture_inertia && r > 0 {
            for l in 0..r {
                for i in 0..n {
                    let mut v = 0.0;
                    for j in 0..n {
                        v += self.mass[(i, j)] * self.z3[(j, l)];
                    }
                    self.mz3[(i, l)] = v;
                }
            }
            for a in 0..r {
                for b in 0..r {
                    let mut v = 0.0;
                    for i in 0..n {
                        v += self.z3[(i, a)] * self.mz3[(i, b)];
                    }
                    self.g3[(a, b)] = v;
                }
            }
            if !cholesky(&mut self.g3, r) {
                // Cannot happen for an orthonormal Z3 and M > 0; fall back to the identity metric.
                for l in 0..r {
                    for i in 0..n {
                        self.mz3[(i, l)] = self.z3[(i, l)];
                    }
                }
                for a in 0..r {
                    for b in 0..r {
                        self.g3[(a, b)] = if a == b { 1.0 } else { 0.0 };
                    }
                }
            }
        }
    }

    /// Closed-form strict hierarchy from the anchor x (q̈), starting at level `from`: each level's
    /// least-squares optimum within the null space of the levels above (exact when no inequality
    /// binds).
    pub(super) fn cascade(
        &self,
        from: Level,
        last: Level,
        x: &mut [f64],
        y: &mut [f64],
        z: &mut [f64],
    ) {
        let (n, mt) = (self.n, self.mt);
        if from <= Level::Safety && last >= Level::Safety && self.chain_safety {
            for i in 0..NS {
                let mut s = self.c2[i];
                for j in 0..n {
                    s -= self.a2[(i, j)] * x[j];
                }
                y[i] = s;
            }
            for k in 0..n {
                if self.s2[k] > self.thr2 {
                    let mut coef = 0.0;
                    for i in 0..NS {
                        coef += self.b2[(i, k)] * y[i];
                    }
                    coef /= self.s2[k] * self.s2[k];
                    for j in 0..n {
                        x[j] += coef * self.v2[(j, k)];
                    }
                }
            }
        }
        if from <= Level::Task && last >= Level::Task {
            let r2 = self.r2dim;
            for i in 0..mt {
                let mut s = self.c3[i];
                for j in 0..n {
                    s -= self.a3[(i, j)] * x[j];
                }
                y[i] = s;
            }
            z[..r2].iter_mut().for_each(|v| *v = 0.0);
            for k in 0..r2 {
                if self.s3[k] > self.thr3 {
                    let mut coef = 0.0;
                    for i in 0..mt {
                        coef += self.b3[(i, k)] * y[i];
                    }
                    coef /= self.s3[k] * self.s3[k];
                    for l in 0..r2 {
                        z[l] += coef * self.v3[(l, k)];
                    }
                }
            }
            for j in 0..n {
                let mut s = 0.0;
                for l in 0..r2 {
                    s += self.z2[(j, l)] * z[l];
                }
                x[j] += s;
            }
        }
        if last >= Level::Posture {
            let r3 = self.r3dim;
            for j in 0..n {
                y[j] = self.c4[j] - x[j];
            }
            // min ‖x + Z3 z − c4‖² (identity), or in the metric M: z = (Z3ᵀ M Z3)⁻¹ (M Z3)ᵀ(c4 − x).
            let zmat = if self.posture_inertia {
                &self.mz3
            } else {
                &self.z3
            };
            for l in 0..r3 {
                let mut s = 0.0;
                for j in 0..n {
                    s += zmat[(j, l)] * y[j];
                }
                z[l] = s;
            }
            if self.posture_inertia && r3 > 0 {
                cholesky_solve(&self.g3, r3, &mut z[..r3]);
            }
            for j in 0..n {
                let mut s = 0.0;
                for l in 0..r3 {
                    s += self.z3[(j, l)] * z[l];
                }
                x[j] += s;
            }
        }
    }
}

impl QpController {
    /// `sc.x` = the closed-form hierarchy (current chain) from q̈ = 0, down to `last`.
    pub(super) fn closed_form(&mut self, last: Level) {
        let sc = &mut self.sc;
        sc.x.iter_mut().for_each(|v| *v = 0.0);
        self.pr
            .cascade(Level::Safety, last, &mut sc.x, &mut sc.y, &mut sc.z);
    }
}
