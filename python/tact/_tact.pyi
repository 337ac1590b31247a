"""Type stubs of ``tact._tact``, the native module (python/src/*.rs). Every array is float64."""

import os
from typing import Any, Literal, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
ArrayLike = Union[npt.ArrayLike, Sequence[float]]
PathLike = Union[str, os.PathLike]
Head = Tuple[float, ArrayLike, ArrayLike]
"""A motion-capture sample: (stamp [s, controller clock], position [m] (3,), quaternion w, x, y, z (4,))."""

WAM_ARMATURE: list[float]
"""The WAM's rotor inertia reflected to joints J1..J7 [kg·m²] (URDF cannot carry it)."""
WAM_URDF: str
"""The absolute path of models/wam7.urdf in the repository the package was built from."""
WAM_HOME: list[float]
TASKS: list[str]
CONTROLLERS: list[str]
SCENARIOS: list[str]
RATES: Tuple[float, float]
"""The control rates a simulation accepts [Hz]."""
DEFAULT_RATE: float
MOCAP: dict[str, float]
"""The simulated motion capture: ``rate`` 30 Hz, ``latency`` 0.02 s, ``jitter`` ±0.002 s."""
WAM_SIZING: dict[str, float]
"""m_T and the stiffness range [κ_min, κ_max] sized to the WAM (tact_control::sizing::WAM)."""
MUJOCO_VERSION: str
__version__: str

class Robot:
    """A robot model read from URDF with tact-robot's rigid-body algorithms.

    Joint vectors have length ``dof`` (float64 arrays, lists or tuples); NaN or a wrong length raise
    ValueError."""

    @staticmethod
    def from_urdf(
        path: PathLike, armature: Optional[ArrayLike] = None, gravity: Optional[ArrayLike] = None
    ) -> "Robot":
        """Reads a URDF file. ``armature`` [kg·m²] per joint (default none); ``gravity`` default
        (0, 0, -9.81). A missing file raises FileNotFoundError, a bad URDF ValueError."""
    @staticmethod
    def wam() -> "Robot":
        """The WAM of models/wam7.urdf with ``WAM_ARMATURE``."""
    @property
    def dof(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def link_names(self) -> list[str]:
        """Root first; the last is the tool link."""
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def armature(self) -> Array: ...
    @property
    def limits(self) -> dict[str, Array]:
        """``lower``, ``upper`` [rad], ``velocity`` [rad/s], ``effort`` [N·m]."""
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """τ = M(q)q̈ + h(q, q̇), armature included."""
    def bias_forces(self, q: ArrayLike, qd: ArrayLike) -> Array:
        """h(q, q̇): Coriolis, centrifugal and gravity torques."""
    def mass_matrix(self, q: ArrayLike) -> Array:
        """M(q), (dof, dof), armature included."""
    def gravity(self, q: ArrayLike) -> Array:
        """g(q), the torques that hold the robot against gravity."""
    def tool_position(self, q: ArrayLike, point: Optional[ArrayLike] = None) -> Array:
        """The world position of ``point`` (tool frame; default the origin) [m]."""
    def link_pose(self, q: ArrayLike, link: Union[str, int, None] = None) -> Tuple[Array, Array]:
        """(position (3,), rotation matrix (3, 3)) of a link (default the tool link)."""
    def closest_point(
        self, q: ArrayLike, point: ArrayLike, margin: float = 0.0
    ) -> Optional[dict[str, Any]]:
        """The robot point closest to ``point``: ``distance``, ``link``, ``link_name``, ``point``,
        ``direction``, ``inside``; None without collision shapes."""

class Demonstration:
    """T samples of the tool position (T, D) at period ``dt``, with optional recorded velocities,
    accelerations and orientations (w, x, y, z)."""

    def __init__(
        self,
        position: ArrayLike,
        dt: float,
        label: str = "",
        velocity: Optional[ArrayLike] = None,
        acceleration: Optional[ArrayLike] = None,
        orientation: Optional[ArrayLike] = None,
    ) -> None: ...
    @property
    def label(self) -> str: ...
    @property
    def dt(self) -> float: ...
    @property
    def dim(self) -> int: ...
    @property
    def samples(self) -> int: ...
    @property
    def position(self) -> Array: ...
    @property
    def velocity(self) -> Array:
        """Recorded, else numpy's gradient of the positions."""
    @property
    def acceleration(self) -> Array: ...
    @property
    def orientation(self) -> Optional[Array]: ...

def read_demos(path: Union[PathLike, Sequence[PathLike]]) -> list[Demonstration]:
    """Reads demonstrations from CSV (``demo,t,x,y[,z]``, optional ``vx..``, ``ax..``,
    ``qw,qx,qy,qz``), as ``tact learn --demos``."""

def write_demos(path: PathLike, demos: Sequence[Demonstration]) -> None: ...
def synthetic_demos(task: str, count: int = 7, seed: int = 1) -> list[Demonstration]:
    """The synthetic demonstrations of ``tact demos`` ("tray" or "ironing")."""

def learn(
    demos: Union[PathLike, Sequence[PathLike], Sequence[Demonstration], Sequence[ArrayLike]],
    states: int = 6,
    *,
    dt: Optional[float] = None,
    kp: float = 150.0,
    kv: float = 20.0,
    range: Literal["authors", "wam"] = "authors",
    kp_min: Optional[float] = None,
    kp_max: Optional[float] = None,
    alpha: float = 2.0,
    cov_norm: Literal["n-1", "n"] = "n-1",
    reg: Optional[float] = None,
    reg_rel: Optional[float] = None,
) -> "Skill":
    """Learns a skill exactly as ``tact learn`` with the same options (``--kp``, ``--kv``,
    ``--range``, ``--kp-min``, ``--kp-max``, ``--alpha``, ``--cov-norm``, ``--reg``, ``--reg-rel``).
    Arrays need ``dt``."""

class Reproduction(TypedDict):
    t: Array
    phase: Array
    x: Array
    v: Array
    a: Array

class Skill:
    """A learned skill: attractors (K, D), covariances and stiffness matrices (K, D, D)."""

    @staticmethod
    def load(path: PathLike) -> "Skill": ...
    @staticmethod
    def from_json(text: str) -> "Skill": ...
    def save(self, path: PathLike) -> None:
        """Writes the JSON of ``tact learn --out`` (bit for bit the same for the same model)."""
    def to_json(self) -> str: ...
    @property
    def dim(self) -> int: ...
    @property
    def states(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def phase_duration(self) -> float: ...
    @property
    def demos(self) -> int: ...
    @property
    def samples(self) -> int: ...
    @property
    def mean_start(self) -> Array: ...
    @property
    def attractors(self) -> Array:
        """μ_i, (K, D)."""
    @property
    def covariances(self) -> Array:
        """Σ_i, (K, D, D)."""
    @property
    def stiffness(self) -> Array:
        """K_i^P, (K, D, D) [1/s²]."""
    @property
    def orientations(self) -> Optional[Array]: ...
    @property
    def params(self) -> dict[str, Any]: ...
    def covariance_at(self, t: float) -> Array: ...
    def stiffness_at(self, t: float) -> Array: ...
    def attractor_at(self, t: float) -> Array: ...
    def reproduce(
        self,
        steps: Optional[int] = None,
        *,
        dt: Optional[float] = None,
        start: Optional[ArrayLike] = None,
        blend: Literal["per-state", "mixed"] = "per-state",
        stochastic: int = 0,
        seed: int = 0,
    ) -> Reproduction:
        """``tact reproduce``: ``x``, ``v``, ``a`` (steps, D), or (N, steps, D) with
        ``stochastic`` = N."""

class Controller:
    """A torque controller (both modes derive from it)."""

    def step(
        self,
        t: float,
        q: ArrayLike,
        qd: ArrayLike,
        head: Optional[Head] = None,
        out: Optional[Array] = None,
    ) -> Array:
        """One control cycle (GIL released, no Rust allocation): the torques [N·m], new or written
        into ``out``. Bad input raises ValueError before the controller is touched."""
    @property
    def torques(self) -> Array: ...
    def telemetry(self) -> dict[str, Any]:
        """``risk``, ``phase_rate``, ``phase_time``, ``distance``, ``tracking``, ``closest_point``,
        ``repulsion``, ``tool_position``, ``desired_acceleration``, ``task_force``,
        ``task_moment``, ``saturated_joints``, ``input_faults``, ``fallbacks``, ``outcome``
        ("no-cycle", "solved", "fallback", "input-fault") and ``outcome_detail``, ``torques`` and the
        mode's fields (mode (b): ``*_status``, ``*_iterations``, ``solver_calls``,
        ``solver_time_us``, ...)."""
    def reset(self) -> None: ...
    @property
    def mode(self) -> str: ...
    @property
    def dof(self) -> int: ...

class Superposition(Controller):
    """Mode (a), force superposition through RNEA (docs/method.md §3). ``tool_link`` defaults to the
    robot's last link (the WAM's ``wam_tool``)."""

    def __init__(
        self,
        robot: Robot,
        skill: Skill,
        *,
        virtual_mass: float = 1.6,
        damping: Optional[float] = None,
        orientation_stiffness: float = 10.0,
        orientation_damping: float = 1.0,
        joint_damping: float = 0.0,
        collision_margin: float = 0.02,
        blend: Literal["per-state", "mixed"] = "per-state",
        saturate: bool = True,
        tool_link: Optional[str] = None,
        tool_point: ArrayLike = (0.0, 0.0, 0.0),
        control_period: float = 0.001,
    ) -> None: ...

class Prioritized(Controller):
    """Mode (b), prioritised torque QPs solved by Clarabel (docs/method.md §4)."""

    def __init__(
        self,
        robot: Robot,
        skill: Skill,
        resolution: Literal["strict", "weighted"] = "strict",
        barrier: bool = False,
        *,
        virtual_mass: float = 1.6,
        damping: Optional[float] = None,
        orientation_stiffness: float = 10.0,
        orientation_damping: float = 1.0,
        joint_damping: float = 0.0,
        collision_margin: float = 0.02,
        blend: Literal["per-state", "mixed"] = "per-state",
        saturate: bool = True,
        tool_link: Optional[str] = None,
        tool_point: ArrayLike = (0.0, 0.0, 0.0),
        control_period: float = 0.001,
        barrier_distance: float = 0.15,
        barrier_gains: Tuple[float, float] = (100.0, 20.0),
        barrier_head_velocity: bool = True,
        rate_limit_fraction: float = 0.05,
        posture_gains: Tuple[float, float] = (25.0, 10.0),
        orientation_gains: Tuple[float, float] = (100.0, 20.0),
        orientation_weight: float = 1.0,
        task_target: Literal["wrench", "acceleration"] = "wrench",
        safety_reference: Literal["superposition", "repulsion", "virtual-mass"] = "superposition",
        task_metric: Literal["inertia", "plain"] = "inertia",
        task_weight: Literal["stiffness", "precision"] = "stiffness",
        solver_time_limit: float = 250e-6,
    ) -> None: ...

def controller_defaults() -> dict[str, Any]:
    """The shared options' defaults (tact_control::ControllerParams::default())."""

class ScenarioPlan:
    """A scenario made concrete on a task's undisturbed path (``TaskSetup.plan``)."""

    def head_pose(self, t: float) -> Tuple[Array, Array]:
        """(position (3,), quaternion w, x, y, z (4,)) at sim time ``t``."""
    def visible(self, t: float) -> bool: ...
    def push(self, t: float) -> Array: ...
    @property
    def scenario(self) -> str: ...
    @property
    def parameters(self) -> dict[str, Any]: ...
    @property
    def duration(self) -> float: ...

class TaskSetup:
    """A task learned and placed on the WAM as every simulation sets it up."""

    @property
    def task(self) -> str: ...
    @property
    def skill(self) -> Skill: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def q_start(self) -> Array: ...
    @property
    def tool_point(self) -> Array: ...
    @property
    def duration(self) -> float: ...
    @property
    def phase_duration(self) -> float: ...
    @property
    def rate(self) -> float: ...
    @property
    def timestep(self) -> float: ...
    @property
    def goal(self) -> Array: ...
    @property
    def scene(self) -> dict[str, Any]: ...
    def controller(self, name: str = "superposition", barrier: bool = False) -> Controller:
        """A controller built as a study builds it (no wall-clock limit on mode (b)'s solves)."""
    def plan(
        self,
        scenario: str,
        reference_path: ArrayLike,
        *,
        head_at: Optional[float] = None,
        head_offset: Optional[float] = None,
        gaze: Optional[Literal["toward", "away"]] = None,
        head_speed: Optional[float] = None,
        push_force: Optional[float] = None,
        push_dir: Optional[Literal["parallel", "vertical"]] = None,
        dropout_start: Optional[float] = None,
        dropout_duration: Optional[float] = None,
    ) -> ScenarioPlan: ...

def task_setup(
    task: str = "tray",
    seed: int = 1,
    *,
    demonstrations: int = 7,
    model: Optional[PathLike] = None,
    rate: float = 1000.0,
    robot: Optional[PathLike] = None,
) -> TaskSetup:
    """``robot``: a serial robot's URDF with primitive collision shapes instead of the WAM (as
    ``tact simulate --robot``)."""
def simulate(
    task: str = "tray",
    controller: str = "superposition",
    scenario: str = "none",
    seed: int = 1,
    *,
    barrier: bool = False,
    model: Optional[PathLike] = None,
    latency: Optional[float] = None,
    rate: float = 1000.0,
    out: Optional[PathLike] = None,
    log: bool = False,
    robot: Optional[PathLike] = None,
    head_at: Optional[float] = None,
    head_offset: Optional[float] = None,
    gaze: Optional[Literal["toward", "away"]] = None,
    head_speed: Optional[float] = None,
    push_force: Optional[float] = None,
    push_dir: Optional[Literal["parallel", "vertical"]] = None,
    dropout_start: Optional[float] = None,
    dropout_duration: Optional[float] = None,
) -> dict[str, Any]:
    """``tact simulate``: the metrics dict of ``metrics.json`` (``log=True`` adds the per-step
    arrays under ``"log"``)."""

def study(
    *,
    controllers: Sequence[str],
    scenarios: Sequence[str],
    tasks: Optional[Sequence[str]] = None,
    seeds: Union[int, Sequence[int], None] = None,
    barrier: bool = False,
    push_force: Optional[float] = None,
    latency: Optional[float] = None,
    rate: float = 1000.0,
    jobs: Optional[int] = None,
    shard: Union[str, Tuple[int, int], None] = None,
    out: Optional[PathLike] = None,
    robot: Optional[PathLike] = None,
) -> list[dict[str, Any]]:
    """``tact study``: the runs as dicts (rows of runs.json), in job order."""
