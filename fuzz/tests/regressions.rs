//! Every input the fuzzer found to crash a loader or to be accepted with a non-finite result, kept in
//! `fuzz/regressions/` and replayed: each must now be refused with an error, or (the near-zero basis
//! variance, whose weights now go to the nearest state) accepted with every value finite.
use std::path::{Path, PathBuf};

use tact_fuzz::Outcome;
use tact_fuzz::files::{exec_demos, exec_merge, exec_model, exec_recording, exec_urdf};

/// A study bundle as the study target saves it: `==> a/runs.csv <==` headers before each file.
fn unbundle(text: &str, dir: &Path) -> Vec<PathBuf> {
    let _ = std::fs::remove_dir_all(dir);
    let mut current: Option<(PathBuf, String)> = None;
    let write = |c: Option<(PathBuf, String)>| {
        if let Some((p, body)) = c {
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, body.strip_suffix('\n').unwrap_or(&body)).unwrap();
        }
    };
    for line in text.split_inclusive('\n') {
        if let Some(name) = line
            .strip_prefix("==> ")
            .and_then(|l| l.trim_end().strip_suffix(" <=="))
        {
            write(current.take());
            if !name.ends_with("(absent)") {
                current = Some((dir.join(name), String::new()));
            }
        } else if let Some((_, body)) = &mut current {
            body.push_str(line);
        }
    }
    write(current);
    vec![dir.join("a"), dir.join("b")]
}

#[test]
fn every_kept_crash_is_refused() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("regressions");
    let scratch =
        std::env::temp_dir().join(format!("tact-fuzz-regressions-{}", std::process::id()));
    let mut seen = 0;
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let bytes = std::fs::read(&path).unwrap();
        let outcome = if name.starts_with("urdf-wam") {
            exec_urdf(&bytes, 0, &scratch)
        } else if name.starts_with("demos-csv") {
            exec_demos(&bytes, 0, &scratch)
        } else if name.starts_with("model-json") {
            exec_model(&bytes, 0, &scratch)
        } else if name.starts_with("recording") {
            exec_recording(&bytes, 0, &scratch)
        } else if name.starts_with("study-merge") {
            exec_merge(&unbundle(&String::from_utf8_lossy(&bytes), &scratch))
        } else {
            panic!("{name}: no target for this file");
        };
        println!("{name}: {outcome:?}");
        let accepted_finite = name.contains("variance") && outcome == Outcome::Ok;
        assert!(
            matches!(outcome, Outcome::Err(_)) || accepted_finite,
            "{name}: {outcome:?}"
        );
        seen += 1;
    }
    let _ = std::fs::remove_dir_all(&scratch);
    assert!(seen >= 8, "{seen} kept inputs");
}
