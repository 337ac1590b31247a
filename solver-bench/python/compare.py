"""Every QP solver that qpsolvers reaches here, timed on solver-bench's recorded QPs (the exact problems
tact-qp posed to Clarabel in closed loop), with the agreement of each solver's solution and objective
with Clarabel's, in solver-bench's table layout.

    scripts/python-env --no-test                                   # the tact package in .venv/
    .venv/bin/pip install -r solver-bench/python/requirements.txt  # qpsolvers and its solvers
    .venv/bin/python solver-bench/python/compare.py [--record] [--recordings DIR] [--passes N]

The recordings are ``target/solver-bench/recordings/*.json`` (``--record`` makes them first with
``cargo run --release -p solver-bench -- record``, about a minute with the build done). They are read
with ``tact.qp.load_recording``.

Timers: each solver's own where it has one, around the same work for every QP (the QPs change every
cycle, so a solver's per-problem set-up, e.g. its factorisation, is part of the cost):

* Clarabel: its ``solve_time`` (the solver object, whose set-up is the symbolic KKT structure that
  tact-qp builds once, is made outside it);
* DAQP: its ``setup_time + solve_time`` (called directly, as qpsolvers calls it, since qpsolvers
  drops DAQP's info);
* ProxQP: its ``setup_time + solve_time`` (µs, from its info);
* OSQP: its ``run_time`` (set-up with the KKT factorisation, solve and polish);
* quadprog, and any other solver without a timer: qpsolvers' ``solve_time``, wall time around the
  solver's call (argument conversion included).

Settings: Clarabel qpsolvers' defaults; OSQP eps_abs = eps_rel = 1e-6, polishing on, 10 000
iterations (as solver-bench's Rust OSQP row); ProxQP eps_abs = 1e-9; DAQP and quadprog their
defaults. Agreement with Clarabel's solution in the same run, as solver-bench checks OSQP:
|f − f_Clarabel| ≤ 1e-6 + 1e-5·|f_Clarabel|, the solver's largest row violation ≤ 1e-5, and where P is
positive definite (a unique optimum; as solver-bench decides it, ``QP.strictly_convex``)
‖x − x_Clarabel‖∞ ≤ 1e-3.
"""

import argparse
import os
import platform
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

try:
    import qpsolvers
    import tact.qp
except ImportError as e:  # pragma: no cover - the message is the point
    sys.exit(
        f"compare.py needs the tact package and qpsolvers ({e}): run `scripts/python-env --no-test` and "
        "`.venv/bin/pip install -r solver-bench/python/requirements.txt`, then use .venv/bin/python"
    )

OBJECTIVE_ABS, OBJECTIVE_REL, VIOLATION, SOLUTION = 1e-6, 1e-5, 1e-5, 1e-3
PROBLEMS = ["hard", "safety", "task", "posture", "weighted"]


def machine():
    model = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return model, os.cpu_count(), os.getloadavg()[0]


def solve_daqp(qp):
    """DAQP directly (qpsolvers' conversion: G and A stacked, equality rows of sense 5): (x, µs)."""
    import daqp
    from ctypes import c_int

    P, q, G, h, A, b = qp.standard_form()
    blocks = [m for m in (G, A) if m is not None]
    Atot = np.vstack(blocks) if blocks else np.zeros((0, qp.n))
    bupper = np.concatenate([v for v in (h, b) if v is not None]) if blocks else np.zeros(0)
    blower = np.full(bupper.shape[0], -1e30)
    sense = np.zeros(bupper.shape[0], dtype=c_int)
    if A is not None:
        sense[(0 if G is None else G.shape[0]) :] = 5
    x, _, flag, info = daqp.solve(P, q, Atot, bupper, blower, sense)
    return (x if flag > 0 else None), (info["setup_time"] + info["solve_time"]) * 1e6


SETTINGS = {
    "osqp": dict(eps_abs=1e-6, eps_rel=1e-6, polishing=True, max_iter=10000, verbose=False),
    "proxqp": dict(eps_abs=1e-9, eps_rel=0.0, compute_timings=True),
}


def own_timer(name, solution):
    """The solver's own time for this solve [µs], and what it is."""
    extras = solution.extras or {}
    if name == "clarabel" and "solve_time" in extras:
        return extras["solve_time"] * 1e6, "Clarabel solve_time"
    if name == "proxqp" and "info" in extras:
        info = extras["info"]
        return info.setup_time + info.solve_time, "ProxQP setup_time + solve_time"
    if name == "osqp" and "info" in extras:
        return extras["info"].run_time * 1e6, "OSQP run_time (setup + solve + polish)"
    return solution.solve_time * 1e6, "wall time around the call (qpsolvers' solve_time)"


def solve(name, qp, problem):
    """(x or None, µs, timer description)."""
    if name == "daqp":
        x, us = solve_daqp(qp)
        return x, us, "DAQP setup_time + solve_time"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            solution = qpsolvers.solve_problem(problem, solver=name, **SETTINGS.get(name, {}))
        except Exception:  # a solver that refuses the problem (e.g. quadprog on a singular P)
            return None, float("nan"), "-"
    us, timer = own_timer(name, solution)
    return (solution.x if solution.found else None), us, timer


def percentile(values, p):
    v = np.sort(np.asarray(values))
    return float(v[int(round((len(v) - 1) * p))]) if len(v) else float("nan")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--recordings", type=Path, default=ROOT / "target" / "solver-bench" / "recordings")
    p.add_argument("--record", action="store_true", help="record afresh with solver-bench first")
    p.add_argument("--passes", type=int, default=1, help="timed solves of each QP per solver")
    p.add_argument("--limit", type=int, default=None, help="at most this many QPs per recording")
    p.add_argument("--solvers", default=None, help="comma-separated (default: every one qpsolvers reaches)")
    args = p.parse_args(argv)

    files = tact.qp.recordings(args.recordings)
    if args.record or not files:
        print(f"recording into {args.recordings} with solver-bench ...", file=sys.stderr)
        subprocess.run(
            ["cargo", "run", "--release", "-p", "solver-bench", "--", "record", "--out", str(args.recordings)],
            cwd=ROOT,
            check=True,
        )
        files = tact.qp.recordings(args.recordings)
    solvers = args.solvers.split(",") if args.solvers else list(qpsolvers.available_solvers)
    if "clarabel" not in solvers:
        sys.exit("Clarabel is the reference: install it (pip install clarabel)")
    solvers = ["clarabel"] + [s for s in solvers if s != "clarabel"]

    started = time.perf_counter()
    model, cores, load_start = machine()
    recs = [tact.qp.load_recording(f, limit=args.limit) for f in files]
    times = {}  # (solver, problem) -> [µs]
    timers = {}
    agreement = {}  # (solver, problem) -> dict
    recorded = {"worst_df": 0.0, "count": 0}
    cross = {}  # problem -> DAQP against quadprog where P ≻ 0
    for rec in recs:
        for qp in rec:
            P, q, G, h, A, b = qp.standard_form()
            problem = qpsolvers.Problem(P, q, G, h, A, b)
            pd = qp.strictly_convex()
            reference = None
            solved = {}
            for name in solvers:
                x = None
                for _ in range(args.passes):
                    x, us, timer = solve(name, qp, problem)
                    if x is not None:
                        times.setdefault((name, qp.problem), []).append(us)
                        timers[name] = timer
                a = agreement.setdefault(
                    (name, qp.problem),
                    dict(qps=0, solved=0, objective=0, solution=0, pd=0, df=0.0, dx=0.0, violation=0.0),
                )
                a["qps"] += 1
                if x is None:
                    continue
                a["solved"] += 1
                solved[name] = x
                if name == "clarabel":
                    reference = (x, qp.objective(x))
                    df = abs(reference[1] - qp.clarabel["objective"])
                    recorded["worst_df"] = max(recorded["worst_df"], df / (1.0 + abs(qp.clarabel["objective"])))
                    recorded["count"] += 1
                if reference is None:
                    continue
                f = qp.objective(x)
                df = abs(f - reference[1])
                violation = qp.violation(x)
                a["df"] = max(a["df"], df)
                a["violation"] = max(a["violation"], violation)
                if df <= OBJECTIVE_ABS + OBJECTIVE_REL * abs(reference[1]) and violation <= VIOLATION:
                    a["objective"] += 1
                if pd:
                    a["pd"] += 1
                    dx = float(np.max(np.abs(x - reference[0])))
                    a["dx"] = max(a["dx"], dx)
                    if dx <= SOLUTION:
                        a["solution"] += 1
            # The two active-set solvers against each other, and whose objective is lower.
            if pd and {"daqp", "quadprog", "clarabel"} <= solved.keys():
                c = cross.setdefault(qp.problem, dict(qps=0, dx=0.0, clarabel_disagrees=0, clarabel_higher=0))
                c["qps"] += 1
                c["dx"] = max(c["dx"], float(np.max(np.abs(solved["daqp"] - solved["quadprog"]))))
                if float(np.max(np.abs(solved["daqp"] - solved["clarabel"]))) > SOLUTION:
                    c["clarabel_disagrees"] += 1
                    if qp.objective(solved["clarabel"]) > qp.objective(solved["daqp"]):
                        c["clarabel_higher"] += 1
    wall = time.perf_counter() - started

    print(f"Machine: {model}, {cores} logical cores; {platform.platform()}; load average {load_start:.2f} at the "
          f"start, {os.getloadavg()[0]:.2f} at the end (other work shares the machine).  ")
    print(f"Run: {args.passes} pass(es) over the recorded QPs, {wall:.0f} s; qpsolvers {qpsolvers.__version__}, "
          f"solvers reached: {', '.join(solvers)}.  ")
    for rec in recs:
        print(f"Recording `{rec.run['name']}` ({rec.run['task']} task, `{rec.run['scenario']}` scenario): "
              f"{rec.qp_cycles} QP cycles, {len(rec)} QPs.  ")
    print()
    print("### Time per QP [µs], each solver's own timer")
    print()
    print("| item | count | p50 | p99 | max | timer |")
    print("|---|---:|---:|---:|---:|---|")
    for problem in PROBLEMS:
        for name in solvers:
            t = times.get((name, problem))
            if not t:
                continue
            print(f"| {name}/{problem} | {len(t)} | {percentile(t, 0.5):.3g} | {percentile(t, 0.99):.3g} | "
                  f"{max(t):.3g} | {timers.get(name, '-')} |")
    print()
    print("### p50 against Clarabel's, same QPs")
    print()
    print("| problem | " + " | ".join(f"{s} [µs]" for s in solvers) + " | " +
          " | ".join(f"{s}/clarabel" for s in solvers[1:]) + " |")
    print("|---|" + "---:|" * (2 * len(solvers) - 1))
    for problem in PROBLEMS:
        p50 = [percentile(times.get((s, problem), []), 0.5) for s in solvers]
        if np.isnan(p50[0]):
            continue
        print(f"| {problem} | " + " | ".join(f"{v:.3g}" for v in p50) + " | " +
              " | ".join(f"{v / p50[0]:.2f}" for v in p50[1:]) + " |")
    print()
    print("### Agreement with Clarabel (this run)")
    print()
    print(f"Objective: |f − f_Clarabel| ≤ {OBJECTIVE_ABS:g} + {OBJECTIVE_REL:g}·|f_Clarabel| and violation ≤ "
          f"{VIOLATION:g}; solution: ‖x − x_Clarabel‖∞ ≤ {SOLUTION:g} where P ≻ 0. Python's Clarabel against the "
          f"recorded (Rust) Clarabel objectives on {recorded['count']} QPs: worst |Δf|/(1 + |f|) "
          f"{recorded['worst_df']:.1e}.")
    print()
    print("| solver | problem | QPs | solved | objective agrees | solution agrees (P ≻ 0) | max abs Δf | "
          "max ‖Δx‖∞ (P ≻ 0) | max violation |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for name in solvers[1:]:
        for problem in PROBLEMS:
            a = agreement.get((name, problem))
            if not a:
                continue
            print(f"| {name} | {problem} | {a['qps']} | {a['solved']} | {a['objective']} | "
                  f"{a['solution']}/{a['pd']} | {a['df']:.1e} | {a['dx']:.1e} | {a['violation']:.1e} |")
    if cross:
        print()
        print("Where P ≻ 0 and all three solved: the two active-set solvers (DAQP, quadprog) against each other, and "
              "the QPs where Clarabel's solution is more than the tolerance from DAQP's, with how many of them "
              "Clarabel's objective is the higher.")
        print()
        print("| problem | QPs | max ‖x_DAQP − x_quadprog‖∞ | Clarabel's x off DAQP's | of which Clarabel's f higher |")
        print("|---|---:|---:|---:|---:|")
        for problem in PROBLEMS:
            c = cross.get(problem)
            if c:
                print(f"| {problem} | {c['qps']} | {c['dx']:.1e} | {c['clarabel_disagrees']} | {c['clarabel_higher']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
