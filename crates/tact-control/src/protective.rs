//! The protective reaction of mode (b) when its distance barrier cannot be met (docs/method.md §4.10).
//!
//! The barrier h = d − 3σ_p − d_min ≥ 0 is a constraint of level 1 ([`crate::prioritized`]); level 1
//! minimises its violation under the torque and rate limits, so a barrier that cannot be met is already
//! met as nearly as the limits allow in that cycle. What the barrier alone does not define is what comes
//! next: a user walking into the arm faster than it can move away keeps the barrier infeasible while
//! the task keeps pulling the tool along its path. In the spirit of ISO/TS 15066's speed and separation
//! monitoring, the reaction is a small state machine, [`ProtectiveReaction`], whose invariant is that
//! it never stops the arm in front of a head that keeps coming while the arm can still move away:
//!
//! * **Monitoring** (no reaction). A *breach* ends it: the barrier demands that x_O move away
//!   (−k₁ḣ − k₀h > 0) and the torque and rate limits left its acceleration short by a Δ that would
//!   take the barrier deeper than [`ProtectiveParams::breach_tolerance`], Δ/k₀ > tol, in every cycle
//!   of [`ProtectiveParams::confirm_time`] (a single cycle's shortfall, e.g. an active set that changes
//!   on round-off, does not decide whether the reaction fires). A non-finite reading fires at once.
//! * **Retreat.** The phase clock is held (α = 0), x_O is driven away from the head along the
//!   barrier's normal n (its component into a known static obstacle removed), at the head's own speed
//!   toward it plus [`ProtectiveParams::retreat_speed`], and the task's linear rows brake the tool. It
//!   ends in Hold once the barrier is met with [`ProtectiveParams::clearance`] to spare *and* the head
//!   no longer approaches (at most [`ProtectiveParams::still_speed`]): while the head keeps coming the
//!   arm keeps moving away. It *fails* when moving away no longer increases the distance: x_O moves
//!   away slower than [`ProtectiveParams::stall_speed`] for [`ProtectiveParams::stall_time`] (a joint
//!   or torque limit, an obstacle in the way), or after [`ProtectiveParams::max_retreat_time`]; a
//!   failed retreat holds. A resume *fails* when the reaction fires again within
//!   [`ProtectiveParams::resume_probation`] of it (the task driven back into a head that stands where
//!   the arm must pass: without this the resume, the breach, the retreat and the hold loop, and each
//!   return to the task comes nearer). Once [`ProtectiveParams::max_failed_retreats`] failures,
//!   retreats and resumes together, have run up without a lasting resume, a retreat that ends (cleared
//!   or failed) escalates to a protective stop instead of holding.
//! * **Hold** (a protective stop of category 2: controlled, with power kept). The clock stays held, the
//!   tool is held at a point (no spring pulls it back toward a head that came near: the point follows
//!   the tool while the head is within the clearance), the safety level is off, the barrier still acts.
//!   A confirmed breach, or a head that comes again (faster than [`ProtectiveParams::approach_speed`])
//!   within the clearance, re-enters the retreat. The movement resumes (back to Monitoring) once, for
//!   [`ProtectiveParams::resume_after`] without interruption, the barrier is met on the true
//!   geometry's margin (d − d_min ≥ 0, without the prediction's 3σ_p; no breach) and the head does
//!   not approach.
//! * **Stop** (the escalation). Like Hold, but no retreat is tried again: it lasts until the head has
//!   left, d − d_min ≥ [`ProtectiveParams::resume_clearance`] and not approaching, for
//!   [`ProtectiveParams::resume_after`].
//!
//! The thresholds come in pairs (breach 2 mm against clearance 2 cm; approach 0.1 m/s against still
//! 0.05 m/s; d − d_min ≥ 0 held for 0.5 s), so that no state is left and re-entered on the same reading: the
//! hysteresis. Every transition is counted ([`ProtectiveCounters`]). The barrier stays at level 1 in
//! every state. The reaction acts from the cycle after the one that measured the breach (the shortfall
//! is known only after that cycle's QP). Everything here is `Copy` arithmetic: no allocation.
use nalgebra::Vector3;

/// A static obstacle the controller is told about: a table's top, the horizontal rectangle
/// `centre` ± `half_extents` (x, y) at height `centre.z` (world frame \[m\]). The reaction's commands
/// never move the tool or x_O down into it (docs/method.md §4.10).
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableTop {
    /// The top's centre \[m\].
    pub centre: [f64; 3],
    /// Half its extents along x and y \[m\].
    pub half_extents: [f64; 2],
}

impl TableTop {
    /// The height of `point` above the top \[m\] where the point lies over the top (its footprint
    /// grown by `margin` \[m\]), `None` elsewhere or for a non-finite point.
    pub fn height_above(&self, point: &Vector3<f64>, margin: f64) -> Option<f64> {
        let [cx, cy, top] = self.centre;
        let over = (point.x - cx).abs() <= self.half_extents[0] + margin
            && (point.y - cy).abs() <= self.half_extents[1] + margin;
        (over && point.z.is_finite()).then(|| point.z - top)
    }

    fn finite(&self) -> bool {
        self.centre
            .iter()
            .chain(&self.half_extents)
            .all(|v| v.is_finite())
            && self.half_extents.iter().all(|v| *v >= 0.0)
    }
}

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
    /// How long the foreseen breach must last, without interruption, before the reaction fires \[s\].
    /// Default 0.005 (5 cycles at 1 kHz: a one-cycle shortfall does not decide).
    pub confirm_time: f64,
    /// How much faster than the head approaches x_O moves away from it along the barrier's normal
    /// during the retreat \[m/s\]. Default 0.25, ISO 10218-1's reduced speed.
    pub retreat_speed: f64,
    /// Gain k_r of the retreat's speed loop [1/s]. Default 20.
    pub retreat_gain: f64,
    /// The retreat ends when the barrier is met with this much to spare, h ≥ clearance \[m\], and
    /// the head no longer approaches. Default 0.02.
    pub clearance: f64,
    /// A retreat whose x_O moves away from the head slower than this \[m/s\] ... Default 0.02.
    pub stall_speed: f64,
    /// ... for this long \[s\] has failed: moving away no longer increases the distance. Default 0.2.
    pub stall_time: f64,
    /// Longest retreat \[s\]: then it has failed. Default 3.
    pub max_retreat_time: f64,
    /// Failures (failed retreats and failed resumes, without a lasting resume between them) after
    /// which the reaction escalates to a protective stop. Default 3.
    pub max_failed_retreats: u32,
    /// A firing within this long after a resume \[s\] means the resume failed: it counts toward
    /// `max_failed_retreats`, and a resume lasts (the failures start afresh) only once Monitoring has
    /// run this long. Default 1 (twice `resume_after`: a head standing where the arm must pass
    /// re-fires the reaction well within it).
    pub resume_probation: f64,
    /// The stop ends when the head has left: d − d_min ≥ resume_clearance \[m\], not approaching ...
    /// Default 0.05.
    pub resume_clearance: f64,
    /// ... and Hold ends with d − d_min ≥ 0 and the head not approaching, each for this long without
    /// interruption \[s\]. Default 0.5.
    pub resume_after: f64,
    /// A head approaching x_O at most this fast counts as no longer approaching (a standing person's
    /// sway) \[m/s\]. Default 0.05.
    pub still_speed: f64,
    /// A head approaching faster than this within the clearance re-enters the retreat from Hold
    /// \[m/s\]. Default 0.1 (twice the still speed: the hysteresis).
    pub approach_speed: f64,
    /// Stiffness K [1/s²] and damping D [1/s] of the tool's hold; D alone brakes it in the retreat.
    /// Default 100 and 20 (critically damped at 10 rad/s; D the skill's κ^V).
    pub hold_gains: (f64, f64),
    /// A table the reaction must not press the tool or x_O into (tact-sim passes its scene's).
    /// Default none.
    pub table: Option<TableTop>,
    /// Within this height above the table the retreat drops its downward part and the hold does not
    /// push down \[m\]. Default 0.05.
    pub table_clearance: f64,
}

impl Default for ProtectiveParams {
    fn default() -> Self {
        Self {
            enabled: true,
            breach_tolerance: 0.002,
            confirm_time: 0.005,
            retreat_speed: 0.25,
            retreat_gain: 20.0,
            clearance: 0.02,
            stall_speed: 0.02,
            stall_time: 0.2,
            max_retreat_time: 3.0,
            max_failed_retreats: 3,
            resume_probation: 1.0,
            resume_clearance: 0.05,
            resume_after: 0.5,
            still_speed: 0.05,
            approach_speed: 0.1,
            hold_gains: (100.0, 20.0),
            table: None,
            table_clearance: 0.05,
        }
    }
}

impl ProtectiveParams {
    /// The first parameter that is not finite and ≥ 0, by name.
    pub fn invalid(&self) -> Option<(&'static str, f64)> {
        if let Some(t) = &self.table
            && !t.finite()
        {
            return Some(("protective.table", f64::NAN));
        }
        [
            ("protective.breach_tolerance", self.breach_tolerance),
            ("protective.confirm_time", self.confirm_time),
            ("protective.retreat_speed", self.retreat_speed),
            ("protective.retreat_gain", self.retreat_gain),
            ("protective.clearance", self.clearance),
            ("protective.stall_speed", self.stall_speed),
            ("protective.stall_time", self.stall_time),
            ("protective.max_retreat_time", self.max_retreat_time),
            ("protective.resume_probation", self.resume_probation),
            ("protective.resume_clearance", self.resume_clearance),
            ("protective.resume_after", self.resume_after),
            ("protective.still_speed", self.still_speed),
            ("protective.approach_speed", self.approach_speed),
            ("protective.hold_gains.0", self.hold_gains.0),
            ("protective.hold_gains.1", self.hold_gains.1),
            ("protective.table_clearance", self.table_clearance),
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
    /// The escalation after failed retreats: held still until the head has left.
    Stop,
}

impl ProtectiveState {
    /// A log code: 0 monitoring, 1 retreat, 2 hold, 3 stop.
    pub fn code(self) -> f64 {
        match self {
            Self::Monitoring => 0.0,
            Self::Retreat => 1.0,
            Self::Hold => 2.0,
            Self::Stop => 3.0,
        }
    }
}

/// Every transition of the reaction, counted since construction or [`ProtectiveReaction::reset`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ProtectiveCounters {
    /// Monitoring → Retreat: the reaction fired.
    pub reactions: u64,
    /// Entries into Retreat (the firings and the re-entries).
    pub retreats: u64,
    /// Entries into Hold (after a cleared or a failed retreat).
    pub holds: u64,
    /// Hold → Retreat.
    pub re_entries: u64,
    /// Retreats that ended because moving away no longer increased the distance, or on their time bound.
    pub failed_retreats: u64,
    /// Resumes after which the reaction fired again within [`ProtectiveParams::resume_probation`].
    pub failed_resumes: u64,
    /// → Stop.
    pub escalations: u64,
    /// Hold or Stop → Monitoring.
    pub resumes: u64,
}

/// What a cycle measured of the barrier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BarrierReading {
    /// h = d − 3σ_p − d_min at the predicted head \[m\]; +∞ when no head is known.
    pub margin: f64,
    /// d − d_min, the margin on the geometry alone, without the prediction's 3σ_p (which swells by
    /// centimetres with every frame a lossy motion capture drops) \[m\]; +∞ when no head is known.
    pub geometric_margin: f64,
    /// How deep the barrier is foreseen to be breached: Δ/k₀ for the shortfall Δ of its
    /// acceleration at the applied torque \[m\] (0 when it was met).
    pub foreseen: f64,
    /// The head's estimated speed toward x_O along the barrier's normal \[m/s\] (0 when no head).
    pub approach: f64,
    /// x_O's speed away from the head along the barrier's normal \[m/s\] (0 when no head).
    pub speed_away: f64,
}

impl BarrierReading {
    /// The reading of a cycle without a head (or without the barrier): nothing to react to.
    pub const NONE: Self = Self {
        margin: f64::INFINITY,
        geometric_margin: f64::INFINITY,
        foreseen: 0.0,
        approach: 0.0,
        speed_away: 0.0,
    };
}

/// The protective reaction's state machine (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProtectiveReaction {
    params: ProtectiveParams,
    state: ProtectiveState,
    /// Time in the current state \[s\].
    in_state: f64,
    /// Time the resume condition has held without interruption, in Hold or Stop \[s\].
    clear_for: f64,
    /// Time the foreseen breach has lasted without interruption \[s\].
    breach_for: f64,
    /// Time x_O has moved away slower than the stall speed, in Retreat \[s\].
    stall_for: f64,
    /// Failed retreats and failed resumes since the last lasting resume.
    failed_run: u32,
    /// Whether the current Monitoring follows a resume still within its probation.
    on_probation: bool,
    hold_point: Vector3<f64>,
    counters: ProtectiveCounters,
}

/// Whether a clock that has run `elapsed` has reached `limit`, within half a cycle `dt` (a sum of
/// cycles lands on a limit that is a whole number of them up to round-off, and must count as there).
fn reached(elapsed: f64, limit: f64, dt: f64) -> bool {
    elapsed + 0.5 * dt >= limit
}

impl ProtectiveReaction {
    /// Monitoring, no reaction yet.
    pub fn new(params: ProtectiveParams) -> Self {
        Self {
            params,
            state: ProtectiveState::Monitoring,
            in_state: 0.0,
            clear_for: 0.0,
            breach_for: 0.0,
            stall_for: 0.0,
            failed_run: 0,
            on_probation: false,
            hold_point: Vector3::zeros(),
            counters: ProtectiveCounters::default(),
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

    /// Whether the phase clock is to be held (every state but Monitoring).
    pub fn holds_clock(&self) -> bool {
        self.state != ProtectiveState::Monitoring
    }

    /// Where Hold and Stop keep the tool \[m\].
    pub fn hold_point(&self) -> Vector3<f64> {
        self.hold_point
    }

    /// How often the reaction fired (Monitoring → Retreat) since construction or [`Self::reset`].
    pub fn reactions(&self) -> u64 {
        self.counters.reactions
    }

    /// Every transition, counted.
    pub fn counters(&self) -> &ProtectiveCounters {
        &self.counters
    }

    /// Back to Monitoring, the counts at 0.
    pub fn reset(&mut self) {
        *self = Self::new(self.params);
    }

    /// The transition after a cycle of `dt` seconds that measured `reading`, with the tool at
    /// `tool_position`. Non-finite readings count as a breach (conservative), a non-finite approach
    /// speed as approaching, a non-finite retreat speed as a stall.
    pub fn update(&mut self, dt: f64, reading: BarrierReading, tool_position: &Vector3<f64>) {
        if !self.params.enabled {
            return;
        }
        let p = self.params;
        let dt = if dt.is_finite() && dt > 0.0 { dt } else { 0.0 };
        let invalid = reading.margin.is_nan() || reading.foreseen.is_nan();
        let foreseen = invalid || reading.foreseen > p.breach_tolerance;
        self.breach_for = if foreseen { self.breach_for + dt } else { 0.0 };
        let breach = invalid || (foreseen && reached(self.breach_for, p.confirm_time, dt));
        let still = reading.approach <= p.still_speed;
        // NaN counts as coming (conservative).
        let coming = reading.approach > p.approach_speed || reading.approach.is_nan();
        self.in_state += dt;
        match self.state {
            ProtectiveState::Monitoring => {
                let within = !reached(self.in_state, p.resume_probation, dt);
                if breach {
                    if self.on_probation && within {
                        self.counters.failed_resumes += 1;
                        self.failed_run = self.failed_run.saturating_add(1);
                    }
                    self.on_probation = false;
                    self.counters.reactions += 1;
                    self.enter(ProtectiveState::Retreat, tool_position);
                } else if !within {
                    // The resume lasted: the failures start afresh.
                    self.on_probation = false;
                    self.failed_run = 0;
                }
            }
            ProtectiveState::Retreat => {
                self.stall_for = if reading.speed_away >= p.stall_speed {
                    0.0
                } else {
                    self.stall_for + dt
                };
                let cleared = !foreseen && reading.margin >= p.clearance && still;
                let failed = reached(self.stall_for, p.stall_time, dt)
                    || reached(self.in_state, p.max_retreat_time, dt);
                if failed && !cleared {
                    self.counters.failed_retreats += 1;
                    self.failed_run = self.failed_run.saturating_add(1);
                }
                if cleared || failed {
                    if self.failed_run >= p.max_failed_retreats {
                        self.enter(ProtectiveState::Stop, tool_position);
                    } else {
                        self.enter(ProtectiveState::Hold, tool_position);
                    }
                }
            }
            ProtectiveState::Hold => {
                if reading.margin < p.clearance {
                    self.anchor(tool_position);
                }
                if breach || (coming && reading.margin < p.clearance) {
                    self.counters.re_entries += 1;
                    self.enter(ProtectiveState::Retreat, tool_position);
                } else {
                    // The barrier met on the true geometry's margin, with the head not approaching:
                    // it stays met as the task goes on. (On h itself the resume hung on σ_p.)
                    let met = !foreseen && reading.geometric_margin >= 0.0 && still;
                    if self.resume_if(met, dt) {
                        self.enter(ProtectiveState::Monitoring, tool_position);
                    }
                }
            }
            ProtectiveState::Stop => {
                if reading.margin < p.clearance {
                    self.anchor(tool_position);
                }
                let left = !foreseen && reading.geometric_margin >= p.resume_clearance && still;
                if self.resume_if(left, dt) {
                    self.enter(ProtectiveState::Monitoring, tool_position);
                }
            }
        }
    }

    /// Counts the time `ok` has held without interruption; whether it reached the resume time.
    fn resume_if(&mut self, ok: bool, dt: f64) -> bool {
        self.clear_for = if ok { self.clear_for + dt } else { 0.0 };
        reached(self.clear_for, self.params.resume_after, dt)
    }

    fn enter(&mut self, state: ProtectiveState, tool_position: &Vector3<f64>) {
        match state {
            ProtectiveState::Retreat => self.counters.retreats += 1,
            ProtectiveState::Hold => self.counters.holds += 1,
            ProtectiveState::Stop => self.counters.escalations += 1,
            ProtectiveState::Monitoring => {
                self.counters.resumes += 1;
                self.on_probation = true;
            }
        }
        self.state = state;
        self.in_state = 0.0;
        self.clear_for = 0.0;
        self.stall_for = 0.0;
        if matches!(state, ProtectiveState::Hold | ProtectiveState::Stop) {
            self.anchor(tool_position);
        }
    }

    /// The hold point at `tool_position`, never below a known table's top.
    fn anchor(&mut self, tool_position: &Vector3<f64>) {
        if !tool_position.iter().all(|v| v.is_finite()) {
            return;
        }
        let mut point = *tool_position;
        if let Some(height) = self.table_height(&point)
            && height < 0.0
        {
            point.z -= height;
        }
        self.hold_point = point;
    }

    /// The height of `point` above the known table, where it lies over it.
    fn table_height(&self, point: &Vector3<f64>) -> Option<f64> {
        let p = &self.params;
        p.table
            .as_ref()
            .and_then(|t| t.height_above(point, p.table_clearance))
    }

    /// Whether `point` is within the table clearance above (or below) the known table's top.
    fn near_table(&self, point: &Vector3<f64>) -> bool {
        self.table_height(point)
            .is_some_and(|h| h < self.params.table_clearance)
    }

    /// The direction in which the retreat moves x_O: the barrier's normal `normal` (from the head to
    /// x_O), without its downward part when x_O at `closest` or the tool at `tool` is near a known
    /// table. Not normalised: zero when the only way away is into the table.
    pub fn retreat_direction(
        &self,
        normal: &Vector3<f64>,
        closest: &Vector3<f64>,
        tool: &Vector3<f64>,
    ) -> Vector3<f64> {
        let mut n = *normal;
        if (self.near_table(closest) || self.near_table(tool)) && n.z < 0.0 {
            n.z = 0.0;
        }
        n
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

    /// The tool's angular target in Retreat, Hold and Stop, the brake −D ω \[rad/s²\].
    pub fn angular_target(&self, angular_velocity: &Vector3<f64>) -> Vector3<f64> {
        let target = -self.params.hold_gains.1 * angular_velocity;
        if target.iter().all(|v| v.is_finite()) {
            target
        } else {
            Vector3::zeros()
        }
    }

    /// The tool's linear target in Retreat (the brake −D ẋ), Hold and Stop (K(x_hold − x) − D ẋ),
    /// never downward near a known table; `None` in Monitoring \[m/s²\].
    pub fn tool_target(
        &self,
        position: &Vector3<f64>,
        velocity: &Vector3<f64>,
    ) -> Option<Vector3<f64>> {
        let (k, d) = self.params.hold_gains;
        let mut target = match self.state {
            ProtectiveState::Monitoring => return None,
            ProtectiveState::Retreat => -d * velocity,
            ProtectiveState::Hold | ProtectiveState::Stop => {
                k * (self.hold_point - position) - d * velocity
            }
        };
        if self.near_table(position) && target.z < 0.0 {
            target.z = 0.0;
        }
        Some(if target.iter().all(|v| v.is_finite()) {
            target
        } else {
            Vector3::zeros()
        })
    }
}

#[cfg(test)]
mod tests;
