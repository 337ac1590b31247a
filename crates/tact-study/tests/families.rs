//! The campaign's families (docs/method.md §6.8): their draws lie in their ranges and fill them, and every
//! head starts outside d_min + margin on the tray's undisturbed paths, START_M up its line, and comes in.
use std::sync::Arc;

use tact_sim::TaskSetup;
use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact_sim::run::RunSettings;
use tact_skill::Task;
use tact_study::families::{FAMILY_RANGES, START_M};
use tact_study::study::initial_head_distance;
use tact_study::{Disturbance, FAMILIES, Reference, Variation, Varied};

#[test]
fn family_draws_fill_their_ranges() {
    for family in FAMILIES {
        let vs: Vec<Variation> = (0..50u64)
            .flat_map(|seed| Variation::draw_many(family, seed, 40))
            .collect();
        assert!(vs.iter().all(Variation::in_ranges));
        assert!(vs.iter().all(|v| v.spec().validate().is_ok()));
        let speeds: Vec<f64> = vs.iter().filter_map(|v| v.head_speed_m_per_s).collect();
        assert_eq!(speeds.len(), vs.len());
        let (lo, hi) = speeds
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &s| (a.min(s), b.max(s)));
        let r = FAMILY_RANGES.speed_m_per_s;
        assert!(lo - r.lo < 0.01 * (r.hi - r.lo) && r.hi - hi < 0.01 * (r.hi - r.lo));
        assert_eq!(
            vs.iter().all(|v| v.stop_short_m.is_some()),
            family == Varied::ReachIn
        );
        // A family is not a preset's variation, and its draws are its own.
        assert!(vs[0].preset().is_none());
        assert_ne!(
            Variation::draw(family, 1, 0).at,
            Variation::draw(Varied::WalkThrough, 1, 0).at
        );
    }
}

/// On the tray's undisturbed path under mode (a) and mode (b) with the barrier, the first 60 variations of
/// every family put the true head farther than d_min + margin (0.17 m) from the robot at t = 0, exactly
/// START_M up its line from the line's point nearest the path, and bring it within 0.6 m of that point.
#[test]
fn every_family_head_starts_outside_d_min_plus_margin() {
    let setup = TaskSetup::synthetic(
        Arc::new(tact_robot::wam::model().unwrap()),
        Task::Tray,
        7,
        1,
    )
    .unwrap();
    let scene = setup.build_scene().unwrap();
    let settings = RunSettings {
        keep_log: false,
        ..RunSettings::default()
    };
    let mut closest_start = f64::INFINITY;
    for (kind, barrier) in [
        (ControllerKind::Superposition, false),
        (ControllerKind::QpStrict, true),
    ] {
        let options = ControllerOptions {
            barrier,
            ..ControllerOptions::default()
        };
        let mut c = build_controller(kind, &setup, &options).unwrap();
        let reference = Reference::run(&scene, &setup, c.as_mut(), &settings).unwrap();
        for family in FAMILIES {
            for v in Variation::draw_many(family, 1, 60) {
                let plan = reference.plan(&setup, &Disturbance::from(v.spec()));
                let d = initial_head_distance(&setup, &plan);
                closest_start = closest_start.min(d);
                assert!(
                    d > 0.17,
                    "{family:?} {v:?}: the head starts {d} m from the robot"
                );
                // START_M up the line at t = 0, and on the line at the end (or where it stops).
                let start = plan.head_pose(0.0).position;
                let end = plan.head_pose(1e3).position;
                let travelled = (end - start).norm();
                let expected = match family {
                    Varied::ReachIn => START_M - v.stop_short_m.unwrap(),
                    _ => 2.0 * START_M,
                };
                assert!(
                    (travelled - expected).abs() < 1e-9,
                    "{family:?}: {travelled}"
                );
                // It comes in: somewhere on its way within 0.6 m of the path's point (offset ≤ 0.4 m,
                // a reach stops ≤ 0.3 m short).
                let path_point = {
                    let k = ((reference.path().len() - 1) as f64 * v.at).round() as usize;
                    reference.path()[k]
                };
                let nearest = (0..=400)
                    .map(|i| {
                        let t = i as f64 * 0.05;
                        (plan.head_pose(t).position - path_point).norm()
                    })
                    .fold(f64::INFINITY, f64::min);
                assert!(nearest < 0.6, "{family:?} {v:?}: nearest {nearest}");
            }
        }
    }
    println!("closest start over the families' variations: {closest_start:.3} m");
}
