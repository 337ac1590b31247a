"""Both controllers from Python: their torques equal the Rust controllers' (built by tact-study for the
same task) on the same inputs, bit for bit; a step allocates nothing on the Rust side; telemetry,
reset and the output buffer."""

import math

import numpy as np
import pytest

import tact
from tact import _testing

# Python's constructors against the study's controllers (crates/tact-sim/src/controllers.rs).
MODES = {
    "superposition": lambda robot, setup: tact.Superposition(robot, setup.skill, **common(setup)),
    "qp-strict": lambda robot, setup: tact.Prioritized(
        robot, setup.skill, "strict", solver_time_limit=math.inf, **common(setup)
    ),
    "qp-weighted": lambda robot, setup: tact.Prioritized(
        robot, setup.skill, resolution="weighted", solver_time_limit=math.inf, **common(setup)
    ),
    "qp-strict+barrier": lambda robot, setup: tact.Prioritized(
        robot,
        setup.skill,
        "strict",
        barrier=True,
        solver_time_limit=math.inf,
        protective={"table": scene_table(setup)},
        object_points_in_tool=setup.object_points_in_tool,
        **common(setup),
    ),
}


def scene_table(setup):
    """The scene's table as mode (b)'s protective reaction and barrier are told about it."""
    scene = setup.scene
    return {"centre": list(scene["table_centre"]), "half_extents": list(scene["table_half_extents"])}


def common(setup):
    return dict(tool_point=setup.tool_point, control_period=setup.timestep)


def inputs(robot, setup, steps=600, near=True):
    """A movement about the start pose, and a head sampled at 30 Hz (20 ms old) beside the tool,
    looking away from it: every level of mode (b) gets work."""
    t = np.arange(steps) * setup.timestep
    freq = np.linspace(0.4, 1.1, robot.dof)
    phase = np.linspace(0.0, 2.0, robot.dof)
    q = setup.q_start + 0.15 * np.sin(2 * np.pi * freq * t[:, None] + phase)
    qd = 0.15 * 2 * np.pi * freq * np.cos(2 * np.pi * freq * t[:, None] + phase)
    head_t = np.full(steps, np.nan)
    head_p = np.zeros((steps, 3))
    head_q = np.tile([1.0, 0.0, 0.0, 0.0], (steps, 1))
    for k in range(0, steps, 33):
        head_t[k] = t[k] - 0.02
        offset = np.array([0.25, 0.15, 0.05]) if near else np.array([-3.0, 0.0, 1.0])
        head_p[k] = robot.tool_position(q[k]) + offset
        head_q[k] = [0.0, 0.0, 0.0, 1.0]  # looking along −x
    return t, q, qd, head_t, head_p, head_q


def step_all(ctrl, t, q, qd, head_t, head_p, head_q):
    out = []
    for k in range(len(t)):
        head = (head_t[k], head_p[k], head_q[k]) if np.isfinite(head_t[k]) else None
        out.append(ctrl.step(t[k], q[k], qd[k], head))
    return np.array(out)


@pytest.mark.parametrize("task", ["tray", "ironing"])
@pytest.mark.parametrize("mode", list(MODES))
def test_torques_equal_the_rust_controllers(wam, task, mode):
    setup = tact.task_setup(task, seed=1)
    # The task's robot: the arm with the task's load (the study's controllers' model).
    ctrl = MODES[mode](setup.robot, setup)
    data = inputs(setup.robot, setup)
    ours = step_all(ctrl, *data)
    theirs = _testing.reference_torques(setup, mode, *data)
    assert ours.shape == theirs.shape == (len(data[0]), 7)
    np.testing.assert_array_equal(ours, theirs)
    assert np.max(np.abs(ours)) > 1.0
    tele = ctrl.telemetry()
    assert tele["risk"] > 0.0 and tele["tracking"] in ("tracking", "holding")
    # The setup's own controller is the study's.
    again = step_all(setup.controller(mode), *data)
    np.testing.assert_array_equal(again, theirs)


@pytest.mark.parametrize("mode", list(MODES))
def test_reset_repeats_the_run_and_out_is_filled(wam, tray, mode):
    ctrl = MODES[mode](wam, tray)
    data = inputs(wam, tray, steps=200)
    first = step_all(ctrl, *data)
    ctrl.reset()
    second = step_all(ctrl, *data)
    # Bit for bit, every mode: reset also forgets tact-qp's warm starts (the active-set working sets
    # and the SVDs' starting V), which the cycles after would otherwise follow to round-off.
    np.testing.assert_array_equal(first, second)
    ctrl.reset()
    out = np.empty(7)
    got = ctrl.step(0.0, data[1][0], data[2][0], (data[3][0], data[4][0], data[5][0]), out=out)
    assert got is out
    np.testing.assert_array_equal(ctrl.torques, out)
    np.testing.assert_allclose(out, first[0], rtol=1e-6, atol=1e-6)


def test_telemetry(wam, tray):
    a = MODES["superposition"](wam, tray)
    b = MODES["qp-strict+barrier"](wam, tray)
    assert (a.mode, b.mode, a.dof) == ("superposition", "qp-strict", 7)
    head = (0.0, tray.robot.tool_position(tray.q_start) + [0.3, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
    for c in (a, b):
        c.step(0.0, tray.q_start, np.zeros(7), head)
        t = c.telemetry()
        for key in ("risk", "phase_rate", "phase_time", "distance", "tracking", "closest_point", "repulsion",
                    "tool_position", "task_force", "saturated_joints", "input_faults", "torques"):
            assert key in t, key
        assert 0.0 < t["distance"] < 0.5 and t["closest_link_name"].startswith("wam_")
        np.testing.assert_allclose(t["tool_position"], tray.robot.tool_position(tray.q_start), atol=1e-12)
    t = b.telemetry()
    assert t["fallbacks"] == 0 and t["outcome"] == "solved"
    # No barrier here: the protective reaction stays in its monitoring state.
    assert t["protective"] == "monitoring" and t["protective_reactions"] == 0
    assert t["hard_status"] in ("fast-path", "solved", "inactive", "not-run")
    assert isinstance(t["solver_calls"], int)


@pytest.mark.parametrize("mode", ["superposition", "qp-strict"])
def test_a_step_allocates_nothing_on_the_rust_side(wam, tray, mode):
    ctrl = MODES[mode](wam, tray)
    t, q, qd, head_t, head_p, head_q = inputs(wam, tray, steps=400, near=False)
    out = np.empty(7)
    for k in range(5):
        ctrl.step(t[k], q[k], qd[k])
    free = 0
    for k in range(5, len(t)):
        head = (head_t[k], head_p[k], head_q[k]) if np.isfinite(head_t[k]) else None
        before = _testing.allocations()
        ctrl.step(t[k], q[k], qd[k], head, out=out if k % 2 else None)
        allocations = _testing.allocations() - before
        # Mode (b) runs Clarabel when a fast path does not hold, and Clarabel allocates in its solve
        # (tests/prioritized_alloc.rs); every other step must allocate nothing.
        if ctrl.telemetry().get("solver_calls", 0) == 0:
            assert allocations == 0, f"step {k} allocated {allocations} times"
            free += 1
    assert free > 0.9 * (len(t) - 5)



def test_another_robot_is_controlled_at_its_last_link(tmp_path):
    from test_errors import small_urdf

    robot = tact.Robot.from_urdf(small_urdf(tmp_path))
    t = np.linspace(0.0, 1.0, 101)
    demos = [np.stack([0.1 + 0.1 * t, 0.0 * t + 0.01 * k, 0.5 - 0.1 * t], axis=1) for k in range(3)]
    skill = tact.learn(demos, states=3, dt=0.01)
    for ctrl in (tact.Superposition(robot, skill), tact.Prioritized(robot, skill)):
        tau = ctrl.step(0.0, np.zeros(3), np.zeros(3))
        assert tau.shape == (3,) and np.all(np.isfinite(tau))
