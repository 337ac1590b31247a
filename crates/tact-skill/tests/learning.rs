//! Learning against constructed truth and closed forms, and the invariants of docs/method.md §1.
mod common;

use common::*;
use tact_skill::{
    Blend, CovarianceNormalisation, Demonstration, IncrementalLearner, LearnParams, ModelParts,
    RegScale, ReproduceOptions, SkillModel, TimeBasis, learn,
};

/// A known 2-D model of 4 states, 200 samples at 0.01 s, K_i = κ^P I so that Y of its reproductions is exactly
/// Σ_i h_i(t) μ̃_i.
fn known_model(sigma_cm: [f64; 4]) -> SkillModel {
    let mu = vec![0.0, 0.0, 0.3, 0.1, 0.5, 0.4, 0.6, 0.6];
    let mut sigma = Vec::new();
    let mut stiff = Vec::new();
    for s in sigma_cm {
        let v = (s / 100.0).powi(2);
        sigma.extend_from_slice(&[v, 0.0, 0.0, v]);
        stiff.extend_from_slice(&[150.0, 0.0, 0.0, 150.0]);
    }
    SkillModel::from_parts(ModelParts::new(2, mu, sigma, stiff, 200.0, 0.01)).unwrap()
}

/// Demonstrations from reproductions of `truth` with attractors drawn from N(μ_i, Σ_i); reproductions of 201
/// steps whose first step (phase time 0) is dropped, so that the n-th sample kept has the reproduction phase time
/// −n·ln(1 − α dt)/α, exactly the training phase time t_n of docs/method.md.
fn aligned_demos(truth: &SkillModel, runs: &[tact_skill::Trajectory]) -> Vec<Demonstration> {
    runs.iter()
        .enumerate()
        .map(|(m, r)| {
            let d = r.dim;
            Demonstration::new(m.to_string(), d, r.dt, r.position[d..].to_vec())
                .unwrap()
                .with_velocity(r.velocity[d..].to_vec())
                .unwrap()
                .with_acceleration(r.acceleration[d..].to_vec())
                .unwrap()
        })
        .inspect(|d| assert_eq!(d.samples() as f64, truth.mean_samples()))
        .collect()
}

#[test]
fn stochastic_reproductions_of_a_known_model_give_back_its_attractors() {
    let truth = known_model([1.0, 1.0, 1.0, 1.0]);
    let opts = ReproduceOptions {
        steps: Some(201),
        ..Default::default()
    };
    let (count, seed) = (200, 7);
    let runs = truth.reproduce_stochastic(&opts, count, seed).unwrap();
    let demos = aligned_demos(&truth, &runs);
    let model = learn(&demos, &LearnParams::with_states(4)).unwrap();
    // The attractors drawn for the runs (the same RNG sequence as reproduce_stochastic).
    use rand::SeedableRng;
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut drawn_mean = vec![0.0; 8];
    for _ in 0..count {
        let d = truth.sample_attractors(&mut rng).unwrap();
        for (a, b) in drawn_mean.iter_mut().zip(&d) {
            *a += b / count as f64;
        }
    }
    // With K_i = κ^P I the target of every sample is exactly Σ_i h_i(t) μ̃_i, so least squares returns the mean of
    // the drawn attractors, to round-off.
    let exact = max_diff(model.mu(), &drawn_mean);
    assert!(exact < 1e-9, "learned vs mean drawn attractors: {exact}");
    // And the truth within the sampling error: 200 draws of N(μ_i, (1 cm)²) give 0.71 mm per coordinate;
    // tolerance 3 mm (4.2 standard errors) over the 8 coordinates.
    let err = max_diff(model.mu(), truth.mu());
    assert!(
        err < 3e-3,
        "attractors recovered to {err} m, tolerance 3 mm"
    );
    // Without the alignment (every step kept) the one-step offset between the reproduction clock (t = 0 first)
    // and the training clock (t_1 ≈ dt) adds a bias: still within 1 cm here.
    let unaligned: Vec<Demonstration> = runs
        .iter()
        .enumerate()
        .map(|(m, r)| demo_from(r, &m.to_string()))
        .collect();
    let biased = learn(&unaligned, &LearnParams::with_states(4)).unwrap();
    let err_b = max_diff(biased.mu(), truth.mu());
    assert!(err_b < 1e-2, "unaligned: {err_b}");
}

#[test]
fn residual_covariances_follow_the_demonstrated_variability() {
    // The same path demonstrated loose at the start and tight at the end, and the reverse: Σ_1 and Σ_4 (which also
    // hold the path's own misfit, the same in both) must swap order, and the stiffness with them.
    let opts = ReproduceOptions {
        steps: Some(201),
        ..Default::default()
    };
    let learn_from = |sig: [f64; 4], seed| {
        let truth = known_model(sig);
        let runs = truth.reproduce_stochastic(&opts, 50, seed).unwrap();
        learn(&aligned_demos(&truth, &runs), &LearnParams::with_states(4)).unwrap()
    };
    let loose_start = learn_from([4.0, 3.0, 0.5, 0.1], 3);
    let loose_end = learn_from([0.1, 0.5, 3.0, 4.0], 3);
    let trace = |m: &[f64]| m[0] + m[3];
    let (a0, a3) = (
        trace(loose_start.covariance(0)),
        trace(loose_start.covariance(3)),
    );
    let (b0, b3) = (
        trace(loose_end.covariance(0)),
        trace(loose_end.covariance(3)),
    );
    // the path's own misfit, from the reproduction with the learned attractors themselves
    let base = learn_from([0.0; 4], 3);
    let (c0, c3) = (trace(base.covariance(0)), trace(base.covariance(3)));
    // measured: 2.0 and 2.8 on the raw traces, > 100 on the excess over the misfit
    assert!(a0 > 1.5 * b0, "Σ_1: loose start {a0}, tight start {b0}");
    assert!(b3 > 1.5 * a3, "Σ_4: loose end {b3}, tight end {a3}");
    assert!(
        a0 - c0 > 10.0 * (b0 - c0).abs(),
        "excess over the misfit: {} vs {}",
        a0 - c0,
        b0 - c0
    );
    assert!(
        b3 - c3 > 10.0 * (a3 - c3).abs(),
        "excess over the misfit: {} vs {}",
        b3 - c3,
        a3 - c3
    );
    let (ka0, ka3) = (
        trace(loose_start.state_stiffness(0)),
        trace(loose_start.state_stiffness(3)),
    );
    let (kb0, kb3) = (
        trace(loose_end.state_stiffness(0)),
        trace(loose_end.state_stiffness(3)),
    );
    // (measured: 1.15 and 1.17; the misfit common to both bounds the contrast)
    assert!(kb0 > 1.1 * ka0, "K_1: tight start {kb0}, loose start {ka0}");
    assert!(ka3 > 1.1 * kb3, "K_4: tight end {ka3}, loose end {kb3}");
}

#[test]
fn drawn_attractors_have_the_model_covariance() {
    // three states: a correlated covariance, a diagonal one, and a zero (singular) one
    let mu = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
    let s = vec![
        4e-4, 1e-4, 1e-4, 1e-4, 1e-4, 0.0, 0.0, 9e-4, 0.0, 0.0, 0.0, 0.0,
    ];
    let stiff = [150.0, 0.0, 0.0, 150.0].repeat(3);
    let m = SkillModel::from_parts(ModelParts::new(2, mu, s, stiff, 100.0, 0.01)).unwrap();
    use rand::SeedableRng;
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let n = 4000;
    let mut acc = [0.0f64; 3];
    let mut acc1 = 0.0;
    for _ in 0..n {
        let d = m.sample_attractors(&mut rng).unwrap();
        acc[0] += d[0] * d[0];
        acc[1] += d[0] * d[1];
        acc[2] += d[1] * d[1];
        acc1 += (d[3] - 1.0).powi(2);
        // the singular (zero) covariance of state 3 draws exactly its mean
        assert_eq!(&d[4..6], &[0.0, 0.0]);
    }
    let rel = |est: f64, want: f64| ((est / n as f64) - want).abs() / want;
    // 4000 draws: relative standard error of a variance about sqrt(2/4000) = 2.2 %; tolerance 8 %.
    assert!(rel(acc[0], 4e-4) < 0.08);
    assert!(rel(acc[1], 1e-4) < 0.15);
    assert!(rel(acc[2], 1e-4) < 0.08);
    assert!(rel(acc1, 9e-4) < 0.08);
}

/// One 2-D demonstration whose Y is hand-computable: κ^P = 1, κ^V = 0, zero recorded ẋ and ẍ, so Y = x.
fn closed_form_demo() -> Demonstration {
    let x = vec![0.0, 0.0, 1.0, 0.0, 2.0, 2.0, 3.0, 1.0, 4.0, 2.0];
    Demonstration::new("only", 2, 0.01, x)
        .unwrap()
        .with_velocity(vec![0.0; 10])
        .unwrap()
        .with_acceleration(vec![0.0; 10])
        .unwrap()
}

#[test]
fn one_state_closed_form() {
    let params = LearnParams {
        states: 1,
        kp: 1.0,
        kv: 0.0,
        reg: 0.0,
        ..LearnParams::default()
    };
    let m = learn(&[closed_form_demo()], &params).unwrap();
    // K = 1: h ≡ 1, μ = mean of Y = (2, 1)
    assert!(max_diff(m.mu(), &[2.0, 1.0]) < 1e-14);
    // Σ by hand, divided by N − 1 = 4: [[2.5, 1.25], [1.25, 1.0]]
    assert!(max_diff(m.covariance(0), &[2.5, 1.25, 1.25, 1.0]) < 1e-14);
    // divided by N = 5
    let mn = learn(
        &[closed_form_demo()],
        &LearnParams {
            cov_norm: CovarianceNormalisation::N,
            ..params
        },
    )
    .unwrap();
    assert!(max_diff(mn.covariance(0), &[2.0, 1.0, 1.0, 0.8]) < 1e-14);
    // eq. (4) with one state and ρ = 0: κ_min = 100 along the major axis of Σ, κ_max = 200 along the minor one.
    let l1 = (3.5 + (3.5f64 * 3.5 - 4.0 * (2.5 - 1.5625)).sqrt()) / 2.0;
    let n = (1.25f64 * 1.25 + (l1 - 2.5).powi(2)).sqrt();
    let v1 = [1.25 / n, (l1 - 2.5) / n];
    let v2 = [-v1[1], v1[0]];
    let k = m.state_stiffness(0);
    let want: Vec<f64> = (0..4)
        .map(|c| {
            let (a, b) = (c / 2, c % 2);
            100.0 * v1[a] * v1[b] + 200.0 * v2[a] * v2[b]
        })
        .collect();
    assert!(max_diff(k, &want) < 1e-10, "{k:?} vs {want:?}");
    let (lmin, lmax) = m.lambda_range();
    assert!((lmin - 1.0 / l1).abs() < 1e-12 && (lmax - 1.0 / (3.5 - l1)).abs() < 1e-12);
    assert!(!m.stiffness_range_degenerate());
}

#[test]
fn regularisation_enters_as_sigma_plus_rho() {
    let params = LearnParams {
        states: 1,
        kp: 1.0,
        kv: 0.0,
        reg: 0.5,
        reg_scale: RegScale::Absolute,
        ..LearnParams::default()
    };
    let m = learn(&[closed_form_demo()], &params).unwrap();
    let l1 = (3.5 + (3.5f64 * 3.5 - 4.0 * (2.5 - 1.5625)).sqrt()) / 2.0;
    let (lmin, lmax) = m.lambda_range();
    assert!((lmin - 1.0 / (l1 + 0.5)).abs() < 1e-12);
    assert!((lmax - 1.0 / (3.5 - l1 + 0.5)).abs() < 1e-12);
    assert_eq!(m.absolute_reg(), 0.5);
}

/// The relative form by hand: x = 0..4 has variance 2 about its mean, y = (0, 0, 2, 1, 2) has 0.8, so the data's
/// scale is s² = 1.4 and ρ = 0.5 relative adds 0.7.
#[test]
fn relative_regularisation_is_rho_times_the_data_scale() {
    let params = LearnParams {
        states: 1,
        kp: 1.0,
        kv: 0.0,
        reg: 0.5,
        reg_scale: RegScale::Relative,
        ..LearnParams::default()
    };
    let m = learn(&[closed_form_demo()], &params).unwrap();
    assert!(
        (m.absolute_reg() - 0.7).abs() < 1e-15,
        "{}",
        m.absolute_reg()
    );
    let l1 = (3.5 + (3.5f64 * 3.5 - 4.0 * (2.5 - 1.5625)).sqrt()) / 2.0;
    let (lmin, lmax) = m.lambda_range();
    assert!((lmin - 1.0 / (l1 + 0.7)).abs() < 1e-12);
    assert!((lmax - 1.0 / (3.5 - l1 + 0.7)).abs() < 1e-12);
}

/// The default learning does not depend on the unit of length: the same demonstrations in millimetres learn
/// μ × 1000, Σ × 10⁶ and the same K_i^P (to 1e-9 relative), on both synthetic tasks. The authors' absolute ρ
/// does depend on it (checked, so that the test shows what the relative form buys).
#[test]
fn learning_is_invariant_to_the_unit_of_length() {
    use tact_skill::synthetic::{Task, generate};
    for task in [Task::Tray, Task::Ironing] {
        let metres = generate(task, 7, 4).unwrap();
        let millimetres: Vec<Demonstration> = metres
            .iter()
            .map(|d| {
                let x = d.position().iter().map(|v| v * 1000.0).collect();
                Demonstration::new(d.label.clone(), d.dim(), d.dt(), x).unwrap()
            })
            .collect();
        let params = LearnParams::with_states(task.paper_states());
        let (a, b) = (
            learn(&metres, &params).unwrap(),
            learn(&millimetres, &params).unwrap(),
        );
        let rel = |x: &[f64], y: &[f64], scale: f64| {
            let norm = x.iter().fold(0.0f64, |m, v| m.max(v.abs())) * scale;
            x.iter()
                .zip(y)
                .fold(0.0f64, |m, (p, q)| m.max((p * scale - q).abs()))
                / norm
        };
        let (dmu, dsigma, dk) = (
            rel(a.mu(), b.mu(), 1e3),
            rel(a.sigma(), b.sigma(), 1e6),
            rel(a.stiffness(), b.stiffness(), 1.0),
        );
        println!("{task:?}: relative differences μ {dmu:.1e}, Σ {dsigma:.1e}, K {dk:.1e}");
        assert!(dmu < 1e-9 && dsigma < 1e-9 && dk < 1e-9, "{task:?}");
        assert!((b.absolute_reg() / a.absolute_reg() - 1e6).abs() < 1e-3);
        let authors = LearnParams::authors(task.paper_states());
        let (c, d) = (
            learn(&metres, &authors).unwrap(),
            learn(&millimetres, &authors).unwrap(),
        );
        let dk_authors = rel(c.stiffness(), d.stiffness(), 1.0);
        println!(
            "{task:?}: with the authors' absolute ρ the stiffness differs by {dk_authors:.2} relative"
        );
        assert!(dk_authors > 0.01, "{task:?}: {dk_authors}");
    }
}

#[test]
fn no_variability_gives_a_degenerate_range_and_kappa_max_everywhere() {
    let x = [0.3, 0.2].repeat(20);
    let d = Demonstration::new("still", 2, 0.01, x).unwrap();
    let m = learn(&[d.clone(), d], &LearnParams::with_states(3)).unwrap();
    assert!(m.stiffness_range_degenerate());
    for i in 0..3 {
        assert!(max_diff(m.state_stiffness(i), &[200.0, 0.0, 0.0, 200.0]) < 1e-12);
        assert!(max_diff(m.attractor(i), &[0.3, 0.2]) < 1e-12);
    }
    assert_stiffness_invariants(&m);
}

#[test]
fn rho_zero_with_a_singular_covariance_is_an_error() {
    let x = [0.3, 0.2].repeat(20);
    let d = Demonstration::new("still", 2, 0.01, x).unwrap();
    let params = LearnParams {
        reg: 0.0,
        ..LearnParams::with_states(2)
    };
    let e = learn(&[d], &params).unwrap_err();
    assert!(
        matches!(e, tact_skill::SkillError::SingularCovariance { .. }),
        "{e}"
    );
}

#[test]
fn stiffness_invariants_hold_on_both_tasks() {
    for (task, k) in [(tact_skill::Task::Tray, 6), (tact_skill::Task::Ironing, 8)] {
        for seed in [1, 2, 3] {
            let demos = tact_skill::synthetic::generate(task, 7, seed).unwrap();
            let m = learn(&demos, &LearnParams::with_states(k)).unwrap();
            assert_stiffness_invariants(&m);
        }
    }
}

#[test]
fn incremental_equals_batch() {
    // unequal lengths (285..315 samples), so T̄ changes with every demonstration
    let demos = tact_skill::synthetic::generate(tact_skill::Task::Tray, 7, 5).unwrap();
    let lengths: Vec<usize> = demos.iter().map(|d| d.samples()).collect();
    assert!(lengths.iter().any(|&l| l != lengths[0]), "{lengths:?}");
    let params = LearnParams::with_states(6);
    let batch = learn(&demos, &params).unwrap();
    let mut inc = IncrementalLearner::new(params).unwrap();
    for (m, d) in demos.iter().enumerate() {
        inc.add(d).unwrap();
        let partial = inc.model().unwrap();
        assert_eq!(partial.demos(), m + 1);
        assert_stiffness_invariants(&partial);
    }
    let last = inc.model().unwrap();
    let err = max_diff(&model_numbers(&last), &model_numbers(&batch));
    assert!(err <= 1e-12, "incremental vs batch: {err}");
    // in another order: equal to round-off
    let mut rev = IncrementalLearner::new(params).unwrap();
    for d in demos.iter().rev() {
        rev.add(d).unwrap();
    }
    let r = rev.model().unwrap();
    let err = max_diff(r.mu(), batch.mu()).max(max_diff(r.stiffness(), batch.stiffness()) / 200.0);
    assert!(err <= 1e-12, "reverse order: {err}");
    assert!(max_diff(r.sigma(), batch.sigma()) <= 1e-15);
}

#[test]
fn incremental_refuses_a_demo_of_another_dimension_and_stays_usable() {
    let mut inc = IncrementalLearner::new(LearnParams::with_states(2)).unwrap();
    inc.add(&Demonstration::new("a", 3, 0.01, vec![0.0; 30]).unwrap())
        .unwrap();
    let e = inc
        .add(&Demonstration::new("b", 2, 0.01, vec![0.0; 20]).unwrap())
        .unwrap_err();
    assert!(
        matches!(
            e,
            tact_skill::SkillError::DimensionMismatch {
                expected: 3,
                found: 2,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(inc.len(), 1);
    assert!(inc.model().is_ok());
}

#[test]
fn tray_is_stiffer_at_the_end_than_in_transport() {
    for seed in [1, 2, 3, 4] {
        let demos = tact_skill::synthetic::generate(tact_skill::Task::Tray, 7, seed).unwrap();
        let m = learn(&demos, &LearnParams::with_states(6)).unwrap();
        let duration = m.duration();
        let mut k = [0.0; 9];
        m.stiffness_at(0.5 * duration, &mut k).unwrap();
        let (mid, _) = eig(&k, 3);
        m.stiffness_at(duration, &mut k).unwrap();
        let (end, _) = eig(&k, 3);
        // the softest direction at the end is at least 1.5 times the softest direction mid-transport, and
        // also 1.5 times the stiffest one: the end is stiff in every direction, transport soft in every one
        // (measured with the authors' range [100, 200], seed 1: mid 100.1 to 102.6, end 176.5 to 199.9)
        assert!(
            end[0] >= 1.5 * mid[0],
            "seed {seed}: end {end:?} vs mid {mid:?}"
        );
        assert!(
            end[0] >= 1.5 * mid[2],
            "seed {seed}: end {end:?}, mid {mid:?}"
        );
        let trace = |v: &[f64]| v.iter().sum::<f64>();
        assert!(trace(&end) >= 1.15 * trace(&mid), "seed {seed}");
    }
}

#[test]
fn ironing_is_stiffer_vertically_than_in_the_table_plane() {
    for seed in [1, 2, 3, 4] {
        let demos = tact_skill::synthetic::generate(tact_skill::Task::Ironing, 7, seed).unwrap();
        let m = learn(&demos, &LearnParams::with_states(8)).unwrap();
        let duration = m.mean_samples() * m.dt();
        let mut ratio_sum = 0.0;
        let steps = 100;
        for s in 0..=steps {
            let t = duration * s as f64 / steps as f64;
            let mut k = [0.0; 9];
            m.stiffness_at(t, &mut k).unwrap();
            let (vals, vecs) = eig(&k, 3);
            // the stiffest direction is within 2° of vertical (|v_z| ≥ cos 2° = 0.99939) ...
            let vz = vecs[2 * 3 + 2].abs();
            assert!(
                vz >= 0.99939,
                "seed {seed}, t = {t}: stiffest direction has |v_z| = {vz}"
            );
            // ... and stiffer than every in-plane direction by at least 2 % (measured: 2.4 % at the least)
            assert!(vals[2] >= 1.02 * vals[1], "seed {seed}, t = {t}: {vals:?}");
            ratio_sum += vals[2] / vals[0];
        }
        // over the movement, vertical / softest in-plane stiffness averages at least 1.4 (measured 1.46 to 1.52)
        let mean_ratio = ratio_sum / (steps + 1) as f64;
        assert!(mean_ratio >= 1.4, "seed {seed}: mean ratio {mean_ratio}");
    }
}

#[test]
fn per_state_reproduction_from_the_mean_start_converges_to_the_last_attractor() {
    let demos = tact_skill::synthetic::generate(tact_skill::Task::Tray, 7, 1).unwrap();
    let m = learn(&demos, &LearnParams::with_states(6)).unwrap();
    for blend in [Blend::PerState, Blend::Mixed] {
        let traj = m
            .reproduce(&ReproduceOptions {
                steps: Some((2.0 * m.mean_samples()) as usize),
                blend,
                ..Default::default()
            })
            .unwrap();
        assert_eq!(traj.phase[0], 0.0);
        assert_eq!(traj.position_at(0), m.mean_start());
        let last = traj.position_at(traj.steps() - 1);
        let err = max_diff(last, m.attractor(5));
        assert!(err < 1e-4, "{blend:?}: {err}");
        // and it passes near the demonstrations' end point (the attractors absorb Y's ẍ and ẋ terms, ~1 cm)
        let end_demo = &demos[0].position()[demos[0].position().len() - 3..];
        assert!(max_diff(last, end_demo) < 0.01);
    }
}

#[test]
fn the_two_forms_of_eq_1_agree_at_a_state_centre_only_in_the_limit() {
    let demos = tact_skill::synthetic::generate(tact_skill::Task::Tray, 7, 1).unwrap();
    let m = learn(&demos, &LearnParams::with_states(6)).unwrap();
    let (x, xd) = ([0.5, 0.0, 0.45], [0.1, -0.3, 0.0]);
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    // far past the end, h is one-hot: the two forms are equal
    m.desired_acceleration_with(Blend::PerState, 100.0, &x, &xd, &mut a)
        .unwrap();
    m.desired_acceleration_with(Blend::Mixed, 100.0, &x, &xd, &mut b)
        .unwrap();
    assert!(max_diff(&a, &b) < 1e-9);
    // per-state form by hand at t = 1.3 s
    let t = 1.3;
    let h = m.basis().weights(t);
    let mut want = [0.0; 3];
    for (i, hi) in h.iter().enumerate() {
        let k = m.state_stiffness(i);
        let mu = m.attractor(i);
        for r in 0..3 {
            let f: f64 = (0..3).map(|c| k[r * 3 + c] * (mu[c] - x[c])).sum();
            want[r] += hi * (f - 20.0 * xd[r]);
        }
    }
    m.desired_acceleration(t, &x, &xd, &mut a).unwrap();
    assert!(max_diff(&a, &want) < 1e-12);
    // blended by hand
    let mut kb = [0.0; 9];
    m.stiffness_at(t, &mut kb).unwrap();
    let mut mb = [0.0; 3];
    m.attractor_at(t, &mut mb).unwrap();
    for r in 0..3 {
        want[r] = (0..3).map(|c| kb[r * 3 + c] * (mb[c] - x[c])).sum::<f64>() - 20.0 * xd[r];
    }
    m.desired_acceleration_with(Blend::Mixed, t, &x, &xd, &mut b)
        .unwrap();
    assert!(max_diff(&b, &want) < 1e-12);
    assert!(max_diff(&a, &b) > 1e-6, "mid-movement the forms differ");
    // wrong buffers are errors, not panics
    let mut short = [0.0; 2];
    assert!(m.desired_acceleration(t, &x, &xd, &mut short).is_err());
    assert!(m.weights_into(t, &mut [0.0; 5]).is_err());
}

#[test]
fn json_round_trip_is_bit_for_bit() {
    let demos = tact_skill::synthetic::generate(tact_skill::Task::Ironing, 7, 2).unwrap();
    let m = learn(&demos, &LearnParams::with_states(8)).unwrap();
    let text = m.to_json();
    let back = SkillModel::from_json(&text, "mem.json").unwrap();
    assert_eq!(back, m);
    assert_eq!(back.to_json(), text);
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..1000 {
        let t = 5.0 * next();
        let x = [0.4 + 0.4 * next(), -0.2 + 0.4 * next(), 0.2 + 0.1 * next()];
        let xd = [next() - 0.5, next() - 0.5, next() - 0.5];
        let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
        m.desired_acceleration(t, &x, &xd, &mut a).unwrap();
        back.desired_acceleration(t, &x, &xd, &mut b).unwrap();
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        assert_eq!(m.orientation_at(t), back.orientation_at(t));
    }
    // arbitrary doubles, including subnormals and extremes, survive the text form exactly
    let mut mu = Vec::new();
    for i in 0..6 {
        mu.push(match i {
            0 => f64::MIN_POSITIVE / 3.0,
            1 => 1.0e308,
            2 => -0.1 - 0.2,
            _ => next() * 1e-7,
        });
    }
    let parts = ModelParts::new(
        2,
        mu.clone(),
        [1e-4, 0.0, 0.0, 1e-4].repeat(3),
        [150.0, 0.0, 0.0, 150.0].repeat(3),
        100.0,
        0.01,
    );
    let hand = SkillModel::from_parts(parts).unwrap();
    let again = SkillModel::from_json(&hand.to_json(), "x").unwrap();
    assert_eq!(
        again.mu().iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        mu.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
}

#[test]
fn model_records_what_it_was_learned_with() {
    let demos = tact_skill::synthetic::generate(tact_skill::Task::Tray, 3, 9).unwrap();
    let params = LearnParams {
        states: 4,
        kp: 120.0,
        kv: 15.0,
        kp_min: 50.0,
        kp_max: 400.0,
        alpha: 1.5,
        cov_norm: CovarianceNormalisation::N,
        reg: 2e-4,
        reg_scale: RegScale::Absolute,
    };
    let m = learn(&demos, &params).unwrap();
    assert_eq!(*m.params(), params);
    let back = SkillModel::from_json(&m.to_json(), "m").unwrap();
    assert_eq!(*back.params(), params);
    assert_eq!(back.demos(), 3);
    let n: usize = demos.iter().map(|d| d.samples()).sum();
    assert_eq!(back.samples(), n);
    assert_eq!(back.mean_samples(), n as f64 / 3.0);
    assert_stiffness_invariants(&m);
    // the basis is the one of docs/method.md: centres linspace(0, T̄ dt, K), variance 0.08 T̄ dt / K
    let b = TimeBasis::new(4, n as f64 / 3.0, 0.01);
    let dt_mean = demos.iter().map(|d| d.dt()).sum::<f64>() / 3.0;
    assert!((m.dt() - dt_mean).abs() < 1e-15);
    assert!(max_diff(m.basis().centres(), b.centres()) < 1e-12);
    assert!((m.basis().variance() - b.variance()).abs() < 1e-12);
}

#[test]
fn orientation_per_state_is_the_sign_aligned_weighted_mean() {
    // the same small rotation about z, written with both signs: the average must not cancel
    let th: f64 = 0.2;
    let q = [(th / 2.0).cos(), 0.0, 0.0, (th / 2.0).sin()];
    let neg = q.map(|v| -v);
    let x: Vec<f64> = (0..40).flat_map(|n| [n as f64 * 0.01, 0.0]).collect();
    let quats: Vec<[f64; 4]> = (0..40).map(|n| if n % 2 == 0 { q } else { neg }).collect();
    let d = Demonstration::new("q", 2, 0.01, x)
        .unwrap()
        .with_orientation(quats)
        .unwrap();
    let m = learn(&[d], &LearnParams::with_states(3)).unwrap();
    for i in 0..3 {
        let o = m.state_orientation(i).unwrap();
        let dot: f64 = (0..4).map(|c| o[c] * q[c]).sum();
        assert!((dot.abs() - 1.0).abs() < 1e-12, "state {i}: {o:?}");
    }
    let o = m.orientation_at(0.2).unwrap();
    let dot: f64 = (0..4).map(|c| o[c] * q[c]).sum();
    assert!((dot.abs() - 1.0).abs() < 1e-12);
    // tray: the constant tool-down orientation
    let demos = tact_skill::synthetic::generate(tact_skill::Task::Tray, 7, 1).unwrap();
    let m = learn(&demos, &LearnParams::with_states(6)).unwrap();
    for o in m.orientations().unwrap() {
        assert!(max_diff(o, &[0.0, 1.0, 0.0, 0.0]) < 1e-12);
    }
}

/// One clock (issue 11): an undisturbed reproduction takes the demonstrations' mean duration T̄·dt at any
/// step. The phase time reaches the end of the mean demonstration, c·T̄·dt, after T̄·dt of reproduction time
/// at 10 ms, 2 ms (500 Hz) and 1 ms (1 kHz), within 0.2 % (measured: within one step). With the clock that
/// advances its phase time by exactly dt (the old controllers' clock) it took c = 1.0101 times as long.
/// The reproductions at the three steps also pass the same points at the same times.
#[test]
fn reproduction_takes_the_demonstrations_duration_at_any_step() {
    let demos = tact_skill::synthetic::generate(tact_skill::Task::Tray, 7, 2).unwrap();
    let m = learn(&demos, &LearnParams::with_states(6)).unwrap();
    let duration = m.duration();
    let mean = demos
        .iter()
        .map(|d| d.samples() as f64 * d.dt())
        .sum::<f64>()
        / 7.0;
    assert!((duration - mean).abs() < 1e-12, "{duration} vs {mean}");
    let mut at_half = Vec::new();
    for dt in [0.01, 0.002, 0.001] {
        let steps = (1.5 * duration / dt) as usize;
        let run = m
            .reproduce(&ReproduceOptions {
                steps: Some(steps),
                dt: Some(dt),
                ..ReproduceOptions::default()
            })
            .unwrap();
        let n = run
            .phase
            .iter()
            .position(|&t| t >= m.phase_duration())
            .unwrap();
        let took = run.time[n];
        println!(
            "dt {dt}: phase {:.4} s reached after {took:.4} s, the demonstrations' mean duration {duration:.4} s ({:+.3} %)",
            m.phase_duration(),
            100.0 * (took / duration - 1.0)
        );
        assert!(
            (took / duration - 1.0).abs() < 2e-3,
            "dt {dt}: {took} vs {duration}"
        );
        let k = (0.5 * duration / dt).round() as usize;
        at_half.push(run.position_at(k).to_vec());
    }
    // The same point at half the duration, whatever the step (semi-implicit Euler at 10 ms differs from
    // 1 ms by its integration error only: measured a few mm).
    for p in &at_half[1..] {
        assert!(max_diff(p, &at_half[2]) < 0.01, "{p:?} vs {:?}", at_half[2]);
    }
}

/// At the demonstrations' own period the reproduction's phase times are the training's, −ln(s_n)/α with
/// s_n = (1 − α dt)^n: the authors' discrete canonical system, to round-off.
#[test]
fn reproduction_at_the_demonstrations_period_keeps_the_authors_clock() {
    let demos = tact_skill::synthetic::generate(tact_skill::Task::Ironing, 3, 1).unwrap();
    let m = learn(&demos, &LearnParams::authors(8)).unwrap();
    let run = m.reproduce(&ReproduceOptions::default()).unwrap();
    let (alpha, dt) = (m.alpha(), m.dt());
    let mut s = 1.0f64;
    for (n, t) in run.phase.iter().enumerate() {
        let want = -s.ln() / alpha;
        assert!(
            (t - want).abs() <= 1e-12 * (1.0 + want),
            "step {n}: {t} vs {want}"
        );
        s *= 1.0 - alpha * dt;
    }
}
