//! The single-slot exchange between a head source and the 1 kHz callback: a sequence lock over atomic
//! words, written by one thread (the head source) and read by the callback without waiting.
//!
//! Invariants: the sequence number is odd while the writer is between its two stores, even otherwise; a
//! reader accepts a sample only when it saw the same even number before and after reading the words. The
//! reader never waits: after [`READ_ATTEMPTS`] torn reads it answers "nothing new" and the callback goes on
//! with the sample it had (a writer preempted mid-write cannot hold the control loop). Every word is an
//! atomic, so a torn read is a stale value, never undefined behaviour.
use std::sync::atomic::{AtomicU64, Ordering, fence};

use tact_risk::HeadSample;
use tact_robot::nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// How many times a read retries a sample the writer was changing before it gives up for this cycle.
pub const READ_ATTEMPTS: usize = 4;

/// Time stamp, position (3) and orientation quaternion (w, x, y, z).
const WORDS: usize = 8;

/// The latest head sample, shared between one writer and any number of readers.
#[derive(Debug)]
pub struct HeadSlot {
    sequence: AtomicU64,
    words: [AtomicU64; WORDS],
}

impl Default for HeadSlot {
    fn default() -> Self {
        Self::new()
    }
}

impl HeadSlot {
    /// An empty slot (no sample yet).
    pub fn new() -> Self {
        Self {
            sequence: AtomicU64::new(0),
            words: std::array::from_fn(|_| AtomicU64::new(0)),
        }
    }

    /// Publishes `sample`, replacing the one before. One writer at a time (the head source's thread).
    pub fn publish(&self, sample: &HeadSample) {
        let q = sample.orientation.quaternion();
        let values = [
            sample.time,
            sample.position.x,
            sample.position.y,
            sample.position.z,
            q.w,
            q.i,
            q.j,
            q.k,
        ];
        let start = self.sequence.load(Ordering::Relaxed);
        // Odd: a reader that sees it, or sees it change, retries.
        self.sequence
            .store(start.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        for (word, v) in self.words.iter().zip(values) {
            word.store(v.to_bits(), Ordering::Relaxed);
        }
        self.sequence
            .store(start.wrapping_add(2), Ordering::Release);
    }

    /// How many samples were published (the sequence number over two).
    pub fn published(&self) -> u64 {
        self.sequence.load(Ordering::Acquire) / 2
    }

    /// The latest sample if it is newer than `seen` (a value this returned before, 0 at first), with its
    /// number; `None` when there is nothing new or the writer kept changing it ([`READ_ATTEMPTS`]).
    /// Never waits, never allocates.
    pub fn read_newer(&self, seen: u64) -> Option<(u64, HeadSample)> {
        for _ in 0..READ_ATTEMPTS {
            let before = self.sequence.load(Ordering::Acquire);
            if before % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            if before / 2 <= seen {
                return None;
            }
            let mut v = [0.0; WORDS];
            for (value, word) in v.iter_mut().zip(&self.words) {
                *value = f64::from_bits(word.load(Ordering::Relaxed));
            }
            fence(Ordering::Acquire);
            if self.sequence.load(Ordering::Relaxed) == before {
                let orientation =
                    UnitQuaternion::new_unchecked(Quaternion::new(v[4], v[5], v[6], v[7]));
                return Some((
                    before / 2,
                    HeadSample {
                        time: v[0],
                        position: Vector3::new(v[1], v[2], v[3]),
                        orientation,
                    },
                ));
            }
        }
        None
    }
}

/// The controller time of the robot's last callback, published by the callback for a head source that
/// stamps its samples on the controller's clock (the scenario's simulated motion capture). One atomic
/// word: a store in the callback, a load elsewhere; never a lock.
#[derive(Debug, Default)]
pub struct SharedClock(AtomicU64);

impl SharedClock {
    /// A clock at 0.
    pub fn new() -> Self {
        Self(AtomicU64::new(0f64.to_bits()))
    }

    /// Sets the time \[s\].
    pub fn set(&self, time: f64) {
        self.0.store(time.to_bits(), Ordering::Release);
    }

    /// The time \[s\].
    pub fn get(&self) -> f64 {
        f64::from_bits(self.0.load(Ordering::Acquire))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;
    use tact_risk::HeadPose;

    fn sample(k: u64) -> HeadSample {
        let f = k as f64;
        let o = UnitQuaternion::from_euler_angles(0.001 * f, -0.002 * f, 0.003 * f);
        HeadSample::new(f * 1e-3, HeadPose::new(Vector3::new(f, 2.0 * f, -f), o))
    }

    #[test]
    fn a_sample_reads_back_once_and_bit_for_bit() {
        let slot = HeadSlot::new();
        assert!(slot.read_newer(0).is_none());
        let s = sample(7);
        slot.publish(&s);
        let (n, got) = slot.read_newer(0).unwrap();
        assert_eq!(n, 1);
        assert_eq!(got.time.to_bits(), s.time.to_bits());
        assert_eq!(got.position, s.position);
        assert_eq!(got.orientation, s.orientation);
        assert!(
            slot.read_newer(n).is_none(),
            "nothing newer than what was read"
        );
    }

    /// A writer publishing as fast as it can while a reader polls: every sample the reader accepts is
    /// one the writer wrote whole (its fields all from the same k), and the numbers only grow.
    #[test]
    fn a_reader_never_sees_a_torn_sample() {
        let slot = Arc::new(HeadSlot::new());
        let writer = {
            let slot = Arc::clone(&slot);
            std::thread::spawn(move || {
                for k in 1..=200_000u64 {
                    slot.publish(&sample(k));
                }
            })
        };
        let (mut seen, mut accepted) = (0, 0u64);
        while !writer.is_finished() || seen < 200_000 {
            if let Some((n, s)) = slot.read_newer(seen) {
                assert!(n > seen);
                let k = (s.time * 1e3).round();
                assert_eq!(s.position, sample(k as u64).position, "torn at {n}");
                assert_eq!(s.orientation, sample(k as u64).orientation, "torn at {n}");
                seen = n;
                accepted += 1;
            }
        }
        writer.join().unwrap();
        assert_eq!(seen, 200_000);
        assert!(accepted > 0);
    }
}
