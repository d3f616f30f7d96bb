"""Sweeps: expansion, executors (serial, process pool, Dask), failures, resume."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from femhotspot.cli import main
from femhotspot.config import RunConfig, apply_overrides
from femhotspot.studies.sweep import make_cases, parse_axis, sweep

# its module-scoped fixtures are costly: one worker runs the whole file
pytestmark = pytest.mark.xdist_group("test_sweep")

# small grain grids keep these runs quick; the physics is tested elsewhere
BASE = apply_overrides(RunConfig(), ["hotspot.nr=20"])
SPEEDS = [200.0, 600.0, 1000.0]


def _summaries(res):
    return {c.key: res.records[c.key].get("summary") for c in res.cases}


def test_parse_axis_and_cases():
    assert parse_axis("1,2,3") == [1, 2, 3]
    r = parse_axis("106.08:1053:32")
    assert len(r) == 32 and np.allclose([r[0], r[-1]], [106.08, 1053.0])
    assert len(parse_axis("80,100:200:3")) == 4
    assert parse_axis("'P1','P2'") == ["P1", "P2"]
    cases = make_cases({"up": [200, 300], "omega": [1e4, 1.0]}, BASE)
    assert len(cases) == 4 and len({c.key for c in cases}) == 4
    z = make_cases({"up": [200, 300], "omega": [1e4, 1.0]}, BASE, zip_axes=True)
    assert [(c.params["up"], c.params["omega"]) for c in z] == [(200, 1e4), (300, 1.0)]
    # the identity is the resolved configuration, whatever the spelling
    a = make_cases({"up": [200.0]}, BASE)[0]
    b = make_cases({"wave.up": [200.0]}, BASE)[0]
    assert a.key == b.key
    assert len(make_cases({"up": [200.0, 200.0]}, BASE)) == 1
    with pytest.raises(ValueError, match="short name"):
        make_cases({"speed": [1.0]}, BASE)
    with pytest.raises(ValueError, match="equal lengths"):
        make_cases({"up": [1, 2], "phi0": [0.8]}, BASE, zip_axes=True)
    with pytest.raises(ValueError, match="hotspot.nr"):
        make_cases({"nr": [1]}, BASE)


@pytest.fixture(scope="module")
def serial():
    return sweep({"up": SPEEDS}, BASE)


def test_process_pool_matches_serial(serial):
    pool = sweep({"up": SPEEDS}, BASE, executor=2)
    assert _summaries(pool) == _summaries(serial)
    assert all(r["status"] == "ok" for r in pool.records.values())


def test_dask_local_cluster_matches_serial(serial):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        res = sweep({"up": SPEEDS}, BASE, executor=client.get_executor())
    assert _summaries(res) == _summaries(serial)


def test_failing_case_recorded_rest_finish_rerun_recomputes_nothing(tmp_path, monkeypatch):
    axes = {"up": [80.0, 300.0, 900.0]}        # 80 m/s is in the two-wave regime
    res = sweep(axes, BASE, folder=tmp_path)
    rows = {r["up"]: r for r in res.rows()}
    assert rows[80.0]["status"] == "failed" and "106.07" in rows[80.0]["error"]
    assert rows[300.0]["status"] == rows[900.0]["status"] == "ok"
    assert np.isfinite(rows[900.0]["T_peak"]) and np.isnan(rows[80.0]["T_peak"])
    for c in res.cases:
        assert (tmp_path / c.folder_name / "case.json").exists()
    assert (tmp_path / res.cases[1].folder_name / "result.npz").exists()

    import femhotspot.studies.sweep as sw

    calls = []
    monkeypatch.setattr(sw, "run_case", lambda *a: calls.append(a) or {})
    again = sweep(axes, BASE, folder=tmp_path)
    assert calls == []
    assert all(r["reused"] for r in again.records.values())
    assert again.rows() == res.rows()


def test_cli_sweep_writes_table_and_figures(tmp_path, capsys):
    out = tmp_path / "sw"
    code = main(["sweep", "--up", "80,300,1000", "--omega", "1e4,1", "--set",
                 "hotspot.nr=20", "--out", str(out), "--quiet"])
    assert code == 2                             # a case failed (bad input), others ran
    lines = (out / "summary.csv").read_text().splitlines()
    head = lines[0].split(",")
    assert {"up [m/s]", "omega [-]", "status", "T_peak [K]", "zone_length [m]",
            "error"} <= set(head)
    assert len(lines) == 7
    assert sum(",failed," in ln for ln in lines) == 2
    for name in ("sweep_bulk_vs_up.png", "sweep_hotspot_vs_up.png",
                 "sweep_bulk_vs_omega.png", "sweep_omega_profiles.png"):
        assert (out / name).stat().st_size > 5000, name
    # a different sweep into the same folder is refused
    assert main(["sweep", "--up", "500", "--out", str(out), "--quiet"]) == 2
    assert "different sweep" in capsys.readouterr().err


def test_killed_sweep_resumes(tmp_path):
    # No race with the clock: the third case (nr = 800) takes seconds, the first two a
    # fraction of one, so the kill lands while the third is running.
    out = tmp_path / "killed"
    args = [sys.executable, "-m", "femhotspot.cli", "sweep", "--up", "150,300,450,600",
            "--axis", "hotspot.nr=20,20,800,20", "--zip", "--out", str(out), "--quiet"]
    proc = subprocess.Popen(args)
    deadline = time.time() + 300
    while time.time() < deadline:
        done = list(out.glob("up=*/case.json")) if out.exists() else []
        if len(done) >= 2 or proc.poll() is not None:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    finished = {p.parent.name for p in out.glob("up=*/case.json")}
    assert len(finished) == 2, finished
    for d in out.glob("up=*"):                   # every case folder is complete
        assert (d / "case.json").exists()
    r = subprocess.run(args[:-1] + ["--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)["rows"]
    assert len(rows) == 4 and all(row["status"] == "ok" for row in rows)
    assert {p.parent.name for p in out.glob("up=*/case.json")} >= finished
    assert not list(out.glob(".*.partial"))


def test_a_sweep_folder_reads_back_as_its_result(tmp_path):
    """issue 34 item 10: SweepResult.load(folder) gives the rows the sweep returned,
    without running anything; a case whose files were damaged is 'missing'."""
    from femhotspot.errors import InputError
    from femhotspot.studies.sweep import SweepResult

    base = apply_overrides(RunConfig(), ["hotspot.nr=8"])
    folder = tmp_path / "s"
    ran = sweep({"up": [200.0, 300.0]}, base, folder=folder)
    back = SweepResult.load(folder)
    assert back.rows() == ran.rows()
    # a damaged result file: that case is no longer taken as finished
    npz = next(folder.glob("*/result.npz"))
    npz.write_bytes(b"damaged")
    statuses = sorted(r["status"] for r in SweepResult.load(folder).rows())
    assert statuses == ["missing", "ok"]
    with pytest.raises(InputError, match="holds no sweep.json"):
        SweepResult.load(tmp_path)
    with pytest.raises(InputError, match="does not exist"):
        SweepResult.load(tmp_path / "nope")
