//! `tact study` and `tact study merge` through the built binary.
use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{fails_with, tact, text};

fn out_dir(name: &str) -> PathBuf {
    common::out_dir("cli_study", name)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

const NOT_YET: &str = "is being integrated";

/// Columns that measure the machine (timings), not the simulation.
const TIMING: &[&str] = &["cycle_us_p50", "cycle_us_p99", "cycle_us_max", "wall_s"];

/// runs.csv as its header and rows, with the timing columns blanked.
fn runs(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(dir.join("runs.csv")).expect("runs.csv");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .zip(&header)
                .map(|(v, h)| {
                    if TIMING.contains(&h.as_str()) {
                        String::new()
                    } else {
                        v.to_string()
                    }
                })
                .collect()
        })
        .collect();
    (header, rows)
}

const STUDY: &[&str] = &[
    "study",
    "--tasks",
    "tray",
    "--controllers",
    "superposition",
    "--scenarios",
    "none,early-inattentive,late-attentive",
    "--seeds",
    "2",
];

fn study(extra: &[&str]) -> Output {
    let mut args = STUDY.to_vec();
    args.extend_from_slice(extra);
    tact(&args)
}

/// The metric plots a study writes.
const METRICS: &[&str] = &[
    "max_deviation_m",
    "min_head_distance_m",
    "completion_time_s",
    "final_error_m",
    "min_phase_rate",
    "risk_integral_s",
    "peak_torque_nm",
    "fallbacks",
    "saturated_steps",
    "joint_limit_violation_rad",
    "cycle_us_p50",
    "cycle_us_p99",
    "cycle_us_max",
];

fn non_empty(path: &Path) {
    let len = std::fs::metadata(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .len();
    assert!(len > 0, "{} is empty", path.display());
}

fn check_summary_and_plots(dir: &Path) {
    for f in [
        "runs.csv",
        "runs.json",
        "summary.csv",
        "summary.md",
        "study.json",
    ] {
        non_empty(&dir.join(f));
    }
    for m in METRICS {
        non_empty(&dir.join("plots").join(format!("{m}.svg")));
        let png = std::fs::read(dir.join("plots").join(format!("{m}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{m}.png is a PNG");
    }
}

#[test]
fn two_shards_merged_equal_the_whole_study() {
    let whole = out_dir("whole");
    let o = study(&["--out", s(&whole)]);
    assert!(o.status.success(), "{}", text(&o));
    check_summary_and_plots(&whole);
    let (header, all) = runs(&whole);
    assert_eq!(
        all.len(),
        6,
        "1 task x 1 controller x 3 scenarios x 2 seeds"
    );

    let shards: Vec<PathBuf> = (0..2).map(|i| out_dir(&format!("shard{i}"))).collect();
    for (i, dir) in shards.iter().enumerate() {
        let shard = format!("{i}/2");
        let o = study(&["--shard", &shard, "--jobs", "1", "--out", s(dir)]);
        assert!(o.status.success(), "{}", text(&o));
        let (h, rows) = runs(dir);
        assert_eq!(h, header);
        assert_eq!(rows.len(), 3, "every other job");
        assert!(
            !dir.join("summary.csv").exists(),
            "a shard writes its runs only"
        );
    }
    let merged = out_dir("merged");
    let o = tact(&[
        "study",
        "merge",
        s(&shards[1]),
        s(&shards[0]),
        "--out",
        s(&merged),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    check_summary_and_plots(&merged);
    let (h, rows) = runs(&merged);
    assert_eq!(h, header);
    assert_eq!(
        rows, all,
        "the merged shards are the whole study, row for row"
    );
    let sum = |d: &Path| {
        let t = std::fs::read_to_string(d.join("summary.csv")).unwrap();
        t.lines().count()
    };
    assert_eq!(sum(&merged), sum(&whole));

    // A shard given twice is refused, naming the run.
    let again = out_dir("again");
    let o = tact(&[
        "study",
        "merge",
        s(&shards[0]),
        s(&shards[0]),
        "--out",
        s(&again),
    ]);
    assert!(!o.status.success());
    assert!(text(&o).contains("is in both"), "{}", text(&o));

    // A runs.csv whose columns differ is refused, naming them.
    let odd = out_dir("odd");
    std::fs::create_dir_all(&odd).unwrap();
    let t = std::fs::read_to_string(shards[1].join("runs.csv")).unwrap();
    let changed: String = t
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == 0 {
                format!("{l},colour\n")
            } else {
                format!("{l},red\n")
            }
        })
        .collect();
    std::fs::write(odd.join("runs.csv"), changed).unwrap();
    let o = tact(&["study", "merge", s(&shards[0]), s(&odd), "--out", s(&again)]);
    assert!(!o.status.success());
    assert!(
        text(&o).contains("columns do not match") && text(&o).contains("colour"),
        "{}",
        text(&o)
    );
    // A folder that is no study is refused.
    let o = tact(&["study", "merge", s(&again), "--out", s(&again)]);
    assert!(!o.status.success());
    assert!(text(&o).contains("no runs.csv"), "{}", text(&o));
}

#[test]
fn study_summary_has_a_row_per_task_controller_scenario() {
    let dir = out_dir("summary");
    let o = tact(&[
        "study",
        "--tasks",
        "ironing",
        "--controllers",
        "superposition",
        "--scenarios",
        "none,push-parallel,push-vertical",
        "--push-force",
        "12",
        "--out",
        s(&dir),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    check_summary_and_plots(&dir);
    let summary = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let header = summary.lines().next().unwrap();
    for col in [
        "task",
        "controller",
        "scenario",
        "max_deviation_m_mean",
        "max_deviation_m_min",
        "max_deviation_m_max",
        "cycle_us_p99_mean",
    ] {
        assert!(
            header.split(',').any(|h| h == col),
            "summary.csv lacks {col}"
        );
    }
    assert_eq!(summary.lines().count(), 4, "header and 3 rows: {summary}");
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(
        md.contains("### ironing") && md.contains("| push-vertical | superposition |"),
        "{md}"
    );
    let (header, rows) = runs(&dir);
    let force = header.iter().position(|h| h == "push_force_n").unwrap();
    assert_eq!(rows[1][force], "12.0", "{rows:?}");
    let svg = std::fs::read_to_string(dir.join("plots/max_deviation_m.svg")).unwrap();
    for t in ["max deviation [m]", "superposition", "ironing", "scenario"] {
        assert!(svg.contains(t), "the plot lacks `{t}`");
    }
}

#[test]
fn study_of_both_modes() {
    let dir = out_dir("modes");
    let o = tact(&[
        "study",
        "--tasks",
        "tray",
        "--controllers",
        "superposition,qp-strict",
        "--scenarios",
        "none,late-inattentive",
        "--barrier",
        "--out",
        s(&dir),
    ]);
    if !o.status.success() && text(&o).contains(NOT_YET) {
        println!("skipped: mode (b) {NOT_YET}");
        return;
    }
    assert!(o.status.success(), "{}", text(&o));
    let (header, rows) = runs(&dir);
    let c = header.iter().position(|h| h == "controller").unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r[c].as_str()).collect();
    assert_eq!(
        names,
        [
            "superposition",
            "superposition",
            "qp-strict+barrier",
            "qp-strict+barrier"
        ]
    );
}

/// `--rate`: every run at 1/HZ, the rate in study.json; shards of studies at different rates do not
/// merge.
#[test]
fn study_at_another_control_rate() {
    let dir = out_dir("rate");
    let o = tact(&[
        "study",
        "--tasks",
        "tray",
        "--controllers",
        "superposition",
        "--scenarios",
        "none",
        "--rate",
        "500",
        "--out",
        s(&dir),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("study.json")).unwrap()).unwrap();
    assert_eq!(info["rate_hz"], 500.0);
    let (header, rows) = runs(&dir);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let steps: f64 = rows[0][col("steps")].parse().unwrap();
    let simulated: f64 = rows[0][col("simulated_s")].parse().unwrap();
    assert!((simulated - steps * 0.002).abs() < 1e-9);
    assert!(
        std::fs::read_to_string(dir.join("summary.md"))
            .unwrap()
            .contains("--rate 500")
    );
    let other = out_dir("rate_1000");
    let o = tact(&[
        "study",
        "--tasks",
        "tray",
        "--controllers",
        "superposition",
        "--scenarios",
        "none",
        "--shard",
        "0/1",
        "--out",
        s(&other),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    fails_with(
        &[
            "study",
            "merge",
            s(&dir),
            s(&other),
            "--out",
            s(&out_dir("rate_merged")),
        ],
        &["different studies", "rate"],
    );
}

#[test]
fn bad_study_arguments_list_the_valid_values() {
    let out = out_dir("never");
    let o = s(&out);
    fails_with(
        &[
            "study",
            "--controllers",
            "superposition",
            "--scenarios",
            "none,juggle",
            "--out",
            o,
        ],
        &[
            "juggle",
            "early-inattentive",
            "push-vertical",
            "tracking-dropout",
        ],
    );
    fails_with(
        &[
            "study",
            "--controllers",
            "superposition,pid",
            "--scenarios",
            "none",
            "--out",
            o,
        ],
        &[
            "pid",
            "superposition",
            "qp-strict",
            "qp-weighted",
            "qp-strict+barrier",
        ],
    );
    fails_with(
        &[
            "study",
            "--tasks",
            "tray,dishes",
            "--controllers",
            "superposition",
            "--scenarios",
            "none",
            "--out",
            o,
        ],
        &["dishes", "tray", "ironing"],
    );
    fails_with(
        &[
            "study",
            "--controllers",
            "superposition",
            "--scenarios",
            "none",
            "--shard",
            "2/2",
            "--out",
            o,
        ],
        &["0 ≤ i < n"],
    );
    fails_with(
        &[
            "study",
            "--controllers",
            "superposition",
            "--scenarios",
            "none",
            "--seeds",
            "0",
            "--out",
            o,
        ],
        &["1..=1000"],
    );
    fails_with(
        &[
            "study",
            "--controllers",
            "superposition",
            "--scenarios",
            "none,none",
            "--out",
            o,
        ],
        &["listed twice"],
    );
    fails_with(
        &[
            "study",
            "--controllers",
            "superposition",
            "--scenarios",
            "none",
            "--barrier",
            "--out",
            o,
        ],
        &["--barrier", "qp-strict"],
    );
    fails_with(
        &[
            "study",
            "--controllers",
            "superposition",
            "--scenarios",
            "push",
            "--push-force",
            "900",
            "--out",
            o,
        ],
        &["[0, 200]"],
    );
    fails_with(
        &["study", "--scenarios", "none", "--out", o],
        &["--controllers"],
    );
    fails_with(&["study", "merge", "--out", o], &["DIR"]);
}

/// study.json says what was compared: the robot (with a digest of its URDF), every strategy's
/// parameters, every scenario's, and the commit.
#[test]
fn study_json_records_what_a_rerun_needs() {
    let out = out_dir("records");
    let o = tact(&[
        "study",
        "--tasks",
        "tray",
        "--controllers",
        "impedance,ssm,task-only",
        "--stiffness",
        "500",
        "--scenarios",
        "none,scenarios/late-inattentive.toml",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    let robot = &info["robot"];
    assert!(robot["urdf"].as_str().unwrap().ends_with("wam7.urdf"));
    assert_eq!(robot["urdf_fnv1a64"].as_str().unwrap().len(), 16);
    assert_eq!(robot["armature"].as_array().unwrap().len(), 7);
    let strategies = info["strategies"].as_array().unwrap();
    assert_eq!(strategies.len(), 3);
    assert_eq!(strategies[0]["label"], "impedance");
    assert_eq!(strategies[0]["params"]["stiffness"], 500.0);
    assert_eq!(
        strategies[1]["params"]["separation"]["reaction_time_s"],
        0.06
    );
    assert_eq!(strategies[2]["params"]["kind"], "task-only");
    assert!(info["scenario_details"][0]["scenario"].is_object());
    assert_eq!(info["scenario_details"][0]["label"], "none");
    let file = &info["scenario_details"][1];
    assert_eq!(
        file["content"].as_str().unwrap(),
        std::fs::read_to_string("scenarios/late-inattentive.toml").unwrap(),
        "study.json holds the scenario file's text"
    );
    assert!(
        file["file"]
            .as_str()
            .unwrap()
            .ends_with("late-inattentive.toml")
    );
    let commit = info["commit"].as_str().unwrap();
    assert!(commit == "unknown" || commit.len() >= 40, "{commit}");
    fails_with(
        &[
            "study",
            "--tasks",
            "tray",
            "--controllers",
            "ssm",
            "--stiffness",
            "500",
            "--scenarios",
            "none",
            "--out",
            s(&out),
        ],
        &["--stiffness applies to the `impedance` controller only"],
    );
}

/// `--stiffness` takes a list: each value its own `impedance@κ` controller, and the study writes the
/// safety–task trade-off (tradeoff.csv, tradeoff.md, plots/tradeoff.svg|png) with the task-quality
/// columns in runs.csv; a bad item names what is expected.
#[test]
fn a_stiffness_list_draws_the_tradeoff() {
    let dir = out_dir("tradeoff");
    let o = tact(&[
        "study",
        "--tasks",
        "tray",
        "--controllers",
        "superposition,impedance",
        "--stiffness",
        "100,800",
        "--scenarios",
        "early-inattentive",
        "--out",
        s(&dir),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let (header, rows) = runs(&dir);
    let controller = header.iter().position(|h| h == "controller").unwrap();
    let labels: Vec<&str> = rows.iter().map(|r| r[controller].as_str()).collect();
    assert_eq!(labels, ["superposition", "impedance@100", "impedance@800"]);
    for col in [
        "task_success",
        "mahalanobis_integral_s",
        "tray_max_tilt_deg",
    ] {
        assert!(header.iter().any(|h| h == col), "runs.csv lacks {col}");
    }
    let md = std::fs::read_to_string(dir.join("tradeoff.md")).unwrap();
    assert!(md.contains("| tray | impedance@800 |"), "{md}");
    assert!(md.contains("tray / superposition:"), "{md}");
    let csv = std::fs::read_to_string(dir.join("tradeoff.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    assert!(dir.join("plots/tradeoff.svg").exists() && dir.join("plots/tradeoff.png").exists());
    fails_with(
        &[
            "study",
            "--controllers",
            "impedance",
            "--stiffness",
            "100,soft",
            "--scenarios",
            "none",
            "--out",
            s(&dir),
        ],
        &["`soft` is not a stiffness", "`sweep`"],
    );
}
