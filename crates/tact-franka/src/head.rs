//! The scenario's head as a head source beside the robot's loop: a thread that follows the controller's
//! clock ([`SharedClock`]), captures the plan's true head through tact-sim's simulated motion capture
//! (its rate, latency, jitter and the scenario's tracking faults) and publishes each delivered sample into
//! the [`HeadSlot`] the callback reads. The callback never waits for it.
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use tact_risk::source::{HeadSource, UdpHeadSource, unix_now};
use tact_sim::mocap::{MocapSettings, MotionCapture};
use tact_sim::scenario::ScenarioPlan;

use crate::slot::{HeadSlot, SharedClock};

/// How often the source looks at the controller's clock (well under the motion capture's 33 ms frame
/// period, so a frame is published within a millisecond of its delivery time).
pub const POLL_PERIOD: Duration = Duration::from_micros(500);

/// A running scenario head source; stops when dropped or [`ScenarioHead::stop`]ped.
#[derive(Debug)]
pub struct ScenarioHead(FeedThread);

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
        Self(FeedThread::spawn(move |stop| {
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
        }))
    }

    /// Stops the source; returns how many samples it published.
    pub fn stop(self) -> u64 {
        self.0.stop()
    }
}

/// A thread that publishes head samples until told to stop (or dropped); it returns how many it
/// published.
#[derive(Debug)]
struct FeedThread {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<u64>>,
}

impl FeedThread {
    fn spawn(body: impl FnOnce(&AtomicBool) -> u64 + Send + 'static) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let stop = Arc::clone(&stop);
            std::thread::spawn(move || body(&stop))
        };
        Self {
            stop,
            thread: Some(thread),
        }
    }

    fn stop(mut self) -> u64 {
        self.stop.store(true, Ordering::Release);
        self.thread.take().map_or(0, |t| t.join().unwrap_or(0))
    }
}

impl Drop for FeedThread {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A motion-capture bridge's [`UdpHeadSource`] beside the robot's loop: a thread that polls it and
/// publishes each sample into the [`HeadSlot`] the callback reads, stamped on the controller's clock by
/// its age: a sample that left the bridge `a` seconds ago (its Unix stamp against this host's clock) is
/// stamped `now − a` on the controller's clock. On an arm, whose controller time is real time, that is
/// the Unix stamp less the run's start; on a simulator slower than real time (franka-sim on a loaded
/// machine) it keeps the samples' latency instead of stamping them ahead of the controller. The
/// source's reads never run in the callback, and the callback never waits for them.
#[derive(Debug)]
pub struct SourceHead(FeedThread);

impl SourceHead {
    /// Starts polling `source`: its clock starts now ([`HeadSource::start_clock`]), as the
    /// controller's does.
    pub fn start(mut source: UdpHeadSource, clock: Arc<SharedClock>, slot: Arc<HeadSlot>) -> Self {
        source.start_clock();
        Self(FeedThread::spawn(move |stop| {
            let mut published = 0u64;
            while !stop.load(Ordering::Acquire) {
                let now = clock.get();
                if let Some(mut sample) = source.poll(now) {
                    let age = unix_now() - (source.epoch() + sample.time);
                    sample.time = now - age;
                    slot.publish(&sample);
                    published += 1;
                }
                std::thread::sleep(POLL_PERIOD);
            }
            published
        }))
    }

    /// Stops polling; returns how many samples were published.
    pub fn stop(self) -> u64 {
        self.0.stop()
    }
}

/// Where the controller's head comes from on the robot.
pub enum HeadFeed {
    /// The scenario's head through tact-sim's simulated motion capture ([`ScenarioHead`]).
    Scenario,
    /// A motion-capture bridge's datagrams ([`SourceHead`]); the run's metrics then measure the head
    /// the controller believed in, there being no true head to compare with.
    Live(UdpHeadSource),
}

impl std::fmt::Debug for HeadFeed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Scenario => "HeadFeed::Scenario",
            Self::Live(_) => "HeadFeed::Live",
        })
    }
}
