//! The runs of the 10⁴-run campaign (`tact campaign --runs 10000 --threads 2`, seed 1) in which the
//! true head comes inside d_min under mode (b)'s barrier with x_O's row alone (`barrier_links = 0`, no
//! object points; at ≤ 1 m/s, where the claim is made, and above), replayed from their scenario files
//! (docs/results.md, "The 10⁴-run campaign's failing runs"), with x_O's row alone and with mode (b)'s
//! defaults: a barrier row on each of the further links nearest the head
//! (`PrioritizedParams::barrier_links`) and rows that keep the tray's corners above the table
//! (`PrioritizedParams::object_points_in_tool`). With x_O's row alone each fails for one of the two
//! causes below; with the defaults 16 of the 18 stay beyond d_min without contact while approaching,
//! and the two that do not ([`STILL_INSIDE`]) fail for the first. A second test replays two runs that
//! the further rows bring inside d_min with σ_p at the cycle (`PredictorSettings::sigma_over_frame =
//! false`) and that σ_p over the frame (the default) keeps beyond it ([`FIXED_BY_SIGMA_OVER_FRAME`]); a
//! third, the one run at ≤ 1 m/s that the campaign lists with the defaults (the tray on the table
//! again).
//!
//! The scenario files in `tests/fixtures/campaign/` are the campaign's generator's output (the test
//! checks each against `Variation::draw(family, 1, index).toml()`). Every run is the campaign's: the tray
//! on the WAM, the synthetic skill of seed 1, the run's latency in the controller's tracking.
//!
//! Two causes, told apart by what the simulation measures in the run's approach: the cycles from the
//! last one with the true head beyond the barrier's own distance (d_min + the collision margin, 0.17
//! m, to the bare geometry) to the true closest approach.
//!
//! - `TrayOnTable`: the tray rests on the table in the approach (a MuJoCo contact of the tray, whose
//!   only possible partner is the table). The barrier's row is met in the QP's model (ḧ = nᵀ(J_O q̈ +
//!   J̇_O q̇) at the applied torque equals its demand −k₁ḣ − k₀h), but the table's contact force, which
//!   the model does not have, takes it: the normal n, from the head to x_O, points down into the table,
//!   and the QP moves x_O (on the wrist) by turning the tray into it. Mode (b)'s protective reaction does
//!   not fire either, since it judges the breach with the same model.
//! - `ClosestPointSwitch`: no contact; the closest point of the true geometry alternates between the
//!   elbow (link 4) and the wrist (links 5 to 7), which are about as far from the head. The barrier is
//!   one row on the nearest point of each cycle, so the other point is free in that cycle, and the
//!   distance of the pair slides down between switches.
//!
//! In none of them is the head's estimate the cause: at the closest approach the believed head is
//! within 1 mm of the true one (the families' heads walk straight lines, which the predictor follows).
//! A run of STILL_INSIDE that a fix brings beyond d_min, or that fails for neither cause, fails the
//! test: STILL_INSIDE must then be updated.
use std::path::Path;
use std::sync::Arc;

use nalgebra::{Point3, Vector3};
use tact::control::{Controller, CycleInput, Instrumented, Prioritized, PrioritizedParams};
use tact::qp::Resolution;
use tact::robot::RobotData;
use tact::robot::collision::closest_point;
use tact::robot::kinematics::forward_kinematics;
use tact::sim::RobotSpec;
use tact::sim::controllers::{ControllerKind, scene_table, task_params};
use tact::sim::run::{RunResult, RunSettings, TaskSetup};
use tact::sim::scenario::ScenarioFile;
use tact::sim::scene::{Scene, TaskObject};
use tact::skill::Task;
use tact::study::{Disturbance, Variation, Varied, run_paired};

/// The campaign's seed.
const SEED: u64 = 1;
/// The elbow's link (the WAM's link 4) and the head's estimate's tolerance at the closest approach \[m\].
const ELBOW: usize = 4;
const ESTIMATE_TOLERANCE: f64 = 1e-3;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cause {
    TrayOnTable,
    ClosestPointSwitch,
}

/// A failing run of the campaign: its strategy, family and variation, whether it also had contact
/// while approaching, and its cause.
struct Known {
    kind: ControllerKind,
    family: Varied,
    index: usize,
    contact: bool,
    cause: Cause,
}

const fn known(
    kind: ControllerKind,
    family: Varied,
    index: usize,
    contact: bool,
    cause: Cause,
) -> Known {
    Known {
        kind,
        family,
        index,
        contact,
        cause,
    }
}

/// The eight runs the campaign lists at ≤ 1 m/s (its campaign.md), four of mode (b) strict and four of
/// weighted, both with the barrier; then the ten barrier runs above 1 m/s with the true head inside d_min
/// (a claim the campaign reports but does not make).
const KNOWN: [Known; 18] = {
    use Cause::*;
    use ControllerKind::{QpStrict as S, QpWeighted as W};
    [
        known(S, Varied::CrossRight, 438, false, TrayOnTable),
        known(S, Varied::WalkAlong, 451, true, TrayOnTable),
        known(S, Varied::ReachIn, 184, false, ClosestPointSwitch),
        known(S, Varied::ReachIn, 604, false, ClosestPointSwitch),
        known(W, Varied::CrossLeft, 40, false, ClosestPointSwitch),
        known(W, Varied::CrossRight, 373, true, TrayOnTable),
        known(W, Varied::WalkAlong, 451, true, TrayOnTable),
        known(W, Varied::ReachIn, 452, false, ClosestPointSwitch),
        known(S, Varied::CrossRight, 301, false, TrayOnTable),
        known(S, Varied::CrossRight, 590, false, TrayOnTable),
        known(S, Varied::CrossRight, 620, false, TrayOnTable),
        known(S, Varied::ReachIn, 573, false, ClosestPointSwitch),
        known(W, Varied::CrossRight, 301, false, TrayOnTable),
        known(W, Varied::CrossRight, 590, false, TrayOnTable),
        known(W, Varied::CrossRight, 612, false, TrayOnTable),
        known(W, Varied::CrossRight, 620, false, TrayOnTable),
        known(W, Varied::ReachIn, 141, false, TrayOnTable),
        known(W, Varied::ReachIn, 160, false, ClosestPointSwitch),
    ]
};

/// The runs of [`KNOWN`] that come inside d_min with the defaults (the further links' rows, the tray's
/// corners kept above the table, σ_p over the frame): both the 1.94 m/s crossing from the right, with the
/// tray on the table in part of the approach and the push taken by it (docs/results.md). Every other run
/// of KNOWN stays beyond d_min without contact while approaching.
const STILL_INSIDE: [(ControllerKind, Varied, usize); 2] = [
    (ControllerKind::QpStrict, Varied::CrossRight, 301),
    (ControllerKind::QpWeighted, Varied::CrossRight, 301),
];

/// Runs at ≤ 1 m/s (both strict) that come inside d_min with the further rows and σ_p at the cycle
/// (`sigma_over_frame = false`; a 10⁴-run campaign with that barrier listed them) and stay beyond it
/// with x_O's row alone and with the defaults. With the further rows and σ_p at the cycle the tray rests
/// on the table in most of the approach, the barrier's row met in the model in every pushing cycle with
/// one or two of the tray's corners resting on the top (their rows met), and MuJoCo gives x_O none of
/// the push: the table's contact and friction, which the model does not have, hold the tray where the
/// model lets it slide or turn. Why σ_p over the frame keeps them beyond d_min is not established
/// (docs/results.md). The flag: whether the run has contact while approaching with the further rows and
/// σ_p at the cycle.
const FIXED_BY_SIGMA_OVER_FRAME: [(Varied, usize, bool); 2] = [
    (Varied::WalkAlong, 93, true),
    (Varied::CrossRight, 373, false),
];

/// The campaign's mode (b) controller with the barrier (as `tact::sim::controllers::build_controller`
/// makes it), and per cycle what its barrier row asked and got: the demand −k₁ḣ − k₀h, the acceleration
/// of x_O along n that the QP's model gives at the applied torque, nᵀ(J_O M⁻¹(τ − h) + J̇_O q̇), and the
/// speed of x_O along n, whose change to the next cycle is the acceleration MuJoCo gave it.
struct Watched {
    controller: Prioritized,
    cycles: Vec<BarrierCycle>,
}

#[derive(Debug, Clone, Copy)]
struct BarrierCycle {
    enabled: bool,
    demand: f64,
    modelled: f64,
    speed_away: f64,
    link: Option<usize>,
}

/// Which barrier rows the replay's controller has, and which σ_p its barrier keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Rows {
    /// x_O's row alone (`barrier_links = 0`, no object points) and σ_p at the cycle
    /// (`PredictorSettings::sigma_over_frame = false`): the barrier under which the runs of [`KNOWN`]
    /// came inside d_min.
    XoAlone,
    /// The further links' rows and the tray's corners above the table, σ_p at the cycle: the barrier
    /// under which the runs of [`FIXED_BY_SIGMA_OVER_FRAME`] came inside d_min.
    FurtherSigmaAsItComes,
    /// Mode (b)'s defaults: the further rows and σ_p over the frame.
    Default,
}

impl Watched {
    fn new(kind: ControllerKind, setup: &TaskSetup, rows: Rows) -> Self {
        let mut p = PrioritizedParams {
            barrier: true,
            ..PrioritizedParams::default()
        };
        p.protective.table = Some(scene_table(setup));
        let mut params = task_params(setup);
        match rows {
            Rows::XoAlone => p.barrier_links = 0,
            Rows::FurtherSigmaAsItComes | Rows::Default => {
                p.object_points_in_tool = TaskObject::for_task(setup.task).bottom_corners_in_tool()
            }
        }
        if rows != Rows::Default
            && let Some(prediction) = &mut params.monitor.tracker.prediction
        {
            prediction.sigma_over_frame = false;
        }
        p.qp.resolution = match kind {
            ControllerKind::QpStrict => Resolution::Strict,
            _ => Resolution::Weighted,
        };
        p.qp.solver.time_limit = f64::INFINITY;
        let (robot, skill) = (Arc::clone(&setup.robot), Arc::clone(&setup.skill));
        let controller = Prioritized::new(robot, skill, params, p).unwrap();
        Self {
            controller,
            cycles: Vec::new(),
        }
    }
}

impl Controller for Watched {
    fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]) {
        self.controller.step(input, torques);
        let i = self.controller.qp_input();
        let b = &i.barrier;
        let (k0, k1) = self.controller.params().barrier_gains;
        let d_min = self.controller.params().barrier_distance;
        let qdd = i
            .mass
            .clone()
            .cholesky()
            .map(|m| m.solve(&(nalgebra::DVector::from_column_slice(torques) - &i.bias)));
        let (mut hdot, mut speed_away, mut modelled) = (0.0, 0.0, 0.0);
        for k in 0..3 {
            let (mut v, mut a) = (0.0, i.safety.jdot_qdot[k]);
            for j in 0..i.qdot.len() {
                v += i.safety.jacobian[(k, j)] * i.qdot[j];
                a += i.safety.jacobian[(k, j)] * qdd.as_ref().map_or(f64::NAN, |q| q[j]);
            }
            speed_away += b.normal[k] * v;
            hdot += b.normal[k] * (v - b.head_velocity[k]);
            modelled += b.normal[k] * a;
        }
        self.cycles.push(BarrierCycle {
            enabled: b.enabled,
            demand: -k1 * hdot - k0 * (b.distance - d_min),
            modelled,
            speed_away,
            link: Instrumented::telemetry(&self.controller).closest_link,
        });
    }
    fn reset(&mut self) {
        self.controller.reset();
        self.cycles.clear();
    }
    fn instrumented(&self) -> Option<&dyn Instrumented> {
        self.controller.instrumented()
    }
}

fn fixture(v: &Variation) -> ScenarioFile {
    let name = v.file_name().replace("variations/", "");
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/campaign")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        text,
        v.toml(),
        "{} is not the generator's variation",
        path.display()
    );
    ScenarioFile::parse(&path, text).unwrap()
}

/// What the replayed run measured in its approach: the cycles from the last one with the true head
/// beyond the barrier's own distance (d_min + the collision margin) to the true closest approach.
#[derive(Debug)]
struct Approach {
    /// The true head's closest approach \[m\] and the approach's length \[cycles\].
    closest: f64,
    cycles: usize,
    /// Cycles with the tray touching (the table), and changes of the true closest link between the
    /// elbow and the wrist.
    tray_contact_cycles: usize,
    elbow_wrist_switches: usize,
    /// |believed − true head| at the closest approach \[m\].
    estimate_error: f64,
    /// Over the approach's cycles in which the barrier pushed (demand > 0) on the same link in this
    /// and the next cycle: the mean acceleration of x_O along n in the QP's model and in MuJoCo
    /// \[m/s²\].
    modelled: f64,
    measured: f64,
}

fn tray_body(scene: &Scene) -> usize {
    let parents = scene.model.body_parentid();
    (0..parents.len())
        .find(|&b| parents[b] as usize == scene.tool_body)
        .expect("the tray hangs from the tool link")
}

fn tray_touches(scene: &Scene, tray: usize, q: &[f64]) -> bool {
    let mut data = scene.model.make_data();
    data.qpos_mut()[..q.len()].copy_from_slice(q);
    data.forward();
    let raw = data.ffi();
    let bodies = scene.model.geom_bodyid();
    (0..raw.ncon as usize).any(|c| {
        // SAFETY: MuJoCo's contact array holds `ncon` contacts after mj_forward.
        let contact = unsafe { &*raw.contact.add(c) };
        contact
            .geom
            .iter()
            .any(|&g| bodies[g as usize] as usize == tray)
    })
}

fn approach(
    setup: &TaskSetup,
    scene: &Scene,
    run: &RunResult,
    barrier: &[BarrierCycle],
    barrier_distance: f64,
) -> Approach {
    let robot = &setup.robot;
    let mut kin = RobotData::new(robot);
    // The true head's distance to the bare geometry and its closest link, cycle by cycle.
    let nearest: Vec<(f64, usize)> = run
        .log
        .iter()
        .map(|row| {
            forward_kinematics(robot, &mut kin, &row.render.q);
            let c = closest_point(robot, &mut kin, &Point3::from(row.head), 0.0)
                .expect("a closest point");
            (c.distance, c.link)
        })
        .collect();
    let closest = (0..nearest.len())
        .min_by(|&a, &b| nearest[a].0.total_cmp(&nearest[b].0))
        .expect("a run has cycles");
    let start = (0..closest)
        .rev()
        .find(|&k| nearest[k].0 >= barrier_distance)
        .map_or(0, |k| k + 1);
    let tray = tray_body(scene);
    let episode = start..=closest;
    let row = &run.log[closest];
    let (mut modelled, mut measured, mut pushed) = (0.0, 0.0, 0);
    for k in episode.clone() {
        let (now, next) = (barrier[k], barrier.get(k + 1).copied());
        if let Some(next) = next
            && now.enabled
            && next.enabled
            && now.demand > 0.0
            && now.link == next.link
        {
            modelled += now.modelled;
            measured += (next.speed_away - now.speed_away) / setup.scene.timestep;
            pushed += 1;
        }
    }
    let pushed = f64::from(pushed.max(1));
    Approach {
        modelled: modelled / pushed,
        measured: measured / pushed,
        closest: nearest[closest].0,
        cycles: episode.clone().count(),
        tray_contact_cycles: episode
            .clone()
            .filter(|&k| tray_touches(scene, tray, &run.log[k].render.q))
            .count(),
        elbow_wrist_switches: nearest[episode]
            .windows(2)
            .filter(|w| (w[0].1 == ELBOW) != (w[1].1 == ELBOW))
            .count(),
        estimate_error: (Vector3::from(row.render.believed_head) - Vector3::from(row.head)).norm(),
    }
}

/// A replayed run: its metrics and what its approach measured.
struct Replayed {
    metrics: tact::sim::metrics::Metrics,
    approach: Approach,
}

/// Replays variation `v` of the campaign under `kind` with the barrier rows `rows`: the tray on the
/// WAM, the synthetic skill of seed 1, the variation's latency in the controller's tracking.
fn replay(kind: ControllerKind, v: &Variation, rows: Rows) -> Replayed {
    let robot = RobotSpec::wam();
    let d_min = PrioritizedParams::default().barrier_distance;
    let margin = tact::control::ControllerParams::for_robot(&robot.description).collision_margin;
    let file = fixture(v);
    let mut setup = tact::study::study::task_setup(
        &robot,
        Task::Tray,
        SEED,
        tact::skill::synthetic::DEFAULT_COUNT,
        None,
        1000.0,
    )
    .unwrap();
    setup.latency = file.spec.tracking.latency.expect("a family's latency");
    let scene = setup.build_scene().unwrap();
    let mut controller = Watched::new(kind, &setup, rows);
    let settings = RunSettings {
        seed: SEED,
        ..RunSettings::default()
    };
    let disturbance = Disturbance::from(file.spec);
    let pair = run_paired(&scene, &setup, &mut controller, &disturbance, &settings).unwrap();
    let run = &pair.run().run;
    assert_eq!(controller.cycles.len(), run.log.len(), "{}", v.file_name());
    let approach = approach(&setup, &scene, run, &controller.cycles, d_min + margin);
    Replayed {
        metrics: run.metrics.clone(),
        approach,
    }
}

#[test]
fn the_campaigns_failing_runs_are_fixed_but_two_that_fail_for_the_stated_cause() {
    let robot = RobotSpec::wam();
    let d_min = PrioritizedParams::default().barrier_distance;
    let margin = tact::control::ControllerParams::for_robot(&robot.description).collision_margin;
    let mut mismatches = Vec::new();
    let mut fixed = 0;
    for k in &KNOWN {
        let v = Variation::draw(k.family, SEED, k.index);
        for rows in [Rows::XoAlone, Rows::Default] {
            let replayed = replay(k.kind, &v, rows);
            let (m, seen) = (&replayed.metrics, &replayed.approach);
            let label = format!("{} {} {rows:?}", k.kind.name(), v.file_name());
            println!(
                "{label}: {:.2} m/s, closest {:.4} m, contact while approaching {}; approach of {} cycles from \
                 {:.2} m, the tray on the table in {} of them, {} elbow/wrist switches, estimate off by {:.2e} m; \
                 the barrier's push on x_O {:.2} m/s² in the model, {:.2} m/s² in MuJoCo; protective reactions {}",
                v.head_speed_m_per_s.unwrap(),
                m.min_head_distance_m,
                m.contact_while_approaching,
                seen.cycles,
                d_min + margin,
                seen.tray_contact_cycles,
                seen.elbow_wrist_switches,
                seen.estimate_error,
                seen.modelled,
                seen.measured,
                m.protective_reactions
            );
            // The metrics' closest approach is the one recomputed here from the log.
            assert!(
                (seen.closest - m.min_head_distance_m).abs() < 1e-9,
                "{label}"
            );
            if rows == Rows::Default && !STILL_INSIDE.contains(&(k.kind, k.family, k.index)) {
                // With the defaults the run stays beyond d_min without contact.
                if m.min_head_distance_m < d_min || m.contact_while_approaching > 0 {
                    mismatches.push(format!(
                        "{label}: closest {} m, {} cycles of contact while approaching: fixed before",
                        m.min_head_distance_m, m.contact_while_approaching
                    ));
                }
                fixed += 1;
                continue;
            }
            if rows == Rows::Default && m.min_head_distance_m >= d_min {
                mismatches.push(format!("{label}: now beyond d_min: update STILL_INSIDE"));
            }
            let cause = if seen.tray_contact_cycles > 0 {
                Cause::TrayOnTable
            } else if seen.tray_contact_cycles == 0 && seen.elbow_wrist_switches > 0 {
                Cause::ClosestPointSwitch
            } else {
                mismatches.push(format!("{label}: neither cause: {seen:?}"));
                continue;
            };
            if rows == Rows::XoAlone && m.min_head_distance_m >= d_min {
                mismatches.push(format!("{label}: now beyond d_min: remove it from KNOWN"));
            }
            if rows == Rows::XoAlone && (m.contact_while_approaching > 0) != k.contact {
                mismatches.push(format!(
                    "{label}: contact while approaching {} cycles, KNOWN says {}",
                    m.contact_while_approaching, k.contact
                ));
            }
            if cause != k.cause {
                mismatches.push(format!("{label}: {cause:?}, KNOWN says {:?}", k.cause));
            }
            // The table takes the barrier's push: MuJoCo gives x_O less than half the acceleration along n
            // that the QP's model does. Without contact the two agree within a quarter (the rest is the
            // normal's turn and the joints' damping and friction, which the model does not have).
            let ratio = seen.measured / seen.modelled;
            let agrees = match cause {
                Cause::TrayOnTable => ratio < 0.5,
                Cause::ClosestPointSwitch => (ratio - 1.0).abs() <= 0.25,
            };
            if !(seen.modelled > 0.0 && agrees) {
                mismatches.push(format!(
                    "{label}: {cause:?} with the barrier's push {} m/s² in the model, {} in MuJoCo",
                    seen.modelled, seen.measured
                ));
            }
            if seen.estimate_error.is_nan() || seen.estimate_error >= ESTIMATE_TOLERANCE {
                mismatches.push(format!(
                    "{label}: the head's estimate is {} m off at the closest approach",
                    seen.estimate_error
                ));
            }
        }
    }
    println!(
        "{fixed} of {} runs beyond d_min without contact; {} still inside",
        KNOWN.len(),
        STILL_INSIDE.len()
    );
    assert!(mismatches.is_empty(), "{mismatches:#?}");
}

/// Prints a replay of the two tests below, under `label`.
fn print_replay(label: &str, m: &tact::sim::metrics::Metrics, seen: &Approach) {
    println!(
        "{label}: closest {:.4} m, contact while approaching {}, the tray on the table in {} of {} \
         approach cycles, {} elbow/wrist switches, push {:.2} m/s² in the model, {:.2} in MuJoCo, \
         protective reactions {}",
        m.min_head_distance_m,
        m.contact_while_approaching,
        seen.tray_contact_cycles,
        seen.cycles,
        seen.elbow_wrist_switches,
        seen.modelled,
        seen.measured,
        m.protective_reactions
    );
}

/// The first cause in a replay's approach: the tray on the table in most of it, and MuJoCo giving x_O
/// less than half the model's push.
fn table_takes_the_push(seen: &Approach) -> bool {
    seen.tray_contact_cycles * 2 > seen.cycles
        && seen.modelled > 0.0
        && seen.measured < 0.5 * seen.modelled
}

/// The two runs of [`FIXED_BY_SIGMA_OVER_FRAME`], replayed under mode (b) strict three ways: with x_O's row
/// alone they stay beyond d_min; with the further rows and σ_p at the cycle they come inside it, the tray
/// on the table and the push taken by it; with the defaults (σ_p over the frame) they stay beyond d_min
/// without contact while approaching.
#[test]
fn two_runs_that_the_further_rows_brought_inside_d_min_stay_beyond_it_with_sigma_over_the_frame() {
    let d_min = PrioritizedParams::default().barrier_distance;
    let mut mismatches = Vec::new();
    for (family, index, contact) in FIXED_BY_SIGMA_OVER_FRAME {
        let v = Variation::draw(family, SEED, index);
        for rows in [Rows::XoAlone, Rows::FurtherSigmaAsItComes, Rows::Default] {
            let replayed = replay(ControllerKind::QpStrict, &v, rows);
            let (m, seen) = (&replayed.metrics, &replayed.approach);
            let label = format!("qp-strict {} {rows:?}", v.file_name());
            print_replay(&label, m, seen);
            let beyond = m.min_head_distance_m >= d_min && m.contact_while_approaching == 0;
            match rows {
                Rows::XoAlone | Rows::Default => {
                    if !beyond {
                        mismatches.push(format!("{label}: not beyond d_min"));
                    }
                }
                Rows::FurtherSigmaAsItComes => {
                    if m.min_head_distance_m >= d_min {
                        mismatches.push(format!("{label}: now beyond d_min: update the list"));
                    }
                    if (m.contact_while_approaching > 0) != contact {
                        mismatches
                            .push(format!("{label}: contact {}", m.contact_while_approaching));
                    }
                    if !table_takes_the_push(seen) {
                        mismatches.push(format!("{label}: not the tray on the table: {seen:?}"));
                    }
                }
            }
        }
    }
    assert!(mismatches.is_empty(), "{mismatches:#?}");
}

/// The run at ≤ 1 m/s that the 10⁴-run campaign with the defaults lists (strict, walk-along 101 at 0.34
/// m/s), replayed three ways as above: inside d_min with the defaults only, for the first cause (the tray
/// on the table in most of the approach, MuJoCo giving x_O less than half the model's push), so that a
/// change of it fails the test.
#[test]
fn the_run_that_fails_with_sigma_over_the_frame() {
    let d_min = PrioritizedParams::default().barrier_distance;
    let v = Variation::draw(Varied::WalkAlong, SEED, 101);
    let mut mismatches = Vec::new();
    for rows in [Rows::XoAlone, Rows::FurtherSigmaAsItComes, Rows::Default] {
        let replayed = replay(ControllerKind::QpStrict, &v, rows);
        let (m, seen) = (&replayed.metrics, &replayed.approach);
        let label = format!("qp-strict {} {rows:?}", v.file_name());
        print_replay(&label, m, seen);
        let inside = m.min_head_distance_m < d_min;
        if inside != (rows == Rows::Default) {
            mismatches.push(format!("{label}: inside d_min {inside}"));
        }
        if rows == Rows::Default && !table_takes_the_push(seen) {
            mismatches.push(format!("{label}: not the tray on the table: {seen:?}"));
        }
    }
    assert!(mismatches.is_empty(), "{mismatches:#?}");
}
