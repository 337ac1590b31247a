//! The QP input of a cycle, from the front end's kinematics and dynamics (see the parent module's
//! docs for what each level asks).
use std::sync::Arc;

use nalgebra::{Matrix3, Matrix6, Point3, Vector3};
use tact_robot::{collision, crba, factor, jacobian, rnea};
use tact_skill::SkillModel;

use crate::interface::Instrumented;

use super::{BARRIER_SIGMAS, Prioritized, SafetyReference, TaskMetric, TaskTarget, TaskWeight};

/// The linear rows of W_K at phase time `t` (see [`TaskWeight`]); the identity where the skill gives nothing
/// usable (a conservative weight: every direction as dear as the stiffest).
fn task_weight(skill: &SkillModel, kind: TaskWeight, t: f64) -> Matrix3<f64> {
    let mut m = [0.0; 9];
    let w = match kind {
        TaskWeight::Stiffness => skill
            .stiffness_at(t, &mut m)
            .ok()
            .map(|_| Matrix3::from_row_slice(&m) / skill.params().kp_max),
        TaskWeight::Precision => skill.covariance_at(t, &mut m).ok().and_then(|_| {
            let (_, lambda_max) = skill.lambda_range();
            let reg = skill.absolute_reg();
            let sigma = Matrix3::from_row_slice(&m);
            // A hand-built model carries no ρ: 1e-9 of Σ̂'s scale keeps the inverse defined.
            let reg = if reg.is_finite() {
                reg
            } else {
                1e-9 * sigma.trace().abs()
            };
            let precision = (sigma + reg * Matrix3::identity()).try_inverse()?;
            let scale = if lambda_max.is_finite() && lambda_max > 0.0 {
                lambda_max
            } else {
                precision.symmetric_eigen().eigenvalues.max()
            };
            Some(precision / scale)
        }),
    };
    match w {
        Some(w) if w.iter().all(|v| v.is_finite()) => w,
        _ => Matrix3::identity(),
    }
}

/// J_P (the linear rows of `scratch`, 6×n) and J̇_P q̇ of the point `point_in_link` of `link` into a
/// further barrier row, from this cycle's kinematics in `data`.
fn point_kinematics(
    robot: &tact_robot::RobotModel,
    data: &mut tact_robot::RobotData,
    link: usize,
    point_in_link: &Point3<f64>,
    scratch: &mut nalgebra::DMatrix<f64>,
    point: &mut tact_qp::BarrierPoint,
) {
    jacobian::jacobian_at_point(robot, data, link, point_in_link, scratch);
    point.jacobian.copy_from(&scratch.rows(0, 3));
    let (a, _) = jacobian::point_bias_acceleration(data, link, point_in_link);
    point.jdot_qdot.copy_from_slice(a.as_slice());
}

impl Prioritized {
    /// Fills the QP input from the front end of this cycle.
    pub(super) fn fill(&mut self, q: &[f64], qd: &[f64]) {
        let n = self.n;
        let input = &mut self.input;
        input.tau_fallback.copy_from_slice(self.front.torques());
        input.q.copy_from_slice(q);
        input.qdot.copy_from_slice(qd);
        if !self.have_rest {
            // First valid state: the rest posture.
            input.posture.q_rest.copy_from_slice(q);
            self.have_rest = true;
        }
        if !self.commanded {
            // No previous command yet: the rate limit's reference is mode (a)'s torque.
            input.tau_prev.copy_from_slice(self.front.torques());
        }
        let task = self.front.task_mut();
        let robot = Arc::clone(&task.robot);
        let (_, _, orientation, w) = task.tool_state();
        let desired = task.desired_acceleration();
        let (force, moment) = task.task_wrench();
        let target = task.target_orientation();
        let repulsion = task.repulsion();
        let risk = task.telemetry().risk;
        let closest = task.closest().copied();
        let phase_time = task.telemetry().phase_time;
        let virtual_mass = task.params.virtual_mass;
        let joint_damping = task.params.joint_damping;
        let tool = task.tool_link();
        let point = task.tool_point();
        let skill = Arc::clone(&task.skill);
        let head = task.monitor().output().head;
        let switch = task.link_switch().map(|(p, share)| (*p, share));

        // Tool: J_T and J̇_T q̇ at the controlled point, from this cycle's kinematics.
        let data = task.data_mut();
        jacobian::jacobian_at_point(&robot, data, tool, &point, &mut self.tool_jacobian);
        let (bias_lin, bias_ang) = jacobian::point_bias_acceleration(data, tool, &point);
        let m = input.task.acc_des.len();
        input
            .task
            .jacobian
            .copy_from(&self.tool_jacobian.rows(0, m));
        input
            .task
            .jdot_qdot
            .fixed_rows_mut::<3>(0)
            .copy_from(&bias_lin);
        if m == 6 {
            input
                .task
                .jdot_qdot
                .fixed_rows_mut::<3>(3)
                .copy_from(&bias_ang);
        }

        // Closest point: J_O and J̇_O q̇.
        if let Some(c) = &closest {
            jacobian::jacobian_at_point(&robot, data, c.link, &c.point_in_link, &mut self.jacobian);
            input.safety.jacobian.copy_from(&self.jacobian.rows(0, 3));
            let (a, _) = jacobian::point_bias_acceleration(data, c.link, &c.point_in_link);
            input.safety.jdot_qdot.copy_from_slice(a.as_slice());
        }

        // While f_O ramps from an old closest point (a change of link), J_old of that point, into the
        // scratch (the safety row keeps the new point's J_O).
        let old_share = match &switch {
            Some((p, share)) if closest.is_some() => {
                jacobian::jacobian_at_point(
                    &robot,
                    data,
                    p.link,
                    &p.point_in_link,
                    &mut self.jacobian,
                );
                *share
            }
            _ => 0.0,
        };

        // Dynamics, from the kinematics the front end computed this cycle at the same q.
        input
            .mass
            .copy_from(crba::mass_matrix_at_current_kinematics(&robot, data));
        input
            .bias
            .copy_from(rnea::bias_forces_with_kinematics(&robot, data));

        // M⁻¹(J_Tᵀ F_T − D q̇) and M⁻¹ J_Oᵀ f_O. If M cannot be factored the targets become NaN and the
        // QP falls back (counted as a non-finite input).
        // tact-robot's LᵀDL in the tree's sparsity (M = Lᵀ D L; exact, as the dense Cholesky it
        // replaced, to round-off) of the M just computed.
        let factored = factor::factor_mass_matrix(&robot, data);
        let wrench = [force.x, force.y, force.z, moment.x, moment.y, moment.z];
        for (j, v) in qd.iter().enumerate().take(n) {
            let mut s = -joint_damping * v;
            for (k, f) in wrench.iter().enumerate() {
                s += self.tool_jacobian[(k, j)] * f;
            }
            self.qdd_task[j] = s;
            let mut r = 0.0;
            if closest.is_some() {
                for k in 0..3 {
                    r += ((1.0 - old_share) * input.safety.jacobian[(k, j)]
                        + old_share * self.jacobian[(k, j)])
                        * repulsion[k];
                }
            }
            self.qdd_repulsion[j] = r;
        }
        if factored {
            factor::solve(data, self.qdd_task.as_mut_slice());
            factor::solve(data, self.qdd_repulsion.as_mut_slice());
        } else {
            self.qdd_task.fill(f64::NAN);
            self.qdd_repulsion.fill(f64::NAN);
        }

        // Task target and weight.
        match self.params.task_target {
            TaskTarget::Wrench => {
                for i in 0..m {
                    let mut a = input.task.jdot_qdot[i];
                    for j in 0..n {
                        a += self.tool_jacobian[(i, j)] * self.qdd_task[j];
                    }
                    input.task.acc_des[i] = a;
                }
            }
            TaskTarget::Acceleration => {
                input
                    .task
                    .acc_des
                    .fixed_rows_mut::<3>(0)
                    .copy_from(&desired);
                if m == 6 {
                    let (kw, dw) = self.params.orientation_gains;
                    let e = target.map_or(Vector3::zeros(), |t| {
                        crate::orientation::orientation_error(&orientation, &t)
                    });
                    input
                        .task
                        .acc_des
                        .fixed_rows_mut::<3>(3)
                        .copy_from(&(kw * e - dw * w));
                }
            }
        }
        // W_K = blockdiag(W_lin, w_o I).
        let khat = task_weight(&skill, self.params.task_weight, phase_time);
        let wo = self.params.orientation_weight;
        match self.params.task_metric {
            TaskMetric::Plain => {
                input.task.weight.fill(0.0);
                input
                    .task
                    .weight
                    .fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&khat);
                for i in 3..m {
                    input.task.weight[(i, i)] = wo;
                }
            }
            TaskMetric::Inertia => {
                // W_T = S (Λ/m_T) S, S = W_K^{1/2}, Λ = (J_T M⁻¹ J_Tᵀ)⁻¹.
                let eig = khat.symmetric_eigen();
                let sk = eig.eigenvectors
                    * Matrix3::from_diagonal(&eig.eigenvalues.map(|v| v.max(0.0).sqrt()))
                    * eig.eigenvectors.transpose();
                // Y = U⁻ᵀ J_Tᵀ (n×m) with M = UᵀU, A = Yᵀ Y = J_T M⁻¹ J_Tᵀ.
                for i in 0..m {
                    for j in 0..n {
                        self.y[(j, i)] = self.tool_jacobian[(i, j)];
                    }
                    if factored {
                        factor::half_solve(data, &mut self.y.as_mut_slice()[i * n..(i + 1) * n]);
                    }
                }
                let mut lam = Matrix6::<f64>::zeros();
                for a in 0..m {
                    for b in 0..=a {
                        let v: f64 = (0..n).map(|j| self.y[(j, a)] * self.y[(j, b)]).sum();
                        lam[(a, b)] = v;
                        lam[(b, a)] = v;
                    }
                }
                // Λ = A⁻¹, with A regularised by 1e-9 of its largest diagonal (near a singular J_T
                // Λ is large along the lost direction: the task is dear to violate there).
                let dmax = (0..m).fold(0.0f64, |x, i| x.max(lam[(i, i)]));
                for i in 0..m {
                    lam[(i, i)] += 1e-9 * dmax;
                }
                let inv = lam.fixed_view::<6, 6>(0, 0).into_owned();
                let inv = if m == 6 {
                    inv.try_inverse()
                } else {
                    inv.fixed_view::<3, 3>(0, 0)
                        .into_owned()
                        .try_inverse()
                        .map(|i3| {
                            let mut z = Matrix6::zeros();
                            z.fixed_view_mut::<3, 3>(0, 0).copy_from(&i3);
                            z
                        })
                };
                let mut sm = Matrix6::<f64>::zeros();
                sm.fixed_view_mut::<3, 3>(0, 0).copy_from(&sk);
                for i in 3..6 {
                    sm[(i, i)] = wo.sqrt();
                }
                let w = match inv {
                    Some(l) if l.iter().all(|v| v.is_finite()) => sm * (l / virtual_mass) * sm,
                    _ => Matrix6::from_element(f64::NAN),
                };
                for a in 0..m {
                    for b in 0..m {
                        input.task.weight[(a, b)] = 0.5 * (w[(a, b)] + w[(b, a)]);
                    }
                }
            }
        }

        // Safety and barrier at x_O.
        match closest {
            Some(c) => {
                let mut reference = Vector3::zeros();
                for (k, r) in reference.iter_mut().enumerate() {
                    *r = match self.params.safety_reference {
                        SafetyReference::Superposition => {
                            let mut a = input.safety.jdot_qdot[k];
                            for j in 0..n {
                                a += input.safety.jacobian[(k, j)]
                                    * (self.qdd_task[j] + self.qdd_repulsion[j]);
                            }
                            a
                        }
                        SafetyReference::Repulsion => (0..n)
                            .map(|j| input.safety.jacobian[(k, j)] * self.qdd_repulsion[j])
                            .sum(),
                        SafetyReference::VirtualMass => repulsion[k] / virtual_mass,
                    };
                }
                input.safety.acc_des.copy_from_slice(reference.as_slice());
                // â: along f_O, else from the head towards x_O.
                let dir = repulsion
                    .try_normalize(1e-12)
                    .unwrap_or_else(|| c.direction.into_inner());
                input.safety.direction.copy_from_slice(dir.as_slice());
                input.safety.activity = risk;
                input.barrier.enabled = self.params.barrier;
                input.barrier.normal.copy_from_slice(c.direction.as_slice());
                // The head is predicted to now (tact-risk's tracker); its error along the barrier's
                // normal has a standard deviation of at most σ_p until the next sample is due, and the
                // barrier keeps BARRIER_SIGMAS of them.
                let margin = BARRIER_SIGMAS * head.sigma;
                input.barrier.distance = (c.distance - margin).max(0.0);
                if self.params.barrier_head_velocity {
                    input
                        .barrier
                        .head_velocity
                        .copy_from_slice(head.velocity.as_slice());
                } else {
                    input.barrier.head_velocity.fill(0.0);
                }
            }
            None => {
                input.safety.activity = 0.0;
                input.safety.acc_des.fill(0.0);
                input.safety.direction.fill(0.0);
                input.barrier.enabled = false;
                input.barrier.head_velocity.fill(0.0);
            }
        }
        self.fill_barrier_links(closest.map(|c| c.link));
        self.fill_table_rows();
    }

    /// The largest demand −k₁ḣ − k₀h of the head's barrier rows (x_O's and the further links'),
    /// −∞ when none is enabled.
    fn head_barrier_demand(&self) -> f64 {
        let input = &self.input;
        let (k0, k1) = self.params.barrier_gains;
        let demand = |enabled: bool,
                      distance: f64,
                      min_distance: f64,
                      normal: &[f64],
                      jacobian: &nalgebra::DMatrix<f64>,
                      velocity: &[f64]| {
            if !enabled {
                return f64::NEG_INFINITY;
            }
            let mut hdot = 0.0;
            for k in 0..3 {
                let v: f64 = (0..self.n).map(|j| jacobian[(k, j)] * input.qdot[j]).sum();
                hdot += normal[k] * (v - velocity[k]);
            }
            -k1 * hdot - k0 * (distance - min_distance)
        };
        let b = &input.barrier;
        let links = self.params.barrier_links.min(b.points.len());
        let mut worst = demand(
            b.enabled,
            b.distance,
            self.params.barrier_distance,
            b.normal.as_slice(),
            &input.safety.jacobian,
            b.head_velocity.as_slice(),
        );
        for p in &b.points[..links] {
            worst = worst.max(demand(
                b.enabled && p.enabled,
                p.distance,
                p.min_distance,
                p.normal.as_slice(),
                &p.jacobian,
                p.obstacle_velocity.as_slice(),
            ));
        }
        worst
    }

    /// The carried object's rows against the known table (see
    /// [`super::PrioritizedParams::object_points_in_tool`]), after the further links' rows.
    fn fill_table_rows(&mut self) {
        let links = self
            .params
            .barrier_links
            .min(self.input.barrier.points.len());
        for p in self.input.barrier.points[links..].iter_mut() {
            p.enabled = false;
        }
        let Some(table) = self.params.protective.table else {
            return;
        };
        // A NaN demand (a non-finite state) imposes no table row: the cycle falls back anyway.
        let asks = self.head_barrier_demand() > 0.0;
        if !self.input.barrier.enabled || !asks {
            return;
        }
        let clearance = self.params.protective.table_clearance;
        let task = self.front.task_mut();
        let robot = Arc::clone(&task.robot);
        let tool = task.tool_link();
        let data = task.data_mut();
        let tool_in_world = *data.link_in_world(tool);
        let points = &mut self.input.barrier.points[links..];
        for (point, in_tool) in points.iter_mut().zip(&self.params.object_points_in_tool) {
            let in_tool = Point3::from(*in_tool);
            let in_world = tool_in_world * in_tool;
            let Some(height) = table.height_above(&in_world.coords, 0.0) else {
                continue;
            };
            let within = height < clearance;
            if !within {
                continue;
            }
            point_kinematics(&robot, data, tool, &in_tool, &mut self.jacobian, point);
            point.normal.copy_from_slice(&[0.0, 0.0, 1.0]);
            point.distance = height;
            point.min_distance = 0.0;
            point.obstacle_velocity.fill(0.0);
            point.enabled = true;
        }
    }

    /// The further links' barrier rows: the [`super::PrioritizedParams::barrier_links`] links
    /// nearest the head after x_O's (`closest_link`), each at its own closest point, with the
    /// margin, d_min and head velocity of x_O's row. Rows beyond the links that have geometry, and
    /// every row while the barrier is off, are disabled.
    fn fill_barrier_links(&mut self, closest_link: Option<usize>) {
        let input = &mut self.input;
        let links = self.params.barrier_links.min(input.barrier.points.len());
        input.barrier.points[..links]
            .iter_mut()
            .for_each(|p| p.enabled = false);
        let Some(x_o_link) = closest_link.filter(|_| input.barrier.enabled) else {
            return;
        };
        let task = self.front.task_mut();
        let robot = Arc::clone(&task.robot);
        let margin = task.params.collision_margin;
        let head = task.monitor().output().head;
        let Some(head_position) = head.position().copied() else {
            return;
        };
        let data = task.data_mut();
        if !collision::closest_point_per_link(
            &robot,
            data,
            &Point3::from(head_position),
            margin,
            &mut self.link_points,
        ) {
            return;
        }
        self.link_taken.iter_mut().for_each(|t| *t = false);
        if let Some(t) = self.link_taken.get_mut(x_o_link) {
            *t = true;
        }
        let sigma_margin = BARRIER_SIGMAS * head.sigma;
        for point in input.barrier.points[..links].iter_mut() {
            // The nearest link without a row (the first on a tie: deterministic) whose point a joint
            // moves: a fixed link's row (the base's) has no Jacobian and would be dropped, so it takes
            // no place.
            loop {
                let mut next: Option<tact_robot::ClosestPoint> = None;
                for (link, c) in self.link_points.iter().enumerate() {
                    if let Some(c) = c
                        && !self.link_taken[link]
                        && next.is_none_or(|n| c.distance < n.distance)
                    {
                        next = Some(*c);
                    }
                }
                let Some(c) = next else {
                    return;
                };
                self.link_taken[c.link] = true;
                point_kinematics(
                    &robot,
                    data,
                    c.link,
                    &c.point_in_link,
                    &mut self.jacobian,
                    point,
                );
                if point.jacobian.iter().all(|v| *v == 0.0) {
                    continue;
                }
                point.normal.copy_from_slice(c.direction.as_slice());
                point.distance = (c.distance - sigma_margin).max(0.0);
                point.min_distance = self.params.barrier_distance;
                point
                    .obstacle_velocity
                    .copy_from(&input.barrier.head_velocity);
                point.enabled = true;
                break;
            }
        }
    }
}
