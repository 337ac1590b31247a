//! The protective reaction of mode (b) when its distance barrier cannot be met (docs/method.md §4.10).
//!
//! The barrier h = d − 3σ_p − d_min ≥ 0 is a constraint of level 1 ([`crate::prioritized`]); level 1
//! minimises its violation under the torque and rate limits, so a barrier that cannot be met is already
//! met as nearly as the limits allow in that cycle. What the barrier alone does not define is what comes
//! next: a user walking into the arm faster than it can move away keeps the barrier infeasible while
//! the task keeps pulling the tool along its path. In the spirit of ISO/TS 15066's speed and separation
//! monitoring (a protective stop when the separation falls below the protective distance), the
//! reaction is a small state machine, [`ProtectiveReaction`]:
//!
//! * **Monitoring** (no reaction). A *breach* ends it: the barrier demands that x_O move away
//!   (−k₁ḣ − k₀h > 0) and the torque and rate limits left its acceleration
//!   ḧ ≥ −k₁ḣ − k₀h short by a Δ that would take the barrier deeper than
//!   [`ProtectiveParams::breach_tolerance`], Δ/k₀ > tol (the barrier's dynamics ḧ + k₁ḣ + k₀h = −Δ
//!   settle at h = −Δ/k₀). A head predicted inside the barrier (h < 0, e.g. while σ_p grows with no
//!   sample) whose barrier the arm can still meet is no breach: the barrier itself moves the arm out.
//! * **Retreat.** The phase clock is held (α = 0), the closest point x_O is driven away from the head
//!   along the barrier's normal n, at the head's own speed toward it plus
//!   [`ProtectiveParams::retreat_speed`] (the safety level's row nᵀẍ_O ≥ k_r(v_r − nᵀẋ_O) with
//!   v_r = max(nᵀẋ_U, 0) + retreat_speed, active whatever r: the separation grows if the arm can move
//!   that fast), and the task's linear rows brake the tool (ẍ* = −D ẋ) instead of following the path.
//!   It ends when the barrier is met again with [`ProtectiveParams::clearance`] to spare, or after
//!   [`ProtectiveParams::max_retreat_time`].
//! * **Hold** (a protective stop of category 2: controlled, with power kept). The clock stays held and
//!   the tool is held at a point, ẍ* = K(x_hold − x) − D ẋ, its rotation braked, ω̇* = −D ω (a brake alone lets the tool drift with
//!   the model's errors, 5 cm/s on the WAM), x_hold where the retreat left it and, while the head is
//!   within [`ProtectiveParams::clearance`] of the barrier, wherever the barrier moves it: no spring
//!   pulls the tool back toward a head that came near. The safety level is off (its row would
//!   keep the arm moving: its reference, mode (a)'s acceleration of x_O, carries the task's pull
//!   toward the path and f_O's push); the barrier, at level 1, still moves the arm away from a head
//!   that comes nearer. A
//!   new breach retreats again. The movement resumes (back to Monitoring) once, for
//!   [`ProtectiveParams::resume_after`] without interruption, the head has been at least
//!   [`ProtectiveParams::resume_clearance`] outside the barrier, or the barrier has been met with the
//!   head no longer approaching (toward x_O at most [`ProtectiveParams::still_speed`]): a head that
//!   stands beside the path leaves the barrier feasible, and the barrier alone then keeps it clear as
//!   the task goes on.
//!
//! The barrier stays at level 1 in every state. The reaction acts from the cycle after the one that
//! measured the breach (the shortfall is known only after that cycle's QP). Everything here is `Copy`
//! arithmetic: no allocation on the cycle.
use nalgebra::Vector3;

/// The protective reaction's parameters.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProtectiveParams {
    /// React at all (when the barrier is on). Default true.
    pub enabled: bool,
    /// How deep the barrier may be foreseen to be breached, Δ/k₀, before the reaction fires \[m\].
    /// Default 0.002.
    pub breach_tolerance: f64,
    /// How much faster than the head approaches x_O moves away from it along the barrier's normal
    /// during the retreat \[m/s\]. Default 0.25, ISO 10218-1's reduced speed.
    pub retreat_speed: f64,
    /// Gain k_r of the retreat's speed loop [1/s]. Default 20.
    pub retreat_gain: f64,
    /// The retreat ends when the barrier is met with this much to spare, h ≥ clearance \[m\]. Default
    /// 0.02.
    pub clearance: f64,
    /// Longest retreat \[s\]: then the arm holds wherever it is (the barrier still acts). Default 1.
    pub max_retreat_time: f64,
    /// The movement resumes when h ≥ resume_clearance \[m\] ... Default 0.05.
    pub resume_clearance: f64,
    /// ... for this long without interruption \[s\]. Default 0.5.
    pub resume_after: f64,
    /// A head approaching x_O at most this fast counts as no longer approaching (a standing person's
    /// sway; the resume above) \[m/s\]. Default 0.05.
    pub still_speed: f64,
    /// Stiffness K [1/s²] and damping D [1/s] of the tool's hold; D alone brakes it in the retreat.
    /// Default 100 and 20 (critically damped at 10 rad/s; D the skill's κ^V).
    pub hold_gains: (f64, f64),
}

impl Default for ProtectiveParams {
    fn default() -> Self {
        Self {
            enabled: true,
            breach_tolerance: 0.002,
            retreat_speed: 0.25,
            retreat_gain: 20.0,
            clearance: 0.02,
            max_retreat_time: 1.0,
            resume_clearance: 0.05,
            resume_after: 0.5,
            still_speed: 0.05,
            hold_gains: (100.0, 20.0),
        }
    }
}

impl ProtectiveParams {
    /// The first parameter that is not finite and ≥ 0, by name.
    pub fn invalid(&self) -> Option<(&'static str, f64)> {
        [
            ("protective.breach_tolerance", self.breach_tolerance),
            ("protective.retreat_speed", self.retreat_speed),
            ("protective.retreat_gain", self.retreat_gain),
            ("protective.clearance", self.clearance),
            ("protective.max_retreat_time", self.max_retreat_time),
            ("protective.resume_clearance", self.resume_clearance),
            ("protective.resume_after", self.resume_after),
            ("protective.still_speed", self.still_speed),
            ("protective.hold_gains.0", self.hold_gains.0),
            ("protective.hold_gains.1", self.hold_gains.1),
        ]
        .into_iter()
        .find(|(_, v)| !(v.is_finite() && *v >= 0.0))
    }
}

/// Where the protective reaction stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ProtectiveState {
    /// No reaction: the task runs (always, in the modes without a barrier).
    #[default]
    Monitoring,
    /// Moving x_O away from the head, the clock held, the tool braked.
    Retreat,
    /// Holding the tool still, the clock held, until the head is clear.
    Hold,
}

impl ProtectiveState {
    /// A log code: 0 monitoring, 1 retreat, 2 hold.
    pub fn code(self) -> f64 {
        match self {
            Self::Monitoring => 0.0,
            Self::Retreat => 1.0,
            Self::Hold => 2.0,
        }
    }
}

/// What a cycle measured of the barrier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BarrierReading {
    /// h = d − 3σ_p − d_min at the predicted head \[m\]; +∞ when no head is known.
    pub margin: f64,
    /// How deep the barrier is foreseen to be breached: Δ/k₀ for the shortfall Δ of its
    /// acceleration at the applied torque \[m\] (0 when it was met).
    pub foreseen: f64,
    /// The head's estimated speed toward x_O along the barrier's normal \[m/s\] (0 when no head).
    pub approach: f64,
}

/// The protective reaction's state machine (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProtectiveReaction {
    params: ProtectiveParams,
    state: ProtectiveState,
    /// Time in the current state \[s\].
    in_state: f64,
    /// Time the head has been beyond the resume clearance, in Hold \[s\].
    clear_for: f64,
    hold_point: Vector3<f64>,
    reactions: u64,
}

impl ProtectiveReaction {
    /// Monitoring, no reaction yet.
    pub fn new(params: ProtectiveParams) -> Self {
        Self {
            params,
            state: ProtectiveState::Monitoring,
            in_state: 0.0,
            clear_for: 0.0,
            hold_point: Vector3::zeros(),
            reactions: 0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &ProtectiveParams {
        &self.params
    }

    /// The current state.
    pub fn state(&self) -> ProtectiveState {
        self.state
    }

    /// Whether the phase clock is to be held (Retreat or Hold).
    pub fn holds_clock(&self) -> bool {
        self.state != ProtectiveState::Monitoring
    }

    /// Where Hold keeps the tool \[m\].
    pub fn hold_point(&self) -> Vector3<f64> {
        self.hold_point
    }

    /// How often the reaction fired (Monitoring → Retreat) since construction or [`Self::reset`].
    pub fn reactions(&self) -> u64 {
        self.reactions
    }

    /// Back to Monitoring, the count at 0.
    pub fn reset(&mut self) {
        *self = Self::new(self.params);
    }

    /// The transition after a cycle of `dt` seconds that measured `reading`, with the tool at
    /// `tool_position`. Non-finite readings count as a breach (conservative).
    pub fn update(&mut self, dt: f64, reading: BarrierReading, tool_position: &Vector3<f64>) {
        if !self.params.enabled {
            return;
        }
        let p = self.params;
        let dt = if dt.is_finite() && dt > 0.0 { dt } else { 0.0 };
        let breach = reading.margin.is_nan()
            || reading.foreseen.is_nan()
            || reading.foreseen > p.breach_tolerance;
        self.in_state += dt;
        match self.state {
            ProtectiveState::Monitoring if breach => {
                self.reactions += 1;
                self.enter(ProtectiveState::Retreat, tool_position);
            }
            ProtectiveState::Monitoring => {}
            ProtectiveState::Retreat => {
                let clear = !breach && reading.margin >= p.clearance;
                if clear || self.in_state >= p.max_retreat_time {
                    self.enter(ProtectiveState::Hold, tool_position);
                }
            }
            ProtectiveState::Hold if breach => self.enter(ProtectiveState::Retreat, tool_position),
            ProtectiveState::Hold => {
                if reading.margin < p.clearance {
                    self.anchor(tool_position);
                }
                // The barrier met (no breach) with the head standing: it stays feasible as the task goes
                // on. (A margin test here would hang on σ_p, which swells by centimetres with every frame a
                // lossy motion capture drops.)
                let still = !breach && reading.approach <= p.still_speed;
                if reading.margin >= p.resume_clearance || still {
                    self.clear_for += dt;
                } else {
                    self.clear_for = 0.0;
                }
                if self.clear_for >= p.resume_after {
                    self.enter(ProtectiveState::Monitoring, tool_position);
                }
            }
        }
    }

    fn enter(&mut self, state: ProtectiveState, tool_position: &Vector3<f64>) {
        self.state = state;
        self.in_state = 0.0;
        self.clear_for = 0.0;
        if state == ProtectiveState::Hold {
            self.anchor(tool_position);
        }
    }

    fn anchor(&mut self, tool_position: &Vector3<f64>) {
        if tool_position.iter().all(|v| v.is_finite()) {
            self.hold_point = *tool_position;
        }
    }

    /// The retreat's acceleration of x_O along the normal, k_r(v_r − v_O) with
    /// v_r = max(v_U, 0) + retreat_speed, for x_O's speed `speed_away` from the head and the head's
    /// speed `head_approach` toward x_O (both along the normal) \[m/s²\].
    pub fn retreat_acceleration(&self, speed_away: f64, head_approach: f64) -> f64 {
        let p = &self.params;
        let target = head_approach.max(0.0) + p.retreat_speed;
        let a = p.retreat_gain * (target - speed_away);
        if a.is_finite() { a } else { 0.0 }
    }

    /// The tool's angular target in Retreat and Hold, the brake −D ω \[rad/s²\].
    pub fn angular_target(&self, angular_velocity: &Vector3<f64>) -> Vector3<f64> {
        let target = -self.params.hold_gains.1 * angular_velocity;
        if target.iter().all(|v| v.is_finite()) {
            target
        } else {
            Vector3::zeros()
        }
    }

    /// The tool's linear target in Retreat (the brake −D ẋ) and Hold (K(x_hold − x) − D ẋ); `None` in
    /// Monitoring \[m/s²\].
    pub fn tool_target(
        &self,
        position: &Vector3<f64>,
        velocity: &Vector3<f64>,
    ) -> Option<Vector3<f64>> {
        let (k, d) = self.params.hold_gains;
        let target = match self.state {
            ProtectiveState::Monitoring => return None,
            ProtectiveState::Retreat => -d * velocity,
            ProtectiveState::Hold => k * (self.hold_point - position) - d * velocity,
        };
        Some(if target.iter().all(|v| v.is_finite()) {
            target
        } else {
            Vector3::zeros()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-3;

    /// A barrier met (`foreseen` 0) at margin h, or, for h < 0, short by Δ = −k₀h (k₀ = 100).
    fn reading(margin: f64) -> BarrierReading {
        BarrierReading {
            margin,
            foreseen: (-margin).max(0.0),
            approach: 1.0,
        }
    }

    fn run(r: &mut ProtectiveReaction, cycles: usize, reading: BarrierReading) {
        for _ in 0..cycles {
            r.update(DT, reading, &Vector3::new(0.1, 0.2, 0.3));
        }
    }

    #[test]
    fn a_breach_retreats_then_holds_then_resumes() {
        let mut r = ProtectiveReaction::new(ProtectiveParams::default());
        run(&mut r, 100, reading(0.05));
        assert_eq!(r.state(), ProtectiveState::Monitoring);
        // Foreseen 1 mm deep: within the tolerance; deep inside but met: no breach either.
        run(&mut r, 10, reading(-0.001));
        let met_inside = BarrierReading {
            margin: -0.05,
            foreseen: 0.0,
            approach: 1.0,
        };
        run(&mut r, 10, met_inside);
        assert_eq!(r.state(), ProtectiveState::Monitoring);
        run(&mut r, 1, reading(-0.003));
        assert_eq!((r.state(), r.reactions()), (ProtectiveState::Retreat, 1));
        assert!(r.holds_clock());
        // Met again but within the clearance: still retreating; then clear: hold where the tool is.
        run(&mut r, 50, reading(0.01));
        assert_eq!(r.state(), ProtectiveState::Retreat);
        run(&mut r, 1, reading(0.03));
        assert_eq!(r.state(), ProtectiveState::Hold);
        // Clear for 0.3 s, then interrupted: the 0.5 s count restarts.
        run(&mut r, 300, reading(0.2));
        run(&mut r, 1, reading(0.04));
        run(&mut r, 499, reading(0.2));
        assert_eq!(r.state(), ProtectiveState::Hold);
        run(&mut r, 1, reading(0.2));
        assert_eq!(r.state(), ProtectiveState::Monitoring);
        assert!(!r.holds_clock());
        assert_eq!(r.reactions(), 1);
    }

    #[test]
    fn a_foreseen_breach_fires_and_a_retreat_is_bounded_in_time() {
        let mut r = ProtectiveReaction::new(ProtectiveParams::default());
        let foreseen = BarrierReading {
            margin: 0.1,
            foreseen: 0.004,
            approach: 1.0,
        };
        run(&mut r, 1, foreseen);
        assert_eq!(r.state(), ProtectiveState::Retreat);
        // Still breached after the longest retreat: hold, then a new breach retreats again (same count).
        run(&mut r, 1000, foreseen);
        assert_eq!(r.state(), ProtectiveState::Hold);
        run(&mut r, 1, foreseen);
        assert_eq!((r.state(), r.reactions()), (ProtectiveState::Retreat, 1));
    }

    #[test]
    fn non_finite_readings_are_breaches_and_disabled_never_reacts() {
        let mut r = ProtectiveReaction::new(ProtectiveParams::default());
        run(
            &mut r,
            1,
            BarrierReading {
                margin: f64::NAN,
                foreseen: f64::NAN,
                approach: f64::NAN,
            },
        );
        assert_eq!(r.state(), ProtectiveState::Retreat);
        let mut off = ProtectiveReaction::new(ProtectiveParams {
            enabled: false,
            ..ProtectiveParams::default()
        });
        run(&mut off, 10, reading(-1.0));
        assert_eq!(
            (off.state(), off.reactions()),
            (ProtectiveState::Monitoring, 0)
        );
        r.reset();
        assert_eq!((r.state(), r.reactions()), (ProtectiveState::Monitoring, 0));
    }

    #[test]
    fn targets_brake_hold_and_retreat_faster_than_the_head() {
        let mut r = ProtectiveReaction::new(ProtectiveParams::default());
        let (x, v) = (Vector3::zeros(), Vector3::new(0.1, 0.0, 0.0));
        assert_eq!(r.tool_target(&x, &v), None);
        r.update(DT, reading(-0.01), &x);
        assert_eq!(r.tool_target(&x, &v), Some(Vector3::new(-2.0, 0.0, 0.0)));
        // 20·(0.25 − 0.05) with the head receding, 20·(1 + 0.25 − 0.05) with it approaching at 1 m/s.
        assert!((r.retreat_acceleration(0.05, -0.3) - 4.0).abs() < 1e-12);
        assert!((r.retreat_acceleration(0.05, 1.0) - 24.0).abs() < 1e-12);
        let entered = Vector3::new(0.01, 0.0, 0.0);
        r.update(DT, reading(0.05), &entered);
        assert_eq!(r.state(), ProtectiveState::Hold);
        let hold = r.tool_target(&x, &Vector3::zeros()).unwrap();
        assert!((hold - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
        // Clear of the barrier the point stays; near it, it follows the tool.
        r.update(DT, reading(0.05), &Vector3::new(0.5, 0.0, 0.0));
        assert_eq!(r.hold_point(), entered);
        let pushed = Vector3::new(0.02, 0.0, 0.0);
        r.update(DT, reading(0.01), &pushed);
        assert_eq!((r.state(), r.hold_point()), (ProtectiveState::Hold, pushed));
    }

    #[test]
    fn a_head_that_stands_clear_of_the_barrier_resumes_the_movement() {
        let mut r = ProtectiveReaction::new(ProtectiveParams::default());
        run(&mut r, 1, reading(-0.01));
        run(&mut r, 1, reading(0.03));
        assert_eq!(r.state(), ProtectiveState::Hold);
        // 3 cm outside the barrier: below the resume clearance, but the head stands (0.01 m/s).
        let standing = BarrierReading {
            margin: 0.03,
            foreseen: 0.0,
            approach: 0.01,
        };
        run(&mut r, 499, standing);
        assert_eq!(r.state(), ProtectiveState::Hold);
        run(&mut r, 1, standing);
        assert_eq!(r.state(), ProtectiveState::Monitoring);
        // Approaching at 0.3 m/s the same margin holds the arm.
        run(&mut r, 1, reading(-0.01));
        run(&mut r, 1, reading(0.03));
        run(
            &mut r,
            2000,
            BarrierReading {
                approach: 0.3,
                ..standing
            },
        );
        assert_eq!(r.state(), ProtectiveState::Hold);
    }
}
