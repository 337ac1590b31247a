"""The user's own strategy in a study: a Python class runs in the same paired reference/scenario runs
as the built-ins and is named by its class; a strategy that wraps a built-in is that built-in to the
last digit; unusable torques get the conservative fallback, exceptions end the study with an error
naming the controller, and neither deadlocks the study's worker threads."""

import csv
import math

import numpy as np
import pytest

import tact
from tact import _testing

# What differs between two runs of the same controller: the machine's timing.
TIMING = {"cycle_us_p50", "cycle_us_p99", "cycle_us_max", "wall_s"}


class Wrapped:
    """tact.Superposition built from the run's set-up with nothing but the task's point and period:
    the robot's sizing does the rest, so it is the study's own mode (a)."""

    name = "wrapped-superposition"

    def __init__(self, setup):
        self.inner = tact.Superposition(
            setup.robot, setup.skill, tool_point=setup.tool_point, control_period=setup.timestep
        )
        self.resets = 0

    def step(self, t, q, qd, head):
        return self.inner.step(t, q, qd, head)

    def reset(self):
        self.resets += 1
        self.inner.reset()

    def telemetry(self):
        return self.inner.telemetry()


def test_a_python_strategy_equals_the_builtin_it_wraps(tmp_path):
    out = tmp_path / "study"
    records = tact.study(
        controllers=["superposition", Wrapped],
        scenarios=["none", "early-inattentive"],
        tasks=["tray"],
        seeds=1,
        jobs=2,
        out=out,
    )
    assert [(r["controller"], r["scenario"]) for r in records] == [
        ("superposition", "none"),
        ("superposition", "early-inattentive"),
        ("wrapped-superposition", "none"),
        ("wrapped-superposition", "early-inattentive"),
    ]
    for builtin, mine in zip(records[:2], records[2:]):
        assert builtin["completed"] and mine["completed"]
        assert builtin["fallbacks"] == mine["fallbacks"] == 0
        for key, value in builtin.items():
            if key not in TIMING | {"controller", "job"}:
                assert mine[key] == value, key
    assert records[1]["max_deviation_m"] > 0.01
    # The study's tables carry the class's name beside the built-in's.
    with open(out / "runs.csv") as f:
        assert {row["controller"] for row in csv.DictReader(f)} == {"superposition", "wrapped-superposition"}
    assert "wrapped-superposition" in (out / "summary.md").read_text()


def test_a_factory_function_is_named_by_its_name(tray):
    def gravity_only(setup):
        robot = setup.robot

        class Hold:
            def step(self, t, q, qd, head):
                return robot.gravity(q)

        return Hold()

    (r,) = tact.study(controllers=[gravity_only], scenarios=["none"], tasks=["tray"], jobs=1)
    # No telemetry: the run has no phase time, so it never completes (4 × the nominal duration).
    assert r["controller"] == "gravity_only" and not r["completed"]
    assert r["risk_integral_s"] == 0.0 and r["fallbacks"] == 0
    assert r["simulated_s"] > 3.9 * tray.duration


def test_unusable_torques_get_gravity_compensation(tray):
    robot = tray.robot
    n = robot.dof

    class Faulty:
        name = "faulty"

        def __init__(self, setup):
            self.k = 0

        def step(self, t, q, qd, head):
            self.k += 1
            k = self.k - 1
            if k % 4 == 1:
                return [math.nan] * n  # a NaN: NonFiniteOutput
            if k % 4 == 2:
                return np.zeros(n + 1)  # the wrong length: InvalidInput
            if k % 4 == 3:
                return (1.0,) * (n - 1)  # too short, as a tuple
            return np.full(n, 0.5)

    steps = 40
    t = np.arange(steps) * tray.timestep
    q = tray.q_start + 0.1 * np.sin(np.arange(steps)[:, None] * 0.1 + np.arange(n))
    qd = np.zeros((steps, n))
    got = _testing.step_strategy(tray, Faulty, t, q, qd)
    effort = robot.limits["effort"]
    for k in range(steps):
        if k % 4 == 0:
            np.testing.assert_array_equal(got["torques"][k], np.full(n, 0.5))
            assert got["outcomes"][k] == "solved"
        else:
            np.testing.assert_array_equal(got["torques"][k], np.clip(robot.gravity(q[k]), -effort, effort))
            assert got["outcomes"][k] == "fallback"
    assert got["fallbacks"] == 3 * steps // 4
    assert np.all(np.isfinite(got["torques"]))


def test_a_study_counts_the_fallbacks():
    class Nan:
        name = "nan"

        def __init__(self, setup):
            self.inner = Wrapped(setup)

        def step(self, t, q, qd, head):
            self.inner.step(t, q, qd, head)
            return np.full(7, math.nan)

        def telemetry(self):
            return self.inner.telemetry()

    (r,) = tact.study(controllers=[Nan], scenarios=["none"], tasks=["tray"], jobs=1)
    # Every cycle held against gravity: counted, and the tray goes nowhere near its goal.
    assert r["fallbacks"] == r["steps"] > 1000
    assert r["final_error_m"] > 0.05


class Boom(Wrapped):
    name = "boom"

    def step(self, t, q, qd, head):
        if t >= 0.5:
            raise ZeroDivisionError("the user's bug")
        return super().step(t, q, qd, head)


@pytest.mark.parametrize("jobs", [1, 2])
def test_an_exception_ends_the_study_and_names_the_controller(jobs):
    with pytest.raises(RuntimeError, match=r"controller 'boom' raised in step at t = 0\.5\d* s on the tray task: "
                                           r"ZeroDivisionError: the user's bug") as caught:
        tact.study(
            controllers=["superposition", Boom],
            scenarios=["none", "early-inattentive", "late-inattentive"],
            tasks=["tray"],
            jobs=jobs,
        )
    assert isinstance(caught.value.__cause__, ZeroDivisionError)


def test_the_other_failures_end_the_study_too(tmp_path):
    class Broken:
        def __init__(self, setup):
            raise ValueError("no skill for me")

        def step(self, t, q, qd, head):
            return np.zeros(7)

    with pytest.raises(RuntimeError, match=r"controller 'Broken' raised when built for the tray task: ValueError: no skill for me"):
        tact.study(controllers=[Broken], scenarios=["none"], tasks=["tray"], jobs=2)

    class Words(Wrapped):
        name = "words"

        def step(self, t, q, qd, head):
            return "torques"

    out = tmp_path / "words"
    with pytest.raises(RuntimeError, match=r"controller 'words' raised in step at t = 0 s on the tray task: "
                                           r"TypeError: step returned str, expected 7 joint torques") as caught:
        tact.study(controllers=[Words], scenarios=["none"], tasks=["tray"], jobs=1, out=out)
    assert isinstance(caught.value.__cause__, TypeError)
    assert not out.exists(), "no folder of runs that ended on the fallback torque"

    class BadTelemetry(Wrapped):
        name = "bad-telemetry"

        def telemetry(self):
            return {"risk": "high"}

    with pytest.raises(RuntimeError, match=r"telemetry\(\)\['risk'\] must be a number"):
        tact.study(controllers=[BadTelemetry], scenarios=["none"], tasks=["tray"], jobs=1)

    class NoStep:
        def __init__(self, setup):
            pass

    with pytest.raises(RuntimeError, match="has no method step"):
        tact.study(controllers=[NoStep], scenarios=["none"], tasks=["tray"])


def test_bad_controller_entries_are_refused():
    class Superposition(Wrapped):
        name = "superposition"

    with pytest.raises(ValueError, match="'superposition' is a built-in controller's"):
        tact.study(controllers=[Superposition], scenarios=["none"], tasks=["tray"])
    with pytest.raises(TypeError, match="a controller is a name .* or a Python class or factory"):
        tact.study(controllers=[42], scenarios=["none"], tasks=["tray"])
    with pytest.raises(TypeError, match="controllers must be a list"):
        tact.study(controllers="superposition", scenarios=["none"], tasks=["tray"])
    with pytest.raises(ValueError, match="listed twice"):
        tact.study(controllers=[Wrapped, Wrapped], scenarios=["none"], tasks=["tray"])


def test_python_threads_run_beside_a_study_of_python_strategies():
    """The study's workers take the GIL per cycle and give it back: a Python thread of the user's keeps
    running meanwhile, and the records are those of a study run alone. (The thread sleeps between its
    counts: a thread that never blocks holds the GIL for the interpreter's switch interval, 5 ms, each
    time a worker asks for it, and the study then waits about that long per cycle.)"""
    import threading
    import time

    stop = threading.Event()
    counted = [0]

    def count():
        while not stop.is_set():
            counted[0] += 1
            time.sleep(1e-3)

    alone = tact.study(controllers=[Wrapped], scenarios=["early-inattentive"], tasks=["tray"], jobs=2)
    worker = threading.Thread(target=count)
    worker.start()
    try:
        beside = tact.study(controllers=[Wrapped], scenarios=["early-inattentive"], tasks=["tray"], jobs=2)
    finally:
        stop.set()
        worker.join()
    assert counted[0] > 0
    for a, b in zip(alone, beside):
        assert {k: v for k, v in a.items() if k not in TIMING} == {k: v for k, v in b.items() if k not in TIMING}
