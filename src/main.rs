//! The `tact` command-line tool.
use clap::{Parser, Subcommand};

mod cli;

#[derive(Parser)]
#[command(
    name = "tact",
    version,
    about = "Safe physical human-robot interaction: a learned task stiffness, a gaze-aware risk and two torque \
             controllers, on the Barrett WAM, the Franka Emika Panda or any serial robot from its URDF"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    // Skill commands (docs/method.md §1): learn, reproduce, demos.
    /// Learn attractors, residual covariances and stiffness matrices from demonstrations (CSV -> JSON).
    Learn(cli::skill::LearnArgs),
    /// Reproduce a learned skill kinematically, or stochastically with attractors drawn from N(μ_i, Σ_i).
    Reproduce(cli::skill::ReproduceArgs),
    /// Generate synthetic demonstrations of the paper's tray or ironing task.
    Demos(cli::skill::DemosArgs),
    // Simulation commands (docs/method.md §6).
    /// Regenerate every figure of the paper, and one new, as SVG and PNG (papers/calinon2010/figures).
    Figures(cli::figures::FiguresArgs),
    /// Run one task under a controller and a scenario in MuJoCo; write metrics.json and log.csv.
    Simulate(cli::simulate::SimulateArgs),
    /// Run one movement on a Franka arm (FR3 or Panda) in torque control; write metrics.json and log.csv.
    Run(cli::run::RunArgs),
    /// Render a run folder of `tact simulate` offscreen: a video (MP4, GIF), a still or stills (PNG).
    Render(cli::render::RenderArgs),
    /// Run the cross product of tasks, controllers, scenarios and seeds; write tables and plots.
    Study(cli::study::StudyArgs),
    /// The randomised safety campaign: walk-through and intrusion variations under four strategies.
    Campaign(cli::campaign::CampaignArgs),
    /// The claims' margins with one design choice varied at a time around the defaults.
    Sensitivity(cli::sensitivity::SensitivityArgs),
    /// The main job: learn both tasks, run the paper's scenarios under both modes, write tables and figures.
    Demo(cli::demo::DemoArgs),
}

/// A closed pipe (`tact study merge … | head`) ends tact quietly, as it ends any Unix filter, instead of
/// a panic in `println!`: Rust's runtime ignores SIGPIPE, so the default action is restored first.
#[cfg(unix)]
fn end_quietly_on_closed_pipe() {
    // SAFETY: called first in main, before any other thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> std::process::ExitCode {
    #[cfg(unix)]
    end_quietly_on_closed_pipe();
    let cli = Cli::parse();
    let result: anyhow::Result<()> = match cli.command {
        Command::Learn(args) => cli::skill::learn(&args),
        Command::Reproduce(args) => cli::skill::reproduce(&args),
        Command::Demos(args) => cli::skill::demos(&args),
        Command::Demo(args) => cli::demo::run(&args),
        Command::Figures(args) => cli::figures::run(&args),
        Command::Simulate(args) => cli::simulate::run(&args),
        Command::Run(args) => cli::run::run(&args),
        Command::Render(args) => cli::render::run(&args),
        Command::Study(args) => cli::study::run(&args),
        Command::Campaign(args) => cli::campaign::run(&args),
        Command::Sensitivity(args) => cli::sensitivity::run(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
