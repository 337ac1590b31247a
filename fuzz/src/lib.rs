//! tact-fuzz: structure-aware fuzzing of every file tact reads (URDF, demonstrations CSV, skill model
//! JSON, solver-bench recordings, study shards and their merge, scenario parameters, the network head
//! source's datagrams), and both controllers on random, singular, boundary and non-finite states with
//! injected solver faults.
//!
//! libFuzzer (cargo-fuzz) needs a nightly toolchain, which this project does not use; the harness is a
//! plain binary on stable instead: each target mutates valid seeds that the project's own writers
//! make, with operators aware of the files' tokens (numbers, names, lines, fields, nesting), and runs
//! each input under `catch_unwind` with a time limit. `tact-fuzz --target all --count 1000000` prints
//! the table docs/fuzzing.md quotes.
pub mod files;
pub mod head_datagram;
pub mod mutate;
pub mod runner;
pub mod scenario_files;
pub mod states;

pub use runner::{Outcome, Report, RunOptions, Target, Worker};

/// The targets' names, in the table's order.
pub const TARGETS: [&str; 11] = [
    "urdf",
    "demos-csv",
    "model-json",
    "recording",
    "study-merge",
    "scenario",
    "scenario-file",
    "head-datagram",
    "states-mode-a",
    "states-mode-b-strict",
    "states-mode-b-weighted",
];

/// Builds the target `name` (its seeds, or its robot and skill).
pub fn target(name: &str) -> anyhow::Result<Box<dyn Target>> {
    use states::Mode;
    use tact_qp::Resolution;
    Ok(match name {
        "urdf" => Box::new(files::urdf()),
        "demos-csv" => Box::new(files::demos_csv()),
        "model-json" => Box::new(files::model_json()),
        "recording" => Box::new(files::recording_json()),
        "study-merge" => Box::new(files::study()),
        "scenario" => Box::new(files::ScenarioTarget),
        "scenario-file" => Box::new(scenario_files::scenario_file()),
        "head-datagram" => Box::new(head_datagram::head_datagram()),
        "states-mode-a" => Box::new(states::target(Mode::A)?),
        "states-mode-b-strict" => Box::new(states::target(Mode::B(Resolution::Strict))?),
        "states-mode-b-weighted" => Box::new(states::target(Mode::B(Resolution::Weighted))?),
        other => anyhow::bail!(
            "no target `{other}`; the targets are {}",
            TARGETS.join(", ")
        ),
    })
}
