//! The paper's claims that do not depend on the WAM (docs/method.md §7: 2, 3, 4 with the Panda's own
//! stiffness range, 5, 6 and 7; claim 1 and the late user beside the goal as well) on the simulated Franka
//! Emika Panda (`models/panda.urdf`, [`RobotSpec::panda`]) in closed loop at 1 kHz, under each control mode,
//! with the WAM's margins ([`claim_checks`]: the same code as `tests/claims.rs`).
mod claim_checks;

use tact::sim::RobotSpec;

#[test]
fn panda_claim1_stochastic_reproductions_vary_like_the_demonstrations() {
    claim_checks::claim1_stochastic_reproductions_vary_like_the_demonstrations(&RobotSpec::panda());
}

#[test]
fn panda_claim2_tray_is_compliant_in_transport_and_stiff_at_the_end() {
    claim_checks::claim2_tray_is_compliant_in_transport_and_stiff_at_the_end(&RobotSpec::panda());
}

#[test]
fn panda_claim3_ironing_is_stiff_vertically_and_compliant_in_the_plane() {
    claim_checks::claim3_ironing_is_stiff_vertically_and_compliant_in_the_plane(&RobotSpec::panda());
}

#[test]
fn panda_claims4_5_6_intrusions_on_the_tray() {
    claim_checks::claims4_5_6_intrusions_on_the_tray(&RobotSpec::panda());
}

#[test]
fn panda_a_late_user_beside_the_goal_does_not_keep_the_tray_from_it() {
    claim_checks::a_late_user_beside_the_goal_does_not_keep_the_tray_from_it(&RobotSpec::panda());
}

#[test]
fn panda_claim7_ironing_yields_more_to_a_parallel_push() {
    claim_checks::claim7_ironing_yields_more_to_a_parallel_push(&RobotSpec::panda());
}
