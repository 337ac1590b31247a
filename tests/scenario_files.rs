//! Issue 15 item 2: scenarios from files. Every shipped `scenarios/<preset>.toml` reads as its preset's
//! description and runs through the CLI; a user's own file runs; a broken file of each kind of error
//! is refused with the file, the line and the key.
use std::path::{Path, PathBuf};
use std::process::Command;

use tact::sim::scenario::{Scenario, ScenarioFile, ScenarioPlan};
use tact::study::{NamedScenario, scenarios};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn shipped(name: &str) -> PathBuf {
    root().join("scenarios").join(format!("{name}.toml"))
}

#[test]
fn every_preset_ships_as_a_file_that_reads_as_the_preset() {
    for name in scenarios::names() {
        let path = shipped(name);
        let file = ScenarioFile::read(&path).unwrap_or_else(|e| panic!("{e}"));
        let preset = scenarios::preset(name).unwrap();
        assert_eq!(file.spec, preset.spec(), "{}", path.display());
        assert_eq!(Scenario::from_spec(&file.spec), Some(preset), "{name}");
        let named = NamedScenario::resolve(path.to_str().unwrap(), &Default::default()).unwrap();
        assert_eq!(named.label, name);
        assert_eq!(named.scenario, preset);
        assert_eq!(
            named.text(),
            Some(std::fs::read_to_string(&path).unwrap().as_str())
        );
    }
    // No file without its preset.
    for entry in std::fs::read_dir(root().join("scenarios")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
            assert!(scenarios::names().contains(&stem.as_str()), "{stem}");
        }
    }
}

/// A preset's plan and its file's plan are the same plan (so every number of the presets stays).
#[test]
fn a_file_plans_as_its_preset() {
    let path: Vec<_> = (0..=300)
        .map(|k| nalgebra::Vector3::new(0.5, 0.4 - 0.003 * k as f64, 0.5))
        .collect();
    for name in scenarios::names() {
        let preset = scenarios::preset(name).unwrap();
        let file = ScenarioFile::read(&shipped(name)).unwrap();
        let a = ScenarioPlan::new(preset, 3.0, &path, 0.01);
        let b = ScenarioPlan::from_spec(&file.spec, 3.0, &path, 0.01);
        assert_eq!(a, b, "{name}");
    }
}

fn simulate(scenario: &str, out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_tact"))
        .args([
            "simulate",
            "--task",
            "tray",
            "--controller",
            "superposition",
        ])
        .args(["--scenario", scenario, "--out"])
        .arg(out)
        .output()
        .expect("the tact binary runs")
}

#[test]
fn the_cli_runs_shipped_and_user_files() {
    let dir = std::env::temp_dir().join(format!("tact-scenario-files-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mine = dir.join("my-walk.toml");
    std::fs::write(
        &mine,
        "# A user's own: the head walks a waypoint path past the robot, and a push.\n\
         times = \"seconds\"\n\
         gaze = \"along-walk\"\n\n\
         [[head.waypoints]]\nt = 0.5\nposition = [0.2, 1.2, 0.9]\n\n\
         [[head.waypoints]]\nt = 2.5\nposition = [0.9, 0.2, 0.9]\n\n\
         [[push]]\nforce = 5\ndirection = [1, 0, 0]\nfrom = 1.0\nto = 1.5\n\n\
         [tracking]\nloss = 0.1\n",
    )
    .unwrap();
    let mut runs: Vec<String> = ["tracking-dropout", "walk-through", "push-vertical"]
        .iter()
        .map(|n| shipped(n).display().to_string())
        .collect();
    runs.push(mine.display().to_string());
    for scenario in &runs {
        let out = dir.join(Path::new(scenario).file_stem().unwrap());
        let o = simulate(scenario, &out);
        assert!(
            o.status.success(),
            "{scenario}: {}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        let metrics: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap())
                .unwrap();
        assert!(
            metrics["completion_time_s"].as_f64().is_some(),
            "{scenario}: {metrics}"
        );
        assert_eq!(
            metrics["scenario"].as_str(),
            Path::new(scenario).file_stem().unwrap().to_str()
        );
    }
    // A preset file runs as the preset itself does: the same metrics.
    let by_name = dir.join("by-name");
    assert!(simulate("walk-through", &by_name).status.success());
    let read = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("metrics.json")).unwrap()).unwrap()
    };
    let (a, b) = (read(&by_name), read(&dir.join("walk-through")));
    for key in [
        "completion_time_s",
        "min_head_distance_m",
        "max_deviation_m",
        "peak_torque_nm",
    ] {
        assert_eq!(a[key], b[key], "{key}");
    }
    // A broken file fails the command with the file, the line and the key.
    let broken = dir.join("broken.toml");
    std::fs::write(&broken, "[head.stand]\nat = 0.25\noffset = -1\n").unwrap();
    let o = simulate(broken.to_str().unwrap(), &dir.join("broken"));
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!(
            "{}:3: head.stand.offset: -1 m is outside [0, 3]",
            broken.display()
        )),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// One broken file per kind of error: each message names the file, the line and the key.
#[test]
fn broken_files_are_refused_with_file_line_and_key() {
    let cases: &[(&str, &str, &str)] = &[
        // TOML syntax.
        (
            "times = \"phase\"\nhead = = 1\n",
            "bad.toml:2: head: ",
            "expected",
        ),
        // An unknown key.
        (
            "[tracking]\nloss = 0.1\nlatncy = 0.1\n",
            "bad.toml:3: tracking.latncy: ",
            "unknown field `latncy`",
        ),
        // A value of the wrong type.
        (
            "[tracking]\nloss = \"often\"\n",
            "bad.toml:2: tracking.loss: ",
            "invalid type",
        ),
        // An unknown variant.
        (
            "gaze = \"sideways\"\n",
            "bad.toml:1: gaze: ",
            "unknown variant `sideways`",
        ),
        (
            "times = \"minutes\"\n",
            "bad.toml:1: times: ",
            "unknown variant `minutes`",
        ),
        // A missing key.
        (
            "[[push]]\nforce = 10\ndirection = [0, 1, 0]\nfrom = 0.2\n",
            "bad.toml:1: push[0]: ",
            "missing field `to`",
        ),
        // A value out of range.
        (
            "[tracking]\nloss = 1.5\n",
            "bad.toml:2: tracking.loss: ",
            "1.5 is outside [0, 1]",
        ),
        (
            "[head.walk]\nspeed = 4\n",
            "bad.toml:2: head.walk.speed: ",
            "4 m/s is outside (0, 3]",
        ),
        // Values inconsistent with each other.
        (
            "times = \"seconds\"\n[[head.waypoints]]\nt = 1\nposition = [0, 0, 1]\n[[head.waypoints]]\nt = 0.5\nposition = [0, 1, 1]\n",
            "bad.toml:6: head.waypoints[1].t: ",
            "0.5 is not after the waypoint before it (1)",
        ),
        (
            "gaze = \"toward-path\"\n",
            "bad.toml:1: gaze: ",
            "`toward-path` does not apply to a head that is absent",
        ),
        (
            "[[push]]\nforce = 10\ndirection = [0, 0, 0]\nfrom = 0.2\nto = 0.5\n",
            "bad.toml:3: push[0].direction: ",
            "is not a direction",
        ),
        (
            "[tracking]\nwindow = [0.6, 0.2]\n",
            "bad.toml:2: tracking.window: ",
            "ends before it starts",
        ),
    ];
    for (text, prefix, message) in cases {
        let e = ScenarioFile::parse(Path::new("bad.toml"), text.to_string())
            .expect_err(text)
            .to_string();
        assert!(
            e.starts_with(prefix) && e.contains(message),
            "{text:?}\n -> {e}"
        );
    }
    let e = ScenarioFile::read(Path::new("nowhere/gone.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("nowhere/gone.toml: cannot read it"), "{e}");
    // The presets' flags do not apply to a file.
    let flags = tact::study::ScenarioOverrides {
        head_at: Some(0.5),
        ..Default::default()
    };
    let path = shipped("early-attentive");
    let e = NamedScenario::resolve(path.to_str().unwrap(), &flags)
        .unwrap_err()
        .to_string();
    assert!(e.contains("--head-at applies to the presets only"), "{e}");
}
