//! The campaign's scenario families (docs/method.md §6.8): heads that start outside d_min + margin and
//! come in, at 0.3 to 2.0 m/s, under the motion capture's faults, so that "the true head stays beyond
//! d_min" is a claim about what the robot does, never about where a head was placed.
//!
//! Each family is a tact-sim [`Approach`] head: a straight horizontal line at the path's height whose
//! point nearest the undisturbed path's point at phase `at` lies `offset` from it, walked from
//! [`START_M`] metres up the line; the head reaches the nearest point at `at` when it can start that
//! early, else it starts at t = 0 and arrives later ([`Approach`]), so at t = 0 it is always
//! [`START_M`] metres up its line.
//!
//! | family | line | offset | ends |
//! | --- | --- | --- | --- |
//! | `cross-left` | the world's −y (from the robot's left) | beside the path, away from the base | [`START_M`] past |
//! | `cross-right` | the world's +y | the same | [`START_M`] past |
//! | `walk-along` | against the path's travel (head-on toward the arm) | beside the path | [`START_M`] past |
//! | `reach-in` | toward the robot's base, square to the path | along the path | stops short of the path |
//!
//! The generator is [`crate::randomize`]'s, with the family's tag (3 to 6) in its key; the draws, in
//! order: speed, offset, gaze, `at`, latency, latency jitter, loss, and for `reach-in` the stop.
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tact_sim::scenario::{
    Approach, ApproachLine, Gaze, GazeSpec, Head, ScenarioSpec, Times, Tracking,
};

use crate::randomize::{Interval, Variation, Varied, unit};

/// How far up its line every family's head starts from the line's point nearest the path \[m\].
pub const START_M: f64 = 1.2;

/// The ranges the families draw from, uniformly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FamilyRanges {
    /// The head's speed \[m/s\]: a slow stroll to ISO 13855's 2.0 m/s for an approach by the upper body.
    pub speed_m_per_s: Interval,
    /// The line's distance from the path's point, `cross-*` and `walk-along` \[m\].
    pub offset_m: Interval,
    /// `reach-in`: the line's distance from the path's point, along the path (either way) \[m\].
    pub reach_offset_m: Interval,
    /// `reach-in`: how far short of the path's point the head stops \[m\].
    pub stop_short_m: Interval,
    /// The phase fraction of the path's point.
    pub at: Interval,
    /// The probability that the user looks at the path's point (else along the line).
    pub gaze_toward: f64,
    /// The motion capture's delay \[s\], its further jitter \[s\] and its frame loss, as in [`crate::RANGES`].
    pub latency_s: Interval,
    pub latency_jitter_s: Interval,
    pub loss: Interval,
}

/// The families' ranges, fixed before any campaign of them ran.
pub const FAMILY_RANGES: FamilyRanges = FamilyRanges {
    speed_m_per_s: Interval::new(0.3, 2.0),
    offset_m: Interval::new(0.0, 0.4),
    reach_offset_m: Interval::new(-0.2, 0.2),
    stop_short_m: Interval::new(0.0, 0.3),
    at: Interval::new(0.2, 0.8),
    gaze_toward: 0.5,
    latency_s: Interval::new(0.0, 0.1),
    latency_jitter_s: Interval::new(0.0, 0.01),
    loss: Interval::new(0.0, 0.2),
};

/// Variation `index` of `family` under `seed`, from `rng` keyed as [`crate::randomize`] says.
pub(crate) fn draw(family: Varied, seed: u64, index: usize, rng: &mut ChaCha8Rng) -> Variation {
    let r = &FAMILY_RANGES;
    let speed = r.speed_m_per_s.draw(rng);
    let offset = match family {
        Varied::ReachIn => r.reach_offset_m.draw(rng),
        _ => r.offset_m.draw(rng),
    };
    let gaze = if unit(rng) < r.gaze_toward {
        Gaze::Toward
    } else {
        Gaze::Away
    };
    let at = r.at.draw(rng);
    let latency_s = r.latency_s.draw(rng);
    let latency_jitter_s = r.latency_jitter_s.draw(rng);
    let loss = r.loss.draw(rng);
    let stop_short_m = (family == Varied::ReachIn).then(|| r.stop_short_m.draw(rng));
    Variation {
        scenario: family,
        seed,
        index,
        head_speed_m_per_s: Some(speed),
        offset_m: offset,
        gaze,
        at,
        latency_s,
        latency_jitter_s,
        loss,
        stop_short_m,
    }
}

/// Whether every drawn value of a family's variation lies in [`FAMILY_RANGES`].
pub(crate) fn in_ranges(v: &Variation) -> bool {
    let r = &FAMILY_RANGES;
    let offset = match v.scenario {
        Varied::ReachIn => r.reach_offset_m,
        _ => r.offset_m,
    };
    let stop = match (v.scenario, v.stop_short_m) {
        (Varied::ReachIn, Some(s)) => r.stop_short_m.holds(s),
        (Varied::ReachIn, None) => false,
        (_, s) => s.is_none(),
    };
    v.head_speed_m_per_s
        .is_some_and(|s| r.speed_m_per_s.holds(s))
        && offset.holds(v.offset_m)
        && r.at.holds(v.at)
        && r.latency_s.holds(v.latency_s)
        && r.latency_jitter_s.holds(v.latency_jitter_s)
        && r.loss.holds(v.loss)
        && stop
}

/// A family's variation as a scenario description.
pub(crate) fn spec(v: &Variation) -> ScenarioSpec {
    let (along, beyond) = match v.scenario {
        Varied::CrossLeft => (ApproachLine::World([0.0, -1.0, 0.0]), START_M),
        Varied::CrossRight => (ApproachLine::World([0.0, 1.0, 0.0]), START_M),
        Varied::WalkAlong => (ApproachLine::AgainstPath, START_M),
        _ => (ApproachLine::TowardRobot, -v.stop_short_m.unwrap_or(0.0)),
    };
    ScenarioSpec {
        times: Times::Phase,
        head: Head::Approach(Approach {
            at: v.at,
            offset: v.offset_m,
            speed: v.head_speed_m_per_s.unwrap_or(1.0),
            start: START_M,
            beyond,
            along,
        }),
        gaze: Some(match v.gaze {
            Gaze::Toward => GazeSpec::TowardPath,
            Gaze::Away => GazeSpec::AlongWalk,
        }),
        pushes: Vec::new(),
        tracking: Tracking {
            latency: Some(v.latency_s),
            latency_jitter: v.latency_jitter_s,
            loss: v.loss,
            ..Tracking::default()
        },
        payload: None,
        controller: serde_json::Map::new(),
    }
}
