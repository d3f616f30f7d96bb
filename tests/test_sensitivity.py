"""Sensitivity (issue 20 item 2): the machinery reproduces the Ishigami function's
analytic Sobol indices; an input that cannot move an output gets zero indices; Morris
and Monte Carlo give what they must on functions whose answer is known; bad input is
one clear error before any run."""

import json
import math
import os
import sys

import numpy as np
import pytest

import femhotspot as fh
from femhotspot.config import apply_overrides, load_config
from femhotspot.studies.sensitivity import sensitivity

pytest.importorskip("SALib")


def _ishigami(p, a=7.0, b=0.1):
    x1, x2, x3 = p["x1"], p["x2"], p["x3"]
    return {"y": math.sin(x1) + a * math.sin(x2) ** 2 + b * x3 ** 4 * math.sin(x1)}


#: Ishigami (a = 7, b = 0.1): V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2
_A, _B = 7.0, 0.1
_V = _A ** 2 / 8 + _B * math.pi ** 4 / 5 + _B ** 2 * math.pi ** 8 / 18 + 0.5
_V1 = 0.5 * (1 + _B * math.pi ** 4 / 5) ** 2
_V2 = _A ** 2 / 8
_V13 = _B ** 2 * math.pi ** 8 * (1 / 18 - 1 / 50)
ISHIGAMI = {"S1": {"x1": _V1 / _V, "x2": _V2 / _V, "x3": 0.0},
            "ST": {"x1": (_V1 + _V13) / _V, "x2": _V2 / _V, "x3": _V13 / _V}}


def test_ishigami_indices_through_the_same_machinery():
    """n = 1024 (5120 runs): every S1 and ST within its own 95 % interval of the
    analytic value (0.314, 0.442, 0; 0.558, 0.442, 0.244)."""
    dists = {k: ("uniform", -math.pi, math.pi) for k in ("x1", "x2", "x3")}
    r = sensitivity(distributions=dists, outputs=["y"], n=1024, model=_ishigami)
    assert r.X.shape == (1024 * 5, 3)
    for key in ("S1", "ST"):
        for name, want in ISHIGAMI[key].items():
            got, conf = r.indices["y"][key][name], r.indices["y"][f"{key}_conf"][name]
            assert abs(got - want) <= conf, (key, name, got, want, conf)
    assert abs(ISHIGAMI["S1"]["x1"] - 0.3139) < 1e-3     # the closed form itself


def test_morris_and_monte_carlo_on_known_functions():
    """y = 3 a + 0 b: Morris' mu* of a is 3 x its range [-1, 1] in SALib's normalised
    step, that of b is 0; Monte Carlo's rank correlation is 1 for a, ~0 for b."""
    lin = lambda p: {"y": 3.0 * p["a"]}  # noqa: E731
    dists = {"a": ("uniform", -1.0, 1.0), "b": ("uniform", 0.0, 5.0)}
    m = sensitivity(distributions=dists, outputs="y", n=20, method="morris", model=lin)
    assert m.indices["y"]["mu_star"]["a"] == pytest.approx(6.0, rel=1e-9)
    assert m.indices["y"]["mu_star"]["b"] == 0.0
    mc = sensitivity(distributions=dists, outputs="y", n=400, method="mc", model=lin)
    assert mc.indices["y"]["spearman"]["a"] == pytest.approx(1.0)
    assert abs(mc.indices["y"]["spearman"]["b"]) < 3 / math.sqrt(400)
    assert mc.stats["y"]["q025"] < 0 < mc.stats["y"]["q975"]


def test_grain_conductivity_cannot_move_the_bulk_zone_length(tmp_path):
    """The bulk does not see the grain: grain.k's indices on the zone length are 0
    (exactly: the runs differ only in k, to the bit), muc's are not; every run is a
    sweep case, resumable in its folder; the result saves its files."""
    base = load_config(None, ["wave.up=300.0", "hotspot.model=none"])
    dists = {"grain.k": ("uniform", 0.2, 0.8),
             "compaction.muc": ("lognormal", 100.0, 0.3)}
    r = sensitivity(base, dists, "zone_length", n=8, folder=tmp_path / "s")
    ind = r.indices["zone_length"]
    assert ind["S1"]["grain.k"] == 0.0 and ind["ST"]["grain.k"] == 0.0
    assert ind["ST"]["compaction.muc"] > 0.5
    assert np.all(r.X[:, 1] > 0)                       # lognormal: positive
    again = sensitivity(base, dists, "zone_length", n=8, folder=tmp_path / "s")
    assert np.array_equal(again.Y["zone_length"], r.Y["zone_length"])
    names = r.save(tmp_path)
    assert (tmp_path / "sensitivity.png").stat().st_size > 5000 and "samples.csv" in names


@pytest.mark.parametrize("kw, match", [
    (dict(distributions={"x": ("beta", 0, 1)}), "not one of"),
    (dict(distributions={"x": ("uniform", 1, 0)}), "lo < hi"),
    (dict(distributions={"x": ("lognormal", -1, 0.2)}), "median > 0"),
    (dict(distributions={"x": "uniform:1"}), "KIND:A:B"),
    (dict(distributions={"x": ("uniform", 0, 1)}, n=100), "power of 2"),
    (dict(distributions={"x": ("normal", 0, 1)}, method="morris"), "uniform"),
    (dict(distributions={"x": ("uniform", 0, 1)}, method="fast"), "one of"),
    (dict(distributions={}), "at least one parameter"),
])
def test_bad_input_is_one_clear_error(kw, match):
    with pytest.raises(fh.InputError, match=match):
        sensitivity(outputs="y", model=lambda p: {"y": 1.0}, **kw)


def test_bad_names_fail_before_any_run():
    base = load_config(None, ["wave.up=300.0", "hotspot.model=none"])
    with pytest.raises(fh.InputError, match="nosuch"):
        sensitivity(base, {"compaction.nosuch": ("uniform", 0, 1)}, "D", n=2)
    with pytest.raises(fh.InputError, match="not a summary key"):
        sensitivity(base, {"compaction.muc": ("uniform", 90, 110)}, "Tpeak", n=2)


def test_a_rerun_gives_the_same_confidence_intervals():
    """The bootstrap is seeded (SALib seeds it only for a non-zero seed; the default
    seed is 0): two runs of the same study agree to the bit, intervals included."""
    f = lambda p: {"y": p["a"] + 0.3 * p["b"] ** 2}  # noqa: E731
    d = {"a": ("uniform", 0, 1), "b": ("normal", 0, 1)}
    one, two = (sensitivity(distributions=d, outputs="y", n=64, model=f) for _ in range(2))
    assert one.indices == two.indices
    assert one.indices["y"]["ST_conf"]["a"] > 0


def test_failed_runs_stop_sobol_and_say_how_many():
    f = lambda p: {"y": math.nan if p["x"] > 0.9 else p["x"]}  # noqa: E731
    with pytest.raises(fh.NumericalError, match="runs have no y"):
        sensitivity(distributions={"x": ("uniform", 0, 1)}, outputs="y", n=64, model=f)


def test_sensitivity_command(tmp_path, capsys):
    from femhotspot.cli import main

    out = tmp_path / "sa"
    assert main(["sensitivity", "--param", "compaction.muc=uniform:80:120",
                 "--output", "zone_length", "--n", "4", "--set", "wave.up=400",
                 "--set", "hotspot.model=none", "--out", str(out), "--quiet"]) == 0
    assert {"sensitivity.json", "samples.csv", "sensitivity.png"} <= {
        p.name for p in out.iterdir()}
    assert main(["sensitivity", "--param", "compaction.muc=gauss:1:2", "--out",
                 str(tmp_path / "bad")]) == 2
    assert "not one of" in capsys.readouterr().err and not (tmp_path / "bad").exists()


def test_critical_piston_speed_as_an_output():
    """issue 20 item 2: up_threshold is each sample's ignition threshold, the very number
    ignition_threshold gives for that sample's configuration."""
    from femhotspot.studies.threshold import ignition_threshold

    base = load_config(None, ["hotspot.model=fem", "hotspot.nr=8", "kinetics.preset=henson",
                              "wave.mut=9.4e-12", "wave.up=120", "grain.R0=25e-6"])
    opts = {"up_lo": 100.0, "up_hi": 130.0, "rtol": 0.05}      # single waves: cheap
    res = sensitivity(base, {"compaction.muc": ("uniform", 80.0, 120.0)},
                      ["up_threshold", "D"], n=2, method="mc", seed=3, threshold=opts)
    thr = res.Y["up_threshold"]
    assert np.all(np.isfinite(thr)) and res.failed == []
    # the first sample's threshold, searched again directly
    cfg = apply_overrides(base, [f"compaction.muc={float(res.X[0, 0])!r}"])
    assert thr[0] == ignition_threshold(cfg, grid_check=False, **opts).up_threshold
    assert np.all(np.isfinite(res.Y["D"]))
    inert = load_config(None, ["hotspot.model=fem"])
    with pytest.raises(fh.InputError, match="reacting kinetics"):
        sensitivity(inert, {"compaction.muc": ("uniform", 80.0, 120.0)}, "up_threshold",
                    n=2, method="mc")


def _posterior_rows():
    from femhotspot.material import compaction as cmp

    c = load_config(None).material.compaction
    phi = np.linspace(0.72, 0.96, 5)
    beta = 5e6 * phi * cmp.h((1 - c.cf) * (phi - c.fp), 0.03)
    return [{"phi": p, "beta": b * (1 + 0.01 * e), "sigma_beta": 0.01 * b}
            for p, b, e in zip(phi, beta, np.random.default_rng(2).standard_normal(5))]


def test_posterior_samples_are_the_inputs(tmp_path):
    """samples= runs the model at (a seeded draw of) the calibration's posterior rows, each
    with independent draws of the other distributions; a posterior.csv works the same;
    Sobol is refused (dependent inputs)."""
    from femhotspot.studies.calibrate import calibrate

    cal = calibrate(_posterior_rows(), ["compaction.sigma0"], posterior=200, burn=50,
                    walkers=8)
    post = cal.posterior_samples()["compaction.sigma0"]
    res = sensitivity(None, {"grain.k": ("uniform", 0.3, 0.7)}, "y", n=50, method="mc",
                      samples=cal, model=lambda p: {"y": p["compaction.sigma0"]})
    assert res.names == ["compaction.sigma0", "grain.k"]
    assert set(res.X[:, 0]) <= set(post) and res.X.shape == (50, 2)
    np.testing.assert_array_equal(res.Y["y"], res.X[:, 0])
    assert res.indices["y"]["spearman"]["compaction.sigma0"] == pytest.approx(1.0, abs=1e-12)
    cal.save(tmp_path)
    csv = sensitivity(None, {"grain.k": ("uniform", 0.3, 0.7)}, "y", n=50, method="mc",
                      samples=tmp_path / "posterior.csv",
                      model=lambda p: {"y": p["compaction.sigma0"]})
    np.testing.assert_array_equal(csv.X, res.X)
    with pytest.raises(fh.InputError, match="method 'mc'"):
        sensitivity(None, {}, "y", n=8, method="sobol", samples=cal,
                    model=lambda p: {"y": 1.0})
    with pytest.raises(fh.InputError, match="only 200 samples"):
        sensitivity(None, {}, "y", n=500, method="mc", samples=cal,
                    model=lambda p: {"y": 1.0})
    with pytest.raises(fh.InputError, match="different lengths"):
        sensitivity(None, {}, "y", n=2, method="mc", model=lambda p: {"y": 1.0},
                    samples={"a.b": [1.0, 2.0], "c.d": [1.0, 2.0, 3.0]})


def test_cli_posterior_then_sensitivity_on_it(tmp_path):
    """femhotspot calibrate --posterior N writes posterior.csv; femhotspot sensitivity
    --samples takes it (end states at each posterior sigma0)."""
    import csv
    import subprocess
    import sys

    data = tmp_path / "qs.csv"
    with data.open("w", newline="") as fh_:
        w = csv.writer(fh_)
        w.writerow(["phi", "beta", "sigma_beta"])
        for r in _posterior_rows():
            w.writerow([r["phi"], r["beta"], r["sigma_beta"]])
    run = [sys.executable, "-m", "femhotspot.cli"]
    p = subprocess.run(run + ["calibrate", str(data), "--fit", "compaction.sigma0",
                              "--posterior", "64", "--burn", "30", "--walkers", "8",
                              "--quiet", "--out", str(tmp_path / "cal")],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    head = (tmp_path / "cal" / "posterior.csv").read_text().splitlines()
    assert head[0] == "compaction.sigma0" and len(head) == 65
    p = subprocess.run(run + ["sensitivity", "--samples", str(tmp_path / "cal" /
                                                             "posterior.csv"),
                              "--method", "mc", "--n", "4", "--output", "D", "--set",
                              "wave.up=300", "--quiet", "--out", str(tmp_path / "sa")],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    out = json.loads((tmp_path / "sa" / "sensitivity.json").read_text())
    assert out["names"] == ["compaction.sigma0"]


def test_sensitivity_on_a_scheduler_in_its_own_process(tmp_path):
    """--scheduler: the study on a Dask scheduler and worker started as separate
    processes on loopback (as a remote cluster is) gives the in-process indices to the
    bit; bounded in time."""
    pytest.importorskip("distributed")
    import socket
    import subprocess

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    addr = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    quiet = dict(cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
                 stderr=subprocess.DEVNULL)
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                               "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], **quiet)]
    procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker",
                                   addr, "--nworkers", "1", "--nthreads", "1",
                                   "--no-dashboard", "--host", "127.0.0.1"], **quiet))
    args = ["sensitivity", "--param", "compaction.muc=uniform:80:120", "--param",
            "compaction.sigma0=uniform:3e6:8e6", "--output", "zone_length,D", "--n", "4",
            "--set", "wave.up=400", "--set", "hotspot.model=none", "--quiet"]
    try:
        runs = {}
        for name, extra in (("local", []), ("remote", ["--scheduler", addr])):
            p = subprocess.run([sys.executable, "-m", "femhotspot.cli", *args, *extra,
                                "--out", str(tmp_path / name)], cwd=tmp_path,
                               capture_output=True, text=True, timeout=180)
            assert p.returncode == 0, p.stderr
            runs[name] = json.loads((tmp_path / name / "sensitivity.json").read_text())
        assert runs["remote"]["indices"] == runs["local"]["indices"]
        assert runs["local"]["indices"]["D"]["ST"]["compaction.sigma0"] > 0.5
    finally:
        for proc in reversed(procs):
            proc.kill()
            proc.wait(timeout=30)


# ------------------------------------------------------------------ issue 31 item 5
_U = {"x1": ("uniform", 0.0, 1.0), "x2": ("uniform", 0.0, 1.0)}


@pytest.mark.parametrize("kw, match", [
    (dict(seed=-1), r"seed = -1 must be an integer >= 0"),                            # SE25
    (dict(model=lambda p: [1.0]), r"returned list \[1.0\] at the sample"),           # SE18
    (dict(model=lambda p: 1 / 0), r"model raised ZeroDivisionError: division by zero "
                                  r"at the sample \{'x1'"),                           # SE17
    (dict(outputs="nope"), r"returned no output 'nope' at any sample \(it returns 'y'\)"),
])
def test_a_user_model_is_checked(kw, match):
    args = dict(distributions=_U, outputs="y", n=8, model=lambda p: {"y": p["x1"]})
    args.update(kw)
    with pytest.raises(fh.InputError, match=match):
        sensitivity(**args)


def test_an_unknown_solver_output_is_refused_before_any_run(monkeypatch):
    """SE13: refused after the whole sweep (41 s for 4 runs) before."""
    import femhotspot.studies.sweep as sw

    monkeypatch.setattr(sw, "sweep", lambda *a, **k: pytest.fail("the sweep ran"))
    base = apply_overrides(load_config(None), ["wave.up=300", "hotspot.model=none"])
    with pytest.raises(fh.InputError, match=r"output 'T_peek' .*did you mean 'T_peak'"):
        sensitivity(base, {"compaction.sigma0": ("uniform", 5e6, 7e6)}, outputs="T_peek",
                    method="mc", n=4)


def test_a_samples_file_with_a_repeated_column_is_refused(tmp_path):
    """SC13: the two columns were merged into 40 'joint samples'."""
    f = tmp_path / "s.csv"
    f.write_text("compaction.sigma0,compaction.sigma0\n" + "\n".join(
        f"{6e6 + i},{12e6 + i}" for i in range(20)) + "\n")
    with pytest.raises(fh.InputError, match="'compaction.sigma0' appears 2 times"):
        sensitivity(samples=str(f), distributions={}, outputs="y", method="mc", n=4,
                    model=lambda p: {"y": 1.0})


def test_sobol_says_when_n_is_too_small():
    """issue 34 item 12: S1 > ST (impossible for the exact indices) gave no hint.  The
    Ishigami function at n = 4 (seed 2: S1 of x2 1.1 against ST 0.44) gets a note; at
    n = 1024 none."""
    dists = {k: ("uniform", -math.pi, math.pi) for k in ("x1", "x2", "x3")}
    small = sensitivity(distributions=dists, outputs=["y"], n=4, model=_ishigami, seed=2)
    assert small.notes and "n = 4 is too small" in small.notes[0]
    assert "note: " in repr(small) and small.summary()["notes"] == small.notes
    big = sensitivity(distributions=dists, outputs=["y"], n=1024, model=_ishigami)
    assert big.notes == []
