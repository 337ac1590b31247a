//! Demonstrations and reproduced trajectories as CSV.
//!
//! # Demonstrations
//! A header line, then one row per sample, the rows of a demonstration contiguous and in time order:
//!
//! ```text
//! demo,t,x,y[,z][,vx,vy[,vz]][,ax,ay[,az]][,qw,qx,qy,qz]
//! ```
//!
//! Columns may come in any order; `run` is accepted for `demo` (so a reproduction file reads back as
//! demonstrations). `demo` is a label (any text without a comma); every other field is a number. Blank lines
//! and lines starting with `#` are skipped. Each demonstration's dt is (t_last − t_first)/(T − 1); its steps
//! must lie within ±50 % of the median step, and the demonstrations' periods within 1 % of their mean. Velocities and
//! accelerations that are absent are computed as numpy's `gradient` ([`crate::derivatives`]). Quaternions are
//! (w, x, y, z), of unit norm within 0.01, and are normalised.
//!
//! Errors name the file and the 1-based line, and the column where one is at fault (see [`SkillError`]).
//!
//! # Trajectories
//! `run,t,x,y[,z],vx,vy[,vz],ax,ay[,az][,qw,qx,qy,qz]`, t the clock time n·dt, the orientation columns when
//! the model has orientations (the demonstrated orientation at the step's phase time).

use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::Path;

use crate::demonstration::Demonstration;
use crate::error::{Origin, Result, SkillError};
use crate::model::SkillModel;
use crate::reproduce::Trajectory;

const KNOWN: [&str; 15] = [
    "demo", "t", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "qw", "qx", "qy", "qz",
];

/// Reads demonstrations from a CSV file.
pub fn read_demos(path: impl AsRef<Path>) -> Result<Vec<Demonstration>> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SkillError::Io {
        file: file.clone(),
        source: e,
    })?;
    parse_demos(&text, &file)
}

/// Reads demonstrations from several CSV files; they must all have the same dimension.
pub fn read_demos_files<P: AsRef<Path>>(paths: &[P]) -> Result<Vec<Demonstration>> {
    let mut all: Vec<Demonstration> = Vec::new();
    for p in paths {
        let demos = read_demos(p)?;
        if let (Some(first), Some(d)) = (all.first(), demos.first())
            && first.dim() != d.dim()
        {
            return Err(SkillError::DimensionMismatch {
                file: d.origin.file.clone(),
                line: d.origin.line,
                demo: d.label.clone(),
                expected: first.dim(),
                found: d.dim(),
            });
        }
        all.extend(demos);
    }
    Ok(all)
}

struct Columns {
    count: usize,
    demo: usize,
    t: usize,
    pos: Vec<usize>,
    vel: Option<Vec<usize>>,
    acc: Option<Vec<usize>>,
    quat: Option<[usize; 4]>,
    names: Vec<String>,
}

fn parse_header(line: &str, lineno: usize, file: &str) -> Result<Columns> {
    let names: Vec<String> = line.split(',').map(|s| s.trim().to_string()).collect();
    let mut index = [usize::MAX; 15];
    for (p, raw) in names.iter().enumerate() {
        let name = if raw == "run" { "demo" } else { raw.as_str() };
        let Some(k) = KNOWN.iter().position(|n| *n == name) else {
            return Err(SkillError::UnknownColumn {
                file: file.to_string(),
                line: lineno,
                column: raw.clone(),
                position: p + 1,
            });
        };
        if index[k] != usize::MAX {
            return Err(SkillError::DuplicateColumn {
                file: file.to_string(),
                line: lineno,
                column: raw.clone(),
                position: p + 1,
            });
        }
        index[k] = p;
    }
    let has = |n: &str| index[KNOWN.iter().position(|k| *k == n).unwrap()] != usize::MAX;
    let at = |n: &str| index[KNOWN.iter().position(|k| *k == n).unwrap()];
    let missing = |column: &str, reason: &str| SkillError::MissingColumn {
        file: file.to_string(),
        line: lineno,
        column: column.to_string(),
        reason: reason.to_string(),
    };
    for n in ["demo", "t", "x", "y"] {
        if !has(n) {
            return Err(missing(n, "the header must have demo,t,x,y[,z]"));
        }
    }
    let dim = if has("z") { 3 } else { 2 };
    let axes: &[&str] = if dim == 3 {
        &["x", "y", "z"]
    } else {
        &["x", "y"]
    };
    let group = |prefix: &str, what: &str| -> Result<Option<Vec<usize>>> {
        let names: Vec<String> = axes.iter().map(|a| format!("{prefix}{a}")).collect();
        if dim == 2 && has(&format!("{prefix}z")) {
            return Err(missing(
                "z",
                &format!("{prefix}z is given, so the positions need z"),
            ));
        }
        let present: Vec<bool> = names.iter().map(|n| has(n)).collect();
        if present.iter().all(|p| !p) {
            return Ok(None);
        }
        if let Some(k) = present.iter().position(|p| !p) {
            return Err(missing(
                &names[k],
                &format!("{what} columns come as a group: {}", names.join(",")),
            ));
        }
        Ok(Some(names.iter().map(|n| at(n)).collect()))
    };
    let vel = group("v", "velocity")?;
    let acc = group("a", "acceleration")?;
    let qn = ["qw", "qx", "qy", "qz"];
    let quat = if qn.iter().all(|n| !has(n)) {
        None
    } else if let Some(n) = qn.iter().find(|n| !has(n)) {
        return Err(missing(
            n,
            "quaternion columns come as a group: qw,qx,qy,qz",
        ));
    } else {
        Some(qn.map(at))
    };
    Ok(Columns {
        count: names.len(),
        demo: at("demo"),
        t: at("t"),
        pos: axes.iter().map(|a| at(a)).collect(),
        vel,
        acc,
        quat,
        names,
    })
}

struct Building {
    label: String,
    first_line: usize,
    lines: Vec<usize>,
    t: Vec<f64>,
    pos: Vec<f64>,
    vel: Vec<f64>,
    acc: Vec<f64>,
    quat: Vec<[f64; 4]>,
}

/// Parses demonstrations from CSV text; `file` names the source in errors.
pub fn parse_demos(text: &str, file: &str) -> Result<Vec<Demonstration>> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(SkillError::EmptyFile {
            file: file.to_string(),
        });
    };
    let cols = parse_header(header, header_line, file)?;
    let dim = cols.pos.len();
    let mut done: Vec<Building> = Vec::new();
    let mut seen: HashSet<String> = HashSet::new();
    let mut cur: Option<Building> = None;
    let mut fields: Vec<&str> = Vec::with_capacity(cols.count);
    for (lineno, line) in lines {
        fields.clear();
        fields.extend(line.split(',').map(|s| s.trim()));
        if fields.len() != cols.count {
            return Err(SkillError::FieldCount {
                file: file.to_string(),
                line: lineno,
                expected: cols.count,
                found: fields.len(),
            });
        }
        let num = |c: usize| -> Result<f64> {
            let text = fields[c];
            let v: f64 = text.parse().map_err(|_| SkillError::NotANumber {
                file: file.to_string(),
                line: lineno,
                column: cols.names[c].clone(),
                position: c + 1,
                text: text.to_string(),
            })?;
            if !v.is_finite() {
                return Err(SkillError::NonFinite {
                    file: file.to_string(),
                    line: lineno,
                    column: cols.names[c].clone(),
                    position: c + 1,
                    value: v,
                });
            }
            Ok(v)
        };
        let label = fields[cols.demo];
        if cur.as_ref().is_none_or(|b| b.label != label) {
            if seen.contains(label) {
                return Err(SkillError::DemoNotContiguous {
                    file: file.to_string(),
                    line: lineno,
                    demo: label.to_string(),
                });
            }
            seen.insert(label.to_string());
            if let Some(b) = cur.take() {
                done.push(b);
            }
            cur = Some(Building {
                label: label.to_string(),
                first_line: lineno,
                lines: Vec::new(),
                t: Vec::new(),
                pos: Vec::new(),
                vel: Vec::new(),
                acc: Vec::new(),
                quat: Vec::new(),
            });
        }
        let b = cur.as_mut().expect("a demo is being built");
        let t = num(cols.t)?;
        if let Some(&prev) = b.t.last()
            && t <= prev
        {
            return Err(SkillError::NonIncreasingTime {
                file: file.to_string(),
                line: lineno,
                demo: b.label.clone(),
                t,
                previous: prev,
            });
        }
        b.t.push(t);
        b.lines.push(lineno);
        for &c in &cols.pos {
            b.pos.push(num(c)?);
        }
        if let Some(v) = &cols.vel {
            for &c in v {
                b.vel.push(num(c)?);
            }
        }
        if let Some(a) = &cols.acc {
            for &c in a {
                b.acc.push(num(c)?);
            }
        }
        if let Some(q) = &cols.quat {
            let q = [num(q[0])?, num(q[1])?, num(q[2])?, num(q[3])?];
            let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 0.01 {
                return Err(SkillError::NotUnitQuaternion {
                    file: file.to_string(),
                    line: lineno,
                    norm,
                });
            }
            b.quat.push(q);
        }
    }
    if let Some(b) = cur.take() {
        done.push(b);
    }
    if done.is_empty() {
        return Err(SkillError::NoSamples {
            file: file.to_string(),
            line: header_line,
        });
    }
    done.into_iter()
        .map(|b| finish(b, file, dim, &cols))
        .collect()
}

fn finish(b: Building, file: &str, dim: usize, cols: &Columns) -> Result<Demonstration> {
    let n = b.t.len();
    if n < 2 {
        return Err(SkillError::SingleSample {
            file: file.to_string(),
            line: b.first_line,
            demo: b.label,
        });
    }
    let dt = (b.t[n - 1] - b.t[0]) / (n - 1) as f64;
    let mut steps: Vec<f64> = b.t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    for k in 1..n {
        let step = b.t[k] - b.t[k - 1];
        if !(step >= 0.5 * median && step <= 1.5 * median) {
            return Err(SkillError::IrregularSampling {
                file: file.to_string(),
                line: b.lines[k],
                demo: b.label,
                step,
                dt: median,
            });
        }
    }
    let origin = Origin {
        file: file.to_string(),
        line: b.first_line,
    };
    let mut d = Demonstration::with_origin(b.label, origin, dim, dt, b.pos)?;
    if cols.vel.is_some() {
        d = d.with_velocity(b.vel)?;
    }
    if cols.acc.is_some() {
        d = d.with_acceleration(b.acc)?;
    }
    if cols.quat.is_some() {
        d = d.with_orientation(b.quat)?;
    }
    // Finite positions can still differentiate to ±∞ (1e308 m, or samples 1e-300 s apart), and
    // learning divides by what they give.
    for (column, series) in [
        ("velocity", d.velocity()),
        ("acceleration", d.acceleration()),
    ] {
        if let Some(k) = series.iter().position(|v| !v.is_finite()) {
            return Err(SkillError::NonFinite {
                file: file.to_string(),
                line: b.lines[(k / dim).min(n - 1)],
                column: format!("{} {column} (derived from x)", axes(dim)[k % dim]),
                position: k % dim,
                value: series[k],
            });
        }
    }
    Ok(d)
}

fn axes(dim: usize) -> &'static [&'static str] {
    if dim == 3 {
        &["x", "y", "z"]
    } else {
        &["x", "y"]
    }
}

/// Demonstrations as CSV text (t = n·dt; recorded velocities and accelerations written when every demo has
/// them; orientations when every demo has them). Numbers in shortest round-trip form (`{:?}`: exponent notation for very small
/// or large magnitudes).
pub fn demos_to_csv(demos: &[Demonstration]) -> String {
    let dim = demos.first().map_or(3, |d| d.dim());
    let vel = !demos.is_empty() && demos.iter().all(|d| d.recorded_velocity().is_some());
    let acc = !demos.is_empty() && demos.iter().all(|d| d.recorded_acceleration().is_some());
    let quat = !demos.is_empty() && demos.iter().all(|d| d.orientation().is_some());
    let mut header = vec!["demo".to_string(), "t".to_string()];
    header.extend(axes(dim).iter().map(|a| a.to_string()));
    if vel {
        header.extend(axes(dim).iter().map(|a| format!("v{a}")));
    }
    if acc {
        header.extend(axes(dim).iter().map(|a| format!("a{a}")));
    }
    if quat {
        header.extend(["qw", "qx", "qy", "qz"].map(String::from));
    }
    let mut s = header.join(",");
    s.push('\n');
    for d in demos {
        for n in 0..d.samples() {
            let _ = write!(s, "{},{:?}", d.label, n as f64 * d.dt());
            let row = |s: &mut String, v: &[f64]| {
                for x in &v[n * dim..(n + 1) * dim] {
                    let _ = write!(s, ",{x:?}");
                }
            };
            row(&mut s, d.position());
            if vel {
                row(&mut s, d.recorded_velocity().expect("checked"));
            }
            if acc {
                row(&mut s, d.recorded_acceleration().expect("checked"));
            }
            if quat {
                let q = d.orientation().expect("checked")[n];
                let _ = write!(s, ",{:?},{:?},{:?},{:?}", q[0], q[1], q[2], q[3]);
            }
            s.push('\n');
        }
    }
    s
}

/// Writes demonstrations as CSV.
pub fn write_demos(path: impl AsRef<Path>, demos: &[Demonstration]) -> Result<()> {
    write(path.as_ref(), &demos_to_csv(demos))
}

/// Reproduced trajectories as CSV text; runs numbered from 0.
pub fn trajectories_to_csv(runs: &[Trajectory], model: Option<&SkillModel>) -> String {
    let dim = runs.first().map_or(3, |r| r.dim);
    let quat = model.is_some_and(|m| m.orientations().is_some());
    let mut header = vec!["run".to_string(), "t".to_string()];
    header.extend(axes(dim).iter().map(|a| a.to_string()));
    header.extend(axes(dim).iter().map(|a| format!("v{a}")));
    header.extend(axes(dim).iter().map(|a| format!("a{a}")));
    if quat {
        header.extend(["qw", "qx", "qy", "qz"].map(String::from));
    }
    let mut s = header.join(",");
    s.push('\n');
    for (r, run) in runs.iter().enumerate() {
        for n in 0..run.steps() {
            let _ = write!(s, "{r},{:?}", run.time[n]);
            for series in [&run.position, &run.velocity, &run.acceleration] {
                for x in &series[n * dim..(n + 1) * dim] {
                    let _ = write!(s, ",{x:?}");
                }
            }
            if let Some(q) = model.and_then(|m| m.orientation_at(run.phase[n])) {
                let _ = write!(s, ",{:?},{:?},{:?},{:?}", q[0], q[1], q[2], q[3]);
            }
            s.push('\n');
        }
    }
    s
}

/// Writes reproduced trajectories as CSV.
pub fn write_trajectories(
    path: impl AsRef<Path>,
    runs: &[Trajectory],
    model: Option<&SkillModel>,
) -> Result<()> {
    write(path.as_ref(), &trajectories_to_csv(runs, model))
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| SkillError::Io {
        file: path.display().to_string(),
        source: e,
    })
}
