"""Calibration to measurements (issue 20 item 1): known parameters are recovered from
synthetic data, error bars cover at their nominal rate, undetermined parameters are
named, bad input is refused before any work, the command writes whole results."""

import json
import math

import numpy as np
import pytest

import femhotspot as fh
from femhotspot.config import apply_overrides, load_config
from femhotspot.material import compaction as cmp
from femhotspot.studies.calibrate import _evaluate, calibrate, read_observations

BASE = load_config(None)
KAP = {"compaction.kap": (0.02, 0.03001)}   # kap < (1 - cf)(1 - fp): see final_root


def _wave_rows(true, speeds, keys=("D", "phi_end")):
    rows = []
    for up in speeds:
        o = read_observations([{"up": up, **{k: 1.0 for k in keys}}])[0]
        m = _evaluate(apply_overrides(true, [f"wave.up={up!r}"]), o)
        rows.append({"up": up, **{k: m[k] for k in keys}})
    return rows


def test_noise_free_wave_data_recover_sigma0_and_kap():
    """End states at three piston speeds (D, phi_end) from sigma0 = 4 MPa, kap = 0.027
    give them back from the HMX start (6 MPa, 0.03) to 1e-4 relative (measured 1e-8)."""
    true = apply_overrides(BASE, ["compaction.sigma0=4e6", "compaction.kap=0.027"])
    rows = _wave_rows(true, (150.0, 300.0, 600.0))
    res = calibrate(rows, {"compaction.sigma0": None, **KAP}, base=BASE)
    assert res.best["compaction.sigma0"] == pytest.approx(4e6, rel=1e-4)
    assert res.best["compaction.kap"] == pytest.approx(0.027, rel=1e-4)
    assert not res.undetermined and res.dof == 4 and not res.absolute
    assert res.config.material.compaction.sigma0 == res.best["compaction.sigma0"]
    assert all(abs(r["weighted_residual"]) < 1e-6 for r in res.residuals)


def test_zone_lengths_recover_the_viscosity():
    """zone_length rows run the bulk ODE: muc = 150 Pa s is recovered from two speeds."""
    true = apply_overrides(BASE, ["compaction.muc=150.0"])
    rows = _wave_rows(true, (200.0, 400.0), keys=("zone_length",))
    res = calibrate(rows, ["compaction.muc"], base=BASE)
    assert res.best["compaction.muc"] == pytest.approx(150.0, rel=1e-4)


def _qs_rows(rng, sigma0, kap, noise, n=8):
    c = BASE.material.compaction
    phi = np.linspace(0.72, 0.96, n)
    beta = sigma0 * phi * cmp.h((1 - c.cf) * (phi - c.fp), kap)
    obs = beta * (1 + noise * rng.standard_normal(n))
    return [{"phi": p, "beta": b, "sigma_beta": noise * t}
            for p, b, t in zip(phi, obs, beta)]


def test_error_bars_cover_at_their_nominal_rate():
    """Quasi-static rows (beta on the loading curve) with 1 % noise and their sigma, 50
    seeds, 100 estimates: the standardized errors z = (estimate - truth) / stderr have
    unit spread (sd of a 50-sample sd ~ 0.1: asserted within 0.8-1.2), at most 2 of the
    100 lie beyond 3 (expected 0.27; P(> 2) = 0.3 %), the 1-sigma coverage is near
    68.3 % (binomial sd over 50 seeds 6.6 %: asserted within 3 sd), and chi2 / dof
    averages 1 (sd of the mean over 50 fits of 6 dof: 0.08; asserted within 0.3).
    Measured: sd 1.05 and 1.02, coverage 70 % and 68 %, one |z| = 3.3 (seed 8)."""
    zs = {"compaction.sigma0": [], "compaction.kap": []}
    chi = []
    for seed in range(50):
        rows = _qs_rows(np.random.default_rng(seed), 5e6, 0.028, 0.01)
        res = calibrate(rows, {"compaction.sigma0": None, **KAP}, base=BASE)
        assert res.absolute and res.dof == 6
        for name, true in (("compaction.sigma0", 5e6), ("compaction.kap", 0.028)):
            zs[name].append((res.best[name] - true) / res.stderr[name])
        chi.append(res.chi2 / res.dof)
    allz = np.abs(np.concatenate([np.array(z) for z in zs.values()]))
    assert np.sum(allz > 3.0) <= 2
    for name, z in zs.items():
        z = np.array(z)
        assert 0.8 < z.std() < 1.2, (name, z.std())
        assert abs(np.mean(np.abs(z) < 1.0) - 0.683) < 3 * 0.066, name
    assert abs(np.mean(chi) - 1.0) < 0.3
    # the correlation matrix is one
    assert res.correlation.shape == (2, 2) and np.allclose(np.diag(res.correlation), 1)


def test_a_parameter_the_data_do_not_see_is_named_not_given_a_bar():
    """End states do not depend on the viscosity: fitting muc to D alone reports it as
    undetermined (stderr None) instead of a meaningless error bar."""
    rows = [{"up": 300.0, "D": 1450.0}, {"up": 500.0, "D": 2100.0}]
    res = calibrate(rows, ["compaction.muc"], base=BASE)
    assert res.stderr["compaction.muc"] is None and res.correlation is None
    assert any("do not determine compaction.muc" in u for u in res.undetermined)


def test_a_fit_that_does_not_converge_is_not_a_result():
    rows = _qs_rows(np.random.default_rng(1), 5e6, 0.028, 0.01)
    with pytest.raises(fh.NumericalError, match="did not converge.*last state"):
        calibrate(rows, {"compaction.sigma0": None, **KAP}, base=BASE, max_nfev=1)


@pytest.mark.parametrize("rows, fit, match", [
    ([{"up": 300.0}], ["compaction.sigma0"], "row 1 .* has no observed quantity"),
    ([{"up": 300.0, "D": float("nan")}], ["compaction.sigma0"], "finite number"),
    ([{"up": 300.0, "D": 1400.0, "sigma_D": -1.0}], ["compaction.sigma0"], "must be > 0"),
    ([{"up": 300.0, "D": 1400.0}], ["compaction.sigm0"], "did you mean compaction.sigma0"),
    ([{"up": 300.0, "D": 1400.0}], ["nosuch.sigma0"], "no section 'nosuch'"),
    ([{"up": 300.0, "D": 1400.0}], {"compaction.sigma0": (1e7, 2e7)}, "outside its bounds"),
    ([{"D": 1400.0}], ["compaction.sigma0"], "needs its piston speed"),
    ([{"phi": 0.9, "beta": 1e6, "D": 1.0}], ["compaction.sigma0"], "separate rows"),
    ([{"up": 300.0, "D": 1400.0, "wave.nosuch": 1.0}], ["compaction.sigma0"], "nosuch"),
    ([{"up": 60.0, "zone_length": 1e-2}], ["compaction.muc"], "omega_speed"),
])
def test_bad_input_is_one_clear_error(rows, fit, match):
    with pytest.raises(fh.InputError, match=match):
        calibrate(rows, fit, base=BASE)


def test_pool_gives_the_serial_fit():
    true = apply_overrides(BASE, ["compaction.sigma0=4.5e6"])
    rows = _wave_rows(true, (200.0, 400.0), keys=("D",))
    a = calibrate(rows, ["compaction.sigma0"], base=BASE)
    b = calibrate(rows, ["compaction.sigma0"], base=BASE, executor=2)
    assert a.best == b.best and a.nfev == b.nfev


def test_calibrate_command_writes_a_configuration_that_runs(tmp_path, capsys):
    from femhotspot.cli import main

    true = apply_overrides(BASE, ["compaction.sigma0=4.5e6"])
    rows = _wave_rows(true, (200.0, 400.0, 600.0), keys=("D",))
    data = tmp_path / "waves.csv"
    data.write_text("phi0,up [m/s],D [m/s],sigma_D [m/s]\n" + "".join(
        f"0.81,{r['up']},{r['D'] * (1 + 0.002 * (-1) ** i)},{0.002 * r['D']}\n"
        for i, r in enumerate(rows)))
    out = tmp_path / "cal"
    assert main(["calibrate", str(data), "--fit", "compaction.sigma0=1e6:2e7",
                 "--out", str(out), "--quiet"]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"calibrated.toml", "calibration.json", "residuals.csv",
            "calibration.png"} <= names
    s = json.loads((out / "calibration.json").read_text())
    cfg = load_config(out / "calibrated.toml")
    assert cfg.material.compaction.sigma0 == s["best"]["compaction.sigma0"]
    assert s["absolute"] and math.isclose(s["best"]["compaction.sigma0"], 4.5e6, rel_tol=0.05)
    se = s["stderr"]["compaction.sigma0"]
    assert abs(s["best"]["compaction.sigma0"] - 4.5e6) < 3 * se
    # the calibrated configuration runs
    assert main(["run", "--config", str(out / "calibrated.toml"), "--up", "300",
                 "--set", "hotspot.model=none", "--out", str(tmp_path / "r"),
                 "--quiet"]) == 0
    # bad input: exit 2, one line, nothing written
    capsys.readouterr()
    assert main(["calibrate", str(data), "--fit", "compaction.nosuch",
                 "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nosuch" in err[0] and not (tmp_path / "bad").exists()
    # an existing folder is not clobbered
    assert main(["calibrate", str(data), "--fit", "compaction.sigma0",
                 "--out", str(out)]) == 2


def test_a_parameter_held_at_its_bound_gets_no_error_bar():
    """Data made with kap = 0.0295 fitted within kap <= 0.029: kap ends on its bound and
    is named, with no error bar; sigma0 keeps one (conditional on kap) and its 95 %
    interval, in log, brackets its value.  (The lower bound keeps kap above the rows'
    largest (1 - cf)(phi - fp) = 0.0265: below it phi = 0.96 is off the loading curve.)"""
    rows = _qs_rows(np.random.default_rng(3), 5e6, 0.0295, 0.01)
    res = calibrate(rows, {"compaction.sigma0": None, "compaction.kap": (0.027, 0.029)},
                    base=load_config(None, ["compaction.kap=0.028"]))
    assert res.best["compaction.kap"] == pytest.approx(0.029, rel=1e-9)
    assert res.stderr["compaction.kap"] is None and res.interval95["compaction.kap"] is None
    assert any("compaction.kap" in u and "upper bound" in u for u in res.undetermined)
    lo, hi = res.interval95["compaction.sigma0"]
    assert lo < res.best["compaction.sigma0"] < hi and res.stderr["compaction.sigma0"] > 0


def test_an_optimum_on_a_kink_gets_no_error_bar(monkeypatch):
    """The combined fit of examples/calibrate_thesis.py lands where the 100 m/s wave
    sits on the single-wave limit, where the zone length's slope in sigma0 jumps; linear
    error bars mean nothing there.  A model with a V at 5 MPa stands in (the machinery
    is tested, not the physics): data below its minimum put the fit on the kink, which
    is named, and no error bar is printed."""
    import femhotspot.studies.calibrate as cal

    monkeypatch.setattr(cal, "_evaluate", lambda cfg, obs: {
        "beta": abs(cfg.material.compaction.sigma0 - 5e6) + 1e6})
    rows = [{"phi": 0.8, "beta": 0.5e6, "sigma_beta": 1e5},
            {"phi": 0.9, "beta": 0.6e6, "sigma_beta": 1e5}]
    res = cal.calibrate(rows, ["compaction.sigma0"], base=load_config(
        None, ["compaction.sigma0=4.2e6"]))
    assert res.best["compaction.sigma0"] == pytest.approx(5e6, rel=1e-3)
    assert res.stderr["compaction.sigma0"] is None
    assert any("not smooth in compaction.sigma0" in u for u in res.undetermined)


def test_posterior_matches_the_error_bars_of_a_linear_model():
    """beta is proportional to sigma0, so in log sigma0 the posterior (flat prior, known
    sigmas) is exactly the Gaussian of the least-squares error bar: emcee's samples
    (1000 kept, 8 walkers, autocorrelation ~25 steps: ~40 independent draws, so the sd
    is good to ~11 % and the mean to ~0.16 sd) agree within 3 of those errors."""
    rows = _qs_rows(np.random.default_rng(4), 5e6, 0.03, 0.01, n=5)
    res = calibrate(rows, ["compaction.sigma0"], base=BASE, posterior=1000, burn=100,
                    walkers=8, seed=1)
    post = res.posterior_samples()["compaction.sigma0"]
    assert post.shape == (1000,) and res.posterior.shape == (1000, 1)
    best, se = res.best["compaction.sigma0"], res.stderr["compaction.sigma0"]
    lp = np.log(post)
    se_log = se / best
    assert abs(lp.mean() - math.log(best)) < 0.5 * se_log
    assert 0.65 < lp.std(ddof=1) / se_log < 1.35
    info = res.info["posterior"]
    assert 0.2 < info["acceptance"] < 0.9 and info["walkers"] == 8
    again = calibrate(rows, ["compaction.sigma0"], base=BASE, posterior=1000, burn=100,
                      walkers=8, seed=1)
    assert np.array_equal(again.posterior, res.posterior)       # seeded


def test_posterior_bad_arguments():
    rows = _qs_rows(np.random.default_rng(4), 5e6, 0.03, 0.01, n=5)
    with pytest.raises(fh.InputError, match="walkers"):
        calibrate(rows, ["compaction.sigma0", "compaction.kap"], base=BASE, posterior=10,
                  walkers=3)
    with pytest.raises(fh.InputError, match="posterior"):
        calibrate(rows, ["compaction.sigma0"], base=BASE, posterior=-1)


# ------------------------------------------------------------------ issue 31 item 2
def _qs_unweighted(rng, n, noise=0.02):
    c = BASE.material.compaction
    phi = np.linspace(0.72, 0.96, n)
    beta = 5e6 * phi * cmp.h((1 - c.cf) * (phi - c.fp), c.kap)
    return [{"phi": p, "beta": b} for p, b in
            zip(phi, beta * (1 + noise * rng.standard_normal(n)))]


@pytest.mark.parametrize("dof", [2, 3])
def test_intervals_without_sigmas_cover_at_95_percent(dof):
    """No sigma given: the scatter is estimated from the residuals, so the interval
    takes Student's t with n - p dof (4.30 at 2, 3.18 at 3).  150 seeds: coverage
    within 3 binomial sd (1.8 %) of 95 %; with the normal 1.96 it was 79 % at 2 dof and
    86 % at 3.  Measured 94.7 % and 95.3 %."""
    hit = 0
    for seed in range(150):
        res = calibrate(_qs_unweighted(np.random.default_rng(seed), dof + 1),
                        ["compaction.sigma0"], base=BASE)
        assert not res.absolute and res.dof == dof
        lo, hi = res.interval95["compaction.sigma0"]
        hit += lo <= 5e6 <= hi
    assert abs(hit / 150 - 0.95) < 3 * math.sqrt(0.95 * 0.05 / 150), hit / 150
    assert res.info["interval_quantile"] == pytest.approx(
        {2: 4.302652729749464, 3: 3.182446305284263}[dof], rel=1e-9)


def test_a_posterior_without_sigmas_samples_the_scatter():
    """The scatter marginalised (Jeffreys): for this near-linear model the posterior
    of log sigma0 is Student's t with n - p = 4 dof, its 95 % half-width 2.776 stderr,
    not the normal's 1.96 of a scatter held at its fitted value.  16000 samples (~900
    independent): measured 2.87, 2.73, 2.87 for seeds 1-3; asserted within 2.4-3.3."""
    rows = _qs_unweighted(np.random.default_rng(3), 5)
    res = calibrate(rows, ["compaction.sigma0"], base=BASE, posterior=16000, burn=100,
                    walkers=8, seed=1)
    assert "marginalised" in res.info["posterior"]["scatter"]
    se = res.stderr["compaction.sigma0"] / res.best["compaction.sigma0"]
    post = np.log(res.posterior_samples()["compaction.sigma0"])
    half = (np.quantile(post, 0.975) - np.quantile(post, 0.025)) / 2
    assert 2.4 < half / se < 3.3, half / se


def test_a_repeated_row_counts_once():
    """CA05/CC03: three copies of a row gave sigma0 +- 4e-5 Pa (dof 2 of nothing)."""
    rows = [{"up": 200.0, "D": 1100.0}] * 3 + [{"up": 400.0, "D": 1560.0}]
    res = calibrate(rows, ["compaction.sigma0"], base=BASE)
    assert res.dof == 1 and "rows 2 (= row 1), row 3 (= row 1)" in \
        res.info["repeated_rows"].replace("row(s)", "rows").replace(": row", ": rows")
    assert "repeat an earlier row" in repr(res)


def test_units_in_headers_are_read_or_refused(tmp_path):
    """CC07: 'D [km/s]' was read as m/s; SC13's twin for calibrate: a column twice."""
    m = tmp_path / "m.csv"
    m.write_text("phi0,up [m/s],D [m/s]\n0.81,200,1100\n0.81,400,1560\n")
    km = tmp_path / "km.csv"
    km.write_text("phi0,up [km/s],D [km/s]\n0.81,0.2,1.100\n0.81,0.4,1.560\n")
    a, b = read_observations(m), read_observations(km)
    assert [o.observed for o in a] == [o.observed for o in b]
    assert [o.controls for o in a] == [o.controls for o in b]
    bad = tmp_path / "bad.csv"
    bad.write_text("phi0,up [m/s],D [kg]\n0.81,200,1100\n")
    with pytest.raises(fh.InputError, match=r"column 'D \[kg\]': D is read in m/s"):
        read_observations(bad)
    twice = tmp_path / "twice.csv"
    twice.write_text("up,D,D\n200,1100,1200\n")
    with pytest.raises(fh.InputError, match="column 'D' appears twice"):
        read_observations(twice)
    binary = tmp_path / "b.csv"
    binary.write_bytes(b"\xff\xfe\x00up,D\n")
    with pytest.raises(fh.InputError, match="not a text CSV file"):                # CC06
        read_observations(binary)


@pytest.mark.parametrize("rows, fit, kw, match", [
    ([{"up": 200.0, "D": 1100.0}, {"up": 400.0, "D": 1560.0}], ["compaction.sigma0"],
     dict(max_nfev=0), "max_nfev = 0 must be an integer >= 1"),                   # CA33
    ([{"up": 200.0, "D": 1100.0}, {"up": 400.0, "D": 1560.0}], ["compaction.sigma0"],
     dict(posterior=4, burn=2, seed=-1), "seed = -1 must be an integer >= 0"),    # CA39
    ([{"up": 200.0, "D": 1100.0}], ["compaction.sigma0", "compaction.kap"], {},
     r"1 observed value\(s\) cannot determine 2 parameters"),                     # CA07
    ([{"up": 200.0, "D": 1100.0, "foo": 1.0}], ["compaction.sigma0"], {},
     "row 1, column 'foo' is neither an observed quantity"),                      # CA29
])
def test_bad_arguments_are_refused_before_any_run(rows, fit, kw, match, monkeypatch):
    import femhotspot.studies.calibrate as cal

    def no_run(*a, **k):
        raise AssertionError("a model ran")

    monkeypatch.setattr(cal, "_evaluate", no_run)
    with pytest.raises(fh.InputError, match=match):
        calibrate(rows, fit, base=BASE, **kw)


def test_a_chain_too_short_is_said_and_leaks_no_warning(recwarn):
    """CA17: posterior=2, burn=0 leaked numpy warnings and no note."""
    rows = _qs_rows(np.random.default_rng(4), 5e6, 0.03, 0.01, n=5)
    res = calibrate(rows, ["compaction.sigma0"], base=BASE, posterior=2, burn=0, seed=1)
    assert "too short" in res.info["posterior"]["note"]
    leaked = [str(w.message) for w in recwarn if issubclass(w.category, RuntimeWarning)]
    assert not leaked, leaked


def test_ctrl_c_in_the_sampler_prints_no_emcee_traceback(monkeypatch, capfd):
    """SG01/SG02: an interruption in the likelihood came out through emcee's wrapper,
    which prints a 60-line traceback first; now the KeyboardInterrupt alone leaves."""
    import femhotspot.studies.calibrate as cal

    real = cal._Problem.model

    def model(self, xs, tolerate=False):
        if len(xs) >= 8:                       # a walkers' step, not the fit's
            raise KeyboardInterrupt
        return real(self, xs, tolerate)

    monkeypatch.setattr(cal._Problem, "model", model)
    rows = _qs_rows(np.random.default_rng(4), 5e6, 0.03, 0.01, n=5)
    with pytest.raises(KeyboardInterrupt):
        calibrate(rows, ["compaction.sigma0"], base=BASE, posterior=40, burn=5,
                  walkers=8, seed=1)
    out, err = capfd.readouterr()
    assert "emcee" not in out + err and "Traceback" not in out + err


def test_a_warning_every_run_repeats_is_passed_on_once(monkeypatch):
    """Each run of a fit near the same state says the same thing (a piston run's range
    warning at its ZND spike): the fit passes each distinct warning on once, and one
    it has not seen before still shows; the caller's filters still apply."""
    import warnings

    import femhotspot.studies.calibrate as cal

    def model(cfg, obs):
        s0 = cfg.material.compaction.sigma0
        warnings.warn("T > 5000 K at the ZND spike", RuntimeWarning, stacklevel=2)
        if s0 > 4.5e6:
            warnings.warn("sigma0 above 4.5 MPa", UserWarning, stacklevel=2)
        return {"beta": s0 * obs.controls["phi"]}

    monkeypatch.setattr(cal, "_evaluate", model)
    rows = [{"phi": 0.8, "beta": 4e6}, {"phi": 0.9, "beta": 4.5e6}]
    base = load_config(None, ["compaction.sigma0=6e6"])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = cal.calibrate(rows, ["compaction.sigma0"], base=base)
    assert res.best["compaction.sigma0"] == pytest.approx(5e6, rel=1e-6)
    assert res.nfev > 4
    said = [(w.category, str(w.message)) for w in caught]
    assert said.count((RuntimeWarning, "T > 5000 K at the ZND spike")) == 1
    assert said.count((UserWarning, "sigma0 above 4.5 MPa")) == 1
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warnings.filterwarnings("ignore", category=RuntimeWarning)
        cal.calibrate(rows, ["compaction.sigma0"], base=base)
    assert [str(w.message) for w in caught] == ["sigma0 above 4.5 MPa"]
