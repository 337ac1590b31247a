//! Randomised studies (`tact study --randomize N`, `tact campaign`): N variations of the `walk-through`
//! and `intrude` presets per seed, each drawn from documented ranges ([`RANGES`]) by a stable generator,
//! the same for every controller of the study so that strategies are compared run for run
//! (docs/method.md §6.8).
//!
//! **The generator.** Variation `i` of scenario `s` under seed `n` is drawn from ChaCha8
//! (`rand_chacha` 0.9, [`ChaCha8Rng::from_seed`]) keyed by 32 bytes: `n` (u64, little-endian), the
//! scenario's tag (1 `walk-through`, 2 `intrude`), `i` (u64) and the ASCII bytes `tactrand`. Its `u64`
//! outputs are taken in a fixed order (head speed for a walk, offset, gaze, start, latency, latency
//! jitter, loss); a uniform draw on \[a, b\] is `a + (b − a)·(x >> 11)·2⁻⁵³`, the gaze is `toward` when
//! such a draw on \[0, 1\] is below 0.5. A variation depends on nothing else: not the task, the
//! controller, the thread count, the shard or how many variations are drawn.
use std::fmt::Write as _;

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use serde::{Deserialize, Serialize};
use tact_sim::scenario::{
    ApproachLine, Gaze, GazeSpec, Head, Scenario, ScenarioSpec, Stand, Times, Tracking,
    WALK_LENGTH, Walk,
};

use crate::error::{Result, StudyError};
use crate::scenarios::NamedScenario;

/// The scenarios a study can randomise: the two presets, and the campaign's families
/// ([`crate::families`]), in which every head starts outside d_min + margin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Varied {
    /// `walk-through`: a head walking across the path.
    WalkThrough,
    /// `intrude`: a head standing beside the path.
    Intrude,
    /// `cross-left`: walking across the path from the robot's left (+y) to its right.
    CrossLeft,
    /// `cross-right`: walking across the path from the robot's right (−y) to its left.
    CrossRight,
    /// `walk-along`: walking along the path, head-on toward the arm that comes along it.
    WalkAlong,
    /// `reach-in`: moving in from outside toward the path, square to it, and stopping near it.
    ReachIn,
}

/// The campaign's families, in their order (docs/method.md §6.8).
pub const FAMILIES: [Varied; 4] = [
    Varied::CrossLeft,
    Varied::CrossRight,
    Varied::WalkAlong,
    Varied::ReachIn,
];

impl Varied {
    /// Its name: the preset it varies, or the family's.
    pub fn name(self) -> &'static str {
        match self {
            Varied::WalkThrough => "walk-through",
            Varied::Intrude => "intrude",
            Varied::CrossLeft => "cross-left",
            Varied::CrossRight => "cross-right",
            Varied::WalkAlong => "walk-along",
            Varied::ReachIn => "reach-in",
        }
    }

    /// Every kind, presets first.
    pub const ALL: [Varied; 6] = [
        Varied::WalkThrough,
        Varied::Intrude,
        Varied::CrossLeft,
        Varied::CrossRight,
        Varied::WalkAlong,
        Varied::ReachIn,
    ];

    /// The kind of this name.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Whether it is one of the campaign's families (not a preset).
    pub fn is_family(self) -> bool {
        FAMILIES.contains(&self)
    }

    /// The tag in the generator's key.
    fn tag(self) -> u64 {
        match self {
            Varied::WalkThrough => 1,
            Varied::Intrude => 2,
            Varied::CrossLeft => 3,
            Varied::CrossRight => 4,
            Varied::WalkAlong => 5,
            Varied::ReachIn => 6,
        }
    }

    /// The scenario of a study that `--randomize` varies; others are refused with the reason.
    pub fn of(scenario: &NamedScenario) -> Result<Self> {
        let kind = match &scenario.file {
            None => Self::parse(&scenario.label),
            Some(_) => None,
        };
        kind.ok_or_else(|| {
            StudyError::Spec(format!(
                "--randomize applies to the scenarios walk-through and intrude only, not `{}`: \
                 run it in a study without --randomize",
                scenario.label
            ))
        })
    }
}

/// A closed interval \[lo, hi\] a parameter is drawn from, uniformly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    pub(crate) const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// Whether `v` lies in it.
    pub fn holds(&self, v: f64) -> bool {
        (self.lo..=self.hi).contains(&v)
    }

    pub(crate) fn draw(&self, rng: &mut ChaCha8Rng) -> f64 {
        self.lo + (self.hi - self.lo) * unit(rng)
    }
}

/// A uniform draw on \[0, 1\) with 53 bits.
pub(crate) fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The ranges of a randomised study, every one uniform (docs/method.md §6.8 gives the reasons).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ranges {
    /// `walk-through`: the walking speed \[m/s\]: a slow stroll to ISO 13855's walking speed.
    pub walk_speed_m_per_s: Interval,
    /// `walk-through`: the walking line's horizontal distance from the path's point \[m\].
    pub walk_offset_m: Interval,
    /// `walk-through`: the phase fraction of the movement at which the walker is halfway across, beside
    /// the path's point at that fraction.
    pub walk_at: Interval,
    /// `intrude`: the phase fraction of the path beside which the head stands.
    pub intrude_at: Interval,
    /// `intrude`: the head's horizontal distance from that point \[m\].
    pub intrude_offset_m: Interval,
    /// Both: the probability that the user looks at the path (`toward`), else away.
    pub gaze_toward: f64,
    /// Both: the motion capture's delay from capture to delivery \[s\].
    pub latency_s: Interval,
    /// Both: each frame is delivered a further U\[0, this) later \[s\].
    pub latency_jitter_s: Interval,
    /// Both: the probability that a frame is lost.
    pub loss: Interval,
}

/// The ranges every randomised study draws from, fixed before any study ran.
pub const RANGES: Ranges = Ranges {
    walk_speed_m_per_s: Interval::new(0.3, 1.6),
    walk_offset_m: Interval::new(0.05, 0.5),
    walk_at: Interval::new(0.2, 0.8),
    intrude_at: Interval::new(0.1, 0.9),
    intrude_offset_m: Interval::new(0.1, 0.5),
    gaze_toward: 0.5,
    latency_s: Interval::new(0.0, 0.1),
    latency_jitter_s: Interval::new(0.0, 0.01),
    loss: Interval::new(0.0, 0.2),
};

/// One drawn variation of a scenario: what a run of it was.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Variation {
    /// Written `varied`: in `study.json` a [`VariationRecord`] flattens the variation beside its
    /// `scenario` description, and one key twice would make the file unreadable (`tact study merge`).
    #[serde(rename = "varied")]
    pub scenario: Varied,
    /// The seed it was drawn from (the job's).
    pub seed: u64,
    /// Its index among the seed's variations of the scenario (0, 1, …).
    pub index: usize,
    /// `walk-through` only: the walking speed \[m/s\].
    pub head_speed_m_per_s: Option<f64>,
    /// The head's (or its walking line's) horizontal distance from the path's point \[m\].
    pub offset_m: f64,
    pub gaze: Gaze,
    /// The phase fraction of the path's point: where the head stands, or where the walker is halfway
    /// across (and when, as a fraction of the movement).
    pub at: f64,
    pub latency_s: f64,
    pub latency_jitter_s: f64,
    pub loss: f64,
    /// `reach-in` only: how far short of the path's point the head stops \[m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_short_m: Option<f64>,
}

impl Variation {
    /// Variation `index` of `scenario` under `seed` (the module's generator, [`RANGES`]).
    pub fn draw(scenario: Varied, seed: u64, index: usize) -> Self {
        let mut key = [0u8; 32];
        key[0..8].copy_from_slice(&seed.to_le_bytes());
        key[8..16].copy_from_slice(&scenario.tag().to_le_bytes());
        key[16..24].copy_from_slice(&(index as u64).to_le_bytes());
        key[24..32].copy_from_slice(b"tactrand");
        let mut rng = ChaCha8Rng::from_seed(key);
        if scenario.is_family() {
            return crate::families::draw(scenario, seed, index, &mut rng);
        }
        let r = &RANGES;
        let (head_speed, offset) = match scenario {
            Varied::WalkThrough => {
                let speed = r.walk_speed_m_per_s.draw(&mut rng);
                (Some(speed), r.walk_offset_m.draw(&mut rng))
            }
            _ => (None, r.intrude_offset_m.draw(&mut rng)),
        };
        let gaze = if unit(&mut rng) < r.gaze_toward {
            Gaze::Toward
        } else {
            Gaze::Away
        };
        let at = match scenario {
            Varied::WalkThrough => r.walk_at.draw(&mut rng),
            _ => r.intrude_at.draw(&mut rng),
        };
        Self {
            scenario,
            seed,
            index,
            head_speed_m_per_s: head_speed,
            offset_m: offset,
            gaze,
            at,
            latency_s: r.latency_s.draw(&mut rng),
            latency_jitter_s: r.latency_jitter_s.draw(&mut rng),
            loss: r.loss.draw(&mut rng),
            stop_short_m: None,
        }
    }

    /// The first `count` variations of `scenario` under `seed`.
    pub fn draw_many(scenario: Varied, seed: u64, count: usize) -> Vec<Self> {
        (0..count).map(|i| Self::draw(scenario, seed, i)).collect()
    }

    /// Whether every parameter lies in its range of [`RANGES`] (and only a walk has a speed).
    pub fn in_ranges(&self) -> bool {
        if self.scenario.is_family() {
            return crate::families::in_ranges(self);
        }
        let r = &RANGES;
        let (offset, at) = match self.scenario {
            Varied::WalkThrough => (r.walk_offset_m, r.walk_at),
            _ => (r.intrude_offset_m, r.intrude_at),
        };
        let speed = match (self.scenario, self.head_speed_m_per_s) {
            (Varied::WalkThrough, Some(v)) => r.walk_speed_m_per_s.holds(v),
            (Varied::Intrude, None) => true,
            _ => false,
        };
        let speed = speed && self.stop_short_m.is_none();
        speed
            && offset.holds(self.offset_m)
            && at.holds(self.at)
            && r.latency_s.holds(self.latency_s)
            && r.latency_jitter_s.holds(self.latency_jitter_s)
            && r.loss.holds(self.loss)
    }

    /// The variation as a scenario description: the preset's head with the drawn values, and the drawn
    /// motion-capture faults (the latency replacing the study's).
    pub fn spec(&self) -> ScenarioSpec {
        if self.scenario.is_family() {
            return crate::families::spec(self);
        }
        let (head, away) = match self.scenario {
            Varied::WalkThrough => (
                Head::Walk(Walk {
                    at: self.at,
                    offset: self.offset_m,
                    speed: self.head_speed_m_per_s.unwrap_or(0.0),
                    length: WALK_LENGTH,
                    direction: [0.0, -1.0, 0.0],
                }),
                GazeSpec::AlongWalk,
            ),
            _ => (
                Head::Stand(Stand {
                    at: self.at,
                    offset: self.offset_m,
                }),
                GazeSpec::AwayFromPath,
            ),
        };
        ScenarioSpec {
            times: Times::Phase,
            head,
            gaze: Some(match self.gaze {
                Gaze::Toward => GazeSpec::TowardPath,
                Gaze::Away => away,
            }),
            pushes: Vec::new(),
            tracking: Tracking {
                latency: Some(self.latency_s),
                latency_jitter: self.latency_jitter_s,
                loss: self.loss,
                ..Tracking::default()
            },
            payload: None,
            controller: serde_json::Map::new(),
        }
    }

    /// The preset it varies, with the drawn head values (the faults are not part of a preset); `None`
    /// for a family, which no preset describes.
    pub fn preset(&self) -> Option<Scenario> {
        match self.scenario {
            Varied::WalkThrough => Some(Scenario::WalkThrough {
                head_offset: self.offset_m,
                gaze: self.gaze,
                head_speed: self.head_speed_m_per_s.unwrap_or(0.0),
            }),
            Varied::Intrude => Some(Scenario::Intrude {
                head_at: self.at,
                head_offset: self.offset_m,
                gaze: self.gaze,
            }),
            _ => None,
        }
    }

    /// The name of its scenario file in a study's folder: `variations/walk-through-s1-v0007.toml`.
    pub fn file_name(&self) -> String {
        format!(
            "variations/{}-s{}-v{:04}.toml",
            self.scenario.name(),
            self.seed,
            self.index
        )
    }

    /// The variation as a scenario file, which `tact simulate --scenario FILE --seed SEED` replays (it
    /// reads back as [`Self::spec`], value for value).
    pub fn toml(&self) -> String {
        let spec = self.spec();
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# tact study --randomize: variation {} of `{}` under seed {} (docs/method.md §6.8).",
            self.index,
            self.scenario.name(),
            self.seed
        );
        let _ = writeln!(
            s,
            "# Replay one run: tact simulate --task TASK --controller CONTROLLER --seed {} --scenario THIS.toml",
            self.seed
        );
        let _ = writeln!(s, "times = \"phase\"");
        let gaze = match spec.gaze {
            Some(GazeSpec::TowardPath) => "toward-path",
            Some(GazeSpec::AwayFromPath) => "away-from-path",
            _ => "along-walk",
        };
        let what = if self.scenario.is_family() {
            "family"
        } else {
            "preset"
        };
        let _ = writeln!(s, "# The {what} `{}`.", self.scenario.name());
        let looks = match self.gaze {
            Gaze::Toward => "looking at the path",
            Gaze::Away => "looking away (drawn gaze: away)",
        };
        let _ = writeln!(s, "gaze = \"{gaze}\"  # {looks}");
        match spec.head {
            Head::Walk(w) => {
                let _ = writeln!(s, "\n[head.walk]");
                let _ = writeln!(s, "at = {:?}", w.at);
                let _ = writeln!(s, "offset = {:?}", w.offset);
                let _ = writeln!(s, "speed = {:?}", w.speed);
                let _ = writeln!(s, "length = {:?}", w.length);
                let _ = writeln!(s, "direction = {:?}", w.direction);
            }
            Head::Stand(h) => {
                let _ = writeln!(s, "\n[head.stand]");
                let _ = writeln!(s, "at = {:?}", h.at);
                let _ = writeln!(s, "offset = {:?}", h.offset);
            }
            Head::Approach(a) => {
                let _ = writeln!(s, "\n[head.approach]");
                let _ = writeln!(s, "at = {:?}", a.at);
                let _ = writeln!(s, "offset = {:?}", a.offset);
                let _ = writeln!(s, "speed = {:?}", a.speed);
                let _ = writeln!(s, "start = {:?}", a.start);
                let _ = writeln!(s, "beyond = {:?}", a.beyond);
                let _ = match a.along {
                    ApproachLine::World(d) => writeln!(s, "along = {{ world = {d:?} }}"),
                    ApproachLine::AgainstPath => writeln!(s, "along = \"against-path\""),
                    ApproachLine::TowardRobot => writeln!(s, "along = \"toward-robot\""),
                };
            }
            _ => {}
        }
        let t = &spec.tracking;
        let _ = writeln!(s, "\n[tracking]");
        let _ = writeln!(s, "latency = {:?}", t.latency.unwrap_or(0.0));
        let _ = writeln!(s, "latency-jitter = {:?}", t.latency_jitter);
        let _ = writeln!(s, "loss = {:?}", t.loss);
        s
    }

    /// `study.json`'s record of it.
    pub fn record(&self) -> VariationRecord {
        VariationRecord {
            variation: *self,
            file: self.file_name(),
            scenario: crate::scenarios::spec_parameters(&self.spec()),
        }
    }
}

/// A variation in `study.json`: its drawn values, its scenario file in the folder and its description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariationRecord {
    #[serde(flatten)]
    pub variation: Variation,
    pub file: String,
    pub scenario: serde_json::Value,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_variation_is_its_own_scenario_file() {
        for kind in Varied::ALL {
            for v in Variation::draw_many(kind, 3, 20) {
                assert!(v.in_ranges(), "{v:?}");
                assert!(v.spec().validate().is_ok(), "{v:?}");
                let file =
                    tact_sim::scenario::ScenarioFile::parse(v.file_name().as_ref(), v.toml())
                        .unwrap();
                assert_eq!(file.spec, v.spec(), "{}", v.toml());
            }
        }
    }

    #[test]
    fn a_variation_record_reads_back() {
        let v = Variation::draw(Varied::WalkThrough, 1, 3);
        let text = serde_json::to_string(&v.record()).unwrap();
        let back: VariationRecord = serde_json::from_str(&text).unwrap();
        assert_eq!(back, v.record());
    }

    #[test]
    fn only_the_two_presets_vary() {
        assert_eq!(
            Varied::of(&NamedScenario::preset("walk-through").unwrap()).unwrap(),
            Varied::WalkThrough
        );
        let e = Varied::of(&NamedScenario::preset("early-inattentive").unwrap()).unwrap_err();
        assert!(
            e.to_string()
                .contains("--randomize applies to the scenarios walk-through and intrude only"),
            "{e}"
        );
    }
}
