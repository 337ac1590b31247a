"""A run folder of ``tact simulate`` as a Rerun recording (``.rrd``), to scrub in Rerun's viewer.

``python -m tact.rerun_export RUN_DIR FILE.rrd`` (or :func:`export`) writes, on a timeline ``t`` in seconds of
the run: the robot's links (MuJoCo's import of the run's URDF posed from the log's joint positions, its
primitive shapes), the head with its gaze, the head the controller believed in, x_O with d_min around it
when the barrier was on, the undisturbed path and the path taken, f_O and the push as arrows, the learned
stiffness at the tool as its compliance ellipsoid (docs/rendering.md), and the time series r, alpha, d and
the joint torques. It needs ``rerun-sdk`` from PyPI (``scripts/python-env`` installs it) besides
``mujoco`` and ``numpy``.
"""

from __future__ import annotations

import csv
import json
import math
import pathlib
import sys

import numpy as np

#: d_min of mode (b)'s barrier plus the collision margin, and d_min itself [m] (tact-control's defaults).
BARRIER_RADIUS = 0.15 + 0.02
BARRIER_DISTANCE = 0.15
HEAD_RADIUS = 0.1
#: Arrow length per newton [m/N], and the ellipsoid's longest semi-axis over the run [m].
FORCE_SCALE = 0.02
COMPLIANCE_AXIS = 0.08


def read_run(run_dir):
    """``metrics.json`` as a dict, ``log.csv`` as a dict of column name to float array, and
    ``reference.csv``'s tool path (an N×3 array, empty if the folder has none)."""
    run_dir = pathlib.Path(run_dir)
    metrics_path, log_path = run_dir / "metrics.json", run_dir / "log.csv"
    if not metrics_path.is_file() or not log_path.is_file():
        raise FileNotFoundError(
            f"{run_dir}: not a run folder (expected metrics.json and log.csv from `tact simulate`)"
        )
    metrics = json.loads(metrics_path.read_text())
    with open(log_path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = np.array([[float(v) for v in row] for row in reader], dtype=float)
    if rows.size == 0:
        raise ValueError(f"{log_path}: no rows")
    log = {name: rows[:, i] for i, name in enumerate(header)}
    if "q1" not in log:
        raise ValueError(
            f"{log_path}: no column `q1` (written by a `tact simulate` older than `tact render`? run it again)"
        )
    reference = np.zeros((0, 3))
    ref_path = run_dir / "reference.csv"
    if ref_path.is_file():
        with open(ref_path, newline="") as f:
            reader = csv.DictReader(f)
            reference = np.array([[float(r["tool_x"]), float(r["tool_y"]), float(r["tool_z"])] for r in reader])
    return metrics, log, reference


def _vec(log, prefix):
    return np.stack([log[f"{prefix}_x"], log[f"{prefix}_y"], log[f"{prefix}_z"]], axis=1)


def _numbered(log, prefix):
    out = []
    i = 1
    while f"{prefix}{i}" in log:
        out.append(log[f"{prefix}{i}"])
        i += 1
    return np.stack(out, axis=1) if out else np.zeros((len(log["t"]), 0))


def _xyzw(wxyz):
    w, x, y, z = wxyz
    return [x, y, z, w]


def _quat_from_matrix(m):
    """A unit quaternion (x, y, z, w) of the rotation matrix m."""
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(m, dtype=float).reshape(9))
    return _xyzw(q)


def _stiffness(log, k):
    xx, yy, zz = log["k_xx"][k], log["k_yy"][k], log["k_zz"][k]
    xy, xz, yz = log["k_xy"][k], log["k_xz"][k], log["k_yz"][k]
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def export(run_dir, rrd_path, fps=30.0):
    """Writes the run folder ``run_dir`` to ``rrd_path``: the scene at ``fps`` frames per second of the
    run, the time series at every control cycle. Returns the number of scene frames."""
    import mujoco
    import rerun as rr

    import tact

    metrics, log, reference = read_run(run_dir)
    # A shipped robot's run records the file its URDF was written as; the package carries its text.
    shipped = tact.URDFS.get(str(metrics["robot"]))
    if shipped is not None:
        model = mujoco.MjModel.from_xml_string(shipped)
    else:
        model = mujoco.MjModel.from_xml_path(str(metrics["robot"]))
    data = mujoco.MjData(model)
    q = _numbered(log, "q")
    tau = _numbered(log, "tau")
    if q.shape[1] != model.nq:
        raise ValueError(f"log.csv has {q.shape[1]} joint positions, {metrics['robot']} has {model.nq}")
    t = log["t"]

    rec = rr.RecordingStream(application_id="tact", recording_id=str(pathlib.Path(run_dir).resolve()))
    rec.save(str(rrd_path))
    rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    desc = f"{metrics['task']} / {metrics['controller']} / {metrics['scenario']} / seed {metrics['seed']}"
    rec.log("run", rr.TextDocument(desc), static=True)

    # The robot's shapes, once, in their bodies' frames; the bodies' poses per frame.
    bodies = {}
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        if b == 0:
            continue
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
        bodies[b] = name
        path = f"robot/{name}/geom{g}"
        size, pos, quat = model.geom_size[g], model.geom_pos[g], _xyzw(model.geom_quat[g])
        kind = model.geom_type[g]
        grey = [150, 150, 155]
        if kind == mujoco.mjtGeom.mjGEOM_CAPSULE or kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            # Rerun's capsule starts at its origin and runs `length` along its +z.
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, model.geom_quat[g])
            start = pos - rot.reshape(3, 3)[:, 2] * size[1]
            rec.log(
                path,
                rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[start], quaternions=[quat], colors=[grey]),
                static=True,
            )
        elif kind == mujoco.mjtGeom.mjGEOM_BOX:
            rec.log(path, rr.Boxes3D(half_sizes=[size], centers=[pos], quaternions=[quat], colors=[grey], fill_mode="solid"), static=True)
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            rec.log(path, rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], centers=[pos], colors=[grey], fill_mode="solid"), static=True)
        elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            rec.log(path, rr.Ellipsoids3D(half_sizes=[size], centers=[pos], quaternions=[quat], colors=[grey], fill_mode="solid"), static=True)
    if len(reference):
        rec.log("paths/undisturbed", rr.LineStrips3D([reference[:: max(1, len(reference) // 400)]], colors=[[90, 115, 240]]), static=True)

    tool, xo, head = _vec(log, "tool"), _vec(log, "xo"), _vec(log, "head")
    believed, fo, push = _vec(log, "believed"), _vec(log, "fo"), _vec(log, "push")
    believed_gaze = _vec(log, "believed_gaze")
    head_q = np.stack([log["head_qw"], log["head_qx"], log["head_qy"], log["head_qz"]], axis=1)
    k_columns = ("k_xx", "k_yy", "k_zz", "k_xy", "k_xz", "k_yz")
    finite_k = [k for k in range(len(t)) if all(math.isfinite(log[c][k]) for c in k_columns)]
    least = min((np.linalg.eigvalsh(_stiffness(log, k)).min() for k in finite_k), default=float("nan"))

    frames = np.arange(t[0], t[-1] + 1e-9, 1.0 / fps)
    for ft in frames:
        k = max(0, int(np.searchsorted(t, ft, side="right")) - 1)
        rec.set_time("t", duration=float(t[k]))
        data.qpos[:] = q[k]
        mujoco.mj_kinematics(model, data)
        for b, name in bodies.items():
            rec.log(f"robot/{name}", rr.Transform3D(translation=data.xpos[b], quaternion=_xyzw(data.xquat[b])))
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, head_q[k] / max(np.linalg.norm(head_q[k]), 1e-12))
        gaze = rot.reshape(3, 3)[:, 0]
        rec.log("head", rr.Ellipsoids3D(half_sizes=[[HEAD_RADIUS] * 3], centers=[head[k]], colors=[[230, 190, 150]], fill_mode="solid"))
        rec.log("head/gaze", rr.Arrows3D(origins=[head[k]], vectors=[0.35 * gaze], colors=[[30, 30, 30]]))
        if np.all(np.isfinite(believed[k])) and np.linalg.norm(believed[k] - head[k]) > 0.01:
            colour = {2: [240, 205, 25], 3: [230, 40, 25]}.get(int(log["tracking"][k]), [50, 190, 230])
            rec.log("believed_head", rr.Ellipsoids3D(half_sizes=[[HEAD_RADIUS] * 3], centers=[believed[k]], colors=[colour]))
            if np.all(np.isfinite(believed_gaze[k])):
                rec.log("believed_head/gaze", rr.Arrows3D(origins=[believed[k]], vectors=[0.35 * believed_gaze[k]], colors=[colour]))
        else:
            rec.log("believed_head", rr.Clear(recursive=True))
        if np.all(np.isfinite(xo[k])):
            rec.log("closest_point", rr.Points3D([xo[k]], radii=[0.01], colors=[[240, 240, 240]]))
            if metrics.get("barrier") and math.isfinite(log["d"][k]):
                m = log["d"][k] - BARRIER_DISTANCE
                colour = [230, 25, 25] if m <= 0 else ([240, 215, 25] if m < 0.1 else [25, 205, 50])
                rec.log("barrier", rr.Ellipsoids3D(half_sizes=[[BARRIER_RADIUS] * 3], centers=[xo[k]], colors=[colour + [70]]))
        else:
            rec.log("closest_point", rr.Clear(recursive=False))
            rec.log("barrier", rr.Clear(recursive=False))
        rec.log("paths/taken", rr.LineStrips3D([tool[: k + 1 : max(1, (k + 1) // 400)]], colors=[[240, 130, 25]]))
        for name, origin, f, ends_at, colour in (
            ("forces/repulsion", xo[k], fo[k], False, [230, 50, 150]),
            ("forces/push", tool[k], push[k], True, [230, 25, 25]),
        ):
            n = float(np.linalg.norm(f)) if np.all(np.isfinite(f)) else 0.0
            if n > 1e-9 and np.all(np.isfinite(origin)):
                v = f / n * min(n * FORCE_SCALE, 0.4)
                rec.log(name, rr.Arrows3D(origins=[origin - v if ends_at else origin], vectors=[v], colors=[colour]))
            else:
                rec.log(name, rr.Clear(recursive=False))
        if all(math.isfinite(log[c][k]) for c in k_columns):
            w, vecs = np.linalg.eigh(_stiffness(log, k))
            if np.all(w > 0) and least > 0:
                if np.linalg.det(vecs) < 0:
                    vecs[:, 2] = -vecs[:, 2]
                rec.log(
                    "stiffness",
                    rr.Ellipsoids3D(half_sizes=[COMPLIANCE_AXIS * least / w], centers=[tool[k]], quaternions=[_quat_from_matrix(vecs)], colors=[[150, 50, 215, 120]]),
                )

    # The time series at every cycle.
    times = rr.TimeColumn("t", duration=t)
    series = {"series/r": log["r"], "series/alpha": log["alpha"], "series/d": np.where(np.isfinite(log["d"]), log["d"], np.nan)}
    for j in range(tau.shape[1]):
        series[f"series/tau/{j + 1}"] = tau[:, j]
    for path, values in series.items():
        rec.send_columns(path, indexes=[times], columns=rr.Scalars.columns(scalars=values))
    rec.flush()
    return len(frames)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2 or argv[0] in ("-h", "--help"):
        print("usage: python -m tact.rerun_export RUN_DIR FILE.rrd\n\n" + __doc__.strip())
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    frames = export(argv[0], argv[1])
    print(f"  -> {argv[1]} ({frames} frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
