"""tact.simulate and tact.study are `tact simulate` and `tact study`: the same metrics as the CLI
writes, and the study's folder."""

import json

import numpy as np
import pytest

import tact

# Wall-clock measurements, which differ from one run to the next.
TIMED = {"wall_s", "real_time_factor", "cycle_us", "cycle_us_p50", "cycle_us_p99", "cycle_us_max"}


def without_timing(d):
    return {k: v for k, v in d.items() if k not in TIMED and k != "log"}


def test_simulate_equals_the_cli(cli, tmp_path):
    out = tmp_path / "cli"
    cli("simulate", "--task", "tray", "--controller", "qp-strict", "--scenario", "intrude",
        "--head-at", 0.5, "--gaze", "toward", "--seed", 2, "--out", out)
    cli_metrics = json.loads((out / "metrics.json").read_text())
    mine_dir = tmp_path / "python"
    mine = tact.simulate("tray", "qp-strict", "intrude", seed=2, head_at=0.5, gaze="toward", out=mine_dir)
    assert without_timing(mine) == without_timing(cli_metrics)
    assert (mine_dir / "log.csv").read_text().splitlines()[0] == (out / "log.csv").read_text().splitlines()[0]
    assert mine["completion_time_s"] is not None and mine["scenario"] == "intrude"
    assert mine["parameters"] == {"head_at": 0.5, "head_offset": 0.3, "gaze": "toward"}


def test_simulate_log(tray):
    m = tact.simulate("tray", "superposition", "late-inattentive", log=True)
    log = m["log"]
    steps = m["steps"]
    assert log["t"].shape == (steps,) and log["tau"].shape == (steps, 7)
    assert log["tool"].shape == (steps, 3) and log["tool_path"].shape == (steps, 3)
    np.testing.assert_array_equal(log["tool"], log["tool_path"])
    assert log["reference_path"].shape[1] == 3
    assert np.max(log["risk"]) > 0.1
    assert m["max_deviation_m"] > 0.0


def test_study_returns_the_runs_and_writes_its_folder(tmp_path):
    runs = tact.study(
        tasks=["tray"],
        controllers=["superposition", "qp-strict+barrier"],
        scenarios=["none", "late-inattentive"],
        seeds=1,
        out=tmp_path / "study",
        jobs=2,
    )
    assert sorted((r["controller"], r["scenario"]) for r in runs) == [
        ("qp-strict+barrier", "late-inattentive"),
        ("qp-strict+barrier", "none"),
        ("superposition", "late-inattentive"),
        ("superposition", "none"),
    ]
    assert [r["job"] for r in runs] == [0, 1, 2, 3]
    assert all(r["completed"] for r in runs)
    for name in ("study.json", "runs.csv", "runs.json", "summary.csv", "summary.md"):
        assert (tmp_path / "study" / name).is_file(), name
    on_disk = json.loads((tmp_path / "study" / "runs.json").read_text())
    assert [without_timing(r) for r in on_disk] == [without_timing(r) for r in runs]
    single = tact.simulate("tray", "superposition", "late-inattentive", seed=1)
    run = next(r for r in runs if r["controller"] == "superposition" and r["scenario"] == "late-inattentive")
    for key in ("max_deviation_m", "min_head_distance_m", "completion_time_s", "peak_torque_nm"):
        assert run[key] == single[key], key


@pytest.mark.parametrize("baseline", ["impedance", "distance-only", "ssm", "task-only"])
def test_baselines_by_name_equal_the_cli(cli, tmp_path, baseline):
    out = tmp_path / baseline
    cli("simulate", "--task", "tray", "--controller", baseline, "--scenario", "early-inattentive", "--out", out)
    cli_metrics = json.loads((out / "metrics.json").read_text())
    mine = tact.simulate("tray", baseline, "early-inattentive")
    assert without_timing(mine) == without_timing(cli_metrics)
    assert mine["completion_time_s"] is not None


def test_a_baseline_takes_no_barrier():
    with pytest.raises(ValueError, match="mode \\(b\\) controllers only"):
        tact.simulate("tray", "ssm+barrier", "none")


def test_simulate_reports_task_quality():
    """The task-quality metrics (docs/method.md §6.6) come with every run: the Mahalanobis deviation
    from the undisturbed run, the tray's tilt and the success criteria."""
    m = tact.simulate("tray", "superposition", "early-inattentive")
    assert m["mahalanobis_max"] > 0.0 and m["mahalanobis_integral_s"] > 0.0
    assert 0.0 <= m["outside_envelope_fraction"] <= 1.0
    assert 0.0 <= m["tray_max_tilt_deg"] < 90.0
    assert m["iron_contact_fraction"] is None
    assert m["task_success"] == (m["task_failures"] == [])
    undisturbed = tact.simulate("ironing", "superposition", "none")
    # The undisturbed run is its own reference: no deviation in any unit.
    assert undisturbed["mahalanobis_max"] == 0.0
    assert 0.9 <= undisturbed["iron_contact_fraction"] <= 1.0
    assert undisturbed["iron_off_napkin_m"] == 0.0
