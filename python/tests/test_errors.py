"""Bad input raises a Python exception with the Rust error's message, never a crash; a step that
raises leaves the controller as it was."""

import math

import numpy as np
import pytest

import tact

THREE_LINKS = """<robot name="three">
  <link name="base"/>
  {links}
</robot>"""


def small_urdf(tmp_path, dof=3):
    links = []
    parent = "base"
    for i in range(dof):
        links.append(
            f"""<link name="l{i}"><inertial><mass value="1"/><origin xyz="0 0 0.1"/>
            <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
            <collision><geometry><sphere radius="0.05"/></geometry></collision></link>
            <joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>
            <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>"""
        )
        parent = f"l{i}"
    path = tmp_path / "small.urdf"
    path.write_text(THREE_LINKS.format(links="\n".join(links)))
    return path


def test_robot_loading(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.urdf"):
        tact.Robot.from_urdf(tmp_path / "nowhere.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><joint name='j' type='revolute'><parent link='a'/><child link='b'/></joint></robot>")
    with pytest.raises(ValueError, match="bad.urdf"):
        tact.Robot.from_urdf(bad)
    with pytest.raises(ValueError, match="armature"):
        tact.Robot.from_urdf(small_urdf(tmp_path), armature=[0.1, 0.2])
    small = tact.Robot.from_urdf(small_urdf(tmp_path), armature=[0.1, 0.2, 0.3])
    assert small.dof == 3


def test_dynamics_inputs(wam):
    q = np.zeros(7)
    with pytest.raises(ValueError, match="q must be 7 numbers"):
        wam.gravity(np.zeros(6))
    with pytest.raises(ValueError, match=r"q\[2\] = NaN is not finite"):
        wam.gravity([0, 0, math.nan, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="qdd must be 7 numbers"):
        wam.rnea(q, q, np.zeros((1, 7)))
    with pytest.raises(TypeError):
        wam.mass_matrix(["a"] * 7)
    with pytest.raises(TypeError, match="q must be an array of numbers, got None"):
        wam.gravity(None)
    with pytest.raises(ValueError, match="no link named 'hand'"):
        wam.link_pose(q, "hand")
    with pytest.raises(ValueError, match="margin"):
        wam.closest_point(q, [1, 0, 0], margin=-1)


def test_learning_inputs(tmp_path):
    demos = tact.synthetic_demos("tray", count=3, seed=1)
    with pytest.raises(ValueError, match="K = 0: at least 1 state"):
        tact.learn(demos, states=0)
    with pytest.raises(ValueError):
        tact.learn(demos, states=100000)
    with pytest.raises(ValueError, match="exclude each other"):
        tact.learn(demos, reg=1e-3, reg_rel=1e-4)
    with pytest.raises(ValueError, match="range"):
        tact.learn(demos, range="huge")
    with pytest.raises(ValueError, match="kp"):
        tact.learn(demos, kp=-1.0)
    with pytest.raises(ValueError, match="dt="):
        tact.learn([np.zeros((50, 3))])
    with pytest.raises(FileNotFoundError):
        tact.learn(tmp_path / "missing.csv")
    csv = tmp_path / "broken.csv"
    csv.write_text("demo,t,x,y,z\n1,0.0,0.1,0.2,0.3\n1,0.01,0.1,oops,0.3\n")
    with pytest.raises(ValueError, match=r"broken.csv:3: column `y`.*`oops` is not a number"):
        tact.read_demos(csv)
    with pytest.raises(ValueError, match="not finite"):
        tact.Demonstration(np.full((10, 3), np.nan), dt=0.01)
    with pytest.raises(ValueError, match="dt"):
        tact.Demonstration(np.zeros((10, 3)), dt=-1.0)
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    with pytest.raises(ValueError, match="bad.json"):
        tact.Skill.load(bad)
    skill = tact.learn(demos, states=6)
    with pytest.raises(ValueError, match="start has 2 numbers"):
        skill.reproduce(start=[0.0, 0.0])
    with pytest.raises(ValueError, match="blend"):
        skill.reproduce(blend="other")


def test_controller_construction(wam, tray):
    skill2d = tact.learn([np.stack([np.linspace(0, 1, 60), np.sin(np.linspace(0, 1, 60))], axis=1)] * 2, dt=0.01, states=3)
    with pytest.raises(ValueError, match="3-D"):
        tact.Superposition(wam, skill2d)
    with pytest.raises(TypeError, match="unexpected keyword argument 'stiffnes'"):
        tact.Superposition(wam, tray.skill, stiffnes=3)
    with pytest.raises(ValueError, match="resolution"):
        tact.Prioritized(wam, tray.skill, resolution="lexicographic")
    with pytest.raises(ValueError, match="control_period"):
        tact.Prioritized(wam, tray.skill, control_period=0.0)
    with pytest.raises(ValueError, match="no link named"):
        tact.Superposition(wam, tray.skill, tool_link="hand")
    with pytest.raises(ValueError, match="task_target"):
        tact.Prioritized(wam, tray.skill, task_target="speed")
    with pytest.raises(TypeError):
        tact.Superposition("wam", tray.skill)


@pytest.mark.parametrize("mode", ["superposition", "qp-strict"])
def test_bad_steps_raise_and_leave_the_controller_alone(wam, tray, tmp_path, mode):
    ctrl = tray.controller(mode)
    q, qd = tray.q_start, np.zeros(7)
    first = ctrl.step(0.0, q, qd)
    before = ctrl.telemetry()
    small = tact.Robot.from_urdf(small_urdf(tmp_path))
    cases = [
        (ValueError, "q must be 7 numbers", lambda: ctrl.step(0.001, np.zeros(small.dof), qd)),
        (ValueError, "qd must be 7 numbers", lambda: ctrl.step(0.001, q, np.zeros(8))),
        (ValueError, r"qd\[4\] = inf is not finite", lambda: ctrl.step(0.001, q, [0, 0, 0, 0, math.inf, 0, 0])),
        (ValueError, "q must be 7 numbers", lambda: ctrl.step(0.001, np.zeros((7, 1)), qd)),
        (ValueError, "t = NaN is not finite", lambda: ctrl.step(math.nan, q, qd)),
        (ValueError, "time went backwards", lambda: ctrl.step(-1.0, q, qd)),
        (ValueError, "head must be", lambda: ctrl.step(0.001, q, qd, head=(0.0, [1, 0, 0]))),
        (TypeError, "head must be", lambda: ctrl.step(0.001, q, qd, head=3.0)),
        (ValueError, "head position must be 3 numbers", lambda: ctrl.step(0.001, q, qd, head=(0.0, [1, 0], [1, 0, 0, 0]))),
        (ValueError, "zero norm", lambda: ctrl.step(0.001, q, qd, head=(0.0, [1, 0, 0], [0, 0, 0, 0]))),
        (ValueError, "head stamp", lambda: ctrl.step(0.001, q, qd, head=(math.nan, [1, 0, 0], [1, 0, 0, 0]))),
        (ValueError, r"head quaternion\[1\] = NaN", lambda: ctrl.step(0.001, q, qd, head=(0.0, [1, 0, 0], [1, math.nan, 0, 0]))),
        (TypeError, "out must be", lambda: ctrl.step(0.001, q, qd, out=[0.0] * 7)),
        (ValueError, "out must be 7 numbers", lambda: ctrl.step(0.001, q, qd, out=np.empty(3))),
        (ValueError, "out is read-only", lambda: ctrl.step(0.001, q, qd, out=np.broadcast_to(np.zeros(1), (7,)))),
    ]
    for error, message, call in cases:
        with pytest.raises(error, match=message):
            call()
    # Every case was refused before the controller was touched.
    after = ctrl.telemetry()
    assert after["input_faults"] == before["input_faults"] == 0
    assert after["time"] == before["time"] == 0.0
    np.testing.assert_array_equal(after["torques"], first)
    np.testing.assert_array_equal(ctrl.step(0.002, q, qd), ctrl.torques)
    assert np.all(np.isfinite(first))


def test_simulation_inputs(tmp_path):
    with pytest.raises(ValueError, match="unknown task 'cooking'"):
        tact.simulate(task="cooking")
    with pytest.raises(ValueError, match="unknown controller 'pid'"):
        tact.simulate(controller="pid")
    with pytest.raises(ValueError, match="unknown scenario `crowd`; valid scenarios: none, intrude"):
        tact.simulate(scenario="crowd")
    with pytest.raises(ValueError, match="--head-at does not apply to scenario `none`"):
        tact.simulate(scenario="none", head_at=0.5)
    with pytest.raises(ValueError, match="head-offset = 5 m is outside"):
        tact.simulate(scenario="intrude", head_offset=5.0)
    with pytest.raises(ValueError, match="gaze"):
        tact.simulate(scenario="intrude", gaze="sideways")
    with pytest.raises(ValueError, match="rate = 50"):
        tact.simulate(rate=50.0)
    with pytest.raises(ValueError, match="latency"):
        tact.simulate(latency=2.0)
    with pytest.raises(ValueError, match="mode \\(b\\) controllers only"):
        tact.simulate(controller="superposition", barrier=True)
    with pytest.raises(ValueError, match="loading the skill .*none.json"):
        tact.simulate(model=tmp_path / "none.json")
    with pytest.raises(ValueError, match="at least one"):
        tact.study(controllers=[], scenarios=["none"])
    with pytest.raises(ValueError, match="shard"):
        tact.study(controllers=["superposition"], scenarios=["none"], shard="3/2")
    with pytest.raises(ValueError, match="listed twice"):
        tact.study(controllers=["superposition", "superposition"], scenarios=["none"], tasks=["tray"])
    with pytest.raises(ValueError, match="unknown task"):
        tact.task_setup("cooking")
