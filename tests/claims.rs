//! The paper's claims (docs/method.md §7, claims 1-7) on the simulated WAM in closed loop at 1 kHz, under
//! each control mode ([`claim_checks`] holds the checks and their margins, which the Panda's
//! `tests/claims_panda.rs` shares).
mod claim_checks;

use tact::sim::RobotSpec;

#[test]
fn claim1_stochastic_reproductions_vary_like_the_demonstrations() {
    claim_checks::claim1_stochastic_reproductions_vary_like_the_demonstrations(&RobotSpec::wam());
}

#[test]
fn claim2_tray_is_compliant_in_transport_and_stiff_at_the_end() {
    claim_checks::claim2_tray_is_compliant_in_transport_and_stiff_at_the_end(&RobotSpec::wam());
}

#[test]
fn claim3_ironing_is_stiff_vertically_and_compliant_in_the_plane() {
    claim_checks::claim3_ironing_is_stiff_vertically_and_compliant_in_the_plane(&RobotSpec::wam());
}

/// Claims 4-6 over 3 seeds × 2 head offsets × 2 (early, late) phase pairs, both modes
/// ([`claim_checks::claims4_5_6_over_setups`]); the set-ups where a claim does not hold are listed in
/// `KNOWN`, and docs/results.md and papers/calinon2010 say why.
#[test]
fn claims4_5_6_intrusions_on_the_tray_over_setups() {
    // Mode (b), claim 5 at seed 3, 0.2 m, early at 0.3 and at 0.2, where the watching user still
    // deflects the tray (away/watching 3.64 and 4.92 against 5, with the tray's 0.3 kg in the model; 4.46
    // and above 5 without it).
    const KNOWN: &[(&str, &str, &str)] = &[
        (
            "claim5",
            "qp-strict",
            "seed 3 offset 0.20 m early 0.30 late 0.85",
        ),
        (
            "claim5",
            "qp-strict",
            "seed 3 offset 0.20 m early 0.20 late 0.75",
        ),
    ];
    let robot = RobotSpec::wam();
    let failures = claim_checks::claims4_5_6_over_setups(&robot);
    claim_checks::assert_failures(&robot, &failures, KNOWN);
}

#[test]
fn a_late_user_beside_the_goal_does_not_keep_the_tray_from_it() {
    claim_checks::a_late_user_beside_the_goal_does_not_keep_the_tray_from_it(&RobotSpec::wam());
}

/// Claim 7 over 4 forces × 3 seeds, both modes, counting only parallel pushes under which the ironing
/// succeeds ([`claim_checks::claim7_over_setups`]); the set-ups where it does not hold are listed in
/// `KNOWN`, and docs/results.md and papers/calinon2010 say why.
#[test]
fn claim7_ironing_yields_more_to_a_parallel_push_over_setups() {
    // None: under mode (b) every parallel push keeps the iron on the task (docs/method.md §4.4).
    const KNOWN: &[(&str, &str, &str)] = &[];
    let robot = RobotSpec::wam();
    let failures = claim_checks::claim7_over_setups(&robot);
    claim_checks::assert_failures(&robot, &failures, KNOWN);
}
