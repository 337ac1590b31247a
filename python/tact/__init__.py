"""tact from Python: the dynamics, the learning, both torque controllers and the MuJoCo studies.

The package wraps the Rust crates of the tact workspace (PyO3); every array in and out is float64
numpy. The main objects:

* ``tact.Robot`` -- a URDF model and its rigid-body algorithms (``Robot.wam()``, ``Robot.panda()``,
  ``Robot.by_name``, ``Robot.from_urdf``), with the tool link and the gains sized to it.
* ``tact.read_demos``, ``tact.synthetic_demos``, ``tact.learn``, ``tact.Skill`` -- learning the
  per-phase stiffness from demonstrations, as ``tact learn`` does.
* ``tact.Superposition`` (mode (a)) and ``tact.Prioritized`` (mode (b)) -- the torque controllers,
  sized to the robot they are given: ``ctrl.step(t, q, qd, head=None)`` every control cycle.
* ``tact.simulate``, ``tact.study``, ``tact.task_setup`` -- the MuJoCo closed loop of ``tact simulate``
  and ``tact study``; ``tact.study`` also runs a strategy written in Python beside tact's own.
* ``tact.merge``, ``tact.campaign``, ``tact.campaign_summary``, ``tact.cluster`` -- a study's shards
  merged (``tact study merge``), the randomised campaign (``tact campaign``), and studies whose
  shards run on any ``concurrent.futures.Executor`` (Dask's, for one).

See docs/python.md in the repository, and ``python/examples/mujoco_loop.py`` for
the controllers in a MuJoCo loop built with MuJoCo's own Python bindings.
"""

import ctypes as _ctypes
import importlib.util as _importlib_util
import os as _os

_MUJOCO_LIBRARY = "libmujoco.so.3.17.0"


def _preload_mujoco():
    """Loads MuJoCo's native library from the installed ``mujoco`` package (3.17.0), if there is one.

    The extension needs libmujoco.so.3.17.0 (tact-sim links it). Its run path names the repository's
    ``.mujoco/lib`` (``scripts/fetch-mujoco``); loading the ``mujoco`` wheel's identical copy first
    makes the dynamic loader use that one (same soname), so the package imports wherever it is
    installed, and a process that also imports ``mujoco`` holds a single MuJoCo.
    """
    try:
        spec = _importlib_util.find_spec("mujoco")
    except (ImportError, ValueError):
        return
    for folder in (spec.submodule_search_locations or []) if spec else []:
        path = _os.path.join(folder, _MUJOCO_LIBRARY)
        if _os.path.exists(path):
            _ctypes.CDLL(path)
            return


_preload_mujoco()

try:
    from ._tact import *  # noqa: F401,F403
    from ._tact import (  # noqa: F401
        CONTROLLERS,
        DEFAULT_RATE,
        MOCAP,
        MUJOCO_VERSION,
        PANDA_SIZING,
        RATES,
        ROBOTS,
        SCENARIOS,
        TASKS,
        WAM_ARMATURE,
        WAM_HOME,
        WAM_SIZING,
        WAM_URDF,
        Controller,
        Demonstration,
        Prioritized,
        Robot,
        ScenarioPlan,
        Skill,
        Superposition,
        TaskSetup,
        __version__,
        campaign,
        campaign_summary,
        controller_defaults,
        learn,
        merge,
        read_demos,
        simulate,
        study,
        synthetic_demos,
        task_setup,
        write_demos,
    )
except ImportError as e:  # pragma: no cover - the message is the point
    if _MUJOCO_LIBRARY in str(e):
        raise ImportError(
            f"tact needs MuJoCo's native library {_MUJOCO_LIBRARY}: install the Python package "
            "`mujoco==3.17.0`, or run `scripts/fetch-mujoco` in the repository the wheel was built in"
        ) from e
    raise

from . import qp  # noqa: E402  (solver-bench's recorded QPs: tact.qp.load_recording)
from . import cluster  # noqa: E402  (studies whose shards run on an executor: tact.cluster.study)

__all__ = [
    "cluster",
    "qp",
    "CONTROLLERS",
    "DEFAULT_RATE",
    "MOCAP",
    "MUJOCO_VERSION",
    "PANDA_SIZING",
    "RATES",
    "ROBOTS",
    "SCENARIOS",
    "TASKS",
    "WAM_ARMATURE",
    "WAM_HOME",
    "WAM_SIZING",
    "WAM_URDF",
    "Controller",
    "Demonstration",
    "Prioritized",
    "Robot",
    "ScenarioPlan",
    "Skill",
    "Superposition",
    "TaskSetup",
    "campaign",
    "campaign_summary",
    "controller_defaults",
    "learn",
    "merge",
    "read_demos",
    "simulate",
    "study",
    "synthetic_demos",
    "task_setup",
    "write_demos",
]
