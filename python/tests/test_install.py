"""The package as a user installs it (scripts/python-wheel-test runs this suite from a copy, the clone
hidden): the extensions and the `tact` binary hold no path of the folder they were built in; the
control wheel alone, without the `mujoco` package, imports, builds a controller and steps it to the
same torques as the simulation build, and ``import tact.sim`` then says what to install."""

import importlib.util
import json
import os
import re
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest

import tact
from conftest import cli_binary

# Set by scripts/python-wheel-test: the folder of the two wheels, and the clone they were built in.
WHEELS = os.environ.get("TACT_WHEELS")
BUILT_IN = os.environ.get("TACT_BUILT_IN")
needs_wheels = pytest.mark.skipif(
    WHEELS is None or BUILT_IN is None, reason="run by scripts/python-wheel-test (TACT_WHEELS, TACT_BUILT_IN)"
)

# A controller built and stepped with the control parts only; prints its torques as JSON.
STEP = """
import json, sys
import numpy as np
import tact
robot = tact.Robot.wam()
skill = tact.learn(tact.synthetic_demos("tray", count=5, seed=3), states=4)
ctrl = tact.Superposition(robot, skill, never_seen="no-user")
q = np.array(tact.WAM_HOME) + 0.1
torques = [ctrl.step(0.001 * k, q, np.zeros(7)).tolist() for k in range(50)]
maps = open("/proc/self/maps").read()
print(json.dumps({
    "simulation": tact.SIMULATION,
    "torques": torques,
    "mujoco_loaded": "libmujoco" in maps or "mujoco" in sys.modules,
}))
"""


def native_files():
    """The installed extensions' files."""
    files = [importlib.util.find_spec("tact._tact").origin]
    sim = importlib.util.find_spec("_tact_sim")
    if sim is not None:
        files.append(importlib.util.find_spec("_tact_sim._tact_sim").origin)
    return [Path(f) for f in files]


@needs_wheels
def test_no_path_of_the_clone_is_in_the_extensions_or_the_binary(tmp_path):
    clone = BUILT_IN.encode()
    files = native_files()
    assert len(files) == 2
    for wheel in Path(WHEELS).glob("*.whl"):
        with zipfile.ZipFile(wheel) as z:
            for name in z.namelist():
                assert clone not in z.read(name), f"{wheel.name}: {name} names {BUILT_IN}"
    for f in files:
        assert clone not in f.read_bytes(), f"{f} names {BUILT_IN}"
    exe = cli_binary()
    assert exe is not None, "the suite runs with the `tact` binary beside it"
    # The release binary keeps line tables (debug = 1) whose compilation folder is the clone: what it
    # runs with is the rest. There, the one path of the clone a workspace build cannot rename (without
    # RUSTFLAGS of its own, as python-env gives the wheels) is where a dependency's build script wrote
    # generated code (target/.../out/*.rs, named by its panic locations): never read, and no model or
    # scenario.
    stripped = tmp_path / "tact"
    subprocess.run(["objcopy", "--strip-debug", str(exe), str(stripped)], check=True)
    text = stripped.read_bytes()
    found = set(re.findall(re.escape(clone) + rb"/[^\0\s\"']*", text))
    build_outputs = re.compile(re.escape(clone) + rb"/target/[^/]+/build/[^/]+/out/")
    assert all(build_outputs.match(p) for p in found), sorted(found)


def bare_environment(folder, *wheels):
    """A virtual environment without pip's packages: numpy (the only requirement of the `tact` wheel)
    linked in from this environment, and `wheels` installed with no dependencies."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(folder)], check=True)
    python = folder / "bin" / "python"
    site = Path(
        subprocess.run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            check=True, capture_output=True, text=True,
        ).stdout.strip()
    )
    ours = Path(sysconfig.get_paths()["purelib"])
    for name in ("numpy", "numpy.libs"):
        if (ours / name).exists():
            (site / name).symlink_to(ours / name)
    pip = [sys.executable, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "--no-deps"]
    subprocess.run([*pip, "--target", str(site), *map(str, wheels)], check=True)
    return python


def run(python, code):
    env = {k: v for k, v in os.environ.items() if k not in ("LD_LIBRARY_PATH", "PYTHONPATH")}
    return subprocess.run([str(python), "-c", code], capture_output=True, text=True, env=env, cwd="/")


@needs_wheels
def test_the_control_wheel_works_without_mujoco(tmp_path):
    control = next(Path(WHEELS).glob("tact-*.whl"))
    sim = next(Path(WHEELS).glob("tact_sim-*.whl"))
    python = bare_environment(tmp_path / "venv", control)
    assert run(python, "import mujoco").returncode != 0
    done = run(python, STEP)
    assert done.returncode == 0, done.stderr
    bare = json.loads(done.stdout)
    assert bare["simulation"] is False and bare["mujoco_loaded"] is False
    # The same controller in this (simulation) environment: the same code, the same torques.
    here = {}
    exec(compile(STEP.replace("print(json.dumps(", "here.update(("), "step", "exec"), {"here": here})
    assert tact.SIMULATION and here["simulation"] is True
    assert np.isfinite(bare["torques"]).all() and np.abs(bare["torques"]).max() > 0.1
    np.testing.assert_array_equal(bare["torques"], here["torques"])
    # The simulation parts say what to install: without the extension ...
    done = run(python, "import tact.sim")
    assert done.returncode != 0
    assert "ImportError: tact.sim needs MuJoCo: the simulation extension `_tact_sim` is not installed" in done.stderr
    assert "pip install 'tact[sim]'" in done.stderr
    done = run(python, "import tact; tact.simulate")
    assert "pip install 'tact[sim]'" in done.stderr
    # ... and with it but without MuJoCo's library.
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "--no-deps",
         "--target", str(next((tmp_path / "venv" / "lib").glob("python*/site-packages"))), str(sim)],
        check=True,
    )
    done = run(python, STEP)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["simulation"] is False
    done = run(python, "import tact.sim")
    assert "tact.sim needs MuJoCo: MuJoCo's native library libmujoco.so.3.17.0 was not found" in done.stderr
    assert "pip install 'tact[sim]'" in done.stderr
