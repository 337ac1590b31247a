//! The cycle's time budget: one clock shared by the controller and every Clarabel solver.
//!
//! Clarabel reads the clock through its termination callback, which it calls once per
//! interior-point iteration; the callback is boxed once, at construction, and only reads two
//! atomics afterwards, so arming the clock each cycle allocates nothing. The deadline is stored as
//! nanoseconds since an epoch taken at construction because an `Instant` cannot be stored
//! atomically, and atomics because Clarabel requires its callbacks to be `Send + Sync`.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// No deadline.
const NEVER: u64 = u64::MAX;

#[derive(Debug)]
struct Shared {
    epoch: Instant,
    /// The deadline, in ns since `epoch` ([`NEVER`]: none).
    at_ns: AtomicU64,
    /// Fault injection: every solve is stopped at its first check.
    fail: AtomicBool,
}

/// A handle on the shared clock (cheap to clone; clones see the same deadline).
#[derive(Debug, Clone)]
pub(crate) struct DeadlineClock(Arc<Shared>);

impl DeadlineClock {
    pub(crate) fn new() -> Self {
        Self(Arc::new(Shared {
            epoch: Instant::now(),
            at_ns: AtomicU64::new(NEVER),
            fail: AtomicBool::new(false),
        }))
    }

    /// Sets the deadline to `start + budget` (none for `None`).
    pub(crate) fn arm(&self, start: Instant, budget: Option<Duration>) {
        let at = budget.map_or(NEVER, |b| {
            let at = (start + b).saturating_duration_since(self.0.epoch);
            u64::try_from(at.as_nanos()).unwrap_or(NEVER)
        });
        self.0.at_ns.store(at, Ordering::Relaxed);
    }

    /// Whether the deadline has passed.
    pub(crate) fn passed(&self) -> bool {
        let at = self.0.at_ns.load(Ordering::Relaxed);
        at != NEVER && self.0.epoch.elapsed().as_nanos() >= u128::from(at)
    }

    pub(crate) fn set_fail(&self, fail: bool) {
        self.0.fail.store(fail, Ordering::Relaxed);
    }

    pub(crate) fn failing(&self) -> bool {
        self.0.fail.load(Ordering::Relaxed)
    }

    /// The termination callback for Clarabel: stop when failing or past the deadline.
    pub(crate) fn callback<I>(&self) -> impl FnMut(&I) -> bool + Send + Sync + 'static {
        let clock = self.clone();
        move |_: &I| clock.failing() || clock.passed()
    }
}
