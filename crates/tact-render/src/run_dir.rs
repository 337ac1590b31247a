//! A run folder as `tact simulate` writes it: `metrics.json` (what the run was), `log.csv` (one row per
//! control cycle) and `reference.csv` (the undisturbed tool path), read into what a frame shows.
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use tact_sim::run::RunResult;
use tact_skill::Task;

use crate::error::RenderError;

/// What the run was (`metrics.json`).
#[derive(Debug, Clone, PartialEq)]
pub struct RunInfo {
    pub task: Task,
    /// The robot's URDF as the run named it.
    pub robot: PathBuf,
    pub controller: String,
    /// Whether mode (b)'s barrier d ≥ d_min was on.
    pub barrier: bool,
    pub scenario: String,
    pub seed: u64,
    /// `None`: the run did not complete.
    pub completion_time_s: Option<f64>,
}

/// One control cycle, as a frame shows it (a row of `log.csv`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sample {
    pub t: f64,
    pub phase_time: f64,
    /// r
    pub risk: f64,
    /// α
    pub phase_rate: f64,
    /// d, from the believed head to the inflated geometry (∞ while no head is known).
    pub distance: f64,
    pub tool: [f64; 3],
    /// x_O (NaN while no head is known).
    pub closest_point: [f64; 3],
    pub head: [f64; 3],
    /// R_U (w, x, y, z).
    pub head_orientation: [f64; 4],
    pub believed_head: [f64; 3],
    pub believed_gaze: [f64; 3],
    /// 0 never seen, 1 tracking, 2 holding, 3 stale ([`tact_sim::run::tracking_code`]).
    pub tracking: f64,
    /// 0 monitoring, 1 retreat, 2 hold.
    pub protective: f64,
    /// f_O \[N\].
    pub repulsion: [f64; 3],
    /// The push on the tool body \[N\].
    pub push: [f64; 3],
    /// K̂(t): xx, yy, zz, xy, xz, yz \[1/s²\].
    pub stiffness: [f64; 6],
    pub q: Vec<f64>,
    pub tau: Vec<f64>,
}

impl Sample {
    /// K̂ as a symmetric 3×3 matrix.
    pub fn stiffness_matrix(&self) -> nalgebra::Matrix3<f64> {
        let [xx, yy, zz, xy, xz, yz] = self.stiffness;
        nalgebra::Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
    }
}

/// A run to render: what it was, its cycles and its undisturbed path.
#[derive(Debug, Clone, PartialEq)]
pub struct RunLog {
    pub info: RunInfo,
    pub samples: Vec<Sample>,
    /// The undisturbed run's tool path, one point per cycle (empty when the folder has none).
    pub reference: Vec<[f64; 3]>,
}

impl RunLog {
    /// Reads `dir`: `metrics.json`, `log.csv` and, if there, `reference.csv`.
    pub fn read(dir: &Path) -> Result<Self, RenderError> {
        if !dir.is_dir() {
            return Err(RenderError::NotARunDir(dir.to_path_buf()));
        }
        let info = read_info(&dir.join("metrics.json"))?;
        let samples = read_log(&dir.join("log.csv"))?;
        let reference_path = dir.join("reference.csv");
        let reference = if reference_path.exists() {
            read_reference(&reference_path)?
        } else {
            Vec::new()
        };
        Ok(Self {
            info,
            samples,
            reference,
        })
    }

    /// A run held in memory: `result` (with its log) and its undisturbed path `reference`.
    pub fn from_result(info: RunInfo, result: &RunResult, reference: &[[f64; 3]]) -> Self {
        let samples = result
            .log
            .iter()
            .map(|row| Sample {
                t: row.t,
                phase_time: row.phase_time,
                risk: row.risk,
                phase_rate: row.phase_rate,
                distance: row.distance,
                tool: row.tool,
                closest_point: row.closest_point,
                head: row.head,
                head_orientation: row.render.head_orientation,
                believed_head: row.render.believed_head,
                believed_gaze: row.render.believed_gaze,
                tracking: row.render.tracking,
                protective: row.render.protective,
                repulsion: row.render.repulsion,
                push: row.render.push,
                stiffness: row.render.stiffness,
                q: row.render.q.clone(),
                tau: row.tau.clone(),
            })
            .collect();
        Self {
            info,
            samples,
            reference: reference.to_vec(),
        }
    }

    /// The run's duration: the last cycle's time \[s\].
    pub fn duration(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t)
    }

    /// The cycle at time `t` (the last one at or before it; the first for t before the run).
    pub fn at(&self, t: f64) -> &Sample {
        let i = self.samples.partition_point(|s| s.t <= t);
        &self.samples[i.saturating_sub(1)]
    }

    /// The index of the cycle at time `t` ([`RunLog::at`]).
    pub fn index_at(&self, t: f64) -> usize {
        self.samples.partition_point(|s| s.t <= t).saturating_sub(1)
    }

    /// The time of the closest approach of the true head to the robot: the cycle of least d among
    /// those with a head known (the start when there is none).
    pub fn closest_approach_time(&self) -> f64 {
        self.samples
            .iter()
            .filter(|s| s.distance.is_finite())
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
            .map_or(0.0, |s| s.t)
    }

    /// The time of the strongest push (`None` without a push).
    pub fn peak_push_time(&self) -> Option<f64> {
        let norm = |s: &Sample| s.push.iter().map(|v| v * v).sum::<f64>();
        self.samples
            .iter()
            .filter(|s| norm(s) > 0.0)
            .max_by(|a, b| norm(a).total_cmp(&norm(b)))
            .map(|s| s.t)
    }
}

fn read_info(path: &Path) -> Result<RunInfo, RenderError> {
    let text = std::fs::read_to_string(path).map_err(|e| RenderError::io(path, e))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| RenderError::Format {
        file: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let field = |name: &str, expected: &str| RenderError::Format {
        file: path.to_path_buf(),
        message: format!("field `{name}`: expected {expected}"),
    };
    let str_field = |name: &str| {
        v.get(name)
            .and_then(|x| x.as_str())
            .map(String::from)
            .ok_or_else(|| field(name, "a string"))
    };
    let task_name = str_field("task")?;
    let task = Task::parse(&task_name).ok_or_else(|| field("task", "`tray` or `ironing`"))?;
    Ok(RunInfo {
        task,
        robot: PathBuf::from(str_field("robot")?),
        controller: str_field("controller")?,
        barrier: v
            .get("barrier")
            .and_then(|x| x.as_bool())
            .ok_or_else(|| field("barrier", "true or false"))?,
        scenario: str_field("scenario")?,
        seed: v
            .get("seed")
            .and_then(|x| x.as_u64())
            .ok_or_else(|| field("seed", "an unsigned integer"))?,
        completion_time_s: v.get("completion_time_s").and_then(|x| x.as_f64()),
    })
}

/// The columns of a CSV file by name.
struct Columns {
    file: PathBuf,
    index: HashMap<String, usize>,
}

impl Columns {
    fn new(file: &Path, header: &csv::StringRecord) -> Self {
        Self {
            file: file.to_path_buf(),
            index: header
                .iter()
                .enumerate()
                .map(|(i, h)| (h.to_string(), i))
                .collect(),
        }
    }

    fn get(&self, name: &str) -> Result<usize, RenderError> {
        self.index
            .get(name)
            .copied()
            .ok_or_else(|| RenderError::MissingColumn {
                file: self.file.clone(),
                column: name.to_string(),
            })
    }

    fn vec3(&self, prefix: &str) -> Result<[usize; 3], RenderError> {
        Ok([
            self.get(&format!("{prefix}_x"))?,
            self.get(&format!("{prefix}_y"))?,
            self.get(&format!("{prefix}_z"))?,
        ])
    }

    /// `prefix1`, `prefix2`, … as far as they go.
    fn numbered(&self, prefix: &str) -> Vec<usize> {
        (1..)
            .map_while(|i| self.index.get(&format!("{prefix}{i}")).copied())
            .collect()
    }
}

fn number(
    file: &Path,
    line: u64,
    record: &csv::StringRecord,
    i: usize,
) -> Result<f64, RenderError> {
    let cell = record.get(i).unwrap_or("");
    // Rust writes ∞ and NaN as `inf` and `NaN`, which `f64::from_str` reads back.
    cell.trim().parse::<f64>().map_err(|_| RenderError::Format {
        file: file.to_path_buf(),
        message: format!("line {line}, column {}: `{cell}` is not a number", i + 1),
    })
}

fn read_log(path: &Path) -> Result<Vec<Sample>, RenderError> {
    let mut reader = csv::Reader::from_path(path).map_err(|e| RenderError::csv(path, e))?;
    let header = reader
        .headers()
        .map_err(|e| RenderError::csv(path, e))?
        .clone();
    let c = Columns::new(path, &header);
    let q = c.numbered("q");
    if q.is_empty() {
        // The first column of the rendering's ([`tact_sim::run::RenderFields`]): a log written before them.
        return Err(RenderError::MissingColumn {
            file: path.to_path_buf(),
            column: "q1".into(),
        });
    }
    let tau = c.numbered("tau");
    let (t, phase, r, alpha, d) = (
        c.get("t")?,
        c.get("phase_time")?,
        c.get("r")?,
        c.get("alpha")?,
        c.get("d")?,
    );
    let (tool, xo, head) = (c.vec3("tool")?, c.vec3("xo")?, c.vec3("head")?);
    let hq = [
        c.get("head_qw")?,
        c.get("head_qx")?,
        c.get("head_qy")?,
        c.get("head_qz")?,
    ];
    let (believed, gaze) = (c.vec3("believed")?, c.vec3("believed_gaze")?);
    let (tracking, protective) = (c.get("tracking")?, c.get("protective")?);
    let (fo, push) = (c.vec3("fo")?, c.vec3("push")?);
    let k = [
        c.get("k_xx")?,
        c.get("k_yy")?,
        c.get("k_zz")?,
        c.get("k_xy")?,
        c.get("k_xz")?,
        c.get("k_yz")?,
    ];
    let mut samples = Vec::new();
    for (line, record) in reader.records().enumerate() {
        let record = record.map_err(|e| RenderError::csv(path, e))?;
        let line = line as u64 + 2;
        let n = |i: usize| number(path, line, &record, i);
        let v3 = |ix: [usize; 3]| -> Result<[f64; 3], RenderError> {
            Ok([n(ix[0])?, n(ix[1])?, n(ix[2])?])
        };
        samples.push(Sample {
            t: n(t)?,
            phase_time: n(phase)?,
            risk: n(r)?,
            phase_rate: n(alpha)?,
            distance: n(d)?,
            tool: v3(tool)?,
            closest_point: v3(xo)?,
            head: v3(head)?,
            head_orientation: [n(hq[0])?, n(hq[1])?, n(hq[2])?, n(hq[3])?],
            believed_head: v3(believed)?,
            believed_gaze: v3(gaze)?,
            tracking: n(tracking)?,
            protective: n(protective)?,
            repulsion: v3(fo)?,
            push: v3(push)?,
            stiffness: [n(k[0])?, n(k[1])?, n(k[2])?, n(k[3])?, n(k[4])?, n(k[5])?],
            q: q.iter().map(|&i| n(i)).collect::<Result<_, _>>()?,
            tau: tau.iter().map(|&i| n(i)).collect::<Result<_, _>>()?,
        });
    }
    if samples.is_empty() {
        return Err(RenderError::Format {
            file: path.to_path_buf(),
            message: "no rows: the run has no cycle to render".into(),
        });
    }
    Ok(samples)
}

fn read_reference(path: &Path) -> Result<Vec<[f64; 3]>, RenderError> {
    let mut reader = csv::Reader::from_path(path).map_err(|e| RenderError::csv(path, e))?;
    let header = reader
        .headers()
        .map_err(|e| RenderError::csv(path, e))?
        .clone();
    let tool = Columns::new(path, &header).vec3("tool")?;
    let mut points = Vec::new();
    for (line, record) in reader.records().enumerate() {
        let record = record.map_err(|e| RenderError::csv(path, e))?;
        let n = |i: usize| number(path, line as u64 + 2, &record, i);
        points.push([n(tool[0])?, n(tool[1])?, n(tool[2])?]);
    }
    Ok(points)
}

/// Writes `reference.csv`: the undisturbed run's tool path (`t, tool_x, tool_y, tool_z`), which a
/// rendering of the disturbed run draws.
pub fn write_reference(path: &Path, reference: &RunResult, dt: f64) -> Result<(), RenderError> {
    use std::io::Write;
    let file = std::fs::File::create(path).map_err(|e| RenderError::io(path, e))?;
    let mut w = std::io::BufWriter::new(file);
    let mut rows = || -> std::io::Result<()> {
        writeln!(w, "t,tool_x,tool_y,tool_z")?;
        for (i, p) in reference.tool_path.iter().enumerate() {
            writeln!(w, "{},{},{},{}", i as f64 * dt, p.x, p.y, p.z)?;
        }
        w.flush()
    };
    rows().map_err(|e| RenderError::io(path, e))
}
