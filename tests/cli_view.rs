//! `tact simulate --view` in MuJoCo's interactive viewer, under a virtual display (Xvfb, from
//! `scripts/ensure-render --view`, which the Makefile's `test` target runs): the window opens, the run
//! plays in real time at 30 fps and the window closes at the end (`--view-close`). Without a display the
//! error is tests/cli_render.rs's `view_says_there_is_no_display_before_simulating`.
use std::process::Command;

mod common;
use common::text;

#[test]
fn view_plays_the_run_in_mujocos_viewer_under_xvfb() {
    let dir = common::out_dir("cli_view", "tray");
    let o = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_tact"))
        .args([
            "simulate",
            "--task",
            "tray",
            "--controller",
            "superposition",
            "--scenario",
            "early-inattentive",
            "--view",
            "--view-close",
            "--out",
            dir.to_str().unwrap(),
        ])
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("xvfb-run (scripts/ensure-render --view installs it)");
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    let shown: usize = t
        .lines()
        .find_map(|l| l.strip_prefix("tact simulate: "))
        .and_then(|l| l.strip_suffix(" frames shown in MuJoCo's viewer"))
        .unwrap_or_else(|| panic!("no count of frames shown: {t}"))
        .parse()
        .unwrap();
    // Every frame of the whole run at the clip's default 30 fps: the window stayed open throughout.
    let log = tact::render::RunLog::read(&dir).unwrap();
    let expected = tact::render::Clip::default()
        .frame_times(&log)
        .unwrap()
        .len();
    assert!(expected > 100, "{expected}");
    assert_eq!(shown, expected, "{m}");
}
