//! Helpers shared by the CLI tests: run the built `tact` binary and read what it printed.
#![allow(dead_code)]
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn tact(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(args)
        .output()
        .expect("the tact binary runs")
}

/// Standard output and standard error together.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// An empty output folder `<prefix>_<name>` under the target's temporary folder.
pub fn out_dir(prefix: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{prefix}_{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The command fails, and its output names every needle.
pub fn fails_with(args: &[&str], needles: &[&str]) {
    let o = tact(args);
    let t = text(&o);
    assert!(!o.status.success(), "{args:?} should fail: {t}");
    for n in needles {
        assert!(t.contains(n), "{args:?}: `{n}` missing from: {t}");
    }
}
