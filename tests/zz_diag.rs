// Scratch diagnostics (not committed).
use std::sync::Arc;

use tact::control::{Controller, Prioritized, PrioritizedParams, ProtectiveParams, TableTop};
use tact::qp::Resolution;
use tact::sim::controllers::{scene_table, task_params};
use tact::sim::run::{RunResult, RunSettings, TaskSetup};
use tact::skill::Task;
use tact::study::{Disturbance, Reference, run_paired};

fn mode_b(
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
    p.qp.resolution = resolution;
    p.qp.solver.time_limit = f64::INFINITY;
    Prioritized::new(
        Arc::clone(&s.robot),
        Arc::clone(&s.skill),
        task_params(s),
        p,
    )
    .unwrap()
}

fn parse(text: String) -> Disturbance {
    Disturbance::from(
        tact::sim::scenario::ScenarioFile::parse(std::path::Path::new("x.toml"), text)
            .unwrap()
            .spec,
    )
}

fn states(r: &RunResult) -> Vec<f64> {
    let k = r
        .mode_fields
        .iter()
        .position(|f| *f == "protective_state")
        .unwrap();
    r.log.iter().map(|row| row.mode[k]).collect()
}

fn summary(tag: &str, r: &RunResult) {
    let m = &r.metrics;
    let st = states(r);
    let mut seq: Vec<(f64, f64)> = Vec::new();
    for (row, v) in r.log.iter().zip(&st) {
        if seq.last().map(|s| s.1) != Some(*v) {
            seq.push((row.t, *v));
        }
    }
    println!(
        "{tag}: fired {} closest {:.4} inside {} contact {} completed {:?} final {:.4} seq {:?}",
        m.protective_reactions,
        m.min_head_distance_m,
        m.cycles_inside_protective_distance,
        m.contact_while_approaching,
        m.completion_time_s,
        m.final_error_m,
        seq
    );
}

fn from_the_right(speed: f64) -> Disturbance {
    parse(format!(
        "times = \"phase\"\ngaze = \"along-walk\"\n[head.walk]\nat = 0.5\noffset = 0.0\nspeed = {speed}\nlength = 1.6\ndirection = [0.0, 1.0, 0.0]\n"
    ))
}

const WALK_IN_AND_STOP: &str = r#"
times = "seconds"
gaze = "along-walk"
[[head.waypoints]]
t = 0.0
position = [0.5, -1.2, 0.41]
[[head.waypoints]]
t = 0.9
position = [0.5, -0.12, 0.41]
[[head.waypoints]]
t = 2.5
position = [0.5, -0.12, 0.41]
[[head.waypoints]]
t = 3.1
position = [0.5, -1.2, 0.41]
"#;

fn setups(task: Task) -> Vec<(&'static str, TaskSetup)> {
    let s = tact_testkit::sim::wam_setup(task);
    let bare = s
        .clone()
        .with_payload(tact::robot::Payload::none())
        .unwrap();
    vec![("payload", s), ("bare", bare)]
}

#[test]
fn diag_walkin() {
    for (tag, s) in setups(Task::Tray) {
        let scene = s.build_scene().unwrap();
        for res in [Resolution::Strict, Resolution::Weighted] {
            let mut c = mode_b(&s, res, true, Some(scene_table(&s)));
            let pair = run_paired(
                &scene,
                &s,
                &mut c,
                &from_the_right(1.6),
                &RunSettings::default(),
            )
            .unwrap();
            let r = &pair.run().run;
            summary(&format!("walkin {tag} {res:?}"), r);
            let mut c = mode_b(&s, res, false, Some(scene_table(&s)));
            let pair = run_paired(
                &scene,
                &s,
                &mut c,
                &Disturbance::from(tact::sim::scenario::Scenario::None),
                &RunSettings::default(),
            )
            .unwrap();
            summary(&format!("undisturbed {tag} {res:?}"), &pair.run().run);
            {
                let refl = &pair.reference.result().log;
                let n = r.log.len();
                let start = n.saturating_sub(2300);
                for k in (start..n).step_by(50) {
                    let row = &r.log[k];
                    let j = refl
                        .iter()
                        .position(|x| x.phase_time >= row.phase_time)
                        .unwrap_or(refl.len() - 1);
                    let e: f64 = (0..3)
                        .map(|i| (row.tool[i] - refl[j].tool[i]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    let qd: Vec<f64> = (0..7)
                        .map(|i| (row.render.q[i] - r.log[k - 1].render.q[i]) / 0.001)
                        .collect();
                    println!(
                        "  {res:?} t {:.3} phase {:.3} risk {:.3} dist {:.3} err_to_ref {:.4} st {} head {:.3?} tool {:.3?} qd {:.2?}",
                        row.t,
                        row.phase_time,
                        row.risk,
                        row.distance,
                        e,
                        states(r)[k],
                        row.head,
                        row.tool,
                        qd
                    );
                }
                let last = &refl[refl.len() - 1];
                println!("  ref end t {:.3} phase {:.3}", last.t, last.phase_time);
            }
        }
    }
}

#[test]
fn diag_hold() {
    for (tag, s) in setups(Task::Tray) {
        let scene = s.build_scene().unwrap();
        let d = parse(WALK_IN_AND_STOP.to_string());
        let mut c = mode_b(&s, Resolution::Strict, true, Some(scene_table(&s)));
        let pair = run_paired(&scene, &s, &mut c, &d, &RunSettings::default()).unwrap();
        summary(&format!("hold {tag}"), &pair.run().run);
    }
}

#[test]
fn diag_table() {
    for (tag, s) in setups(Task::Ironing) {
        let scene = s.build_scene().unwrap();
        let settings = RunSettings::default();
        let mut alone = mode_b(&s, Resolution::Strict, false, Some(scene_table(&s)));
        let reference = Reference::run(&scene, &s, &mut alone, &settings).unwrap();
        let path = reference.path();
        let k = path.len() / 2;
        let (mid, t_mid) = (path[k], k as f64 * s.scene.timestep);
        let p = |dx: f64, dz: f64| format!("[{}, {}, {}]", mid.x + dx, mid.y, mid.z + dz);
        let length = (0.25f64.powi(2) + 0.55f64.powi(2)).sqrt();
        let t0 = t_mid - length;
        let text = format!(
            "times = \"seconds\"\ngaze = \"along-walk\"\n[[head.waypoints]]\nt = {t0}\nposition = {}\n[[head.waypoints]]\nt = {t_mid}\nposition = {}\n[[head.waypoints]]\nt = {}\nposition = {}\n[[head.waypoints]]\nt = {}\nposition = {}\n",
            p(0.3, 0.9),
            p(0.05, 0.35),
            t_mid + 1.0,
            p(0.05, 0.35),
            t_mid + 1.0 + length,
            p(0.3, 0.9)
        );
        let d = parse(text);
        let top = s.scene.table_centre[2];
        for (name, table) in [("known", Some(scene_table(&s))), ("unknown", None)] {
            let mut c = mode_b(&s, Resolution::Strict, true, table);
            let r = reference
                .disturbed(&scene, &s, &mut c, &d, &settings)
                .unwrap()
                .run;
            summary(&format!("table {tag} {name}"), &r);
            let st = states(&r);
            let first = st.iter().position(|v| *v != 0.0).unwrap_or(0);
            for k in (first.saturating_sub(300)..(first + 600).min(st.len())).step_by(20) {
                let row = &r.log[k];
                println!(
                    "  {name} t {:.3} st {} sole {:.5} dist {:.3} head {:.3?} xO {:.3?} tool {:.3?}",
                    row.t,
                    st[k],
                    row.tool[2] - top,
                    row.distance,
                    row.head,
                    row.closest_point,
                    row.tool
                );
            }
        }
    }
}

#[test]
fn diag_grid() {
    let s = tact_testkit::sim::wam_setup(Task::Tray);
    let scene = s.build_scene().unwrap();
    let settings = RunSettings::default();
    let mut alone = mode_b(&s, Resolution::Strict, false, Some(scene_table(&s)));
    let mut reacting = mode_b(&s, Resolution::Strict, true, Some(scene_table(&s)));
    let reference = Reference::run(&scene, &s, &mut alone, &settings).unwrap();
    let path = reference.path();
    let mid = path[path.len() / 2];
    let t_mid = (path.len() / 2) as f64 * s.scene.timestep;
    let speed = 1.6;
    let p = |o: [f64; 3]| format!("[{}, {}, {}]", mid[0] + o[0], mid[1] + o[1], mid[2] + o[2]);
    let (start, end) = ([0.9, 0.0, 0.0], [0.0, 0.0, 0.0]);
    let length = 0.9;
    let travel = length / speed;
    let t0 = (t_mid - travel).max(0.0);
    let text = format!(
        "times = \"seconds\"\ngaze = \"along-walk\"\n[[head.waypoints]]\nt = {t0}\nposition = {}\n[[head.waypoints]]\nt = {}\nposition = {}\n[[head.waypoints]]\nt = {}\nposition = {}\n[[head.waypoints]]\nt = {}\nposition = {}\n",
        p(start),
        t0 + travel,
        p(end),
        t0 + travel + 1.0,
        p(end),
        t0 + 2.0 * travel + 1.0,
        p(start)
    );
    let d = parse(text);
    let a = reference
        .disturbed(&scene, &s, &mut alone, &d, &settings)
        .unwrap()
        .run;
    let b = reference
        .disturbed(&scene, &s, &mut reacting, &d, &settings)
        .unwrap()
        .run;
    summary("alone", &a);
    summary("react", &b);
    let sa = states(&b);
    // true distance: min_head_distance is true head to geometry; log distance is the controller's?
    let n = a.log.len().min(b.log.len());
    for k in (0..n).step_by(20) {
        let (ra, rb) = (&a.log[k], &b.log[k]);
        if ra.distance < 0.4 || rb.distance < 0.4 {
            println!(
                "  t {:.3} st {} dist alone {:.4} react {:.4} head {:.3?} xO_a {:.3?} xO_b {:.3?}",
                ra.t, sa[k], ra.distance, rb.distance, ra.head, ra.closest_point, rb.closest_point
            );
        }
    }
}

#[test]
fn diag_panda_reach() {
    use tact::sim::scenario::{Approach, ApproachLine, GazeSpec, Head, ScenarioSpec, Times};
    let s = tact_testkit::sim::setup_for(&tact::sim::RobotSpec::panda(), Task::Tray, 1);
    let scene = s.build_scene().unwrap();
    let settings = RunSettings::default();
    let mut alone = mode_b(&s, Resolution::Strict, false, Some(scene_table(&s)));
    let mut reacting = mode_b(&s, Resolution::Strict, true, Some(scene_table(&s)));
    let reference = Reference::run(&scene, &s, &mut alone, &settings).unwrap();
    let d = Disturbance::from(ScenarioSpec {
        times: Times::Phase,
        head: Head::Approach(Approach {
            at: 0.5,
            offset: 0.0,
            speed: 1.6,
            start: 1.2,
            beyond: 0.0,
            along: ApproachLine::TowardRobot,
        }),
        gaze: Some(GazeSpec::AlongWalk),
        ..ScenarioSpec::default()
    });
    let a = reference
        .disturbed(&scene, &s, &mut alone, &d, &settings)
        .unwrap()
        .run;
    let b = reference
        .disturbed(&scene, &s, &mut reacting, &d, &settings)
        .unwrap()
        .run;
    summary("alone", &a);
    summary("react", &b);
    let st = states(&b);
    let mut mn = (f64::INFINITY, 0.0);
    for (k, row) in b.log.iter().enumerate() {
        if row.distance < mn.0 {
            mn = (row.distance, row.t);
        }
        let _ = k;
    }
    println!("min log dist react {:?}", mn);
    for k in (0..b.log.len()).step_by(25) {
        let row = &b.log[k];
        if row.t > 1.0 && row.t < 6.0 {
            println!(
                "  t {:.3} st {} dist {:.4} phase {:.3} risk {:.3}",
                row.t, st[k], row.distance, row.phase_time, row.risk
            );
        }
    }
}

#[test]
fn diag_hold2() {
    let s = tact_testkit::sim::wam_setup(Task::Tray);
    let scene = s.build_scene().unwrap();
    let settings = RunSettings::default();
    let mut alone = mode_b(&s, Resolution::Strict, false, Some(scene_table(&s)));
    let reference = Reference::run(&scene, &s, &mut alone, &settings).unwrap();
    let path = reference.path();
    let stand = nalgebra::Vector3::new(0.5, -0.12, 0.41);
    let (k, _) = path
        .iter()
        .enumerate()
        .map(|(k, p)| (k, (p - stand).norm()))
        .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
    let t_pass = k as f64 * s.scene.timestep;
    println!(
        "path nearest the standing point at t {t_pass:.3} ({:?})",
        path[k]
    );
    for shift in [0.0, t_pass - 0.9, t_pass - 0.9 - 0.2, t_pass - 0.9 + 0.2] {
        let text = format!(
            "times = \"seconds\"\ngaze = \"along-walk\"\n[[head.waypoints]]\nt = {}\nposition = [0.5, -1.2, 0.41]\n[[head.waypoints]]\nt = {}\nposition = [0.5, -0.12, 0.41]\n[[head.waypoints]]\nt = {}\nposition = [0.5, -0.12, 0.41]\n[[head.waypoints]]\nt = {}\nposition = [0.5, -1.2, 0.41]\n",
            shift,
            0.9 + shift,
            2.5 + shift,
            3.1 + shift
        );
        let d = parse(text);
        let mut c = mode_b(&s, Resolution::Strict, true, Some(scene_table(&s)));
        let r = reference
            .disturbed(&scene, &s, &mut c, &d, &settings)
            .unwrap()
            .run;
        summary(&format!("hold shift {shift:.3}"), &r);
    }
}

#[test]
fn diag_table2() {
    let s = tact_testkit::sim::wam_setup(Task::Ironing);
    let scene = s.build_scene().unwrap();
    let settings = RunSettings::default();
    let mut alone = mode_b(&s, Resolution::Strict, false, Some(scene_table(&s)));
    let reference = Reference::run(&scene, &s, &mut alone, &settings).unwrap();
    let path = reference.path();
    let k = path.len() / 2;
    let (mid, t_mid) = (path[k], k as f64 * s.scene.timestep);
    let top = s.scene.table_centre[2];
    println!("mid {:?} top {top}", mid);
    for (dx, dz) in [(0.12, 0.12), (0.15, 0.10), (0.10, 0.15)] {
        let p = |dx: f64, dz: f64| format!("[{}, {}, {}]", mid.x + dx, mid.y, mid.z + dz);
        let length = 0.8;
        let t0 = t_mid - length;
        let text = format!(
            "times = \"seconds\"\ngaze = \"along-walk\"\n[[head.waypoints]]\nt = {t0}\nposition = {}\n[[head.waypoints]]\nt = {t_mid}\nposition = {}\n[[head.waypoints]]\nt = {}\nposition = {}\n[[head.waypoints]]\nt = {}\nposition = {}\n",
            p(dx, dz + 0.8),
            p(dx, dz),
            t_mid + 1.0,
            p(dx, dz),
            t_mid + 1.0 + length,
            p(dx, dz + 0.8)
        );
        let d = parse(text);
        for (name, table) in [("known", Some(scene_table(&s))), ("unknown", None)] {
            let mut c = mode_b(&s, Resolution::Strict, true, table);
            let r = reference
                .disturbed(&scene, &s, &mut c, &d, &settings)
                .unwrap()
                .run;
            let st = states(&r);
            let lowest = r
                .log
                .iter()
                .zip(&st)
                .filter(|(_, s)| **s != 0.0)
                .map(|(row, _)| row.tool[2] - top)
                .fold(f64::INFINITY, f64::min);
            let first = st.iter().position(|v| *v != 0.0);
            let info = first.map(|f| {
                let row = &r.log[f];
                let n: Vec<f64> = (0..3).map(|i| row.closest_point[i] - row.head[i]).collect();
                let off: f64 = (0..3)
                    .map(|i| (row.closest_point[i] - row.tool[i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                format!(
                    "at fire: xO-tool {off:.3} n {:.3?} sole {:.5}",
                    n,
                    row.tool[2] - top
                )
            });
            println!(
                "dx {dx} dz {dz} {name}: fired {} lowest {lowest:.6} closest {:.3} {:?}",
                r.metrics.protective_reactions, r.metrics.min_head_distance_m, info
            );
        }
    }
}
