"""tact's controllers in a closed loop built with MuJoCo's own Python bindings (not tact-sim).

The WAM is loaded from ``models/wam7.urdf`` by ``mujoco.MjSpec``; the scene (the table, the tray under
the tool plate, the user's head as a mocap body, a torque motor per joint, the armature, the joint
damping and friction) is built here as crates/tact-sim/src/scene.rs builds it. At 1 kHz, ``tact``'s
controllers step from MuJoCo's state, with the head seen through a simulated 30 Hz motion capture
(20 ms latency, ±2 ms jitter). The task, the start configuration and the scenario's geometry come
from ``tact.task_setup`` and ``TaskSetup.plan``, so the run is the one ``tact.simulate`` makes, and
``--compare`` prints both side by side:

    .venv/bin/python python/examples/mujoco_loop.py --scenario early-inattentive --compare

``--hold`` runs the gravity-compensation hold instead (τ = g(q) from ``tact.Robot``, 3 s). ``--view``
plays the (disturbed) run in MuJoCo's interactive viewer (``mujoco.viewer.launch_passive``) in real
time, with the closest point x_O, the repulsion f_O as an arrow at it, the tool's path so far and a
heads-up text (t, r, α, d, tracking); with no display it says so and suggests ``tact render``.
"""

import argparse
import math
import os
import sys
import time

import mujoco
import numpy as np

import tact

# What crates/tact-sim/src/scene.rs adds to the robot (the values of SceneSpec are TaskSetup.scene).
ROBOT_CONTACT_BIT = 2
TRAY = dict(pos=(0.0, 0.0, 0.01), mass=0.3, inertia=(0.001, 0.0023, 0.0033), half=(0.15, 0.1, 0.005))
IRON_MASS, IRON_INERTIA, IRON_HALF = 0.6, (0.0005, 0.0012, 0.0014), (0.1, 0.05)
LOW_FRICTION = (0.1, 0.005, 0.0001)


class Scene:
    """The compiled MuJoCo model of a task and the ids the loop needs."""

    def __init__(self, setup, table=True):
        s = setup.scene
        spec = mujoco.MjSpec.from_string(s["urdf_xml"])
        spec.option.timestep = setup.timestep
        world = spec.worldbody
        if table:
            cx, cy, top = s["table_centre"]
            body = world.add_body(name="table", pos=[cx, cy, top - 0.02])
            body.add_geom(
                name="table_top",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[s["table_half_extents"][0], s["table_half_extents"][1], 0.02],
                rgba=[0.55, 0.4, 0.3, 1.0],
                friction=LOW_FRICTION,
                contype=1,
                conaffinity=ROBOT_CONTACT_BIT | 1,
            )
            if s["object"] == "iron":
                body.add_geom(
                    name="napkin",
                    type=mujoco.mjtGeom.mjGEOM_BOX,
                    pos=[0.0, 0.0, 0.0205],
                    size=[0.15, 0.15, 0.0005],
                    contype=0,
                    conaffinity=0,
                )
        head = world.add_body(name="head", pos=[2.0, 0.0, 1.6], mocap=True)
        head.add_geom(
            name="head_sphere",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[s["head_radius"], 0.0, 0.0],
            rgba=[0.9, 0.75, 0.6, 0.6],
            contype=0,
            conaffinity=0,
        )
        head.add_geom(
            name="head_gaze",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[0.0, 0.0, 0.0, 0.35, 0.0, 0.0],
            size=[0.008, 0.0, 0.0],
            contype=0,
            conaffinity=0,
        )
        robot = setup.robot
        tool = spec.body(s["tool_link"])
        if s["object"] == "tray":
            tray = tool.add_body(name="tray", pos=list(TRAY["pos"]))
            tray.mass = TRAY["mass"]
            tray.inertia = list(TRAY["inertia"])
            # The inertial frame given explicitly, as tact-sim's scene does: left to MuJoCo's compiler
            # the centre of mass would lie a further `pos` out.
            tray.ipos, tray.iquat, tray.explicitinertial = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], True
            tray.add_geom(
                name="tray_plate",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=list(TRAY["half"]),
                contype=ROBOT_CONTACT_BIT,
                conaffinity=0,
            )
        elif s["object"] == "iron":
            offset = s["iron_sole_offset"]
            iron = tool.add_body(name="iron", pos=[0.0, 0.0, offset * 0.5])
            iron.mass = IRON_MASS
            iron.inertia = list(IRON_INERTIA)
            iron.ipos, iron.iquat, iron.explicitinertial = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], True
            iron.add_geom(
                name="iron_sole",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[IRON_HALF[0], IRON_HALF[1], offset * 0.5],
                friction=LOW_FRICTION,
                contype=ROBOT_CONTACT_BIT,
                conaffinity=0,
            )
        effort = robot.limits["effort"]
        for name, e in zip(robot.joint_names, effort):
            a = spec.add_actuator()
            a.trntype = mujoco.mjtTrn.mjTRN_JOINT
            a.target = name
            a.ctrlrange = [-e, e]
            a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            a.set_to_motor()
        m = spec.compile()
        m.dof_armature[:] = robot.armature
        m.dof_damping[:] = s["joint_damping"]
        m.dof_frictionloss[:] = s["joint_friction"]
        links = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in robot.link_names]
        for g in range(m.ngeom):
            if m.geom_bodyid[g] in links:
                m.geom_contype[g] = ROBOT_CONTACT_BIT
                m.geom_conaffinity[g] = 0
        self.model = m
        self.n = robot.dof
        self.tool_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, s["tool_link"])
        head_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "head")
        self.head_mocap = m.body_mocapid[head_body]


class MotionCapture:
    """Head samples at 30 Hz with jitter, delivered after a latency (tact-sim's mocap.rs, with
    numpy's random numbers): ``poll`` returns the newest sample that has arrived, or None."""

    def __init__(self, rate=30.0, latency=0.02, jitter=0.002, seed=0):
        self.period, self.latency, self.jitter = 1.0 / rate, latency, jitter
        self.rng = np.random.default_rng(seed)
        self.next_capture = 0.0
        self.in_flight = []

    def poll(self, now, position, quaternion, visible):
        if now + 1e-12 >= self.next_capture:
            if visible and len(self.in_flight) < 16:
                self.in_flight.append((now, position.copy(), quaternion.copy()))
            j = self.rng.uniform(-self.jitter, self.jitter) if self.jitter > 0 else 0.0
            self.next_capture += max(self.period + j, 0.25 * self.period)
        arrived = [s for s in self.in_flight if now + 1e-12 >= s[0] + self.latency]
        if not arrived:
            return None
        self.in_flight = [s for s in self.in_flight if now + 1e-12 < s[0] + self.latency]
        return max(arrived, key=lambda s: s[0])


class View:
    """MuJoCo's passive viewer on a run (``--view``): the scene every 1/30 s of simulated time, paced to
    real time, with the markers ``tact render`` draws from the controller's telemetry: x_O, f_O at x_O
    (1 cm per N), the tool's path so far, and a heads-up text."""

    FPS = 30.0
    # The fixed camera per task of ``tact render`` (crates/tact-render/src/camera.rs, CameraSpec::for_task):
    # lookat [m], distance [m], azimuth and elevation [degrees].
    CAMERAS = {
        "tray": ((0.45, 0.0, 0.5), 2.1, 150.0, -22.0),
        "ironing": ((0.55, 0.0, 0.4), 1.7, 145.0, -28.0),
    }

    def __init__(self, m, d, task):
        import mujoco.viewer

        # The scene has no light of its own: the brighter headlight ``tact render`` uses.
        m.vis.headlight.ambient[:] = 0.35
        m.vis.headlight.diffuse[:] = 0.65
        m.vis.headlight.specular[:] = 0.2
        self.viewer = mujoco.viewer.launch_passive(m, d, show_left_ui=False, show_right_ui=False)
        lookat, distance, azimuth, elevation = self.CAMERAS[task]
        with self.viewer.lock():
            cam = self.viewer.cam
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.lookat[:] = lookat
            cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
        self.started = time.perf_counter()
        self.next = 0.0
        self.path = []

    def running(self):
        return self.viewer.is_running()

    def _geom(self, scn, kind, size, pos, rgba):
        if scn.ngeom >= scn.maxgeom:
            return None
        g = scn.geoms[scn.ngeom]
        mujoco.mjv_initGeom(g, kind, np.asarray(size, float), np.asarray(pos, float), np.eye(3).ravel(),
                            np.asarray(rgba, np.float32))
        scn.ngeom += 1
        return g

    def frame(self, t, tele, tool):
        if t + 1e-12 < self.next or not self.viewer.is_running():
            return
        self.next += 1.0 / self.FPS
        self.path.append(np.array(tool))
        with self.viewer.lock():
            scn = self.viewer.user_scn
            scn.ngeom = 0
            for p in self.path[-400:]:
                self._geom(scn, mujoco.mjtGeom.mjGEOM_SPHERE, [0.006] * 3, p, [0.1, 0.4, 1.0, 0.8])
            xo, fo = np.array(tele["closest_point"]), np.array(tele["repulsion"])
            if np.all(np.isfinite(xo)) and math.isfinite(tele["distance"]):
                self._geom(scn, mujoco.mjtGeom.mjGEOM_SPHERE, [0.02] * 3, xo, [1.0, 0.6, 0.0, 0.9])
                if np.linalg.norm(fo) > 1e-6:
                    g = self._geom(scn, mujoco.mjtGeom.mjGEOM_ARROW, [0.0] * 3, xo, [0.9, 0.1, 0.1, 1.0])
                    if g is not None:
                        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_ARROW, 0.01, xo, xo + 0.01 * fo)
        self.viewer.set_texts(
            (None, None, f"t {t:.2f} s  r {tele['risk']:.2f}  alpha {tele['phase_rate']:.2f}  "
             f"d {tele['distance']:.2f} m  head {tele['tracking']}", "")
        )
        self.viewer.sync()
        wait = self.started + t - time.perf_counter()
        if wait > 0:
            time.sleep(wait)

    def close(self):
        self.viewer.close()


def display_or_exit():
    """Exits with one sentence where no display exists."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        sys.exit("--view opens a window, and there is no display (neither DISPLAY nor WAYLAND_DISPLAY is "
                 "set): render the run offscreen instead, e.g. `tact simulate ... --render run.mp4` or "
                 "`tact render RUN_DIR --out run.mp4`")


def undisturbed(setup):
    """The plan of the undisturbed run: nobody near (the head 3 m behind the robot), no push."""
    return setup.plan("none", np.zeros((0, 3)))


def run(setup, ctrl, scene, plan, reference_path=None, seed=1, settle=0.5, max_factor=4.0, record=None,
        view=False):
    """One run of ``setup`` under ``ctrl`` in ``scene``, the head and push of ``plan``, measured as
    tact-sim measures a run (crates/tact-sim/src/run.rs, metrics.rs). Returns the metrics and the
    tool path; ``record``, a list, gets every cycle's input (t, q, qd, head); ``view`` plays it in
    MuJoCo's viewer (:class:`View`)."""
    m = scene.model
    d = mujoco.MjData(m)
    n = scene.n
    d.qpos[:n] = setup.q_start
    mujoco.mj_forward(m, d)
    ctrl.reset()
    robot = setup.robot
    mocap = MotionCapture(tact.MOCAP["rate"], tact.MOCAP["latency"], tact.MOCAP["jitter"], seed)
    dt = setup.timestep
    steps = math.ceil((max_factor * setup.duration + settle) / dt)
    tau = np.zeros(n)
    tool_path = np.zeros((steps, 3))
    min_distance, peak, risk_integral, min_rate, saturated = math.inf, 0.0, 0.0, math.inf, 0
    completed_at = None
    limits = robot.limits
    limit_violation = 0.0
    phase_duration = setup.phase_duration
    fallbacks_before = ctrl.telemetry()["fallbacks"]
    cycle_ns = []
    viewer = View(m, d, setup.task) if view else None
    k = 0
    for k in range(steps):
        t = d.time
        position, quaternion = plan.head_pose(t)
        visible, push = plan.visible(t), plan.push(t)
        d.mocap_pos[scene.head_mocap] = position
        d.mocap_quat[scene.head_mocap] = quaternion
        if t == 0.0 and visible:
            head = (-mocap.latency, position, quaternion)  # the capture ran before the controller
        else:
            head = mocap.poll(t, position, quaternion, visible)
        q, qd = d.qpos[:n], d.qvel[:n]
        if record is not None:
            record.append((t, q.copy(), qd.copy(), head))
        started = time.perf_counter_ns()
        ctrl.step(t, q, qd, head, out=tau)
        cycle_ns.append(time.perf_counter_ns() - started)
        d.ctrl[:n] = tau
        d.xfrc_applied[scene.tool_body, :3] = push
        tool = robot.tool_position(q, setup.tool_point)
        c = robot.closest_point(q, position, 0.0)
        tele = ctrl.telemetry()
        min_distance = min(min_distance, c["distance"] if c else math.inf)
        peak = max(peak, float(np.max(np.abs(tau))))
        risk_integral += tele["risk"] * dt
        min_rate = min(min_rate, tele["phase_rate"])
        saturated += tele["saturated_joints"] > 0
        limit_violation = max(
            limit_violation, float(np.max(limits["lower"] - q)), float(np.max(q - limits["upper"]))
        )
        tool_path[k] = tool
        if viewer is not None:
            viewer.frame(t, tele, tool)
        mujoco.mj_step(m, d)
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            raise RuntimeError(f"the simulation diverged at t = {t} s")
        if completed_at is None and tele["phase_time"] >= phase_duration:
            completed_at = t
        if completed_at is not None and t >= completed_at + settle:
            break
    if viewer is not None:
        viewer.close()
    tool_path = tool_path[: k + 1]
    deviation = 0.0
    if reference_path is not None:
        for chunk in np.array_split(tool_path, max(1, len(tool_path) // 256)):
            dist = np.linalg.norm(chunk[:, None, :] - reference_path[None, :, :], axis=2)
            deviation = max(deviation, float(dist.min(axis=1).max()))
    cycle_us = np.sort(np.array(cycle_ns)) / 1e3
    metrics = {
        "completion_time_s": completed_at,
        "min_head_distance_m": min_distance,
        "final_error_m": float(np.linalg.norm(tool_path[-1] - setup.goal)),
        "max_deviation_m": deviation,
        "peak_torque_nm": peak,
        "risk_integral_s": risk_integral,
        "min_phase_rate": min_rate if math.isfinite(min_rate) else 0.0,
        "fallbacks": ctrl.telemetry()["fallbacks"] - fallbacks_before,
        "saturated_steps": saturated,
        "joint_limit_violation_rad": max(limit_violation, 0.0),
        "steps": len(tool_path),
        "step_us_p50": float(cycle_us[len(cycle_us) // 2]),
    }
    return metrics, tool_path


def paired(setup, ctrl, scene, scenario="none", seed=1, view=False, **overrides):
    """The undisturbed run, then ``scenario`` placed on its path (as tact-study's run_paired); ``view``
    plays the run the scenario asked for in MuJoCo's viewer."""
    alone = scenario == "none" and not overrides
    reference, path = run(setup, ctrl, scene, undisturbed(setup), seed=seed, view=view and alone)
    if alone:
        return reference
    plan = setup.plan(scenario, path, **overrides)
    metrics, _ = run(setup, ctrl, scene, plan=plan, reference_path=path, seed=seed, view=view)
    return metrics


def controllers(setup):
    """Mode (a) and mode (b) strict, as the issue's API builds them (mode (b) without a wall-clock limit
    on its solves, as tact.simulate runs it)."""
    robot, skill = setup.robot, setup.skill
    common = dict(tool_point=setup.tool_point, control_period=setup.timestep)
    return {
        "superposition": tact.Superposition(robot, skill, **common),
        "qp-strict": tact.Prioritized(
            robot, skill, resolution="strict", solver_time_limit=math.inf, **common
        ),
    }


def gravity_hold(seconds=3.0, q0=(0.3, 0.8, -0.5, 1.57, 0.4, -0.7, 0.2)):
    """The WAM of the package's models/wam7.urdf (``tact.URDFS``) in MuJoCo held by τ = g(q) from tact.Robot at 1 kHz, as
    crates/tact-sim/src/hold.rs holds it: returns the largest tool drift [m] and the drop without
    compensation [m]."""
    robot = tact.Robot.wam()
    m = mujoco.MjModel.from_xml_string(tact.URDFS["models/wam7.urdf"])
    m.dof_armature[:] = robot.armature
    # As tact-sim's load_robot: the collision shapes (there for the distance to the user) overlap at
    # the joints, and with MuJoCo's default contact bits the arm would push itself apart.
    m.geom_contype[:] = ROBOT_CONTACT_BIT
    m.geom_conaffinity[:] = 0
    m.opt.timestep = 0.001
    q0 = np.array(q0)
    start = robot.tool_position(q0)

    def simulate(compensate):
        d = mujoco.MjData(m)
        d.qpos[:] = q0
        drift = 0.0
        for _ in range(round(seconds / m.opt.timestep)):
            mujoco.mj_forward(m, d)
            d.qfrc_applied[:] = robot.gravity(d.qpos) if compensate else 0.0
            mujoco.mj_step(m, d)
            drift = max(drift, float(np.linalg.norm(robot.tool_position(d.qpos) - start)))
        return drift

    return simulate(True), simulate(False)


METRICS = [
    "completion_time_s",
    "min_head_distance_m",
    "max_deviation_m",
    "final_error_m",
    "min_phase_rate",
    "risk_integral_s",
    "peak_torque_nm",
    "fallbacks",
    "saturated_steps",
]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="tray", choices=tact.TASKS)
    p.add_argument("--scenario", default="early-inattentive", choices=tact.SCENARIOS)
    p.add_argument("--controller", default="both", choices=["superposition", "qp-strict", "both"])
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--compare", action="store_true", help="also run tact.simulate and print both")
    p.add_argument("--hold", action="store_true", help="the 3 s gravity-compensation hold only")
    p.add_argument("--view", action="store_true",
                   help="play the run in MuJoCo's interactive viewer, in real time, with markers")
    args = p.parse_args(argv)
    if args.view:
        display_or_exit()
    if args.hold:
        drift, drop = gravity_hold()
        print(f"gravity hold, 3 s at 1 kHz: tool drift {drift:.2e} m (without compensation {drop:.3f} m)")
        return 0
    setup = tact.task_setup(args.task, args.seed)
    scene = Scene(setup)
    for name, ctrl in controllers(setup).items():
        if args.controller not in (name, "both"):
            continue
        started = time.perf_counter()
        mine = paired(setup, ctrl, scene, args.scenario, seed=args.seed, view=args.view)
        wall = time.perf_counter() - started
        print(f"{args.task} / {name} / {args.scenario} (seed {args.seed}): MuJoCo-Python loop {wall:.2f} s wall, "
              f"ctrl.step p50 {mine['step_us_p50']:.1f} µs")
        theirs = tact.simulate(args.task, name, args.scenario, args.seed) if args.compare else None
        for key in METRICS:
            a = mine[key]
            line = f"  {key:<22} {a if a is not None else 'did not complete'}"
            if theirs is not None:
                line += f"   tact.simulate: {theirs[key]}"
            print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
