//! `tact demo`: the README's main job.
use clap::Args;

#[derive(Args)]
pub struct DemoArgs {
    /// Seconds of simulated time to hold the arm.
    #[arg(long, default_value_t = 3.0)]
    pub seconds: f64,
}

pub fn run(_args: &DemoArgs) -> anyhow::Result<()> {
    anyhow::bail!("not yet available")
}
