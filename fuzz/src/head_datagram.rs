//! The head-datagram target: the network head source's datagrams (tact_risk::source::datagram),
//! mutated from valid ones by operators aware of the binary layout (the header's bytes, the f64 fields
//! replaced by NaN, ±∞, f64::MAX, subnormals, −0 and stamps far off, bit flips, truncation, extension,
//! random bytes), parsed as the reader thread parses them, and what is accepted fed to the tracker.
use tact_risk::source::datagram::{self, DATAGRAM_LEN, DatagramLimits, HeadDatagram};
use tact_risk::{HeadSample, HeadTracker, TrackerSettings};

use crate::mutate::Rng;
use crate::runner::{Outcome, Target, Worker};

/// The receiver's clock in every input \[s since the Unix epoch\].
const NOW: f64 = 1.8e9;

pub struct HeadDatagramTarget {
    seeds: Vec<[u8; DATAGRAM_LEN]>,
}

pub fn head_datagram() -> HeadDatagramTarget {
    let seeds = [
        (NOW - 0.02, [0.9, 0.6, 1.1], [1.0, 0.0, 0.0, 0.0]),
        (NOW, [-0.4, 0.2, 0.8], [0.0, 0.0, 0.0, 1.0]),
        (NOW - 0.9, [99.0, 0.0, 0.0], [0.5, 0.5, 0.5, 0.5]),
        (NOW + 0.04, [0.0, 0.0, 0.0], [0.995, 0.0, 0.0995, 0.0]),
    ]
    .map(|(stamp, position, orientation)| {
        HeadDatagram {
            stamp,
            position,
            orientation,
        }
        .encode()
    });
    HeadDatagramTarget {
        seeds: seeds.to_vec(),
    }
}

const SPECIAL: [f64; 14] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    5e-324,
    -0.0,
    0.0,
    1.0,
    NOW + 0.05,
    NOW - 1.0,
    NOW + 1e9,
    1e300,
];

fn mutate(seed: &[u8; DATAGRAM_LEN], rng: &mut Rng) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..1 + rng.below(3) {
        let len = b.len();
        match rng.below(9) {
            0 if len > 0 => {
                let i = rng.below(len);
                b[i] ^= 1 << rng.below(8);
            }
            1 | 2 if len >= DATAGRAM_LEN => {
                let k = rng.below(8);
                let v = if rng.chance(0.7) {
                    *rng.pick(&SPECIAL)
                } else {
                    let old = f64::from_le_bytes(b[8 + 8 * k..16 + 8 * k].try_into().unwrap());
                    old + rng.range(-2.0, 2.0)
                };
                b[8 + 8 * k..16 + 8 * k].copy_from_slice(&v.to_le_bytes());
            }
            3 => b.truncate(rng.below(len + 1)),
            4 => b.extend((0..1 + rng.below(80)).map(|_| rng.next_u64() as u8)),
            5 if len >= 8 => {
                let i = rng.below(8);
                b[i] = rng.next_u64() as u8;
            }
            6 => b.iter_mut().for_each(|x| *x = rng.next_u64() as u8),
            7 if len >= DATAGRAM_LEN => {
                // Scale the quaternion off unit norm.
                let s = rng.range(0.0, 2.0);
                for k in 4..8 {
                    let at = 8 + 8 * k;
                    let q = f64::from_le_bytes(b[at..at + 8].try_into().unwrap());
                    b[at..at + 8].copy_from_slice(&(q * s).to_le_bytes());
                }
            }
            _ => {}
        }
    }
    b
}

struct HeadWorker<'a> {
    target: &'a HeadDatagramTarget,
    input: Vec<u8>,
    tracker: HeadTracker,
}

impl Target for HeadDatagramTarget {
    fn name(&self) -> &'static str {
        "head-datagram"
    }

    fn worker(&self, _thread: usize) -> anyhow::Result<Box<dyn Worker + '_>> {
        Ok(Box::new(HeadWorker {
            target: self,
            input: Vec::new(),
            tracker: HeadTracker::new(TrackerSettings::default())?,
        }))
    }
}

impl Worker for HeadWorker<'_> {
    fn run(&mut self, rng: &mut Rng, _index: u64) -> Outcome {
        let seed = rng.pick(&self.target.seeds);
        self.input = if rng.chance(1.0 / 64.0) {
            seed.to_vec()
        } else {
            mutate(seed, rng)
        };
        exec_head_datagram(&self.input, &mut self.tracker)
    }

    fn last_input(&self) -> Vec<u8> {
        self.input.clone()
    }

    fn recover(&mut self) {
        self.tracker.reset();
    }
}

/// The datagram parsed at [`NOW`] with the default limits; an accepted one must meet them, and the
/// tracker (fed it as the UDP source hands it on, on a controller clock whose 0 is `NOW − 1`) must
/// accept it and give a finite estimate.
pub fn exec_head_datagram(bytes: &[u8], tracker: &mut HeadTracker) -> Outcome {
    let limits = DatagramLimits::default();
    let d = match datagram::parse(bytes, NOW, &limits) {
        Ok(d) => d,
        Err(e) => return Outcome::err(e),
    };
    // Plain norms (the parser's are scaled), with a rounding's slack at the bounds.
    let norm = d.orientation.iter().map(|q| q * q).sum::<f64>().sqrt();
    let distance = d.position.iter().map(|x| x * x).sum::<f64>().sqrt();
    let within = d.words().iter().all(|w| w.is_finite())
        && distance <= limits.max_position * (1.0 + 1e-12)
        && (norm - 1.0).abs() <= limits.norm_tolerance + 1e-12
        && d.stamp - NOW <= limits.future
        && NOW - d.stamp <= limits.max_age;
    if !within {
        return Outcome::Bad(format!("accepted {d:?}"));
    }
    let epoch = NOW - 1.0;
    let [w, x, y, z] = d.orientation;
    let sample = HeadSample {
        time: d.stamp - epoch,
        position: d.position.into(),
        orientation: nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z)),
    };
    tracker.reset();
    let before = tracker.counters().accepted;
    let e = tracker.update(NOW - epoch, Some(sample));
    if tracker.counters().accepted != before + 1 {
        return Outcome::Bad(format!(
            "the tracker refused {d:?}: {:?}",
            tracker.counters()
        ));
    }
    let pose = e.pose.expect("an accepted sample gives a pose");
    if !pose
        .position
        .iter()
        .chain(pose.orientation.coords.iter())
        .chain(e.velocity.iter())
        .all(|v| v.is_finite())
    {
        return Outcome::Bad(format!("estimate {e:?}"));
    }
    Outcome::Ok
}
