//! The machine a run measured on.
use serde::Serialize;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Machine {
    /// `model name` of /proc/cpuinfo.
    pub cpu: String,
    /// Logical processors listed in /proc/cpuinfo.
    pub cores: usize,
    /// What the process may use (`std::thread::available_parallelism`).
    pub available_parallelism: usize,
    /// /proc/version's first three words, e.g. `Linux version 6.1.0`.
    pub os: String,
    /// /proc/loadavg's 1-minute load average when the run started and when it ended.
    pub load_start: String,
    pub load_end: String,
}

/// The 1-minute load average.
pub fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "unknown".to_string())
}

impl Machine {
    pub fn read() -> Self {
        let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let cpu = info
            .lines()
            .find_map(|l| {
                let (k, v) = l.split_once(':')?;
                (k.trim() == "model name").then(|| v.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".to_string());
        let cores = info
            .lines()
            .filter(|l| l.split(':').next().is_some_and(|k| k.trim() == "processor"))
            .count();
        let os = std::fs::read_to_string("/proc/version")
            .unwrap_or_default()
            .split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ");
        Self {
            cpu,
            cores,
            available_parallelism: std::thread::available_parallelism().map_or(0, |n| n.get()),
            os,
            load_start: load_average(),
            load_end: String::new(),
        }
    }
}
