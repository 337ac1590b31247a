//! The paper's thesis as a claim over the safety–task trade-off (docs/method.md §6.6,
//! `tact_study::tradeoff`): the learned stiffness, under both modes, is not dominated by any constant
//! stiffness (no constant κ of the sweep from κ_min/2 to 2·κ_max is both safer, a larger mean closest
//! approach, and better at the task, a smaller mean ∫d_M dt with at least as many successes), on both
//! tasks, on the WAM and the Panda, over 3 seeds and the intrusions early and late, looking away.
//!
//! Where it does not hold, `KNOWN` lists the (robot, task, strategy) with the dominating stiffnesses, and
//! docs/results.md and papers/calinon2010 say why; a change either way fails the test.
use tact::sim::RobotSpec;
use tact::study::tradeoff::{dominated, markdown};
use tact_figures::tradeoff::study_points;

fn thesis(robot: RobotSpec, name: &str, known: &[(&str, &str)]) {
    // The study of the committed figure (papers/calinon2010/figures/tradeoff.png): seeds 1-3, the sweep of
    // the robot's range, the early and late inattentive users.
    let settings = tact_figures::Settings {
        quick: false,
        threads: 2,
    };
    let pts = study_points(robot, &settings).unwrap();
    println!("{name}:\n{}", markdown(&pts));
    let found: Vec<(String, String)> = dominated(&pts)
        .into_iter()
        .filter(|(_, by)| !by.is_empty())
        .map(|(l, _)| (l.task.clone(), l.controller.clone()))
        .collect();
    let known: Vec<(String, String)> = known
        .iter()
        .map(|(t, c)| (t.to_string(), c.to_string()))
        .collect();
    assert_eq!(
        found, known,
        "{name}: the learned strategies dominated by a constant stiffness differ from the known list"
    );
}

#[test]
fn wam_learned_stiffness_is_not_dominated_by_a_constant_one() {
    thesis(RobotSpec::wam(), "wam", &[]);
}

#[test]
fn panda_learned_stiffness_is_not_dominated_by_a_constant_one() {
    thesis(RobotSpec::panda(), "panda", &[]);
}
