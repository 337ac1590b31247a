"""The cost of ``ctrl.step`` from Python against the Rust cycle alone, in the same run.

The inputs are the cycles of a tray run with a user beside the path (early-inattentive), recorded in
the MuJoCo-Python loop of examples/mujoco_loop.py. Each controller replays them (reset first) in
rounds that alternate: the Rust cycle alone (``tact._testing.bench_cycle``: the same
controller stepped in a Rust loop, each cycle timed with ``Instant``), ``ctrl.step`` returning a new
array, and ``ctrl.step(..., out=buffer)``, each call timed with ``time.perf_counter_ns``. The
overhead is the difference of the medians (and of the 99th percentiles); the timer's own cost,
measured in the same way around nothing, is printed and included in the Python columns.

Then the cost of a strategy written in Python as ``tact.study`` runs it (``_testing.step_strategy``:
the study's wrapper stepping the Python object on a Rust thread, the GIL taken each cycle, each cycle
timed with ``Instant``), over the same cycles: a strategy that returns a constant array (what the
wrapper itself costs: the GIL, the arguments, reading the torques), one that wraps
``tact.Superposition`` without ``telemetry``, and the same with ``telemetry()`` (as a study needs
it), against mode (a)'s Rust cycle alone.

    .venv/bin/python python/bench_step.py [--rounds 5]
"""

import argparse
import importlib.util
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
# Python puts this script's folder first on sys.path, and python/tact there is the package's source,
# without its compiled module: import the installed package instead.
sys.path = [p for p in sys.path if Path(p or ".").resolve() != HERE]

import numpy as np  # noqa: E402

import tact  # noqa: E402
from tact import _testing  # noqa: E402


def load_example():
    spec = importlib.util.spec_from_file_location("mujoco_loop", HERE / "examples" / "mujoco_loop.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def record_inputs(loop, setup):
    scene = loop.Scene(setup)
    ctrl = tact.Superposition(setup.robot, setup.skill)
    _, path = loop.run(setup, ctrl, scene, loop.undisturbed(setup))
    plan = setup.plan("early-inattentive", path)
    record = []
    loop.run(setup, ctrl, scene, plan, reference_path=path, record=record)
    t = np.array([r[0] for r in record])
    q = np.array([r[1] for r in record])
    qd = np.array([r[2] for r in record])
    heads = [r[3] for r in record]
    ht = np.array([h[0] if h else np.nan for h in heads])
    hp = np.array([h[1] if h else np.zeros(3) for h in heads])
    hq = np.array([h[2] if h else np.array([1.0, 0, 0, 0]) for h in heads])
    return t, q, qd, heads, ht, hp, hq


def python_steps(ctrl, t, q, qd, heads, out):
    ctrl.reset()
    ns = np.empty(len(t))
    clock = time.perf_counter_ns
    step = ctrl.step
    for k in range(len(t)):
        started = clock()
        step(t[k], q[k], qd[k], heads[k], out)
        ns[k] = clock() - started
    return ns


def timer_cost(count):
    ns = np.empty(count)
    clock = time.perf_counter_ns
    for k in range(count):
        started = clock()
        ns[k] = clock() - started
    return ns


class Constant:
    """The wrapper's own cost: no work in Python but returning the torques."""

    name = "constant"

    def __init__(self, setup):
        self.tau = np.zeros(setup.robot.dof)

    def step(self, t, q, qd, head):
        return self.tau


class Wrapped:
    """tact.Superposition as a Python strategy, as python/tests/test_strategy.py runs it."""

    name = "wrapped"

    def __init__(self, setup):
        self.inner = tact.Superposition(
            setup.robot, setup.skill, tool_point=setup.tool_point, control_period=setup.timestep
        )

    def step(self, t, q, qd, head):
        return self.inner.step(t, q, qd, head)

    def reset(self):
        self.inner.reset()


class WrappedWithTelemetry(Wrapped):
    name = "wrapped-telemetry"

    def telemetry(self):
        return self.inner.telemetry()


def stats(ns):
    us = np.asarray(ns) / 1e3
    return float(np.median(us)), float(np.percentile(us, 99))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rounds", type=int, default=5)
    args = p.parse_args(argv)
    loop = load_example()
    setup = tact.task_setup("tray", seed=1)
    t, q, qd, heads, ht, hp, hq = record_inputs(loop, setup)
    print(f"{len(t)} recorded cycles of tray / early-inattentive; {args.rounds} alternating rounds each")
    timer = stats(timer_cost(len(t) * args.rounds))
    print(f"perf_counter_ns around nothing: median {timer[0]:.3f} µs, p99 {timer[1]:.3f} µs")
    rows = []
    for name, ctrl in loop.controllers(setup).items():
        rust, new, into = [], [], []
        buffer = np.empty(ctrl.dof)
        for _ in range(args.rounds):
            rust.append(_testing.bench_cycle(ctrl, t, q, qd, ht, hp, hq))
            new.append(python_steps(ctrl, t, q, qd, heads, None))
            into.append(python_steps(ctrl, t, q, qd, heads, buffer))
        r, a, b = (stats(np.concatenate(x)) for x in (rust, new, into))
        rows.append((name, r, a, b))
    print()
    print("| controller | Rust cycle alone p50 / p99 [µs] | ctrl.step p50 / p99 [µs] | ctrl.step(out=) p50 / p99 [µs] "
          "| overhead p50 (new array / out=) [µs] | overhead p99 [µs] |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name, r, a, b in rows:
        print(f"| {name} | {r[0]:.2f} / {r[1]:.2f} | {a[0]:.2f} / {a[1]:.2f} | {b[0]:.2f} / {b[1]:.2f} "
              f"| {a[0] - r[0]:.2f} / {b[0] - r[0]:.2f} | {a[1] - r[1]:.2f} / {b[1] - r[1]:.2f} |")
    print()
    rust = tact.Superposition(setup.robot, setup.skill, tool_point=setup.tool_point, control_period=setup.timestep)
    strategies = (Constant, Wrapped, WrappedWithTelemetry)
    times = {s.name: [] for s in strategies}
    alone = []
    for _ in range(args.rounds):
        alone.append(_testing.bench_cycle(rust, t, q, qd, ht, hp, hq))
        for s in strategies:
            times[s.name].append(_testing.step_strategy(setup, s, t, q, qd, ht, hp, hq)["ns"])
    r = stats(np.concatenate(alone))
    print("| a Python strategy in a study, per cycle | p50 / p99 [µs] | beyond mode (a)'s Rust cycle, p50 [µs] |")
    print("| --- | ---: | ---: |")
    print(f"| mode (a), the Rust cycle alone | {r[0]:.2f} / {r[1]:.2f} | |")
    for name, label in (
        ("constant", "returns a constant array (the wrapper alone)"),
        ("wrapped", "wraps tact.Superposition, no telemetry"),
        ("wrapped-telemetry", "wraps tact.Superposition with telemetry() (as a study runs it)"),
    ):
        a = stats(np.concatenate(times[name]))
        beyond = "" if name == "constant" else f"{a[0] - r[0]:.2f}"
        print(f"| {label} | {a[0]:.2f} / {a[1]:.2f} | {beyond} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
