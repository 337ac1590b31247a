//! The `tact` command-line tool.
use clap::{Parser, Subcommand};

mod cli;

#[derive(Parser)]
#[command(name = "tact", version, about = "Safe physical human-robot interaction on a Barrett WAM")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    // Skill commands (SPEC.md section 1): learn, reproduce, demos.
    // Simulation commands (SPEC.md section 5).
    /// Load the WAM, hold it under gravity compensation in MuJoCo and report what was measured.
    Demo(cli::demo::DemoArgs),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result: anyhow::Result<()> = match cli.command {
        Command::Demo(args) => cli::demo::run(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
