"""The Rerun export (`tact.rerun_export`, docs/rendering.md): a run folder of `tact simulate` written as an
.rrd and read back with Rerun's own SDK."""

import collections

import numpy as np
import rerun as rr

from tact import rerun_export


def test_a_run_exports_to_rerun_and_reads_back(cli, tmp_path):
    run = tmp_path / "walk"
    cli("simulate", "--task", "tray", "--controller", "qp-strict+barrier", "--scenario", "walk-through",
        "--out", run)
    rrd = tmp_path / "walk.rrd"
    frames = rerun_export.export(run, rrd, fps=10)
    metrics, log, reference = rerun_export.read_run(run)
    assert frames == len(np.arange(log["t"][0], log["t"][-1] + 1e-9, 0.1))
    assert len(reference) > 100

    reader = rr.chunk.RrdReader(rrd)
    assert [r.application_id for r in reader.recordings()] == ["tact"]
    rows = collections.Counter()
    series = collections.defaultdict(list)
    heads = []
    for chunk in reader.stream():
        path = chunk.entity_path
        rows[path] += chunk.num_rows
        batch = chunk.to_record_batch()
        if path in ("/series/r", "/series/d", "/series/tau/7"):
            t = batch.column("t").cast("int64").to_numpy()
            v = np.concatenate([np.asarray(x, dtype=float) for x in batch.column("Scalars:scalars").to_pylist()])
            series[path].extend(zip(t, v))
        if path == "/head":
            t = batch.column("t").cast("int64").to_numpy()
            heads.extend(zip(t, batch.column("Ellipsoids3D:centers").to_pylist()))
    # The robot's links (the WAM's base and 7 links) posed in every frame, their shapes once.
    links = [p for p in rows if p.startswith("/robot/") and p.count("/") == 2]
    assert len(links) == 8, links
    assert all(rows[p] == frames for p in links)
    assert sum(1 for p in rows if "/geom" in p) >= 8
    # The head, the markers, each frame; the barrier was on.
    for p in ("/head", "/head/gaze", "/stiffness", "/paths/taken", "/barrier", "/forces/repulsion"):
        assert rows[p] == frames, (p, rows[p])
    assert rows["/paths/undisturbed"] == 1
    # The time series at every cycle, with the log's values.
    n = len(log["t"])
    for path, column in (("/series/r", "r"), ("/series/d", "d"), ("/series/tau/7", "tau7")):
        assert rows[path] == n
        got = np.array([v for _, v in sorted(series[path])])
        want = log[column]
        finite = np.isfinite(want)
        assert np.array_equal(np.isfinite(got), finite), path
        assert np.allclose(got[finite], want[finite], rtol=0, atol=1e-9), path
    # The head where the log has it, at the first frame.
    t0, centre = min(heads, key=lambda h: h[0])
    k = int(np.searchsorted(log["t"], t0 * 1e-9, side="right")) - 1
    assert np.allclose(centre[0], [log["head_x"][k], log["head_y"][k], log["head_z"][k]], atol=1e-6)
