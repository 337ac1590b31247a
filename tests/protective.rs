//! Mode (b)'s protective reaction (tact-control's `protective` module) in closed loop on the WAM: it
//! fires when the barrier cannot be met (a head walking into the arm), retreats along the barrier's
//! normal, holds the tool and the clock, resumes, and stays silent where the barrier can be met.
use std::sync::Arc;

use tact::control::{Controller, Prioritized, PrioritizedParams, ProtectiveParams, TableTop};
use tact::qp::Resolution;
use tact::sim::controllers::{scene_table, task_params};
use tact::sim::run::{RunResult, RunSettings, TaskSetup};
use tact::sim::scenario::{Gaze, Scenario};
use tact::sim::scene::TaskObject;
use tact::skill::Task;
use tact::study::{Disturbance, Reference, run_paired};

fn setup(task: Task) -> TaskSetup {
    tact_testkit::sim::wam_setup(task)
}

fn mode_b(s: &TaskSetup, resolution: Resolution, protective: bool) -> Prioritized {
    mode_b_with_table(s, resolution, protective, Some(scene_table(s)))
}

/// Mode (b) whose barrier is x_O's row alone (`barrier_links = 0`): the reaction's mechanics are tested
/// where that barrier cannot be met. With the further links' rows (the default) the barrier meets the
/// crossing from the right at 1.6 m/s and the reaction does not fire
/// (`the_further_links_rows_meet_the_crossing_that_x_os_row_alone_cannot`).
fn mode_b_x_o_row_only(s: &TaskSetup, resolution: Resolution) -> Prioritized {
    let mut p = mode_b(s, resolution, true).params().clone();
    p.barrier_links = 0;
    let (robot, skill) = (Arc::clone(&s.robot), Arc::clone(&s.skill));
    Prioritized::new(robot, skill, task_params(s), p).unwrap()
}

fn mode_b_with_table(
    s: &TaskSetup,
    resolution: Resolution,
    protective: bool,
    table: Option<TableTop>,
) -> Prioritized {
    let mut p = PrioritizedParams {
        barrier: true,
        protective: ProtectiveParams {
            enabled: protective,
            table,
            ..ProtectiveParams::default()
        },
        ..PrioritizedParams::default()
    };
    if table.is_some() {
        // As tact-sim builds it: the task object's corners kept above the known table.
        p.object_points_in_tool = TaskObject::for_task(s.task).bottom_corners_in_tool();
    }
    p.qp.resolution = resolution;
    p.qp.solver.time_limit = f64::INFINITY;
    let (robot, skill) = (Arc::clone(&s.robot), Arc::clone(&s.skill));
    Prioritized::new(robot, skill, task_params(s), p).unwrap()
}

fn simulate(s: &TaskSetup, c: &mut dyn Controller, scenario: impl Into<Disturbance>) -> RunResult {
    let scene = s.build_scene().unwrap();
    let disturbance = scenario.into();
    let pair = run_paired(&scene, s, c, &disturbance, &RunSettings::default()).unwrap();
    pair.run().run.clone()
}

/// [`simulate`]'s run, the head placed on the same undisturbed run (default settings), the disturbed
/// run under `settings`.
fn simulate_with(
    s: &TaskSetup,
    c: &mut dyn Controller,
    scenario: impl Into<Disturbance>,
    settings: &RunSettings,
) -> RunResult {
    let scene = s.build_scene().unwrap();
    let reference = Reference::run(&scene, s, c, &RunSettings::default()).unwrap();
    let disturbance = scenario.into();
    let run = reference.disturbed(&scene, s, c, &disturbance, settings);
    run.unwrap().run
}

/// The log's `protective_state` column (0 monitoring, 1 retreat, 2 hold).
fn states(r: &RunResult) -> Vec<f64> {
    let k = r
        .mode_fields
        .iter()
        .position(|f| *f == "protective_state")
        .expect("a protective_state column");
    r.log.iter().map(|row| row.mode[k]).collect()
}

/// A head walking through the path's middle from the robot's right to its left (against the tray),
/// looking along its walk: the barrier cannot be met there (`tests/reaction_never_worse.rs`).
fn from_the_right(speed: f64) -> Disturbance {
    let text = format!(
        "times = \"phase\"\ngaze = \"along-walk\"\n[head.walk]\nat = 0.5\noffset = 0.0\nspeed = {speed}\n\
         length = 1.6\ndirection = [0.0, 1.0, 0.0]\n"
    );
    let file = tact::sim::scenario::ScenarioFile::parse(std::path::Path::new("right.toml"), text);
    Disturbance::from(file.unwrap().spec)
}

fn crossing(speed: f64) -> Scenario {
    Scenario::WalkThrough {
        head_offset: 0.0,
        gaze: Gaze::Away,
        head_speed: speed,
    }
}

#[test]
fn a_head_walking_into_the_arm_gets_a_retreat_a_hold_and_then_the_task() {
    // The disturbed run ends 1 s after the clock does (the default is 0.5 s; the head is placed on
    // the same undisturbed run as by default). The retreat runs ahead of the head
    // across the workspace (0.45 m, to beyond the path's start) and the tool returns under the WAM's
    // joint speed limits: in weighted resolution J1 and J2 are at 0.75 rad/s through the last second of
    // the run and, 0.5 s after the clock ends, the tool is still on its way, 9.3 mm from the goal and
    // closing at 0.47 m/s (strict: 0.6 mm). The claim here is that the task resumes and completes,
    // not how fast an arm at its speed limits makes up a retreat; the 5 mm bound is unchanged.
    let s = setup(Task::Tray);
    let settings = RunSettings {
        settle_time: 1.0,
        ..RunSettings::default()
    };
    for resolution in [Resolution::Strict, Resolution::Weighted] {
        let mut c = mode_b_x_o_row_only(&s, resolution);
        let r = simulate_with(&s, &mut c, from_the_right(1.6), &settings);
        let m = &r.metrics;
        let st = states(&r);
        let dt = s.scene.timestep;
        let retreat = st.iter().filter(|&&v| v == 1.0).count() as f64 * dt;
        let hold = st.iter().filter(|&&v| v >= 2.0).count() as f64 * dt;
        println!(
            "{resolution:?}, head crossing from the right at 1.6 m/s: {} reaction(s), {retreat:.3} s retreating, {hold:.3} s \
             holding; closest {:.3} m, {} cycles inside d_min, {} of contact while approaching; \
             completed at {:?} s, {:.4} m from the goal",
            m.protective_reactions,
            m.min_head_distance_m,
            m.cycles_inside_protective_distance,
            m.contact_while_approaching,
            m.completion_time_s,
            m.final_error_m
        );
        assert!(m.protective_reactions >= 1, "{resolution:?}: never fired");
        assert!((m.protective_s - (retreat + hold)).abs() < 1.5 * dt);
        assert_eq!(m.contact_while_approaching, 0, "{resolution:?}");
        // The clock is held from the cycle after the reaction fired until it ends.
        for (k, w) in st.windows(2).enumerate() {
            if w[0] != 0.0 && w[1] != 0.0 {
                let (a, b) = (&r.log[k], &r.log[k + 1]);
                assert_eq!(
                    a.phase_time, b.phase_time,
                    "{resolution:?}: clock moved at {}",
                    b.t
                );
                assert_eq!(b.phase_rate, 0.0);
            }
        }
        // The movement resumes and completes once the head has passed.
        assert_eq!(
            st.last().copied(),
            Some(0.0),
            "{resolution:?}: still reacting"
        );
        assert!(
            m.completion_time_s.is_some(),
            "{resolution:?}: never completed"
        );
        assert!(
            m.final_error_m < 0.005,
            "{resolution:?}: {}",
            m.final_error_m
        );
    }
}

#[test]
fn the_retreat_moves_the_closest_point_away() {
    let s = setup(Task::Tray);
    let mut c = mode_b_x_o_row_only(&s, Resolution::Strict);
    let r = simulate(&s, &mut c, from_the_right(1.6));
    let st = states(&r);
    let dt = s.scene.timestep;
    // Along the retreat: x_O's velocity along the normal (from the head towards x_O) is, on average
    // over the retreat, away from the head.
    let mut away = Vec::new();
    for k in 1..st.len() {
        let (a, b) = (&r.log[k - 1], &r.log[k]);
        if st[k - 1] == 1.0 && st[k] == 1.0 && a.distance.is_finite() {
            let n: Vec<f64> = (0..3).map(|i| a.closest_point[i] - a.head[i]).collect();
            let norm = n.iter().map(|v| v * v).sum::<f64>().sqrt();
            let v: f64 = (0..3)
                .map(|i| (b.closest_point[i] - a.closest_point[i]) / dt * n[i] / norm)
                .sum();
            away.push(v);
        }
    }
    assert!(!away.is_empty());
    let mean = away.iter().sum::<f64>() / away.len() as f64;
    println!("mean speed of x_O away from the head in the retreat: {mean:.3} m/s");
    assert!(mean > 0.0, "{mean}");
}

/// A head that walks into the tray's path at 1.6 m/s along the robot's x axis toward its base (the
/// campaign's `reach-in` line) and arrives on the path's point at the middle of the movement when the
/// tray does (placed on the undisturbed run), stands there for 1 s and walks back out.
///
/// The head is placed to meet the tray, not to wait for it: a head that stands on the path before the
/// tray comes is met by the barrier alone, which brakes the tray in time, so no reaction and no hold
/// follow (measured with the tray's 0.3 kg in the controllers' model: the earlier walk-in along the
/// path, standing 0.12 m before its middle from 0.9 s, never fired, closest 0.159 m). The same walk
/// along the path timed to arrive when the tray passes did not fire either (closest 0.134 m, inside
/// d_min + margin with no foreseen breach over 2 mm: a barrier shortfall the reaction does not see,
/// listed with the campaign's runs that come inside d_min).
fn walk_into_the_tray(s: &TaskSetup, reference: &Reference, speed: f64) -> Disturbance {
    let path = reference.path();
    let k = path.len() / 2;
    let (mid, t_mid) = (path[k], k as f64 * s.scene.timestep);
    let p = |dx: f64| format!("[{}, {}, {}]", mid.x + dx, mid.y, mid.z);
    let start = 0.9;
    let travel = start / speed;
    let t0 = (t_mid - travel).max(0.0);
    let text = format!(
        "times = \"seconds\"\ngaze = \"along-walk\"\n\
         [[head.waypoints]]\nt = {t0}\nposition = {}\n\
         [[head.waypoints]]\nt = {}\nposition = {}\n\
         [[head.waypoints]]\nt = {}\nposition = {}\n\
         [[head.waypoints]]\nt = {}\nposition = {}\n",
        p(start),
        t0 + travel,
        p(0.0),
        t0 + travel + 1.0,
        p(0.0),
        t0 + 2.0 * travel + 1.0,
        p(start),
    );
    let file = tact::sim::scenario::ScenarioFile::parse(std::path::Path::new("walk-in.toml"), text);
    Disturbance::from(file.unwrap().spec)
}

#[test]
fn the_hold_keeps_the_arm_below_the_reduced_speed_and_the_task_resumes() {
    let s = setup(Task::Tray);
    let scene = s.build_scene().unwrap();
    let settings = RunSettings::default();
    let mut alone = mode_b(&s, Resolution::Strict, false);
    let reference = Reference::run(&scene, &s, &mut alone, &settings).unwrap();
    let disturbance = walk_into_the_tray(&s, &reference, 1.6);
    let mut c = mode_b(&s, Resolution::Strict, true);
    let r = reference
        .disturbed(&scene, &s, &mut c, &disturbance, &settings)
        .unwrap()
        .run;
    let r = &r;
    let st = states(r);
    let dt = s.scene.timestep;
    // From 0.2 s into a hold (the brake's time constant is 50 ms) the tool moves slower than ISO
    // 10218-1's reduced speed, 0.25 m/s.
    let (mut since, mut fastest, mut checked) = (0usize, 0.0f64, 0);
    for (k, state) in st.iter().enumerate().skip(1) {
        since = if *state == 2.0 { since + 1 } else { 0 };
        if since as f64 * dt > 0.2 {
            let (a, b) = (&r.log[k - 1], &r.log[k]);
            let v = (0..3)
                .map(|i| ((b.tool[i] - a.tool[i]) / dt).powi(2))
                .sum::<f64>()
                .sqrt();
            fastest = fastest.max(v);
            checked += 1;
        }
    }
    let m = &r.metrics;
    // Measured and reported: the barrier alone on the same head. The reaction's closest approach is
    // reached after its resume, in Monitoring, with the head still standing on the path (the task
    // resumed on d − d_min ≥ 0 and the barrier holds the tray off the head as it does alone), and there
    // it comes 1.4 mm nearer than the barrier alone (0.2114 against 0.2128 m): where both runs end on
    // the barrier's side of the head, which run is nearer is decided by the arms' configurations, not
    // by the reaction (tests/reaction_never_worse.rs's grid asserts the per-run claim on the campaign's
    // families).
    let b = reference
        .disturbed(&scene, &s, &mut alone, &disturbance, &settings)
        .unwrap()
        .run;
    println!(
        "walk into the tray and stand: {} reaction(s), {:.3} s reacting, {checked} hold cycles checked, tool at \
         most {fastest:.4} m/s there; closest {:.4} m ({:.4} m with the barrier alone); completed at {:?} s, \
         {:.4} m from the goal",
        m.protective_reactions,
        m.protective_s,
        m.min_head_distance_m,
        b.metrics.min_head_distance_m,
        m.completion_time_s,
        m.final_error_m
    );
    assert!(m.protective_reactions >= 1);
    assert!(checked > 100, "{checked}");
    assert!(fastest < 0.25, "{fastest}");
    assert_eq!(st.last().copied(), Some(0.0));
    assert!(m.completion_time_s.is_some());
    assert!(m.final_error_m < 0.005, "{}", m.final_error_m);
    assert_eq!(m.contact_while_approaching, 0);
}

#[test]
fn no_reaction_where_the_barrier_can_be_met() {
    // Every preset with a head, on both tasks, demonstrations of seeds 1 and 3 (the ironing's dropout
    // of seed 3 meets a joint limit with the head 0.41 m away: no breach).
    for task in [Task::Tray, Task::Ironing] {
        for seed in [1, 3] {
            let s = TaskSetup::synthetic(tact_testkit::wam(), task, 7, seed).unwrap();
            for name in [
                "none",
                "early-attentive",
                "early-inattentive",
                "late-attentive",
                "late-inattentive",
                "walk-through",
                "push",
                "tracking-dropout",
            ] {
                let mut c = mode_b(&s, Resolution::Strict, true);
                let r = simulate(&s, &mut c, Scenario::preset(name).unwrap());
                assert_eq!(
                    r.metrics.protective_reactions, 0,
                    "{task:?} seed {seed} {name}: the reaction fired"
                );
                assert_eq!(r.metrics.protective_s, 0.0);
            }
        }
    }
}

#[test]
fn the_reaction_against_none_on_a_fast_crossing() {
    // Measured and reported: what the reaction changes on the crossing (both with the barrier). The
    // defined behaviour is checked above; here only that it does not bring the robot into contact.
    let s = setup(Task::Tray);
    for speed in [0.9, 1.6] {
        let mut on = mode_b(&s, Resolution::Strict, true);
        let mut off = mode_b(&s, Resolution::Strict, false);
        let (a, b) = (
            simulate(&s, &mut on, crossing(speed)),
            simulate(&s, &mut off, crossing(speed)),
        );
        let (ma, mb) = (&a.metrics, &b.metrics);
        println!(
            "crossing at {speed} m/s: closest {:.3} m with the reaction, {:.3} m without; {} and {} cycles \
             inside d_min; approach speed at the closest {:.3} and {:.3} m/s; completed at {:?} and {:?} s",
            ma.min_head_distance_m,
            mb.min_head_distance_m,
            ma.cycles_inside_protective_distance,
            mb.cycles_inside_protective_distance,
            ma.approach_speed_at_closest_m_per_s,
            mb.approach_speed_at_closest_m_per_s,
            ma.completion_time_s,
            mb.completion_time_s
        );
        assert_eq!(ma.contact_while_approaching, 0);
        assert_eq!(mb.protective_reactions, 0);
    }
}

/// The distinct states a run went through, in order, and its transition counts.
fn sequence(r: &RunResult) -> (Vec<f64>, [u64; 6]) {
    let mut seq: Vec<f64> = Vec::new();
    for v in states(r) {
        if seq.last() != Some(&v) {
            seq.push(v);
        }
    }
    let m = &r.metrics;
    let counts = [
        m.protective_reactions,
        m.protective_retreats,
        m.protective_holds,
        m.protective_re_entries,
        m.protective_failed_retreats,
        m.protective_escalations,
    ];
    (seq, counts)
}

#[test]
fn a_perturbation_of_1e_9_does_not_change_whether_or_how_the_reaction_fires() {
    // The figure's crossing (0.9 m/s through the path, from the left) and two from the right on which
    // the reaction fires, strict and weighted: the
    // start configuration moved by 1e-9 rad on every joint (far below any encoder's resolution) gives
    // the same sequence of states and the same counts.
    let s = setup(Task::Tray);
    let mut perturbed = s.clone();
    for q in perturbed.q_start.iter_mut() {
        *q += 1e-9;
    }
    let mut fired = 0;
    for resolution in [Resolution::Strict, Resolution::Weighted] {
        for (name, speed, right) in [
            ("left", 0.9, false),
            ("right", 1.6, true),
            ("right", 2.0, true),
        ] {
            let d = || {
                if right {
                    from_the_right(speed)
                } else {
                    Disturbance::from(crossing(speed))
                }
            };
            let a = simulate(&s, &mut mode_b(&s, resolution, true), d());
            let b = simulate(&perturbed, &mut mode_b(&perturbed, resolution, true), d());
            let speed = format!("{speed} m/s from the {name}");
            let (sa, sb) = (sequence(&a), sequence(&b));
            println!(
                "{resolution:?} crossing at {speed}: states {:?}, counts {:?}; perturbed {:?}, {:?}",
                sa.0, sa.1, sb.0, sb.1
            );
            assert_eq!(sa, sb, "{resolution:?} at {speed}");
            fired += usize::from(sa.1[0] > 0);
        }
    }
    assert!(fired > 0, "the reaction never fired: the test says nothing");
}

#[test]
#[ignore = "does not test its claim with the iron's 0.6 kg in the controllers' model: the sole is \
            already 1.45 mm above the table when the reaction fires (the iron's weight no longer adds to \
            the task's pressure, so the head's approach lifts it), the closest point is the elbow 0.41 m \
            above the tool, and the tool's brake rows hold the tool while the retreat moves the elbow: \
            the sole's lowest point is 1.4513 mm both with the table known and unknown. A head coming \
            down from above meets the elbow first (three stop points in front of the tool tried, the \
            same); the table's handling is tested on the state machine (protective::tests)"]
fn the_reaction_does_not_press_the_iron_into_the_table_it_knows() {
    // A head coming down from above and in front onto the iron's path at 1 m/s, standing 0.35 m over
    // the sole for 1 s: the barrier's normal points down into the table. Told about the table, the
    // retreat drops the downward part of its direction and the hold never pushes down; not told, the
    // retreat drives the iron into it.
    let s = setup(Task::Ironing);
    let scene = s.build_scene().unwrap();
    let settings = RunSettings::default();
    let mut alone = mode_b(&s, Resolution::Strict, false);
    let reference = tact::study::Reference::run(&scene, &s, &mut alone, &settings).unwrap();
    let path = reference.path();
    let k = path.len() / 2;
    let (mid, t_mid) = (path[k], k as f64 * s.scene.timestep);
    let p = |dx: f64, dz: f64| format!("[{}, {}, {}]", mid.x + dx, mid.y, mid.z + dz);
    let length = (0.25f64.powi(2) + 0.55f64.powi(2)).sqrt();
    let t0 = t_mid - length;
    let text = format!(
        "times = \"seconds\"\ngaze = \"along-walk\"\n\
         [[head.waypoints]]\nt = {t0}\nposition = {}\n\
         [[head.waypoints]]\nt = {t_mid}\nposition = {}\n\
         [[head.waypoints]]\nt = {}\nposition = {}\n\
         [[head.waypoints]]\nt = {}\nposition = {}\n",
        p(0.3, 0.9),
        p(0.05, 0.35),
        t_mid + 1.0,
        p(0.05, 0.35),
        t_mid + 1.0 + length,
        p(0.3, 0.9),
    );
    let spec = tact::sim::scenario::ScenarioFile::parse(std::path::Path::new("down.toml"), text)
        .unwrap()
        .spec;
    let d = Disturbance::from(spec);
    let top = s.scene.table_centre[2];
    let lowest = |r: &RunResult| {
        let st = states(r);
        r.log
            .iter()
            .zip(&st)
            .filter(|(_, s)| **s != 0.0)
            .map(|(row, _)| row.tool[2] - top)
            .fold(f64::INFINITY, f64::min)
    };
    let undisturbed = reference
        .result()
        .log
        .iter()
        .map(|row| row.tool[2] - top)
        .fold(f64::INFINITY, f64::min);
    let mut known = mode_b(&s, Resolution::Strict, true);
    let mut unknown = mode_b_with_table(&s, Resolution::Strict, true, None);
    let a = reference
        .disturbed(&scene, &s, &mut known, &d, &settings)
        .unwrap()
        .run;
    let b = reference
        .disturbed(&scene, &s, &mut unknown, &d, &settings)
        .unwrap()
        .run;
    println!(
        "head down onto the iron: lowest sole height {:.5} m in the reaction with the table known ({} fired, \
         {} failed, {} escalations; closest {:.3} m), {:.5} m not known ({} fired; closest {:.3} m), \
         {undisturbed:.5} m undisturbed",
        lowest(&a),
        a.metrics.protective_reactions,
        a.metrics.protective_failed_retreats,
        a.metrics.protective_escalations,
        a.metrics.min_head_distance_m,
        lowest(&b),
        b.metrics.protective_reactions,
        b.metrics.min_head_distance_m,
    );
    assert!(
        a.metrics.protective_reactions > 0,
        "the reaction never fired"
    );
    assert!(
        b.metrics.protective_reactions > 0,
        "the reaction never fired"
    );
    // The sole sinks into the napkin under the task's own pressure (MuJoCo's soft contact, 0.04 mm):
    // with the table known the reaction presses it no deeper than the task does, to 20 µm; not known,
    // it presses deeper (measured: 0.047 against 0.035 mm: the retreat lasts a few tens of ms here, the
    // barrier at level 1 does the rest), which the test must see.
    assert!(
        lowest(&a) >= undisturbed - 2e-5,
        "{} against {undisturbed}",
        lowest(&a)
    );
    assert!(
        lowest(&b) < lowest(&a) - 5e-6,
        "{} against {}",
        lowest(&b),
        lowest(&a)
    );
    assert_eq!(a.metrics.contact_while_approaching, 0);
}

/// The crossing from the right at 1.6 m/s, where x_O's row alone foresees a breach and the reaction
/// fires (the two tests above), with the further links' rows (the default): the closest approach stays
/// beyond d_min with the reaction off and on; in strict the barrier is met and the reaction does not
/// fire. In weighted it fires once (a claim that does not hold there): σ_p over the frame
/// (`PredictorSettings::sigma_over_frame`) keeps the barrier's margin at the frame's largest, and as
/// the head passes the barrier's demand exceeds the limits for the confirm time. The retreat and hold
/// that follow bring the head no nearer (within the 1 mm of tests/reaction_never_worse.rs).
#[test]
fn the_further_links_rows_meet_the_crossing_that_x_os_row_alone_cannot() {
    let s = setup(Task::Tray);
    let d_min = PrioritizedParams::default().barrier_distance;
    for resolution in [Resolution::Strict, Resolution::Weighted] {
        let single = simulate(
            &s,
            &mut mode_b_x_o_row_only(&s, resolution),
            from_the_right(1.6),
        );
        let alone = simulate(&s, &mut mode_b(&s, resolution, false), from_the_right(1.6));
        let on = simulate(&s, &mut mode_b(&s, resolution, true), from_the_right(1.6));
        println!(
            "{resolution:?}: closest {:.4} m with x_O's row alone ({} reactions), {:.4} m with the links' \
             rows and no reaction, {:.4} m with the reaction ({} reactions)",
            single.metrics.min_head_distance_m,
            single.metrics.protective_reactions,
            alone.metrics.min_head_distance_m,
            on.metrics.min_head_distance_m,
            on.metrics.protective_reactions
        );
        assert!(single.metrics.protective_reactions >= 1, "{resolution:?}");
        for r in [&alone, &on] {
            assert!(r.metrics.min_head_distance_m >= d_min, "{resolution:?}");
            assert_eq!(r.metrics.contact_while_approaching, 0, "{resolution:?}");
        }
        let fired = match resolution {
            Resolution::Strict => 0,
            Resolution::Weighted => 1,
        };
        assert_eq!(on.metrics.protective_reactions, fired, "{resolution:?}");
        assert!(
            on.metrics.min_head_distance_m >= alone.metrics.min_head_distance_m - 1e-3,
            "{resolution:?}"
        );
    }
}
