//! The scenario's head as a head source beside the robot's loop: a thread that follows the controller's
//! clock ([`SharedClock`]), captures the plan's true head through tact-sim's simulated motion capture
//! (its rate, latency, jitter and the scenario's tracking faults) and publishes each delivered sample into
//! the [`HeadSlot`] the callback reads. The callback never waits for it.
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use tact_sim::mocap::{MocapSettings, MotionCapture};
use tact_sim::scenario::ScenarioPlan;

use crate::slot::{HeadSlot, SharedClock};

/// How often the source looks at the controller's clock (well under the motion capture's 33 ms frame
/// period, so a frame is published within a millisecond of its delivery time).
pub const POLL_PERIOD: Duration = Duration::from_micros(500);

/// A running scenario head source; stops when dropped or [`ScenarioHead::stop`]ped.
#[derive(Debug)]
pub struct ScenarioHead {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<u64>>,
}

impl ScenarioHead {
    /// Starts the source for `plan`, the motion capture of `settings` seeded with `seed`, publishing
    /// into `slot` on `clock`'s time.
    pub fn start(
        plan: ScenarioPlan,
        settings: MocapSettings,
        seed: u64,
        clock: Arc<SharedClock>,
        slot: Arc<HeadSlot>,
    ) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let stop = Arc::clone(&stop);
            std::thread::spawn(move || {
                let mut mocap = MotionCapture::with_faults(settings, seed, plan.faults);
                // The motion capture was running before the controller started: its first frame is
                // there at t = 0, as in tact-sim's loop.
                if plan.visible(0.0) {
                    slot.publish(&tact_risk::HeadSample::new(
                        -settings.latency,
                        plan.head_pose(0.0),
                    ));
                }
                let mut last = f64::NEG_INFINITY;
                let mut published = 0u64;
                while !stop.load(Ordering::Acquire) {
                    let t = clock.get();
                    if t > last {
                        // Every millisecond of controller time since the last look, as tact-sim's
                        // loop polls it every cycle.
                        let mut now = if last.is_finite() { last + 1e-3 } else { t };
                        while now <= t + 1e-12 {
                            let head = plan.head_pose(now);
                            if let Some(sample) = mocap.poll(now, &head, plan.visible(now)) {
                                slot.publish(&sample);
                                published += 1;
                            }
                            now += 1e-3;
                        }
                        last = now - 1e-3;
                    }
                    std::thread::sleep(POLL_PERIOD);
                }
                published
            })
        };
        Self {
            stop,
            thread: Some(thread),
        }
    }

    /// Stops the source; returns how many samples it published.
    pub fn stop(mut self) -> u64 {
        self.stop.store(true, Ordering::Release);
        self.thread.take().map_or(0, |t| t.join().unwrap_or(0))
    }
}

impl Drop for ScenarioHead {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
