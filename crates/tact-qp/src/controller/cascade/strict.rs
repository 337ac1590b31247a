//! The strict resolution's plan: the closed-form hierarchy, computed first, is the first
//! candidate of every level and, where it meets a level's rows, that level's optimum and the
//! optimum of every level below (`checkpoints`).

use super::super::Workspace;
use super::super::hierarchy::{SafetyRows, closed_form};
use super::super::scaling::tau_from_qdd;
use super::{ClosedFormRow, Margins, Model, Plan, SafetyForm, SafetyTerm, TaskForm};
use crate::settings::{Level, Resolution};

/// The strict cascade's plan, after its closed form (into `scratch.tau` and
/// `scratch.tau_closed_form`).
pub(super) fn plan(m: &Model, ws: &mut Workspace) -> Plan {
    let last = m.settings.lowest_level;
    let obj = &ws.prep.objectives;
    let one_sided = ws.prep.one_sided.on;
    let safety = match (obj.safety_on, one_sided) {
        (false, _) => SafetyForm::Inactive,
        (true, false) => SafetyForm::Objective,
        (true, true) => SafetyForm::OneSided,
    };
    // With task damping ρ > 0 the task level is ½‖e‖²_W + ½ρ‖q̈ − q̈⁰‖²_M with q̈⁰ the
    // closed form: the level is strictly convex, the posture acts through q̈⁰ and level 4
    // has nothing left to do.
    let task = if ws.prep.damping.weight > 0.0 && last >= Level::Task {
        TaskForm::Damped
    } else {
        TaskForm::Plain
    };
    let closed_form_row = strict_closed_form(m, ws, last, task);
    Plan {
        resolution: Resolution::Strict,
        last,
        margins: Margins::new(&m.settings.tolerances, 4),
        task,
        safety,
        closed_form_row,
        slack_bound: None,
        safety_term: SafetyTerm::Absent,
    }
}

/// The closed-form hierarchy from q̈ = 0 into `scratch.tau` and `scratch.tau_closed_form`
/// (and q̈⁰ when damped). A one-sided safety row is first left out; if that optimum violates
/// it, the row is put on top as an equality (exact: if the optimum of the levels below ignoring
/// a half-space lies outside it, their optimum within it lies on its boundary), for the damped
/// task level one rank-one step away.
fn strict_closed_form(m: &Model, ws: &mut Workspace, last: Level, task: TaskForm) -> ClosedFormRow {
    let rank = m.settings.tolerances.rank;
    let (prep, scratch) = (&mut ws.prep, &mut ws.scratch);
    let one_sided = prep.one_sided.on;
    let top = if one_sided {
        SafetyRows::LeftOut
    } else {
        SafetyRows::OnTop
    };
    prep.build_chain(rank, top);
    closed_form(prep, scratch, last);
    let damped = task == TaskForm::Damped;
    if damped {
        prep.set_damping_reference(&scratch.qdd);
    }
    let mut row = ClosedFormRow::Met;
    if one_sided && !(prep.qdd_safety_margin(&scratch.qdd) >= 0.0) {
        row = ClosedFormRow::Imposed;
        let stepped = damped && prep.damped_row_step(&mut scratch.qdd, &mut scratch.work_joints);
        if !stepped {
            prep.build_chain(rank, SafetyRows::OnTop);
            closed_form(prep, scratch, last);
        }
    }
    tau_from_qdd(prep, scratch);
    scratch.tau_closed_form.copy_from_slice(&scratch.tau);
    row
}
