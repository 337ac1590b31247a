//! `tact learn`, `tact reproduce`, `tact demos`: the skill commands (docs/method.md §1).
use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use tact::skill::{
    Blend, CovarianceNormalisation, LearnParams, RegScale, ReproduceOptions, SkillError,
    SkillModel, demos_io, learn as learn_model, synthetic,
};

use crate::cli::simulate::TaskName;

/// A named stiffness range of eq. (4).
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum RangeArg {
    /// [100, 200], the authors' 2-D example.
    Authors,
    /// [125, 1875], sized to the WAM (tact_control::sizing::WAM).
    Wam,
    /// [37.7, 566], sized to the Franka Emika Panda (tact_control::sizing::PANDA).
    Panda,
}

/// The normalisation of the residual covariance, eq. (3).
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum CovNorm {
    /// Divide by N − 1 (the authors' code).
    #[value(name = "n-1")]
    NMinusOne,
    /// Divide by N (the paper's text).
    #[value(name = "n")]
    N,
}

/// The form of eq. (1) used in reproduction.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum BlendArg {
    /// Σ h_i [K_i (μ_i − x) − κ^V ẋ], the paper's eq. (1).
    PerState,
    /// (Σ h_i K_i)(Σ h_i μ_i − x) − κ^V ẋ, the authors' code.
    Mixed,
}

#[derive(Args)]
pub struct LearnArgs {
    /// Demonstrations CSV (`demo,t,x,y[,z]`, optional `vx,..`, `ax,..`, `qw,qx,qy,qz`); repeat for several files.
    #[arg(long, required = true)]
    pub demos: Vec<PathBuf>,
    /// K, the number of states.
    #[arg(long)]
    pub states: usize,
    /// Where to write the model (JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// κ^P of the regression target Y = ẍ/κ^P + ẋ κ^V/κ^P + x.
    #[arg(long, default_value_t = 150.0)]
    pub kp: f64,
    /// κ^V, the damping.
    #[arg(long, default_value_t = 20.0)]
    pub kv: f64,
    /// The stiffness range [κ_min, κ_max] of eq. (4): `authors` is their 2-D example's [100, 200]; `wam`
    /// and `panda` are sized to that robot's inertia and torque limits (docs/method.md §5), what `tact
    /// simulate` learns with. Default: the --robot's range, else `authors`. --kp-min and --kp-max override
    /// either end.
    #[arg(long, value_enum)]
    pub range: Option<RangeArg>,
    /// The robot the skill is for (`wam`, `panda` or a URDF file): the stiffness range is its sizing.
    #[arg(long, value_name = "wam|panda|PATH.urdf")]
    pub robot: Option<PathBuf>,
    /// κ_min of the stiffness rescale, eq. (4) (default: the --range's).
    #[arg(long)]
    pub kp_min: Option<f64>,
    /// κ_max of the stiffness rescale, eq. (4) (default: the --range's).
    #[arg(long)]
    pub kp_max: Option<f64>,
    /// α of the training canonical system s_n = s_{n-1}(1 − α dt).
    #[arg(long, default_value_t = 2.0)]
    pub alpha: f64,
    /// Normalisation of the residual covariance, eq. (3).
    #[arg(long, value_enum, default_value = "n-1")]
    pub cov_norm: CovNorm,
    /// ρ in squared units of the data, the authors' form: W_i = (Σ_i + ρI)^{-1}. `--reg 1e-3` equals the
    /// authors' code; 0 is paper-literal. Without --reg and --reg-rel the regularisation is relative (3e-5).
    #[arg(long, conflicts_with = "reg_rel")]
    pub reg: Option<f64>,
    /// ρ relative to the data's own scale s² (the per-axis variance of every position sample): ρ·s² is added,
    /// so the same demonstrations in another unit of length learn the same stiffness. Default 3e-5, the
    /// authors' 1e-3 at their handwriting's scale.
    #[arg(long)]
    pub reg_rel: Option<f64>,
}

#[derive(Args)]
pub struct ReproduceArgs {
    /// The model (JSON from `tact learn`).
    #[arg(long)]
    pub model: PathBuf,
    /// Where to write the trajectories: `run,t,x,y[,z],vx,..,ax,..[,qw,qx,qy,qz]`.
    #[arg(long)]
    pub out: PathBuf,
    /// Number of steps (default: the mean length of the demonstrations).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Step in seconds (default: the demonstrations' sample period).
    #[arg(long)]
    pub dt: Option<f64>,
    /// Start point `x,y[,z]` (default: the mean start of the demonstrations); the start velocity is zero.
    #[arg(long, allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Form of eq. (1).
    #[arg(long, value_enum, default_value = "per-state")]
    pub blend: BlendArg,
    /// Number of stochastic reproductions, each with attractors drawn from N(μ_i, Σ_i) (0: one reproduction
    /// with the learned attractors).
    #[arg(long, default_value_t = 0)]
    pub stochastic: usize,
    /// Seed of the stochastic reproductions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

#[derive(Args)]
pub struct DemosArgs {
    /// The task.
    #[arg(long, value_enum)]
    pub task: TaskName,
    /// Number of demonstrations.
    #[arg(long, default_value_t = synthetic::DEFAULT_COUNT)]
    pub count: usize,
    /// Seed of the generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where to write the demonstrations (CSV).
    #[arg(long)]
    pub out: PathBuf,
}

/// `tact learn`.
pub fn learn(args: &LearnArgs) -> anyhow::Result<()> {
    let demos = demos_io::read_demos_files(&args.demos)?;
    let sized = |s: tact::control::sizing::TaskSizing| (s.stiffness_min, s.stiffness_max);
    let range = match (args.range, &args.robot) {
        (Some(RangeArg::Wam), _) => sized(tact::control::sizing::WAM),
        (Some(RangeArg::Panda), _) => sized(tact::control::sizing::PANDA),
        (None, Some(robot)) => {
            sized(crate::cli::simulate::robot_spec(Some(robot.as_path()))?.sizing)
        }
        (Some(RangeArg::Authors), _) | (None, None) => {
            let d = LearnParams::default();
            (d.kp_min, d.kp_max)
        }
    };
    let params = LearnParams {
        states: args.states,
        kp: args.kp,
        kv: args.kv,
        kp_min: args.kp_min.unwrap_or(range.0),
        kp_max: args.kp_max.unwrap_or(range.1),
        alpha: args.alpha,
        cov_norm: match args.cov_norm {
            CovNorm::NMinusOne => CovarianceNormalisation::NMinusOne,
            CovNorm::N => CovarianceNormalisation::N,
        },
        reg: args
            .reg
            .or(args.reg_rel)
            .unwrap_or(tact::skill::params::DEFAULT_RELATIVE_REG),
        reg_scale: if args.reg.is_some() {
            RegScale::Absolute
        } else {
            RegScale::Relative
        },
    };
    let model = learn_model(&demos, &params).map_err(|e| match e {
        SkillError::TooFewStates { .. } | SkillError::TooManyStates { .. } => {
            anyhow::Error::from(e)
        }
        other => anyhow::Error::from(other).context(format!(
            "learning from {}",
            args.demos
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    })?;
    model.save(&args.out)?;
    println!(
        "learned {} states from {} demonstrations ({} samples, D = {}, dt = {} s){} -> {}",
        model.states(),
        model.demos(),
        model.samples(),
        model.dim(),
        model.dt(),
        if model.stiffness_range_degenerate() {
            "; eigenvalue range degenerate: every stiffness is κ_max"
        } else {
            ""
        },
        args.out.display()
    );
    Ok(())
}

/// `tact reproduce`.
pub fn reproduce(args: &ReproduceArgs) -> anyhow::Result<()> {
    let model = SkillModel::load(&args.model)?;
    let start = match &args.start {
        None => None,
        Some(s) => {
            let v: Vec<f64> = s
                .split(',')
                .map(|p| p.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .with_context(|| format!("--start `{s}`: expected numbers x,y[,z]"))?;
            if v.len() != model.dim() {
                bail!(
                    "--start `{s}` has {} numbers, the model has dimension {}",
                    v.len(),
                    model.dim()
                );
            }
            Some(v)
        }
    };
    let opts = ReproduceOptions {
        steps: args.steps,
        dt: args.dt,
        start,
        blend: match args.blend {
            BlendArg::PerState => Blend::PerState,
            BlendArg::Mixed => Blend::Mixed,
        },
    };
    let runs = if args.stochastic == 0 {
        vec![model.reproduce(&opts)?]
    } else {
        model.reproduce_stochastic(&opts, args.stochastic, args.seed)?
    };
    demos_io::write_trajectories(&args.out, &runs, Some(&model))?;
    println!(
        "{} reproduction(s) of {} steps -> {}",
        runs.len(),
        runs.first().map_or(0, |r| r.steps()),
        args.out.display()
    );
    Ok(())
}

/// `tact demos`.
pub fn demos(args: &DemosArgs) -> anyhow::Result<()> {
    if args.count == 0 {
        bail!("--count must be at least 1");
    }
    let task = args.task.task();
    let demos = synthetic::generate(task, args.count, args.seed)?;
    demos_io::write_demos(&args.out, &demos)?;
    println!(
        "{} synthetic {} demonstrations ({} samples at {} s; the paper uses {} states) -> {}",
        demos.len(),
        task.name(),
        demos.iter().map(|d| d.samples()).sum::<usize>(),
        synthetic::DT,
        task.paper_states(),
        args.out.display()
    );
    Ok(())
}
