//! A run on the robot as tact-sim's [`RunResult`]: the same metrics (tact-sim's [`MetricsRecorder`] and
//! [`QualityRecorder`]) and the same log rows as `tact simulate` writes, computed after the run from the
//! cycles the callback recorded. The head the distances are measured to is the scenario's true head
//! when the head came from a scenario, the head the controller believed in otherwise (a network source:
//! the truth is not known).
use tact_robot::collision::closest_point;
use tact_robot::jacobian::point_velocity;
use tact_robot::nalgebra::{self, Point3, Vector3};
use tact_robot::{RobotData, kinematics};
use tact_sim::metrics::{HeadApproach, MetricsRecorder, RunCounters};
use tact_sim::quality::QualityRecorder;
use tact_sim::run::{
    LogRow, ReferencePath, RunProfile, RunResult, RunSettings, TaskSetup, render_fields,
};
use tact_sim::scenario::ScenarioPlan;

use crate::cycle::{CycleSample, PERIOD};

/// The run's cycles as tact-sim's result. `plan` is the scenario the head came from (`None` for a
/// network head), `reference` the undisturbed simulated run of the same task and controller (for the
/// deviation and the task quality; empty for none), `mode_fields` the controller's field names,
/// `counters_at_start` the controller's counts before the first cycle
/// ([`crate::TorqueCycle::counters_at_start`]): the run's counters are the last cycle's less these.
pub fn run_result(
    setup: &TaskSetup,
    samples: &[CycleSample],
    counters_at_start: &RunCounters,
    mode_fields: Vec<&'static str>,
    plan: Option<&ScenarioPlan>,
    reference: ReferencePath<'_>,
    settings: &RunSettings,
) -> RunResult {
    let robot = &*setup.robot;
    let n = robot.dof_count();
    let mut kin = RobotData::new(robot);
    let mut recorder = MetricsRecorder::new(
        robot,
        samples.len(),
        (!reference.is_empty()).then(|| reference.points.to_vec()),
    )
    .with_protective_distance(settings.protective_distance)
    .with_head_radius(setup.scene.head_radius);
    let mut quality = QualityRecorder::new(setup.criteria, &setup.skill, reference);
    let tool_point = Point3::from(setup.tool_point);
    let phase_duration = setup.skill.phase_duration();
    let mut completed_at = None;
    let mut log = Vec::with_capacity(samples.len());
    let mut tool_path = Vec::with_capacity(samples.len());
    let mut phase_times = Vec::with_capacity(samples.len());
    for s in samples {
        let t = s.time;
        let q = &s.q[..n];
        kinematics::forward_velocities(robot, &mut kin, q, &s.qd[..n]);
        let tool = kin.point_in_world(setup.tool_link, &tool_point).coords;
        let telemetry = &s.telemetry;
        let head = match plan {
            Some(plan) => Some(plan.head_pose(t)),
            None => telemetry.believed_head,
        };
        let approach = head
            .and_then(|h| closest_point(robot, &mut kin, &Point3::from(h.position), 0.0))
            .map_or(HeadApproach::FAR, |c| HeadApproach {
                distance: c.distance,
                speed_toward: -point_velocity(&kin, c.link, &c.point_in_link).dot(&c.direction),
            });
        recorder.record(
            t,
            PERIOD,
            &tool,
            &s.tau[..n],
            approach,
            telemetry,
            s.compute_us,
        );
        recorder.record_joints(q);
        quality.record(
            &setup.skill,
            PERIOD,
            telemetry.phase_time,
            &tool,
            &kin.link_in_world(setup.tool_link)
                .rotation
                .to_rotation_matrix(),
            completed_at.is_none(),
        );
        tool_path.push(tool);
        phase_times.push(telemetry.phase_time);
        let shown = head.unwrap_or_else(|| {
            tact_risk::HeadPose::new(
                Vector3::repeat(f64::NAN),
                nalgebra::UnitQuaternion::identity(),
            )
        });
        log.push(LogRow {
            t,
            phase_time: telemetry.phase_time,
            risk: telemetry.risk,
            phase_rate: telemetry.phase_rate,
            distance: telemetry.distance,
            tool: tool.into(),
            closest_point: telemetry.closest_point,
            head: shown.position.into(),
            tau: s.tau[..n].to_vec(),
            outcome: telemetry.outcome,
            mode: s.mode[..s.mode_fields].to_vec(),
            render: render_fields(setup, q, &shown, telemetry, &Vector3::zeros()),
        });
        if completed_at.is_none() && telemetry.phase_time >= phase_duration {
            completed_at = Some(t);
        }
    }
    let last = setup.skill.attractor(setup.skill.states() - 1);
    let goal = Vector3::new(last[0], last[1], last[2]);
    let mut metrics = recorder.finish(completed_at, &goal);
    metrics.quality = quality.finish(completed_at.is_some(), metrics.final_error_m);
    if let Some(last) = samples.last() {
        metrics.set_counters(counters_at_start, &RunCounters::of(&last.telemetry));
    }
    // The robot's run has no simulation sections to time: its cycle times are in the metrics.
    RunResult {
        profile: RunProfile::default(),
        metrics,
        log,
        mode_fields,
        tool_path,
        phase_times,
    }
}
