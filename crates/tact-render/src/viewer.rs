//! The interactive view: a run played in MuJoCo's own viewer (mujoco-rs' `MjViewer`, a window with
//! MuJoCo's mouse camera, opening on the run's camera), posed cycle by cycle in real time with the markers of [`crate::markers`].
use std::time::{Duration, Instant};

use mujoco_rs::prelude::*;
use mujoco_rs::viewer::MjViewer;

use crate::error::RenderError;
use crate::frame::{USER_GEOMS, add_floor, add_marker, brighten, default_camera, run_model};
use crate::markers::{Marker, Role, Shape, hud_line, least_stiffness, markers};
use crate::{Clip, RenderSettings, RunLog, display};

/// The viewer's window as mujoco-rs opens it (1280 × 720).
const WINDOW_ASPECT: f64 = 1280.0 / 720.0;

/// How the view ends.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ViewOptions {
    /// Close the window when the playback ends (otherwise it stays on the last cycle until closed).
    pub close_at_end: bool,
}

/// Plays `run` in MuJoCo's viewer at `clip.fps` in real time, with the markers (the heads-up line as a
/// label above the table). Returns the frames shown. Fails with [`RenderError::NoDisplay`] where there
/// is no display, or where the window cannot be opened.
pub fn view_interactive(
    run: &RunLog,
    settings: &RenderSettings,
    clip: &Clip,
    options: ViewOptions,
) -> Result<usize, RenderError> {
    display()?;
    let times = clip.frame_times(run)?;
    let (mut model, head_mocap, dofs) = run_model(run)?;
    brighten(&mut model);
    default_camera(&mut model, &settings.camera);
    let mut data = MjData::new(&model);
    // winit and glutin panic on some failures to find a display configuration: a panic is a failure to
    // open the window, not a crash.
    let launched = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        MjViewer::launch_passive(&model, USER_GEOMS)
    }));
    let mut viewer = match launched {
        Ok(Ok(v)) => v,
        Ok(Err(e)) => return Err(RenderError::NoDisplay(format!("MuJoCo's viewer: {e}"))),
        Err(_) => {
            return Err(RenderError::NoDisplay(
                "MuJoCo's viewer could not open a window".into(),
            ));
        }
    };
    let least_kappa = least_stiffness(run);
    let fovy = model.vis().global.fovy as f64;
    let started = Instant::now();
    let t0 = times.first().copied().unwrap_or(0.0);
    let mut shown = 0;
    let mut index = 0;
    for &t in &times {
        if !viewer.running() {
            break;
        }
        index = run.index_at(t);
        pose(&mut data, run, index, dofs, head_mocap);
        draw(&mut viewer, run, index, least_kappa, settings, fovy)?;
        viewer.sync_data(&mut data);
        viewer
            .render()
            .map_err(|e| RenderError::Render(format!("MuJoCo's viewer: {e}")))?;
        shown += 1;
        let due = started + Duration::from_secs_f64((t - t0).max(0.0));
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    // The last cycle stays until the window is closed (the viewer's camera still moves).
    while !options.close_at_end && viewer.running() {
        pose(&mut data, run, index, dofs, head_mocap);
        viewer.sync_data(&mut data);
        viewer
            .render()
            .map_err(|e| RenderError::Render(format!("MuJoCo's viewer: {e}")))?;
        std::thread::sleep(Duration::from_millis(16));
    }
    Ok(shown)
}

/// The robot's joints and the head of cycle `index`.
fn pose(data: &mut MjData<&MjModel>, run: &RunLog, index: usize, dofs: usize, head_mocap: usize) {
    let sample = &run.samples[index.min(run.samples.len() - 1)];
    data.qpos_mut()[..dofs].copy_from_slice(&sample.q[..dofs]);
    data.qvel_mut().fill(0.0);
    data.mocap_pos_mut()[head_mocap] = sample.head;
    let hq = sample.head_orientation;
    let norm = hq.iter().map(|v| v * v).sum::<f64>().sqrt();
    data.mocap_quat_mut()[head_mocap] = if norm > 0.0 && norm.is_finite() {
        hq.map(|v| v / norm)
    } else {
        [1.0, 0.0, 0.0, 0.0]
    };
    data.forward();
}

/// The markers of cycle `index` into the viewer's user scene.
fn draw(
    viewer: &mut MjViewer,
    run: &RunLog,
    index: usize,
    least_kappa: f64,
    settings: &RenderSettings,
    fovy: f64,
) -> Result<(), RenderError> {
    let sample = &run.samples[index.min(run.samples.len() - 1)];
    // The heads-up line at the top of the window as it opens (right of MuJoCo's help overlay); it
    // stays in place in the world when the user moves the camera.
    let hud_at = settings
        .camera
        .point_in_image(-0.35, 0.88, fovy, WINDOW_ASPECT);
    let mut list = markers(run, index, sample, least_kappa, &settings.markers);
    list.retain(|m| !settings.hidden.contains(&m.role));
    if !settings.hidden.contains(&Role::Hud) {
        list.push(Marker {
            role: Role::Hud,
            shape: Shape::Label {
                at: hud_at,
                text: hud_line(sample),
            },
            rgba: [1.0, 1.0, 1.0, 1.0],
        });
    }
    viewer
        .with_state_lock(|mut state| {
            let scene = state.user_scene_mut();
            scene.clear_geom();
            add_floor(scene);
            for m in list.iter().take(USER_GEOMS - 1) {
                add_marker(scene, m)?;
            }
            Ok(())
        })
        .map_err(|_| RenderError::Render("MuJoCo's viewer: its state lock is poisoned".into()))?
}
