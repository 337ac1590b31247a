//! The Markdown report of a run.
use std::fmt::Write;

use crate::bench::{OSQP_CONFIGS, PROBLEMS, Report};

/// A row's label in the table.
pub fn label(name: &str) -> String {
    let fixed = match name {
        "rnea/tact" => "tact RNEA (kinematics + dynamics)",
        "rnea/mujoco" => "MuJoCo mj_kinematics + mj_comPos + mj_comVel + mj_rne",
        "rnea/tact-positions-precomputed" => "tact RNEA, positions precomputed",
        "rnea/mujoco-positions-precomputed" => "MuJoCo mj_comVel + mj_rne, positions precomputed",
        "crba/tact" => "tact CRBA + LᵀDL factor (kinematics included)",
        "crba/mujoco" => "MuJoCo mj_kinematics + mj_comPos + mj_crb + mj_factorM",
        "crba/tact-positions-precomputed" => "tact CRBA + LᵀDL factor, positions precomputed",
        "crba/mujoco-positions-precomputed" => "MuJoCo mj_crb + mj_factorM, positions precomputed",
        "cycle/mode-a" => "mode (a) cycle (superposition)",
        "cycle/mode-b-strict" => "mode (b) cycle, strict",
        "cycle/mode-b-weighted" => "mode (b) cycle, weighted",
        "cycle/mode-b-strict-fastest-pass" => "mode (b) cycle, strict, each cycle's fastest pass",
        "cycle/mode-b-weighted-fastest-pass" => {
            "mode (b) cycle, weighted, each cycle's fastest pass"
        }
        "cycle/mode-b-strict-clarabel" => "mode (b) cycle, strict, Clarabel on every level",
        "cycle/mode-b-weighted-clarabel" => "mode (b) cycle, weighted, Clarabel on every level",
        "cycle/mode-b-strict-budget-default" => {
            "mode (b) cycle, strict, as on the robot (default budget)"
        }
        "cycle/mode-b-weighted-budget-default" => {
            "mode (b) cycle, weighted, as on the robot (default budget)"
        }
        "cycle/mode-b-strict-budget-small" => "mode (b) cycle, strict, small budget (30 µs)",
        "cycle/mode-b-weighted-budget-small" => "mode (b) cycle, weighted, small budget (30 µs)",
        "qp-solve/strict" => "tact-qp solve() alone, strict",
        "qp-solve/weighted" => "tact-qp solve() alone, weighted",
        _ => "",
    };
    if !fixed.is_empty() {
        return fixed.to_string();
    }
    let solvers = std::iter::once(("clarabel", "Clarabel"))
        .chain(OSQP_CONFIGS.iter().map(|c| (c.id, c.label)));
    for (solver, title) in solvers {
        if let Some(id) = name.strip_prefix(solver).and_then(|r| r.strip_prefix('/'))
            && let Some((_, _, _, l)) = PROBLEMS.iter().find(|p| p.0 == id)
        {
            return format!("{title}, {l}");
        }
    }
    name.to_string()
}

/// A time in µs with three significant digits or so.
pub fn us(v: f64) -> String {
    if !v.is_finite() {
        "–".to_string()
    } else if v < 10.0 {
        format!("{v:.2}")
    } else if v < 100.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.0}")
    }
}

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{:.1} %", 100.0 * v)
    } else {
        "–".to_string()
    }
}

fn sci(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.1e}")
    } else {
        "∞".to_string()
    }
}

/// Disagreements listed in the Markdown (the JSON has all).
pub const DISAGREEMENTS_SHOWN: usize = 12;

/// The whole report as Markdown.
pub fn markdown(r: &Report) -> String {
    let mut s = String::new();
    let m = &r.machine;
    let _ = writeln!(s, "# solver-bench\n");
    let _ = writeln!(
        s,
        "Machine: {}, {} logical cores ({} available to the process); {}; load average {} at the start, {} at the end (other work shares the machine).  ",
        m.cpu, m.cores, m.available_parallelism, m.os, m.load_start, m.load_end
    );
    let _ = writeln!(
        s,
        "Run: {}, {} pass{} over the recorded cycles, {:.0} s.  ",
        if r.quick { "quick subset" } else { "full" },
        r.passes,
        if r.passes == 1 { "" } else { "es" },
        r.wall_s
    );
    for rec in &r.recordings {
        let _ = writeln!(
            s,
            "Recording `{}` ({} task, `{}` scenario, mode (b) strict with the barrier): {} of {} cycles, {} of {} QP cycles ({} QPs).  ",
            rec.name,
            rec.task,
            rec.scenario,
            rec.cycles_used,
            rec.cycles,
            rec.qp_cycles_used,
            rec.qp_cycles,
            rec.qps_used
        );
    }

    let _ = writeln!(s, "\n## Time per call [µs] and heap allocations per call\n");
    let _ = writeln!(
        s,
        "| item | count | p50 | p99 | p99.9 | max | iterations max | allocs/call mean | allocs/call max |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for row in &r.rows {
        let a = r.allocations.iter().find(|a| a.name == row.name);
        let (mean, max) = match (a, r.checks.allocations_counted) {
            (Some(a), true) => (
                format!("{:.2}", a.per_call_mean),
                a.per_call_max.to_string(),
            ),
            _ => ("–".to_string(), "–".to_string()),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            label(&row.name),
            row.count,
            us(row.p50_us),
            us(row.p99_us),
            us(row.p999_us),
            us(row.max_us),
            row.max_iterations
                .map_or_else(|| "–".to_string(), |i| i.to_string()),
            mean,
            max
        );
    }

    let _ = writeln!(s, "\n## Ratios (of the p50s and of the p99s)\n");
    let _ = writeln!(s, "| ratio | p50 | p99 |");
    let _ = writeln!(s, "|---|---:|---:|");
    for q in &r.ratios {
        let _ = writeln!(s, "| {} | {:.2} | {:.2} |", q.name, q.p50, q.p99);
    }

    if !r.closed_loop.is_empty() {
        let _ = writeln!(
            s,
            "\n## The closed loop in MuJoCo\n\nWhole undisturbed tray runs (1 kHz control, MuJoCo at 1 ms, tact-sim's run loop without its log), the median of the runs: simulated time over wall time, the controller's median cycle and the rest of a step.\n"
        );
        let _ = writeln!(
            s,
            "| mode | simulated [s] | runs | real-time factor | cycle p50 [µs] | rest of a step [µs] |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|");
        for c in &r.closed_loop {
            let _ = writeln!(
                s,
                "| {} | {:.2} | {} | {:.0}× | {} | {} |",
                c.mode,
                c.simulated_s,
                c.wall_s.len(),
                c.real_time_factor,
                us(c.cycle_p50_us),
                us(c.rest_per_step_us)
            );
        }
    }

    if !r.deadline.is_empty() {
        let _ = writeln!(
            s,
            "\n## Cycle budget (mode (b) as on the robot: Clarabel's time limit and the budget on)\n\nDeadline events (cycles that ran out of budget) by cause, those that fell back (level 1 unfinished), other fallbacks, how far past the budget any cycle returned (p99 and max over every cycle; max over the cycles with an event), and the largest excess of a torque over its effort limit and of a torque step over its rate limit.\n"
        );
        let _ = writeln!(
            s,
            "| run | budget [µs] | cycles | events | before a solve | in a solve | fell back | other fallbacks | overshoot p99 [µs] | overshoot max [µs] | max with an event [µs] | effort excess [N·m] | rate excess [N·m] |"
        );
        let _ = writeln!(
            s,
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        );
        for d in &r.deadline {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1e} | {:.1e} |",
                label(&d.name),
                us(d.budget_us),
                d.cycles,
                d.events,
                d.before_solve,
                d.in_solve,
                d.fell_back,
                d.other_fallbacks,
                us(d.overshoot_p99_us),
                us(d.overshoot_max_us),
                us(d.overshoot_max_event_us),
                d.effort_excess_nm,
                d.rate_excess_nm
            );
        }
    }

    let _ = writeln!(
        s,
        "\n## Fast paths (mode (b); mode (a) has none)\n\nCycles without any Clarabel solve, and per level the share of its runs (fast path or Clarabel) that took the fast path.\n"
    );
    let _ = writeln!(s, "| mode | cycles | without Clarabel | per level |");
    let _ = writeln!(s, "|---|---:|---:|---|");
    for f in &r.fast_paths {
        let levels: Vec<String> = f
            .levels
            .iter()
            .map(|l| {
                format!(
                    "{} {} ({} fast, {} Clarabel, {} inactive)",
                    l.level,
                    pct(l.hit_rate),
                    l.fast,
                    l.solved + l.failed,
                    l.inactive
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            f.mode,
            f.cycles,
            pct(f.hit_rate),
            levels.join("; ")
        );
    }

    checkpoints_table(&mut s, r);

    let _ = writeln!(
        s,
        "\n## Active constraints in the recorded closed loop (mode (b) strict)\n\nTorque limits: some joint's torque at its effort limit or at its rate limit |τ − τ_prev| = Δτ_max (within 1e-6 of the box half-width). Barrier active: ḧ + k1ḣ + k0h ≤ 1e-3 m/s² at the applied torque. s* > 0: the joint-limit/barrier rows could not all be met.\n"
    );
    let _ = writeln!(
        s,
        "| recording | over | cycles | torque limits | effort | rate | barrier on | barrier active | s* > 0 | safety level on | Clarabel called |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for a in &r.active {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            a.recording,
            a.over,
            a.cycles,
            pct(a.torque_limits),
            pct(a.effort_limit),
            pct(a.rate_limit),
            pct(a.barrier_enabled),
            pct(a.barrier_active),
            pct(a.hard_infeasible),
            pct(a.safety_active),
            pct(a.clarabel_called)
        );
    }

    let t = &r.tolerance;
    let _ = writeln!(
        s,
        "\n## OSQP against Clarabel on the same QPs\n\nBoth solve every exported QP (the solve times above include the data update). Agreement on a QP: |f_OSQP − f_Clarabel| ≤ {:.0e} + {:.0e}·|f_Clarabel|, OSQP's constraint violation ≤ {:.0e}, and where P is positive definite (unique solution) ‖x_OSQP − x_Clarabel‖∞ ≤ {:.0e} (x: scaled torques u ∈ [−1, 1] and slacks). Levels 1-3 have a singular P (their optimum is a set), so there only the objective and feasibility are compared; Δτ = w∘Δu is the torque part in N·m.\n",
        t.objective_abs, t.objective_rel, t.violation, t.solution
    );
    let _ = writeln!(
        s,
        "| solver | problem | QPs | P ≻ 0 | Clarabel status | OSQP status | max ‖Δx‖∞ (P ≻ 0) | max \\|Δτ\\| [N·m] | max \\|Δf\\| | max violation OSQP / Clarabel | disagreements (no solution, f off, violated, only x off) |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---|---|---:|---:|---:|---:|---:|");
    for a in &r.agreement {
        let st = |v: &[(String, usize)]| {
            v.iter()
                .map(|(k, c)| format!("{k} {c}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} / {} | {} ({}, {}, {}, {}) |",
            a.solver,
            a.problem,
            a.qps,
            a.strictly_convex,
            st(&a.clarabel_status),
            st(&a.osqp_status),
            if a.strictly_convex > 0 {
                sci(a.max_dx_strictly_convex)
            } else {
                "–".to_string()
            },
            sci(a.max_dtau_nm),
            sci(a.max_dobjective),
            sci(a.max_violation_osqp),
            sci(a.max_violation_clarabel),
            a.disagreements,
            a.no_solution,
            a.objective_off,
            a.violation_off,
            a.solution_off_only
        );
    }
    if !r.disagreements.is_empty() {
        let shown = r.disagreements.len().min(DISAGREEMENTS_SHOWN);
        let _ = writeln!(
            s,
            "\nDisagreements: {} in all ({}); the {} largest |Δf| of the first configuration with any are shown, every one is in the JSON:\n",
            r.disagreements.len(),
            OSQP_CONFIGS
                .iter()
                .map(|c| format!(
                    "{} {}",
                    c.id,
                    r.disagreements.iter().filter(|d| d.solver == c.id).count()
                ))
                .collect::<Vec<_>>()
                .join(", "),
            shown
        );
        let _ = writeln!(
            s,
            "| solver | recording | cycle | problem | Clarabel | OSQP | ‖Δx‖∞ | \\|Δf\\| | f_Clarabel | violation OSQP | P ≻ 0 |"
        );
        let _ = writeln!(s, "|---|---|---:|---|---|---|---:|---:|---:|---:|---|");
        for d in r.disagreements.iter().take(shown) {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                d.solver,
                d.recording,
                d.cycle,
                d.problem,
                d.clarabel_status,
                d.osqp_status,
                sci(d.dx),
                sci(d.dobjective),
                sci(d.objective_clarabel),
                sci(d.violation_osqp),
                if d.strictly_convex { "yes" } else { "no" }
            );
        }
    } else {
        let _ = writeln!(s, "\nNo disagreement.");
    }

    if !r.absent_problems.is_empty() {
        let _ = writeln!(
            s,
            "\nNot in the recordings (Clarabel never solved them, even on every level): {}.",
            r.absent_problems.join(", ")
        );
    }

    let c = &r.checks;
    let _ = writeln!(s, "\n## Checks\n");
    let _ = writeln!(
        s,
        "- tact RNEA against MuJoCo mj_rne + armature·q̈ on the same states: max |Δτ| = {} N·m.",
        sci(c.rnea_max_diff_nm)
    );
    let _ = writeln!(
        s,
        "- tact CRBA against MuJoCo mj_fullM on the same states: max |ΔM| = {} kg·m².",
        sci(c.mass_matrix_max_diff)
    );
    let _ = writeln!(
        s,
        "- Mode (b) strict replayed on the recorded states against the recorded torques: max |Δτ| = {} N·m.",
        sci(c.replay_max_dtau_nm)
    );
    let _ = writeln!(
        s,
        "- Accuracy of the solver settings: every recorded QP input (strict and weighted, fast paths on and off) against the settings before the tuning (iterative refinement on): max |Δτ| = {} N·m.",
        sci(c.reference_settings_max_dtau_nm)
    );
    let _ = writeln!(
        s,
        "- Clarabel on the exported QPs against the recorded solutions: max |Δx| = {}.",
        sci(c.clarabel_replay_max_dx)
    );
    let _ = writeln!(
        s,
        "- Clarabel's data update (update_P/q/A/b, a copy) alone, included in its rows: p50 {} µs, p99 {} µs.",
        us(c.clarabel_update_p50_us),
        us(c.clarabel_update_p99_us)
    );
    if !c.allocations_counted {
        let _ = writeln!(
            s,
            "- Heap allocations were not counted (the counting allocator is not installed)."
        );
    }
    s
}

/// The checkpoints' table: attempts and hits in one pass, and the cycle with each left out.
fn checkpoints_table(s: &mut String, r: &Report) {
    let _ = writeln!(
        s,
        "\n## Checkpoints (mode (b), active-set cascade)\n\nEach of tact-qp's checkpoints (`tact_qp::Checkpoint`): how often the cascade tried it and how often it certified its level in one pass over the recorded cycles, and the cycle time with every checkpoint on and with this one left out (`Checkpoints::ALL.without(..)`; the two controllers interleaved pass by pass), with the cycles that then reach Clarabel; and the same comparison on the cycles where the checkpoint hits (each such cycle timed both ways, in every pass).\n"
    );
    let _ = writeln!(
        s,
        "| mode | checkpoint | cycles | tried | hit | hit rate | with: p50 / p99 [µs] | without: p50 / p99 [µs] | without: cycles with Clarabel | hit cycles p50, with / without [µs] |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for c in &r.checkpoints {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} / {} | {} / {} | {} | {} / {} |",
            c.mode,
            c.checkpoint,
            c.cycles,
            c.tried,
            c.hit,
            pct(c.hit_rate),
            us(c.with_p50_us),
            us(c.with_p99_us),
            us(c.without_p50_us),
            us(c.without_p99_us),
            c.without_clarabel_cycles,
            us(c.hit_cycles_with_p50_us),
            us(c.hit_cycles_without_p50_us)
        );
    }
}
