//! `tact simulate --head-udp PORT`: the head comes from datagrams a sender in this test sends over
//! loopback at 30 Hz (in real time, ~5 s), not from the scenario: the log's head is the sent head from the
//! first sample on, and the tracker tracks it. Its flags' errors.
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::Duration;

mod common;
use common::fails_with;

/// The head the sender sends: 1.5 m beside the tray's path, looking away, so the movement completes.
const HEAD: [f64; 3] = [0.2, 1.6, 1.0];

#[test]
fn the_head_comes_from_the_network() {
    let dir = common::out_dir("cli_head_udp", "tray");
    // A free port (the race with another process taking it in between is accepted).
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut child = Command::new(env!("CARGO_BIN_EXE_tact"))
        .args([
            "simulate",
            "--task",
            "tray",
            "--controller",
            "superposition",
            "--scenario",
            "none",
            "--head-udp",
            &port.to_string(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let sent = common::send_head_until_exit(&mut child, port, HEAD, Duration::from_secs(120));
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
    assert!(text.contains("refused: none"), "{text}");

    let (first, share, cycles) = common::logged_head_from_first_sample(&dir.join("log.csv"), HEAD);
    assert!(first < 100, "the first sample only at cycle {first}");
    println!(
        "{sent} sent, first sample at cycle {first}, tracking or holding in {:.1} % of {} cycles",
        100.0 * share,
        cycles
    );
    assert!(share > 0.9, "{share}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert!(m["completion_time_s"].as_f64().is_some(), "{m}");
    assert!(
        m["scenario"].as_str().unwrap().contains("head over UDP"),
        "{m}"
    );
}

#[test]
fn its_flags_are_checked() {
    let common = [
        "simulate",
        "--task",
        "tray",
        "--controller",
        "superposition",
        "--scenario",
        "none",
        "--out",
        "/nonexistent/never-written",
    ];
    let with = |extra: &[&'static str]| {
        common
            .iter()
            .copied()
            .chain(extra.iter().copied())
            .collect::<Vec<_>>()
    };
    fails_with(&with(&["--head-udp-sender", "127.0.0.1"]), &["--head-udp"]);
    fails_with(
        &with(&["--head-udp", "9870", "--head-udp-sender", "localhost:x"]),
        &["neither an IP address nor IP:PORT"],
    );
}
