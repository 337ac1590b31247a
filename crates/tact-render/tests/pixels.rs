//! Frames of a known run checked as a person would look at them (issue 27, item 5): the early inattentive
//! user beside the tray task under mode (a), simulated here in MuJoCo, rendered offscreen at low
//! resolution. A frame is not blank; the head sphere covers the pixels where the head projects; the
//! stiffness ellipsoid's pixels are there at the tool; a video has the frames and the duration asked for.
//!
//! Each marker is found by what it changes: the frame drawn with it and without it (the same cycle) differ
//! only where it is.
use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

use mujoco_rs::prelude::*;
use tact_render::{Clip, FrameRenderer, RenderSettings, Role, RunInfo, RunLog, render_run};
use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact_sim::run::{ReferencePath, RunSettings, run};
use tact_sim::scenario::{Scenario, ScenarioPlan};
use tact_sim::{RobotSpec, TaskSetup};
use tact_skill::Task;

const W: usize = 320;
const H: usize = 240;

/// The tray task under mode (a), undisturbed, then with the early inattentive user on its path.
fn known_run() -> &'static RunLog {
    static RUN: OnceLock<RunLog> = OnceLock::new();
    RUN.get_or_init(|| {
        let spec = RobotSpec::wam();
        let setup = TaskSetup::synthetic_for(&spec, Task::Tray, 7, 1).unwrap();
        let mut c = build_controller(
            ControllerKind::Superposition,
            &setup,
            &ControllerOptions::default(),
        )
        .unwrap();
        let settings = RunSettings::default();
        let reference = run(
            &setup,
            c.as_mut(),
            &ScenarioPlan::undisturbed(setup.duration()),
            ReferencePath::default(),
            &settings,
        )
        .unwrap();
        let scenario = Scenario::preset("early-inattentive").unwrap();
        let plan = ScenarioPlan::new(
            scenario,
            setup.duration(),
            &reference.tool_path,
            setup.scene.timestep,
        );
        let disturbed = run(
            &setup,
            c.as_mut(),
            &plan,
            reference.as_reference(),
            &settings,
        )
        .unwrap();
        let info = RunInfo {
            task: Task::Tray,
            robot: spec.urdf.file().to_path_buf(),
            controller: "superposition".into(),
            barrier: false,
            scenario: "early-inattentive".into(),
            seed: 1,
            completion_time_s: disturbed.metrics.completion_time_s,
        };
        let path: Vec<[f64; 3]> = reference.tool_path.iter().map(|p| (*p).into()).collect();
        RunLog::from_result(info, &disturbed, &path)
    })
}

fn settings(hidden: &[Role]) -> RenderSettings {
    let mut s = RenderSettings::for_run(known_run());
    (s.width, s.height) = (W, H);
    s.hidden = hidden.iter().copied().collect();
    s
}

/// The pixels where two frames differ by more than 30 in some channel.
fn changed(a: &[u8], b: &[u8]) -> Vec<(usize, usize)> {
    (0..W * H)
        .filter(|&i| (0..3).any(|c| a[3 * i + c].abs_diff(b[3 * i + c]) > 30))
        .map(|i| (i % W, i / W))
        .collect()
}

fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("render_{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_camera_frame_is_mujocos() {
    let model = MjModel::from_xml_string("<mujoco><worldbody/></mujoco>").unwrap();
    let data = model.make_data();
    let spec = tact_render::CameraSpec::for_task(Task::Ironing);
    let cam = spec.mjv_camera();
    let theirs = cam.frame(&data);
    let ours = spec.frame();
    for (a, b) in [
        (ours.0, theirs.0),
        (ours.1, theirs.1),
        (ours.2, theirs.2),
        (ours.3, theirs.3),
    ] {
        for i in 0..3 {
            assert!(
                (a[i] - b[i]).abs() < 1e-9,
                "ours {ours:?}, MuJoCo's {theirs:?}"
            );
        }
    }
}

#[test]
fn a_frame_is_not_blank_and_shows_the_head_where_it_projects() {
    let run = known_run();
    // The closest approach: the user stands beside the path, the robot passes.
    let k = run.index_at(run.closest_approach_time());
    let sample = run.samples[k].clone();
    assert!(
        sample.distance < 0.4,
        "the user comes near: d = {}",
        sample.distance
    );
    let mut r = FrameRenderer::new(run, settings(&[Role::BelievedHead])).unwrap();
    let frame = r.render(run, k).unwrap().to_vec();
    // Not blank: most pixels differ from the top-left corner's (the background), and the image has
    // contrast.
    let bg = &frame[..3];
    let differs = (0..W * H)
        .filter(|&i| (0..3).any(|c| frame[3 * i + c].abs_diff(bg[c]) > 20))
        .count();
    assert!(
        differs > W * H / 5,
        "{differs} of {} pixels differ from the background",
        W * H
    );
    let mean = frame.iter().map(|&v| v as f64).sum::<f64>() / frame.len() as f64;
    let sd = (frame
        .iter()
        .map(|&v| (v as f64 - mean).powi(2))
        .sum::<f64>()
        / frame.len() as f64)
        .sqrt();
    assert!(
        sd > 20.0,
        "contrast: the standard deviation of the pixel values is {sd:.1}"
    );

    // The same cycle with the head (sphere and gaze) taken far away.
    let mut away = sample.clone();
    away.head = [-40.0, 0.0, -40.0];
    let without = r.render_sample(run, k, &away).unwrap().to_vec();
    let diff = changed(&frame, &without);
    let fovy = r.fovy();
    let spec = r.settings().camera;
    let [cx, cy] = spec
        .project(sample.head, W, H, fovy)
        .expect("the head is in front of the camera");
    let (pos, _, _, _) = spec.frame();
    let depth = ((0..3)
        .map(|i| (sample.head[i] - pos[i]).powi(2))
        .sum::<f64>())
    .sqrt();
    let radius_px = 0.5 * H as f64 / (0.5 * fovy.to_radians()).tan() * 0.1 / depth;
    assert!(
        radius_px > 4.0,
        "the head is {radius_px:.1} px across at {W}x{H}"
    );
    assert!(
        (0.0..W as f64).contains(&cx) && (0.0..H as f64).contains(&cy),
        "head at ({cx:.0}, {cy:.0})"
    );
    // Nearly every pixel within 0.7 of the head's projected radius changed...
    let inner: Vec<(usize, usize)> = (0..W)
        .flat_map(|x| (0..H).map(move |y| (x, y)))
        .filter(|&(x, y)| (x as f64 + 0.5 - cx).hypot(y as f64 + 0.5 - cy) < 0.7 * radius_px)
        .collect();
    let hit = inner.iter().filter(|p| diff.contains(p)).count();
    assert!(
        hit as f64 >= 0.9 * inner.len() as f64,
        "{hit} of {} pixels inside the head's projection changed",
        inner.len()
    );
    // ...and what changed beyond it is no more than the gaze's thin capsule (0.35 m long, 16 mm wide)
    // can cover.
    let outside = diff
        .iter()
        .filter(|&&(x, y)| (x as f64 + 0.5 - cx).hypot(y as f64 + 0.5 - cy) > radius_px + 2.0)
        .count();
    let gaze_px = (radius_px / 0.1 * 0.35) * (radius_px / 0.1 * 0.016 + 4.0);
    assert!(
        (outside as f64) <= gaze_px,
        "{outside} pixels changed beyond the head's projection (the gaze covers at most {gaze_px:.0})"
    );
    // The head's colour (skin, 0.9 0.75 0.6 translucent): red over blue at the centre.
    let i = 3 * (cy as usize * W + cx as usize);
    assert!(
        frame[i] > frame[i + 2],
        "head centre pixel {:?}",
        &frame[i..i + 3]
    );
}

#[test]
fn the_stiffness_ellipsoid_is_drawn_at_the_tool_and_changes_with_the_phase() {
    let run = known_run();
    let k = run.samples.len() / 3;
    let mut with = FrameRenderer::new(run, settings(&[Role::BelievedHead])).unwrap();
    let a = with.render(run, k).unwrap().to_vec();
    let mut without =
        FrameRenderer::new(run, settings(&[Role::BelievedHead, Role::Stiffness])).unwrap();
    let b = without.render(run, k).unwrap().to_vec();
    let diff = changed(&a, &b);
    assert!(
        diff.len() > 30,
        "the ellipsoid changed {} pixels",
        diff.len()
    );
    let spec = with.settings().camera;
    let [tx, ty] = spec
        .project(run.samples[k].tool, W, H, with.fovy())
        .unwrap();
    let (mx, my) = diff.iter().fold((0.0, 0.0), |(sx, sy), &(x, y)| {
        (sx + x as f64, sy + y as f64)
    });
    let (mx, my) = (mx / diff.len() as f64, my / diff.len() as f64);
    assert!(
        (mx - tx).hypot(my - ty) < 12.0,
        "ellipsoid centred at ({mx:.0}, {my:.0}), tool at ({tx:.0}, {ty:.0})"
    );
    // Purple (0.6 0.2 0.85, translucent): more blue than green where it is.
    let (g, bl) = diff.iter().fold((0u64, 0u64), |(g, bl), &(x, y)| {
        let i = 3 * (y * W + x);
        (g + a[i + 1] as u64, bl + a[i + 2] as u64)
    });
    assert!(bl > g, "the ellipsoid's pixels: blue {bl}, green {g}");
    // K̂(t) is not constant along the task: the ellipsoid's axes differ between a third and two thirds.
    let least = tact_render::markers::least_stiffness(run);
    let axes = |k: usize| {
        tact_render::markers::markers(run, k, &run.samples[k], least, &Default::default())
            .into_iter()
            .find_map(|m| match m.shape {
                tact_render::markers::Shape::Ellipsoid { semi_axes, .. } => Some(semi_axes),
                _ => None,
            })
            .expect("an ellipsoid")
    };
    let (s1, s2) = (axes(k), axes(2 * k));
    let volume = |s: [f64; 3]| s[0] * s[1] * s[2];
    assert!(
        (volume(s1) / volume(s2) - 1.0).abs() > 0.05,
        "semi-axes {s1:?} at t = {:.2} s and {s2:?} at t = {:.2} s",
        run.samples[k].t,
        run.samples[2 * k].t
    );
}

fn ffprobe(path: &std::path::Path) -> serde_json::Value {
    let o = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,width,height:format=duration",
            "-of",
            "json",
        ])
        .arg(path)
        .output()
        .expect("ffprobe runs (scripts/ensure-render installs it)");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn a_video_has_the_frames_and_the_duration_asked_for() {
    let run = known_run();
    let dir = out_dir("video");
    let clip = Clip {
        fps: 10.0,
        from: Some(0.5),
        to: Some(1.5),
        at: None,
    };
    // 0.5 s to 1.5 s at 10 fps, both ends included: 11 frames, 1.1 s.
    assert_eq!(clip.frame_times(run).unwrap().len(), 11);
    let (w, h) = (160, 120);
    for name in ["clip.mp4", "clip.gif"] {
        let mut s = settings(&[]);
        (s.width, s.height) = (w, h);
        let path = dir.join(name);
        let done = render_run(run, &path, s, &clip, &mut |_, _| {}).unwrap();
        assert_eq!(done.frames, 11);
        let p = ffprobe(&path);
        let stream = &p["streams"][0];
        assert_eq!(stream["width"], w, "{name}: {p}");
        assert_eq!(stream["height"], h, "{name}: {p}");
        let frames: u64 = stream["nb_read_frames"].as_str().unwrap().parse().unwrap();
        assert_eq!(frames, 11, "{name}: {p}");
        let duration: f64 = p["format"]["duration"].as_str().unwrap().parse().unwrap();
        assert!((duration - 1.1).abs() < 0.02, "{name}: {duration} s");
    }
}
