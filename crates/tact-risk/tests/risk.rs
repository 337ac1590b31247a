//! The "Risk" claims of issue 4, each with numbers: r in [0, 1], maximum near and facing away, minimum
//! far and watching, r falls with d, the closed form, α = (1 − r) α_max, the clock, dropouts, d = 0 and
//! the sign of v.

use std::f64::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};
use tact_risk::{
    ClockSettings, ClosestPoint, DirectionSource, HeadPose, HeadSample, LostTracking,
    LostTrackingSettings, MonitorSettings, NeverSeenPolicy, PhaseClock, RiskBasis, RiskIndicator,
    RiskMonitor, RiskParams, TrackerSettings, TrackingStatus,
};

/// A head at the origin with its gaze at angle `omega` from the direction (+x) to a robot point at
/// distance `d` on the x axis.
fn head_and_point(d: f64, omega: f64) -> (HeadPose, ClosestPoint) {
    let gaze = Vector3::new(omega.cos(), omega.sin(), 0.0);
    let head = HeadPose::looking_along(Vector3::zeros(), &gaze);
    let closest = ClosestPoint::new(Vector3::new(d, 0.0, 0.0), Vector3::z());
    (head, closest)
}

fn indicator() -> RiskIndicator {
    RiskIndicator::new(RiskParams::default()).unwrap()
}

#[test]
fn near_and_facing_away_is_maximal() {
    let (head, closest) = head_and_point(0.01, PI);
    let state = indicator().evaluate(&head, &closest);
    let geometry = state.geometry.unwrap();
    assert!((geometry.distance - 0.01).abs() < 1e-15);
    assert!(
        (geometry.gaze_angle - PI).abs() < 1e-7,
        "{}",
        geometry.gaze_angle
    );
    // exp(-0.01²/(2·0.25²)) = 0.99920...
    assert!(state.risk > 0.999, "r = {}", state.risk);
    assert!((state.risk - (-0.0008f64).exp()).abs() < 1e-12);
    assert_eq!(state.basis, RiskBasis::Measured);
}

#[test]
fn far_and_watching_is_minimal() {
    let (head, closest) = head_and_point(2.0, 0.0);
    let state = indicator().evaluate(&head, &closest);
    assert!(state.geometry.unwrap().gaze_angle.abs() < 1e-7);
    // exp(-32) exp(-π²/2) ≈ 9.7e-17.
    assert!(state.risk < 1e-10, "r = {}", state.risk);
    let expected = (-32.0 - PI * PI / 2.0f64).exp();
    assert!((state.risk - expected).abs() < 1e-20);
    assert!((state.phase_rate - 2.0).abs() < 1e-12);
    assert!(state.force.norm() < 30.0 * 1e-10);
}

#[test]
fn closed_form_at_hand_computed_points() {
    let indicator = indicator();
    let cases = [
        // (d, ω, r)
        (0.25, PI, (-0.5f64).exp()),       // d = σ_d, facing away
        (0.0, PI - 1.0, (-0.5f64).exp()),  // ω − π = σ_ω
        (0.5, PI, (-2.0f64).exp()),        // d = 2σ_d
        (0.25, PI - 1.0, (-1.0f64).exp()), // both one σ off
        (0.0, 0.0, (-PI * PI / 2.0).exp()),
    ];
    for (d, omega, expected) in cases {
        assert!(
            (indicator.risk_at(d, omega) - expected).abs() < 1e-15,
            "d {d}, ω {omega}"
        );
    }
    // The same through the geometry (ω up to the arccos rounding near 0 and π).
    for (d, omega, expected) in [
        (0.25, PI, (-0.5f64).exp()),
        (0.25, PI / 2.0, (-0.5 - PI * PI / 8.0f64).exp()),
        (1.0, 2.0, (-8.0 - (2.0 - PI).powi(2) / 2.0f64).exp()),
    ] {
        let (head, closest) = head_and_point(d, omega);
        let state = indicator.evaluate(&head, &closest);
        assert!(
            (state.risk - expected).abs() < 1e-9,
            "d {d}, ω {omega}: r {} vs {expected}",
            state.risk
        );
    }
}

#[test]
fn risk_strictly_decreases_with_distance() {
    let indicator = indicator();
    for omega in [0.0, 1.0, PI / 2.0, 2.5, PI] {
        let mut previous = f64::INFINITY;
        for i in 1..=200 {
            let d = 0.005 * i as f64; // up to 1 m, where r is still > 1e-4·(gaze term)
            let (head, closest) = head_and_point(d, omega);
            let risk = indicator.evaluate(&head, &closest).risk;
            assert!(risk < previous, "ω {omega}, d {d}: {risk} !< {previous}");
            previous = risk;
        }
    }
}

#[test]
fn phase_rate_is_one_minus_risk_times_max() {
    let indicator = RiskIndicator::new(RiskParams {
        max_phase_rate: 3.0,
        ..Default::default()
    })
    .unwrap();
    for (d, omega) in [(0.01, PI), (0.25, PI), (0.3, 1.0), (2.0, 0.0)] {
        let (head, closest) = head_and_point(d, omega);
        let state = indicator.evaluate(&head, &closest);
        assert!((state.phase_rate - (1.0 - state.risk) * 3.0).abs() < 1e-15);
        assert!((state.force.norm() - state.risk * 30.0).abs() < 1e-12);
    }
}

#[test]
fn v_points_from_head_to_robot_and_pushes_robot_away() {
    // Robot point at (1, 2, 0.5) relative to a head at (0.2, -0.3, 1.4).
    let x_u = Vector3::new(0.2, -0.3, 1.4);
    let x_o = x_u + Vector3::new(0.1, 0.2, -0.05);
    let head = HeadPose::looking_along(x_u, &Vector3::new(-1.0, 0.0, 0.0));
    let state = indicator().evaluate(&head, &ClosestPoint::new(x_o, Vector3::z()));
    let geometry = state.geometry.unwrap();
    assert!((geometry.head_to_robot - (x_o - x_u)).norm() < 1e-15);
    let expected_direction = (x_o - x_u).normalize();
    assert!((state.direction - expected_direction).norm() < 1e-15);
    assert!((state.force - expected_direction * state.risk * 30.0).norm() < 1e-12);
    // Moving the robot point along f_O increases its distance to the head.
    let moved = x_o + state.force * 1e-3;
    assert!((moved - x_u).norm() > (x_o - x_u).norm() + 1e-4);
}

#[test]
fn head_inside_geometry_is_finite_and_uses_fallback() {
    let indicator = indicator();
    let x = Vector3::new(0.4, 0.1, 1.0);
    let head = HeadPose::looking_along(x, &Vector3::y());
    let state = indicator.evaluate(&head, &ClosestPoint::new(x, Vector3::new(0.0, 0.0, 2.0)));
    assert_eq!(state.basis, RiskBasis::Contact);
    assert_eq!(state.direction_source, DirectionSource::Fallback);
    assert_eq!(state.risk, 1.0);
    assert_eq!(state.phase_rate, 0.0);
    assert!((state.force - Vector3::new(0.0, 0.0, 30.0)).norm() < 1e-15);
    let geometry = state.geometry.unwrap();
    assert_eq!(geometry.distance, 0.0);
    assert_eq!(geometry.gaze_angle, PI);

    // Sub-contact distance (1e-9 m): same, not rounding noise.
    let near = ClosestPoint::new(x + Vector3::new(1e-9, 0.0, 0.0), Vector3::z());
    let state = indicator.evaluate(&head, &near);
    assert_eq!(state.basis, RiskBasis::Contact);
    assert!((state.direction - Vector3::z()).norm() < 1e-15);

    // No usable fallback: away from the gaze.
    let state = indicator.evaluate(&head, &ClosestPoint::new(x, Vector3::zeros()));
    assert_eq!(state.direction_source, DirectionSource::OppositeGaze);
    assert!((state.direction + Vector3::y()).norm() < 1e-15);
    let state = indicator.evaluate(&head, &ClosestPoint::new(x, Vector3::repeat(f64::NAN)));
    assert_eq!(state.direction_source, DirectionSource::OppositeGaze);
    assert!(state.force.iter().all(|c| c.is_finite()));
}

#[test]
fn non_finite_inputs_give_maximal_risk() {
    let indicator = indicator();
    let head = HeadPose::new(Vector3::zeros(), UnitQuaternion::identity());
    for x_o in [
        Vector3::new(f64::NAN, 0.0, 0.0),
        Vector3::new(0.0, f64::INFINITY, 0.0),
        Vector3::new(f64::MAX, 0.0, 0.0) * 1.0,
    ] {
        let mut head = head;
        if x_o.x == f64::MAX {
            head.position.x = -f64::MAX; // v overflows
        }
        let state = indicator.evaluate(&head, &ClosestPoint::new(x_o, Vector3::x()));
        assert_eq!(state.basis, RiskBasis::InvalidInput, "{x_o:?}");
        assert_eq!(state.risk, 1.0);
        assert!((state.force - Vector3::new(30.0, 0.0, 0.0)).norm() < 1e-15);
    }
}

#[test]
fn clock_runs_at_real_time_when_risk_is_zero() {
    let mut clock = PhaseClock::new(2.0, ClockSettings::default()).unwrap();
    for _ in 0..1000 {
        clock.advance(2.0, 1e-3);
    }
    assert!(
        (clock.phase_time() - 1.0).abs() < 1e-9,
        "{}",
        clock.phase_time()
    );
    // s = exp(-α_max t)
    assert!((clock.phase() - (-2.0f64).exp()).abs() < 1e-9);
}

#[test]
fn clock_runs_at_half_speed_at_half_risk_and_stops_at_full_risk() {
    let indicator = indicator();
    let mut clock = PhaseClock::new(2.0, ClockSettings::default()).unwrap();
    let half = indicator.phase_rate_for(0.5);
    assert_eq!(half, 1.0);
    let mut previous = 0.0;
    for _ in 0..1000 {
        let t = clock.advance(half, 1e-3);
        // Each step advances exactly (1 − r)·dt (to rounding).
        assert!((t - previous - 0.5e-3).abs() < 1e-15);
        previous = t;
    }
    assert!((clock.phase_time() - 0.5).abs() < 1e-9);

    let stopped = indicator.phase_rate_for(1.0);
    assert_eq!(stopped, 0.0);
    for _ in 0..1000 {
        clock.advance(stopped, 1e-3);
    }
    assert_eq!(clock.phase_time(), previous);
    assert_eq!(clock.status(), tact_risk::ClockStatus::Stopped);

    // A varying α: the phase time is the integral of (1 − r), not −ln(s)/α.
    let mut clock = PhaseClock::new(2.0, ClockSettings::default()).unwrap();
    for step in 0..1000 {
        let risk = if step < 500 { 0.0 } else { 0.75 };
        clock.advance(indicator.phase_rate_for(risk), 1e-3);
    }
    assert!((clock.phase_time() - (0.5 + 0.125)).abs() < 1e-9);
}

/// A motion-capture stream: 30 Hz samples with ±3 ms jitter (deterministic xorshift), of a head at
/// x = 1 + 0.001·k on the x axis looking along +x.
struct Mocap {
    next: f64,
    index: u64,
    rng: u64,
}

impl Mocap {
    fn new(start: f64) -> Self {
        Self {
            next: start,
            index: 0,
            rng: 0x9E37_79B9_7F4A_7C15,
        }
    }

    /// The sample delivered in the 1 kHz cycle at `now`, if one is due.
    fn poll(&mut self, now: f64) -> Option<HeadSample> {
        if now + 1e-12 < self.next {
            return None;
        }
        let time = self.next;
        // xorshift: jitter in [-3, 3] ms around the 30 Hz grid
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        let jitter = ((self.rng % 6001) as f64 - 3000.0) * 1e-6;
        self.index += 1;
        self.next = time + 1.0 / 30.0 + jitter;
        let x = 1.0 + 0.001 * self.index as f64;
        Some(HeadSample::new(
            time,
            HeadPose::looking_along(Vector3::new(x, 0.0, 0.0), &Vector3::x()),
        ))
    }
}

#[test]
fn dropouts_go_stale_after_timeout_and_recover() {
    // The last pose held as it came (prediction off): what the gap does to a held pose, with the
    // maximal-risk behaviour (f_max from the last known pose), ramped over 50 ms both ways.
    let ramp = 0.05;
    let mut monitor = RiskMonitor::new(MonitorSettings {
        tracker: TrackerSettings {
            prediction: None,
            ..Default::default()
        },
        lost_tracking: LostTrackingSettings {
            policy: LostTracking::MaximalRisk,
            ramp_time: ramp,
        },
        ..Default::default()
    })
    .unwrap();
    let robot = Vector3::new(0.7, 0.0, 0.0);
    let closest = ClosestPoint::new(robot, Vector3::z());
    let mut mocap = Mocap::new(0.0);
    let cycle = |k: u64| k as f64 * 1e-3;

    // 1 s of tracking at 30 Hz with jitter.
    let mut last_sample: Option<HeadSample> = None;
    for k in 0..=1000 {
        let now = cycle(k);
        let sample = mocap.poll(now);
        if sample.is_some() {
            last_sample = sample;
        }
        let out = monitor.update(now, sample, closest);
        assert_eq!(out.risk.basis, RiskBasis::Measured);
        let expected = if sample.is_some() {
            TrackingStatus::Tracking
        } else {
            TrackingStatus::Holding
        };
        assert_eq!(out.head.status, expected, "cycle {k}");
        assert!(out.risk.risk < 1.0);
    }
    let last = last_sample.unwrap();
    let tracked_phase = monitor.output().phase_time;
    // The head (x ≈ 1.03) faces +x, away from the robot at 0.7: r around 0.4, clock slowed.
    let r = monitor.output().risk.risk;
    assert!(r > 0.2 && r < 0.6, "r = {r}");
    assert!(
        tracked_phase > 0.4 && tracked_phase < 0.8,
        "{tracked_phase}"
    );

    // A 0.3 s gap.
    let gap_start = cycle(1001);
    let mut stale_from = None;
    for k in 1001..1300 {
        let now = cycle(k);
        let out = *monitor.update(now, None, closest);
        let age = now - last.time;
        // Pose held at the last sample.
        assert_eq!(out.head.pose.unwrap().position, last.position);
        if age < 0.1 - 1e-9 {
            assert_eq!(out.head.status, TrackingStatus::Holding, "age {age}");
            assert!(out.risk.risk < 1.0);
        } else if age >= 0.1 + 1e-9 && age < 0.1 + ramp + 2e-3 {
            // Ramping in: r rises from the tracked value toward 1, by 1/50 of the way per cycle.
            stale_from.get_or_insert(now);
            assert_eq!(out.head.status, TrackingStatus::Stale, "age {age}");
            assert!(out.risk.risk >= r - 1e-12 && out.risk.risk <= 1.0);
        } else if age >= 0.1 + ramp + 2e-3 {
            stale_from.get_or_insert(now);
            assert_eq!(out.head.status, TrackingStatus::Stale, "age {age}");
            assert_eq!(out.risk.basis, RiskBasis::HeadStale);
            assert_eq!(out.risk.risk, 1.0);
            assert_eq!(out.risk.phase_rate, 0.0);
            // Repulsion of f_max pointing from the last known head position to the robot: −x.
            let away = (robot - last.position).normalize();
            assert!((out.risk.force - away * 30.0).norm() < 1e-12);
            assert!(out.risk.force.x < -29.99);
        }
    }
    let stale_from = stale_from.unwrap();
    assert!(stale_from - last.time < 0.1 + 1e-3 + 1e-9 && stale_from > gap_start);
    // The clock stopped while stale: it advanced only during the holding part of the gap (< 0.1 s) and
    // the ramp (50 ms).
    let phase_after_gap = monitor.output().phase_time;
    assert!(phase_after_gap - tracked_phase < 0.1 + ramp);
    let phase_at_stale = phase_after_gap;
    let out = *monitor.update(cycle(1300), None, closest);
    assert_eq!(out.phase_time, phase_at_stale);
    assert_eq!(monitor.tracker().counters().stale_episodes, 1);

    // Samples resume: tracking again at the first one.
    let mut mocap = Mocap::new(cycle(1301));
    let out = *monitor.update(cycle(1301), mocap.poll(cycle(1301)), closest);
    assert_eq!(out.head.status, TrackingStatus::Tracking);
    assert!(out.risk.risk < 1.0 && out.risk.phase_rate > 0.0);
    for k in 1302..1600 {
        let now = cycle(k);
        let out = monitor.update(now, mocap.poll(now), closest);
        assert_ne!(out.head.status, TrackingStatus::Stale);
        if now >= cycle(1301) + ramp + 1e-9 {
            assert_eq!(out.risk.basis, RiskBasis::Measured, "cycle {k}");
        }
    }
    assert!(monitor.output().phase_time > phase_at_stale + 0.1);
}

#[test]
fn never_seen_policies_in_the_monitor() {
    let closest = ClosestPoint::new(Vector3::zeros(), Vector3::z());
    // Default: maximal risk, the clock waits, no force.
    let mut monitor = RiskMonitor::new(MonitorSettings::default()).unwrap();
    for k in 0..100 {
        let out = monitor.update(k as f64 * 1e-3, None, closest);
        assert_eq!(out.head.status, TrackingStatus::NeverSeen);
        assert_eq!(out.risk.basis, RiskBasis::HeadNeverSeen);
        assert_eq!(out.risk.risk, 1.0);
        assert_eq!(out.risk.force, Vector3::zeros());
        assert_eq!(out.phase_time, 0.0);
    }
    // No user: real time.
    let mut monitor = RiskMonitor::new(MonitorSettings {
        tracker: TrackerSettings {
            never_seen: NeverSeenPolicy::NoUser,
            ..Default::default()
        },
        ..Default::default()
    })
    .unwrap();
    let mut called = false;
    for k in 0..=1000 {
        let out = monitor.update_with(k as f64 * 1e-3, None, |_| {
            called = true;
            closest
        });
        assert_eq!(out.risk.basis, RiskBasis::NoUser);
        assert_eq!(out.risk.risk, 0.0);
    }
    assert!(!called);
    assert!((monitor.output().phase_time - 1.0).abs() < 1e-9);
}

#[test]
fn monitor_clock_follows_risk_in_real_time() {
    // A head facing away at d = σ_d from a fixed point: r = e^{-1/2}, phase time = (1 − r)·elapsed.
    let mut monitor = RiskMonitor::new(MonitorSettings::default()).unwrap();
    let head = HeadPose::looking_along(Vector3::zeros(), &Vector3::new(-1.0, 0.0, 0.0));
    let closest = ClosestPoint::new(Vector3::new(0.25, 0.0, 0.0), Vector3::z());
    for k in 0..=1000 {
        let now = k as f64 * 1e-3;
        let sample = (k % 33 == 0).then(|| HeadSample::new(now, head));
        let out = monitor.update(now, sample, closest);
        if k == 0 {
            assert_eq!(out.phase_time, 0.0);
        }
    }
    let r = (-0.5f64).exp();
    let out = monitor.output();
    assert!((out.risk.risk - r).abs() < 1e-12);
    assert!(
        (out.phase_time - (1.0 - r)).abs() < 1e-9,
        "{}",
        out.phase_time
    );
    // Time going backwards does not move the clock.
    let before = out.phase_time;
    let out = *monitor.update(0.5, None, closest);
    assert_eq!(out.phase_time, before);
    assert_eq!(out.step, 0.0);
    assert_eq!(monitor.non_monotonic_times(), 1);
    monitor.restart_clock();
    assert_eq!(monitor.output().phase_time, 0.0);
}

#[test]
fn a_held_clock_stops_the_phase_but_not_the_risk() {
    // r = e^{-1/2} as above; held for the middle 400 ms, the phase advances (1 − r)·0.6 s in all.
    let mut monitor = RiskMonitor::new(MonitorSettings::default()).unwrap();
    let head = HeadPose::looking_along(Vector3::zeros(), &Vector3::new(-1.0, 0.0, 0.0));
    let closest = ClosestPoint::new(Vector3::new(0.25, 0.0, 0.0), Vector3::z());
    let r = (-0.5f64).exp();
    for k in 0..=1000 {
        let now = k as f64 * 1e-3;
        monitor.set_clock_held((300..700).contains(&k));
        let sample = (k % 33 == 0).then(|| HeadSample::new(now, head));
        let out = monitor.update(now, sample, closest);
        if (301..700).contains(&k) {
            assert_eq!(out.risk.phase_rate, 0.0, "cycle {k}");
            assert!((out.risk.risk - r).abs() < 1e-12);
        }
    }
    let phase_time = monitor.output().phase_time;
    assert!((phase_time - (1.0 - r) * 0.6).abs() < 1e-9, "{phase_time}");
    monitor.set_clock_held(true);
    monitor.reset();
    assert!(!monitor.clock_held());
}

#[test]
fn update_with_queries_the_held_head_position() {
    let mut monitor = RiskMonitor::new(MonitorSettings::default()).unwrap();
    let head = HeadPose::looking_along(Vector3::new(0.5, 0.5, 1.5), &Vector3::x());
    monitor.update_with(0.0, Some(HeadSample::new(0.0, head)), |x_u| {
        ClosestPoint::new(x_u + Vector3::new(0.0, 0.0, -0.3), Vector3::x())
    });
    let mut asked = None;
    let out = monitor.update_with(0.02, None, |x_u| {
        asked = Some(*x_u);
        ClosestPoint::new(x_u + Vector3::new(0.0, 0.0, -0.3), Vector3::x())
    });
    assert_eq!(out.head.status, TrackingStatus::Holding);
    assert_eq!(asked, Some(head.position));
    assert!((out.risk.geometry.unwrap().distance - 0.3).abs() < 1e-12);
}

/// A head walking at 1.6 m/s (ISO 13855's walking speed) on a circle of 1 m radius (2.6 m/s² toward
/// its centre, a tight turn), captured at 30 Hz and delivered 20 ms later: held, the pose the
/// controller uses lags the true head by up to 1.6 × (20 + 33) ms = 85 mm; predicted (the default), by
/// under 10 mm once the filter has seen a few frames (a constant-velocity model cuts the turn's chord:
/// a·τ²/2 = 3.6 mm at τ = 53 ms, plus the filter's lag), and the truth stays within 3σ_p(τ) per axis
/// (σ_p at the cycle's own extrapolation, `sigma_over_frame = false`: the bound over the frame is never
/// below it).
#[test]
fn a_walking_head_is_predicted_through_the_latency() {
    let speed = 1.6;
    let truth = |t: f64| {
        let a = speed * t;
        Vector3::new(a.cos(), a.sin(), 1.5)
    };
    let closest = ClosestPoint::new(Vector3::new(0.5, 0.0, 1.0), Vector3::z());
    let run = |prediction| {
        let mut monitor = RiskMonitor::new(MonitorSettings {
            tracker: TrackerSettings {
                prediction,
                ..Default::default()
            },
            ..Default::default()
        })
        .unwrap();
        let (mut worst, mut outside_3_sigma) = (0.0f64, 0);
        let mut next_capture = 0.0;
        let mut in_flight: Option<HeadSample> = None;
        for k in 0..1500 {
            let now = k as f64 * 1e-3;
            // Capture every 1/30 s; deliver 20 ms later.
            if in_flight.is_none() && now >= next_capture {
                let pose = HeadPose::looking_along(truth(next_capture), &Vector3::x());
                in_flight = Some(HeadSample::new(next_capture, pose));
                next_capture += 1.0 / 30.0;
            }
            let delivered = in_flight.filter(|s| now >= s.time + 0.02);
            if delivered.is_some() {
                in_flight = None;
            }
            let out = monitor.update(now, delivered, closest);
            if now > 0.3 {
                let e = out.head;
                let error = (e.pose.unwrap().position - truth(now)).norm();
                worst = worst.max(error);
                let per_axis = (e.pose.unwrap().position - truth(now)).amax();
                if e.sigma > 0.0 && per_axis > 3.0 * e.sigma {
                    outside_3_sigma += 1;
                }
            }
        }
        (worst, outside_3_sigma)
    };
    let (held, _) = run(None);
    // The calibration of σ_p(τ) itself, not of its bound over the frame (which is ≥ it).
    let (predicted, outside) = run(Some(tact_risk::PredictorSettings {
        sigma_over_frame: false,
        ..tact_risk::PredictorSettings::default()
    }));
    println!(
        "held: {:.1} mm behind at worst; predicted: {:.2} mm",
        held * 1e3,
        predicted * 1e3
    );
    assert!(held > 0.08, "held {held}");
    assert!(predicted < 0.010, "predicted {predicted}");
    assert_eq!(outside, 0);
}
