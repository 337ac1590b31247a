//! Per-call samples (time, and heap allocations counted by `tact-alloc-count` on this thread
//! when its allocator is the global one) and their percentiles.
use std::time::Instant;

use serde::Serialize;

/// Time and allocations of each call of one item.
#[derive(Debug, Clone, Default)]
pub struct Samples {
    pub ns: Vec<u64>,
    pub allocs: Vec<u64>,
    /// Solver iterations per call, for the items that run a solver (the largest of a call's
    /// solves for a whole cycle); empty otherwise.
    pub iterations: Vec<u32>,
}

impl Samples {
    pub fn with_capacity(n: usize) -> Self {
        Self {
            ns: Vec::with_capacity(n),
            allocs: Vec::with_capacity(n),
            iterations: Vec::new(),
        }
    }

    /// Runs `f` once, timed, and counts the allocations it makes. The bookkeeping happens after
    /// the clock and the counter are read.
    #[inline]
    pub fn time<R>(&mut self, f: impl FnOnce() -> R) -> R {
        let a0 = tact_alloc_count::allocations();
        let t0 = Instant::now();
        let r = std::hint::black_box(f());
        let ns = t0.elapsed().as_nanos() as u64;
        let a1 = tact_alloc_count::allocations();
        self.ns.push(ns);
        self.allocs.push(a1 - a0);
        r
    }

    /// Adds a sample measured by the caller.
    pub fn push(&mut self, ns: u64, allocs: u64) {
        self.ns.push(ns);
        self.allocs.push(allocs);
    }

    pub fn len(&self) -> usize {
        self.ns.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ns.is_empty()
    }
}

/// One timing row of the report: `{name, p50_us, p99_us, p999_us, max_us, count,
/// max_iterations}` (`max_iterations`: the largest iteration count of one solve, for the rows
/// that run a solver; `null` otherwise).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    pub name: String,
    pub p50_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
    pub count: usize,
    pub max_iterations: Option<u32>,
}

/// Heap allocations per call of one item.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Allocations {
    pub name: String,
    pub calls: usize,
    pub per_call_mean: f64,
    pub per_call_max: u64,
}

/// Nearest-rank percentile of sorted values (`p` in [0, 1]).
pub fn percentile(sorted: &[u64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = (p * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1] as f64
}

impl Samples {
    pub fn row(&self, name: &str) -> Row {
        let mut s = self.ns.clone();
        s.sort_unstable();
        Row {
            name: name.to_string(),
            p50_us: percentile(&s, 0.5) * 1e-3,
            p99_us: percentile(&s, 0.99) * 1e-3,
            p999_us: percentile(&s, 0.999) * 1e-3,
            max_us: s.last().map_or(f64::NAN, |&v| v as f64 * 1e-3),
            count: s.len(),
            max_iterations: self.iterations.iter().copied().max(),
        }
    }

    /// One sample per cycle, its fastest pass. `self` holds, for each recording in turn,
    /// `passes` consecutive passes over its `cycles[i]` cycles (as the cycle rows are measured).
    /// On a shared machine the scheduler only ever adds time to a cycle, so the fastest of a
    /// cycle's passes is the best estimate of what the code itself takes there; its tail is the
    /// code's tail, where the tail of all samples is also the scheduler's. The allocations are the
    /// most of a cycle's passes. `None` when the counts do not add up to the samples.
    pub fn fastest_pass(&self, cycles: &[usize], passes: usize) -> Option<Samples> {
        if passes == 0 || cycles.iter().sum::<usize>() * passes != self.ns.len() {
            return None;
        }
        let mut out = Samples::with_capacity(cycles.iter().sum());
        let mut start = 0;
        for &n in cycles {
            for k in 0..n {
                let at = (0..passes).map(|pass| start + pass * n + k);
                let ns = at.clone().map(|i| self.ns[i]).min()?;
                let allocs = at.map(|i| self.allocs.get(i).copied().unwrap_or(0)).max()?;
                out.push(ns, allocs);
            }
            start += n * passes;
        }
        Some(out)
    }

    pub fn allocations(&self, name: &str) -> Allocations {
        let n = self.allocs.len().max(1) as f64;
        Allocations {
            name: name.to_string(),
            calls: self.allocs.len(),
            per_call_mean: self.allocs.iter().sum::<u64>() as f64 / n,
            per_call_max: self.allocs.iter().copied().max().unwrap_or(0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank() {
        let v: Vec<u64> = (1..=100).collect();
        assert_eq!(percentile(&v, 0.5), 50.0);
        assert_eq!(percentile(&v, 0.99), 99.0);
        assert_eq!(percentile(&v, 1.0), 100.0);
        assert_eq!(percentile(&[7], 0.99), 7.0);
        assert!(percentile(&[], 0.5).is_nan());
    }

    #[test]
    fn fastest_pass_takes_each_cycles_minimum_over_its_passes() {
        // Two recordings of 2 and 1 cycles, 3 passes each: [a0 a1] ×3, then [b0] ×3.
        let mut s = Samples::default();
        for (ns, allocs) in [(5, 0), (9, 1), (4, 2), (12, 0), (6, 0), (7, 0)] {
            s.push(ns, allocs);
        }
        for (ns, allocs) in [(30, 0), (20, 3), (25, 1)] {
            s.push(ns, allocs);
        }
        let f = s.fastest_pass(&[2, 1], 3).unwrap();
        assert_eq!(f.ns, vec![4, 7, 20]);
        assert_eq!(f.allocs, vec![2, 1, 3]);
        assert!(s.fastest_pass(&[2, 2], 3).is_none());
        assert!(s.fastest_pass(&[2, 1], 0).is_none());
    }
}
