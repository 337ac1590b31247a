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

#[test]
fn claims4_5_6_intrusions_on_the_tray() {
    claim_checks::claims4_5_6_intrusions_on_the_tray(&RobotSpec::wam());
}

#[test]
fn a_late_user_beside_the_goal_does_not_keep_the_tray_from_it() {
    claim_checks::a_late_user_beside_the_goal_does_not_keep_the_tray_from_it(&RobotSpec::wam());
}

#[test]
fn claim7_ironing_yields_more_to_a_parallel_push() {
    claim_checks::claim7_ironing_yields_more_to_a_parallel_push(&RobotSpec::wam());
}
