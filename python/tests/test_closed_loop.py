"""The independent closed loop (python/examples/mujoco_loop.py): the WAM in MuJoCo's own Python bindings,
stepped by tact.Superposition and tact.Prioritized from MuJoCo's state with a simulated 30 Hz head,
completes the tray task, and its metrics agree with tact.simulate (tact-sim's Rust loop) on the same
set-up; and tact.Robot's gravity torques hold the arm in MuJoCo.

What differs between the two loops: the motion capture's jitter is drawn by numpy here, by Rust's
StdRng in tact-sim (the sample times differ by up to 4 ms), and the scene is built from Python. With
nobody near, the head's samples do not matter and the two runs agree to round-off; with the user
beside the path they differ by the jitter's effect."""

import pytest

import tact

# |python − rust| allowed per metric: (absolute, relative to rust's value). Measured (seed 1, a head
# walking through, where the jitter matters): 0 s, 3e-8 m, 7.6e-5 m, 3.1e-5 m, 3.8e-4 1/s, 6e-5 of
# the integral, 7e-6 of the peak torque, 0 fallbacks and saturated steps.
TOLERANCES = {
    "completion_time_s": (0.005, 0.0),
    "final_error_m": (1e-4, 0.0),
    "max_deviation_m": (1e-3, 0.02),
    "min_head_distance_m": (1e-3, 0.0),
    "min_phase_rate": (0.01, 0.0),
    "risk_integral_s": (1e-3, 0.02),
    "peak_torque_nm": (0.0, 0.01),
    "fallbacks": (0, 0.0),
    "saturated_steps": (2, 0.0),
}
# A head that stands still is seen the same whatever the sample times: the loops agree to round-off.
ROUND_OFF = (1e-12, 1e-9)
STATIC_HEAD = {"none", "early-inattentive"}


def agree(mine, theirs, tolerance=None):
    bad = []
    for key, (absolute, relative) in TOLERANCES.items():
        if tolerance is not None:
            absolute, relative = tolerance
        a, b = mine[key], theirs[key]
        if a is None or b is None:
            if a is not b:
                bad.append(f"{key}: {a} vs {b}")
            continue
        if abs(a - b) > absolute + relative * abs(b):
            bad.append(f"{key}: {a} vs {b}")
    return bad


@pytest.mark.parametrize("scenario", ["none", "early-inattentive", "walk-through"])
def test_mujoco_python_loop_completes_the_tray_task_and_agrees_with_tact_simulate(mujoco_loop, tray, scenario):
    scene = mujoco_loop.Scene(tray)
    for name, ctrl in mujoco_loop.controllers(tray).items():
        mine = mujoco_loop.paired(tray, ctrl, scene, scenario, seed=1)
        theirs = tact.simulate("tray", name, scenario, seed=1)
        print(f"\n{name} / {scenario}: " + ", ".join(
            f"{k} {mine[k]!r} (tact.simulate {theirs[k]!r})" for k in TOLERANCES))
        assert mine["completion_time_s"] is not None, f"{name} did not complete the tray task"
        assert mine["final_error_m"] < 0.01
        assert not agree(mine, theirs), agree(mine, theirs)
        if scenario in STATIC_HEAD:
            assert not agree(mine, theirs, ROUND_OFF), agree(mine, theirs, ROUND_OFF)
        if scenario != "none":
            assert mine["max_deviation_m"] > 0.01 and mine["min_phase_rate"] < 1.5
        assert mine["min_head_distance_m"] > 0.15


def test_gravity_hold_drifts_less_than_a_micrometre(mujoco_loop):
    drift, drop = mujoco_loop.gravity_hold(seconds=3.0)
    print(f"\ngravity hold 3 s: drift {drift:.2e} m, uncompensated drop {drop:.3f} m")
    assert drift < 1e-6
    assert drop > 0.1


def test_view_plays_the_run_in_mujocos_viewer_under_xvfb_and_says_so_without_a_display(mujoco_loop):
    """``mujoco_loop.py --view`` end to end: under a virtual display (Xvfb, from scripts/ensure-render
    --view) the run plays in ``mujoco.viewer`` and the example prints its metrics, as without the view;
    with no display it ends in one sentence that suggests ``tact render``."""
    import os
    import shutil
    import subprocess
    import sys

    assert shutil.which("xvfb-run"), "xvfb-run is missing: scripts/ensure-render --view installs it"
    args = [sys.executable, mujoco_loop.__file__, "--controller", "superposition", "--view"]
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    shown = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1280x720x24", *args], env=env,
                           capture_output=True, text=True, timeout=300)
    assert shown.returncode == 0, shown.stderr
    assert "tray / superposition / early-inattentive" in shown.stdout, shown.stdout
    completion = next(l for l in shown.stdout.splitlines() if "completion_time_s" in l).split()[1]
    assert float(completion) > 0, shown.stdout
    headless = subprocess.run(args, env=env, capture_output=True, text=True, timeout=60)
    assert headless.returncode != 0
    assert "no display" in headless.stderr and "tact render" in headless.stderr, headless.stderr
