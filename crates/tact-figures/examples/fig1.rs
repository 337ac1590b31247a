//! The paper's Fig. 1 as CSV files: the demonstrations, the undisturbed reproduction and the runs with a
//! user early (phase fraction 0.2) and late (0.8) on the path, watching or looking away, 10 cm to the left
//! of the path (the set-up of `tests/fig1.rs`).
//!
//! ```text
//! cargo run --release -p tact-figures --example fig1 -- [OUT_DIR] [SEED]
//! ```
//!
//! writes into OUT_DIR (default `target/fig1`):
//! - `demos.csv`: `demo,t,x,y`;
//! - `reference.csv` and `{early,late}-{watching,away}.csv`: one line per 1 ms step,
//!   `time,phase_time,x,y,vx,vy,risk,force,fx,fy,alpha,distance,gaze_angle`;
//! - `heads.csv`: `run,x,y,gx,gy` (head position and unit gaze);
//!
//! and prints each run's deviation from the undisturbed path, its smallest α, largest |f_O| and lag.

use std::fmt::Write as _;
use std::path::PathBuf;

use tact_figures::planar::{
    Fig1Learn, Gaze, PlanarScenario, head_beside_path, movement_duration, run,
};
use tact_skill::synthetic::Fig1Demos;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "target/fig1".to_string()));
    let seed: u64 = match args.next() {
        Some(s) => s.parse()?,
        None => 1,
    };
    std::fs::create_dir_all(&out)?;

    let demos_spec = Fig1Demos {
        seed,
        ..Fig1Demos::default()
    };
    let demos = demos_spec.generate()?;
    let mut csv = String::from("demo,t,x,y\n");
    for d in &demos {
        for (n, p) in d.position().chunks(2).enumerate() {
            writeln!(csv, "{},{},{},{}", d.label, n as f64 * d.dt(), p[0], p[1])?;
        }
    }
    std::fs::write(out.join("demos.csv"), csv)?;

    let model = demos_spec.learn()?;
    let duration = movement_duration(&model);
    let reference = run(&model, &PlanarScenario::default())?;
    std::fs::write(out.join("reference.csv"), reference.to_csv())?;

    let mut heads = String::from("run,x,y,gx,gy\n");
    println!("run             deviation   min alpha   max |f_O|   lag");
    for (fraction, when) in [(0.2, "early"), (0.8, "late")] {
        for (gaze, how) in [(Gaze::Watching, "watching"), (Gaze::LookingAway, "away")] {
            let name = format!("{when}-{how}");
            let head = head_beside_path(&reference, fraction * duration, 0.1, gaze);
            let r = run(&model, &PlanarScenario::with_head(head))?;
            std::fs::write(out.join(format!("{name}.csv")), r.to_csv())?;
            let g = head.gaze.normalize();
            writeln!(
                heads,
                "{name},{},{},{},{}",
                head.position.x, head.position.y, g.x, g.y
            )?;
            println!(
                "{name:<15} {:>7.4} m   {:>7.3}/s   {:>7.2} N   {:.3} s",
                r.path_deviation(&reference),
                r.min_phase_rate().1,
                r.max_force().1,
                r.phase_lag()
            );
        }
    }
    std::fs::write(out.join("heads.csv"), heads)?;
    println!("written to {}", out.display());
    Ok(())
}
