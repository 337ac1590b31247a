//! A franka-sim server for a test: `scripts/franka-sim-server` (the environment of
//! `scripts/franka-sim-env`, which `make test` sets up first) on a free loopback port, stopped when
//! dropped.

use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("the repository root")
}

/// A running server.
pub struct SimServer {
    child: Child,
    pub port: u16,
    pub log: PathBuf,
}

impl SimServer {
    /// Starts franka-sim serving `urdf` (models/fr3.urdf by default) and waits until it accepts.
    pub fn start(urdf: Option<&Path>) -> Self {
        Self::start_with(urdf, &[])
    }

    /// [`SimServer::start`] with more of franka-sim's options (`--enforce-comm-constraints`,
    /// `--enforce-motion-limits`: the robot's reflexes, off by default in franka-sim).
    pub fn start_with(urdf: Option<&Path>, options: &[&str]) -> Self {
        let python = root().join(".venv-franka-sim/bin/python");
        assert!(
            python.exists(),
            "{} is missing: run scripts/franka-sim-env (make test does)",
            python.display()
        );
        let port = TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let log = std::env::temp_dir().join(format!("tact-franka-sim-{port}.log"));
        let mut command = Command::new(root().join("scripts/franka-sim-server"));
        command.arg("--port").arg(port.to_string());
        if let Some(urdf) = urdf {
            command.arg("--urdf").arg(urdf);
        }
        if !options.is_empty() {
            command.arg("--").args(options);
        }
        let child = command
            .stdout(Stdio::from(std::fs::File::create(&log).unwrap()))
            .stderr(Stdio::from(
                std::fs::OpenOptions::new().append(true).open(&log).unwrap(),
            ))
            .spawn()
            .expect("scripts/franka-sim-server");
        let server = Self { child, port, log };
        let started = Instant::now();
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                started.elapsed() < Duration::from_secs(60),
                "franka-sim did not listen on {port} within 60 s: {}",
                server.log_text()
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        // The probe connection above was accepted and closed: give the server its second to return to
        // its accept loop.
        std::thread::sleep(Duration::from_millis(1200));
        server
    }

    /// The address to connect to.
    pub fn address(&self) -> String {
        format!("127.0.0.1:{}", self.port)
    }

    /// The server's output so far.
    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for SimServer {
    fn drop(&mut self) {
        // The server's own child (scripts/franka-sim-server execs into it): SIGINT lets it shut down.
        let _ = Command::new("kill")
            .arg("-INT")
            .arg(self.child.id().to_string())
            .status();
        let started = Instant::now();
        while started.elapsed() < Duration::from_secs(5) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
