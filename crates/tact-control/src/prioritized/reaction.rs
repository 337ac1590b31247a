//! Mode (b)'s side of the protective reaction ([`crate::protective`]): what the barrier measured in a
//! cycle, and what the reaction asks of the next cycle's QP.
use tact_robot::factor;

use nalgebra::Vector3;

use crate::protective::{BarrierReading, ProtectiveState};

use super::Prioritized;

impl Prioritized {
    /// After the cycle's QP: reads the barrier at the applied torque, advances the reaction and
    /// reports it in the telemetry.
    pub(super) fn react(&mut self) {
        if self.params.barrier {
            let reading = self.barrier_reading();
            let dt = self.front.task().params.control_period;
            let (tool, _, _, _) = self.front.task().tool_state();
            self.protective.update(dt, reading, &tool);
        }
        let telemetry = self.front.task_mut().telemetry_mut();
        telemetry.protective = self.protective.state();
        telemetry.protective_reactions = self.protective.reactions();
        telemetry.protective_counters = *self.protective.counters();
    }

    /// h = d − 3σ_p − d_min and the foreseen breach Δ/k₀, Δ the shortfall of the barrier's
    /// acceleration at the applied torque: ḧ = nᵀ(J_O M⁻¹(τ − h(q, q̇)) + J̇_O q̇) against
    /// −k₁ḣ − k₀h, with the model the QP used.
    fn barrier_reading(&mut self) -> BarrierReading {
        let input = &self.input;
        if !input.barrier.enabled {
            return BarrierReading::NONE;
        }
        let n = self.n;
        for j in 0..n {
            self.qdd_applied[j] = self.torques[j] - input.bias[j];
        }
        factor::solve(self.front.task().data(), self.qdd_applied.as_mut_slice());
        let input = &self.input;
        let (k0, k1) = self.params.barrier_gains;
        let h = input.barrier.distance - self.params.barrier_distance;
        let (mut hdot, mut acc, mut approach, mut speed_away) = (0.0, 0.0, 0.0, 0.0);
        for k in 0..3 {
            let normal = input.barrier.normal[k];
            approach += normal * input.barrier.head_velocity[k];
            let mut v = 0.0;
            let mut a = input.safety.jdot_qdot[k];
            for j in 0..n {
                v += input.safety.jacobian[(k, j)] * input.qdot[j];
                a += input.safety.jacobian[(k, j)] * self.qdd_applied[j];
            }
            speed_away += normal * v;
            hdot += normal * (v - input.barrier.head_velocity[k]);
            acc += normal * a;
        }
        // Only a demand to move away counts: while −k₁ḣ − k₀h ≤ 0 the barrier allows x_O to come
        // nearer, and a torque that a joint limit makes brake harder than that is no breach (on the
        // ironing task a joint-limit recovery with the head 0.41 m away fell 0.36 short of it). NaN (no
        // factor of M, a non-finite state) stays NaN: the reaction counts it as a breach.
        let demand = -k1 * hdot - k0 * h;
        let shortfall = demand - acc;
        let shortfall = if shortfall.is_nan() || demand.is_nan() {
            f64::NAN
        } else if demand > 0.0 && shortfall > 0.0 {
            shortfall
        } else {
            0.0
        };
        // With k₀ = 0 the barrier never settles inside: any shortfall counts in full.
        let foreseen = if k0 > 0.0 { shortfall / k0 } else { shortfall };
        // d − d_min on the geometry alone: the front end's d, without the barrier's 3σ_p.
        let geometric_margin = self
            .front
            .task()
            .closest()
            .map_or(f64::INFINITY, |c| c.distance - self.params.barrier_distance);
        BarrierReading {
            margin: h,
            geometric_margin,
            foreseen,
            approach,
            speed_away,
        }
    }

    /// Replaces the QP input's task and safety targets as the reaction's state asks (see
    /// [`crate::protective`]); nothing in Monitoring.
    pub(super) fn apply_protective(&mut self) {
        let state = self.protective.state();
        if state == ProtectiveState::Monitoring {
            return;
        }
        let (position, velocity, _, angular) = self.front.task().tool_state();
        if let Some(target) = self.protective.tool_target(&position, &velocity) {
            for k in 0..3 {
                self.input.task.acc_des[k] = target[k];
            }
        }
        // The angular rows brake too: their usual target, under `TaskTarget::Wrench`, is what the
        // task wrench's pull toward the path does to the light wrist (tens of rad/s² once the tool is
        // held off the path), which drove the wrist into its joint limits.
        if self.input.task.acc_des.len() == 6 {
            let target = self.protective.angular_target(&angular);
            for k in 0..3 {
                self.input.task.acc_des[3 + k] = target[k];
            }
        }
        let input = &mut self.input;
        if state == ProtectiveState::Retreat && input.barrier.enabled {
            // n points from the head to x_O; the retreat moves x_O along n without its part into a
            // known table (`ProtectiveReaction::retreat_direction`).
            let normal = Vector3::from_column_slice(input.barrier.normal.as_slice());
            let closest = self
                .front
                .task()
                .closest()
                .map_or(position, |c| c.point_in_world.coords);
            let direction = self
                .protective
                .retreat_direction(&normal, &closest, &position);
            let Some(direction) = direction.try_normalize(1e-3) else {
                // The only way away is into the table: no retreat row (the barrier still acts, and the
                // retreat, no longer moving away, fails).
                input.safety.activity = 0.0;
                return;
            };
            let (mut speed_away, mut head_approach) = (0.0, 0.0);
            for k in 0..3 {
                let v: f64 = (0..self.n)
                    .map(|j| input.safety.jacobian[(k, j)] * input.qdot[j])
                    .sum();
                speed_away += direction[k] * v;
                head_approach += direction[k] * input.barrier.head_velocity[k];
            }
            let a = self
                .protective
                .retreat_acceleration(speed_away, head_approach);
            for k in 0..3 {
                input.safety.direction[k] = direction[k];
                input.safety.acc_des[k] = a * direction[k];
            }
            input.safety.activity = 1.0;
        } else if matches!(state, ProtectiveState::Hold | ProtectiveState::Stop) {
            // A stop: the safety level's row would keep the arm moving (its reference is mode (a)'s
            // acceleration of x_O, the task's pull toward the path and f_O's push); the barrier, at
            // level 1, still moves it away from a head that comes nearer.
            input.safety.activity = 0.0;
        }
    }
}
