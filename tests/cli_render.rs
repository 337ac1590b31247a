//! `tact render` through the built binary, on a folder that `tact simulate` wrote: stills, a clip, and
//! its errors.
mod common;
use common::{fails_with, tact, text};

#[test]
fn render_makes_stills_and_a_clip_of_a_simulated_run() {
    let dir = common::out_dir("cli_render", "ironing_push");
    let d = dir.to_str().unwrap();
    let o = tact(&[
        "simulate",
        "--task",
        "ironing",
        "--controller",
        "superposition",
        "--scenario",
        "push",
        "--out",
        d,
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        dir.join("reference.csv").exists(),
        "simulate writes the undisturbed path"
    );

    let stills = dir.join("stills");
    let o = tact(&[
        "render",
        d,
        "--out",
        stills.to_str().unwrap(),
        "--size",
        "160x120",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for name in ["start", "closest", "push", "end"] {
        let png = stills.join(format!("{name}.png"));
        let bytes = std::fs::read(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
        assert_eq!(&bytes[1..4], b"PNG", "{}", png.display());
    }

    let clip = dir.join("clip.gif");
    let o = tact(&[
        "render",
        d,
        "--out",
        clip.to_str().unwrap(),
        "--size",
        "96x72",
        "--fps",
        "5",
        "--to",
        "1",
        "--camera",
        "top",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    // 0 to 1 s at 5 fps: 6 frames.
    assert!(text(&o).contains("6 frames of 96x72"), "{}", text(&o));
    assert_eq!(&std::fs::read(&clip).unwrap()[..3], b"GIF");
    fails_with(
        &["render", d, "--out", "x.mp4", "--camera", "sky"],
        &["sky", "task, front, side, top"],
    );

    // A log of the columns from before the rendering's: refused, naming the first it lacks.
    let old = common::out_dir("cli_render", "old_log");
    std::fs::create_dir_all(&old).unwrap();
    std::fs::copy(dir.join("metrics.json"), old.join("metrics.json")).unwrap();
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let header = log.lines().next().unwrap();
    let kept = header.split(',').take_while(|c| *c != "q1").count();
    let cut: String = log
        .lines()
        .map(|l| l.split(',').take(kept).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(old.join("log.csv"), cut).unwrap();
    fails_with(
        &["render", old.to_str().unwrap(), "--out", "x.mp4"],
        &["log.csv", "`q1`", "tact simulate"],
    );
}

#[test]
fn render_refuses_what_is_not_a_run() {
    let dir = common::out_dir("cli_render", "not_a_run");
    std::fs::create_dir_all(&dir).unwrap();
    let d = dir.to_str().unwrap();
    fails_with(&["render", d, "--out", "x.mp4"], &["metrics.json"]);
    fails_with(
        &["render", "no/such/run", "--out", "x.mp4"],
        &["not a run folder"],
    );
    fails_with(
        &["render", d, "--out", "x.mp4", "--size", "641x480"],
        &["641x480", "even"],
    );
}

/// The links of a report's "Rendered runs" section, each checked to name a file that exists.
fn rendered_links(dir: &std::path::Path, report: &str) -> usize {
    let text = std::fs::read_to_string(dir.join(report)).unwrap();
    let section = text
        .split("## Rendered runs")
        .nth(1)
        .unwrap_or_else(|| panic!("{report} has no rendered runs: {text}"));
    let mut links = 0;
    for part in section.split("](").skip(1) {
        let target = part.split(')').next().unwrap();
        assert!(
            dir.join(target).is_file(),
            "{report} links {target}, which is not there"
        );
        links += 1;
    }
    links
}

#[test]
fn study_and_campaign_render_their_extreme_runs_when_asked() {
    let dir = common::out_dir("cli_render", "study");
    let d = dir.to_str().unwrap();
    let study = [
        "study",
        "--tasks",
        "tray",
        "--controllers",
        "superposition",
        "--scenarios",
        "walk-through",
        "--seeds",
        "1",
        "--out",
        d,
    ];
    let o = tact(&study);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!dir.join("renders").exists(), "off by default");
    assert!(
        !std::fs::read_to_string(dir.join("summary.md"))
            .unwrap()
            .contains("Rendered runs")
    );
    let o = tact(&[&study[..], &["--render-extremes"]].concat());
    assert!(o.status.success(), "{}", text(&o));
    // The closest approach of the one strategy: a still and a clip.
    assert_eq!(rendered_links(&dir, "summary.md"), 2);

    let dir = common::out_dir("cli_render", "campaign");
    let o = tact(&[
        "campaign",
        "--variations",
        "1",
        "--controllers",
        "superposition",
        "--out",
        dir.to_str().unwrap(),
        "--render-extremes",
        "--render-max",
        "1",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(rendered_links(&dir, "campaign.md"), 2);
}

#[test]
fn view_says_there_is_no_display_before_simulating() {
    let dir = common::out_dir("cli_render", "view");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tact"))
        .args([
            "simulate",
            "--task",
            "tray",
            "--controller",
            "superposition",
        ])
        .args([
            "--scenario",
            "none",
            "--view",
            "--out",
            dir.to_str().unwrap(),
        ])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(t.contains("no display") && t.contains("tact render"), "{t}");
    assert!(!dir.exists(), "nothing simulated: {t}");
}
