//! `tact demo`: the README's main job. For now it loads the WAM, holds it under gravity compensation
//! (τ = g(q) from tact's own RNEA) in MuJoCo at 1 kHz, and prints what it measured.
use clap::Args;
use tact::robot::wam;

#[derive(Args)]
pub struct DemoArgs {
    /// Seconds of simulated time to hold the arm.
    #[arg(long, default_value_t = 3.0, value_parser = positive_seconds)]
    pub seconds: f64,
}

fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 3600.0 => Ok(v),
        _ => Err(format!("'{s}' is not a number of seconds in (0, 3600]")),
    }
}

pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    let model = wam::model()?;
    let urdf = wam::urdf_path();
    println!("tact demo: the Barrett WAM of {} in MuJoCo", urdf.display());
    println!(
        "  {} links, {} joints, moving mass {:.4} kg, {} collision shapes",
        model.link_count(),
        model.dof_count(),
        model.moving_mass(),
        model.collision_shapes().len()
    );
    let q0 = [0.3, 0.8, -0.5, 1.57, 0.4, -0.7, 0.2];
    println!("  holding q0 = {q0:?} rad under gravity compensation for {} s at 1 kHz", args.seconds);
    let r = tact::sim::hold_pose(&model, &urdf, &q0, args.seconds)?;
    println!("  steps                              {}", r.steps);
    println!("  |g_tact - g_MuJoCo| max            {:.2e} N·m", r.max_gravity_mismatch);
    println!("  peak commanded torque              {:.3} N·m", r.peak_torque);
    println!("  joint drift max                    {:.2e} rad", r.max_joint_drift);
    println!("  tool drift max                     {:.2e} m", r.max_tool_drift);
    println!("  tool drift with no compensation    {:.3} m", r.uncompensated_tool_drop);
    println!("  simulation speed                   {:.0}x real time", r.real_time_factor);
    Ok(())
}
