"""The gas in the pores (femhotspot.transient.gas): the first rungs of the gas phase.

(a) a vacuum in the pores is the gas-free solver bit for bit; the mixture's energy
closes to round-off with air in the pores; the pore gas follows its isentrope through a
smooth compaction wave (to the artificial viscosity's share of heating); a bed at rest
with gas at a pressure stays at rest.
"""

import numpy as np
import pytest

from femhotspot.eos.products import HMX_JWL
from femhotspot.errors import InputError
from femhotspot.material.params import HMX
from femhotspot.transient import solve_piston
from femhotspot.transient.gas import AIR, GasPhase, pore_start
from femhotspot.transient.piston import stop_at

AIR_STP = GasPhase(AIR, density=1.177, pressure=101325.0)
FIELDS = ("x", "u", "phi", "phit", "rhos", "Ps", "P", "T_bulk")


def _same(a, b, extra=()):
    for k in FIELDS + tuple(extra):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
    assert a.energy_error == b.energy_error
    assert a.info["work"] == b.info["work"]


@pytest.mark.parametrize("case", [
    # a subsonic wave (the trapezoidal relaxation, Strang-split)
    dict(up=300.0, t_end=0.2e-6, length=1.0e-3, ncells=150),
    # a supersonic one: a captured shock, q at work; backward-Euler relaxation
    dict(up=1053.0, t_end=0.08e-6, length=0.6e-3, ncells=200, relaxation="euler"),
    # a piston that stops, a free end, a tension cut-off: the grains part
    dict(up=stop_at(200.0, 0.1e-6), t_end=0.4e-6, length=1.0e-3, ncells=150,
         right="free", tension=1e6),
])
def test_vacuum_is_the_gas_free_bed_bit_for_bit(case):
    kw = dict(backend="numpy", snapshots=5, **case)
    a = solve_piston(**kw)
    b = solve_piston(gas=GasPhase(), **kw)
    _same(a, b)
    assert b.info["gas"] == HMX_JWL.name and "gas" not in a.info
    assert np.all(b.Pg == 0.0) and np.all(b.Y == 0.0)
    if "tension" in case:
        # the separation ran (the grains parted somewhere), so its gas path was taken
        assert np.any(a.phi[-1] < a.phit[-1])


def test_vacuum_with_grains_is_bit_for_bit():
    # the grains' sources (dissipation, solid density, bulk temperature) are the same
    kw = dict(up=300.0, t_end=0.1e-6, length=0.6e-3, ncells=60, backend="numpy",
              snapshots=3, grain="fd", nr=20)
    a = solve_piston(**kw)
    b = solve_piston(gas=GasPhase(), **kw)
    _same(a, b, ("T_grain_max", "T_peak_history"))


@pytest.fixture(scope="module")
def air_run():
    return solve_piston(up=300.0, t_end=0.3e-6, length=1.5e-3, ncells=200,
                        backend="numpy", snapshots=4, gas=AIR_STP)


def test_air_conserves_the_mixture_energy(air_run):
    # every exchange is inside the mixture: its energy changes by the piston's work
    # alone; the gas-free scheme closes at ~1e-15, and 1e-13 leaves room for the
    # round-off of the two energies' sums over 200 cells and ~1000 steps
    r = air_run
    assert r.energy_error < 1e-13
    assert r.info["gas"] == "air"
    assert r.Pg.shape == r.phi.shape and r.Y.shape == r.phi.shape
    # the gas is compressed, and pushes: the mixture pressure exceeds phi Ps
    k = -1
    assert r.Pg[k].max() > 10 * 101325.0
    assert np.allclose(r.P[k], r.phi[k] * r.Ps[k] + (1 - r.phi[k]) * r.Pg[k], rtol=1e-12,
                       atol=1e-9)


def test_air_follows_its_isentrope_through_a_smooth_wave(air_run):
    """Without heat exchange or a gas shock, the pore gas is compressed along its
    isentrope, (Pg / P0) = (rho_g / rho_g0)^gamma.  The departure is the artificial
    viscosity's heating, shared by mass (module docstring of femhotspot.transient.gas):
    measured 0.18 % at phi = 0.94 with 200 cells (0.15 % at 400, 0.08 % with q_lin = 0);
    0.5 % bounds it.  The start-up's parcels near the piston (shocked by the impulsive
    start) are left out."""
    r, k = air_run, -1
    phi = r.phi[k]
    v = (1.0 - r.Y[k]) / (r.rhos[k] * phi)
    rho_g = r.Y[k] / ((1.0 - phi) * v)
    ratio = r.Pg[k] / (101325.0 * (rho_g / 1.177) ** 1.4)
    wave = (phi > 0.82) & (phi < 0.945)
    assert wave.sum() > 40
    assert np.all(np.abs(ratio[wave] - 1.0) < 5e-3)
    # and ahead of the wave the bed is at rest in equilibrium: gas and solid at P0
    ahead = phi < 0.81 + 1e-12
    assert ahead.sum() > 40
    assert np.all(np.abs(phi[ahead] - 0.81) < 1e-12)
    assert np.allclose(r.Pg[k][ahead], 101325.0, rtol=1e-9)


def test_pore_start_is_an_equilibrium():
    s = HMX.solid
    rho, Y, e, eg = pore_start(AIR_STP, s, 0.81)
    rhos = (1.0 - Y) * rho / 0.81
    assert float(s.pressure_from_energy(rhos, e)) == pytest.approx(101325.0, rel=1e-9)
    assert float(AIR.pressure(1.177, eg)) == pytest.approx(101325.0, rel=1e-12)
    assert rho == pytest.approx(0.81 * rhos + 0.19 * 1.177, rel=1e-15)
    assert pore_start(GasPhase(), s, 0.81) == (0.81 * s.rhos0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("kw, words", [
    (dict(density=-1.0), "GasPhase.density"),
    (dict(density=float("nan")), "GasPhase.density"),
    (dict(pressure=1e5), "in a vacuum"),
    (dict(eos="air"), "FluidEOS"),
])
def test_bad_gas_phase_is_refused(kw, words):
    with pytest.raises(InputError, match=words):
        GasPhase(**kw)


def test_gas_needs_the_numpy_path():
    with pytest.raises(InputError, match="backend='numpy'"):
        solve_piston(300.0, 1e-8, length=1e-4, ncells=10, backend="numba", gas=AIR_STP)
    with pytest.raises(InputError, match="must be a GasPhase"):
        solve_piston(300.0, 1e-8, length=1e-4, ncells=10, gas="air")
