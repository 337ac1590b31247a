"""A controller for any robot: the shipped robots by name with what their URDF cannot carry, the
controllers' defaults from the robot they are given (the Rust sizing, read through the bindings), and
the risk monitor's settings as keywords, with their checks."""

import math

import numpy as np
import pytest

import tact
from test_control import inputs, step_all


@pytest.fixture(scope="module")
def panda():
    return tact.Robot.panda()


@pytest.fixture(scope="module")
def panda_tray():
    return tact.task_setup("tray", seed=1, robot="panda")


def test_the_shipped_robots_by_name(panda, urdf_file):
    assert tact.ROBOTS == ["wam", "panda", "fr3"]
    assert (panda.robot, panda.dof, panda.tool_link) == ("panda", 7, "panda_flange")
    # Menagerie's armature and joint damping (crates/tact-sim/src/panda.rs), libfranka's rate limit.
    np.testing.assert_array_equal(panda.armature, np.full(7, 0.1))
    np.testing.assert_array_equal(panda.joint_damping, np.full(7, 1.0))
    np.testing.assert_array_equal(panda.joint_friction, np.zeros(7))
    assert panda.torque_rate_limit == 1000.0
    assert panda.sizing == tact.PANDA_SIZING
    wam = tact.Robot.by_name("wam")
    assert (wam.robot, wam.tool_link, wam.torque_rate_limit) == ("wam", "wam_tool", None)
    assert wam.sizing == tact.WAM_SIZING
    np.testing.assert_array_equal(wam.armature, tact.WAM_ARMATURE)
    # The same model as Robot.wam(), whose dynamics test_dynamics checks against MuJoCo.
    q = np.linspace(-0.5, 0.5, 7)
    np.testing.assert_array_equal(wam.mass_matrix(q), tact.Robot.wam().mass_matrix(q))
    np.testing.assert_array_equal(tact.Robot.by_name("panda").gravity(q), panda.gravity(q))
    with pytest.raises(ValueError, match="robot 'kuka': expected one of 'wam', 'panda'"):
        tact.Robot.by_name("kuka")
    # A bare URDF is only what it says.
    bare = tact.Robot.from_urdf(urdf_file("wam7.urdf"))
    assert bare.robot is None and bare.tool_link == bare.link_names[-1]
    assert bare.sizing == tact.WAM_SIZING and bare.torque_rate_limit is None


def test_the_sizings_are_the_rust_librarys():
    # Read from tact_control::sizing through the bindings; the literals guard against a sizing that
    # silently became the other robot's.
    p, w = tact.PANDA_SIZING, tact.WAM_SIZING
    assert (w["virtual_mass"], w["max_repulsion"], w["stiffness_min"], w["stiffness_max"]) == (1.6, 30.0, 125.0, 1875.0)
    assert (p["virtual_mass"], p["max_repulsion"]) == (5.3, 30.0)
    # Steps 3 and 4 of the sizing: κ = f_max/(m_T·distance), 15 cm and 1 cm.
    assert p["stiffness_min"] == 30.0 / 5.3 / 0.15 and p["stiffness_max"] == 30.0 / 5.3 / 0.01
    skill = tact.learn(tact.synthetic_demos("tray", count=3), states=6, range="panda")
    assert (skill.params["kp_min"], skill.params["kp_max"]) == (p["stiffness_min"], p["stiffness_max"])


def test_a_panda_controller_with_no_options_is_sized_to_the_panda(panda, panda_tray):
    skill = panda_tray.skill
    for ctrl in (tact.Superposition(panda, skill), tact.Prioritized(panda, skill)):
        params = ctrl.params
        risk, tracker = params["monitor"]["risk"], params["monitor"]["tracker"]
        assert params["virtual_mass"] == panda.sizing["virtual_mass"] == tact.PANDA_SIZING["virtual_mass"]
        assert risk["max_force"] == panda.sizing["max_repulsion"] == tact.PANDA_SIZING["max_repulsion"]
        assert params["virtual_mass"] != tact.WAM_SIZING["virtual_mass"]
        assert params["tool_link"] == "panda_flange"
        # The risk monitor's defaults (tact_risk): the maximal-risk policy kept.
        assert tracker["never_seen"] == "maximal-risk"
        assert (risk["sigma_distance"], risk["sigma_gaze"], tracker["timeout"]) == (0.25, 1.0, 0.1)
    # Both modes carry the Panda's own 1000 N·m/s, which mode (b) keeps.
    assert tact.Prioritized(panda, skill).params["torque_rate_limit"] == 1000.0
    assert tact.Superposition(panda, skill).params["torque_rate_limit"] == 1000.0
    assert tact.controller_defaults()["torque_rate_limit"] is None
    assert tact.controller_defaults(panda)["virtual_mass"] == tact.PANDA_SIZING["virtual_mass"]
    assert tact.controller_defaults()["virtual_mass"] == tact.WAM_SIZING["virtual_mass"]


@pytest.mark.parametrize("mode", ["superposition", "qp-strict"])
def test_panda_controllers_equal_the_studys(panda, panda_tray, mode):
    """Built from Python with only the task's point and period, both modes are the study's own
    controllers on the Panda (tact_sim::controllers::task_params with the robot's rate limit), bit for
    bit; before, they ran the WAM's m_T and rate limit."""
    setup = panda_tray
    common = dict(tool_point=setup.tool_point, control_period=setup.timestep)
    if mode == "superposition":
        ours = tact.Superposition(setup.robot, setup.skill, **common)
    else:
        ours = tact.Prioritized(setup.robot, setup.skill, "strict", solver_time_limit=math.inf, **common)
    data = inputs(panda, setup, steps=300)
    np.testing.assert_array_equal(step_all(ours, *data), step_all(setup.controller(mode), *data))
    assert setup.controller(mode).params["virtual_mass"] == tact.PANDA_SIZING["virtual_mass"]


def test_a_shipped_robots_urdf_path_is_that_robot(urdf_file):
    setup = tact.task_setup("tray", seed=1, robot=urdf_file("panda.urdf"))
    robot = setup.robot
    assert robot.robot == "panda" and robot.tool_link == "panda_flange"
    np.testing.assert_array_equal(robot.armature, np.full(7, 0.1))
    assert setup.scene["tool_link"] == "panda_flange"
    np.testing.assert_array_equal(setup.scene["joint_damping"], np.full(7, 1.0))


def no_head_run(ctrl, setup, steps=20):
    for k in range(steps):
        ctrl.step(k * setup.timestep, setup.q_start, np.zeros(7))
    return ctrl.telemetry()


def test_never_seen_no_user_moves_and_the_default_holds(wam, tray):
    common = dict(tool_point=tray.tool_point, control_period=tray.timestep)
    held = no_head_run(tact.Superposition(wam, tray.skill, **common), tray)
    # The default: a user may be anywhere until seen, so r = 1 and α = 0: the clock never starts.
    assert (held["tracking"], held["risk"], held["phase_rate"], held["phase_time"]) == ("never-seen", 1.0, 0.0, 0.0)
    for ctrl in (
        tact.Superposition(wam, tray.skill, never_seen="no-user", **common),
        tact.Prioritized(wam, tray.skill, never_seen="no-user", solver_time_limit=math.inf, **common),
    ):
        moving = no_head_run(ctrl, tray)
        assert moving["risk"] == 0.0
        assert moving["phase_rate"] == ctrl.params["monitor"]["risk"]["max_phase_rate"] == 2.0
        assert moving["phase_time"] > 0.0
    faster = no_head_run(tact.Superposition(wam, tray.skill, never_seen="no-user", max_phase_rate=3.0, **common), tray)
    assert faster["phase_rate"] == 3.0


def test_the_tracking_timeout_and_the_prediction(wam, tray):
    q, qd = tray.q_start, np.zeros(7)
    tool = wam.tool_position(q)
    away = [0.0, 0.0, 0.0, 1.0]

    def run(steps=40, samples=(0, 33), **options):
        ctrl = tact.Superposition(wam, tray.skill, tool_point=tray.tool_point, **options)
        seen = []
        for k in range(steps):
            t = k * 1e-3
            head = None
            if k in samples:  # 30 Hz, the head walking 1 m/s along +y
                head = (t - 0.02, tool + [0.3, t, 0.0], away)
            ctrl.step(t, q, qd, head)
            seen.append(ctrl.telemetry())
        return seen

    default = run()
    assert [t["tracking"] for t in default[:3]] == ["tracking", "holding", "holding"]
    stale = run(tracking_timeout=0.025)
    # The first sample is 20 ms old when it arrives: 5 ms later it is stale, and r and α pass to the lost
    # head's values (r = 1, α = 0) over the 50 ms ramp.
    assert stale[4]["tracking"] == "holding" and stale[6]["tracking"] == "stale"
    assert stale[4]["risk"] < stale[6]["risk"] < 1.0
    lost = run(steps=70, samples=(0,), tracking_timeout=0.025)
    assert lost[60]["risk"] == 1.0 and lost[60]["phase_rate"] == 0.0
    # Between samples the predicted head moves with its estimated velocity; the held one does not.
    held = run(prediction=False)
    assert held[34]["distance"] == held[39]["distance"]
    assert default[34]["distance"] != default[39]["distance"]
    tuned = run(prediction={"max_speed": 0.5, "horizon": 0.05})
    assert tuned[39]["distance"] != default[39]["distance"]
    def prediction(**options):
        return tact.Superposition(wam, tray.skill, **options).params["monitor"]["tracker"]["prediction"]

    assert prediction(prediction=False) is None
    assert prediction(prediction={"horizon": 0.05})["horizon"] == 0.05


@pytest.mark.parametrize(
    "options, error, message",
    [
        (dict(never_seen="nobody"), ValueError, r"never_seen \(monitor.tracker.never_seen\): unknown variant `nobody`, expected `maximal-risk` or `no-user`"),
        (dict(never_seen=1), TypeError, r"never_seen \(monitor.tracker.never_seen\): invalid type: integer `1`"),
        (dict(sigma_distance=-0.1), ValueError, r"sigma_distance \(monitor.risk.sigma_distance\): -0.1 is outside its range: expected a finite number > 0"),
        (dict(sigma_gaze="wide"), TypeError, r"sigma_gaze \(monitor.risk.sigma_gaze\): invalid type: string \"wide\", expected f64"),
        (dict(tracking_timeout=0.0), ValueError, r"tracking_timeout \(monitor.tracker.timeout\): 0 is outside its range: expected a finite number > 0"),
        (dict(max_repulsion=math.nan), ValueError, r"max_repulsion \(monitor.risk.max_force\): nan is outside its range: expected a finite number"),
        (dict(max_phase_rate=math.inf), ValueError, r"max_phase_rate \(monitor.risk.max_phase_rate\): inf is outside its range: expected a finite number"),
        (dict(contact_distance=-1.0), ValueError, r"contact_distance \(monitor.risk.contact_distance\): -1 is outside its range: expected a finite number >= 0"),
        (dict(max_phase_time=0.0), ValueError, r"max_phase_time \(monitor.clock.max_phase_time\): 0 is outside its range: expected a finite number > 0"),
        (dict(prediction="yes"), TypeError, r"prediction \(monitor.tracker.prediction\): invalid type: string \"yes\""),
        (dict(prediction={"horizon": -1.0}), ValueError, r"prediction \(monitor.tracker.prediction.horizon\): -1 is outside its range: expected a finite number > 0"),
        (dict(prediction={"speed": 1.0}), TypeError, r"prediction \(monitor.tracker.prediction.speed\): unknown field; the fields of `monitor.tracker.prediction` are: acceleration_noise, "),
        (dict(monitor={"risk": {"sigma_gaze": -1}}), ValueError, r"monitor \(monitor.risk.sigma_gaze\): -1 is outside its range: expected a finite number > 0"),
        (dict(virtual_mass=0.0), ValueError, r"virtual_mass: 0 is outside its range: expected a finite number > 0"),
        (dict(saturate="no"), TypeError, r"saturate: invalid type: string \"no\", expected a boolean"),
        (dict(never_sen="no-user"), TypeError, "unexpected keyword argument 'never_sen'; the options are: .*never_seen"),
    ],
)
def test_bad_monitor_settings_name_the_keyword(wam, tray, options, error, message):
    for build in (tact.Superposition, tact.Prioritized):
        with pytest.raises(error, match=message):
            build(wam, tray.skill, **options)


def test_the_fr3_is_a_shipped_robot():
    fr3 = tact.Robot.fr3()
    assert "fr3" in tact.ROBOTS and "models/fr3.urdf" in tact.URDFS
    assert (fr3.robot, fr3.dof, fr3.tool_link, fr3.torque_rate_limit) == ("fr3", 7, "fr3_flange", 1000.0)
    # tact_robot::sizing::FR3: m_T = 5.6 kg, κ = f_max/(m_T·distance) at 15 cm and 1 cm.
    s = tact.FR3_SIZING
    assert (s["virtual_mass"], s["max_repulsion"]) == (5.6, 30.0)
    assert s["stiffness_min"] == 30.0 / 5.6 / 0.15 and s["stiffness_max"] == 30.0 / 5.6 / 0.01
    assert fr3.sizing == s
    # Menagerie's armature (crates/tact-robot/src/fr3.rs).
    np.testing.assert_array_equal(fr3.armature, [0.195, 0.195, 0.195, 0.195, 0.074, 0.074, 0.074])
    q = np.linspace(-0.5, 0.5, 7)
    np.testing.assert_array_equal(tact.Robot.by_name("fr3").mass_matrix(q), fr3.mass_matrix(q))
    with pytest.raises(ValueError, match="expected one of 'wam', 'panda', 'fr3'"):
        tact.Robot.by_name("fr4")


def test_the_fr3s_gravity_is_mujocos():
    """Gravity torques of tact.Robot.fr3() against MuJoCo's URDF import of the package's
    models/fr3.urdf at 200 random in-limit postures, norm-wise relative error under 1e-9 (the WAM's
    test_dynamics check)."""
    mujoco = pytest.importorskip("mujoco")
    fr3 = tact.Robot.fr3()
    m = mujoco.MjModel.from_xml_string(tact.URDFS["models/fr3.urdf"])
    assert m.nv == 7
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    lower, upper = fr3.limits["lower"], fr3.limits["upper"]
    worst = 0.0
    for _ in range(200):
        q = rng.uniform(lower, upper)
        d.qpos[:] = q
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        theirs = d.qfrc_bias.copy()
        worst = max(worst, np.max(np.abs(fr3.gravity(q) - theirs)) / np.max(np.abs(theirs)))
    assert worst < 1e-9, worst


def test_a_task_on_the_fr3():
    if not tact.SIMULATION:
        pytest.skip("the control wheel has no task set-ups")
    robot = tact.task_setup("tray", seed=1, robot="fr3").robot
    assert (robot.robot, robot.dof, robot.tool_link) == ("fr3", 7, "fr3_flange")
