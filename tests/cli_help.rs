//! `--help` on the tool and on every subcommand.
use std::process::Command;

fn help(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(args)
        .arg("--help")
        .output()
        .expect("the tact binary runs");
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "{args:?} --help: {out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains("Usage:"), "{args:?} --help: {out}");
    out
}

#[test]
fn every_subcommand_has_help() {
    let top = help(&[]);
    for sub in [
        "learn",
        "reproduce",
        "demos",
        "simulate",
        "render",
        "study",
        "campaign",
        "sensitivity",
        "demo",
    ] {
        assert!(top.contains(sub), "tact --help lacks {sub}: {top}");
    }
    for sub in ["learn", "reproduce", "demos"] {
        help(&[sub]);
    }
    let render = help(&["render"]);
    for flag in [
        "--out", "--fps", "--size", "--camera", "--lookat", "--at", "--hide",
    ] {
        assert!(
            render.contains(flag),
            "render --help lacks {flag}: {render}"
        );
    }
    let simulate = help(&["simulate"]);
    for flag in [
        "--task",
        "--controller",
        "--scenario",
        "--head-at",
        "--head-offset",
        "--gaze",
        "--push-force",
        "--push-dir",
        "--dropout-start",
        "--dropout-duration",
        "--barrier",
        "--seed",
        "--model",
        "--latency",
        "--rate",
        "--out",
        "tray:",
        "ironing:",
        "superposition",
        "qp-weighted",
        "tracking-dropout",
    ] {
        assert!(
            simulate.contains(flag),
            "simulate --help lacks {flag}: {simulate}"
        );
    }
    let study = help(&["study"]);
    for flag in [
        "merge",
        "--tasks",
        "--controllers",
        "--scenarios",
        "--seeds",
        "--barrier",
        "--randomize",
        "--shard",
        "--jobs",
        "--rate",
        "--out",
    ] {
        assert!(study.contains(flag), "study --help lacks {flag}: {study}");
    }
    let merge = help(&["study", "merge"]);
    assert!(merge.contains("--out") && merge.contains("DIR"), "{merge}");
    let campaign = help(&["campaign"]);
    for flag in [
        "--variations",
        "--seed",
        "--controllers",
        "--threads",
        "--out",
        "out/campaign",
        "campaign.md",
    ] {
        assert!(
            campaign.contains(flag),
            "campaign --help lacks {flag}: {campaign}"
        );
    }
    let demo = help(&["demo"]);
    for flag in ["--out", "--quick", "out/demo"] {
        assert!(demo.contains(flag), "demo --help lacks {flag}: {demo}");
    }
}

/// A reader that closes the pipe early (`tact … | head`) ends tact by SIGPIPE, as any Unix filter,
/// never by a panic in its printing.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_tact_without_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let dir = std::env::temp_dir().join(format!("tact-pipe-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(["demos", "--task", "tray", "--count", "1", "--out"])
        .arg(dir.join("demos.csv"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the tact binary runs");
    // Close the read end before tact prints its one line (it prints after generating the demonstration).
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !stderr.contains("panicked"),
        "tact panicked on a closed pipe: {stderr}"
    );
    assert_eq!(
        out.status.signal(),
        Some(libc::SIGPIPE),
        "tact should end by SIGPIPE: {:?} {stderr}",
        out.status
    );
    std::fs::remove_dir_all(&dir).ok();
}
