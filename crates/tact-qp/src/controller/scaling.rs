use super::*;

impl Prepared {
    /// τ = c + w ∘ u.
    pub(super) fn tau_of_u(&self, u: &[f64], tau: &mut [f64]) {
        for i in 0..self.n {
            tau[i] = self.c[i] + self.w[i] * u[i];
        }
    }

    /// u of a torque; false when a joint with a zero-width box is asked another torque.
    pub(super) fn u_of_tau(&self, tau: &[f64], u: &mut [f64]) -> bool {
        for i in 0..self.n {
            if self.w[i] > 0.0 {
                u[i] = (tau[i] - self.c[i]) / self.w[i];
            } else {
                if tau[i] != self.c[i] {
                    return false;
                }
                u[i] = 0.0;
            }
        }
        true
    }

    /// u of a torque, with u = 0 for joints whose box has zero width.
    pub(super) fn u_of_tau_lenient(&self, tau: &[f64], u: &mut [f64]) {
        for i in 0..self.n {
            u[i] = if self.w[i] > 0.0 {
                (tau[i] - self.c[i]) / self.w[i]
            } else {
                0.0
            };
        }
    }

    /// q̈ = d0 + T u.
    pub(super) fn qdd_of_u(&self, u: &[f64], x: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let mut s = self.d0[i];
            for j in 0..n {
                s += self.t[(i, j)] * u[j];
            }
            x[i] = s;
        }
    }

    /// Clamps u into the box shrunk by `shrink`.
    pub(super) fn clamp_u(&self, u: &mut [f64], shrink: f64) {
        for i in 0..self.n {
            if self.uub[i].is_finite() {
                u[i] = u[i].min(self.uub[i] - shrink);
            }
            if self.ulb[i].is_finite() {
                u[i] = u[i].max(self.ulb[i] + shrink);
            }
        }
    }
}

impl QpController {
    /// sc.tau = M sc.x + h, through the Cholesky factor M = L Lᵀ.
    pub(super) fn tau_from_x(&mut self) {
        let (pr, sc) = (&self.pr, &mut self.sc);
        let n = pr.n;
        // τ − c = M (q̈ − d0)  since q̈ = M⁻¹(τ − h) and d0 = M⁻¹(c − h).
        for i in 0..n {
            sc.z[i] = sc.x[i] - pr.d0[i];
        }
        // y = Lᵀ z, then τ − c = L y.
        for i in 0..n {
            let mut s = 0.0;
            for k in i..n {
                s += pr.chol_m[(k, i)] * sc.z[k];
            }
            sc.y[i] = s;
        }
        for i in 0..n {
            let mut s = 0.0;
            for k in 0..=i {
                s += pr.chol_m[(i, k)] * sc.y[k];
            }
            sc.tau[i] = pr.c[i] + s;
        }
    }
}
