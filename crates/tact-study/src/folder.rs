//! A study's folder: `study.json` (what was asked), `runs.csv` and `runs.json` (one row per run), and,
//! for a whole study or a merge of its shards, `summary.csv`, `summary.md` and `plots/<metric>.svg|png`.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use tact_sim::mocap::MocapSettings;
use tact_sim::run::DEFAULT_RATE;

use crate::error::{Result, StudyError};
use crate::plots;
use crate::randomize::VariationRecord;
use crate::record::{RunRecord, read_runs_csv, write_runs_csv};
use crate::study::Shard;
use crate::summary::Summary;

/// `study.json`: what a study (or a shard of it) was asked to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyInfo {
    pub tasks: Vec<String>,
    pub controllers: Vec<String>,
    pub scenarios: Vec<String>,
    pub seeds: Vec<u64>,
    pub latency_s: f64,
    pub push_force_n: Option<f64>,
    /// The control rate of every run \[Hz\] (a study.json written before the rate was a flag ran at
    /// 1000).
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// Jobs of the whole study.
    pub jobs_total: usize,
    /// The shard this folder holds, if it is one.
    pub shard: Option<Shard>,
    /// The robot: its URDF, a digest of the file's content, and the simulation's per-joint constants.
    #[serde(default)]
    pub robot: Option<RobotRecord>,
    /// Each controller's parameters, by label (what a rerun must build again).
    #[serde(default)]
    pub strategies: Vec<StrategyRecord>,
    /// Each scenario's parameters, by label, and the text of the file it came from, if any.
    #[serde(default)]
    pub scenario_details: Vec<ScenarioRecord>,
    /// The commit of the code that ran the study (`-dirty` when the build had uncommitted changes).
    #[serde(default)]
    pub commit: Option<String>,
    /// `--randomize N`: the variations per scenario and seed, if the study was randomised.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomize: Option<usize>,
    /// Every variation of a randomised study: its drawn values, its scenario file in the folder
    /// (`variations/…toml`) and its description.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variations: Vec<VariationRecord>,
}

/// The robot of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotRecord {
    pub urdf: String,
    /// FNV-1a (64 bit) of the URDF file's bytes, in hex: the same name with other content is another robot.
    pub urdf_fnv1a64: String,
    pub tool_link: String,
    pub armature: Vec<f64>,
    pub joint_damping: Vec<f64>,
    pub joint_friction: Vec<f64>,
}

/// A controller of a study and its parameters (`null` for a user's own controller).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrategyRecord {
    pub label: String,
    pub params: serde_json::Value,
}

/// A scenario of a study: its parameters and, for one read from a file, the file's path and text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioRecord {
    pub label: String,
    pub scenario: serde_json::Value,
    #[serde(default)]
    pub file: Option<String>,
    #[serde(default)]
    pub content: Option<String>,
}

/// FNV-1a over `bytes`, 64 bit, as 16 hex digits.
pub fn fnv1a64(bytes: &[u8]) -> String {
    let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    });
    format!("{hash:016x}")
}

/// The commit this library was built from (`unknown` outside a git checkout).
pub fn built_commit() -> &'static str {
    env!("TACT_COMMIT")
}

fn default_rate() -> f64 {
    DEFAULT_RATE
}

impl StudyInfo {
    /// Whether two folders come from the same study (they may hold different shards).
    pub fn same_study(&self, other: &StudyInfo) -> bool {
        let whole = |i: &StudyInfo| StudyInfo {
            shard: None,
            ..i.clone()
        };
        whole(self) == whole(other)
    }

    /// The info of a merge whose folders had none.
    fn unknown(jobs_total: usize) -> Self {
        StudyInfo {
            tasks: Vec::new(),
            controllers: Vec::new(),
            scenarios: Vec::new(),
            seeds: Vec::new(),
            latency_s: MocapSettings::default().latency,
            push_force_n: None,
            rate_hz: DEFAULT_RATE,
            jobs_total,
            shard: None,
            robot: None,
            strategies: Vec::new(),
            scenario_details: Vec::new(),
            commit: None,
            randomize: None,
            variations: Vec::new(),
        }
    }
}

fn write_json(path: &Path, value: &impl Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(StudyError::json(path))?;
    std::fs::write(path, text + "\n").map_err(StudyError::io(path))
}

/// Writes a study's folder: `study.json`, `runs.csv`, `runs.json`, and with `summary` also
/// `summary.csv`, `summary.md` (whose header quotes `made_by`) and the plots. Returns the files written.
pub fn write_study(
    out: &Path,
    records: &[RunRecord],
    info: &StudyInfo,
    summary: bool,
    made_by: &str,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).map_err(StudyError::io(out))?;
    let info_path = out.join("study.json");
    write_json(&info_path, info)?;
    let csv_path = out.join("runs.csv");
    write_runs_csv(&csv_path, records)?;
    let json_path = out.join("runs.json");
    write_json(&json_path, &records)?;
    let mut files = vec![info_path, csv_path, json_path];
    if !info.variations.is_empty() {
        let dir = out.join("variations");
        std::fs::create_dir_all(&dir).map_err(StudyError::io(&dir))?;
        for v in &info.variations {
            let path = out.join(&v.file);
            std::fs::write(&path, v.variation.toml()).map_err(StudyError::io(&path))?;
        }
        files.push(dir);
    }
    if summary {
        let s = Summary::new(records);
        let csv_path = out.join("summary.csv");
        s.write_csv(&csv_path)?;
        let md_path = out.join("summary.md");
        std::fs::write(&md_path, s.markdown(made_by)).map_err(StudyError::io(&md_path))?;
        files.extend([csv_path, md_path]);
        files.extend(plots::write_all(&s, &out.join("plots"))?);
        files.extend(crate::tradeoff::write(out, records)?);
    }
    Ok(files)
}

/// A folder's `study.json`, if it has one.
pub fn read_info(dir: &Path) -> Result<Option<StudyInfo>> {
    let path = dir.join("study.json");
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).map_err(StudyError::io(&path))?;
    serde_json::from_str(&text)
        .map(Some)
        .map_err(StudyError::json(&path))
}

/// The shards merged: every run in job order and the study's info.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    pub records: Vec<RunRecord>,
    pub info: StudyInfo,
}

impl Merged {
    /// Whether some of the study's jobs are missing from the shards.
    pub fn is_partial(&self) -> bool {
        self.records.len() < self.info.jobs_total
    }
}

use crate::record::{RunKey, describe_key as describe};

/// Reads the folders of a study's shards and merges their runs, refusing folders of different studies,
/// a run in two folders, and a job number that means two runs.
pub fn merge(dirs: &[PathBuf]) -> Result<Merged> {
    let mut records: Vec<RunRecord> = Vec::new();
    let mut origin: BTreeMap<RunKey, &Path> = BTreeMap::new();
    let mut jobs: BTreeMap<usize, RunKey> = BTreeMap::new();
    let mut info: Option<(StudyInfo, &Path)> = None;
    for dir in dirs {
        let path = dir.join("runs.csv");
        if !path.exists() {
            return Err(StudyError::Merge(format!(
                "{} has no runs.csv: is it a study's folder?",
                dir.display()
            )));
        }
        if let Some(i) = read_info(dir)? {
            match &info {
                Some((first, first_dir)) if !first.same_study(&i) => {
                    return Err(StudyError::Merge(format!(
                        "{} and {} come from different studies (their study.json differ in tasks, \
                         controllers, scenarios, seeds, latency, push force or rate)",
                        first_dir.display(),
                        dir.display()
                    )));
                }
                Some(_) => {}
                None => info = Some((i, dir)),
            }
        }
        for r in read_runs_csv(&path)? {
            let key = r.key();
            if let Some(other) = origin.get(&key) {
                return Err(StudyError::Merge(format!(
                    "the run {} is in both {} and {}: a shard was given twice, or the shards overlap",
                    describe(&key),
                    other.display(),
                    dir.display()
                )));
            }
            if let Some(k) = jobs.get(&r.job).filter(|k| **k != key) {
                return Err(StudyError::Merge(format!(
                    "job {} is {} in one shard and {} in {}: the shards come from different studies",
                    r.job,
                    describe(k),
                    describe(&key),
                    dir.display()
                )));
            }
            jobs.insert(r.job, key.clone());
            origin.insert(key, dir);
            records.push(r);
        }
    }
    records.sort_by_key(|r| r.job);
    let info = match info {
        Some((i, _)) => StudyInfo { shard: None, ..i },
        None => StudyInfo::unknown(records.len()),
    };
    Ok(Merged { records, info })
}
