//! The synthetic demonstrations: in the WAM's workspace, at 0.01 s, seeded, with the variability structure of
//! docs/method.md §6; stochastic reproductions of the learned models vary like them (docs/method.md §7, claim 1).
use tact_skill::synthetic::{SHOULDER, TOOL_DOWN, generate};
use tact_skill::{LearnParams, ReproduceOptions, Task, learn};

/// Standard deviation across demonstrations of coordinate d at the normalised time s ∈ [0, 1].
fn spread(demos: &[tact_skill::Demonstration], s: f64, d: usize) -> f64 {
    let vals: Vec<f64> = demos
        .iter()
        .map(|demo| {
            let n = ((demo.samples() - 1) as f64 * s).round() as usize;
            demo.position()[n * 3 + d]
        })
        .collect();
    let mean = vals.iter().sum::<f64>() / vals.len() as f64;
    (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (vals.len() - 1) as f64).sqrt()
}

#[test]
fn every_point_is_reachable_for_many_seeds() {
    for task in [Task::Tray, Task::Ironing] {
        for seed in 0..40 {
            for d in generate(task, 7, seed).unwrap() {
                assert_eq!(d.dt(), 0.01);
                assert_eq!(d.dim(), 3);
                for p in d.position().chunks(3) {
                    let r = ((p[0] - SHOULDER[0]).powi(2)
                        + (p[1] - SHOULDER[1]).powi(2)
                        + (p[2] - SHOULDER[2]).powi(2))
                    .sqrt();
                    assert!(
                        r <= 0.8,
                        "{task:?} seed {seed}: {p:?} is {r} m from the shoulder"
                    );
                    assert!(p[0] >= 0.3, "{task:?} seed {seed}: {p:?}");
                }
            }
        }
    }
}

#[test]
fn generation_is_seeded() {
    let a = generate(Task::Tray, 7, 3).unwrap();
    assert_eq!(a, generate(Task::Tray, 7, 3).unwrap());
    assert_ne!(a, generate(Task::Tray, 7, 4).unwrap());
    assert_eq!(a.len(), 7);
}

#[test]
fn tray_goes_left_to_right_level_loose_in_transport_tight_at_the_end() {
    let demos = generate(Task::Tray, 7, 1).unwrap();
    for d in &demos {
        let p = d.position();
        assert!(p[1] > 0.3, "starts on the robot's left");
        assert!(p[p.len() - 2] < -0.4, "ends on its right");
        assert!(d.orientation().unwrap().iter().all(|q| *q == TOOL_DOWN));
        assert!((2.8..=3.2).contains(&(d.samples() as f64 * d.dt())));
    }
    let mid = (0..3).map(|d| spread(&demos, 0.45, d)).fold(0.0, f64::max);
    let end = (0..3).map(|d| spread(&demos, 1.0, d)).fold(0.0, f64::max);
    assert!(mid > 0.02, "mid-transport spread {mid}");
    assert!(end < 0.003, "end spread {end}");
}

#[test]
fn ironing_stays_on_the_table_loose_in_the_plane() {
    let demos = generate(Task::Ironing, 7, 1).unwrap();
    for d in &demos {
        for p in d.position().chunks(3) {
            assert!((p[2] - 0.25).abs() < 0.001, "iron leaves the table: {p:?}");
            assert!((p[0] - 0.6).abs() < 0.2 && p[1].abs() < 0.25);
        }
        for q in d.orientation().unwrap() {
            // the sole is flat: the tool z axis (third column of R) points down
            let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
            let zz = 1.0 - 2.0 * (x * x + y * y);
            let _ = (w, z);
            assert!(zz < -0.9999, "{q:?}");
        }
    }
    let mut plane = 0.0f64;
    let mut vertical = 0.0f64;
    for k in 0..=20 {
        let s = k as f64 / 20.0;
        plane = plane.max(spread(&demos, s, 0).max(spread(&demos, s, 1)));
        vertical = vertical.max(spread(&demos, s, 2));
    }
    assert!(plane > 0.01, "in-plane spread {plane}");
    assert!(vertical < 0.0006, "vertical spread {vertical}");
}

#[test]
fn stochastic_reproductions_vary_like_the_demonstrations() {
    let demos = generate(Task::Tray, 7, 1).unwrap();
    let m = learn(&demos, &LearnParams::with_states(6)).unwrap();
    let runs = m
        .reproduce_stochastic(&ReproduceOptions::default(), 30, 5)
        .unwrap();
    let at = |s: f64| -> f64 {
        (0..3)
            .map(|d| {
                let n = ((runs[0].steps() - 1) as f64 * s).round() as usize;
                let v: Vec<f64> = runs.iter().map(|r| r.position_at(n)[d]).collect();
                let mean = v.iter().sum::<f64>() / v.len() as f64;
                (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
            })
            .fold(0.0, f64::max)
    };
    let (mid, end) = (at(0.45), at(1.0));
    // loose in transport, tight at the end, as the demonstrations (by a factor of 3 at least)
    assert!(mid > 3.0 * end, "reproductions: mid {mid}, end {end}");
}
