"""Two-wave end states (issue 11): a viscoelastic precursor and a slower plastic wave."""

import math

import numpy as np
import pytest

import femhotspot as fh
from femhotspot import compaction as cmp

S, C = fh.HMX.solid, fh.HMX.compaction
RHO0 = 0.81 * S.rhos0


def fluxes(rho, u, P, e, D):
    """Mass, momentum and energy fluxes through a wave of speed D (its own frame)."""
    v = u - D
    return np.array([rho * v, P + rho * v * v, rho * v * (e + P / rho + 0.5 * v * v)])


@pytest.mark.parametrize("up", [20.0, 60.0, 90.0])
def test_both_waves_satisfy_their_jump_conditions(up):
    es = fh.end_state(up=up)
    assert es.regime == "two-wave" and math.isclose(es.up, up, rel_tol=1e-9)
    pre, pla = es.precursor, es.plastic
    assert pla.D < pre.D                                   # the plastic wave is slower
    assert math.isclose(pre.D, fh.minimum_wave_speed(0.81), rel_tol=1e-12)
    # the precursor: ambient -> yield state
    ahead = fluxes(RHO0, 0.0, 0.0, 0.0, pre.D)
    mid = fluxes(pre.phi * pre.rhos, pre.u, pre.P, pre.e, pre.D)
    assert np.allclose(mid, ahead, rtol=1e-9, atol=1e-9 * abs(ahead[1]))
    assert pre.phit == 0.81 and math.isclose(pre.phi, cmp.yield_fraction(0.81, C))
    # the plastic wave: yield state -> final state, closed by Ps = beta, phit = f(phi)
    a = fluxes(pre.phi * pre.rhos, pre.u, pre.P, pre.e, pla.D)
    b = fluxes(pla.phi * pla.rhos, pla.u, pla.P, pla.e, pla.D)
    assert np.allclose(a, b, rtol=1e-10, atol=1e-10 * abs(a[1]))
    beta = float(cmp.beta(pla.rhos, pla.phi, pla.phi - pla.phit, C, S.rhos0))
    assert math.isclose(pla.Ps, beta, rel_tol=1e-9)
    assert math.isclose(pla.phit, float(cmp.f(pla.phi, C)), rel_tol=1e-14)
    # and the EOS: energy and temperature of the final state agree
    B = float(cmp.B(pla.phi - pla.phit, C, S.rhos0))
    assert math.isclose(float(S.energy(pla.rhos, pla.T_bulk)) + B, pla.e, rel_tol=1e-10)


def test_two_waves_merge_into_the_single_wave_at_the_limit():
    upmin = fh.single_wave_limit(0.81)
    near = fh.end_state(up=upmin * (1 - 1e-7))
    single = fh.end_state(up=upmin * (1 + 1e-7))
    assert near.regime == "two-wave" and single.regime == "single"
    assert abs(near.plastic.D - single.D) < 1e-3
    assert abs(near.phi - single.phi) < 1e-6
    # and at the yield speed the plastic wave vanishes
    uy = fh.yield_state(0.81).u
    low = fh.end_state(up=uy * (1 + 1e-6))
    assert abs(low.phi - low.precursor.phi) < 1e-4


def test_regimes_follow_the_piston_speed():
    uy = fh.yield_state(0.81).u
    assert 14.3 < uy < 14.5                               # TRANSIENT.md: ~14.4 m/s
    assert fh.end_state(up=10.0).regime == "elastic"
    assert fh.end_state(up=50.0).regime == "two-wave"
    assert fh.end_state(up=200.0).regime == "single"
    speeds = [fh.end_state(up=u).D for u in (20.0, 40.0, 60.0, 80.0, 100.0)]
    assert all(a < b for a, b in zip(speeds, speeds[1:]))   # faster piston, faster wave


def test_steady_solver_needs_a_relaxation_time_for_two_waves_and_says_why():
    with pytest.raises(fh.InputError, match=r"two-wave regime.*106\.07.*omega_speed.*mut"):
        fh.solve_wave(up=60.0)
    with pytest.raises(fh.InputError, match="outside the two-wave regime"):
        fh.two_wave_state(up=200.0)
    with pytest.raises(fh.InputError, match="mut.*omega.*one way"):
        fh.solve_wave(up=60.0, omega=1e4, mut=1e-9)
    with pytest.raises(fh.InputError, match="mut.*omega.*one way"):
        fh.solve_wave(up=60.0, omega_speed=748.0, mut=1e-9)
    with pytest.raises(fh.InputError, match="omega_speed"):
        fh.solve_wave(up=60.0, omega_speed=-1.0)


def test_plastic_jump_agrees_with_the_si_jump_density():
    """plastic_wave solves the jump from the yield state on the nondimensional energy
    line with the yield state's constants; jump_density solves it in SI."""
    from femhotspot.steady.rayleigh import jump_density

    pre, pla = fh.two_wave_state(up=60.0)
    rho1, v1 = pre.phi * pre.rhos, pre.u - pla.D
    m = rho1 * v1
    B = float(cmp.B(pla.phi - pla.phit, C, S.rhos0))
    r = jump_density(pla.phi, B, m, pre.P + m * v1, pre.e + pre.P / rho1 + 0.5 * v1 * v1, S)
    assert math.isclose(r, pla.rhos, rel_tol=1e-12)


# ------------------------------------------------- the steady two-wave structure
DMIN = 748.17


@pytest.fixture(scope="module")
def wave60():
    return fh.solve_wave(up=60.0, omega_speed=DMIN, grain="fem", nr=50)


@pytest.mark.xdist_group("test_two_wave.wave60")  # its module fixture, once
def test_two_wave_structure_holds_both_waves(wave60):
    r, es = wave60, fh.end_state(up=60.0)
    s = r.summary()
    assert r.regime == "two-wave" and s["regime"] == "two-wave"
    assert math.isclose(s["D"], es.plastic.D, rel_tol=1e-12)
    assert math.isclose(s["D_precursor"], fh.minimum_wave_speed(0.81), rel_tol=1e-12)
    assert math.isclose(s["phi_yield"], es.precursor.phi, rel_tol=1e-12)
    assert math.isclose(s["phi_end"], es.phi, rel_tol=1e-6)
    assert s["up"] == 60.0 and math.isclose(r.u[-1], 60.0, rel_tol=1e-6)
    # the precursor: phit frozen, phi from phi0 to phi_y; the plastic wave beyond it
    j = int(np.argmin(np.abs(r.xi - r.xi_yield)))
    assert np.all(r.phit[: j + 1] == 0.81)
    assert abs(r.phi[j] - es.precursor.phi) < 1e-6 * (es.precursor.phi - 0.81)
    assert np.all(r.phit[j + 2:] > 0.81) and np.all(np.diff(r.phi) >= -1e-12)
    # lengths: each from its own reference point, both positive and the plastic one is
    # the headline zone; the plastic wave's reference lies behind the junction
    assert 0 < s["precursor_length"] < -r.xi_yield
    assert s["zone_length"] > 0 and r.xi_reference < r.xi_yield
    # units of every key
    from femhotspot.steady.result import SUMMARY_UNITS

    assert {"D_precursor", "phi_yield", "precursor_length", "plateau_spread",
            "mut", "regime"} <= set(s) and all(k in SUMMARY_UNITS for k in s)


@pytest.mark.xdist_group("test_two_wave.wave60")  # its module fixture, once
def test_two_wave_structure_conserves_the_three_fluxes_through_each_wave(wave60):
    """Mass, momentum and energy fluxes are constant through each wave in its own frame,
    to the energy line's round-off (the state is algebraic in phi, phit)."""
    r = wave60
    pre, pla = fh.two_wave_state(up=60.0)
    # e = es + B from the EOS at (rhos, T_bulk)
    e = S.energy(r.rhos, r.T_bulk) + r.B
    rho = r.phi * r.rhos
    j = int(np.argmin(np.abs(r.xi - r.xi_yield)))
    for sl, D, ahead in ((slice(0, j + 1), pre.D, fluxes(RHO0, 0.0, 0.0, 0.0, pre.D)),
                         (slice(j + 1, None), pla.D,
                          fluxes(pre.phi * pre.rhos, pre.u, pre.P, pre.e, pla.D))):
        f = fluxes(rho[sl], r.u[sl], r.P[sl], e[sl], D)
        # the energy flux relative to mass flux x D^2 (it is ~0 from the ambient bed)
        scale = np.array([abs(ahead[0]), abs(ahead[1]), abs(ahead[0]) * D * D])
        dev = np.abs(f - ahead[:, None]) / scale[:, None]
        assert dev.max() < 1e-9, (D, dev.max(axis=1))


@pytest.mark.xdist_group("test_two_wave.wave60")  # its module fixture, once
def test_two_wave_grain_ledger_and_plateau_spread(wave60):
    r = wave60
    s = r.summary()
    assert s["energy_error_max"] < 1e-10
    # the precursor heats the contacts a little (compression and the viscous part of
    # compaction; no plastic work): a few kelvin, well below the plastic wave's heating
    assert 0.0 < s["plateau_spread"] < 0.05 * (s["T_peak"] - 300.0)
    i = int(np.argmax(r.march_T_max))
    assert r.march_xi[i] < r.xi_yield       # the peak comes in the plastic wave


@pytest.mark.xdist_group("test_two_wave.wave60")  # its module fixture, once
def test_two_wave_composite_closes_its_thermal_ledger(wave60):
    """issue 31 item 3: E_c + E_p = Cv (T_bulk - T_head) along precursor and plastic
    wave, as along one wave (tests/test_bulk.py: 1e-8 of the rise), the junction's jump
    counted (it fell 2.48 J/kg short; measured now 8.8e-7 J/kg of 3707)."""
    Cv = fh.HMX.solid.Cv
    dE = Cv * (wave60.T_bulk - wave60.T_bulk[0])
    err = np.abs(wave60.E_compaction + wave60.E_compression - dE)
    assert np.max(err) <= 1e-8 * dE[-1], np.max(err)
    jump = wave60.info["junction_heat"]
    assert 0.0 < abs(jump) < 1e-3 * dE[-1]       # a few mK of the rise, not physics


def test_two_wave_mut_and_omega_speed_are_the_same_relaxation():
    from femhotspot.material.scaling import relaxation_time

    a = fh.solve_wave(up=60.0, omega_speed=DMIN)
    b = fh.solve_wave(up=60.0, mut=relaxation_time(1e4, DMIN, fh.HMX))
    assert math.isclose(a.omega, b.omega, rel_tol=1e-12)
    assert math.isclose(a.mut, b.mut, rel_tol=1e-12)
    assert math.isclose(a.zone_length, b.zone_length, rel_tol=1e-9)
    # Omega of the plastic wave is Omega at D_min scaled by (D_min / D2)^2
    assert math.isclose(a.omega, 1e4 * (DMIN / a.D) ** 2, rel_tol=1e-12)


def test_two_wave_structure_merges_into_the_single_wave_at_the_limit():
    """Just below up_min the plastic wave is nearly D_min and starts from the yield
    state; just above it the single wave passes through the yield point.  With Omega
    referred to D_min both describe the same compaction: the hot spot and the end
    state agree (the remaining difference is the 0.1 m/s between the two pistons)."""
    upmin = fh.single_wave_limit(0.81)
    two = fh.solve_wave(up=upmin - 0.05, omega_speed=DMIN, grain="fem", nr=50)
    one = fh.solve_wave(up=upmin + 0.05, grain="fem", nr=50)
    assert two.regime == "two-wave" and one.regime == "single"
    assert abs(two.summary()["T_peak"] / one.summary()["T_peak"] - 1) < 2e-3
    assert abs(two.phi[-1] - one.phi[-1]) < 1e-3


@pytest.mark.xdist_group("test_two_wave.wave60")  # its module fixture, once
def test_plastic_phase_never_carries_phit_past_f_phi(wave60):
    """The plastic system relaxes phit without the max(., 0) of the yield switch
    (femhotspot.steady.bulk): on every accepted state phit <= f(phi)."""
    r = wave60
    drive = cmp.f(r.phi, C) - r.phit
    j = int(np.argmin(np.abs(r.xi - r.xi_yield)))
    assert drive[j + 1:].min() > -1e-12


def test_elastic_regime_is_solved_and_says_what_heats_it():
    r = fh.solve_wave(up=10.0, grain="fem", nr=30)
    assert r.regime == "elastic" and np.all(r.phit == 0.81)
    assert "no plastic work" in r.info["heating"]
    assert math.isclose(r.u[-1], 10.0, rel_tol=1e-5)
    assert r.summary()["T_peak"] < 310.0


@pytest.mark.xdist_group("test_two_wave.wave60")  # its module fixture, once
def test_two_wave_result_round_trips(wave60, tmp_path):
    p = tmp_path / "r.npz"
    wave60.save(p)
    back = fh.WaveResult.load(p)
    assert back.regime == "two-wave" and back.D_precursor == wave60.D_precursor
    assert back.summary() == wave60.summary()


def test_two_wave_run_from_the_command_line_shows_both_waves(tmp_path, capsys):
    """femhotspot run --up 60 --omega-speed ...: the summary names both waves, the
    figures mark the yield state, and bulk.vtu tells the waves apart (point array
    "wave") and says where the yield state is (field data), read back with VTK."""
    import json

    from femhotspot.cli import main

    out = tmp_path / "slow"
    assert main(["run", "--up", "60", "--omega-speed", str(DMIN), "--set",
                 "hotspot.nr=30", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "two waves" in text and "precursor D = 748.17" in text and "yield state" in text
    s = json.loads((out / "summary.json").read_text())["summary"]
    assert s["regime"] == "two-wave" and s["D_precursor"] > s["D"]
    cfg = (out / "config.toml").read_text()
    assert "omega_speed = 748.17" in cfg          # the rerun needs it
    assert main(["run", "--config", str(out / "config.toml"), "--out",
                 str(tmp_path / "again"), "--no-figures", "--quiet"]) == 0
    vtk = pytest.importorskip("vtk")
    rd = vtk.vtkXMLUnstructuredGridReader()
    rd.SetFileName(str(out / "bulk.vtu"))
    rd.Update()
    g = rd.GetOutput()
    fd = g.GetFieldData()
    assert fd.GetArray("xi_yield").GetValue(0) == pytest.approx(
        fh.WaveResult.load(out / "result.npz").xi_yield, rel=1e-15)
    wave = g.GetPointData().GetArray("wave")
    vals = np.array([wave.GetValue(i) for i in range(wave.GetNumberOfTuples())])
    assert vals[0] == 0.0 and vals[-1] == 1.0 and np.all(np.diff(vals) >= 0)
    # a contradictory relaxation time: one line, exit 2, nothing written
    bad = tmp_path / "bad"
    assert main(["run", "--up", "60", "--mut", "1e-9", "--omega-speed", "700",
                 "--out", str(bad)]) == 2
    assert "one way" in capsys.readouterr().err and not bad.exists()
    assert main(["run", "--up", "60", "--out", str(bad)]) == 2
    assert "omega_speed" in capsys.readouterr().err and not bad.exists()


def test_plastic_structure_does_not_depend_on_its_head_perturbation():
    """Measured from its reference point the plastic wave is the same whatever kick
    started it from the yield state (it leaves along the unstable direction)."""
    a = fh.solve_wave(up=60.0, omega_speed=DMIN)
    b = fh.solve_wave(up=60.0, omega_speed=DMIN,
                      bulk=fh.BulkNumerics(head_perturbation=1e-6))
    assert b.info["plastic_head_perturbation"] < 0.1 * a.info["plastic_head_perturbation"]
    assert math.isclose(a.zone_length, b.zone_length, rel_tol=1e-5)


def test_threshold_of_a_100um_bed_lies_in_the_two_wave_regime():
    """issue 19 item 3: 100 um grains (Henson) had no threshold ("below the steady
    range": the slowest single wave ignites).  Through the two-wave structure the
    search finds one below the single-wave limit, on a grain grid checked against one
    twice as fine (coarse grids and a wide rtol keep this test short; the converged
    number at nr 64 is in docs/validation.md)."""
    from femhotspot.config import load_config
    from femhotspot.studies.threshold import ignition_threshold

    base = load_config(None, ["kinetics.preset=henson", "hotspot.model=fem",
                              "hotspot.nr=8", "grain.R0=100e-6"])
    res = ignition_threshold(base, rtol=0.04, up_hi=300.0, executor=2, max_nr=16,
                             grid_rtol=0.04)
    upmin = fh.single_wave_limit(0.81)
    assert res.up_threshold is not None and not res.below_steady_range
    assert fh.yield_state(0.81).u < res.up_lo < res.up_hi < upmin
    assert res.regime == "two-wave" and res.nr == 16 and len(res.grids) == 2
    assert res.converged is not None
    assert math.isclose(res.mut, 1e2 / (1900.0 * DMIN ** 2 * 1e4), rel_tol=1e-3)
    flags = [p["ignited"] for p in sorted((p for p in res.probes if p["nr"] == 16),
                                          key=lambda p: p["up"])]
    assert flags == sorted(flags), "ignition not monotone in up"
    assert all(p["regime"] == "two-wave" for p in res.probes if p["up"] < upmin)


# --------------------------------------------- the steady structure vs the transient
@pytest.fixture(scope="module")
def piston60():
    """60 m/s for 40 us into a 32 mm bed, FE P1 nr 20 in every cell, Omega referred to
    D_min (the same mut as the steady wave).  1100 cells (2.4 per compaction length)
    give the speeds, states and grain peaks of 2275 and 4549 cells to 4 digits
    (docs/validation.md) in 20 s."""
    from femhotspot.transient import solve_piston

    return solve_piston(60.0, t_end=4e-5, omega_speed=DMIN, length=3.2e-2, ncells=1100,
                        grain="fem", nr=20)


@pytest.mark.xdist_group("test_two_wave.piston60")  # its module fixture, once
def test_steady_two_wave_structure_matches_the_transient_piston(piston60):
    """issue 19 item 2: behind a constant 60 m/s piston both waves become steady; the
    steady two-wave structure gives their speeds and the plateau states within 1 % and
    the grain peak of the settled plateau parcels within 2 % (measured: speeds +0.11 %
    and +0.36 %, states within 0.3 %, T_peak +1.0 %: the impulsive start's mark, which
    decays with distance, docs/validation.md)."""
    st = fh.solve_wave(up=60.0, omega_speed=DMIN, grain="fem", nr=20).summary()
    s = piston60.summary()
    assert abs(s["wave_speed"] / st["D"] - 1) < 0.01
    assert abs(s["precursor_speed"] / st["D_precursor"] - 1) < 0.01
    assert abs(s["phi_between"] / st["phi_yield"] - 1) < 0.01
    assert abs(s["phi_plateau"] / st["phi_end"] - 1) < 0.01
    assert abs(s["Ps_plateau"] / st["Ps_end"] - 1) < 0.01
    phi = piston60.phi[-1]
    plateau = phi > 0.81 + 0.999 * (phi.max() - 0.81)
    assert abs(np.median(piston60.rhos[-1][plateau]) / st["rhos_end"] - 1) < 0.01
    assert abs(s["T_peak"] / st["T_peak"] - 1) < 0.02
    assert s["T_peak_parcels"] > 20
    # the start-up's "wall heating" is reported apart, and it is much hotter
    assert s["T_peak_startup"] > 1.5 * s["T_peak"] and s["T_peak_all"] >= s["T_peak_startup"]
    assert math.isclose(piston60.mut, fh.solve_wave(up=60.0, omega_speed=DMIN).mut,
                        rel_tol=1e-12)
    assert piston60.steady_check() == []


def test_single_wave_piston_reports_no_precursor():
    """issue 19 item 5: the toe of a single steady wave (300 m/s) rises past phi_y ahead
    of its front; it was reported as a 1474 m/s precursor."""
    from femhotspot.transient import solve_piston

    r = solve_piston(300.0, t_end=1.5e-6, length=4e-3)
    s = r.summary()
    assert s["precursor_speed"] is None and s["phi_between"] is None
    assert abs(s["wave_speed"] / fh.end_state(up=300.0).D - 1) < 0.05


def test_steady_two_wave_structure_matches_the_transient_piston_at_90():
    """At 90 m/s the waves part slowly (D_min - D2 = 68 m/s): 80 us into a 64 mm bed.
    Bulk only here (with FE nr 20 grains the plateau parcels' peak is 801.6 K against
    the steady 801.2 K, +0.05 %: benchmarks/validate_two_wave.py, docs/validation.md)."""
    from femhotspot.transient import solve_piston

    r = solve_piston(90.0, t_end=8e-5, omega_speed=DMIN, length=6.4e-2, ncells=2200)
    st = fh.solve_wave(up=90.0, omega_speed=DMIN).summary()
    s = r.summary()
    assert abs(s["wave_speed"] / st["D"] - 1) < 0.01
    assert abs(s["precursor_speed"] / st["D_precursor"] - 1) < 0.01
    assert abs(s["phi_between"] / st["phi_yield"] - 1) < 0.01
    assert abs(s["phi_plateau"] / st["phi_end"] - 1) < 0.01
    assert abs(s["Ps_plateau"] / st["Ps_end"] - 1) < 0.01


@pytest.mark.long
@pytest.mark.skipif(not __import__("os").environ.get("FEMHOTSPOT_LONG"),
                    reason="~2-6 min: FEMHOTSPOT_LONG=1 python -m pytest -m long")
def test_reacting_transient_pistons_bracket_the_steady_threshold():
    """issue 19 item 3: the steady threshold of a 100 um bed (two-wave regime, FE P1
    nr 16, the grid of the transient spheres) is bracketed by the reacting transient
    solver: a smoothly ramped piston (0.5 us) at 1.25x ignites a developed parcel (past
    start_length, 9.7 mm) within 40 us; one at 0.8x ignites none in a window long
    enough for the plastic wave to pass its start_length (17.6 mm, from the reference
    point): 60 us in a 48 mm bed (issue 31 item 4: in the 40 us window before, the wave
    never reached start_length, so the 0.8x side could not fail; it now reports
    ignited None there, which this test would catch).  A run stopped at its first
    ignition reports no developed delay (the nearest developed parcel's is the
    start-up's: measured -28 % at 65 m/s before)."""
    from femhotspot.config import load_config
    from femhotspot.studies.threshold import ignition_threshold
    from femhotspot.transient import ramp, solve_piston

    base = load_config(None, ["kinetics.preset=henson", "hotspot.model=fem",
                              "hotspot.nr=16", "grain.R0=100e-6"])
    thr = ignition_threshold(base, rtol=0.01, up_hi=300.0, executor=2, grid_check=False)
    assert thr.regime == "two-wave"
    mat = fh.HMX.replace(grain__R0=100e-6)
    for f, want, t_end, length, ncells in ((1.25, True, 4e-5, 3.2e-2, 1100),
                                           (0.8, False, 6e-5, 4.8e-2, 1650)):
        up = f * thr.up_threshold
        r = solve_piston(ramp(up, 5e-7, smooth=True), t_end=t_end, omega_speed=DMIN,
                         length=length, ncells=ncells, grain="fem", nr=16,
                         kinetics="henson", material=mat, stop_at_ignition=True)
        s = r.summary()
        assert s["ignited"] is want, (f"{up:.2f} m/s", s.get("ignition_note"))
        if want:
            assert s["x_ignition"] >= s["start_length"]
            assert s["ignition_delay"] is None and s["ignition_delay_note"]


def test_compare_runs_a_two_wave_impact():
    """issue 34 item 5: `femhotspot compare` refused a two-wave impact although its
    --omega-speed help describes that case; its coarsest FE P1 run is now the steady
    two-wave run of the same grid, to the bit."""
    from femhotspot.config import load_config
    from femhotspot.studies.compare import compare

    cfg = load_config(None, ["wave.up=60.0", f"wave.omega_speed={DMIN!r}"])
    rows = compare(cfg, [10, 20], models=(("FE P1", "fem", "P1"),))
    w = fh.solve_wave(up=60.0, omega_speed=DMIN, grain="fem", nr=10).summary()
    assert rows[0].T_peak == w["T_peak"] and rows[0].xi_T_peak == w["xi_T_peak"]
    from femhotspot.config import apply_overrides

    # the finer row: the march steps split with the grid (time_refinement "with-space")
    fine = fh.solve(apply_overrides(cfg, ["hotspot.model=fem", "hotspot.nr=20",
                                          "hotspot.refine=2"])).summary()
    assert rows[1].refine == 2 and rows[1].T_peak == fine["T_peak"]
