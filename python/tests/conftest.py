"""Shared set-up of the tact Python tests (run by `scripts/python-env`, which `make test` runs)."""

import importlib.util
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import tact

# The folder that holds python/tests: the repository, or the copy scripts/python-env runs the suite
# from with the repository out of reach (python/tests, python/examples, target/release/tact, ...).
ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "python" / "examples"


def cli_binary():
    """The `tact` command-line tool that `cargo test --release --workspace` (the first half of
    `make test`) builds, or None."""
    for candidate in (ROOT / "target" / "release" / "tact", shutil.which("tact")):
        if candidate and Path(candidate).is_file():
            return Path(candidate)
    return None


@pytest.fixture(scope="session")
def cli():
    exe = cli_binary()
    if exe is None:
        pytest.skip("target/release/tact is not built (make test builds it before the Python tests)")

    def run(*args):
        done = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return done.stdout

    return run


@pytest.fixture(scope="session")
def urdf_file(tmp_path_factory):
    """A shipped robot's URDF ("wam7.urdf", "panda.urdf") written from the package's own copy
    (``tact.URDFS``) into a temporary folder: its path."""
    folder = tmp_path_factory.mktemp("models")

    def write(name):
        path = folder / name
        path.write_text(tact.URDFS[f"models/{name}"])
        return path

    return write


@pytest.fixture(scope="session")
def wam():
    return tact.Robot.wam()


@pytest.fixture(scope="session")
def tray():
    return tact.task_setup("tray", seed=1)


@pytest.fixture(scope="session")
def mujoco_loop():
    """python/examples/mujoco_loop.py as a module."""
    spec = importlib.util.spec_from_file_location("mujoco_loop", EXAMPLES / "mujoco_loop.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def random_states(robot, count, seed):
    """`count` random in-limit states (q, q̇, q̈), as tests/mujoco_agreement.rs draws them."""
    rng = np.random.default_rng(seed)
    lim = robot.limits
    q = rng.uniform(lim["lower"], lim["upper"], size=(count, robot.dof))
    qd = rng.uniform(-lim["velocity"], lim["velocity"], size=(count, robot.dof))
    qdd = rng.uniform(-5.0, 5.0, size=(count, robot.dof))
    return q, qd, qdd
