//! Records the commit the study engine was built from (`TACT_COMMIT`), so that a study's `study.json`
//! says which code ran it. Outside a git checkout (a crates.io build) the commit is "unknown".
use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty =
        git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    let value = if dirty && commit != "unknown" {
        format!("{commit}-dirty")
    } else {
        commit
    };
    println!("cargo::rustc-env=TACT_COMMIT={value}");
    // A new commit moves HEAD or the branch it names; an edit changes the index's view of the tree.
    // Only files that exist: cargo reruns a script whose watched file is missing on every build.
    let watch = |path: &Path| {
        if path.exists() {
            println!("cargo::rerun-if-changed={}", path.display());
        }
    };
    if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
        watch(&Path::new(&dir).join("HEAD"));
        watch(&Path::new(&dir).join("index"));
    }
    // Branches live in the common folder (a worktree's own folder holds only its HEAD and index).
    if let (Some(common), Some(head)) = (
        git(&["rev-parse", "--path-format=absolute", "--git-common-dir"]),
        git(&["symbolic-ref", "-q", "HEAD"]),
    ) {
        watch(&Path::new(&common).join(head));
        watch(&Path::new(&common).join("packed-refs"));
    }
}
