//! Frames to files: PNG stills (the `png` crate) and videos (MP4 or GIF, through Debian's ffmpeg, which
//! reads raw RGB frames on its standard input).
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use mujoco_rs::renderer::png;

use crate::error::RenderError;

/// Writes an RGB image (rows from the top) as a PNG.
pub fn write_png(path: &Path, rgb: &[u8], width: usize, height: usize) -> Result<(), RenderError> {
    let file = std::fs::File::create(path).map_err(|e| RenderError::io(path, e))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let fail = |e: png::EncodingError| RenderError::Format {
        file: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut writer = encoder.write_header().map_err(fail)?;
    writer.write_image_data(rgb).map_err(fail)?;
    writer.finish().map_err(fail)
}

/// A video's container.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VideoFormat {
    /// H.264 in MP4 (yuv420p, plays everywhere).
    Mp4,
    /// An animated GIF with one palette for the whole clip.
    Gif,
}

impl VideoFormat {
    /// The format of `path` by its extension.
    pub fn of(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "mp4" => Some(Self::Mp4),
            "gif" => Some(Self::Gif),
            _ => None,
        }
    }
}

/// An ffmpeg process that encodes the frames it is given.
pub struct VideoWriter {
    path: PathBuf,
    child: Option<Child>,
    stdin: Option<ChildStdin>,
    frame_bytes: usize,
    frames: usize,
}

impl VideoWriter {
    /// Starts ffmpeg to write `path` (MP4 or GIF by its extension) of width × height at `fps`.
    pub fn start(path: &Path, width: usize, height: usize, fps: f64) -> Result<Self, RenderError> {
        let format = VideoFormat::of(path).ok_or_else(|| {
            RenderError::Usage(format!("{}: a video is .mp4 or .gif", path.display()))
        })?;
        let size = format!("{width}x{height}");
        let rate = format!("{fps}");
        let mut cmd = Command::new("ffmpeg");
        cmd.args([
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
        ])
        .args(["-s", &size, "-framerate", &rate, "-i", "-"]);
        match format {
            VideoFormat::Mp4 => {
                cmd.args(["-c:v", "libx264", "-preset", "veryfast", "-crf", "22"])
                    .args(["-pix_fmt", "yuv420p", "-movflags", "+faststart"]);
            }
            VideoFormat::Gif => {
                cmd.args([
                    "-vf",
                    "split[a][b];[a]palettegen=stats_mode=diff[p];[b][p]paletteuse=dither=bayer:bayer_scale=4",
                    "-loop",
                    "0",
                ]);
            }
        }
        cmd.arg(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        let mut child = cmd.spawn().map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                RenderError::NoFfmpeg {
                    file: path.to_path_buf(),
                }
            } else {
                RenderError::io(path, e)
            }
        })?;
        let stdin = child.stdin.take();
        Ok(Self {
            path: path.to_path_buf(),
            child: Some(child),
            stdin,
            frame_bytes: width * height * 3,
            frames: 0,
        })
    }

    /// Appends one RGB frame (rows from the top).
    pub fn push(&mut self, rgb: &[u8]) -> Result<(), RenderError> {
        if rgb.len() != self.frame_bytes {
            return Err(RenderError::Render(format!(
                "a frame of {} bytes, the video's are {}",
                rgb.len(),
                self.frame_bytes
            )));
        }
        let stdin = self.stdin.as_mut().ok_or_else(|| RenderError::Ffmpeg {
            file: self.path.clone(),
            message: "its input is closed".into(),
        })?;
        if stdin.write_all(rgb).is_err() {
            // ffmpeg stopped: its own message says why.
            return Err(self.fail());
        }
        self.frames += 1;
        Ok(())
    }

    fn fail(&mut self) -> RenderError {
        self.stdin = None;
        let message = match self.child.take().map(Child::wait_with_output) {
            Some(Ok(o)) => String::from_utf8_lossy(&o.stderr).trim().to_string(),
            Some(Err(e)) => e.to_string(),
            None => "it has stopped".into(),
        };
        RenderError::Ffmpeg {
            file: self.path.clone(),
            message,
        }
    }

    /// Closes the input and waits for ffmpeg; the number of frames written.
    pub fn finish(mut self) -> Result<usize, RenderError> {
        self.stdin = None;
        let frames = self.frames;
        let path = self.path.clone();
        let child = self.child.take().ok_or_else(|| RenderError::Ffmpeg {
            file: path.clone(),
            message: "it has stopped".into(),
        })?;
        let output = child
            .wait_with_output()
            .map_err(|e| RenderError::io(&path, e))?;
        if !output.status.success() {
            return Err(RenderError::Ffmpeg {
                file: path,
                message: String::from_utf8_lossy(&output.stderr).trim().to_string(),
            });
        }
        Ok(frames)
    }
}
