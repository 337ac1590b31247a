"""Studies in shards: a shard from Python is the CLI's shard; the merge of a study's shards, run on a
Dask local cluster, on a process or thread pool, or as a Slurm job array would run python/examples/slurm, is the
one-process study run for run (every column but the machine's timing, to the last digit); the
randomised study and the campaign merge the same way; and bad merges are refused by name."""

import concurrent.futures
import csv
import json
import multiprocessing
import os
import subprocess
import warnings
from pathlib import Path

import pytest

import tact

from conftest import EXAMPLES, cli_binary

# What differs between two runs of the same job: the machine's timing.
TIMING = {"cycle_us_p50", "cycle_us_p99", "cycle_us_max", "wall_s"}
SLURM = EXAMPLES / "slurm"
# What names a randomised run's variation (its drawn values), beside its metrics.
DRAWN = {"job", "scenario", "variation", "gaze", "head_offset_m", "head_speed_m_per_s", "head_at", "walk_at",
         "latency_s", "latency_jitter_s", "loss", "initial_head_distance_m"}


class Gentle:
    """A Python strategy of the study: mode (a) with every torque beyond gravity's halved."""

    name = "gentle"

    def __init__(self, setup):
        self.robot = setup.robot
        self.inner = tact.Superposition(
            setup.robot, setup.skill, tool_point=setup.tool_point, control_period=setup.timestep
        )

    def step(self, t, q, qd, head):
        tau = self.inner.step(t, q, qd, head)
        g = self.robot.gravity(q)
        return g + 0.5 * (tau - g)

    def telemetry(self):
        return self.inner.telemetry()

    def reset(self):
        self.inner.reset()


class Fails:
    name = "fails"

    def __init__(self, setup):
        pass

    def step(self, t, q, qd, head):
        raise ValueError("no torques today")


# A study mixing built-ins and a Python class: 2 controllers x 2 scenarios x 2 seeds = 8 runs.
MIXED = dict(
    controllers=["superposition", Gentle],
    scenarios=["none", "late-inattentive"],
    tasks=["tray"],
    seeds=2,
)


def without_timing(rows):
    return [{k: v for k, v in r.items() if k not in TIMING} for r in rows]


def csv_rows(path):
    """runs.csv's rows as text (the digits written), the timing columns dropped."""
    with open(path, newline="") as f:
        return without_timing(list(csv.DictReader(f)))


@pytest.fixture(scope="module")
def one_process(tmp_path_factory):
    """The mixed study in one process, and its folder."""
    out = tmp_path_factory.mktemp("one") / "study"
    return tact.study(**MIXED, jobs=2, out=out), out


def test_a_dask_local_cluster_study_equals_the_one_process_study(one_process, tmp_path):
    import distributed  # here, not at the top: the process pool's workers import this module

    records, folder = one_process
    out = tmp_path / "dask"
    # Two worker processes (each a Python of this environment), the scheduler on the loopback.
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        with distributed.get_task_stream(client) as stream:
            merged = tact.cluster.study(client.get_executor(), 3, **MIXED, jobs=1, out=out)
        workers = {w for w in client.scheduler_info()["workers"]}
        ran = [t for t in stream.data if t["key"].startswith("run_shard")]
    # Three shards, each a task run by a worker process of the cluster.
    assert len(ran) == 3 and {t["worker"] for t in ran} <= workers
    assert len(merged) == len(records) == 8
    assert {r["controller"] for r in merged} == {"superposition", "gentle"}
    assert without_timing(merged) == without_timing(records)
    assert csv_rows(out / "runs.csv") == csv_rows(folder / "runs.csv")
    # Each shard's folder is what `tact study --shard i/3` writes, the jobs i, i + 3, ...
    for i in range(3):
        jobs = [int(r["job"]) for r in csv_rows(out / "shards" / str(i) / "runs.csv")]
        assert jobs == list(range(i, 8, 3))
    assert (out / "summary.md").is_file() and (out / "summary.csv").is_file()
    # The merged study.json is the one-process study's (the Python strategy's parameters unknown).
    assert json.loads((out / "study.json").read_text()) == json.loads((folder / "study.json").read_text())


def test_a_process_pool_study_equals_the_one_process_study(one_process):
    """Processes started afresh (spawn), which import the strategy's class by its module."""
    records, _ = one_process
    spawn = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=spawn) as pool:
        merged = tact.cluster.study(pool, 2, **MIXED, jobs=1)
    assert without_timing(merged) == without_timing(records)


def test_the_merge_of_python_shards_equals_the_study(one_process, tmp_path):
    records, _ = one_process
    dirs = []
    for i in range(4):
        d = tmp_path / f"shard{i}"
        part = tact.study(**MIXED, jobs=1, shard=f"{i}/4", out=d)
        assert [r["job"] for r in part] == list(range(i, 8, 4))
        dirs.append(d)
    merged = tact.merge(dirs[::-1], out=tmp_path / "merged")
    assert without_timing(merged) == without_timing(records)
    assert (tmp_path / "merged" / "plots").is_dir()


def test_a_randomised_study_merges_equal_to_the_one_process_study(tmp_path):
    spec = dict(
        controllers=["superposition"],
        scenarios=["walk-through", "intrude"],
        tasks=["tray"],
        randomize=2,
    )
    whole = tact.study(**spec, jobs=2, out=tmp_path / "whole")
    assert [(r["scenario"], r["variation"]) for r in whole] == [
        ("walk-through", 0),
        ("walk-through", 1),
        ("intrude", 0),
        ("intrude", 1),
    ]
    # Each run's drawn values are recorded, within the ranges of docs/method.md §6.8.
    for r in whole:
        assert 0.0 <= r["latency_s"] <= 0.1 and 0.0 <= r["loss"] <= 0.2
    walks = [r for r in whole if r["scenario"] == "walk-through"]
    assert all(0.3 <= r["head_speed_m_per_s"] <= 1.6 for r in walks)
    assert walks[0]["head_speed_m_per_s"] != walks[1]["head_speed_m_per_s"]
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        merged = tact.cluster.study(pool, 3, **spec, jobs=1, out=tmp_path / "sharded")
    assert without_timing(merged) == without_timing(whole)
    assert sorted(os.listdir(tmp_path / "sharded" / "variations")) == sorted(
        os.listdir(tmp_path / "whole" / "variations")
    )
    # A variation's scenario file replays its run: the same metrics, under the file's name.
    replayed = tmp_path / "whole" / "variations" / "walk-through-s1-v0001.toml"
    (replay,) = tact.study(controllers=["superposition"], scenarios=[str(replayed)], tasks=["tray"], jobs=1)
    assert replay["scenario"] == "walk-through-s1-v0001" and replay["variation"] is None
    metrics = [k for k in whole[1] if k not in TIMING | DRAWN]
    assert "min_head_distance_m" in metrics and "completion_time_s" in metrics
    assert {k: replay[k] for k in metrics} == {k: whole[1][k] for k in metrics}
    with pytest.raises(ValueError, match="randomize = 0"):
        tact.study(**{**spec, "randomize": 0})
    with pytest.raises(ValueError, match="walk-through"):
        tact.study(**{**spec, "scenarios": ["late-inattentive"]})


def test_the_campaign_on_an_executor_equals_the_one_process_campaign(tmp_path):
    spec = dict(controllers=["superposition", Gentle], variations=2, seed=1)
    whole = tact.campaign(**spec, jobs=2, out=tmp_path / "whole")
    # 4 families × 2 variations × 2 strategies.
    assert len(whole["runs"]) == 16
    counts = {s["controller"]: s for s in whole["summary"]["strategies"]}
    assert set(counts) == {"superposition", "gentle"}
    # Every family walks in (none is an intrusion of the old kind).
    assert all(c["runs"] == 8 and c["walk_runs"] == 8 and c["intrude_runs"] == 0 for c in counts.values())
    assert "gentle" in whole["markdown"] and "superposition" in whole["markdown"]
    for f in ("campaign.json", "campaign.md", "figures/closest-vs-speed.svg", "runs.csv"):
        assert (tmp_path / "whole" / f).is_file(), f
    # A shard writes its study folder only.
    part = tact.campaign(**spec, jobs=1, shard=(1, 3))
    assert part["summary"] is None and [r["job"] for r in part["runs"]] == [1, 4, 7, 10, 13]
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        sharded = tact.cluster.campaign(pool, 3, **spec, jobs=1, out=tmp_path / "sharded")
    assert sharded["summary"] == whole["summary"]
    assert without_timing(sharded["runs"]) == without_timing(whole["runs"])
    assert json.loads((tmp_path / "sharded" / "campaign.json").read_text()) == whole["summary"]
    # The counts of a whole campaign's folder again, and the refusals.
    again = tact.campaign_summary(tmp_path / "whole", out=tmp_path / "again")
    assert again["summary"] == whole["summary"]
    with pytest.raises(ValueError, match="holds 5 of the campaign's 16 runs"):
        tact.campaign_summary(tmp_path / "sharded" / "shards" / "1")


def test_a_python_shard_equals_the_cli_shard(cli, tmp_path):
    cli(
        "study", "--tasks", "tray", "--controllers", "superposition,qp-strict",
        "--scenarios", "none,late-inattentive", "--seeds", "2", "--shard", "1/3",
        "--jobs", "2", "--out", tmp_path / "cli",
    )
    mine = tact.study(
        controllers=["superposition", "qp-strict"], scenarios=["none", "late-inattentive"],
        tasks=["tray"], seeds=2, shard=(1, 3), jobs=2, out=tmp_path / "python",
    )
    assert [r["job"] for r in mine] == [1, 4, 7]
    assert csv_rows(tmp_path / "python" / "runs.csv") == csv_rows(tmp_path / "cli" / "runs.csv")


def test_the_slurm_array_recipe_merges_into_the_one_process_study(cli, tmp_path):
    """python/examples/slurm run as Slurm would run them: the array's tasks at once, each with its
    SLURM_ARRAY_TASK_* set, then the merge job; the merged runs.csv is the one-process study's."""
    exe = cli_binary()
    args = ["--tasks", "tray", "--controllers", "superposition,qp-strict",
            "--scenarios", "none,late-inattentive", "--seeds", "2"]
    out = tmp_path / "study"
    n = 3
    array = []
    for i in range(n):
        env = dict(
            os.environ,
            TACT=str(exe),
            SLURM_JOB_ID=str(1000 + i),
            SLURM_ARRAY_JOB_ID="1000",
            SLURM_ARRAY_TASK_ID=str(i),
            SLURM_ARRAY_TASK_COUNT=str(n),
            SLURM_ARRAY_TASK_MIN="0",
            SLURM_ARRAY_TASK_MAX=str(n - 1),
            SLURM_ARRAY_TASK_STEP="1",
            SLURM_CPUS_PER_TASK="1",
        )
        array.append(subprocess.Popen(
            ["bash", SLURM / "study-array.sbatch", out, *args], env=env,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        ))
    for task in array:
        stdout, stderr = task.communicate(timeout=300)
        assert task.returncode == 0, stderr
        assert "of shard" in stdout
    merge = subprocess.run(
        ["bash", SLURM / "merge.sbatch", out], env=dict(os.environ, TACT=str(exe)),
        capture_output=True, text=True, timeout=120,
    )
    assert merge.returncode == 0, merge.stderr
    assert f"from {n} folders" in merge.stdout
    cli("study", *args, "--jobs", "2", "--out", tmp_path / "whole")
    merged = csv_rows(out / "runs.csv")
    assert len(merged) == 8
    assert merged == csv_rows(tmp_path / "whole" / "runs.csv")
    assert (out / "summary.md").is_file()
    # An array whose ids do not start at 0 is refused before anything runs.
    bad = subprocess.run(
        ["bash", SLURM / "study-array.sbatch", tmp_path / "bad", *args],
        env=dict(os.environ, TACT=str(exe), SLURM_ARRAY_TASK_ID="1", SLURM_ARRAY_TASK_COUNT="3",
                 SLURM_ARRAY_TASK_MIN="1", SLURM_ARRAY_TASK_MAX="3"),
        capture_output=True, text=True,
    )
    assert bad.returncode == 2 and "--array=0-2" in bad.stderr
    assert not (tmp_path / "bad").exists()


def test_bad_merges_are_refused(tmp_path):
    small = dict(controllers=["superposition"], scenarios=["none"], tasks=["tray"], jobs=1)
    tact.study(**small, shard=(0, 2), out=tmp_path / "a0")
    tact.study(**small, shard=(1, 2), out=tmp_path / "a1")
    tact.study(**{**small, "seeds": [2]}, shard=(0, 2), out=tmp_path / "b0")
    with pytest.raises(ValueError, match="different studies"):
        tact.merge([tmp_path / "a0", tmp_path / "b0"])
    with pytest.raises(ValueError, match="is in both"):
        tact.merge([tmp_path / "a0", tmp_path / "a0"])
    with pytest.raises(ValueError, match="no runs.csv"):
        tact.merge([tmp_path])
    with pytest.raises(ValueError, match="folders of the shards"):
        tact.merge([])
    # One job of one: shard 1/2 holds none; the merge of shard 0 alone is the study, with a warning
    # when a shard is missing.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(tact.merge([tmp_path / "a0", tmp_path / "a1"])) == 1
    tact.study(**{**small, "scenarios": ["none", "late-inattentive"]}, shard=(0, 2), out=tmp_path / "c0")
    with pytest.warns(UserWarning, match="hold 1 of the study's 2 jobs"):
        tact.merge([tmp_path / "c0"])
    with pytest.raises(ValueError, match="not a campaign"):
        tact.campaign_summary(tmp_path / "a0")


def test_an_executor_study_raises_a_shards_failure_and_checks_its_arguments():
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        with pytest.raises(RuntimeError, match="controller 'fails'") as e:
            tact.cluster.study(pool, 2, controllers=[Fails], scenarios=["none"], tasks=["tray"], jobs=1)
        assert isinstance(e.value.__cause__, ValueError)
        with pytest.raises(TypeError, match="scenario"):
            tact.cluster.study(pool, 2, controllers=["superposition"], scenario=["none"])
        with pytest.raises(TypeError, match="sets 'shard' itself"):
            tact.cluster.study(pool, 2, controllers=["superposition"], scenarios=["none"], shard=(0, 2))
        with pytest.raises(ValueError, match="number of shards"):
            tact.cluster.study(pool, 0, controllers=["superposition"], scenarios=["none"])
