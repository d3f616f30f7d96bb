"""The transient piston solver (issue 11, bulk part): conservation, the steady limit,
unloading, bad input."""

import math

import numpy as np
import pytest

import femhotspot as fh
from femhotspot.errors import InputError
from femhotspot.transient import solve_piston, stop_at


def test_energy_equals_piston_work():
    r = solve_piston(500.0, t_end=0.3e-6, length=1.2e-3, snapshots=5)
    # the compatible scheme: internal + kinetic energy change by the piston's work
    # to round-off at every step (largest relative departure over the run)
    assert r.energy_error < 1e-12, r.energy_error
    assert r.info["work"] > 0


@pytest.fixture(scope="module")
def steady500():
    return solve_piston(500.0, t_end=1.2e-6, length=3.2e-3, snapshots=40, grain="fem",
                        nr=20)


@pytest.mark.xdist_group("test_transient.steady500")  # its module fixture, once
def test_constant_piston_grows_into_the_steady_wave(steady500):
    es = fh.end_state(up=500.0)
    s = steady500.summary()
    # wave speed from the front over the last half of the run; plateau behind it
    assert abs(s["wave_speed"] - es.D) < 0.005 * es.D, (s["wave_speed"], es.D)
    assert abs(s["phi_plateau"] - es.phi) < 1e-3 * es.phi
    assert abs(s["Ps_plateau"] - es.Ps) < 1e-3 * es.Ps
    assert s["energy_error"] < 1e-12


@pytest.mark.xdist_group("test_transient.steady500")  # its module fixture, once
def test_profile_in_the_wave_frame_overlays_the_steady_solver(steady500):
    # phi against the distance behind the front (phi = halfway), transient vs steady:
    # L-infinity difference over the zone, relative to the rise of phi
    w = fh.solve_wave(up=500.0)
    k = steady500.t.size - 1
    x_front = steady500.front(k)
    xi_t = steady500.x[k] - x_front
    phi_t = steady500.phi[k]
    half = w.phi[0] + 0.5 * (w.phi[-1] - w.phi[0])
    i = int(np.argmax(w.phi >= half))
    xi_s = w.xi - w.xi[i]
    window = (xi_t > -0.6e-3) & (xi_t < 0.1e-3)
    steady_at = np.interp(xi_t[window], xi_s[::-1], w.phi[::-1])
    err = np.max(np.abs(phi_t[window] - steady_at)) / (w.phi[-1] - w.phi[0])
    # measured 0.38 % of the rise with cells of L/10; 2 % leaves room for the front
    # position's interpolation, and fails on any real change of the structure
    assert err < 0.02, err


def test_steady_limit_at_200_m_s():
    # a slow single wave: its 3.6 mm zone (solve_wave) needs the wave to run ~6 mm
    # before it has detached from the piston's start; measured at 6 us: speed -0.29 %,
    # plateau phi -3.2e-5, Ps -6.1e-4 (at 5 us -0.47 %, -9.6e-5, -1.7e-3: still
    # forming), profile 0.26 % of the rise (L-inf over half the zone, as at 500 m/s)
    es = fh.end_state(up=200.0)
    r = solve_piston(200.0, t_end=6e-6, length=12e-3, snapshots=40)
    s = r.summary()
    assert abs(s["wave_speed"] - es.D) < 0.005 * es.D, (s["wave_speed"], es.D)
    assert abs(s["phi_plateau"] - es.phi) < 1e-3 * es.phi
    assert abs(s["Ps_plateau"] - es.Ps) < 1e-3 * es.Ps, (s["Ps_plateau"], es.Ps)
    assert s["energy_error"] < 1e-12
    w = fh.solve_wave(up=200.0)
    k = r.t.size - 1
    xi_t = r.x[k] - r.front(k)
    half = w.phi[0] + 0.5 * (w.phi[-1] - w.phi[0])
    xi_s = w.xi - w.xi[int(np.argmax(w.phi >= half))]
    zone = w.summary()["zone_length"]
    window = (xi_t > -0.5 * zone) & (xi_t < 0.1 * zone)
    steady_at = np.interp(xi_t[window], xi_s[::-1], w.phi[::-1])
    err = np.max(np.abs(r.phi[k][window] - steady_at)) / (w.phi[-1] - w.phi[0])
    print(f"200 m/s: profile L-inf {err:.3g} of the rise")
    assert err < 0.02, err


def test_grain_sub_cycling_error_is_second_order_and_small():
    # the grain step sub-cycles the hydro step (a cell is stepped when its hot spot
    # would rise by grain_dT); halving grain_dT: successive differences of every
    # parcel's peak temperature (max over cells) fall as grain_dT^2 (measured
    # 1.40 K -> 0.39 K, order 1.86), so at the default 5 K the splitting error is
    # ~0.5 K (Richardson), 2e-4 of the 2631 K start-shock peak
    peaks = {}
    for dT in (10.0, 5.0, 2.5):
        r = solve_piston(500.0, t_end=0.4e-6, length=1.0e-3, snapshots=5, grain="fem",
                         nr=16, grain_dT=dT)
        peaks[dT] = r.T_peak_history[-1]
        assert r.info["grain_ledger_error"] < 1e-12
    d1 = np.max(np.abs(peaks[10.0] - peaks[5.0]))
    d2 = np.max(np.abs(peaks[5.0] - peaks[2.5]))
    order = math.log2(d1 / d2)
    print(f"grain sub-cycling: differences {d1:.3g} K, {d2:.3g} K, observed order "
          f"{order:.2f}")
    assert order > 1.7, order
    assert d2 * 4.0 / 3.0 < 1.0


@pytest.mark.parametrize("E_c", [2e4, 1e5])
def test_a_hot_spot_does_not_depend_on_how_its_heat_is_sampled(E_c):
    """One cell's compaction energy deposited in one hydro step, in 10 and in 2000:
    the hot spot peaks alike (the heated fraction grows with E_c; each deposit uses the
    logarithmic mean of s_h^3 over its own E_c, exact for the hot spot's centre, and
    sub-steps of at most 2x growth).  Seen: 1815.98-1816.03 K and 2380.59-2380.63 K;
    one deposit at the step's mid-point E_c gave 846 K and 856 K."""
    from femhotspot.transient.hotspots import CellHotspots

    Cv, rhos, dt = fh.HMX.solid.Cv, 2100.0, 1e-9

    def peak(nadd):
        hs = CellHotspots(1, fh.HMX, "fem", "P1", 20, True, 5.0)
        for k in range(nadd):
            hs.add(dt / nadd, np.array([E_c / nadd]), np.array([E_c / Cv / nadd]),
                   np.array([rhos]), t_now=(k + 1) * dt / nadd)
        hs.add(0.0, np.zeros(1), np.zeros(1), np.array([rhos]), force=True, t_now=dt)
        assert hs.ledger_error(np.array([fh.HMX.solid.Ts0 + E_c / Cv])) < 1e-12
        return hs.T_peak[0]

    fine = peak(2000)
    for nadd in (1, 10):
        assert abs(peak(nadd) / fine - 1) < 1e-4, (nadd, peak(nadd), fine)


def test_stopped_piston_leaves_compaction_irreversible():
    r = solve_piston(stop_at(300.0, 0.15e-6), t_end=0.5e-6, length=1.5e-3,
                     omega_speed=fh.end_state(up=300.0).D, snapshots=30)
    dphit = np.diff(r.phit, axis=0)
    assert np.all(dphit >= -1e-15)                      # phit never goes back
    assert r.phit.max() > 0.81 + 0.01                   # it did compact
    assert r.energy_error < 1e-12
    # phi falls below phit where the grains separated; none of them is in tension
    P = r.phi * r.Ps
    parted = r.phi < r.phit - 1e-12
    assert parted.any()
    assert np.all(P[parted] >= -1e-9 * P.max())


# ------------------------------------------ unilateral piston, tension cut-off
@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_a_stopped_piston_releases_the_bed_instead_of_pulling_it(backend):
    """stop_at(300, 0.15 us): the piston stops; a glued piston pulled the bed to
    -555 MPa.  Now the face leaves the piston (it flies on at ~77 m/s) and no cell is
    in tension (the cut-off is 0; the compiled step's fast-math leaves round-off)."""
    if backend == "numba":
        pytest.importorskip("numba")
    r = solve_piston(stop_at(300.0, 0.15e-6), t_end=0.6e-6, length=1.5e-3,
                     snapshots=30, backend=backend)
    P = r.phi * r.Ps
    assert P.min() >= -1e-9 * P.max(), P.min()
    assert r.summary()["Ps_plateau"] > 0
    assert r.u[-1][0] > 50.0                 # the face is free and moving
    assert r.energy_error < 1e-12


def test_a_free_right_end_carries_no_tension():
    """500 m/s into a bed with a free far end: the reflected release pulled the glued
    solid to -848 MPa; now the grains separate, at no stress."""
    r = solve_piston(500.0, t_end=0.6e-6, length=1.0e-3, right="free", snapshots=30)
    P = r.phi * r.Ps
    assert P.min() >= -1e-9 * P.max(), P.min()
    # the stress extrapolated from the last two cell centres to the free face is 0
    face = 1.5 * P[:, -1] - 0.5 * P[:, -2]
    assert np.all(np.abs(face) <= 1e-3 * P.max()), np.abs(face).max() / P.max()
    assert r.energy_error < 1e-12


@pytest.mark.parametrize("right", ["wall", "free"])
def test_acoustic_limits_of_a_weak_piston(right):
    """0.5 m/s (elastic regime) into 5 mm: the incident wave's stress doubles at a rigid
    wall and its particle velocity doubles at a free surface (linear acoustics).
    Measured against the incident state at mid-bed (0.8 L/D): 1.978 (wall stress) and
    1.964 (free-surface velocity at 1.8 L/D); the viscoelastic wave's dispersive rise
    (a relaxation tail of ~0.1 mm) is not complete, asserted 3 %."""
    L, D, up = 5e-3, fh.end_state(up=0.5).D, 0.5
    r = solve_piston(up, 1.8 * L / D, length=L, ncells=400, right=right, snapshots=10,
                     omega_speed=484.5)
    P = r.phi * r.Ps
    k = int(np.argmin(np.abs(r.t - 0.8 * L / D)))
    P_inc, u_inc = P[k][100], r.u[k][100]
    assert abs(P_inc / (r.phi0 * fh.HMX.solid.rhos0 * D * up) - 1) < 0.03
    if right == "wall":
        assert abs(P[-1][-1] / P_inc - 2) < 0.03 * 2, P[-1][-1] / P_inc
    else:
        assert abs(r.u[-1][-1] / u_inc - 2) < 0.03 * 2, r.u[-1][-1] / u_inc
        assert abs(P[-1][-1]) < 0.01 * P_inc


def test_the_piston_separation_state_is_named_in_bad_input():
    with pytest.raises(InputError, match="tension"):
        solve_piston(300.0, t_end=1e-8, length=1e-4, tension=-1.0)


@pytest.mark.parametrize("kw, match", [
    (dict(up=-5.0), "up"), (dict(up=float("nan")), "up"),
    (dict(up=lambda t: "fast"), "must be a number"),
    (dict(up=500.0, t_end=0.0), "t_end"),
    (dict(up=500.0, ncells=20), "not be resolved"),
    (dict(up=60.0), "omega needs a wave speed"),
])
def test_bad_input_is_refused_clearly(kw, match):
    kw = {"t_end": 1e-7, "length": 1e-3, **kw}
    with pytest.raises(fh.InputError, match=match):
        solve_piston(**kw)


def test_omega_and_mut_name_the_same_relaxation():
    from femhotspot.transient import relaxation_time

    D = fh.end_state(up=500.0).D
    mut = relaxation_time(1e4, D, fh.HMX)
    assert math.isclose(mut, 100.0 / (1900.0 * D * D * 1e4), rel_tol=1e-14)
    a = solve_piston(500.0, t_end=0.1e-6, length=0.5e-3, snapshots=3)
    assert math.isclose(a.mut, mut, rel_tol=1e-12)


def test_a_piston_that_stops_takes_omega_from_its_largest_speed():
    """omega without omega_speed refers to the wave the piston drives: for a piston that
    stops, the wave of its largest speed (before: its final speed, rest, i.e. a 1 mm/s
    viscoelastic wave at D = 484.5 m/s: mut 9.3x too long, cells 2.3x too coarse)."""
    from femhotspot.transient import relaxation_time

    r = solve_piston(stop_at(300.0, 0.05e-6), t_end=0.1e-6, length=0.4e-3, snapshots=3)
    D = fh.end_state(up=300.0).D
    assert math.isclose(r.mut, relaxation_time(1e4, D, fh.HMX), rel_tol=1e-12)
    assert math.isclose(r.info["D_ref"], D, rel_tol=1e-12)
    L = 100.0 / (1900.0 * D)
    assert r.m.size == math.ceil(10.0 * 0.4e-3 / L)


def test_a_table_pulse_between_samples_sets_the_reference_speed():
    """The largest speed of a table counts even if it falls between the 201 samples."""
    from femhotspot.transient.piston import peak_speed, piston_history

    h = piston_history([[0.0, 100.0], [0.5e-9, 300.0], [1e-9, 100.0], [1e-6, 100.0]])
    assert peak_speed(h, 1e-6) == 300.0


@pytest.mark.parametrize("args, match", [
    ((200.0, 0.0), "t_stop=0.0"), ((-200.0, 1e-6), "up=-200.0"),
    ((200.0, float("nan")), "t_stop=nan"),
])
def test_stop_at_names_its_bad_argument(args, match):
    with pytest.raises(fh.InputError, match=match):
        stop_at(*args)


@pytest.mark.parametrize("table, match", [
    ([[0.0, 100.0], [0.0, 200.0]], "row 2"), ([[0.0, 100.0], [1e-6, -5.0]], "row 2 has up"),
    ([[0.0, 100.0], [1e-6, float("inf")]], "finite"),
])
def test_up_table_errors_name_the_row(table, match):
    with pytest.raises(fh.InputError, match=match):
        solve_piston(table, t_end=1e-7, length=1e-3)


def test_supersonic_head_is_captured_without_oscillations():
    r = solve_piston(1052.7, t_end=0.5e-6, length=2.0e-3, snapshots=10)
    es = fh.end_state(up=1052.7)
    s = r.summary()
    assert abs(s["wave_speed"] - es.D) < 0.005 * es.D
    assert abs(s["phi_plateau"] - es.phi) < 1e-3 * es.phi
    assert abs(s["Ps_plateau"] - es.Ps) < 1e-3 * es.Ps
    k = r.t.size - 1
    Ps, phi = r.Ps[k], r.phi[k]
    head = int(np.argmax(Ps < 0.5 * fh.shock_jump(D=es.D).Ps))
    n = phi.size
    # No post-shock ringing. Behind the head (200 cells, where ringing lives) Ps falls
    # monotonically; with q_lin = 0.05 it rose by 0.14 Ps per cell there.  Over the
    # whole plateau, from well behind the piston's start mark to the head, the total
    # variation beyond the net fall is 1.2e-3 Ps (0.49 Ps when ringing) and no cell
    # rises by more than 1.2e-5 Ps: an acoustic packet of the impulsive start (+-50 kPa
    # over ~20 cells), which the limited viscosity no longer damps (6e-7 without the
    # limiter, where the linear q damps every compression), not a shock artefact
    near = Ps[head - 200: head + 5]
    assert np.all(np.diff(near) <= 1e-6 * Ps.max()), np.diff(near).max()
    w = Ps[n // 10: head + 5]
    excess = (np.abs(np.diff(w)).sum() - abs(w[0] - w[-1])) / Ps.max()
    assert excess < 5e-3, excess
    assert np.all(np.diff(w) <= 1e-4 * Ps.max())
    assert np.all(np.diff(phi[n // 10: head + 5]) <= 1e-8)
    assert s["energy_error"] < 1e-12


@pytest.mark.xdist_group("test_transient.steady500")  # its module fixture, once
def test_parcels_heat_like_the_steady_hot_spot(steady500):
    # parcels that entered after the wave detached from the piston (initial positions
    # 0.8-1.6 mm) and have crossed the whole zone: their peak grain temperature against
    # solve_wave's on the same radial grid (FE P1, 20 cells); measured 2535.0 to
    # 2548.5 K against 2537.4 K: -0.1 % far from the piston, +0.4 % at 0.8 mm, where
    # the start's mark still shows (2617 K at 0.2 mm)
    w = fh.solve_wave(up=500.0, grain="fem", nr=20)
    x0 = steady500.m / (0.81 * fh.HMX.solid.rhos0)
    parcels = (x0 > 0.8e-3) & (x0 < 1.6e-3)
    peaks = steady500.T_peak_history[-1][parcels]
    T_steady = w.summary()["T_peak"]
    dev = peaks / T_steady - 1
    assert np.all((dev > -0.003) & (dev < 0.006)), (dev.min(), dev.max())
    # every cell's sphere holds exactly its bulk thermal energy (FE; by construction of
    # the sources, so this checks the grain solver's conservation, not the coupling)
    assert steady500.info["grain_ledger_error"] < 1e-12
    # and the running maxima never decrease
    assert np.all(np.diff(steady500.T_peak_history, axis=0) >= 0.0)


@pytest.mark.xdist_group("test_transient.steady500")  # its module fixture, once
def test_headline_peak_leaves_out_the_parcels_the_start_marks(steady500):
    """summary()["T_peak"] is taken over parcels that start beyond one steady zone
    length (from the reference point, 1 % of the phi rise, to 99.9 %: not from the head
    the integration's perturbation places) of the piston; the impulsive start's hotter
    parcels stay in T_peak_all."""
    s = steady500.summary()
    zone = fh.solve_wave(up=500.0, omega=1e4).summary()["zone_length"]
    assert s["start_length"] == pytest.approx(zone, rel=1e-6)
    T_steady = fh.solve_wave(up=500.0, grain="fem", nr=20).summary()["T_peak"]
    assert abs(s["T_peak"] / T_steady - 1) < 0.006
    assert s["T_peak_all"] > 1.02 * T_steady         # the start's mark (2617 K)
    from femhotspot.transient import PISTON_UNITS

    assert set(s) <= set(PISTON_UNITS)


# ------------------------------------------------------------------ command line
def _cli(*args, cwd):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "femhotspot.cli", "piston", *args],
                          cwd=cwd, capture_output=True, text=True, timeout=300)


def test_piston_command_writes_what_paraview_and_numpy_read(tmp_path):
    import json
    import os
    import shutil
    import subprocess
    from pathlib import Path

    import meshio

    r = _cli("--up", "500", "--t-end", "0.3e-6", "--length", "1.0e-3", "--grain", "fem",
             "--nr", "10", "--snapshots", "12", "--netcdf", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "femhotspot-piston"
    for name in ("summary.json", "piston.json", "result.npz", "piston_series.pvd",
                 "xt_phi.png", "xt_Ps.png", "xt_T_bulk.png", "xt_T_grain.png",
                 "profiles.png", "piston.nc"):
        assert (out / name).exists(), name
    s = json.loads((out / "summary.json").read_text())
    res = fh.PistonResult.load(out / "result.npz")
    assert s["summary"]["steps"] == res.steps and s["units"]["wave_speed"] == "m/s"
    mesh = meshio.read(out / "piston_series" / "bed_00011.vtu")
    assert np.allclose(mesh.point_data["phi"], res.phi[-1])
    assert np.allclose(mesh.points[:, 0], res.x[-1])
    pv = shutil.which("pvpython")
    if pv is None:
        if os.environ.get("FEMHOTSPOT_REQUIRE_PARAVIEW") == "1":
            pytest.fail("pvpython is required here (FEMHOTSPOT_REQUIRE_PARAVIEW=1)")
        return
    script = Path(__file__).with_name("pv_check_piston.py")
    p = subprocess.run([pv, str(script), str(out)], capture_output=True, text=True,
                       timeout=300, cwd=tmp_path.parent)
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout.strip().splitlines()[-1])
    assert got["n"] == 12 and math.isclose(got["t1"], res.t[-1], rel_tol=1e-9)
    assert got["points"] == res.m.size
    assert math.isclose(got["phi"][1], float(res.phi[-1].max()), rel_tol=1e-12)
    # piston.nc (NetCDF-4) in ParaView's NetCDF reader, dimensions (t, m): an image of
    # the cells by the snapshots carrying the history's fields (ParaView's default
    # guess for a .nc is its CAM reader, which finds nothing: README says which to pick)
    assert {"phi", "Ps", "T_bulk", "x"} <= set(got["nc_arrays"]), got
    assert got["nc_dims"] == [res.m.size, res.t.size]
    assert math.isclose(got["nc_phi"][1], float(res.phi.max()), rel_tol=1e-12)


@pytest.mark.parametrize("args, match", [
    (["--up", "-5", "--t-end", "1e-6"], "up"),
    (["--up", "500", "--t-end", "0"], "t_end"),
    (["--t-end", "1e-6"], "exactly one of --up"),
    (["--up", "500", "--t-end", "1e-7", "--length", "1e-3", "--ncells", "12"],
     "not be resolved"),
    (["--up", "500", "--t-end", "1e-7", "--right", "absorbing"],
     "piston.right = 'absorbing' is not a boundary; use 'open', 'wall', 'free', "
     "'traction:P'"),
    (["--up", "500", "--t-end", "1e-7", "--right", "impedance:0"],
     "the value must be finite and > 0 [Pa s/m]"),
])
def test_piston_command_bad_input_exit_2_nothing_written(tmp_path, args, match):
    r = _cli(*args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert match in r.stderr and "Traceback" not in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_slow_piston_drives_a_single_viscoelastic_wave():
    # below the yield state's particle speed (14.40 m/s): one elastic wave, no yield
    es = fh.end_state(up=5.0)
    assert es.regime == "elastic"
    r = solve_piston(5.0, t_end=8e-6, length=8e-3, snapshots=30)
    s = r.summary()
    assert np.all(r.phit == 0.81)                      # never yields
    assert r.phi.max() > 0.81 + 0.5 * (es.phi - 0.81)
    # its (long, 15 mm) structure is still forming after 4.6 mm of travel: speed within
    # 1 % (measured -0.53 %), plateau phi within 1e-3 (-1.5e-4)
    assert abs(s["wave_speed"] - es.D) < 0.01 * es.D, (s["wave_speed"], es.D)
    assert abs(s["phi_plateau"] - es.phi) < 1e-3 * es.phi
    assert s["energy_error"] < 1e-12


def _refined(n0, levels, **kw):
    """phi at t = 0.4 us of the smooth 500 m/s start on n0 2^j cells, each restricted
    to the coarsest cells (means over equal masses: the finite-volume cell averages,
    which point interpolation would bias at O(h^2))."""
    from femhotspot.transient import ramp

    D = fh.end_state(up=500.0).D
    runs = [solve_piston(ramp(500.0, 0.1e-6, smooth=True), t_end=0.4e-6, length=1.2e-3,
                         snapshots=3, omega_speed=D, ncells=n0 * 2 ** j, **kw)
            for j in range(levels)]
    return runs, [r.phi[-1].reshape(n0, -1).mean(axis=1) for r in runs]


def test_observed_order_of_the_wave_profile():
    # The smooth case: the piston brought to 500 m/s along a quintic smoothstep over
    # 0.1 us (no start shock), cells of L/5, L/10, L/20; the L1 differences between
    # successive grids.  The default scheme (trapezoidal relaxations Strang-split
    # around the hydro step, limited viscosity) converges at second order: measured
    # order 1.71 here, then 1.72 and 2.04 with L/40 and L/80 added (pre-asymptotic on
    # the coarse grids, with or without any artificial viscosity: 1.89, 1.79 with
    # none); the first-order scheme (backward Euler after the hydro step, unlimited
    # linear q) at 1.00 (then 1.00), with differences ~200x larger.
    L = 100.0 / (1900.0 * fh.end_state(up=500.0).D)
    n0 = int(round(1.2e-3 / (L / 5)))
    orders = {}
    diffs = {}
    for name, kw in (("second", {}), ("first", dict(relaxation="euler", q_limiter=False))):
        runs, prof = _refined(n0, 3, **kw)
        d = np.array([np.mean(np.abs(b - a)) for a, b in zip(prof, prof[1:])])
        orders[name], diffs[name] = np.log2(d[:-1] / d[1:]), d
        assert all(r.energy_error < 1e-12 for r in runs)
    print("transient phi-profile orders:", orders, "differences:", diffs)
    assert np.all((orders["second"] > 1.5) & (orders["second"] < 2.5)), orders
    assert np.all(np.abs(orders["first"] - 1.0) < 0.2), orders
    assert diffs["second"][-1] < diffs["first"][-1] / 50.0


def test_observed_order_of_the_parcels_peak_temperature():
    # The smooth case of the profile test with FE P1 on 12 radial cells in every cell
    # (the radial grid fixed, so the differences hold the h-dependent error only) and
    # the grain steps refined with h: each parcel's peak grain temperature, restricted
    # to the coarse cells, L1 differences of successive grids.  Measured 0.88 K, 0.39 K
    # (3e-4 and 1.5e-4 of the 2560 K peak): order 1.18.  Below the bulk's 1.7: each
    # step's compaction heat reaches the grains when the merged Strang relaxation
    # delivers it, half a step late (unmerged halves: 0.58 K, 0.24 K, order 1.29), and
    # a window's heat is deposited in the heated fraction at the window's end density.
    L = 100.0 / (1900.0 * fh.end_state(up=500.0).D)
    n0 = int(round(1.2e-3 / (L / 5)))
    runs = []
    for j in range(3):
        f = 0.5 ** j
        runs += _refined(n0 * 2 ** j, 1, grain="fem", nr=12, grain_dT=5.0 * f,
                         grain_dtau=0.1 * f)[0]
    peaks = [r.T_peak_history[-1].reshape(n0, -1).mean(axis=1) for r in runs]
    d = [float(np.mean(np.abs(b - a))) for a, b in zip(peaks, peaks[1:])]
    order = math.log2(d[0] / d[1])
    print(f"transient parcel peak-temperature differences {d[0]:.3g} K, {d[1]:.3g} K: "
          f"order {order:.2f}")
    assert 1.0 < order < 2.5, order
    assert d[1] < 3e-4 * float(np.max(peaks[-1]))
    assert all(r.info["grain_ledger_error"] < 1e-12 for r in runs)


@pytest.mark.parametrize("up, t_end, ncells, precursor_tol", [
    (60.0, 40e-6, 2000, 0.01), (90.0, 20e-6, 1000, 0.05)])
def test_two_wave_structure_matches_the_two_wave_end_state(up, t_end, ncells,
                                                           precursor_tol):
    """Below the single-wave limit a piston drives a precursor to the yield state and a
    slower plastic wave (4 cells per compaction length, a bed 1.2 mm long per us): the
    plastic wave's speed, plateau phi and Ps within 1 % of end_state(up).plastic, phi
    between the fronts within 1 % of the yield state.  The precursor runs at the minimum
    wave speed D_min, where the steady wave is sonic: it spreads and its midpoint
    approaches D_min slowly, at 60 m/s +1.58 % after 20 us, +0.22 % after 40 us (asserted
    within 1 %), +0.01 % after 80 us; at 90 m/s, where the plastic wave follows closer,
    +3.76 % after 20 us (asserted within 5 %; +1.08 % after 40 us, 23 s)."""
    es = fh.end_state(up=up)
    assert es.regime == "two-wave"
    length = 1.2e3 * t_end
    r = solve_piston(up, t_end=t_end, length=length, ncells=ncells, snapshots=60,
                     omega_speed=es.plastic.D)
    s = r.summary()
    P, Y = es.plastic, es.precursor
    assert abs(s["wave_speed"] / P.D - 1) < 0.01
    assert abs(s["phi_plateau"] / P.phi - 1) < 0.01
    assert abs(s["Ps_plateau"] / P.Ps - 1) < 0.01
    assert s["phi_between"] is not None and abs(s["phi_between"] / Y.phi - 1) < 0.01
    assert Y.D < s["precursor_speed"] < (1.0 + precursor_tol) * Y.D, s["precursor_speed"]
    # the precursor's midpoint is well inside the bed; only the exponentially small
    # foot of the frozen sound front reaches the far end (at 60 m/s after 20 us:
    # 2.8e-5 m/s, 5e-7 of up; phi - phi0 = 2.4e-8), which reached_right does not count
    assert r.precursor(r.t.size - 1)[0] < 0.8 * length
    assert not s["reached_right"], (r.info["u_far"], r.info["phi_far"])
    assert 0.0 < r.info["u_far"] < 1e-4 * up


def test_a_bed_too_short_is_reported():
    # the 2100 m/s wave reaches the wall of a 1 mm bed within 0.5 us
    r = solve_piston(500.0, t_end=0.5e-6, length=1.0e-3, snapshots=4)
    assert r.summary()["reached_right"] and r.info["u_far"] > 1e-4 * 500.0


def test_supersonic_parcels_heat_like_the_steady_hot_spot():
    """Above Csonic (1052.7 m/s, D = 3500 m/s): developed parcels (initial positions
    0.5-0.7 mm, past the 0.33 mm start length) peak 0.64-0.76 % under the steady wave's
    2967 K (FE P1, 20 cells; 0.75-0.92 % before the grain's deposits took the
    logarithmic mean of the heated fraction, test above).  What is left is the bulk's:
    the hot spot's peak is logarithmic in its first deposits (the first 1 % of E_c
    raises it by 1000 of its 2650 K), which the transient makes inside the captured
    solid shock (docs/validation.md).  Asserted: within 1 % below, and the headline
    T_peak among them."""
    up = 1052.7
    T_steady = fh.solve_wave(up=up, grain="fem", nr=20).summary()["T_peak"]
    r = solve_piston(up, t_end=0.3e-6, length=1.2e-3, grain="fem", nr=20, snapshots=6)
    x0 = r.m / (0.81 * fh.HMX.solid.rhos0)
    dev = r.T_peak_history[-1][(x0 > 0.5e-3) & (x0 < 0.7e-3)] / T_steady - 1
    assert np.all((dev > -0.01) & (dev < 0.0)), (dev.min(), dev.max())
    s = r.summary()
    assert s["start_length"] < 0.5e-3 and abs(s["T_peak"] / T_steady - 1) < 0.01


def test_too_short_a_run_says_its_speeds_are_not_steady():
    """issue 22 item 5: 60 m/s for 2 us, the precursor +28 % from D_min; a constant
    500 m/s piston for 1 us is within 2 % (no note); a varying history is not judged."""
    short = fh.solve_piston(60.0, 2e-6, length=3e-3, omega_speed=748.2)
    notes = short.steady_check()
    assert any("precursor runs at" in n and "748.17 m/s" in n for n in notes), notes
    assert all("have not settled" in n for n in notes)
    ok = fh.solve_piston(500.0, 1e-6, length=3e-3)
    assert ok.steady_check() == []
    ramp = fh.solve_piston(np.array([[0.0, 0.0], [1e-7, 500.0], [1e-6, 400.0]]), 1e-6,
                           length=3e-3, omega_speed=2100.0)
    assert ramp.steady_check() == []
