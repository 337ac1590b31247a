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

/// A head sender for `--head-udp`: sends `head` (looking away) from loopback to `port` at 30 Hz, each
/// datagram stamped with this host's Unix time, until `child` ends (or `limit` passes, which fails).
pub fn send_head_until_exit(
    child: &mut std::process::Child,
    port: u16,
    head: [f64; 3],
    limit: std::time::Duration,
) -> u64 {
    use tact::risk::source::{HeadDatagram, unix_now};
    let sender = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let started = std::time::Instant::now();
    let mut sent = 0u64;
    while child.try_wait().unwrap().is_none() {
        assert!(started.elapsed() < limit, "no end within {limit:?}");
        let d = HeadDatagram {
            stamp: unix_now(),
            position: head,
            orientation: [0.0, 0.0, 0.0, 1.0],
        };
        // Before the source listens (the undisturbed reference runs first) nothing receives them.
        let _ = sender.send_to(&d.encode(), ("127.0.0.1", port));
        sent += 1;
        std::thread::sleep(std::time::Duration::from_millis(33));
    }
    sent
}

/// A run's log.csv read for the head it logged: asserts that the logged head is `head` from the first
/// cycle a sample reached the tracker on; returns that cycle and the share of the cycles from it on
/// that tracked or held the head (not stale).
pub fn logged_head_from_first_sample(log_csv: &Path, head: [f64; 3]) -> (usize, f64, usize) {
    let log = std::fs::read_to_string(log_csv).unwrap();
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (hx, hy, hz, tracking) = (col("head_x"), col("head_y"), col("head_z"), col("tracking"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let first = rows
        .iter()
        .position(|r| r[tracking] != 0.0)
        .expect("a sample reached the tracker");
    for (k, r) in rows[first..].iter().enumerate() {
        assert_eq!([r[hx], r[hy], r[hz]], head, "row {}", first + k);
    }
    // Tracking (1) or holding (2): stale (3) only if the machine stalls the sender.
    let fresh = rows[first..]
        .iter()
        .filter(|r| r[tracking] == 1.0 || r[tracking] == 2.0)
        .count();
    let cycles = rows.len() - first;
    (first, fresh as f64 / cycles as f64, cycles)
}
