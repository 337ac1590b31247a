use std::sync::Arc;
use tact::sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact::sim::run::{RunSettings, TaskSetup, run};
use tact::sim::scenario::{Gaze, Scenario, ScenarioPlan};
use tact::skill::Task;

fn dev(s: &TaskSetup, kind: ControllerKind, sc: Scenario, reference: Option<&[nalgebra::Vector3<f64>]>) -> (f64, f64, Vec<nalgebra::Vector3<f64>>, u64) {
    let mut c = build_controller(kind, s, &ControllerOptions::default()).unwrap();
    let plan = ScenarioPlan::new(sc, s.duration(), reference.unwrap_or(&[]));
    let r = run(s, c.as_mut(), &plan, reference, &RunSettings::default()).unwrap();
    (r.metrics.max_deviation_m, r.metrics.final_error_m, r.tool_path, r.metrics.fallbacks)
}

#[test]
fn probe() {
    let robot = Arc::new(tact::robot::wam::model().unwrap());
    let jobs: Vec<(u64, ControllerKind)> = [1u64, 2, 3, 4, 5].iter().flat_map(|&s| [ControllerKind::Superposition, ControllerKind::QpStrict].map(|k| (s, k))).collect();
    let out = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|sc| {
        for chunk in jobs.chunks(5) {
            let robot = Arc::clone(&robot);
            let out = &out;
            sc.spawn(move || {
                for &(seed, kind) in chunk {
                    let s = TaskSetup::synthetic(Arc::clone(&robot), Task::Tray, 7, seed).unwrap();
                    let (_, _, path, _) = dev(&s, kind, Scenario::None, None);
                    for offset in [0.2, 0.3, 0.4] {
                        let mut line = format!("seed {seed} {:13} off {offset}:", kind.name());
                        let mut e = vec![]; let mut l = vec![]; let mut fbs = 0;
                        for at in [0.15, 0.25, 0.35] {
                            let (d, _, _, fb) = dev(&s, kind, Scenario::Intrude { head_at: at, head_offset: offset, gaze: Gaze::Away }, Some(&path));
                            e.push(d); fbs += fb;
                        }
                        for at in [0.7, 0.8, 0.9] {
                            let (d, fe, _, fb) = dev(&s, kind, Scenario::Intrude { head_at: at, head_offset: offset, gaze: Gaze::Away }, Some(&path));
                            l.push((d, fe)); fbs += fb;
                        }
                        for x in &e { line += &format!(" e{:.0}", x * 1e3); }
                        for x in &l { line += &format!(" l{:.0}/{:.0}", x.0 * 1e3, x.1 * 1e3); }
                        let emin = e.iter().cloned().fold(f64::INFINITY, f64::min);
                        let lmax = l.iter().map(|x| x.0).fold(0.0, f64::max);
                        line += &format!("  worst {:.2} fb {fbs}", emin / lmax);
                        out.lock().unwrap().push(line);
                    }
                }
            });
        }
    });
    let mut v = out.into_inner().unwrap(); v.sort();
    for l in v { println!("{l}"); }
}
