"""tact.qp.load_recording reads solver-bench's recordings (format tact-solver-bench/3, and /2)."""

import json

import numpy as np
import pytest

import tact
from conftest import ROOT


def tiny_recording(path):
    qp = {
        "problem": "hard",
        "n": 2,
        "m": 3,
        # P = 2I, upper triangle, with an explicit zero kept at (0, 1)
        "P": {"nrows": 2, "ncols": 2, "colptr": [0, 1, 3], "rowval": [0, 0, 1], "nzval": [2.0, 0.0, 2.0]},
        "q": [-2.0, -5.0],
        # x0 + x1 = 1 (zero cone), x0 ≤ 0.8 and −x1 ≤ 0 (nonnegative cone)
        "A": {"nrows": 3, "ncols": 2, "colptr": [0, 2, 4], "rowval": [0, 1, 0, 2], "nzval": [1.0, 1.0, 1.0, -1.0]},
        "b": [1.0, 0.8, 0.0],
        "cones": [{"type": "zero", "dim": 1}, {"type": "nonnegative", "dim": 2}],
        "l": [1.0, -1e30, -1e30],
        "u": [1.0, 0.8, 0.0],
        "clarabel": {"status": "Solved", "iterations": 5, "solve_time_s": 1e-5, "x": [-0.25, 1.25], "objective": -4.125},
    }
    doc = {
        "format": "tact-solver-bench/3",
        "run": {"name": "tiny", "task": "tray", "scenario": "none"},
        "n": 2,
        "task_dim": 3,
        "problem": {"dt": 0.001},
        "cycles": [{"k": 0}],
        "qp_cycles": [{"k": 0, "binding": True, "strict": [qp], "weighted": [dict(qp, problem="weighted")]}],
    }
    path.write_text(json.dumps(doc))
    return path


def test_load_recording(tmp_path):
    rec = tact.qp.load_recording(tiny_recording(tmp_path / "tiny.json"))
    assert len(rec) == 2 and rec.run["name"] == "tiny" and rec.qp_cycles == 1
    qp = rec.qps[0]
    assert (qp.problem, qp.resolution, qp.cycle, qp.binding) == ("hard", "strict", 0, True)
    np.testing.assert_array_equal(qp.P, 2 * np.eye(2))
    np.testing.assert_array_equal(qp.A, [[1.0, 1.0], [1.0, 0.0], [0.0, -1.0]])
    assert qp.objective(qp.clarabel["x"]) == qp.clarabel["objective"]
    assert qp.violation(qp.clarabel["x"]) < 1e-15
    assert qp.violation([1.0, 1.0]) == pytest.approx(1.0)
    assert qp.strictly_convex()
    P, q, G, h, A, b = qp.standard_form()
    np.testing.assert_array_equal(A, [[1.0, 1.0]])
    np.testing.assert_array_equal(h, [0.8, 0.0])
    assert [q_.resolution for q_ in tact.qp.load_recording(tmp_path / "tiny.json", resolutions=("weighted",))] == ["weighted"]


def test_a_file_of_another_format_is_refused(tmp_path):
    path = tmp_path / "other.json"
    path.write_text(json.dumps({"format": "something/1"}))
    with pytest.raises(ValueError, match="not a solver-bench recording"):
        tact.qp.load_recording(path)


RECORDINGS = sorted((ROOT / "target" / "solver-bench" / "recordings").glob("*.json"))


@pytest.mark.skipif(not RECORDINGS, reason="no solver-bench recording (cargo run --release -p solver-bench -- record)")
def test_recorded_solutions_meet_their_qps():
    rec = tact.qp.load_recording(RECORDINGS[0], limit=200)
    for qp in rec:
        x = qp.clarabel["x"]
        assert abs(qp.objective(x) - qp.clarabel["objective"]) <= 1e-9 * (1 + abs(qp.clarabel["objective"]))
        assert qp.violation(x) < 1e-6


@pytest.mark.skipif(not RECORDINGS, reason="no solver-bench recording (cargo run --release -p solver-bench -- record)")
def test_compare_runs_on_the_recordings(capsys):
    """solver-bench/python/compare.py, on a few QPs of each recording (needs its requirements)."""
    pytest.importorskip("qpsolvers")
    import importlib.util

    spec = importlib.util.spec_from_file_location("compare", ROOT / "solver-bench" / "python" / "compare.py")
    compare = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(compare)
    assert compare.main(["--limit", "30"]) == 0
    out = capsys.readouterr().out
    assert "| clarabel/hard |" in out and "### Agreement with Clarabel" in out
