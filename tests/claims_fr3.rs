//! The paper's claims that do not depend on the WAM (docs/method.md §7: 2, 3, 4 with the FR3's own
//! stiffness range, 5, 6 and 7; claim 1 and the late user beside the goal as well) on the simulated Franka
//! Research 3 (`models/fr3.urdf`, [`RobotSpec::fr3`]) in closed loop at 1 kHz, under each control mode,
//! with the WAM's margins ([`claim_checks`]: the same code as `tests/claims.rs` and
//! `tests/claims_panda.rs`).
mod claim_checks;

use tact::sim::RobotSpec;

#[test]
fn fr3_claim1_stochastic_reproductions_vary_like_the_demonstrations() {
    claim_checks::claim1_stochastic_reproductions_vary_like_the_demonstrations(&RobotSpec::fr3());
}

#[test]
fn fr3_claim2_tray_is_compliant_in_transport_and_stiff_at_the_end() {
    claim_checks::claim2_tray_is_compliant_in_transport_and_stiff_at_the_end(&RobotSpec::fr3());
}

#[test]
fn fr3_claim3_ironing_is_stiff_vertically_and_compliant_in_the_plane() {
    claim_checks::claim3_ironing_is_stiff_vertically_and_compliant_in_the_plane(&RobotSpec::fr3());
}

/// Claims 4-6 over 3 seeds × 2 head offsets × 2 (early, late) phase pairs, both modes
/// ([`claim_checks::claims4_5_6_over_setups`]); the set-ups where a claim does not hold are listed in
/// `KNOWN` (none: both modes hold claims 4-6 on every set-up).
#[test]
fn fr3_claims4_5_6_intrusions_on_the_tray_over_setups() {
    const KNOWN: &[(&str, &str, &str)] = &[];
    let robot = RobotSpec::fr3();
    let failures = claim_checks::claims4_5_6_over_setups(&robot);
    claim_checks::assert_failures(&robot, &failures, KNOWN);
}

#[test]
fn fr3_a_late_user_beside_the_goal_does_not_keep_the_tray_from_it() {
    claim_checks::a_late_user_beside_the_goal_does_not_keep_the_tray_from_it(&RobotSpec::fr3());
}

/// Claim 7 over 4 forces × 3 seeds, both modes, counting only parallel pushes under which the ironing
/// succeeds ([`claim_checks::claim7_over_setups`]); the set-ups where it does not hold are listed in
/// `KNOWN`.
#[test]
fn fr3_claim7_ironing_yields_more_to_a_parallel_push_over_setups() {
    // Every set-up, as on the Panda: on the FR3 the ironing ends 29 mm from μ_K even undisturbed (seed 1,
    // both modes: crates/tact-sim/tests/panda.rs prints it), beyond the task's 2 cm, so no parallel push
    // counts; the ratios themselves are 9-12.5.
    const KNOWN: &[(&str, &str, &str)] = &[
        ("claim7", "superposition", "seed 1 force 5 N"),
        ("claim7", "superposition", "seed 1 force 10 N"),
        ("claim7", "superposition", "seed 1 force 15 N"),
        ("claim7", "superposition", "seed 1 force 20 N"),
        ("claim7", "qp-strict", "seed 1 force 5 N"),
        ("claim7", "qp-strict", "seed 1 force 10 N"),
        ("claim7", "qp-strict", "seed 1 force 15 N"),
        ("claim7", "qp-strict", "seed 1 force 20 N"),
        ("claim7", "superposition", "seed 2 force 5 N"),
        ("claim7", "superposition", "seed 2 force 10 N"),
        ("claim7", "superposition", "seed 2 force 15 N"),
        ("claim7", "superposition", "seed 2 force 20 N"),
        ("claim7", "qp-strict", "seed 2 force 5 N"),
        ("claim7", "qp-strict", "seed 2 force 10 N"),
        ("claim7", "qp-strict", "seed 2 force 15 N"),
        ("claim7", "qp-strict", "seed 2 force 20 N"),
        ("claim7", "superposition", "seed 3 force 5 N"),
        ("claim7", "superposition", "seed 3 force 10 N"),
        ("claim7", "superposition", "seed 3 force 15 N"),
        ("claim7", "superposition", "seed 3 force 20 N"),
        ("claim7", "qp-strict", "seed 3 force 5 N"),
        ("claim7", "qp-strict", "seed 3 force 10 N"),
        ("claim7", "qp-strict", "seed 3 force 15 N"),
        ("claim7", "qp-strict", "seed 3 force 20 N"),
    ];
    let robot = RobotSpec::fr3();
    let failures = claim_checks::claim7_over_setups(&robot);
    claim_checks::assert_failures(&robot, &failures, KNOWN);
}
