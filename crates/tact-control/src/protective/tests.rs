//! The protective state machine's transitions, one by one.
use super::*;

const DT: f64 = 1e-3;

/// A barrier met (`foreseen` 0) at margin h, or, for h < 0, short by Δ = −k₀h (k₀ = 100); the
/// head approaching at 1 m/s, x_O moving away at 0.5 m/s.
fn reading(margin: f64) -> BarrierReading {
    BarrierReading {
        margin,
        geometric_margin: margin,
        foreseen: (-margin).max(0.0),
        approach: 1.0,
        speed_away: 0.5,
    }
}

/// A head standing (approach 0) at margin h, the barrier met.
fn standing(margin: f64) -> BarrierReading {
    BarrierReading {
        approach: 0.0,
        foreseen: 0.0,
        ..reading(margin)
    }
}

fn run(r: &mut ProtectiveReaction, cycles: usize, reading: BarrierReading) {
    for _ in 0..cycles {
        r.update(DT, reading, &Vector3::new(0.1, 0.2, 0.3));
    }
}

fn fired() -> ProtectiveReaction {
    let mut r = ProtectiveReaction::new(ProtectiveParams::default());
    run(&mut r, 5, reading(-0.003));
    assert_eq!(r.state(), ProtectiveState::Retreat);
    r
}

#[test]
fn monitoring_fires_on_a_confirmed_breach_only() {
    let mut r = ProtectiveReaction::new(ProtectiveParams::default());
    run(&mut r, 100, reading(0.05));
    // Foreseen 1 mm deep: within the tolerance; deep inside but met: no breach either.
    run(&mut r, 10, reading(-0.001));
    run(&mut r, 10, standing(-0.05));
    assert_eq!(r.state(), ProtectiveState::Monitoring);
    // Four cycles of breach, one met: the count restarts; five in a row fire.
    run(&mut r, 4, reading(-0.003));
    run(&mut r, 1, reading(0.01));
    run(&mut r, 4, reading(-0.003));
    assert_eq!(r.state(), ProtectiveState::Monitoring);
    run(&mut r, 1, reading(-0.003));
    assert_eq!(r.state(), ProtectiveState::Retreat);
    assert!(r.holds_clock());
    let c = r.counters();
    assert_eq!((c.reactions, c.retreats, c.holds), (1, 1, 0));
}

#[test]
fn the_retreat_goes_on_while_the_head_keeps_coming() {
    let mut r = fired();
    // Clear of the barrier but the head still comes at 1 m/s: still retreating, for 2 s.
    run(&mut r, 2000, reading(0.1));
    assert_eq!(r.state(), ProtectiveState::Retreat);
    // The head stops: hold where the tool is.
    run(&mut r, 1, standing(0.03));
    assert_eq!(r.state(), ProtectiveState::Hold);
    let c = r.counters();
    assert_eq!((c.holds, c.failed_retreats), (1, 0));
}

#[test]
fn a_retreat_that_no_longer_moves_away_fails_and_holds() {
    let mut r = fired();
    let stalled = BarrierReading {
        speed_away: 0.01,
        ..reading(-0.003)
    };
    run(&mut r, 199, stalled);
    assert_eq!(r.state(), ProtectiveState::Retreat);
    run(&mut r, 1, stalled);
    assert_eq!(r.state(), ProtectiveState::Hold);
    assert_eq!(r.counters().failed_retreats, 1);
    // The time bound: 3 s of a retreat that moves away but never clears.
    let mut r = fired();
    run(&mut r, 2999, reading(0.1));
    assert_eq!(r.state(), ProtectiveState::Retreat);
    run(&mut r, 1, reading(0.1));
    assert_eq!(
        (r.state(), r.counters().failed_retreats),
        (ProtectiveState::Hold, 1)
    );
}

#[test]
fn hold_re_enters_the_retreat_on_a_breach_or_a_head_that_comes_near() {
    let mut r = fired();
    run(&mut r, 1, standing(0.03));
    assert_eq!(r.state(), ProtectiveState::Hold);
    // A head coming at 1 m/s beyond the clearance: hold; within it: retreat again.
    run(&mut r, 10, reading(0.04));
    assert_eq!(r.state(), ProtectiveState::Hold);
    run(&mut r, 1, reading(0.019));
    assert_eq!(r.state(), ProtectiveState::Retreat);
    // Between the still and the approach speed (0.07 m/s) within the clearance: hold, no resume.
    run(&mut r, 1, standing(0.03));
    let slow = BarrierReading {
        approach: 0.07,
        ..standing(0.01)
    };
    run(&mut r, 2000, slow);
    assert_eq!(r.state(), ProtectiveState::Hold);
    // A confirmed breach re-enters too.
    run(
        &mut r,
        5,
        BarrierReading {
            approach: 0.0,
            ..reading(-0.003)
        },
    );
    assert_eq!(r.state(), ProtectiveState::Retreat);
    let c = r.counters();
    assert_eq!(
        (c.reactions, c.retreats, c.re_entries, c.holds),
        (1, 3, 2, 2)
    );
}

#[test]
fn hold_resumes_only_with_the_barrier_met_and_the_head_not_approaching() {
    let mut r = fired();
    run(&mut r, 1, standing(0.03));
    // A head standing inside d_min whose barrier is met: no resume.
    run(&mut r, 2000, standing(-0.01));
    assert_eq!(r.state(), ProtectiveState::Hold);
    // Inside the barrier only by 3σ_p (a lossy motion capture), outside d_min: the resume counts.
    let swelling = BarrierReading {
        geometric_margin: 0.01,
        ..standing(-0.01)
    };
    run(&mut r, 300, swelling);
    // Met and standing for 0.3 s, interrupted by an approach, then 0.5 s: resume.
    run(
        &mut r,
        1,
        BarrierReading {
            approach: 0.06,
            ..standing(0.04)
        },
    );
    run(&mut r, 499, standing(0.01));
    assert_eq!(r.state(), ProtectiveState::Hold);
    run(&mut r, 1, standing(0.01));
    assert_eq!(r.state(), ProtectiveState::Monitoring);
    assert!(!r.holds_clock());
    let c = r.counters();
    assert_eq!((c.reactions, c.resumes), (1, 1));
    // A head far outside but walking in does not resume either.
    let mut r = fired();
    run(&mut r, 1, standing(0.03));
    run(
        &mut r,
        2000,
        BarrierReading {
            approach: 0.3,
            ..standing(0.3)
        },
    );
    assert_eq!(r.state(), ProtectiveState::Hold);
}

#[test]
fn failed_retreats_escalate_to_a_stop_held_until_the_head_leaves() {
    let mut r = fired();
    let stalled = BarrierReading {
        speed_away: 0.0,
        ..reading(-0.003)
    };
    for k in 1..=3u64 {
        run(&mut r, 200, stalled);
        assert_eq!(r.counters().failed_retreats, k);
        if k < 3 {
            assert_eq!(r.state(), ProtectiveState::Hold);
            // The head still comes within the clearance: the retreat is tried again at once.
            run(&mut r, 1, stalled);
            assert_eq!(r.state(), ProtectiveState::Retreat);
        }
    }
    assert_eq!(r.state(), ProtectiveState::Stop);
    assert_eq!(r.counters().escalations, 1);
    // Breaches keep it stopped; the barrier met at h = 0.03 with the head standing does not end it.
    run(&mut r, 100, stalled);
    run(&mut r, 2000, standing(0.03));
    assert_eq!(r.state(), ProtectiveState::Stop);
    assert!(r.holds_clock());
    // The head gone (h ≥ 0.05, not approaching) for 0.5 s: resume.
    run(&mut r, 499, standing(0.06));
    assert_eq!(r.state(), ProtectiveState::Stop);
    run(&mut r, 1, standing(0.06));
    assert_eq!(r.state(), ProtectiveState::Monitoring);
    // Once the task has run for the probation (1 s) the failed count starts afresh: a new breach
    // and a failed retreat hold again.
    run(&mut r, 1000, standing(0.06));
    run(&mut r, 5, stalled);
    run(&mut r, 200, stalled);
    assert_eq!(r.state(), ProtectiveState::Hold);
    let c = r.counters();
    assert_eq!(
        (
            c.reactions,
            c.failed_retreats,
            c.escalations,
            c.resumes,
            c.failed_resumes
        ),
        (2, 4, 1, 1, 0)
    );
}

#[test]
fn resumes_into_a_head_that_stays_escalate_to_a_stop() {
    // A head standing where the arm must pass: each resume drives the task back into it and the
    // reaction fires again at once. Each such resume fails; at the third failure the retreat that
    // follows ends in Stop, which no resume into the same head ends.
    let mut r = fired();
    for k in 1..=3u64 {
        // The retreat clears, the hold resumes (the barrier met, the head still, 0.5 s).
        run(&mut r, 1, standing(0.03));
        assert_eq!(r.state(), ProtectiveState::Hold, "loop {k}");
        run(&mut r, 500, standing(0.03));
        assert_eq!(r.state(), ProtectiveState::Monitoring, "loop {k}");
        // 0.1 s into the task, a confirmed breach again.
        run(&mut r, 100, standing(0.03));
        run(&mut r, 5, reading(-0.003));
        assert_eq!(r.state(), ProtectiveState::Retreat, "loop {k}");
        assert_eq!(r.counters().failed_resumes, k);
    }
    run(&mut r, 1, standing(0.03));
    assert_eq!(r.state(), ProtectiveState::Stop);
    // Stop ends only once the head has left (h ≥ 0.05 m for 0.5 s), not at the hold's resume.
    run(&mut r, 2000, standing(0.03));
    assert_eq!(r.state(), ProtectiveState::Stop);
    let c = r.counters();
    assert_eq!(
        (
            c.reactions,
            c.retreats,
            c.holds,
            c.failed_retreats,
            c.failed_resumes,
            c.escalations,
            c.resumes
        ),
        (4, 4, 3, 0, 3, 1, 3)
    );
    // A resume that lasts (the probation over without a firing) starts the count afresh: one more
    // firing after it holds, it does not stop.
    run(&mut r, 500, standing(0.06));
    assert_eq!(r.state(), ProtectiveState::Monitoring);
    run(&mut r, 1000, standing(0.06));
    run(&mut r, 5, reading(-0.003));
    run(&mut r, 1, standing(0.03));
    assert_eq!(r.state(), ProtectiveState::Hold);
    assert_eq!(r.counters().failed_resumes, 3);
}

#[test]
fn non_finite_readings_are_breaches_and_disabled_never_reacts() {
    let mut r = ProtectiveReaction::new(ProtectiveParams::default());
    let nan = BarrierReading {
        margin: f64::NAN,
        geometric_margin: f64::NAN,
        foreseen: f64::NAN,
        approach: f64::NAN,
        speed_away: f64::NAN,
    };
    run(&mut r, 1, nan);
    assert_eq!(r.state(), ProtectiveState::Retreat);
    // A NaN approach counts as approaching, a NaN speed as a stall.
    run(&mut r, 199, nan);
    assert_eq!(r.state(), ProtectiveState::Retreat);
    run(&mut r, 1, nan);
    assert_eq!(r.state(), ProtectiveState::Hold);
    let mut off = ProtectiveReaction::new(ProtectiveParams {
        enabled: false,
        ..ProtectiveParams::default()
    });
    run(&mut off, 10, reading(-1.0));
    assert_eq!(
        (off.state(), off.reactions()),
        (ProtectiveState::Monitoring, 0)
    );
    r.reset();
    assert_eq!(
        (r.state(), *r.counters()),
        (ProtectiveState::Monitoring, ProtectiveCounters::default())
    );
}

#[test]
fn targets_brake_hold_and_retreat_faster_than_the_head() {
    let mut r = ProtectiveReaction::new(ProtectiveParams::default());
    let (x, v) = (Vector3::zeros(), Vector3::new(0.1, 0.0, 0.0));
    assert_eq!(r.tool_target(&x, &v), None);
    for _ in 0..5 {
        r.update(DT, reading(-0.01), &x);
    }
    assert_eq!(r.tool_target(&x, &v), Some(Vector3::new(-2.0, 0.0, 0.0)));
    // 20·(0.25 − 0.05) with the head receding, 20·(1 + 0.25 − 0.05) with it approaching at 1 m/s.
    assert!((r.retreat_acceleration(0.05, -0.3) - 4.0).abs() < 1e-12);
    assert!((r.retreat_acceleration(0.05, 1.0) - 24.0).abs() < 1e-12);
    let entered = Vector3::new(0.01, 0.0, 0.0);
    r.update(DT, standing(0.05), &entered);
    assert_eq!(r.state(), ProtectiveState::Hold);
    let hold = r.tool_target(&x, &Vector3::zeros()).unwrap();
    assert!((hold - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
    // Clear of the barrier the point stays; near it, it follows the tool.
    r.update(DT, standing(0.05), &Vector3::new(0.5, 0.0, 0.0));
    assert_eq!(r.hold_point(), entered);
    let pushed = Vector3::new(0.02, 0.0, 0.0);
    r.update(
        DT,
        BarrierReading {
            approach: 0.07,
            ..standing(0.01)
        },
        &pushed,
    );
    assert_eq!((r.state(), r.hold_point()), (ProtectiveState::Hold, pushed));
}

#[test]
fn nothing_of_the_reaction_presses_into_a_known_table() {
    let table = TableTop {
        centre: [0.6, 0.0, 0.25],
        half_extents: [0.3, 0.6],
    };
    let mut r = ProtectiveReaction::new(ProtectiveParams {
        table: Some(table),
        ..ProtectiveParams::default()
    });
    let on_table = Vector3::new(0.6, 0.1, 0.26);
    let high = Vector3::new(0.6, 0.1, 0.6);
    let beside = Vector3::new(0.0, 0.0, 0.26);
    let down = Vector3::new(0.6, 0.0, -0.8);
    // x_O or the tool near the top: no downward part; both far from it (or beside it): as it is.
    assert_eq!(
        r.retreat_direction(&down, &high, &on_table),
        Vector3::new(0.6, 0.0, 0.0)
    );
    assert_eq!(
        r.retreat_direction(&down, &on_table, &high),
        Vector3::new(0.6, 0.0, 0.0)
    );
    assert_eq!(r.retreat_direction(&down, &high, &high), down);
    assert_eq!(r.retreat_direction(&down, &beside, &beside), down);
    // The brake and the hold never push down near the top; the hold point is never below it.
    for _ in 0..5 {
        r.update(DT, reading(-0.01), &on_table);
    }
    let rising = Vector3::new(0.0, 0.0, 0.2);
    assert_eq!(r.tool_target(&on_table, &rising).unwrap().z, 0.0);
    assert_eq!(r.tool_target(&high, &rising).unwrap().z, -4.0);
    let pressed = Vector3::new(0.6, 0.1, 0.24);
    r.update(DT, standing(0.03), &pressed);
    assert_eq!(r.state(), ProtectiveState::Hold);
    assert!((r.hold_point() - Vector3::new(0.6, 0.1, 0.25)).norm() < 1e-15);
    let above = Vector3::new(0.6, 0.1, 0.27);
    assert_eq!(r.tool_target(&above, &Vector3::zeros()).unwrap().z, 0.0);
    assert!(
        ProtectiveParams {
            table: Some(TableTop {
                centre: [f64::NAN, 0.0, 0.0],
                ..table
            }),
            ..ProtectiveParams::default()
        }
        .invalid()
        .is_some()
    );
}
