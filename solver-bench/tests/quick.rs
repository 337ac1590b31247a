//! The `--quick` path end to end: records the two runs into a fresh folder, measures the quick
//! subset, and checks the Markdown, the JSON (every row with finite numbers) and the recordings.
use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;
use solver_bench::bench::core_rows;
use solver_bench::format::{ConeBlock, FORMAT};
use solver_bench::record::{self, RUNS};

fn scratch_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("solver-bench-quick-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn finite(v: &Value) -> bool {
    v.as_f64().is_some_and(f64::is_finite)
}

#[test]
fn quick_run_reports_every_row_with_finite_numbers() {
    let dir = scratch_dir();
    let recordings = dir.join("recordings");
    let json = dir.join("out.json");
    let out = Command::new(env!("CARGO_BIN_EXE_solver-bench"))
        .arg("--quick")
        .arg("--recordings")
        .arg(&recordings)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "stdout:\n{stdout}\nstderr:\n{stderr}");
    for heading in [
        "| tact RNEA (kinematics + dynamics) |",
        "## Ratios",
        "## Fast paths",
        "## Active constraints",
        "## OSQP against Clarabel",
        "Machine: ",
    ] {
        assert!(stdout.contains(heading), "{heading} missing:\n{stdout}");
    }

    let report: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["quick"], Value::Bool(true));
    let rows = report["rows"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["name"].as_str().unwrap()).collect();
    for name in core_rows() {
        assert!(
            names.contains(&name.as_str()),
            "row {name} missing: {names:?}"
        );
    }
    assert!(
        names.iter().any(|n| n.starts_with("clarabel/")),
        "{names:?}"
    );
    assert!(names.iter().any(|n| n.starts_with("osqp/")), "{names:?}");
    for row in rows {
        for key in ["p50_us", "p99_us", "p999_us", "max_us"] {
            assert!(finite(&row[key]), "{row}");
        }
        assert!(row["count"].as_u64().unwrap() > 0, "{row}");
        let (p50, p99, p999, max) = (
            row["p50_us"].as_f64().unwrap(),
            row["p99_us"].as_f64().unwrap(),
            row["p999_us"].as_f64().unwrap(),
            row["max_us"].as_f64().unwrap(),
        );
        assert!(
            0.0 < p50 && p50 <= p99 && p99 <= p999 && p999 <= max,
            "{row}"
        );
        let name = row["name"].as_str().unwrap();
        if name.starts_with("clarabel/") || name.starts_with("osqp") {
            assert!(row["max_iterations"].as_u64().unwrap() > 0, "{row}");
        }
    }
    let allocations = report["allocations"].as_array().unwrap();
    assert_eq!(allocations.len(), rows.len());
    assert!(allocations.iter().all(|a| finite(&a["per_call_mean"])));
    assert_eq!(report["checks"]["allocations_counted"], Value::Bool(true));
    // The mode (a) cycle and the RNEA calls allocate nothing.
    for name in [
        "cycle/mode-a",
        "rnea/tact",
        "rnea/mujoco",
        "crba/tact",
        "crba/mujoco",
    ] {
        let a = allocations.iter().find(|a| a["name"] == name).unwrap();
        assert_eq!(a["per_call_max"].as_u64(), Some(0), "{a}");
    }
    let ratios = report["ratios"].as_array().unwrap();
    assert!(ratios.len() >= 5);
    assert!(
        ratios
            .iter()
            .all(|r| finite(&r["p50"]) && finite(&r["p99"])),
        "{ratios:?}"
    );
    assert!(!report["machine"]["cpu"].as_str().unwrap().is_empty());
    assert!(report["machine"]["cores"].as_u64().unwrap() >= 1);
    assert_eq!(report["fast_paths"].as_array().unwrap().len(), 2);
    assert_eq!(report["active"].as_array().unwrap().len(), 2 * RUNS.len());
    assert!(!report["agreement"].as_array().unwrap().is_empty());
    // The replay reproduces the recorded run exactly: same code, same inputs.
    assert!(report["checks"]["replay_max_dtau_nm"].as_f64().unwrap() < 1e-9);
    assert!(report["checks"]["clarabel_replay_max_dx"].as_f64().unwrap() < 1e-9);
    assert!(report["checks"]["rnea_max_diff_nm"].as_f64().unwrap() < 1e-9);
    assert!(report["checks"]["mass_matrix_max_diff"].as_f64().unwrap() < 1e-12);

    // The recordings: the documented format, consistent QPs, constraints binding somewhere.
    let recs = record::load_all(&recordings).unwrap();
    let mut binding = 0;
    for rec in &recs {
        assert_eq!(rec.format, FORMAT);
        assert!(!rec.cycles.is_empty() && !rec.qp_cycles.is_empty());
        binding += rec.qp_cycles.iter().filter(|c| c.binding).count();
        for qc in &rec.qp_cycles {
            assert_eq!(qc.input.q, rec.cycles[qc.k].q);
            for qp in qc.strict.iter().chain(&qc.weighted) {
                let rows: usize = qp.cones.iter().map(|c| c.dim()).sum();
                assert_eq!(rows, qp.m);
                assert_eq!((qp.q.len(), qp.b.len(), qp.l.len()), (qp.n, qp.m, qp.m));
                assert_eq!(qp.P.colptr.len(), qp.n + 1);
                assert_eq!(qp.A.colptr.len(), qp.n + 1);
                assert_eq!(qp.u, qp.b);
                let mut row = 0;
                for c in &qp.cones {
                    for _ in 0..c.dim() {
                        match c {
                            ConeBlock::Zero(_) => assert_eq!(qp.l[row], qp.b[row]),
                            ConeBlock::Nonnegative(_) => assert_eq!(qp.l[row], -1e30),
                        }
                        row += 1;
                    }
                }
            }
        }
    }
    assert!(binding > 0, "no recorded cycle where a constraint binds");
    let _ = std::fs::remove_dir_all(&dir);
}
