//! Randomised studies (docs/method.md §6.8): the draws are deterministic, stable, within the documented
//! ranges, the same for every controller and every thread count, and the runs carry them.
use tact_sim::RobotSpec;
use tact_sim::controllers::{ControllerKind, ControllerOptions};
use tact_sim::scenario::Gaze;
use tact_skill::Task;
use tact_study::randomize::Interval;
use tact_study::{
    NamedScenario, RANGES, RunRecord, Silent, Study, StudyController, StudySpec, Variation, Varied,
};

const KINDS: [Varied; 2] = [Varied::WalkThrough, Varied::Intrude];

/// Over many seeds and indices every draw is in its range, the same when drawn again, and the draws
/// fill their ranges (the smallest and largest of 4000 uniform draws lie within 1 % of the ends).
#[test]
fn draws_are_deterministic_and_within_the_documented_ranges() {
    let seeds = (0..400u64).chain([u64::MAX, u64::MAX - 1, 1 << 63]);
    for kind in KINDS {
        let mut all = Vec::new();
        for seed in seeds.clone() {
            let vs = Variation::draw_many(kind, seed, 10);
            for (i, v) in vs.iter().enumerate() {
                assert!(v.in_ranges(), "{v:?}");
                assert_eq!((v.scenario, v.seed, v.index), (kind, seed, i));
                assert_eq!(*v, Variation::draw(kind, seed, i), "drawn again");
                assert_eq!(v.head_speed_m_per_s.is_some(), kind == Varied::WalkThrough);
                assert!(v.spec().validate().is_ok(), "{v:?}");
            }
            all.extend(vs);
        }
        let fills = |get: &dyn Fn(&Variation) -> f64, r: Interval| {
            let lo = all.iter().map(get).fold(f64::INFINITY, f64::min);
            let hi = all.iter().map(get).fold(f64::NEG_INFINITY, f64::max);
            let slack = 0.01 * (r.hi - r.lo);
            assert!(
                lo >= r.lo && lo < r.lo + slack && hi <= r.hi && hi > r.hi - slack,
                "{kind:?}: [{lo}, {hi}] against {r:?}"
            );
        };
        let (offset, at) = match kind {
            Varied::WalkThrough => (RANGES.walk_offset_m, RANGES.walk_at),
            _ => (RANGES.intrude_offset_m, RANGES.intrude_at),
        };
        fills(&|v| v.offset_m, offset);
        fills(&|v| v.at, at);
        fills(&|v| v.latency_s, RANGES.latency_s);
        fills(&|v| v.latency_jitter_s, RANGES.latency_jitter_s);
        fills(&|v| v.loss, RANGES.loss);
        if kind == Varied::WalkThrough {
            fills(
                &|v| v.head_speed_m_per_s.unwrap_or(f64::NAN),
                RANGES.walk_speed_m_per_s,
            );
        }
        let toward = all.iter().filter(|v| v.gaze == Gaze::Toward).count() as f64;
        let share = toward / all.len() as f64;
        assert!((share - 0.5).abs() < 0.03, "{kind:?}: toward {share}");
    }
}

/// The generator is a fixed algorithm (ChaCha8 with a documented key): these values are what every
/// build draws, on every machine. A change here changes every randomised study.
#[test]
fn draws_are_stable() {
    let v = Variation::draw(Varied::WalkThrough, 1, 0);
    assert_eq!(v.head_speed_m_per_s, Some(0.36902320183390774));
    assert_eq!(v.offset_m, 0.07158590345177263);
    assert_eq!(v.gaze, Gaze::Away);
    assert_eq!(v.at, 0.757306071283663);
    assert_eq!(v.latency_s, 0.0010927727603317395);
    assert_eq!(v.latency_jitter_s, 0.009737250549799539);
    assert_eq!(v.loss, 0.011048551560346342);
    let i = Variation::draw(Varied::Intrude, 2, 1);
    assert_eq!(i.head_speed_m_per_s, None);
    assert_eq!(i.at, 0.20634164309213734);
    assert_eq!(i.offset_m, 0.40950753562888276);
    assert_eq!(i.gaze, Gaze::Toward);
    assert_eq!(i.loss, 0.022109460507460123);
    // A variation depends on its own index only, not on how many are drawn; scenarios and seeds
    // differ.
    assert_eq!(
        Variation::draw_many(Varied::Intrude, 5, 3),
        Variation::draw_many(Varied::Intrude, 5, 8)[..3]
    );
    assert_ne!(
        Variation::draw(Varied::Intrude, 5, 0).at,
        Variation::draw(Varied::Intrude, 6, 0).at
    );
    assert_ne!(
        Variation::draw(Varied::Intrude, 5, 0).offset_m,
        Variation::draw(Varied::WalkThrough, 5, 0).offset_m
    );
}

fn builtin(kind: ControllerKind, barrier: bool) -> StudyController {
    StudyController::builtin(
        kind,
        ControllerOptions {
            barrier,
            ..ControllerOptions::default()
        },
    )
}

fn spec(controllers: Vec<StudyController>, scenarios: &[&str], n: usize) -> StudySpec {
    StudySpec {
        tasks: vec![Task::Tray],
        seeds: vec![1, 2],
        randomize: Some(n),
        ..StudySpec::new(
            RobotSpec::wam(),
            controllers,
            scenarios
                .iter()
                .map(|s| NamedScenario::preset(s).unwrap())
                .collect(),
        )
    }
}

/// Every controller of a study (the barrier on and off, both modes) runs the same variations, in the
/// job order task, controller, scenario, seed, variation; study.json lists each once.
#[test]
fn every_controller_runs_the_same_variations() {
    let controllers = vec![
        builtin(ControllerKind::Superposition, false),
        builtin(ControllerKind::QpStrict, false),
        builtin(ControllerKind::QpStrict, true),
        builtin(ControllerKind::QpWeighted, true),
    ];
    let study = Study::new(spec(controllers, &["walk-through", "intrude"], 3)).unwrap();
    let jobs = study.jobs();
    assert_eq!(jobs.len(), 4 * 2 * 2 * 3);
    let per_controller = jobs.len() / 4;
    for (k, job) in jobs.iter().enumerate() {
        let first = &jobs[k % per_controller];
        assert_eq!(job.variation, first.variation, "{}", job.describe());
        assert_eq!(job.scenario.label, first.scenario.label);
        let v = job.variation.unwrap();
        assert_eq!(v, Variation::draw(v.scenario, job.seed, v.index));
        assert_eq!(v.scenario.name(), job.scenario.label);
    }
    assert_eq!(jobs[0].variation.unwrap().index, 0);
    assert_eq!(jobs[2].variation.unwrap().index, 2);
    assert_eq!(jobs[3].seed, 2);
    let info = study.info(None);
    assert_eq!(info.randomize, Some(3));
    assert_eq!(info.variations.len(), 2 * 2 * 3);
    assert!(
        info.controllers
            .contains(&"qp-weighted+barrier".to_string())
            && info.controllers.contains(&"qp-strict".to_string())
    );
    let json = serde_json::to_value(&info).unwrap();
    let first = &json["variations"][0];
    assert_eq!(first["file"], "variations/walk-through-s1-v0000.toml");
    assert_eq!(first["head_speed_m_per_s"], 0.36902320183390774);
    assert!(first["scenario"]["tracking"]["latency"].is_number());
}

#[test]
fn only_walk_through_and_intrude_vary() {
    for bad in ["early-attentive", "none", "push", "tracking-dropout"] {
        let e = Study::new(spec(
            vec![builtin(ControllerKind::Superposition, false)],
            &["walk-through", bad],
            2,
        ))
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("--randomize applies to the scenarios walk-through and intrude only")
                && e.contains(bad),
            "{e}"
        );
    }
    let e = Study::new(spec(
        vec![builtin(ControllerKind::Superposition, false)],
        &["intrude"],
        0,
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("--randomize takes a number of variations ≥ 1"),
        "{e}"
    );
}

/// The runs are the same on one worker and on three, each carries its drawn parameters, and the
/// same variation means the same scenario for each controller.
#[test]
fn runs_carry_their_variation_and_do_not_depend_on_the_threads() {
    let mut s = spec(
        vec![
            builtin(ControllerKind::Superposition, false),
            builtin(ControllerKind::QpStrict, true),
        ],
        &["walk-through", "intrude"],
        2,
    );
    s.seeds = vec![3];
    let study = Study::new(s).unwrap();
    let untimed = |mut r: RunRecord| {
        r.wall_s = 0.0;
        r.cycle_us_p50 = 0.0;
        r.cycle_us_p99 = 0.0;
        r.cycle_us_max = 0.0;
        r
    };
    let one: Vec<RunRecord> = study
        .run(None, 1, &Silent)
        .unwrap()
        .into_iter()
        .map(untimed)
        .collect();
    let three: Vec<RunRecord> = study
        .run(None, 3, &Silent)
        .unwrap()
        .into_iter()
        .map(untimed)
        .collect();
    assert_eq!(one, three);
    assert_eq!(one.len(), 2 * 2 * 2);
    for (job, r) in study.jobs().iter().zip(&one) {
        let v = job.variation.unwrap();
        assert_eq!(r.variation, Some(v.index));
        assert_eq!(r.latency_s, Some(v.latency_s));
        assert_eq!(r.latency_jitter_s, Some(v.latency_jitter_s));
        assert_eq!(r.loss, Some(v.loss));
        assert_eq!(r.head_offset_m, Some(v.offset_m));
        assert_eq!(r.head_speed_m_per_s, v.head_speed_m_per_s);
        let gaze = if v.gaze == Gaze::Toward {
            "toward"
        } else {
            "away"
        };
        assert_eq!(r.gaze.as_deref(), Some(gaze));
        match v.scenario {
            Varied::WalkThrough => assert_eq!((r.walk_at, r.head_at), (Some(v.at), None)),
            Varied::Intrude => assert_eq!((r.walk_at, r.head_at), (None, Some(v.at))),
            family => panic!("{family:?} is not in this study"),
        }
        assert!(r.min_head_distance_m.is_finite(), "a head is near");
        let d0 = r
            .initial_head_distance_m
            .expect("a randomised run's distance at t = 0");
        assert!(d0.is_finite() && d0 >= r.min_head_distance_m, "{d0}");
    }
    // The two controllers ran the same variations, paired run for run.
    let half = one.len() / 2;
    for (a, b) in one[..half].iter().zip(&one[half..]) {
        assert_eq!(
            (a.variation, &a.scenario, a.head_offset_m, a.loss),
            (b.variation, &b.scenario, b.head_offset_m, b.loss)
        );
        assert_ne!(a.controller, b.controller);
    }
}
