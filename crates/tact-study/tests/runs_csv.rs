//! A runs.csv holding a value no run writes (NaN, or an overflowing number that reads as ∞) is refused
//! with its row and column; found by tact-fuzz (issue 14), where such rows reached the summary.
use tact_study::{RunRecord, StudyError, record};

#[test]
fn nan_and_overflowing_values_are_refused() {
    let dir = std::env::temp_dir().join(format!("tact-study-runs-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("runs.csv");
    let good = RunRecord {
        task: "tray".into(),
        controller: "qp-strict".into(),
        scenario: "none".into(),
        min_head_distance_m: f64::INFINITY,
        ..RunRecord::default()
    };
    record::write_runs_csv(&path, std::slice::from_ref(&good)).unwrap();
    assert_eq!(
        record::read_runs_csv(&path).unwrap(),
        std::slice::from_ref(&good)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let columns = record::run_columns();
    for (column, value) in [
        ("wall_s", "1e309"),
        ("peak_torque_nm", "NaN"),
        ("min_head_distance_m", "-inf"),
    ] {
        let k = columns.iter().position(|c| c == column).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let mut fields: Vec<&str> = lines[1].split(',').collect();
        fields[k] = value;
        lines[1] = fields.join(",");
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        let e = record::read_runs_csv(&path).unwrap_err();
        assert!(
            matches!(&e, StudyError::Value { row: 2, column: c, .. } if *c == column),
            "{column}: {e:?}"
        );
        assert!(e.to_string().contains("row 2"), "{e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
