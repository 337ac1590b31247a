//! Studies in pieces, as on a cluster: the merge of a study's shards (`tact study merge`), the
//! randomised safety campaign (`tact campaign`) and its counts from a campaign's folder. The
//! executors' side (which shard runs where) is Python's: python/tact/cluster.py submits
//! `tact.study(shard=...)` or `tact.campaign(shard=...)` and merges what comes back with `merge`.
use std::path::{Path, PathBuf};
use std::sync::Arc;

use pyo3::exceptions::{PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use tact_study::campaign::{self as campaigns, CampaignSummary};
use tact_study::folder::{self, StudyInfo};
use tact_study::{FAMILIES, RunRecord, StudyError};

use crate::custom::Failures;
use crate::errors;
use crate::sim::{
    self, json_to_py, records_to_py, robot_spec, run_study, study_controllers, threads,
};

/// Merges the folders of a study's shards (each written by ``tact.study(shard=..., out=DIR)`` or
/// ``tact study --shard i/n --out DIR``) as ``tact study merge DIR... --out OUT`` does: every run in
/// job order, refusing folders of different studies (their study.json differ), a run in two folders
/// and a job number that names two runs. Returns the runs as ``tact.study`` returns them (the rows
/// of the merged runs.csv); ``out``: also write the merged study's folder (study.json, runs.csv,
/// runs.json, variations/, summary.csv, summary.md, plots/). Shards that hold only some of the
/// study's jobs merge with a warning, their summary covering those runs only.
#[pyfunction]
#[pyo3(signature = (dirs, *, out=None))]
pub fn merge<'py>(
    py: Python<'py>,
    dirs: Vec<PathBuf>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyList>> {
    if dirs.is_empty() {
        return Err(PyValueError::new_err(
            "merge needs the folders of the shards (each with its runs.csv)",
        ));
    }
    let merged = py.detach(|| folder::merge(&dirs)).map_err(errors::study)?;
    if merged.is_partial() {
        let message = format!(
            "the merged shards hold {} of the study's {} jobs; the summary covers those only",
            merged.records.len(),
            merged.info.jobs_total
        );
        PyErr::warn(
            py,
            &py.get_type::<PyUserWarning>(),
            &std::ffi::CString::new(message).unwrap_or_default(),
            1,
        )?;
    }
    if let Some(out) = &out {
        let made_by = format!(
            "tact.merge([{}])",
            dirs.iter()
                .map(|d| format!("'{}'", d.display()))
                .collect::<Vec<_>>()
                .join(", ")
        );
        py.detach(|| folder::write_study(out, &merged.records, &merged.info, true, &made_by))
            .map_err(errors::study)?;
    }
    records_to_py(py, &merged.records)
}

/// Writes a campaign's `campaign.json`, `campaign.md` and `figures/` into `out`; returns the summary
/// and the Markdown.
fn write_campaign(
    out: &Path,
    records: &[RunRecord],
    summary: &CampaignSummary,
    made_by: &str,
) -> tact_study::Result<String> {
    let json = out.join("campaign.json");
    let text = serde_json::to_string_pretty(summary).map_err(|source| StudyError::Json {
        path: json.clone(),
        source,
    })?;
    std::fs::write(&json, text + "\n").map_err(|source| StudyError::Io {
        path: json.clone(),
        source,
    })?;
    let markdown = summary.markdown(made_by);
    let md = out.join("campaign.md");
    std::fs::write(&md, &markdown).map_err(|source| StudyError::Io {
        path: md.clone(),
        source,
    })?;
    campaigns::write_figures(records, summary, &out.join("figures"))?;
    Ok(markdown)
}

/// `{"runs": [...], "summary": {...} | None, "markdown": str | None}`.
fn campaign_result<'py>(
    py: Python<'py>,
    records: &[RunRecord],
    summary: Option<(&CampaignSummary, String)>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("runs", records_to_py(py, records)?)?;
    match summary {
        Some((s, markdown)) => {
            let value =
                serde_json::to_value(s).map_err(|e| PyValueError::new_err(e.to_string()))?;
            d.set_item("summary", json_to_py(py, &value)?)?;
            d.set_item("markdown", markdown)?;
        }
        None => {
            d.set_item("summary", py.None())?;
            d.set_item("markdown", py.None())?;
        }
    }
    Ok(d)
}

/// The randomised safety campaign, as ``tact campaign``: the tray task under ``variations`` variations
/// each of the families ``cross-left``, ``cross-right``, ``walk-along`` and ``reach-in`` (every head
/// starts outside d_min + margin) drawn from ``seed`` (and the task learned from it), the
/// same for every one of ``controllers`` (names and Python strategies, as ``tact.study`` takes them),
/// run on ``jobs`` threads (default the number of cores; the results do not depend on it). ``robot``:
/// as ``tact.study``'s. Returns ``{"runs": [...], "summary": ..., "markdown": ...}``: the runs as
/// ``tact.study`` returns them, the campaign's counts per strategy (``campaign.json``) and their
/// table with each claim held or not (``campaign.md``). ``out``: also write the study's folder and
/// campaign.json, campaign.md and figures/ (the closest approach against head speed, its
/// distribution above 1 m/s, the intrusions' against the head's offset).
///
/// ``shard`` ("i/n" or (i, n)) runs only the jobs i, i + n, ... of the campaign's study and writes
/// only its study folder; its summary and markdown are None. ``tact.merge`` merges the shards' folders
/// and ``tact.campaign_summary`` counts the merged one (``tact.cluster.campaign`` does both).
#[pyfunction]
#[pyo3(signature = (*, controllers, variations=500, seed=1, jobs=None, shard=None, out=None, robot=None))]
#[allow(clippy::too_many_arguments)]
pub fn campaign<'py>(
    py: Python<'py>,
    controllers: &Bound<'py, PyAny>,
    variations: usize,
    seed: u64,
    jobs: Option<usize>,
    shard: Option<&Bound<'py, PyAny>>,
    out: Option<PathBuf>,
    robot: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    if !(1..=100_000).contains(&variations) {
        return Err(PyValueError::new_err(format!(
            "variations = {variations}: the variations of each scenario are in [1, 100000]"
        )));
    }
    let (robot, profile) = robot_spec(robot)?;
    let failures = Arc::new(Failures::default());
    let controllers = study_controllers(controllers, &profile, &failures, false)?;
    let threads = threads(jobs)?;
    let shard = sim::shard(shard)?;
    let labels: Vec<String> = controllers.iter().map(|c| c.label().to_string()).collect();
    let made_by =
        format!("tact.campaign(variations={variations}, seed={seed}, controllers={labels:?})");
    let records = run_study(
        py,
        || campaigns::study(robot, controllers, variations, seed),
        shard,
        threads,
        out.as_deref(),
        &made_by,
        &failures,
    )?;
    if shard.is_some_and(|s| s.count > 1) {
        return campaign_result(py, &records, None);
    }
    let summary = CampaignSummary::new(&records, variations, seed);
    let markdown = match &out {
        Some(dir) => py
            .detach(|| write_campaign(dir, &records, &summary, &made_by))
            .map_err(errors::study)?,
        None => summary.markdown(&made_by),
    };
    campaign_result(py, &records, Some((&summary, markdown)))
}

/// The campaign a study's info describes: its variations and seed, or why it is not one.
fn campaign_of(info: &StudyInfo, dir: &Path) -> PyResult<(usize, u64)> {
    let not = |why: String| {
        PyValueError::new_err(format!(
            "{} is not a campaign's folder ({why}): a campaign is the tray task under randomised \
             families ({}) or the presets walk-through and intrude, with one seed, as tact.campaign \
             or `tact campaign` runs it",
            dir.display(),
            FAMILIES.map(|f| f.name()).join(", ")
        ))
    };
    if info.tasks != ["tray"] {
        return Err(not(format!("its tasks are {:?}", info.tasks)));
    }
    let varied = |s: &String| {
        FAMILIES.iter().any(|f| f.name() == s) || s == "walk-through" || s == "intrude"
    };
    if info.scenarios.is_empty() || !info.scenarios.iter().all(varied) {
        return Err(not(format!("its scenarios are {:?}", info.scenarios)));
    }
    let Some(n) = info.randomize else {
        return Err(not("it is not randomised".into()));
    };
    let [seed] = info.seeds[..] else {
        return Err(not(format!("its seeds are {:?}", info.seeds)));
    };
    Ok((n, seed))
}

/// The counts of a campaign from its folder (a whole campaign's, or the merge of its shards):
/// ``campaign.json``, ``campaign.md`` and ``figures/`` written into ``out`` (default: the folder
/// itself), and returned as ``tact.campaign`` returns them. A folder that holds only some of the
/// campaign's runs, or another study's, is refused.
#[pyfunction]
#[pyo3(signature = (dir, *, out=None))]
pub fn campaign_summary<'py>(
    py: Python<'py>,
    dir: PathBuf,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let merged = py
        .detach(|| folder::merge(std::slice::from_ref(&dir)))
        .map_err(errors::study)?;
    let info = folder::read_info(&dir)
        .map_err(errors::study)?
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "{} has no study.json: is it a campaign's folder?",
                dir.display()
            ))
        })?;
    let (variations, seed) = campaign_of(&info, &dir)?;
    if merged.is_partial() {
        return Err(PyValueError::new_err(format!(
            "{} holds {} of the campaign's {} runs: merge all its shards first (tact.merge)",
            dir.display(),
            merged.records.len(),
            merged.info.jobs_total
        )));
    }
    let summary = CampaignSummary::new(&merged.records, variations, seed);
    let made_by = format!("tact.campaign_summary('{}')", dir.display());
    let out = out.unwrap_or_else(|| dir.clone());
    let markdown = py
        .detach(|| {
            std::fs::create_dir_all(&out).map_err(|source| StudyError::Io {
                path: out.clone(),
                source,
            })?;
            write_campaign(&out, &merged.records, &summary, &made_by)
        })
        .map_err(errors::study)?;
    campaign_result(py, &merged.records, Some((&summary, markdown)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(campaign, m)?)?;
    m.add_function(wrap_pyfunction!(campaign_summary, m)?)?;
    Ok(())
}
