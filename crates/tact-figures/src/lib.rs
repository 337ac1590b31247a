//! The figures of Calinon, Sardellitti and Caldwell, "Learning-based control strategy for safe human-robot
//! interaction exploiting task and robot redundancies" (IROS 2010), made again by tact, plus one the paper
//! could not make. Every figure is computed, never drawn by hand: Fig. 1 from the 2-D point mass of
//! [`planar`], Figs. 3 to 5 and the new figure from closed-loop runs on the simulated WAM in
//! MuJoCo (`tact_sim`), Fig. 6 from `tact_risk`.
//!
//! | module | figure | file |
//! | --- | --- | --- |
//! | [`fig1`] | Fig. 1: the 2-D example, demonstrations to |f_O| and α | `fig1-planar` |
//! | [`fig3`] | Fig. 3: demonstrations beside stochastic reproductions on the WAM, per axis | `fig3-stochastic` |
//! | [`fig4`] | Fig. 4: tray, demonstrations, Σ̂ and K̂ ellipses, reproductions | `fig4-tray` |
//! | [`fig5`] | Fig. 5: ironing, the same, and the perturbed reproductions | `fig5-ironing` |
//! | [`fig6`] | Fig. 6 left: the risk r over distance and gaze angle | `fig6-risk` |
//! | [`modes`] | new: mode (a) against mode (b), strict and with the barrier, on the same intrusions | `modes-a-vs-b` |
//!
//! [`planar`] is Fig. 1's 2-D simulator and its measures, [`task`] holds what Figs. 3 to 5 share, [`sim`]
//! the closed-loop runs, [`draw`] the drawing helpers.
//!
//! Each figure is written as `<file>.svg` and `<file>.png` by [`generate`], which also returns (and
//! [`write_numbers`] writes as `numbers.json`) the numbers the figures show, computed by [`measure`] the way
//! the claim tests compute them.
//!
//! # Determinism
//! Everything is seeded (the synthetic demonstrations, the attractor draws, the motion capture's jitter),
//! the closed-loop runs use no wall-clock limit, runs done in parallel are collected in a fixed order, and
//! plotters writes numbers with Rust's shortest round-trip formatting: regenerating on the same machine
//! gives the same bytes, SVG and PNG. Across machines the simulation's last digits may differ (MuJoCo and
//! the maths library are native code), and then so do the files.
//!
//! # Quick mode
//! [`Settings::quick`] draws every figure from less data (two stochastic reproductions instead of six, every
//! closed-loop run cut at 30 % of the movement): for the test that every figure is produced, not for
//! reading.

pub mod draw;
pub mod fig1;
pub mod fig3;
pub mod fig4;
pub mod fig5;
pub mod fig6;
pub mod measure;
pub mod modes;
pub mod planar;
pub mod sim;
pub mod task;
pub mod tradeoff;

use std::path::{Path, PathBuf};
use std::time::Instant;

pub use measure::Numbers;

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// plotters failed to draw or write a file.
    #[error("{file}: {message}")]
    Draw { file: String, message: String },
    /// A computation behind a figure failed (learning, a simulation, a planar run).
    #[error("{figure}: {message}")]
    Compute {
        figure: &'static str,
        message: String,
    },
    /// A closed-loop run behind a figure failed.
    #[error(transparent)]
    Run(#[from] tact_study::StudyError),
    /// The output folder could not be made or a file written.
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
}

/// Result of this crate.
pub type Result<T> = std::result::Result<T, FigureError>;

/// How to make the figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Less data per figure (see the crate docs); for tests. Default false.
    pub quick: bool,
    /// Worker threads for the closed-loop runs. Default: the machine's parallelism.
    pub threads: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            quick: false,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }
}

/// The figures, in order: (file stem, what it shows).
pub const FIGURES: &[(&str, &str)] = &[
    (
        fig1::NAME,
        "Fig. 1: the 2-D example (demonstrations, model, users early/late, attentive/not, |f_O| and α)",
    ),
    (
        fig3::NAME,
        "Fig. 3: tray demonstrations beside stochastic reproductions on the WAM, per axis",
    ),
    (
        fig4::NAME,
        "Fig. 4: tray demonstrations, Σ̂ and K̂ ellipses, reproductions on the WAM",
    ),
    (
        fig5::NAME,
        "Fig. 5: ironing, the same and the perturbed reproductions",
    ),
    (
        fig6::NAME,
        "Fig. 6 left: the risk r over distance and gaze angle",
    ),
    (
        modes::NAME,
        "new: mode (a) vs mode (b) strict and with the barrier on the same intrusions",
    ),
    (
        tradeoff::NAME,
        "new: safety against task quality, the learned stiffness against constant ones (WAM, Panda)",
    ),
];

/// What [`generate`] wrote.
#[derive(Debug, Clone)]
pub struct Generated {
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
    /// The numbers the figures show.
    pub numbers: Numbers,
    /// Seconds spent per figure (computing and drawing), in [`FIGURES`] order.
    pub seconds: Vec<(&'static str, f64)>,
}

/// Makes every figure into `out` (created if missing): `<name>.svg` and `<name>.png` for each entry of
/// [`FIGURES`]. `progress` is called with each figure's name before it is made.
pub fn generate(
    out: &Path,
    settings: &Settings,
    mut progress: impl FnMut(&str),
) -> Result<Generated> {
    std::fs::create_dir_all(out).map_err(|source| FigureError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let mut files = Vec::new();
    let mut seconds = Vec::new();
    let mut numbers = Numbers::default();
    let mut timed = |name: &'static str,
                     files: &mut Vec<PathBuf>,
                     f: &mut dyn FnMut() -> Result<Vec<PathBuf>>|
     -> Result<()> {
        progress(name);
        let started = Instant::now();
        files.extend(f()?);
        seconds.push((name, started.elapsed().as_secs_f64()));
        Ok(())
    };

    timed(fig1::NAME, &mut files, &mut || {
        let data = fig1::compute()?;
        numbers.fig1 = Some(data.numbers.clone());
        fig1::write(out, &data)
    })?;
    let lab = sim::Lab::new(settings)?;
    let mut tray = None;
    timed(fig3::NAME, &mut files, &mut || {
        let data = fig4::TrayData::compute(&lab)?;
        numbers.fig3 = Some(data.spread.clone());
        let written = fig3::write(out, &data)?;
        tray = Some(data);
        Ok(written)
    })?;
    timed(fig4::NAME, &mut files, &mut || {
        let data = match tray.take() {
            Some(d) => d,
            None => fig4::TrayData::compute(&lab)?,
        };
        numbers.fig4 = Some(data.stiffness.clone());
        fig4::write(out, &data)
    })?;
    timed(fig5::NAME, &mut files, &mut || {
        let data = fig5::IroningData::compute(&lab)?;
        numbers.fig5 = Some(data.numbers.clone());
        fig5::write(out, &data)
    })?;
    timed(fig6::NAME, &mut files, &mut || {
        let data = fig6::RiskData::compute()?;
        numbers.fig6 = Some(data.numbers.clone());
        fig6::write(out, &data)
    })?;
    timed(modes::NAME, &mut files, &mut || {
        let data = modes::ModesData::compute(&lab)?;
        numbers.modes = Some(data.numbers.clone());
        modes::write(out, &data)
    })?;
    timed(tradeoff::NAME, &mut files, &mut || {
        let data = tradeoff::TradeoffData::compute(settings)?;
        numbers.tradeoff = Some(data.points.clone());
        tradeoff::write(out, &data)
    })?;
    Ok(Generated {
        files,
        numbers,
        seconds,
    })
}

/// Writes `numbers` as pretty JSON into `out/numbers.json` and returns the path.
pub fn write_numbers(out: &Path, numbers: &Numbers) -> Result<PathBuf> {
    let path = out.join("numbers.json");
    let mut text = serde_json::to_string_pretty(numbers).map_err(|e| FigureError::Compute {
        figure: "numbers",
        message: e.to_string(),
    })?;
    text.push('\n');
    std::fs::write(&path, text).map_err(|source| FigureError::Io {
        path: path.display().to_string(),
        source,
    })?;
    Ok(path)
}
