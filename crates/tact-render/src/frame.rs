//! The offscreen renderer: the simulated scene itself (tact-sim's [`build_scene`], so the frame shows what
//! was simulated), posed from a cycle of the log, with the [`crate::markers`] added, drawn by MuJoCo's
//! renderer into an EGL context (Mesa's software device where there is no GPU).
use std::collections::HashSet;
use std::path::Path;
use std::rc::Rc;

use mujoco_rs::prelude::*;
use mujoco_rs::renderer::MjRenderer;
use tact_sim::RobotSpec;
use tact_sim::scene::{SceneSpec, TaskObject, build_scene};

use crate::camera::CameraSpec;
use crate::error::RenderError;
use crate::markers::{Marker, MarkerSettings, Role, Shape, hud_line, least_stiffness, markers};
use crate::run_dir::{RunLog, Sample};

/// The user geoms a frame may add: both paths, the forces, the heads, the barrier, the ellipsoid and the
/// floor.
pub(crate) const USER_GEOMS: usize = 400;

/// How to render.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderSettings {
    pub width: usize,
    pub height: usize,
    pub camera: CameraSpec,
    pub markers: MarkerSettings,
    /// The markers left out.
    pub hidden: HashSet<Role>,
}

impl RenderSettings {
    /// 640 × 480, the task's camera, every marker.
    pub fn for_run(run: &RunLog) -> Self {
        Self {
            width: 640,
            height: 480,
            camera: CameraSpec::for_task(run.info.task),
            markers: MarkerSettings::default(),
            hidden: HashSet::new(),
        }
    }
}

/// The robot of a run's `robot` field: the WAM or the Panda when it names their URDF (`models/wam7.urdf`,
/// as a run of a shipped robot records it, or a file of that name holding the shipped text), else that
/// URDF.
pub fn robot_spec(urdf: &Path) -> Result<RobotSpec, RenderError> {
    let shipped = match std::fs::read_to_string(urdf) {
        Ok(text) => RobotSpec::by_urdf_text(&text),
        Err(_) => RobotSpec::NAMES
            .iter()
            .filter_map(|name| RobotSpec::by_name(name))
            .find(|spec| {
                let file = spec.urdf.file();
                urdf == file || urdf.file_name() == file.file_name()
            }),
    };
    match shipped {
        Some(spec) => Ok(spec),
        None => Ok(RobotSpec::from_urdf(urdf)?),
    }
}

/// The scene of `run` (its robot, task object, table and head) as a MuJoCo model, with the head's mocap
/// index and the robot's dofs; a log whose joint count is not the robot's is refused.
pub(crate) fn run_model(run: &RunLog) -> Result<(MjModel, usize, usize), RenderError> {
    let spec = robot_spec(&run.info.robot)?;
    let robot = spec.load()?;
    let dofs = robot.dof_count();
    if let Some(s) = run.samples.iter().find(|s| s.q.len() != dofs) {
        return Err(RenderError::Render(format!(
            "the log's cycle at t = {} has {} joint positions, the robot {} has {dofs} dofs",
            s.t,
            s.q.len(),
            spec.urdf.file().display()
        )));
    }
    let scene_spec = SceneSpec::for_object(&spec, TaskObject::for_task(run.info.task));
    let scene = build_scene(&robot, &scene_spec)?;
    Ok((scene.model, scene.head_mocap, dofs))
}

/// The scene has no light of its own: a brighter headlight than MuJoCo's default (ambient 0.1,
/// diffuse 0.4), the same offscreen and in the viewer.
pub(crate) fn brighten(model: &mut MjModel) {
    // SAFETY: plain visual settings, written before any data or context is made from the model.
    unsafe {
        let light = &mut model.ffi_mut().vis.headlight;
        light.ambient = [0.35; 3];
        light.diffuse = [0.65; 3];
        light.specular = [0.2; 3];
    }
}

/// Makes `camera` the model's default free camera (what `mjv_defaultFreeCamera` computes from
/// `stat.center`, `1.5 · stat.extent` and `vis.global`'s azimuth and elevation), so that a viewer
/// that starts from the default, as MuJoCo's own does, opens on the run's camera.
pub(crate) fn default_camera(model: &mut MjModel, camera: &CameraSpec) {
    // SAFETY: plain statistics and visual settings, written before any data or context is made.
    unsafe {
        let m = model.ffi_mut();
        m.stat.center = camera.lookat;
        m.stat.extent = camera.distance / 1.5;
        m.vis.global.azimuth = camera.azimuth as f32;
        m.vis.global.elevation = camera.elevation as f32;
    }
}

/// Draws the frames of one run.
pub struct FrameRenderer {
    model: Rc<MjModel>,
    data: MjData<Rc<MjModel>>,
    renderer: MjRenderer,
    dofs: usize,
    head_mocap: usize,
    least_kappa: f64,
    settings: RenderSettings,
    rgb: Vec<u8>,
}

impl FrameRenderer {
    /// The scene of `run` (its robot, task object, table and head) and an offscreen context of
    /// `settings.width` × `settings.height`.
    pub fn new(run: &RunLog, settings: RenderSettings) -> Result<Self, RenderError> {
        if settings.width == 0
            || settings.height == 0
            || settings.width % 2 == 1
            || settings.height % 2 == 1
        {
            return Err(RenderError::Usage(format!(
                "--size {}x{}: width and height must be even and > 0 (videos are encoded as yuv420p)",
                settings.width, settings.height
            )));
        }
        let (mut model, head_mocap, dofs) = run_model(run)?;
        // SAFETY: only the offscreen buffer's size is written, before any data or context exists.
        unsafe {
            let global = &mut model.ffi_mut().vis.global;
            global.offwidth = global.offwidth.max(settings.width as i32);
            global.offheight = global.offheight.max(settings.height as i32);
        }
        brighten(&mut model);
        let model = Rc::new(model);
        let data = MjData::new(model.clone());
        let camera = settings.camera.mjv_camera();
        let renderer = MjRenderer::builder()
            .width(settings.width as u32)
            .height(settings.height as u32)
            .num_visual_user_geom(USER_GEOMS as u32)
            // MuJoCo's font has a fixed size in pixels: half of it keeps the heads-up line inside a
            // small image.
            .font_scale(if settings.width < 560 {
                MjtFontScale::mjFONTSCALE_50
            } else {
                MjtFontScale::mjFONTSCALE_100
            })
            .camera(camera)
            .build(&model)
            .map_err(|e| {
                use std::error::Error;
                let detail = e.source().map_or(e.to_string(), |s| s.to_string());
                RenderError::NoGl(detail)
            })?;
        let rgb = vec![0; settings.width * settings.height * 3];
        Ok(Self {
            least_kappa: least_stiffness(run),
            model,
            data,
            renderer,
            dofs,
            head_mocap,
            settings,
            rgb,
        })
    }

    /// The settings it renders with.
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// The vertical field of view of the camera \[degrees\].
    pub fn fovy(&self) -> f64 {
        self.model.vis().global.fovy as f64
    }

    /// Cycle `index` of `run` as an RGB image, rows from the top ([`FrameRenderer::render_sample`] with
    /// the cycle itself).
    pub fn render(&mut self, run: &RunLog, index: usize) -> Result<&[u8], RenderError> {
        let sample = run.samples[index.min(run.samples.len() - 1)].clone();
        self.render_sample(run, index, &sample)
    }

    /// Cycle `index` of `run` with `sample` as its state (the robot's pose, the head's and the markers'):
    /// an RGB image of width × height, rows from the top.
    pub fn render_sample(
        &mut self,
        run: &RunLog,
        index: usize,
        sample: &Sample,
    ) -> Result<&[u8], RenderError> {
        let n = self.dofs;
        self.data.qpos_mut()[..n].copy_from_slice(&sample.q[..n]);
        self.data.qvel_mut().fill(0.0);
        self.data.mocap_pos_mut()[self.head_mocap] = sample.head;
        let hq = sample.head_orientation;
        let norm = hq.iter().map(|v| v * v).sum::<f64>().sqrt();
        self.data.mocap_quat_mut()[self.head_mocap] = if norm > 0.0 && norm.is_finite() {
            hq.map(|v| v / norm)
        } else {
            [1.0, 0.0, 0.0, 0.0]
        };
        self.data.forward();
        let err = |e: mujoco_rs::renderer::RendererError| RenderError::Render(e.to_string());
        self.renderer.sync_data(&mut self.data).map_err(err)?;
        let mut list = markers(run, index, sample, self.least_kappa, &self.settings.markers);
        list.retain(|m| !self.settings.hidden.contains(&m.role));
        if !self.settings.hidden.contains(&Role::Hud) {
            list.push(self.hud(sample));
        }
        let scene = self.renderer.user_scene_mut();
        scene.clear_geom();
        add_floor(scene);
        for m in list.iter().take(USER_GEOMS - 1) {
            add_marker(scene, m)?;
        }
        self.renderer.render().map_err(err)?;
        let rgb = self
            .renderer
            .rgb_flat()
            .ok_or_else(|| RenderError::Render("the renderer has no RGB buffer".into()))?;
        self.rgb.copy_from_slice(rgb);
        Ok(&self.rgb)
    }

    /// The heads-up line, as a label near the image's top left corner: a point 1 m in front of the camera.
    fn hud(&self, sample: &Sample) -> Marker {
        let aspect = self.settings.width as f64 / self.settings.height as f64;
        let at = self
            .settings
            .camera
            .point_in_image(-0.97, 0.9, self.fovy(), aspect);
        Marker {
            role: Role::Hud,
            shape: Shape::Label {
                at,
                text: hud_line(sample),
            },
            rgba: [1.0, 1.0, 1.0, 1.0],
        }
    }
}

/// A grey floor under the robot's base (decoration: the simulation has none).
pub(crate) fn add_floor(scene: &mut MjvScene) {
    // SAFETY: a plane of the scene's own kind, no model ids.
    unsafe {
        scene.create_geom(
            MjtGeom::mjGEOM_PLANE,
            Some([3.0, 3.0, 0.1]),
            Some([0.5, 0.0, -0.001]),
            None,
            Some([0.62, 0.64, 0.66, 1.0]),
        );
    }
}

pub(crate) fn add_marker(scene: &mut MjvScene, m: &Marker) -> Result<(), RenderError> {
    let full = |e| RenderError::Render(format!("too many markers: {e}"));
    // SAFETY (each create): decoration geoms, which index no model array.
    match &m.shape {
        Shape::Sphere { center, radius } => {
            unsafe {
                scene.try_create_geom(
                    MjtGeom::mjGEOM_SPHERE,
                    Some([*radius; 3]),
                    Some(*center),
                    None,
                    Some(m.rgba),
                )
            }
            .map_err(full)?;
        }
        Shape::Ellipsoid {
            center,
            semi_axes,
            axes,
        } => {
            // MuJoCo's mat is row-major, its columns the geom's axes.
            let mut mat = [0.0; 9];
            for r in 0..3 {
                for c in 0..3 {
                    mat[3 * r + c] = axes[(r, c)];
                }
            }
            unsafe {
                scene.try_create_geom(
                    MjtGeom::mjGEOM_ELLIPSOID,
                    Some(*semi_axes),
                    Some(*center),
                    Some(mat),
                    Some(m.rgba),
                )
            }
            .map_err(full)?;
        }
        Shape::Arrow { from, to, radius } => {
            let g = unsafe {
                scene.try_create_geom(MjtGeom::mjGEOM_ARROW, None, None, None, Some(m.rgba))
            }
            .map_err(full)?;
            g.connect(*radius, *from, *to);
        }
        Shape::Capsule { from, to, radius } => {
            let g = unsafe {
                scene.try_create_geom(MjtGeom::mjGEOM_CAPSULE, None, None, None, Some(m.rgba))
            }
            .map_err(full)?;
            g.connect(*radius, *from, *to);
        }
        Shape::Line { from, to, width } => {
            let g = unsafe {
                scene.try_create_geom(MjtGeom::mjGEOM_LINE, None, None, None, Some(m.rgba))
            }
            .map_err(full)?;
            g.connect(*width, *from, *to);
        }
        Shape::Label { at, text } => {
            let g = unsafe {
                scene.try_create_geom(
                    MjtGeom::mjGEOM_LABEL,
                    Some([0.01; 3]),
                    Some(*at),
                    None,
                    Some(m.rgba),
                )
            }
            .map_err(full)?;
            let ascii: String = text.chars().filter(char::is_ascii).take(99).collect();
            g.set_label(&ascii)
                .map_err(|e| RenderError::Render(format!("label `{ascii}`: {e}")))?;
        }
    }
    Ok(())
}
