"""The notebooks of python/examples, executed top to bottom in a fresh kernel of this environment (as a
reader runs them), so that none of them rots: each has cells that assert what it shows. They are
committed without outputs."""

import nbformat
import pytest
from nbclient import NotebookClient

from conftest import EXAMPLES

NOTEBOOKS = ["learn_skill.ipynb", "mujoco_controller.ipynb", "study_own_strategy.ipynb"]


def test_the_examples_folder_holds_these_notebooks():
    assert sorted(p.name for p in EXAMPLES.glob("*.ipynb")) == sorted(NOTEBOOKS)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_the_notebook_runs(name):
    nb = nbformat.read(EXAMPLES / name, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "commit it without outputs"
    # The kernel runs in the notebooks' folder (mujoco_loop.py is imported from there); its figures go
    # through ipykernel's inline backend, which needs no display.
    client = NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(EXAMPLES)}}
    )
    client.execute()
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    figures = sum(
        "image/png" in o.get("data", {}) for c in nb.cells for o in c.get("outputs", [])
    )
    assert figures >= 1, "every notebook shows at least one figure"
