"""Type stubs of the native module (python/src/*.rs): ``tact._tact`` (the control parts, no MuJoCo) or
``_tact_sim._tact_sim`` (every part; the simulation parts are marked "simulation build only"). Every
array is float64."""

import os
from typing import Any, Callable, Literal, Optional, Protocol, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
ArrayLike = Union[npt.ArrayLike, Sequence[float]]
PathLike = Union[str, os.PathLike]
Head = Tuple[float, ArrayLike, ArrayLike]
"""A motion-capture sample: (stamp [s, controller clock], position [m] (3,), quaternion w, x, y, z (4,))."""

WAM_ARMATURE: list[float]
"""The WAM's rotor inertia reflected to joints J1..J7 [kg·m²] (URDF cannot carry it)."""
URDFS: dict[str, str]
"""The shipped robots' URDFs, inside the package, by the file a run records for them
(``models/wam7.urdf``, ``models/panda.urdf``): write one out for a tool that reads a file."""
SIMULATION: bool
"""Whether this is the simulation build (``_tact_sim``)."""
WAM_HOME: list[float]
TASKS: list[str]
CONTROLLERS: list[str]
SCENARIOS: list[str]
"""Simulation build only (as ``RATES``, ``DEFAULT_RATE``, ``MOCAP``)."""
RATES: Tuple[float, float]
"""The control rates a simulation accepts [Hz]."""
DEFAULT_RATE: float
MOCAP: dict[str, float]
"""The simulated motion capture: ``rate`` 30 Hz, ``latency`` 0.02 s, ``jitter`` ±0.002 s."""
WAM_SIZING: dict[str, float]
"""``virtual_mass`` m_T [kg], ``max_repulsion`` f_max [N] and the stiffness range ``stiffness_min``,
``stiffness_max`` [1/s²] sized to the WAM (tact_control::sizing::WAM): 1.6, 30, 125, 1875."""
PANDA_SIZING: dict[str, float]
"""The same sized to the Panda (tact_control::sizing::PANDA): 5.3, 30, 37.7, 566."""
FR3_SIZING: dict[str, float]
"""The same sized to the FR3 (tact_control::sizing::FR3): 5.6, 30, 35.7, 536."""
ROBOTS: list[str]
"""The robots the project ships, by the names ``Robot.by_name`` and ``robot=`` take: wam, panda, fr3."""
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
        """The WAM of models/wam7.urdf with ``WAM_ARMATURE``, tool ``wam_tool``, ``WAM_SIZING``."""
    @staticmethod
    def panda() -> "Robot":
        """The Panda of models/panda.urdf with Menagerie's armature (0.1 kg·m²) and joint damping
        (1 N·m·s/rad, in simulation), tool ``panda_flange``, ``PANDA_SIZING``, and libfranka's
        torque-rate limit (1000 N·m/s), which mode (b) keeps."""
    @staticmethod
    def fr3() -> "Robot":
        """The FR3 of models/fr3.urdf with Menagerie's armature, tool ``fr3_flange``, ``FR3_SIZING``,
        and Franka's torque-rate limit (1000 N·m/s), which mode (b) keeps."""
    @staticmethod
    def by_name(name: Literal["wam", "panda", "fr3"]) -> "Robot":
        """A shipped robot by name (``ROBOTS``); another name raises ValueError."""
    @property
    def dof(self) -> int: ...
    @property
    def name(self) -> str:
        """The URDF's robot name."""
    @property
    def robot(self) -> Optional[str]:
        """"wam", "panda" or "fr3" for a shipped robot, None for ``from_urdf``."""
    @property
    def tool_link(self) -> str:
        """The controllers' default tool link (``from_urdf``: the last link)."""
    @property
    def sizing(self) -> dict[str, float]:
        """``virtual_mass``, ``max_repulsion``, ``stiffness_min``, ``stiffness_max``: the controllers'
        defaults (``from_urdf``: the WAM's)."""
    @property
    def torque_rate_limit(self) -> Optional[float]:
        """[N·m/s]; None: mode (b)'s default fraction."""
    @property
    def joint_damping(self) -> Array:
        """Viscous joint damping in simulation [N·m·s/rad] (not modelled by the controllers).
        Simulation build only."""
    @property
    def joint_friction(self) -> Array:
        """Dry joint friction in simulation [N·m]. Simulation build only."""
    @property
    def link_names(self) -> list[str]:
        """Root first."""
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
    range: Literal["authors", "wam", "panda"] = "authors",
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
    @property
    def params(self) -> dict[str, Any]:
        """The parameters it was built with, every default resolved (the robot's included): the serde
        form of tact-control's ``ControllerParams`` (and mode (b)'s ``PrioritizedParams`` beside it),
        nested as the structs are (``params["monitor"]["risk"]["max_force"]`` is ``max_repulsion``).
        Given back as keywords it builds the same controller."""

NeverSeen = Literal["maximal-risk", "no-user"]
"""What a controller assumes before its first head sample: "maximal-risk" (the default: r = 1,
α = 0, so a controller never given a head holds the skill's start) or "no-user" (r = 0, α = α_max)."""

class Prediction(TypedDict, total=False):
    """The head predictor's settings (tact_risk::PredictorSettings), each number finite and > 0;
    ``sigma_over_frame`` (True) reports σ_p at its value when the next sample is due, constant between
    frames (docs/method.md §2.6)."""

    acceleration_noise: float
    measurement_noise: float
    initial_speed: float
    horizon: float
    max_speed: float
    jump_gate: float
    sigma_over_frame: bool

class Superposition(Controller):
    """Mode (a), force superposition through RNEA (docs/method.md §3). The defaults of
    ``virtual_mass``, ``max_repulsion`` and ``tool_link`` are the robot's (``robot.sizing``,
    ``robot.tool_link``); ``None`` below marks them. The keywords are the parameters' schema
    (docs/simulation.md "Controller parameters"): the flat names below, or any top-level field of
    ``params`` (``monitor={...}``). A value out of range raises ValueError naming the keyword, the
    field's path and its range."""

    def __init__(
        self,
        robot: Robot,
        skill: Skill,
        *,
        virtual_mass: Optional[float] = None,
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
        torque_rate_limit: Optional[float] = None,
        never_seen: NeverSeen = "maximal-risk",
        tracking_timeout: float = 0.1,
        prediction: Union[bool, None, Prediction] = True,
        sigma_distance: float = 0.25,
        sigma_gaze: float = 1.0,
        max_repulsion: Optional[float] = None,
        max_phase_rate: float = 2.0,
        contact_distance: float = 1e-6,
        max_phase_time: float = 1e9,
        **fields: Any,
    ) -> None: ...

class Prioritized(Controller):
    """Mode (b), prioritised torque QPs solved by Clarabel (docs/method.md §4). The defaults marked
    ``None`` are the robot's, as in ``Superposition``; ``torque_rate_limit`` is the robot's (the
    Panda's 1000 N·m/s; None: each joint 50 times its effort per second)."""

    def __init__(
        self,
        robot: Robot,
        skill: Skill,
        resolution: Optional[Literal["strict", "weighted"]] = None,
        barrier: Optional[bool] = None,
        *,
        virtual_mass: Optional[float] = None,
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
        torque_rate_limit: Optional[float] = None,
        never_seen: NeverSeen = "maximal-risk",
        tracking_timeout: float = 0.1,
        prediction: Union[bool, None, Prediction] = True,
        sigma_distance: float = 0.25,
        sigma_gaze: float = 1.0,
        max_repulsion: Optional[float] = None,
        max_phase_rate: float = 2.0,
        contact_distance: float = 1e-6,
        max_phase_time: float = 1e9,
        barrier_distance: float = 0.15,
        barrier_gains: Tuple[float, float] = (100.0, 20.0),
        barrier_head_velocity: bool = True,
        barrier_links: int = 3,
        object_points_in_tool: Sequence[Tuple[float, float, float]] = (),
        posture_gains: Tuple[float, float] = (25.0, 10.0),
        orientation_gains: Tuple[float, float] = (100.0, 20.0),
        orientation_weight: float = 1.0,
        task_target: Literal["wrench", "acceleration"] = "wrench",
        safety_reference: Literal["superposition", "repulsion", "virtual-mass"] = "superposition",
        task_metric: Literal["inertia", "plain"] = "inertia",
        task_weight: Literal["stiffness", "precision"] = "stiffness",
        solver_time_limit: float = 250e-6,
        **fields: Any,
    ) -> None: ...

def controller_defaults(robot: Optional[Robot] = None) -> dict[str, Any]:
    """The shared parameters' defaults as ``Controller.params`` gives them, the risk monitor's included,
    on ``robot`` (without one the WAM's, the default robot: its sizing, tool link and torque-rate limit)."""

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
    """A task learned and placed on a robot (the WAM by default) as every simulation sets it up."""

    @property
    def task(self) -> str: ...
    @property
    def skill(self) -> Skill: ...
    @property
    def robot(self) -> Robot:
        """With its sizing and tool link: ``Superposition(setup.robot, setup.skill,
        tool_point=setup.tool_point, control_period=setup.timestep)`` is the study's own."""
    @property
    def q_start(self) -> Array: ...
    @property
    def tool_point(self) -> Array: ...
    @property
    def object_points_in_tool(self) -> list[list[float]]: ...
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
    """``robot``: "wam" (default), "panda", "fr3", a shipped robot's URDF path (models/panda.urdf is the
    Panda with its armature and sizing), or any serial robot's URDF with primitive collision shapes
    (as ``tact simulate --robot``)."""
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

class Strategy(Protocol):
    """A controller of one's own for ``study``: one object per run."""

    def step(self, t: float, q: Array, qd: Array, head: Optional[Tuple[float, Array, Array]]) -> ArrayLike:
        """The ``dof`` joint torques [N·m] of the cycle. The wrong length or a NaN: the cycle applies
        g(q) instead (counted in ``fallbacks``); an exception ends the study."""
    # Optional: ``reset(self) -> None``; ``telemetry(self) -> dict[str, Any]`` with the keys of
    # ``Controller.telemetry()`` (``phase_time``, ``risk``, ``phase_rate``, ``distance``, ...), from
    # which the run takes its completion, risk integral and phase rate.

StrategyFactory = Callable[[TaskSetup], Strategy]
"""A class (or callable) called with each run's TaskSetup; its ``name`` attribute (a string) or its
``__name__`` names its runs."""

def study(
    *,
    controllers: Sequence[Union[str, StrategyFactory]],
    scenarios: Sequence[str],
    tasks: Optional[Sequence[str]] = None,
    seeds: Union[int, Sequence[int], None] = None,
    barrier: bool = False,
    push_force: Optional[float] = None,
    latency: Optional[float] = None,
    rate: float = 1000.0,
    randomize: Optional[int] = None,
    jobs: Optional[int] = None,
    shard: Union[str, Tuple[int, int], None] = None,
    out: Optional[PathLike] = None,
    robot: Optional[PathLike] = None,
) -> list[dict[str, Any]]:
    """``tact study``: the runs as dicts (rows of runs.json), in job order. A controller is a name
    or a ``StrategyFactory``: a Python strategy runs in the same paired reference/scenario runs as
    the built-ins, its ``step`` under the GIL on the study's worker threads; an exception in it
    raises RuntimeError naming the controller, with the exception as ``__cause__``. ``randomize``:
    N drawn variations of every scenario (``tact study --randomize``); ``shard``: the jobs i, i + n,
    ... only (``tact study --shard i/n``)."""

def merge(dirs: Sequence[PathLike], *, out: Optional[PathLike] = None) -> list[dict[str, Any]]:
    """``tact study merge``: the shards' folders merged, every run in job order (the merged
    runs.csv's rows); ``out``: also write the merged study's folder with its summary and plots."""

def campaign(
    *,
    controllers: Sequence[Union[str, StrategyFactory]],
    variations: int = 500,
    seed: int = 1,
    jobs: Optional[int] = None,
    shard: Union[str, Tuple[int, int], None] = None,
    out: Optional[PathLike] = None,
    robot: Optional[PathLike] = None,
) -> dict[str, Any]:
    """``tact campaign``: ``{"runs", "summary", "markdown"}`` (summary and markdown None for a
    shard); ``out``: the study's folder with campaign.json, campaign.md and figures/."""

def campaign_summary(dir: PathLike, *, out: Optional[PathLike] = None) -> dict[str, Any]:
    """A whole (or merged) campaign folder's counts, as ``campaign`` returns them, written into
    ``out`` (default ``dir``)."""
