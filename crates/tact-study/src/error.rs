//! Why a study, a run or a study folder failed.
use std::path::PathBuf;

/// The error of a controller factory (a user's own controller may fail in its own way).
pub type BuildError = Box<dyn std::error::Error + Send + Sync>;

/// Why a study, one of its runs or one of its files failed.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The simulation refused or lost a run.
    #[error(transparent)]
    Sim(#[from] tact_sim::SimError),
    /// The robot model could not be loaded.
    #[error(transparent)]
    Robot(#[from] tact_robot::ModelError),
    /// A controller could not be built for a task.
    #[error("controller {controller}: {source}")]
    Controller {
        controller: String,
        #[source]
        source: BuildError,
    },
    /// One run of a study failed; `run` says which (task / controller / scenario / seed).
    #[error("{run}: {source}")]
    Run {
        run: String,
        #[source]
        source: Box<StudyError>,
    },
    /// What the study was asked is not a study (a name listed twice, a scenario out of range, …).
    #[error("{0}")]
    Spec(String),
    /// A scenario file that could not be read, or is not a scenario.
    #[error(transparent)]
    ScenarioFile(#[from] tact_sim::scenario::ScenarioFileError),
    /// A scenario name that is not a preset.
    #[error("unknown scenario `{name}`; valid scenarios: {valid}")]
    UnknownScenario { name: String, valid: String },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A CSV file could not be read or written; `row` is its 1-based line where known.
    #[error("{}{}: {source}", path.display(), row.map(|r| format!(": row {r}")).unwrap_or_default())]
    Csv {
        path: PathBuf,
        row: Option<usize>,
        #[source]
        source: csv::Error,
    },
    /// A JSON file could not be read or written.
    #[error("{}: {source}", path.display())]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// A `runs.csv` whose columns are not this version's.
    #[error(
        "{}: its columns do not match a study's runs.csv (missing: [{}]; unexpected: [{}]{})",
        path.display(), missing.join(", "), unexpected.join(", "),
        if missing.is_empty() && unexpected.is_empty() { "; the order differs" } else { "" }
    )]
    Columns {
        path: PathBuf,
        missing: Vec<String>,
        unexpected: Vec<String>,
    },
    /// A `runs.csv` value that no run writes: NaN, or an infinity where a run writes a finite number.
    #[error("{}: row {row}: {column} = {value} is not a value a run writes", path.display())]
    Value {
        path: PathBuf,
        row: usize,
        column: &'static str,
        value: f64,
    },
    /// Study folders that cannot be merged.
    #[error("{0}")]
    Merge(String),
    /// A figure could not be written.
    #[error(transparent)]
    Plot(#[from] tact_plot::PlotError),
    /// A configuration of a sensitivity study could not be set up.
    #[error("sensitivity: {message}")]
    Sensitivity { message: String },
    /// A worker thread stopped before its item was done (it panicked).
    #[error("a worker thread stopped before its run was done")]
    Unfinished,
}

impl StudyError {
    /// `self` as the failure of the run described by `run`.
    pub fn in_run(self, run: impl Into<String>) -> Self {
        StudyError::Run {
            run: run.into(),
            source: Box::new(self),
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| StudyError::Io { path, source }
    }

    pub(crate) fn csv(
        path: impl Into<PathBuf>,
        row: Option<usize>,
    ) -> impl FnOnce(csv::Error) -> Self {
        let path = path.into();
        move |source| StudyError::Csv { path, row, source }
    }

    pub(crate) fn json(path: impl Into<PathBuf>) -> impl FnOnce(serde_json::Error) -> Self {
        let path = path.into();
        move |source| StudyError::Json { path, source }
    }
}

/// Results of this crate.
pub type Result<T, E = StudyError> = std::result::Result<T, E>;
