//! Property tests on random valid demonstrations: no panic, finite outputs, and the invariants of docs/method.md
//! section 1 (stiffness SPD in [κ_min, κ_max] with both extremes reached, h sums to 1, incremental = batch,
//! JSON round trip exact). Random CSV text never panics the reader.
mod common;

use common::*;
use proptest::prelude::*;
use tact_skill::demos_io::{demos_to_csv, parse_demos};
use tact_skill::{
    Demonstration, IncrementalLearner, LearnParams, ReproduceOptions, SkillModel, learn,
};

/// M demonstrations of D dimensions with lengths in [K, K + 40], positions a random smooth path plus noise.
fn demos_strategy() -> impl Strategy<Value = (Vec<Demonstration>, usize, f64)> {
    (1usize..=6, 2usize..=3, 1usize..=4, 0.0f64..=1e-2)
        .prop_flat_map(|(k, dim, m, reg)| {
            let demo = (
                k.max(2)..k + 40,
                prop::collection::vec(-1.0f64..1.0, 3 * dim),
                -0.05f64..0.05,
                any::<u64>(),
            );
            (
                prop::collection::vec(demo, m),
                Just(k),
                Just(reg),
                Just(dim),
            )
        })
        .prop_map(|(specs, k, reg, dim)| {
            let demos = specs
                .into_iter()
                .enumerate()
                .map(|(i, (len, coef, noise, seed))| {
                    let mut state = seed | 1;
                    let mut pos = Vec::with_capacity(len * dim);
                    for n in 0..len {
                        let s = n as f64 / len as f64;
                        for d in 0..dim {
                            state ^= state << 13;
                            state ^= state >> 7;
                            state ^= state << 17;
                            let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                            pos.push(
                                coef[d] + coef[dim + d] * s + coef[2 * dim + d] * s * s + noise * u,
                            );
                        }
                    }
                    Demonstration::new(i.to_string(), dim, 0.01, pos).unwrap()
                })
                .collect();
            (demos, k, reg)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn learning_random_demos_keeps_every_invariant((demos, k, reg) in demos_strategy()) {
        let params = LearnParams { reg, ..LearnParams::with_states(k) };
        let model = learn(&demos, &params).unwrap();
        prop_assert!(model_numbers(&model).iter().all(|v| v.is_finite()));
        assert_stiffness_invariants(&model);
        for i in 0..k {
            let (vals, _) = eig(model.covariance(i), model.dim());
            prop_assert!(vals[0] >= -1e-12, "Σ_{} not PSD: {:?}", i, vals);
        }
        // h(t) sums to 1 and is finite everywhere, including far outside the movement
        let dur = model.mean_samples() * model.dt();
        let mut h = vec![0.0; k];
        for t in [-10.0 * dur, 0.0, 0.37 * dur, dur, 1e9] {
            model.weights_into(t, &mut h).unwrap();
            prop_assert!(h.iter().all(|v| v.is_finite() && *v >= 0.0));
            prop_assert!((h.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        // incremental = batch
        let mut inc = IncrementalLearner::new(params).unwrap();
        for d in &demos {
            inc.add(d).unwrap();
        }
        let err = max_diff(&model_numbers(&inc.model().unwrap()), &model_numbers(&model));
        prop_assert!(err <= 1e-12, "incremental vs batch {}", err);
        // JSON round trip
        let back = SkillModel::from_json(&model.to_json(), "p.json").unwrap();
        prop_assert_eq!(&back, &model);
        // reproductions are finite
        let traj = model.reproduce(&ReproduceOptions::default()).unwrap();
        prop_assert!(traj.position.iter().chain(&traj.velocity).all(|v| v.is_finite()));
        let runs = model.reproduce_stochastic(&ReproduceOptions { steps: Some(20), ..Default::default() }, 2, 1).unwrap();
        prop_assert!(runs.iter().all(|r| r.position.iter().all(|v| v.is_finite())));
    }

    #[test]
    fn demonstrations_survive_the_csv_round_trip((demos, k, _reg) in demos_strategy()) {
        let text = demos_to_csv(&demos);
        let back = parse_demos(&text, "round.csv").unwrap();
        prop_assert_eq!(back.len(), demos.len());
        for (a, b) in demos.iter().zip(&back) {
            prop_assert_eq!(a.position(), b.position());
            prop_assert!((a.dt() - b.dt()).abs() < 1e-12);
        }
        let p = LearnParams::with_states(k);
        let (m1, m2) = (learn(&demos, &p).unwrap(), learn(&back, &p).unwrap());
        // dt read back from t = n·dt differs by round-off only
        prop_assert!(max_diff(m1.mu(), m2.mu()) < 1e-6);
    }

    #[test]
    fn random_csv_text_never_panics(text in "(demo,t,x,y(,z)?\n)?([-0-9a-z.,# \n]{0,200})") {
        let _ = parse_demos(&text, "fuzz.csv");
    }

    #[test]
    fn random_model_json_never_panics(text in "\\{(\"[a-z_]{1,12}\": ?(\\[[-0-9.e, \\[\\]]{0,40}\\]|[0-9.]{1,5}|null|\"n-1\"),?){0,8}\\}") {
        let _ = SkillModel::from_json(&text, "fuzz.json");
    }
}
