//! New: the safety–task trade-off (docs/method.md §6.6, `tact_study::tradeoff`): per robot and task, the
//! mean closest approach of the head against the mean ∫d_M dt, one point per strategy (mode (a), mode (b)
//! strict) over the early and late inattentive users, with the impedance baseline at the constant
//! stiffnesses of the robot's sweep (κ_min/2 to 2·κ_max) drawing the constant-stiffness frontier.
use std::path::{Path, PathBuf};

use tact_sim::RobotSpec;
use tact_sim::controllers::{ControllerKind, ControllerOptions};
use tact_study::tradeoff::{TradeoffPoint, figure, impedance_at, points, stiffness_sweep};
use tact_study::{NamedScenario, Silent, Study, StudyController, StudySpec};

use crate::{FigureError, Result, Settings};

/// File stem.
pub const NAME: &str = "tradeoff";

/// The robots of the figure, by name.
pub const ROBOTS: [&str; 2] = ["wam", "panda"];

/// The points of every robot, each task named `<robot> <task>`.
#[derive(Debug, Clone)]
pub struct TradeoffData {
    pub points: Vec<TradeoffPoint>,
}

/// The study behind one robot's panels: 3 seeds (1 when quick), the two inattentive intrusions.
pub fn study_points(robot: RobotSpec, settings: &Settings) -> Result<Vec<TradeoffPoint>> {
    let mut controllers = vec![
        StudyController::builtin(ControllerKind::Superposition, ControllerOptions::default()),
        StudyController::builtin(ControllerKind::QpStrict, ControllerOptions::default()),
    ];
    controllers.extend(stiffness_sweep(&robot.sizing).into_iter().map(impedance_at));
    let scenarios = ["early-inattentive", "late-inattentive"]
        .iter()
        .map(|s| NamedScenario::preset(s))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let spec = StudySpec {
        seeds: if settings.quick {
            vec![1]
        } else {
            vec![1, 2, 3]
        },
        ..StudySpec::new(robot, controllers, scenarios)
    };
    let records = Study::new(spec)?.run(None, settings.threads, &Silent)?;
    Ok(points(&records))
}

impl TradeoffData {
    /// Runs the studies of every robot of [`ROBOTS`].
    pub fn compute(settings: &Settings) -> Result<Self> {
        let mut all = Vec::new();
        for name in ROBOTS {
            let robot = RobotSpec::by_name(name).ok_or_else(|| FigureError::Compute {
                figure: NAME,
                message: format!("no robot {name}"),
            })?;
            all.extend(study_points(robot, settings)?.into_iter().map(|mut p| {
                p.task = format!("{name} {}", p.task);
                p
            }));
        }
        Ok(Self { points: all })
    }
}

/// Writes `tradeoff.svg` and `tradeoff.png`.
pub fn write(dir: &Path, data: &TradeoffData) -> Result<Vec<PathBuf>> {
    let mut tasks: Vec<String> = data.points.iter().map(|p| p.task.clone()).collect();
    tasks.dedup();
    let mut chart = figure(&data.points, &tasks);
    chart.columns = 2;
    let (svg, png) = (
        dir.join(format!("{NAME}.svg")),
        dir.join(format!("{NAME}.png")),
    );
    chart.write_svg(&svg).map_err(|e| draw_error(&svg, e))?;
    chart.write_png(&png).map_err(|e| draw_error(&png, e))?;
    Ok(vec![svg, png])
}

fn draw_error(path: &Path, e: impl std::fmt::Display) -> FigureError {
    FigureError::Draw {
        file: path.display().to_string(),
        message: e.to_string(),
    }
}
