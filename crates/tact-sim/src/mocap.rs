//! Head poses as a motion-capture system delivers them: sampled at ~30 Hz with jitter, delivered after a
//! latency, and lost during dropouts. The controller runs at its control rate (1 kHz by default) and
//! sees a sample only in the cycle it arrives.
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use tact_risk::{HeadPose, HeadSample};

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

/// The capture pipeline. Frames in flight are kept in a fixed ring, so polling never allocates.
#[derive(Debug)]
pub struct MotionCapture {
    settings: MocapSettings,
    rng: StdRng,
    next_capture: f64,
    in_flight: [Option<HeadSample>; 16],
    delivered: u64,
    dropped: u64,
}

impl MotionCapture {
    /// A pipeline whose jitter is drawn from `seed`.
    pub fn new(settings: MocapSettings, seed: u64) -> Self {
        Self {
            settings,
            rng: StdRng::seed_from_u64(seed),
            next_capture: 0.0,
            in_flight: [None; 16],
            delivered: 0,
            dropped: 0,
        }
    }

    /// One controller cycle at time `now`: captures the true pose if a frame is due (and `visible`), and
    /// returns the newest frame whose delivery time has come.
    pub fn poll(&mut self, now: f64, pose: &HeadPose, visible: bool) -> Option<HeadSample> {
        if now + 1e-12 >= self.next_capture {
            let period = 1.0 / self.settings.rate;
            if visible {
                let slot = self.in_flight.iter().position(Option::is_none);
                match slot {
                    Some(k) => self.in_flight[k] = Some(HeadSample::new(now, *pose)),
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
            if let Some(s) = slot
                && now + 1e-12 >= s.time + self.settings.latency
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
