//! `tact run` on the FR3 that franka-sim serves over loopback (`scripts/franka-sim-server`: models/fr3.xml,
//! no joint damping or friction, the robot's gravity compensation), against `tact simulate --robot fr3` of
//! the same skill and scenario: the tray under mode (a) and under mode (b) strict.
//!
//! The tolerances, stated before measuring: both runs complete, each within the task's 2 cm of the goal
//! and within 1 cm of each other's final error; completion times within 0.1 s (the phase clock runs
//! on the controller's time in both, and no head is near); the robot's tool path within 2 cm of the
//! simulated one (the task's own tolerance: franka-sim applies a command a cycle or more after the state
//! it answers, tact-sim in the same step; held where franka-sim keeps half of real time, see the test);
//! 0 fallbacks; every command within the FR3's 1000 N·m/s; the
//! missed cycles reported (franka-sim runs slower than real time on a loaded machine, so they are
//! printed, not bounded).
use std::path::Path;
use std::process::Command;

mod common;
use tact_testkit::franka_sim::SimServer;

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

fn number(v: &serde_json::Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

/// `tact run` of the tray on `robot` at `address` under `controller`, written to `out`, with `extra`
/// flags.
fn run_args(
    address: &str,
    robot: &str,
    controller: &str,
    out: &str,
    extra: &[&str],
) -> Vec<String> {
    let mut args = vec![
        "run",
        "--robot-ip",
        address,
        "--robot",
        robot,
        "--task",
        "tray",
        "--controller",
        controller,
    ];
    args.extend_from_slice(extra);
    args.extend(["--out", out]);
    args.into_iter().map(String::from).collect()
}

fn tact_run<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(args)
        .env("FRANKA_REALTIME", "ignore")
        .output()
        .expect("the tact binary runs")
}

#[test]
fn the_tray_on_franka_sim_matches_the_simulation_under_both_modes() {
    for controller in ["superposition", "qp-strict"] {
        // A fresh server per run: the arm starts where franka-sim puts it.
        let server = SimServer::start(None);
        let sim = common::out_dir("cli_run_sim", controller);
        let robot = common::out_dir("cli_run_robot", controller);
        let o = common::tact(&[
            "simulate",
            "--robot",
            "fr3",
            "--task",
            "tray",
            "--controller",
            controller,
            "--scenario",
            "none",
            "--out",
            sim.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", common::text(&o));
        let o = tact_run(&run_args(
            &server.address(),
            "fr3",
            controller,
            robot.to_str().unwrap(),
            &["--scenario", "none"],
        ));
        assert!(
            o.status.success(),
            "{}\nserver log:\n{}",
            common::text(&o),
            server.log_text()
        );
        println!("{}", common::text(&o));
        let (s, r) = (
            json(&sim.join("metrics.json")),
            json(&robot.join("metrics.json")),
        );
        let (s, r) = (&s, &r);
        let report = json(&robot.join("robot.json"));
        let (ts, tr) = (
            number(s, "completion_time_s"),
            number(r, "completion_time_s"),
        );
        let (es, er) = (number(s, "final_error_m"), number(r, "final_error_m"));
        let deviation = number(r, "max_deviation_m");
        println!(
            "{controller}: completion {ts:.3} s simulated, {tr:.3} s on franka-sim; final error {:.1} / \
             {:.1} mm; deviation from the simulated path {:.1} mm; missed cycles {}, rate-limited {}, \
             peak command rate {:.0} N·m/s, real-time factor {:.2}",
            es * 1e3,
            er * 1e3,
            deviation * 1e3,
            report["missed_cycles"],
            report["rate_limited_cycles"],
            number(&report, "peak_command_rate_nm_per_s"),
            number(&report, "real_time_factor")
        );
        assert!((ts - tr).abs() <= 0.1, "{controller}: {ts} vs {tr}");
        assert!(es < 0.02 && er < 0.02, "{controller}: {es} / {er}");
        assert!((es - er).abs() <= 0.01, "{controller}: {es} vs {er}");
        // Known limitation: franka-sim's physics paces itself to the wall clock apart from its network
        // thread, so when it falls behind real time a command lands two or more steps after its state,
        // and the path drifts further from tact-sim's (measured on this 2-core machine under load: 13 mm
        // at 0.8x real time, 17 mm at 0.38x, 21 mm at 0.23x). The 2 cm is held where franka-sim keeps at
        // least half of real time, and the deviation is printed either way. It cannot be held whatever
        // the load: franka-sim has no mode stepping on the client's command, and the delay it gives is
        // neither fixed nor recorded (docs/franka.md, "What fails on this machine").
        let rtf = number(&report, "real_time_factor");
        if rtf >= 0.5 {
            assert!(
                deviation <= 0.02,
                "{controller}: {deviation} at {rtf:.2}x real time"
            );
        } else {
            println!(
                "{controller}: franka-sim ran at {rtf:.2}x real time: the 2 cm deviation is not held \
                 below 0.5x (known limitation), measured {:.1} mm",
                deviation * 1e3
            );
        }
        assert_eq!(r["fallbacks"], 0, "{controller}");
        // The same metrics as `tact simulate`'s, key for key (every counter filled from the cycles:
        // crates/tact-franka/tests/record.rs).
        let keys =
            |v: &serde_json::Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
        assert_eq!(keys(s), keys(r), "{controller}");
        assert_eq!(r["protective_retreats"], 0, "{controller}");
        assert!(number(&report, "peak_command_rate_nm_per_s") <= 1000.0 * (1.0 + 1e-12));
        assert!(report["missed_cycles"].is_u64());
        // The log has simulate's columns.
        let header = |dir: &Path| {
            std::fs::read_to_string(dir.join("log.csv"))
                .unwrap()
                .lines()
                .next()
                .unwrap()
                .to_string()
        };
        assert_eq!(header(&sim), header(&robot));
    }
}

/// The early inattentive user on the robot through the scenario's simulated head: the tray is repelled
/// (its path leaves the undisturbed one by more than 2 cm) and slowed as in simulation.
#[test]
fn the_early_inattentive_user_repels_the_tray_on_franka_sim_as_in_simulation() {
    let server = SimServer::start(None);
    let sim = common::out_dir("cli_run_sim", "early-inattentive");
    let robot = common::out_dir("cli_run_robot", "early-inattentive");
    let o = common::tact(&[
        "simulate",
        "--robot",
        "fr3",
        "--task",
        "tray",
        "--controller",
        "superposition",
        "--scenario",
        "early-inattentive",
        "--out",
        sim.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::text(&o));
    let o = tact_run(&run_args(
        &server.address(),
        "fr3",
        "superposition",
        robot.to_str().unwrap(),
        &["--scenario", "early-inattentive"],
    ));
    assert!(o.status.success(), "{}", common::text(&o));
    let (s, r) = (
        json(&sim.join("metrics.json")),
        json(&robot.join("metrics.json")),
    );
    let (s, r) = (&s, &r);
    let (ds, dr) = (number(s, "max_deviation_m"), number(r, "max_deviation_m"));
    let (as_, ar) = (number(s, "min_phase_rate"), number(r, "min_phase_rate"));
    println!(
        "deviation {:.1} mm simulated, {:.1} mm on franka-sim; min phase rate {as_:.3} / {ar:.3} 1/s",
        ds * 1e3,
        dr * 1e3
    );
    assert!(ds > 0.02 && dr > 0.02, "{ds} / {dr}");
    assert!((ds - dr).abs() <= 0.02, "{ds} vs {dr}");
    assert!(ar < 1.0 && as_ < 1.0, "{as_} / {ar}");
    assert!(r["completion_time_s"].is_f64());
}

#[test]
fn tact_run_refuses_a_refused_connection_and_a_push() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let address = format!("127.0.0.1:{port}");
    let out = common::out_dir("cli_run", "refused");
    let o = tact_run(&run_args(
        &address,
        "fr3",
        "superposition",
        out.to_str().unwrap(),
        &[],
    ));
    let t = common::text(&o);
    assert!(
        !o.status.success() && t.contains("refused") && t.contains(&address),
        "{t}"
    );
    let o = tact_run(&run_args(
        &address,
        "fr3",
        "superposition",
        out.to_str().unwrap(),
        &["--scenario", "push"],
    ));
    let t = common::text(&o);
    assert!(!o.status.success() && t.contains("pushes the tool"), "{t}");
    let o = tact_run(&["run", "--help"]);
    assert!(o.status.success());
    assert!(common::text(&o).contains("--dry-run"));
}

/// `tact run --head-udp`: the head comes from a sender's datagrams over loopback (30 Hz, a head
/// 1.6 m beside the path, looking away, so the movement completes), through the network source's
/// thread into the callback: the logged head (the one the controller believed in) is the sent one from
/// its first sample on, tracked or held in at least 90 % of the cycles after it.
#[test]
fn tact_run_takes_the_head_from_the_network() {
    use std::net::UdpSocket;
    use std::process::Stdio;
    use std::time::Duration;
    const HEAD: [f64; 3] = [0.2, 1.6, 1.0];
    let server = SimServer::start(None);
    let dir = common::out_dir("cli_run_robot", "head-udp");
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut child = Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(run_args(
            &server.address(),
            "fr3",
            "superposition",
            dir.to_str().unwrap(),
            &["--head-udp", &port.to_string()],
        ))
        .env("FRANKA_REALTIME", "ignore")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    common::send_head_until_exit(&mut child, port, HEAD, Duration::from_secs(300));
    let out = child.wait_with_output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains(&format!("UDP datagrams on 127.0.0.1:{port}")),
        "{text}"
    );
    let robot = json(&dir.join("robot.json"));
    assert!(number(&robot, "head_samples") > 0.0, "{robot}");
    let (first, share, cycles) = common::logged_head_from_first_sample(&dir.join("log.csv"), HEAD);
    println!(
        "first sample at cycle {first}, tracked or held in {:.1} % of {} cycles; {}",
        100.0 * share,
        cycles,
        robot
    );
    assert!(share > 0.9, "{share}");
    assert!(json(&dir.join("metrics.json"))["completion_time_s"].is_f64());
}

/// The Panda serves no model (FCI v5): refused before anything is connected to, naming what cannot be
/// checked and the flag that runs it unchecked.
#[test]
fn tact_run_refuses_the_panda_whose_model_it_cannot_check() {
    let out = common::out_dir("cli_run", "panda");
    let o = tact_run(&run_args(
        "192.0.2.1",
        "panda",
        "superposition",
        out.to_str().unwrap(),
        &[],
    ));
    let t = common::text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(
        t.contains("the panda (FCI v5) serves no model")
            && t.contains("panda.urdf")
            && t.contains("--unchecked-model")
            && !t.contains("192.0.2.1"),
        "{t}"
    );
}

/// `tact run` stopped for 60 ms mid-run (SIGSTOP: the control computer late) on a franka-sim that
/// enforces the communication constraints: the robot ends the run; tact exits with the error naming
/// the constraint and what the robot expected, and writes the cycles until then (metrics.json, log.csv,
/// robot.json with `ended`).
#[test]
fn tact_run_writes_what_it_ran_when_the_robot_ends_the_run() {
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    let server = SimServer::start_with(None, &["--enforce-comm-constraints"]);
    let dir = common::out_dir("cli_run_robot", "ended");
    let child = Command::new(env!("CARGO_BIN_EXE_tact"))
        .args(run_args(
            &server.address(),
            "fr3",
            "superposition",
            dir.to_str().unwrap(),
            &[],
        ))
        .env("FRANKA_REALTIME", "ignore")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The torque loop has started when franka-sim switches to torque control.
    let started = Instant::now();
    while !server.log_text().contains("Setting control mode to TORQUE") {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no torque loop: {}",
            server.log_text()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    let pid = child.id().to_string();
    let signal = |s: &str| {
        assert!(
            Command::new("kill")
                .args([s, &pid])
                .status()
                .unwrap()
                .success()
        );
    };
    signal("-STOP");
    std::thread::sleep(Duration::from_millis(60));
    signal("-CONT");
    let out = child.wait_with_output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{text}");
    assert!(!out.status.success(), "{text}");
    assert!(
        text.contains("communication_constraints_violation")
            && text.contains("the robot expected a command answering each state")
            && text.contains("the run did not complete"),
        "{text}"
    );
    let robot = json(&dir.join("robot.json"));
    let ended = robot["ended"].as_str().unwrap_or_else(|| panic!("{robot}"));
    assert!(
        ended.contains("communication_constraints_violation"),
        "{ended}"
    );
    let metrics = json(&dir.join("metrics.json"));
    assert!(metrics["completion_time_s"].is_null(), "{metrics}");
    let rows = std::fs::read_to_string(dir.join("log.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert_eq!(rows as f64, number(&robot, "cycles"), "{robot}");
    assert!(number(&robot, "peak_command_rate_nm_per_s") <= 1000.0 * (1.0 + 1e-12));
}
