//! What can go wrong while rendering, each naming the file or the library at fault.
use std::path::{Path, PathBuf};

/// The one sentence a missing system library gets.
pub const ENSURE_RENDER: &str =
    "run scripts/ensure-render (it installs them from Debian's packages)";

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "{0}: not a run folder (expected a folder with metrics.json and log.csv from `tact simulate`)"
    )]
    NotARunDir(PathBuf),
    #[error("{}: {source}", file.display())]
    Io {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {message}", file.display())]
    Format { file: PathBuf, message: String },
    #[error(
        "{}: no column `{column}` (written by a `tact simulate` older than `tact render`? run it again)",
        file.display()
    )]
    MissingColumn { file: PathBuf, column: String },
    #[error(
        "offscreen rendering needs EGL with Mesa's software renderer (libegl1, libegl-mesa0, \
         libgl1-mesa-dri), which could not be opened ({0}): {ENSURE_RENDER}"
    )]
    NoGl(String),
    #[error("encoding {} needs ffmpeg, which was not found: {ENSURE_RENDER}", file.display())]
    NoFfmpeg { file: PathBuf },
    #[error(
        "no display ({0}): the view opens a window; render the run offscreen instead, e.g. \
         `tact render RUN_DIR --out run.mp4`"
    )]
    NoDisplay(String),
    #[error("ffmpeg failed on {}: {message}", file.display())]
    Ffmpeg { file: PathBuf, message: String },
    #[error("the scene: {0}")]
    Scene(#[from] tact_sim::SimError),
    #[error("rendering: {0}")]
    Render(String),
    #[error("{0}")]
    Usage(String),
}

impl RenderError {
    pub(crate) fn io(file: &Path, source: std::io::Error) -> Self {
        Self::Io {
            file: file.to_path_buf(),
            source,
        }
    }

    pub(crate) fn csv(file: &Path, e: csv::Error) -> Self {
        Self::Format {
            file: file.to_path_buf(),
            message: e.to_string(),
        }
    }
}
