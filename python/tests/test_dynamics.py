"""tact.Robot against MuJoCo's own Python bindings on the same URDF, the package's models/wam7.urdf (as
tests/mujoco_agreement.rs does in Rust): 1000 random in-limit states, norm-wise relative errors
‖tact − MuJoCo‖∞ / ‖MuJoCo‖∞ per quantity, all under 1e-9."""

import mujoco
import numpy as np
import pytest

import tact
from conftest import random_states

STATES = 1000
TOLERANCE = 1e-9


def load_wam():
    """MuJoCo's URDF import of the WAM, the armature added (URDF cannot carry it), as
    crates/tact-sim/src/robot.rs's load_robot does."""
    m = mujoco.MjModel.from_xml_string(tact.URDFS["models/wam7.urdf"])
    assert m.nv == 7
    m.dof_armature[:] = tact.WAM_ARMATURE
    return m


class Worst:
    def __init__(self):
        self.value = 0.0

    def update(self, ours, theirs):
        ours, theirs = np.ravel(ours), np.ravel(theirs)
        scale = np.max(np.abs(theirs))
        diff = np.max(np.abs(ours - theirs))
        rel = diff / scale if scale > 0 else diff
        assert np.isfinite(rel)
        self.value = max(self.value, rel)


def test_robot_model_matches_the_urdf(wam, urdf_file):
    m = load_wam()
    assert wam.dof == m.nv == 7
    assert wam.link_names[-1] == "wam_tool"
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    assert wam.joint_names == names
    np.testing.assert_array_equal(wam.armature, tact.WAM_ARMATURE)
    np.testing.assert_array_equal(wam.limits["lower"], m.jnt_range[:, 0])
    np.testing.assert_array_equal(wam.limits["upper"], m.jnt_range[:, 1])
    from_file = tact.Robot.from_urdf(urdf_file("wam7.urdf"), armature=tact.WAM_ARMATURE)
    q = np.linspace(-0.5, 0.5, 7)
    np.testing.assert_array_equal(from_file.mass_matrix(q), wam.mass_matrix(q))


def test_dynamics_equal_mujoco_on_random_states(wam):
    m = load_wam()
    d = mujoco.MjData(m)
    tool = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "wam_tool")
    bodies = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in wam.link_names]
    worst = {k: Worst() for k in ("rnea", "mass_matrix", "gravity", "bias_forces", "tool_position", "link_poses")}
    full = np.zeros((7, 7))
    rne = np.zeros(7)
    for q, qd, qdd in zip(*random_states(wam, STATES, seed=2010)):
        d.qpos[:], d.qvel[:] = q, qd
        mujoco.mj_forward(m, d)
        # mj_rne is M(q)q̈ + C(q, q̇) without the armature: add it.
        d.qacc[:] = qdd
        mujoco.mj_rne(m, d, 1, rne)
        worst["rnea"].update(wam.rnea(q, qd, qdd), rne + m.dof_armature * qdd)
        mujoco.mj_fullM(m, d, full)
        worst["mass_matrix"].update(wam.mass_matrix(q), full)
        worst["bias_forces"].update(wam.bias_forces(q, qd), d.qfrc_bias)
        worst["tool_position"].update(wam.tool_position(q), d.xpos[tool])
        for link, b in enumerate(bodies[1:], start=1):
            pos, rot = wam.link_pose(q, link)
            worst["link_poses"].update(np.concatenate([pos, rot.ravel()]), np.concatenate([d.xpos[b], d.xmat[b]]))
        # Gravity: MuJoCo's bias force at rest.
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        worst["gravity"].update(wam.gravity(q), d.qfrc_bias)
    report = ", ".join(f"{k} {w.value:.1e}" for k, w in worst.items())
    print(f"\nmax relative error over {STATES} states: {report}")
    for k, w in worst.items():
        assert w.value <= TOLERANCE, f"{k}: {w.value:.3e}"


def test_arrays_lists_and_strides_give_the_same_numbers(wam):
    q = np.linspace(-0.3, 0.4, 7)
    strided = np.zeros(14)
    strided[::2] = q
    as_list = list(q)
    for same in (strided[::2], as_list, tuple(as_list)):
        np.testing.assert_array_equal(wam.gravity(same), wam.gravity(q))
    single = q.astype(np.float32)
    np.testing.assert_array_equal(wam.gravity(single), wam.gravity(single.astype(np.float64)))
    assert wam.gravity(q).dtype == np.float64
