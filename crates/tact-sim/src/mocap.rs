//! Head poses as a motion-capture system delivers them: sampled at ~30 Hz with jitter, delivered after a
//! latency, lost during dropouts, and with a scenario's faults ([`MocapFaults`]: lost frames, extra
//! latency, frames out of order, repeated time stamps, NaN poses, jumps). The controller runs at its
//! control rate (1 kHz by default) and sees a sample only in the cycle it arrives.
//!
//! [`PlannedHead`] is the scenario plan's [`HeadSource`]: the plan's head through this pipeline.
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use tact_risk::{HeadPose, HeadSample, HeadSource};

use crate::scenario::ScenarioPlan;

/// Settings of the simulated motion capture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MocapSettings {
    /// Frame rate \[Hz\]. Default 30 (the paper's OptiTrack).
    pub rate: f64,
    /// Delay from capture to delivery \[s\]. Default 0.02.
    pub latency: f64,
    /// Each frame's capture time is jittered uniformly by ± this \[s\]. Default 0.002.
    pub jitter: f64,
}

impl Default for MocapSettings {
    fn default() -> Self {
        Self {
            rate: 30.0,
            latency: 0.02,
            jitter: 0.002,
        }
    }
}

/// Faults of the motion capture (a scenario's `[tracking]`, docs/method.md §6), acting on the frames
/// captured within `window` (sim times \[s\]). Each is drawn per frame from the run's seed, from a
/// stream of its own: a run without faults draws exactly what it drew before there were faults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MocapFaults {
    /// Probability that a frame is lost.
    pub loss: f64,
    /// Delay from capture to delivery \[s\] replacing [`MocapSettings::latency`].
    pub latency: Option<f64>,
    /// A further delay, uniform in [0, this) \[s\].
    pub latency_jitter: f64,
    /// Probability that a frame is held back 1.5 frame periods: it arrives after the next one.
    pub out_of_order: f64,
    /// Probability that a frame carries the time stamp of the frame before it.
    pub duplicates: f64,
    /// Probability that a frame's position is NaN.
    pub nan_poses: f64,
    /// Probability that a frame's position is off by `jump_size` \[m\] horizontally.
    pub jumps: f64,
    pub jump_size: f64,
    pub window: (f64, f64),
}

impl Default for MocapFaults {
    fn default() -> Self {
        Self {
            loss: 0.0,
            latency: None,
            latency_jitter: 0.0,
            out_of_order: 0.0,
            duplicates: 0.0,
            nan_poses: 0.0,
            jumps: 0.0,
            jump_size: 1.0,
            window: (f64::NEG_INFINITY, f64::INFINITY),
        }
    }
}

/// Counts of what the faults did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultCounts {
    pub lost: u64,
    pub delayed: u64,
    pub reordered: u64,
    pub duplicated: u64,
    pub nan: u64,
    pub jumped: u64,
}

/// Frames in flight at most: a second of latency at 60 Hz.
const IN_FLIGHT: usize = 64;

/// The capture pipeline. Frames in flight are kept in a fixed ring, so polling never allocates.
#[derive(Debug)]
pub struct MotionCapture {
    settings: MocapSettings,
    faults: MocapFaults,
    rng: StdRng,
    fault_rng: StdRng,
    next_capture: f64,
    /// Frames captured and not yet delivered, with their delivery times.
    in_flight: [Option<(HeadSample, f64)>; IN_FLIGHT],
    last_stamp: Option<f64>,
    delivered: u64,
    dropped: u64,
    fault_counts: FaultCounts,
}

impl MotionCapture {
    /// A pipeline whose jitter is drawn from `seed`.
    pub fn new(settings: MocapSettings, seed: u64) -> Self {
        Self::with_faults(settings, seed, MocapFaults::default())
    }

    /// A pipeline with `faults`, drawn from `seed` too.
    pub fn with_faults(settings: MocapSettings, seed: u64, faults: MocapFaults) -> Self {
        Self {
            settings,
            faults,
            rng: StdRng::seed_from_u64(seed),
            // Its own stream, so that the jitter's draws are those of a run without faults.
            fault_rng: StdRng::seed_from_u64(seed ^ 0x5eed_fa17_0000_0000),
            next_capture: 0.0,
            in_flight: [None; IN_FLIGHT],
            last_stamp: None,
            delivered: 0,
            dropped: 0,
            fault_counts: FaultCounts::default(),
        }
    }

    fn draw(&mut self, p: f64) -> bool {
        p > 0.0 && self.fault_rng.random::<f64>() < p
    }

    /// A frame captured at `now`, after the faults; `None` when it is lost.
    fn capture(&mut self, now: f64, pose: &HeadPose) -> Option<(HeadSample, f64)> {
        let mut sample = HeadSample::new(now, *pose);
        let f = self.faults;
        let faulty = now >= f.window.0 && now < f.window.1;
        let latency = match f.latency {
            Some(l) if faulty => l,
            _ => self.settings.latency,
        };
        let mut deliver = sample.time + latency;
        if faulty {
            if self.draw(f.loss) {
                self.fault_counts.lost += 1;
                return None;
            }
            if self.draw(f.nan_poses) {
                sample.position.x = f64::NAN;
                self.fault_counts.nan += 1;
            }
            if self.draw(f.jumps) {
                let angle = self.fault_rng.random_range(0.0..std::f64::consts::TAU);
                sample.position.x += f.jump_size * angle.cos();
                sample.position.y += f.jump_size * angle.sin();
                self.fault_counts.jumped += 1;
            }
            if self.draw(f.duplicates)
                && let Some(previous) = self.last_stamp
            {
                sample.time = previous;
                self.fault_counts.duplicated += 1;
            }
            if f.latency_jitter > 0.0 {
                deliver += self.fault_rng.random_range(0.0..f.latency_jitter);
                self.fault_counts.delayed += 1;
            }
            if self.draw(f.out_of_order) {
                deliver += 1.5 / self.settings.rate;
                self.fault_counts.reordered += 1;
            }
        }
        self.last_stamp = Some(sample.time);
        Some((sample, deliver))
    }

    /// One controller cycle at time `now`: captures the true pose if a frame is due (and `visible`), and
    /// returns the newest frame (by time stamp) whose delivery time has come.
    pub fn poll(&mut self, now: f64, pose: &HeadPose, visible: bool) -> Option<HeadSample> {
        if now + 1e-12 >= self.next_capture {
            let period = 1.0 / self.settings.rate;
            if visible {
                match self.capture(now, pose) {
                    Some(frame) => match self.in_flight.iter().position(Option::is_none) {
                        Some(k) => self.in_flight[k] = Some(frame),
                        None => self.dropped += 1,
                    },
                    None => self.dropped += 1,
                }
            } else {
                self.dropped += 1;
            }
            let j = self.settings.jitter;
            let jitter = if j > 0.0 {
                self.rng.random_range(-j..j)
            } else {
                0.0
            };
            self.next_capture += (period + jitter).max(0.25 * period);
        }
        let mut newest: Option<HeadSample> = None;
        for slot in &mut self.in_flight {
            if let Some((s, deliver)) = slot
                && now + 1e-12 >= *deliver
            {
                if newest.is_none_or(|n| s.time > n.time) {
                    newest = Some(*s);
                }
                *slot = None;
            }
        }
        if newest.is_some() {
            self.delivered += 1;
        }
        newest
    }

    /// Frames delivered and frames lost so far.
    pub fn counts(&self) -> (u64, u64) {
        (self.delivered, self.dropped)
    }

    /// What the faults did so far.
    pub fn fault_counts(&self) -> FaultCounts {
        self.fault_counts
    }
}

/// The scenario plan's head as a [`HeadSource`]: its pose and visibility through the motion capture.
/// The capture was running before the controller started, so the first poll (at time 0, head visible)
/// returns the frame captured one latency earlier.
#[derive(Debug)]
pub struct PlannedHead<'a> {
    plan: &'a ScenarioPlan,
    mocap: MotionCapture,
    latency: f64,
    started: bool,
}

impl<'a> PlannedHead<'a> {
    /// `plan`'s head through a pipeline with `settings`, its jitter and faults drawn from `seed`.
    pub fn new(plan: &'a ScenarioPlan, settings: MocapSettings, seed: u64) -> Self {
        Self {
            plan,
            mocap: MotionCapture::with_faults(settings, seed, plan.faults),
            latency: settings.latency,
            started: false,
        }
    }

    /// The motion capture (its counts).
    pub fn mocap(&self) -> &MotionCapture {
        &self.mocap
    }
}

impl HeadSource for PlannedHead<'_> {
    fn poll(&mut self, now: f64) -> Option<HeadSample> {
        let head = self.plan.head_pose(now);
        let first = !self.started && now == 0.0;
        self.started = true;
        if first && self.plan.visible(0.0) {
            Some(HeadSample::new(-self.latency, head))
        } else {
            self.mocap.poll(now, &head, self.plan.visible(now))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};

    #[test]
    fn thirty_hertz_with_latency() {
        let mut m = MotionCapture::new(
            MocapSettings {
                jitter: 0.0,
                ..MocapSettings::default()
            },
            1,
        );
        let pose = HeadPose::new(Vector3::new(1.0, 0.0, 1.0), UnitQuaternion::identity());
        let mut arrivals = Vec::new();
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            if let Some(s) = m.poll(t, &pose, true) {
                arrivals.push((t, s.time));
            }
        }
        assert_eq!(arrivals.len(), 30, "{arrivals:?}");
        for (arrived, captured) in &arrivals {
            assert!((arrived - captured - 0.02).abs() < 1.5e-3);
        }
        // A dropout delivers nothing.
        let none = (1000..1300)
            .filter_map(|k| m.poll(k as f64 * 1e-3, &pose, false))
            .count();
        assert!(
            none <= 1,
            "only a frame captured before the dropout may still arrive"
        );
    }
}
