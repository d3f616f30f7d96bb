"""Piston runs from a configuration: [piston] in TOML, --config/--set, sweeps of them."""

import hashlib
import json
import math
import subprocess
import sys

import numpy as np
import pytest
import tomli_w

import femhotspot as fh
from femhotspot.config import RunConfig, apply_overrides, load_config
from femhotspot.studies.sweep import make_cases, sweep

# a short, coarse bed: the start of a 500 m/s compaction (the physics is tested in
# test_transient.py; here the plumbing must give exactly what solve_piston gives)
SHORT = ["piston.t_end=3e-7", "piston.length=1e-3", "piston.snapshots=8"]


def _summary(s):
    return {k: v for k, v in s.items() if k != "seconds"}


def _direct(up):
    return fh.solve_piston(up, 3e-7, length=1e-3, snapshots=8)


def test_piston_section_round_trips_and_steady_configs_are_unchanged():
    cfg = load_config(None, [*SHORT, "wave.up=500", "piston.ncells=300",
                             "piston.right=wall"])
    assert cfg.piston.transient and cfg.piston.ncells == 300 and cfg.wave.D is None
    assert RunConfig.from_dict(cfg.to_dict()) == cfg
    # a steady configuration writes no [piston] table: its TOML, and so every steady
    # sweep case's identity, is what it was before piston runs existed
    steady = RunConfig()
    assert "piston" not in steady.to_dict()
    case = make_cases({"up": [200.0]}, steady)[0]
    text = tomli_w.dumps(apply_overrides(steady, ["wave.up=200.0"]).to_dict())
    assert case.key == hashlib.sha256(text.encode()).hexdigest()
    with pytest.raises(fh.InputError, match="piston.ncells must be an integer"):
        load_config(None, ["piston.ncells=2.5"])
    with pytest.raises(fh.InputError, match=r"piston.t_end .* outside"):
        load_config(None, ["piston.t_end=-1"])
    with pytest.raises(fh.InputError, match="set piston.t_end"):
        fh.solve_piston_config(steady)
    with pytest.raises(fh.InputError, match="wave.up"):
        fh.solve_piston_config(load_config(None, SHORT))          # wave.D = 748.2


def test_config_run_is_the_keyword_run():
    cfg = load_config(None, [*SHORT, "wave.up=500"])
    a = fh.solve_piston_config(cfg)
    b = _direct(500.0)
    for name in ("phi", "Ps", "u", "T_bulk"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert _summary(a.summary()) == _summary(b.summary())


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "femhotspot.cli", "piston", *args],
                          cwd=cwd, capture_output=True, text=True, timeout=300)


def test_piston_command_takes_config_and_set_and_writes_its_config(tmp_path):
    r = _cli("--up", "500", "--t-end", "3e-7", "--length", "1e-3", "--snapshots", "8",
             "--quiet", "--out", "a", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    cfg = load_config(tmp_path / "a" / "config.toml")
    assert cfg.piston.t_end == 3e-7 and cfg.wave.up == 500.0
    # the written config.toml reproduces the run; flags and --set override it
    r = _cli("--config", "a/config.toml", "--quiet", "--out", "b", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    a = fh.PistonResult.load(tmp_path / "a" / "result.npz")
    b = fh.PistonResult.load(tmp_path / "b" / "result.npz")
    assert np.array_equal(a.phi, b.phi)
    r = _cli("--config", "a/config.toml", "--set", "wave.up=300", "--quiet", "--out", "c",
             cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    c = fh.PistonResult.load(tmp_path / "c" / "result.npz")
    assert np.array_equal(c.phi, _direct(300.0).phi)
    r = _cli("--up", "500", "--quiet", cwd=tmp_path)
    assert r.returncode == 2 and "--t-end" in r.stderr


def test_sweep_runs_piston_cases_serially_in_a_pool_and_on_dask(tmp_path):
    base = load_config(None, [*SHORT, "wave.up=500"])
    speeds = [300.0, 500.0]
    want = {up: _summary(_direct(up).summary()) for up in speeds}
    res = sweep({"up": speeds}, base, folder=tmp_path / "s", keep_results=True)
    for c in res.cases:
        assert _summary(res.records[c.key]["summary"]) == want[c.params["up"]]
        assert isinstance(res.results[c.key], fh.PistonResult)
        folder = tmp_path / "s" / c.folder_name
        assert load_config(folder / "config.toml") == c.config
        s = json.loads((folder / "summary.json").read_text())
        assert s["units"]["wave_speed"] == "m/s"
    res.to_csv(tmp_path / "s" / "summary.csv")
    head = (tmp_path / "s" / "summary.csv").read_text().splitlines()[0]
    assert "wave_speed [m/s]" in head and "phi_plateau [-]" in head and "D [m/s]" not in head
    again = sweep({"up": speeds}, base, folder=tmp_path / "s")
    assert all(r["reused"] for r in again.records.values())
    pool = sweep({"up": speeds}, base, executor=2)
    assert {c.params["up"]: _summary(pool.records[c.key]["summary"])
            for c in pool.cases} == want
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        d = sweep({"up": speeds}, base, executor=client.get_executor())
    assert {c.params["up"]: _summary(d.records[c.key]["summary"]) for c in d.cases} == want


def test_cli_sweep_of_piston_cases_plots_their_own_figure(tmp_path):
    from femhotspot.cli import main

    code = main(["sweep", "--up", "300,500", *[a for s in SHORT for a in ("--set", s)],
                 "--out", str(tmp_path / "sw"), "--quiet"])
    assert code == 0
    assert (tmp_path / "sw" / "sweep_piston_vs_up.png").stat().st_size > 0
    rows = (tmp_path / "sw" / "summary.csv").read_text().splitlines()
    assert len(rows) == 3 and all(",ok," in r for r in rows[1:])
    speed = float(rows[2].split(",")[rows[0].split(",").index("wave_speed [m/s]")])
    assert math.isclose(speed, _direct(500.0).summary()["wave_speed"], rel_tol=1e-9)


def test_rise_and_stop_at_ignition_settings():
    """piston.rise ramps wave.up smoothly (the ramp() of the API), piston.stop_at_ignition
    reaches solve_piston; both are left out of the TOML when unset, so earlier piston
    sweep cases keep their ids; contradictions name both settings."""
    from femhotspot.transient import ramp

    cfg = load_config(None, [*SHORT, "wave.up=500"])
    assert "rise" not in cfg.to_dict()["piston"]
    assert "stop_at_ignition" not in cfg.to_dict()["piston"]
    rc = load_config(None, [*SHORT, "wave.up=500", "piston.rise=5e-8",
                            "piston.stop_at_ignition=false"])
    assert RunConfig.from_dict(rc.to_dict()) == rc
    a = fh.solve_piston_config(rc)
    b = fh.solve_piston(ramp(500.0, 5e-8, smooth=True), 3e-7, length=1e-3, snapshots=8)
    assert np.array_equal(a.phi, b.phi) and not a.info["stopped_at_ignition"]
    with pytest.raises(fh.InputError, match="piston.rise .* outside"):
        load_config(None, ["piston.rise=-1e-7"])
    with pytest.raises(fh.InputError, match="stop_at_ignition .* true or false"):
        load_config(None, ["piston.stop_at_ignition=2"])
    both = load_config(None, [*SHORT, "piston.rise=5e-8",
                              "piston.up_table=[[0.0, 0.0], [1e-7, 500.0]]"])
    with pytest.raises(fh.InputError, match="piston.rise .* and piston.up_table"):
        fh.solve_piston_config(both)
    with pytest.raises(fh.InputError, match="needs reacting grains"):
        fh.solve_piston_config(load_config(None, [*SHORT, "wave.up=500",
                                                  "piston.stop_at_ignition=true"]))


def test_piston_toml_has_one_nr_and_refuses_the_steady_one(tmp_path):
    """issue 22 item 9: a piston configuration writes one radial grid (piston.nr), and a
    hotspot.nr set for a piston run (which it would not use) is refused, naming
    piston.nr."""
    from femhotspot.config import load_config, save_config
    from femhotspot.transient import solve_piston_config

    cfg = load_config(None, ["piston.t_end=2e-7", "wave.up=300", "piston.grain=fem",
                             "piston.nr=12"])
    save_config(cfg, tmp_path / "p.toml")
    text = (tmp_path / "p.toml").read_text()
    hot = text.split("[hotspot]")[1].split("[")[0]
    assert "nr =" not in hot and "nr = 12" in text.split("[piston]")[1]
    assert load_config(tmp_path / "p.toml") == cfg
    bad = load_config(None, ["piston.t_end=2e-7", "wave.up=300", "piston.grain=fem",
                             "hotspot.nr=30"])
    with pytest.raises(fh.InputError, match="piston.nr"):
        solve_piston_config(bad)
