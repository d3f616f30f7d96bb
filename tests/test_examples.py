"""Every example script runs (at small size), writes its figures and prints numbers that
the library, called independently here, confirms to the printed digits."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

import femhotspot as fh
from femhotspot.config import load_config


def _zone(D):
    return fh.solve_wave(D=D).zone_length * 1e3


def _drop25():
    wet = fh.solve_wave(D=748.2, grain="fem", nr=25).summary()["T_peak"]
    dry = fh.solve_wave(D=748.2, grain="fem", nr=25, melting=False).summary()["T_peak"]
    return dry - wet


#: per example: (regex with one number, the value computed here, half a printed unit)
CHECKS = {
    "hugoniot_loci": [(r"D_min = (\S+) m/s", lambda: fh.minimum_wave_speed(0.81), 5e-4)],
    "subsonic_wave_106ms": [(r"zone (\S+) mm", lambda: _zone(748.2), 5e-3),
                            (r"rc_end (\S+) um",
                             lambda: fh.solve_wave(D=748.2).rc[-1] * 1e6, 5e-4)],
    "supersonic_wave_1053ms": [(r"rhos (\S+) kg/m3", lambda: fh.shock_jump(D=3500.0).rhos,
                                0.05),
                               (r"zone (\S+) mm", lambda: _zone(3500.0), 5e-4)],
    "melting_effect": [(r"by (\S+) K", _drop25, 0.05)],
    "mesoscale_comparison": [(r"up = 200 m/s: D = (\S+) m/s",
                              lambda: fh.end_state(up=200.0).D, 0.05),
                             (r"up = 200 m/s: .*?\(rc/r0\)\^3 = (\S+) ",
                              lambda: fh.solve_wave(up=200.0).plastic_strain[-1], 5e-5)],
    "fe_versus_fd": [(r"FE P1\s+40\s+41\s+(\S+)",
                      lambda: _fe40(), 5e-4)],
    "calibrate_thesis": [(r"fit b: .*model D = (\S+) m/s", lambda out: _calibrated_D(out),
                          5e-4)],
    "grain_size_distribution": [
        (r"R0 = (\S+) um \(33 % of the mass\): T_peak", lambda: _class_radius(0), 5e-4),
        (r"R0 = 30\.\S+ um \(33 % of the mass\): T_peak (\S+) K",
         lambda: _single_size_T(0), 5e-3),
        (r"ignited mass fraction (\S+)", lambda: _ignited_fraction(), 5e-4)],
    "mie_gruneisen_solid": [
        (r"Mie-Grueneisen: D = (\S+) m/s", lambda: _mg_end().D, 5e-4),
        (r"Mie-Grueneisen: .*Ps_end (\S+) MPa", lambda: _mg_end().Ps * 1e-6, 5e-3),
        (r"Hayes: D = (\S+) m/s", lambda: fh.end_state(up=300.0).D, 5e-4)],
    "weak_impact_two_wave": [
        (r"precursor D = (\S+) m/s", lambda: fh.end_state(up=60.0).precursor.D, 5e-4),
        (r"plastic wave D = (\S+) m/s", lambda: fh.end_state(up=60.0).D, 5e-4),
        (r"single-wave limit (\S+) m/s", lambda: fh.single_wave_limit(phi0=0.81), 5e-5)],
    "multistep_rate_law": [(r"two steps: ignites at (\S+) us", lambda: _chain_ignition(), 5e-5)],
    "compiled_rate_law": [
        (r"b = 0: ignites at (\S+) us", lambda: _bent_ignition(0.0), 5e-5),
        (r"b = 1: ignites at (\S+) us", lambda: _bent_ignition(1.0), 5e-5)],
    "piston_steady_limit": [(r"500 m/s: wave speed (\S+) m/s", lambda: _piston500(), 0.05),
                            (r"steady D (\S+) m/s", lambda: fh.end_state(up=500.0).D,
                             0.05)],
    "piston_boundaries": [
        (r"wall: stress at the wall (\S+) rho0 D up", lambda: _boundary_end("wall"), 5e-4),
        (r"impedance rho0 D: stress at mid-bed at the end (\S+) rho0 D up",
         lambda: _boundary_end("impedance"), 5e-4)],
    "piston_hot_spots": [
        (r"inert: wave speed (\S+) m/s", lambda: _piston_hot_spots(), 0.05),
        (r"steady D = (\S+) m/s", lambda: fh.end_state(up=500.0).D, 5e-4),
        (r"steady (\S+) K\)", lambda: fh.solve_wave(up=500.0, grain="fem",
                                                     nr=12).summary()["T_peak"], 5e-3),
        (r"steady wave: t_ignition (\S+) ns", lambda: fh.solve_wave(
            up=500.0, grain="fem", nr=12, kinetics="henson").summary()["t_ignition"] * 1e9,
         5e-3),
        # the developed transient delay is the steady t_ignition within 2 ns (~2 %):
        # measured +1.09 ns, +1.2 % (nr 12 here, and nr 10 in a 4 mm bed); the transient
        # hot spot is a few kelvin cooler
        (r"developed parcels ignite (\S+) ns", lambda: fh.solve_wave(
            up=500.0, grain="fem", nr=12, kinetics="henson").summary()["t_ignition"] * 1e9,
         2.0)],
    "ignition_threshold": [
        (r"R0 = 100 um: .*bracket \[\S+, (\S+)\] m/s", lambda out: _threshold_bracket(out),
         5e-4),
        (r"r_hot = 2 um: T_crit (\S+) K", lambda: fh.critical_hotspot(
            2e-6, kinetics="henson", nr=16).T_crit, 0.05)],
    "dask_sweep": [(r"up = 300 m/s: .*T_peak (\S+) K", lambda: fh.solve(load_config(
        None, ["wave.up=300.0", "hotspot.nr=20"])).summary()["T_peak"], 5e-3)],
}


def _piston_hot_spots():
    """The --small inert run of piston_hot_spots, again."""
    r = fh.solve_piston(500.0, t_end=1.3e-6, length=3e-3, ncells=375, grain="fem", nr=12,
                        snapshots=60)
    return r.summary()["wave_speed"]


def _threshold_bracket(stdout):
    """The printed bracket holds the threshold: its top ignites the bed and its bottom
    does not (the same configuration, run here)."""
    lo, hi = (float(x) for x in re.search(r"R0 = 100 um: .*bracket \[(\S+), (\S+)\]",
                                          stdout).groups())
    # the search's relaxation time: Omega referred to D_min (studies/threshold.py)
    base = ["kinetics.preset=henson", "grain.R0=0.0001", "hotspot.nr=16",
            f"wave.omega_speed={fh.minimum_wave_speed(0.81)!r}"]
    lit = [fh.solve(load_config(None, [*base, f"wave.up={up!r}"])).summary()["ignited"]
           for up in (lo, hi)]
    assert lit == [False, True], (lo, hi, lit)
    return hi


def _mg_end():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fh.ExtrapolationWarning)
        mat = fh.HMX.replace(solid=fh.MieGruneisenEOS())
    return fh.end_state(up=300.0, material=mat)


def _class_radius(i):
    return fh.GrainSizes.lognormal(50e-6, 0.5, 3).radii[i] * 1e6


def _single_size_T(i):
    """The --small run's class i equals the single-size run of its radius."""
    r0 = fh.GrainSizes.lognormal(50e-6, 0.5, 3).radii[i]
    return fh.solve_wave(up=300.0, grain="fem", nr=20,
                         material=fh.HMX.replace(grain__R0=r0)).summary()["T_peak"]


def _ignited_fraction():
    """The mass of the classes whose single-size runs ignite (median 25 um, 110 m/s)."""
    g = fh.GrainSizes.lognormal(25e-6, 0.5, 3)
    lit = [fh.solve_wave(up=110.0, grain="fem", nr=20, kinetics="henson",
                         material=fh.HMX.replace(grain__R0=r)).summary()["ignited"]
           for r in g.radii]
    assert any(lit) and not all(lit)        # the example's point: a partial ignition
    return g.ignited_mass_fraction(lit)


def _calibrated_D(stdout):
    """The end-state D at the fitted sigma0 the example printed (the fit reproduces the
    observed 400 m/s; here the end-state algebra confirms the printed model value)."""
    sigma0 = float(re.search(r"fit b: sigma0 = (\S+) Pa", stdout).group(1))
    mat = fh.HMX.replace(compaction__sigma0=sigma0)
    return fh.end_state(up=100.0, phi0=0.73, material=mat).D


def _bent_ignition(b):
    """The compiled_rate_law example's hot spot at --small's nr = 32, its modified
    Arrhenius law k = Z (T/300)^b exp(-Ta/T) written here as a RateLaw subclass (the
    numpy path: another code, the same law): ignition time [us]."""
    import numpy as np

    from femhotspot.grain.rates import RateLaw

    kin = fh.KINETICS["henson"]

    class Bent(RateLaw):
        def rate(self, T, lam):
            T = np.maximum(T, 1.0)
            k = np.exp(kin.lnZ + b * np.log(T / 300.0) - kin.T_activation / T)
            return k * np.maximum(1.0 - lam, 0.0)

        def derivative(self, T, lam):
            T = np.maximum(T, 1.0)
            k = np.exp(kin.lnZ + b * np.log(T / 300.0) - kin.T_activation / T)
            return (k * np.maximum(1.0 - lam, 0.0) * (b / T + kin.T_activation / T ** 2),
                    np.where(lam < 1.0, -k, 0.0))

    r = fh.hotspot_ignition(1100.0, 2e-6, 20e-6, T_ambient=300.0, kinetics=kin, nr=32,
                            n_out=120, rate_law=Bent())
    return r.t_ignition * 1e6


def _chain_ignition():
    """The example's two-step hot spot at --small's nr = 32: ignition time [us]."""
    from femhotspot.grain.reaction import SequentialRate
    from femhotspot.material.kinetics import KINETICS, RGAS

    kin = KINETICS["henson"]
    Ta = kin.E / RGAS
    law = SequentialRate((kin.lnZ, kin.lnZ), (Ta, 0.9 * Ta), (-0.1, 1.1))
    r = fh.hotspot_ignition(1100.0, 2e-6, 20e-6, 300.0, kinetics=kin, nr=32, rate_law=law,
                            n_out=120)
    return r.t_ignition * 1e6


def _piston500():
    from femhotspot.transient import solve_piston

    r = solve_piston(500.0, t_end=0.6e-6, length=1.6e-3, snapshots=20)
    return r.summary()["wave_speed"]


def _boundary_end(kind):
    """The example's wall stress and matched-impedance mid-bed stress, recomputed
    (200 cells, as --small)."""
    from femhotspot.transient import Impedance

    L, up = 5e-3, 0.5
    D = fh.end_state(up=up).D
    P_inc = 0.81 * fh.HMX.solid.rhos0 * D * up
    right = "wall" if kind == "wall" else Impedance(0.81 * fh.HMX.solid.rhos0 * D)
    r = fh.solve_piston(up, 1.8 * L / D, length=L, ncells=200, right=right, snapshots=37,
                        omega_speed=484.5)
    P = r.phi * r.Ps
    return float(P[-1][-1] if kind == "wall" else P[-1][P.shape[1] // 2]) / P_inc


def _fe40():
    from femhotspot.config import RunConfig, apply_overrides
    from femhotspot.studies.compare import compare

    rows = compare(apply_overrides(RunConfig(), ["wave.D=748.2"]), [10, 20, 40],
                   models=(("FE P1", "fem", "P1"),))
    return rows[-1].T_peak

EXAMPLES = sorted(p for p in (Path(__file__).resolve().parents[1] / "examples").glob("*.py")
                  if not p.name.startswith("_"))


def test_examples_exist():
    names = {p.stem for p in EXAMPLES}
    assert {"hugoniot_loci", "subsonic_wave_106ms", "supersonic_wave_1053ms",
            "melting_effect", "fe_versus_fd"} <= names


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs_small(script, tmp_path):
    r = subprocess.run([sys.executable, str(script), "--small", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    figs = list(tmp_path.glob("*.png"))
    assert figs and all(f.stat().st_size > 5000 for f in figs)
    checks = CHECKS.get(script.stem)
    assert checks, f"{script.stem}: add a check of a printed number to CHECKS"
    for pattern, compute, tol in checks:
        m = re.search(pattern, r.stdout)
        assert m, (pattern, r.stdout)
        # a check may read the output itself (a value it has to confirm)
        want = compute(r.stdout) if compute.__code__.co_argcount else compute()
        assert abs(float(m.group(1)) - want) <= tol * (1 + 1e-9), (pattern, r.stdout)
