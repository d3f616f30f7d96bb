"""Calibration to a piston run's run to detonation: run_distance and time_to_detonation
rows are modelled by the base configuration's piston run, the Jacobian's secant spans
the run distance's wiggle, and what cannot be run is refused before any work."""

import warnings

import pytest

import femhotspot as fh
from femhotspot.config import apply_overrides, load_config
from femhotspot.studies.calibrate import (
    PISTON_JAC_STEP,
    PISTON_TOL,
    calibrate,
    read_observations,
)
from femhotspot.transient.lagrangian import solve_piston_config

#: The prompt case of benchmarks/bench_run_distance.py (1000 m/s ramped over 20 ns into
#: 81 % TMD, Henson's kinetics in FE P1 hot spots of nr 10, products in the pores, a
#: surface burn of 100 m/s at 1 GPa) in a 1 mm bed of 130 cells (its coarsest cells,
#: 7.7 um) to 0.15 us: it detonates within the window (7323 m/s, 1.8 % below CJ: the
#: short bed reads its speed before it has settled).
PISTON = ["wave.up=1000.0", "wave.phi0=0.81", "piston.t_end=1.5e-7",
          "piston.length=1e-3", "piston.ncells=130", "piston.snapshots=61",
          "piston.grain='fem'", "piston.nr=10", "piston.rise=2e-8",
          "kinetics.preset='henson'", "piston.gas='hmx-jwl'", "piston.burn_rate=100.0"]


def test_a_burn_rate_is_recovered_from_its_run_to_detonation():
    """Synthetic data, the model's own run distance and time to detonation at a burn
    rate of 100 m/s (sigmas 2 um and 0.5 ns), fitted from 90 m/s: the rate comes back
    within 2 % (measured 0.08 % in 10 runs; 1.3 % from the run distance alone), inside
    its 95 % interval, with an error bar; the secant step and the tolerances are the piston
    rows' (module docstring of femhotspot.studies.calibrate: the run distance wiggles
    by ~0.4 % about its trend with the fronts' cell crossings, 1.9 um at most on these
    cells against a slope of 143 um per unit of ln rate, 1.3 % of the rate)."""
    true = apply_overrides(load_config(None), PISTON)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        s = solve_piston_config(true).summary()
    assert s["detonated"], s["detonation_note"]
    row = {"up": 1000.0, "run_distance": s["run_distance"], "sigma_run_distance": 2e-6,
           "time_to_detonation": s["time_to_detonation"],
           "sigma_time_to_detonation": 0.5e-9}
    start = apply_overrides(true, ["piston.burn_rate=90.0"])
    res = calibrate([row], ["piston.burn_rate"], base=start)
    best = res.best["piston.burn_rate"]
    assert best == pytest.approx(100.0, rel=0.02)
    lo, hi = res.interval95["piston.burn_rate"]
    assert lo < 100.0 < hi and res.stderr["piston.burn_rate"] > 0.0
    assert not res.undetermined and res.absolute and res.dof == 1
    assert res.info["jac_step"] == PISTON_JAC_STEP and res.info["tolerance"] == PISTON_TOL
    assert res.config.piston.burn_rate == best
    assert {r["quantity"] for r in res.residuals} == {"run_distance", "time_to_detonation"}
    assert res.nfev <= 30


def test_a_run_that_does_not_detonate_in_its_window_says_why():
    """A window too short for the run to settle fails at the first run, with the
    summary's note, before any fit."""
    short = apply_overrides(load_config(None), PISTON + [
        "piston.t_end=3e-8", "piston.length=3e-4", "piston.ncells=45"])
    with pytest.raises(fh.NumericalError, match="row 1: the piston run .* gives no "
                                                "run_distance: .*"):
        calibrate([{"up": 1000.0, "run_distance": 3e-4}], ["piston.burn_rate"], base=short)


@pytest.mark.parametrize("rows, base, fit, match", [
    ([{"up": 1000.0, "run_distance": 3e-4}], [], "compaction.sigma0",
     "observes run_distance, a piston run's outputs, and the base configuration is a "
     "steady wave: .*piston.t_end"),
    ([{"up": 1000.0, "run_distance": 3e-4}], ["piston.t_end=1e-7"], "compaction.sigma0",
     "has no gas phase, so it cannot detonate: set piston.gas"),
    ([{"up": 1000.0, "run_distance": 3e-4, "D": 7000.0}], PISTON, "piston.burn_rate",
     "mixes a piston run's run_distance with steady-wave observations \\(D\\)"),
    ([{"run_distance": 3e-4}], PISTON, "piston.burn_rate", "needs its piston speed up"),
    ([{"wave.D": 7000.0, "time_to_detonation": 7e-8}], PISTON, "piston.burn_rate",
     "not by wave.D"),
])
def test_a_piston_row_the_base_cannot_run_is_refused_before_any_run(rows, base, fit, match,
                                                                     monkeypatch):
    import femhotspot.transient.lagrangian as lag

    def no_run(*a, **k):
        raise AssertionError("a piston ran")

    monkeypatch.setattr(lag, "solve_piston_config", no_run)
    with pytest.raises(fh.InputError, match=match):
        calibrate(rows, [fit], base=apply_overrides(load_config(None), base))


@pytest.mark.parametrize("step", [0, -1e-2, 0.6, True, "0.1"])
def test_a_jacobian_step_out_of_range_is_refused(step):
    with pytest.raises(fh.InputError, match=r"jac_step = .* must be a number in \(0, 0.5\]"):
        calibrate([{"up": 200.0, "D": 1100.0}], ["compaction.sigma0"], jac_step=step)


def test_piston_columns_are_read_in_their_units(tmp_path):
    data = tmp_path / "pop.csv"
    data.write_text("up [m/s],run_distance [mm],time_to_detonation [us]\n1000,0.27,0.07\n")
    row = read_observations(data)[0]
    assert row.observed == {"run_distance": pytest.approx(2.7e-4),
                            "time_to_detonation": pytest.approx(7e-8)}
    assert row.piston and not row.quasistatic


def test_the_command_names_a_piston_row_on_a_steady_base(tmp_path, capsys):
    from femhotspot.cli import main

    data = tmp_path / "pop.csv"
    data.write_text("up [m/s],run_distance [mm],sigma_run_distance [mm]\n"
                    "1000,0.27,0.01\n")
    out = tmp_path / "cal"
    assert main(["calibrate", str(data), "--fit", "compaction.sigma0",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "piston.t_end" in err[0] and not out.exists()
