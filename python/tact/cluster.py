"""Studies whose shards run on an executor: the same shards as ``tact study --shard i/n``, each run by
``tact.study(shard=(i, n))`` (or ``tact.campaign(shard=(i, n))``) wherever the executor puts it, and
merged by ``tact.merge`` (``tact study merge``) into the one-process study, run for run.

Any object with ``submit(fn, *args) -> future`` whose future has ``result()`` runs them: a
``concurrent.futures`` executor (``ThreadPoolExecutor``, ``ProcessPoolExecutor``), Dask's
(``distributed.Client(...).get_executor()``), and by the same two calls Ray's or submitit's. A shard
sends back the two files of its folder (``study.json`` and ``runs.csv``, a few kB), so the workers need
no file system shared with the caller; the caller writes them into ``OUT/shards/<i>/`` and merges
them into ``OUT``, the folder ``tact study merge OUT/shards/* --out OUT`` would write::

    from distributed import Client, LocalCluster
    import tact

    with LocalCluster(n_workers=4, threads_per_worker=1) as cluster, Client(cluster) as client:
        runs = tact.cluster.study(client.get_executor(), 4, controllers=["superposition", "qp-strict"],
                                  scenarios=["late-inattentive"], seeds=4, jobs=1, out="out/study")

A Python strategy in ``controllers`` travels to the workers pickled: a class defined in a module the
workers can import, or (Dask pickles with cloudpickle) one defined in a notebook or script. Each shard
runs on ``jobs`` threads of its worker (default: all of that machine's cores); give ``jobs=1`` when the
executor already runs one shard per core.
"""

import contextlib
import inspect
import tempfile
from pathlib import Path

# What a shard sends back: what `tact study merge` reads of a shard's folder.
SHARD_FILES = ("study.json", "runs.csv")


def run_shard(function, kwargs, index, count):
    """The shard ``index`` of ``count`` of ``tact.<function>(**kwargs)`` ("study" or "campaign"), run
    in this process into a temporary folder: returns the folder's ``study.json`` and ``runs.csv`` as
    ``{name: text}``. What an executor runs for each shard (importable, so that any executor can send
    it)."""
    import tact

    run = _function(tact, function)
    with tempfile.TemporaryDirectory(prefix="tact-shard-") as d:
        run(**kwargs, shard=(index, count), out=d)
        return {name: (Path(d) / name).read_text() for name in SHARD_FILES}


def _function(tact, name):
    functions = {"study": tact.study, "campaign": tact.campaign}
    if name not in functions:
        raise ValueError(f"run_shard runs 'study' or 'campaign', not {name!r}")
    return functions[name]


def _check(function, kwargs, shards):
    import tact

    if isinstance(shards, bool) or not isinstance(shards, int) or shards < 1:
        raise ValueError(f"shards = {shards!r}: the number of shards is an integer >= 1")
    for own in ("shard", "out"):
        if own in kwargs:
            raise TypeError(
                f"tact.cluster.{function} sets {own!r} itself: give the number of shards and "
                "the merged study's out"
            )
    run = _function(tact, function)
    try:
        signature = inspect.signature(run)
    except (TypeError, ValueError):  # no text signature: the worker's call will say
        return
    # A misspelt keyword fails here, before anything is sent to a worker.
    signature.bind(**kwargs, shard=(0, shards), out=None)


def _submit_all(executor, function, kwargs, shards):
    """Every shard submitted, then their files, in shard order; the first failure cancels the shards
    that have not started and is raised."""
    futures = [executor.submit(run_shard, function, kwargs, i, shards) for i in range(shards)]
    try:
        return [f.result() for f in futures]
    except BaseException:
        for f in futures:
            f.cancel()
        raise


@contextlib.contextmanager
def _folder(out):
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
        yield Path(out)
        return
    with tempfile.TemporaryDirectory(prefix="tact-cluster-") as d:
        yield Path(d)


def _write_shards(folder, results):
    dirs = []
    for i, files in enumerate(results):
        d = folder / "shards" / str(i)
        d.mkdir(parents=True, exist_ok=True)
        for name, text in files.items():
            (d / name).write_text(text)
        dirs.append(d)
    return dirs


def study(executor, shards, *, out=None, **kwargs):
    """``tact.study(**kwargs)`` in ``shards`` shards (``tact study --shard i/shards``), each submitted
    to ``executor``, merged by ``tact.merge``: the runs, in job order, equal to the one-process
    study's run for run (all but the timing columns ``wall_s`` and ``cycle_us_*``). ``out``: the
    merged study's folder (study.json, runs.csv, runs.json, summary, plots), with each shard's
    folder in ``out/shards/<i>/``. A shard's exception (a Python strategy's included) is raised here
    and the shards not yet started are cancelled."""
    import tact

    _check("study", kwargs, shards)
    results = _submit_all(executor, "study", kwargs, shards)
    with _folder(out) as folder:
        dirs = _write_shards(folder, results)
        return tact.merge(dirs, out=None if out is None else folder)


def campaign(executor, shards, *, out=None, **kwargs):
    """``tact.campaign(**kwargs)`` in ``shards`` shards on ``executor``, merged, and counted by
    ``tact.campaign_summary``: ``{"runs", "summary", "markdown"}`` as ``tact.campaign`` returns them.
    ``out``: the merged folder with campaign.json, campaign.md and figures/, the shards' folders in
    ``out/shards/<i>/``."""
    import tact

    _check("campaign", kwargs, shards)
    results = _submit_all(executor, "campaign", kwargs, shards)
    with _folder(out) as folder:
        dirs = _write_shards(folder, results)
        tact.merge(dirs, out=folder)
        return tact.campaign_summary(folder)
