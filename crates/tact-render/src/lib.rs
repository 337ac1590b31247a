//! Rendering of tact's runs, offscreen, with MuJoCo's own renderer (docs/rendering.md).
//!
//! A run folder of `tact simulate` ([`RunLog`]) is posed cycle by cycle in the very scene that was
//! simulated (tact-sim's scene builder), with markers ([`markers`]) for what the controller saw and did,
//! and drawn into an EGL context: on a machine with no display or GPU, Mesa's software device
//! (`scripts/ensure-render` installs it, and ffmpeg for the videos).
//!
//! | module | concept |
//! | --- | --- |
//! | [`run_dir`] | a run folder: metrics.json, log.csv, reference.csv |
//! | [`camera`] | the fixed camera per task, presets, projection |
//! | [`markers`] | the markers as plain geometry |
//! | [`frame`] | the scene and the offscreen renderer |
//! | [`encode`] | PNG stills, MP4 and GIF through ffmpeg |
//! | [`viewer`] | the interactive view in MuJoCo's viewer |
pub mod camera;
pub mod encode;
pub mod error;
pub mod frame;
pub mod markers;
pub mod run_dir;
pub mod viewer;

use std::path::{Path, PathBuf};
use std::time::Instant;

pub use camera::CameraSpec;
pub use error::RenderError;
pub use frame::{FrameRenderer, RenderSettings};
pub use markers::{MarkerSettings, Role};
pub use run_dir::{RunInfo, RunLog, Sample, write_reference};
pub use viewer::ViewOptions;

/// What `tact render` makes, by the output path: a video (`.mp4`, `.gif`), one still (`.png`) or a
/// folder of stills (anything else).
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    Video(PathBuf),
    Still(PathBuf),
    Stills(PathBuf),
}

impl Output {
    pub fn of(path: &Path) -> Self {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("mp4" | "gif") => Self::Video(path.to_path_buf()),
            Some("png") => Self::Still(path.to_path_buf()),
            _ => Self::Stills(path.to_path_buf()),
        }
    }
}

/// Which part of a run, how fast.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// Frames per second of a video. Default 30.
    pub fps: f64,
    /// The clip's start and end \[s of the run\]. Default: the whole run.
    pub from: Option<f64>,
    pub to: Option<f64>,
    /// A still's time. Default: the closest approach.
    pub at: Option<At>,
}

/// When a still is taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum At {
    /// At this time of the run \[s\].
    Seconds(f64),
    /// The first cycle.
    Start,
    /// The closest approach of the head ([`RunLog::closest_approach_time`]).
    Closest,
    /// The strongest push ([`RunLog::peak_push_time`]; the closest approach without a push).
    Push,
    /// The last cycle.
    End,
}

impl At {
    /// `start`, `closest`, `push`, `end` or a time in s.
    pub fn parse(s: &str) -> Result<Self, String> {
        Ok(match s {
            "start" => Self::Start,
            "closest" => Self::Closest,
            "push" => Self::Push,
            "end" => Self::End,
            _ => match s.parse::<f64>() {
                Ok(t) if t.is_finite() => Self::Seconds(t),
                _ => {
                    return Err(format!(
                        "`{s}` is not a time: expected start, closest, push, end or seconds"
                    ));
                }
            },
        })
    }

    /// The time in `run` \[s\].
    pub fn time(self, run: &RunLog) -> f64 {
        match self {
            Self::Seconds(t) => t,
            Self::Start => run.samples.first().map_or(0.0, |s| s.t),
            Self::Closest => run.closest_approach_time(),
            Self::Push => run
                .peak_push_time()
                .unwrap_or_else(|| run.closest_approach_time()),
            Self::End => run.duration(),
        }
    }

    /// A file name for it.
    fn name(self) -> String {
        match self {
            Self::Seconds(t) => format!("t{t:.2}"),
            Self::Start => "start".into(),
            Self::Closest => "closest".into(),
            Self::Push => "push".into(),
            Self::End => "end".into(),
        }
    }
}

impl Default for Clip {
    fn default() -> Self {
        Self {
            fps: 30.0,
            from: None,
            to: None,
            at: None,
        }
    }
}

impl Clip {
    /// The frames' times in `run`: from the start every 1/fps up to the end, both included when the
    /// span is a whole number of frames.
    pub fn frame_times(&self, run: &RunLog) -> Result<Vec<f64>, RenderError> {
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(RenderError::Usage(format!(
                "--fps {}: expected a rate > 0",
                self.fps
            )));
        }
        let start = run.samples.first().map_or(0.0, |s| s.t);
        let from = self.from.unwrap_or(start).max(start);
        let to = self.to.unwrap_or(run.duration()).min(run.duration());
        if to < from {
            return Err(RenderError::Usage(format!(
                "--from {from} --to {to}: the clip is empty (the run lasts {:.3} s)",
                run.duration()
            )));
        }
        // The 1e-9 keeps a span of exactly k frames from losing its last frame to rounding.
        let count = ((to - from) * self.fps + 1e-9).floor() as usize + 1;
        Ok((0..count).map(|k| from + k as f64 / self.fps).collect())
    }
}

/// What a rendering wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    pub files: Vec<PathBuf>,
    pub frames: usize,
    /// Wall time of the rendering and encoding \[s\].
    pub wall_s: f64,
}

/// Renders `run` to `out` ([`Output::of`]); `progress` is told of each frame (done, total).
pub fn render_run(
    run: &RunLog,
    out: &Path,
    settings: RenderSettings,
    clip: &Clip,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Rendered, RenderError> {
    let started = Instant::now();
    let mut renderer = FrameRenderer::new(run, settings)?;
    let (w, h) = (renderer.settings().width, renderer.settings().height);
    let mut files = Vec::new();
    let mut frames = 0;
    match Output::of(out) {
        Output::Video(path) => {
            let times = clip.frame_times(run)?;
            create_parent(&path)?;
            let mut video = encode::VideoWriter::start(&path, w, h, clip.fps)?;
            for (k, &t) in times.iter().enumerate() {
                let rgb = renderer.render(run, run.index_at(t))?;
                video.push(rgb)?;
                progress(k + 1, times.len());
            }
            frames = video.finish()?;
            files.push(path);
        }
        Output::Still(path) => {
            create_parent(&path)?;
            let t = clip.at.unwrap_or(At::Closest).time(run);
            let rgb = renderer.render(run, run.index_at(t))?;
            encode::write_png(&path, rgb, w, h)?;
            frames = 1;
            files.push(path);
        }
        Output::Stills(dir) => {
            std::fs::create_dir_all(&dir).map_err(|e| RenderError::io(&dir, e))?;
            let stills = still_times(run, clip.at);
            for (k, (name, t)) in stills.iter().enumerate() {
                let rgb = renderer.render(run, run.index_at(*t))?;
                let path = dir.join(format!("{name}.png"));
                encode::write_png(&path, rgb, w, h)?;
                files.push(path);
                frames += 1;
                progress(k + 1, stills.len());
            }
        }
    }
    Ok(Rendered {
        files,
        frames,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// Whether a display is there to open a window on: `DISPLAY` or `WAYLAND_DISPLAY` set (the error says
/// which were looked at).
pub fn display() -> Result<(), RenderError> {
    let set = |v: &str| std::env::var_os(v).is_some_and(|x| !x.is_empty());
    if set("DISPLAY") || set("WAYLAND_DISPLAY") {
        Ok(())
    } else {
        Err(RenderError::NoDisplay(
            "neither DISPLAY nor WAYLAND_DISPLAY is set".into(),
        ))
    }
}

/// Plays `run` in MuJoCo's interactive viewer at `clip.fps`, in real time, with the markers
/// ([`viewer::view_interactive`]). Fails with [`RenderError::NoDisplay`] where there is no display.
pub fn view_run(
    run: &RunLog,
    settings: RenderSettings,
    clip: &Clip,
    options: viewer::ViewOptions,
) -> Result<usize, RenderError> {
    viewer::view_interactive(run, &settings, clip, options)
}

/// The stills of a folder: the start, the closest approach, the strongest push (if any), the end, and
/// `at` if given.
pub fn still_times(run: &RunLog, at: Option<At>) -> Vec<(String, f64)> {
    let mut stills = vec![
        ("start".to_string(), 0.0),
        ("closest".to_string(), run.closest_approach_time()),
    ];
    if let Some(t) = run.peak_push_time() {
        stills.push(("push".into(), t));
    }
    stills.push(("end".into(), run.duration()));
    if let Some(at) = at.filter(|a| matches!(a, At::Seconds(_))) {
        stills.push((at.name(), at.time(run)));
    }
    stills
}

fn create_parent(path: &Path) -> Result<(), RenderError> {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => {
            std::fs::create_dir_all(p).map_err(|e| RenderError::io(p, e))
        }
        _ => Ok(()),
    }
}
