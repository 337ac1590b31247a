//! A single-slot exchange of eight f64 between one writer thread and one reader, lock-free and
//! wait-free for the reader: a sequence lock built of atomics only (no `unsafe`).
//!
//! The writer makes the sequence number odd, stores the words, and makes it even again; the reader
//! reads the number, the words, and the number again, and keeps the words only if both readings are
//! the same even number (Boehm, "Can seqlocks get along with programming language memory models?",
//! MSPC 2012: the fences make every word read after the first number was read and before the second).
//! A reader that finds the writer mid-write does not wait: it tries a bounded number of times and then
//! reports [`Read::Busy`]; the words stay in the slot for its next call.
use std::sync::atomic::{AtomicU64, Ordering, fence};

/// What a read found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Read {
    /// Nothing written since the sequence number `seen`.
    Unchanged,
    /// The words and their sequence number.
    Fresh(u64, [f64; 8]),
    /// The writer was writing at each try.
    Busy,
}

/// How often a read tries before it reports [`Read::Busy`]. A write stores nine words (tens of ns).
const TRIES: usize = 4;

#[derive(Debug, Default)]
pub(crate) struct Slot {
    sequence: AtomicU64,
    words: [AtomicU64; 8],
}

impl Slot {
    /// Stores `words`. One writer only (the slot's owner thread).
    pub(crate) fn write(&self, words: &[f64; 8]) {
        let s = self.sequence.load(Ordering::Relaxed);
        self.sequence.store(s.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        for (slot, w) in self.words.iter().zip(words) {
            slot.store(w.to_bits(), Ordering::Relaxed);
        }
        self.sequence.store(s.wrapping_add(2), Ordering::Release);
    }

    /// The words, if written since sequence number `seen` (0: never read). Never blocks or allocates.
    pub(crate) fn read(&self, seen: u64) -> Read {
        for _ in 0..TRIES {
            let first = self.sequence.load(Ordering::Acquire);
            if first == seen {
                return Read::Unchanged;
            }
            if first % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            let mut out = [0.0; 8];
            for (o, slot) in out.iter_mut().zip(&self.words) {
                *o = f64::from_bits(slot.load(Ordering::Relaxed));
            }
            fence(Ordering::Acquire);
            if self.sequence.load(Ordering::Relaxed) == first {
                return Read::Fresh(first, out);
            }
            std::hint::spin_loop();
        }
        Read::Busy
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;
    use std::sync::atomic::AtomicBool;

    #[test]
    fn reads_what_was_written_once() {
        let slot = Slot::default();
        assert_eq!(slot.read(0), Read::Unchanged);
        let w = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        slot.write(&w);
        let Read::Fresh(seq, got) = slot.read(0) else {
            panic!("nothing read")
        };
        assert_eq!(got, w);
        assert_eq!(slot.read(seq), Read::Unchanged);
    }

    /// A writer storing eight equal words, pausing `pause` spins between writes, against a reader
    /// that reads until it found `fresh_reads` new words or `limit` passed: no read is torn (two different
    /// words), the values increase. Returns the fresh reads and the busy ones.
    fn hammer(pause: usize, fresh_reads: u64, limit: std::time::Duration) -> (u64, u64) {
        let slot = Arc::new(Slot::default());
        let stop = Arc::new(AtomicBool::new(false));
        let writer = {
            let (slot, stop) = (slot.clone(), stop.clone());
            std::thread::spawn(move || {
                let mut k = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    k += 1;
                    slot.write(&[k as f64; 8]);
                    for _ in 0..pause {
                        std::hint::spin_loop();
                    }
                }
                k
            })
        };
        let (mut seen, mut last, mut fresh, mut busy) = (0, 0.0, 0u64, 0u64);
        let start = std::time::Instant::now();
        while fresh < fresh_reads && start.elapsed() < limit {
            match slot.read(seen) {
                Read::Fresh(s, w) => {
                    assert!(w.iter().all(|x| *x == w[0]), "torn: {w:?}");
                    assert!(w[0] > last);
                    (seen, last) = (s, w[0]);
                    fresh += 1;
                }
                Read::Busy => busy += 1,
                Read::Unchanged => {}
            }
        }
        stop.store(true, Ordering::Relaxed);
        let written = writer.join().unwrap();
        eprintln!(
            "{written} writes, {fresh} fresh reads ({busy} busy) in {:?}",
            start.elapsed()
        );
        (fresh, busy)
    }

    /// A write every few hundred ns, far faster than any motion capture: the reader takes 1000 of them
    /// (within 20 s, for a machine busy with other work).
    #[test]
    fn never_tears_under_a_fast_writer() {
        let (fresh, _) = hammer(200, 1000, std::time::Duration::from_secs(20));
        assert!(fresh >= 1000, "{fresh}");
    }

    /// A writer with no pause keeps the slot mid-write for most reads, which report `Busy` (this is why
    /// a read never waits); those that succeed are whole.
    #[test]
    fn never_tears_under_a_writer_that_never_pauses() {
        hammer(0, u64::MAX, std::time::Duration::from_millis(300));
    }
}
