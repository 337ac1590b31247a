#![allow(
    clippy::needless_range_loop,
    clippy::type_complexity,
    clippy::too_many_arguments,
    clippy::field_reassign_with_default
)]
//! Heap allocations per cycle, counted by a global allocator (only on this test's thread).
//!
//! 1. What Clarabel itself allocates inside one `solve()` of a problem of the crate's size.
//! 2. The controller's cycles whose every level is closed form: zero allocations.
//! 3. Cycles that call Clarabel: exactly (number of solves) × (Clarabel's per-solve count).
mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::*;
use tact_qp::*;

struct Counting;

thread_local! {
    static ON: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
    static BYTES: Cell<u64> = const { Cell::new(0) };
}

fn note(size: usize) {
    let _ = ON.try_with(|on| {
        if on.get() {
            COUNT.with(|c| c.set(c.get() + 1));
            BYTES.with(|b| b.set(b.get() + size as u64));
        }
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note(l.size());
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        note(l.size());
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, s: usize) -> *mut u8 {
        note(s);
        unsafe { System.realloc(p, l, s) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn counted<R>(f: impl FnOnce() -> R) -> (R, u64, u64) {
    COUNT.with(|c| c.set(0));
    BYTES.with(|b| b.set(0));
    ON.with(|on| on.set(true));
    let r = f();
    ON.with(|on| on.set(false));
    (r, COUNT.with(|c| c.get()), BYTES.with(|b| b.get()))
}

/// Per-solve allocations of a bare Clarabel solver of the level-2 problem's shape (7 variables,
/// 29 rows, dense), updated through the same data-update calls.
fn clarabel_per_solve() -> (u64, u64) {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
    let n = 7;
    let m = 4 * n + 1;
    let p = CscMatrix::from(
        &(0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        if j >= i {
                            if i == j { 2.0 } else { 0.1 }
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect::<Vec<Vec<f64>>>(),
    );
    let a = CscMatrix::from(
        &(0..m)
            .map(|i| {
                (0..n)
                    .map(|j| ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.4)
                    .collect()
            })
            .collect::<Vec<Vec<f64>>>(),
    );
    let q = vec![1.0; n];
    let b = vec![1.0; m];
    let settings = DefaultSettings {
        verbose: false,
        presolve_enable: false,
        equilibrate_enable: false,
        ..DefaultSettings::default()
    };
    let mut s = DefaultSolver::new(
        &p,
        &q,
        &a,
        &b,
        &[SupportedConeT::NonnegativeConeT(m)],
        settings,
    )
    .unwrap();
    s.solve();
    let mut per = vec![];
    for k in 0..20 {
        let qk = vec![1.0 + 0.01 * k as f64; n];
        let ((), c, by) = counted(|| {
            s.update_q(&qk).unwrap();
            s.solve();
        });
        assert_eq!(s.solution.status, clarabel::solver::SolverStatus::Solved);
        per.push((c, by));
    }
    assert!(
        per.windows(2).all(|w| w[0].0 == w[1].0),
        "Clarabel's per-solve count varies: {per:?}"
    );
    per[0]
}

#[test]
fn allocations_per_cycle() {
    let (per_solve, per_solve_bytes) = clarabel_per_solve();
    println!(
        "Clarabel allocates {per_solve} block(s), {per_solve_bytes} bytes, inside one solve()"
    );
    for res in [Resolution::Strict, Resolution::Weighted] {
        let mut s = QpSettings::default();
        s.resolution = res;
        s.solver.time_limit = 0.05;
        // Every cycle must reach its optimum here, whatever the machine's load: no cycle budget
        // (its own allocation-free path is tested with the robot, tests/prioritized_alloc.rs).
        s.budget = None;
        let mut rec = QpController::new(record_problem(7, 6), s.clone()).unwrap();
        let (hard, nominal) = (Scenario::hard(), Scenario::nominal());
        // A controller's problem is fixed: one controller per group of states.
        let mut groups = [
            (record_problem(7, 6), record(12, 300, &mut rec, false)),
            (problem(&hard, 7), Vec::new()),
            (problem(&nominal, 7), Vec::new()),
        ];
        let mut r = rng(77);
        for k in 0..300 {
            let mut inp = CycleInput::new(7, 6);
            let (g, sc) = if k % 2 == 0 {
                (1, &hard)
            } else {
                (2, &nominal)
            };
            fill(&mut r, &mut inp, sc);
            groups[g].1.push(inp);
        }
        let (mut fast_cycles, mut solver_cycles, mut calls) = (0u64, 0u64, 0u64);
        // With the fast paths on, and off (every active level through Clarabel, so that solver
        // cycles are counted whatever the fast paths' hit rate).
        let solvers = [LevelSolverKind::ActiveSet, LevelSolverKind::Clarabel];
        for ((p, inputs), solver) in groups.iter().flat_map(|g| solvers.map(|s| (g, s))) {
            let mut c = QpController::new(p.clone(), s.clone()).unwrap();
            c.set_level_solver(solver);
            // Warm-up: every solver has run once (first-use effects).
            for inp in inputs {
                c.solve(inp);
            }
            for inp in inputs {
                let (n_calls, count, _) = counted(|| {
                    c.solve(inp);
                    c.telemetry().solver_calls as u64
                });
                assert_eq!(c.telemetry().outcome, Outcome::Optimal);
                if n_calls == 0 {
                    fast_cycles += 1;
                    assert_eq!(
                        count, 0,
                        "{res:?}: a closed-form cycle allocated {count} times"
                    );
                } else {
                    solver_cycles += 1;
                    calls += n_calls;
                    assert_eq!(
                        count,
                        n_calls * per_solve,
                        "{res:?}: {count} allocations with {n_calls} Clarabel solves of {per_solve} each"
                    );
                }
            }
        }
        println!(
            "{res:?}: {fast_cycles} closed-form cycles with 0 allocations; {solver_cycles} solver cycles, \
             {calls} solves, allocations = solves × {per_solve} exactly (the crate's own code: 0)"
        );
        assert!(fast_cycles > 50 && solver_cycles > 50);
    }
}
