"""tact from Python: the dynamics, the learning, both torque controllers and the MuJoCo studies.

The package wraps the Rust crates of the tact workspace (PyO3); every array in and out is float64
numpy. The main objects:

* ``tact.Robot`` -- a URDF model and its rigid-body algorithms (``Robot.wam()``, ``Robot.panda()``,
  ``Robot.by_name``, ``Robot.from_urdf``), with the tool link and the gains sized to it.
* ``tact.read_demos``, ``tact.synthetic_demos``, ``tact.learn``, ``tact.Skill`` -- learning the
  per-phase stiffness from demonstrations, as ``tact learn`` does.
* ``tact.Superposition`` (mode (a)) and ``tact.Prioritized`` (mode (b)) -- the torque controllers,
  sized to the robot they are given: ``ctrl.step(t, q, qd, head=None)`` every control cycle.
* ``tact.simulate``, ``tact.study``, ``tact.task_setup`` (also as ``tact.sim.simulate``, ...) -- the
  MuJoCo closed loop of ``tact simulate`` and ``tact study``; ``tact.study`` also runs a strategy
  written in Python beside tact's own.
* ``tact.merge``, ``tact.campaign``, ``tact.campaign_summary``, ``tact.cluster`` -- a study's shards
  merged (``tact study merge``), the randomised campaign (``tact campaign``), and studies whose
  shards run on any ``concurrent.futures.Executor`` (Dask's, for one).

The control parts import without MuJoCo (the ``tact`` wheel alone); the simulation parts need the
``tact-sim`` wheel and the ``mujoco`` package (``pip install 'tact[sim]'``), and without them
``import tact.sim`` raises an ImportError that says so (``tact.SIMULATION`` tells which it is). The
shipped robots' URDFs are inside the package (``tact.URDFS``), as the scenarios are (``tact.SCENARIOS``):
nothing is read from the repository the wheel was built in.

See docs/python.md in the repository, and ``python/examples/mujoco_loop.py`` for
the controllers in a MuJoCo loop built with MuJoCo's own Python bindings.
"""

import ctypes as _ctypes
import importlib.util as _importlib_util
import os as _os

_MUJOCO_LIBRARY = "libmujoco.so.3.17.0"

# What `import tact.sim` (and `tact.simulate`, `tact.study`, ...) says when the simulation parts cannot
# load.
INSTALL_SIM = (
    "install the simulation parts with `pip install 'tact[sim]'` (the `tact-sim` wheel, built from "
    "python/sim in the repository, and the `mujoco==3.17.0` package whose native library "
    f"{_MUJOCO_LIBRARY} it links)"
)


def _preload_mujoco():
    """Loads MuJoCo's native library from the installed ``mujoco`` package (3.17.0), if there is one.

    The simulation extension (``_tact_sim``) needs libmujoco.so.3.17.0 (tact-sim links it); its run
    path names the ``mujoco`` package's folder beside it. Loading that copy first makes the dynamic
    loader use it (same soname) wherever the packages are installed, and a process that also imports
    ``mujoco`` holds a single MuJoCo.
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


def _load_native():
    """The native module: the simulation extension ``_tact_sim`` (every part, MuJoCo's too) when it is
    installed and MuJoCo loads, else the control extension ``tact._tact`` (robot, skill, risk,
    controllers; no MuJoCo). One of the two for the whole process, so that every object comes from
    the same module. Returns (module, why the simulation parts are missing or None)."""
    if _importlib_util.find_spec("_tact_sim") is None:
        why = "the simulation extension `_tact_sim` is not installed"
    else:
        _preload_mujoco()
        try:
            from _tact_sim import _tact_sim

            return _tact_sim, None
        except ImportError as e:
            if _MUJOCO_LIBRARY not in str(e):
                raise
            why = f"MuJoCo's native library {_MUJOCO_LIBRARY} was not found ({e})"
    from . import _tact

    return _tact, why


_native, _SIM_MISSING = _load_native()
SIMULATION = _SIM_MISSING is None

# The control parts: in both extensions.
_CONTROL = (
    "FR3_SIZING",
    "MUJOCO_VERSION",
    "PANDA_SIZING",
    "ROBOTS",
    "TASKS",
    "CONTROLLERS",
    "URDFS",
    "WAM_ARMATURE",
    "WAM_HOME",
    "WAM_SIZING",
    "Controller",
    "Demonstration",
    "Prioritized",
    "Robot",
    "Skill",
    "Superposition",
    "__version__",
    "controller_defaults",
    "learn",
    "read_demos",
    "synthetic_demos",
    "write_demos",
)
# The simulation parts (`tact.sim`): in the simulation extension only.
_SIMULATION = (
    "DEFAULT_RATE",
    "MOCAP",
    "RATES",
    "SCENARIOS",
    "ScenarioPlan",
    "TaskSetup",
    "campaign",
    "campaign_summary",
    "merge",
    "simulate",
    "study",
    "task_setup",
)

globals().update({name: getattr(_native, name) for name in _CONTROL})
_testing = _native._testing
if SIMULATION:
    globals().update({name: getattr(_native, name) for name in _SIMULATION})


def __getattr__(name):
    """The simulation parts when they are missing: the ImportError that ``import tact.sim`` raises."""
    if name in _SIMULATION:
        from . import sim  # noqa: F401  (raises the ImportError that says what to install)
    raise AttributeError(f"module 'tact' has no attribute '{name}'")


from . import qp  # noqa: E402  (solver-bench's recorded QPs: tact.qp.load_recording)
from . import cluster  # noqa: E402  (studies whose shards run on an executor: tact.cluster.study)

__all__ = ["cluster", "qp", "SIMULATION", *_CONTROL, *(_SIMULATION if SIMULATION else ())]
