"""The gas in the pores (femhotspot.transient.gas): the first rungs of the gas phase.

(a) a vacuum in the pores is the gas-free solver bit for bit; the mixture's energy
closes to round-off with air in the pores; the pore gas follows its isentrope through a
smooth compaction wave (to the artificial viscosity's share of heating); a bed at rest
with gas at a pressure stays at rest.
"""

import warnings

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


def test_gas_must_be_a_gas_phase():
    # (the backends' choice with a gas phase: tests/test_gas_kernel.py)
    with pytest.raises(InputError, match="must be a GasPhase"):
        solve_piston(300.0, 1e-8, length=1e-4, ncells=10, gas="air")


# --- the burn: mass from the solid to the gas ----------------------------------------

def _bed(burn, ncells=4):
    from femhotspot.transient.bed import Bed

    return Bed(HMX, 0.81, ncells, 1e-3, 1e-9, 1.0, 0.3, gas=GasPhase(burn=burn))


def _mixture_energy(bed):
    return float(bed.dm @ ((1.0 - bed.Y) * bed.e + bed.Y * bed.eg))


def test_a_pressure_free_burn_follows_the_shrinking_sphere_and_burns_out():
    """n = 0: r is constant, so R = R0 - r t and b = 1 - (1 - r t / R0)^3 exactly; the
    cell at rest then holds its products at the constant-volume explosion state
    P = P_products(rho, e) of the mixture's own density and energy."""
    from femhotspot.eos.products import HMX_JWL
    from femhotspot.transient.gas import SurfaceBurn

    r = 2.0                                  # [m/s]
    bed = _bed(SurfaceBurn(rate=r, n=0.0))
    R0 = bed.R_burn
    assert R0 == HMX.grain.R0
    seed = np.array([1e-4, 0.0, 0.0, 2e-4])  # the hot spots' reacted mass
    bed.burn(1e-9, seed, np.array([True, False, False, True]))
    assert bed.burnt[1] == 0.0 and bed.burnt[2] == 0.0
    E0, M0 = _mixture_energy(bed), float(bed.dm.sum())
    rhos0 = bed.thermo(bed.v, bed.e, bed.phi, bed.phit, bed.eg)[0].copy()
    phie0 = bed.phi - bed.phit
    ignited = np.ones(4, bool)
    dt, t = 1e-7, 0.0
    b_seed = bed.burnt.copy()
    for _ in range(20):
        bed.burn(dt, None, ignited)
        t += dt
    expect = 1.0 - (np.cbrt(1.0 - b_seed) - r * t / R0) ** 3
    assert np.allclose(bed.burnt, expect, rtol=1e-12, atol=0)
    assert np.allclose(bed.Y, bed.Y0 + (1.0 - bed.Y0) * bed.burnt, rtol=1e-14)
    # the solid keeps its density and its elastic fraction; mass and energy stay
    rhos = bed.thermo(bed.v, bed.e, bed.phi, bed.phit, bed.eg)[0]
    assert np.allclose(rhos, rhos0, rtol=1e-13)
    assert np.allclose(bed.phi - bed.phit, phie0, atol=1e-15)
    assert _mixture_energy(bed) == pytest.approx(E0, rel=1e-13, abs=1e-9)
    assert float(bed.dm.sum()) == M0
    assert bed.mass_burnt == pytest.approx(float(bed.dm @ (bed.Y - bed.Y0)), rel=1e-12)
    # burn out: gas alone, at the constant-volume explosion state
    while bed.burnt.min() < 1.0:
        bed.burn(dt, None, ignited)
    assert np.all(bed.Y == 1.0) and np.all(bed.phi == 0.0) and np.all(bed.phit == 0.0)
    rho, e_mix = 1.0 / bed.v, bed.eg
    P = bed.thermo(bed.v, bed.e, bed.phi, bed.phit, bed.eg)[4]
    assert np.allclose(P, HMX_JWL.pressure(rho, e_mix), rtol=1e-14)
    assert np.allclose(e_mix, E0 / float(bed.dm.sum()), rtol=1e-12)
    assert P.min() > 1e9                      # the heat of reaction is set free
    # a burnt cell reports its solid's last density and temperature, finite
    rhos, _, Ps, T, _ = bed.thermo(bed.v, bed.e, bed.phi, bed.phit, bed.eg)
    assert np.allclose(rhos, rhos0) and np.all(Ps == 0.0) and np.all(np.isfinite(T))


def test_a_pressure_dependent_burn_is_second_order_in_its_step():
    """n = 1: the gas the burn sets free raises Pg and so the rate (here 14 -> 160 MPa
    in 50 ns, a cell at rest); the explicit midpoint in Pg converges at second order in
    the step (observed 1.94-1.97 between 25, 50, 100 and 200 steps; Pg held at the
    step's start, the first version, gave 0.88-0.94)."""
    from femhotspot.transient.gas import SurfaceBurn

    def burnt(steps, t_end=50e-9):
        bed = _bed(SurfaceBurn(rate=30.0, pressure=1e9, n=1.0), ncells=2)
        bed.burn(1e-9, np.array([1e-3, 2e-3]), None)     # a gas to burn at
        for _ in range(steps):
            bed.burn(t_end / steps, None, np.ones(2, bool))
        return bed.burnt

    b = [burnt(n) for n in (25, 50, 100, 200)]
    d = [np.abs(x - y) for x, y in zip(b, b[1:])]
    orders = [np.log2(x / y) for x, y in zip(d, d[1:])]
    assert np.all(b[-1] > 0.01), b[-1]
    assert np.min(orders) > 1.9, orders


def test_a_burnt_cell_neither_relaxes_nor_dissipates():
    from femhotspot.transient.gas import SurfaceBurn

    bed = _bed(SurfaceBurn(rate=1e3, n=0.0))
    bed.burn(1e-9, np.array([0.0, 1e-3, 0.0, 0.0]), np.array([True, True, False, False]))
    while bed.burnt[0] < 1.0:
        bed.burn(1e-8, None, np.array([True, False, False, False]))
    assert bed.Y[0] == 1.0 and 0 < bed.burnt[1] < 1
    before = [a.copy() for a in (bed.phi, bed.phit, bed.e, bed.eg)]
    dEc = bed.relax_cells(1e-9, "trapezoid", grain=True)
    assert bed.phi[0] == 0.0 and bed.phit[0] == 0.0 and dEc[0] == 0.0
    assert bed.e[0] == before[2][0] and bed.eg[0] == before[3][0]
    assert np.all(np.isfinite(dEc))


def test_burn_needs_reacting_grains():
    from femhotspot.transient.gas import SurfaceBurn

    with pytest.raises(InputError, match="reacting grains"):
        solve_piston(300.0, 1e-8, length=1e-4, ncells=10,
                     gas=GasPhase(burn=SurfaceBurn(rate=1.0)))


@pytest.mark.parametrize("kw, words", [
    (dict(rate=0.0), "SurfaceBurn.rate"), (dict(rate=1.0, pressure=-1.0), "pressure"),
    (dict(rate=1.0, n=3.0), "in \\[0, 2\\]"), (dict(rate=float("inf")), "rate"),
])
def test_bad_burn_is_refused(kw, words):
    from femhotspot.transient.gas import SurfaceBurn

    with pytest.raises(InputError, match=words):
        SurfaceBurn(**kw)


@pytest.fixture(scope="module")
def burning_runs():
    from femhotspot.transient.gas import SurfaceBurn

    kw = dict(t_end=0.2e-6, length=0.6e-3, ncells=120, grain="fem", nr=10, snapshots=6,
              kinetics="henson", backend="numpy")
    burn = GasPhase(burn=SurfaceBurn(rate=1.0, pressure=1e9, n=1.0))
    return (solve_piston(500.0, gas=burn, **kw), solve_piston(500.0, gas=GasPhase(), **kw),
            solve_piston(500.0, **kw))


def test_a_burning_piston_run_closes_its_ledger(burning_runs):
    """A 500 m/s piston ignites the start-up parcels of a short bed (all of them are,
    start_length = 0.92 mm); their burn moves mass to the gas and the gas pushes: the
    mixture's energy still closes to round-off, and the ledger of the burn adds up."""
    r, seeds, plain = burning_runs
    for run in (r, seeds):
        assert run.energy_error < 1e-13
        dm = np.full(run.m.size, 2.0 * run.m[0])     # m: the cells' centres, a vacuum
        assert run.info["mass_burnt"] == pytest.approx(float(dm @ run.Y[-1]), rel=1e-12)
        # b never falls, and Y follows it
        assert np.all(np.diff(run.burnt, axis=0) >= 0.0)
        assert np.allclose(run.Y, run.burnt, rtol=1e-14, atol=0)
    ignited = np.isfinite(r.t_ignition)
    assert ignited.sum() > 20
    # the surface burn takes far more than the hot spots' seeds, and the gas pushes
    assert r.burnt[-1][ignited].max() > 10 * seeds.burnt[-1].max() > 0.0
    # the products' pressure is a fair part of the bed's (0.76 against 3.9 GPa here)
    assert r.Pg[-1].max() > 0.1 * plain.P[-1].max()
    assert not np.allclose(r.u[-1], plain.u[-1], rtol=1e-3)
    # the burnt mass carried its energy into the gas: the products' heat is the EOS's
    assert r.info["energy_carried"] != 0.0


# --- (b) the gas alone: the scheme against the exact Riemann solution -----------------


def _gas_column(eos, rho, P, n, length, up, t_end, right="open"):
    """A bed whose every cell is gas alone (burnt out), at (rho, P) and at rest, driven
    by a piston at speed ``up`` [m/s] (negative: withdrawing; the controller is given
    the history directly, as solve_piston refuses a piston that pulls) to t_end [s].
    Returns the cell centres x [m], rho, u, P and the run's energy error."""
    from femhotspot.transient.bed import Bed
    from femhotspot.transient.boundary import resolve_boundary
    from femhotspot.transient.controller import Controller
    from femhotspot.transient.steppers import NumpyStepper

    bed = Bed(HMX, 0.81, n, length, 1e-9, 1.0, 0.3,
              gas=GasPhase(eos, density=rho, pressure=P))
    bed.Y[:], bed.phi[:], bed.phit[:], bed.e[:] = 1.0, 0.0, 0.0, 0.0
    bed.ghost = (np.full(n, HMX.solid.rhos0), np.full(n, HMX.solid.Ts0))
    bed.dm[:] = rho * length / n
    bed.mnode[1:-1] = 0.5 * (bed.dm[1:] + bed.dm[:-1])
    bed.mnode[0] = bed.mnode[-1] = 0.5 * bed.dm[0]
    bed.v[:], bed.eg[:] = 1.0 / rho, eos.energy(rho, P)
    rb = resolve_boundary(right)
    ctrl = Controller(bed, None, lambda t: up, t_end, 2, False, False, None, rb)
    ctrl.run(lambda: NumpyStepper(bed, True, "trapezoid", rb, 0.4, False), True)
    x = 0.5 * (bed.x[1:] + bed.x[:-1])
    Pn = bed.thermo(bed.v, bed.e, bed.phi, bed.phit, bed.eg)[4]
    return x, 1.0 / bed.v, 0.5 * (bed.u[1:] + bed.u[:-1]), Pn, ctrl.err


@pytest.mark.parametrize("name, up, wall, P0", [
    ("air", 200.0, 0.0, 1e5),          # a piston's shock
    ("air", -100.0, 0.0, 1e5),         # a withdrawing piston's rarefaction
    ("water", 100.0, 0.0, 1e5),        # a stiffened gas (P_inf = 6e8 Pa)
    ("water", -30.0, 0.0, 1e8),
    ("air", 0.0, -150.0, 1e5),         # the other family: the right end pushes
])
def test_the_gas_alone_converges_to_the_exact_riemann_solution(name, up, wall, P0):
    """Rung (b): cells of gas alone (the burnt-out state) driven by a piston, against the
    exact solution (femhotspot.eos.riemann: the piston problem is the Riemann problem of
    the gas at rest and its mirror image moving at twice the piston's speed).  The L1
    error of the density falls at first order (a discontinuity or a kink in the
    solution: the observed orders are 0.8-1.2 between 100, 200 and 400 cells), the
    plateau between piston and wave holds the star pressure to 5e-4 at 400 cells
    (measured 1.4e-5 to 3.4e-5 on its half away from the wave), and the energy closes to
    round-off."""
    from femhotspot.eos.products import StiffenedGas
    from femhotspot.eos.riemann import riemann, riemann_sample
    from femhotspot.transient.boundary import Velocity

    eos = AIR if name == "air" else StiffenedGas(gamma=4.4, P_inf=6e8, name="water")
    rho = 1.0 if name == "air" else 1000.0
    c = float(eos.sound_speed(rho, eos.energy(rho, P0)))
    L = 1.0
    t_end = 0.6 * L / (c + 2.0 * abs(up + wall))
    if wall == 0.0:
        sol = riemann((rho, 2.0 * up, P0), (rho, 0.0, P0), eos)
        right, origin = "open", 0.0
    else:
        sol = riemann((rho, 0.0, P0), (rho, 2.0 * wall, P0), eos)
        right, origin = Velocity(wall), L
    errs = []
    for n in (100, 200, 400):
        x, r, u, P, err = _gas_column(eos, rho, P0, n, L, up, t_end, right)
        re, ue, pe = riemann_sample(sol, (x - origin) / t_end)
        errs.append(float(np.mean(np.abs(r - re))) / rho)
        assert err < 1e-14
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 0.75) & (orders < 1.3)), orders
    star = np.flatnonzero(np.abs(pe - sol.P_star) <= 1e-12 * abs(sol.P_star))
    # the half of the plateau away from the wave (a rarefaction's tail, a kink, rounds
    # off over tens of cells), 5 cells off the piston or the moving end
    inner = star[5:star.size // 2] if wall == 0.0 else star[star.size // 2:-5]
    assert inner.size > 10
    assert np.max(np.abs(P[inner] / sol.P_star - 1.0)) < 5e-4


# --- (d) the end of the run: a steady detonation at the products' CJ speed ------------
# --- (e) and its run distance under refinement ----------------------------------------

PROMPT_CELLS = (225, 450, 900)


@pytest.fixture(scope="module")
def prompt_runs():
    """The prompt case of benchmarks/bench_run_distance.py on three grids: 1000 m/s,
    ramped smoothly over 20 ns, into HMX at 81 % of 1900 kg/m3 whose ignited grains burn
    fast (SurfaceBurn 100 m/s at 1 GPa, n = 1: a reaction zone of ~10 cells, so that the
    detonation settles within a 1.5 mm bed), Henson's kinetics in FE P1 hot spots (nr
    10), 0.22 us, 111 snapshots; cells of 6.7, 3.3, 1.7 um.  On the default backend,
    as a user runs it: compiled where numba is installed (~30 s in all on one thread,
    against ~65 s on the numpy path, whose steps tests/test_gas_kernel.py holds to
    round-off); the summaries the tests below read are the numpy path's to 1e-6 of the
    run distance and 5e-6 of the detonation speed (measured)."""
    from femhotspot.transient import ramp
    from femhotspot.transient.gas import SurfaceBurn

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # the first step's pace
        return {n: solve_piston(ramp(1000.0, 20e-9, smooth=True), t_end=0.22e-6,
                                length=1.5e-3, ncells=n, grain="fem", nr=10, snapshots=111,
                                kinetics="henson", backend="auto",
                                gas=GasPhase(burn=SurfaceBurn(rate=100.0, pressure=1e9,
                                                              n=1.0)))
                for n in PROMPT_CELLS}


@pytest.mark.xdist_group("prompt_runs")
def test_a_burning_bed_runs_to_the_chapman_jouguet_detonation(prompt_runs):
    """Rung (d): the prompt case's wave (its coarsest grid), its speed measured with no
    reference speed (femhotspot.transient.detonation), is the Chapman-Jouguet speed of
    the products' JWL at the bed's density, found independently
    (femhotspot.eos.products.chapman_jouguet: 7462 m/s at 81 % of 1900 kg/m3), within
    1 % (measured -0.37 %); the ZND spike stands above the CJ pressure; the mixture's
    energy closes to round-off throughout; gas alone behind the front."""
    from femhotspot.eos.products import chapman_jouguet

    r = prompt_runs[PROMPT_CELLS[0]]
    s = r.summary()
    cj = chapman_jouguet(HMX_JWL, 0.81 * HMX.solid.rhos0)
    assert s["detonated"] and s["detonation_note"] == ""
    assert s["detonation_speed"] == pytest.approx(cj.D, rel=0.01)
    assert 0.0 < s["run_distance"] < 1.5e-3 and 0.0 < s["time_to_detonation"] < 0.22e-6
    assert s["peak_pressure"] > cj.P
    assert r.energy_error < 1e-13
    # burnt out behind the front: gas alone near the piston
    assert r.burnt[-1][:20].min() == 1.0 and np.all(r.phi[-1][:20] == 0.0)


def _assert_converges(sums):
    """Three grids' summaries (coarse first): all detonate, and the run distance and
    the time converge monotonically at an observed order >= 0.8, the finest within
    2 % of the first-order Richardson limit 2 q3 - q2."""
    assert all(s["detonated"] for s in sums), [s["detonation_note"] for s in sums]
    for key in ("run_distance", "time_to_detonation"):
        q = [s[key] for s in sums]
        d1, d2 = q[0] - q[1], q[1] - q[2]
        assert abs(d1) > abs(d2) > 0.0 and d1 * d2 > 0.0, (key, q)
        assert np.log2(abs(d1) / abs(d2)) >= 0.8, (key, q)
        assert abs(q[2] / (2.0 * q[2] - q[1]) - 1.0) < 0.02, (key, q)


@pytest.mark.xdist_group("prompt_runs")
def test_the_run_distance_converges_with_the_grid(prompt_runs):
    """Rung (e): the prompt case's run distance and time to detonation (where the lead
    front, read after every step, first runs at 90 % of the detonation speed) converge
    monotonically under halving of the cells, at an observed order of at least 0.8 (the
    scheme is first order at the captured shock that leads the run; measured 3.1 for
    the distance, 2.2 for the time: 0.2685, 0.2618, 0.2610 mm; 69.95, 68.81, 68.57 ns;
    1800 cells give 0.2615 mm, 68.59 ns, within 0.2 % of 900), and the finest grid lies
    within 2 % of the first-order Richardson limit 2 q3 - q2 (the conservative one;
    measured 0.31 % and 0.35 %).  Before, with the burn after the step and the run's end
    read off the snapshots, the grids gave 0.2804, 0.2661, 0.2644 mm: the split's
    first-order error, and the snapshots' spacing (up to 4 %), not the grid's.  The
    detonation speed is the same on the three grids to 0.05 %."""
    sums = [prompt_runs[n].summary() for n in PROMPT_CELLS]
    _assert_converges(sums)
    D = [s["detonation_speed"] for s in sums]
    assert max(D) / min(D) - 1.0 < 5e-4, D


@pytest.mark.xdist_group("prompt_runs")
def test_the_run_distance_does_not_depend_on_the_snapshots(prompt_runs):
    """The run's end is read off the fronts of every step (PistonResult.fronts_history):
    the prompt case's coarsest grid stored in 41 snapshots instead of 111 gives the same
    run distance and time within 0.5 % (measured 0.06 % and 0.02 %; read off the
    snapshots, as without the per-step fronts, the two differ by 4 %: 0.2674 against
    0.2566 mm)."""
    import dataclasses

    from femhotspot.transient import ramp
    from femhotspot.transient.gas import SurfaceBurn

    fine = prompt_runs[PROMPT_CELLS[0]]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        sparse = solve_piston(ramp(1000.0, 20e-9, smooth=True), t_end=0.22e-6,
                              length=1.5e-3, ncells=PROMPT_CELLS[0], grain="fem", nr=10,
                              snapshots=41, kinetics="henson", backend="auto",
                              gas=GasPhase(burn=SurfaceBurn(rate=100.0, pressure=1e9,
                                                            n=1.0)))
    h = sparse.fronts_history
    assert h.shape == (5, sparse.steps + 1) and np.all(np.diff(h[0]) > 0.0)
    a, b = fine.summary(), sparse.summary()
    for key in ("run_distance", "time_to_detonation"):
        assert b[key] == pytest.approx(a[key], rel=5e-3), key
    # without the per-step fronts the summary reads the snapshots
    old = dataclasses.replace(sparse, fronts_history=None).summary()
    assert old["detonated"] and old["run_distance"] != b["run_distance"]


@pytest.mark.long
@pytest.mark.skipif(not __import__("os").environ.get("FEMHOTSPOT_LONG"),
                    reason="~10 min: FEMHOTSPOT_LONG=1 python -m pytest -m long")
def test_the_run_up_case_converges_with_the_grid():
    """Rung (e) for a run-up of millimetres (benchmarks/bench_run_distance.py --case
    runup: 500 m/s ramped over 20 ns, a burn of 10 m/s at 1 GPa, 12 mm of bed, 2 us) on
    1000, 2000 and 4000 cells (2.1 to 8.3 per compaction length): the run distance and
    the time converge monotonically, at an observed order of at least 0.8, the finest
    grid within 2 % of the first-order Richardson limit (measured 2.4303, 2.4101,
    2.4068 mm, order 2.6, 0.14 %; 590.9, 587.2, 586.2 ns, order 1.9, 0.17 %).  The peak
    pressure is the ZND spike's, 1.69 times the CJ pressure on the three grids, not the
    reflection off the far wall at the window's end (4.5-4.9 times)."""
    from femhotspot.eos.products import chapman_jouguet
    from femhotspot.transient import ramp
    from femhotspot.transient.gas import SurfaceBurn

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        sums = [solve_piston(ramp(500.0, 20e-9, smooth=True), t_end=2e-6, length=12e-3,
                             ncells=n, grain="fem", nr=10, snapshots=81, kinetics="henson",
                             backend="numpy",
                             gas=GasPhase(burn=SurfaceBurn(rate=10.0, pressure=1e9,
                                                           n=1.0))).summary()
                for n in (1000, 2000, 4000)]
    _assert_converges(sums)
    cj = chapman_jouguet(HMX_JWL, 0.81 * HMX.solid.rhos0)
    assert all(1.0 < s["peak_pressure"] / cj.P < 2.0 for s in sums), sums


def test_below_ignition_the_burning_bed_stays_inert():
    """The same bed under a weak piston (30 m/s, the two-wave regime: hot spots below
    800 K in the window): nothing ignites, the hot spots' reacted mass alone enters the
    gas (1e-8 of the solid), no detonation is claimed, and the note says why.  (With
    Henson's kinetics every single-wave piston, >= 106 m/s, ignites the start-up's
    parcels within 0.2 us.)"""
    from femhotspot.transient.gas import SurfaceBurn

    r = solve_piston(30.0, t_end=0.2e-6, length=0.3e-3, ncells=60, grain="fem", nr=10,
                     snapshots=6, kinetics="henson", backend="numpy", omega_speed=748.17,
                     gas=GasPhase(burn=SurfaceBurn(rate=100.0, pressure=1e9, n=1.0)))
    s = r.summary()
    assert not np.isfinite(r.t_ignition).any()
    assert 0.0 < r.burnt.max() < 1e-6
    assert s["detonated"] is False and s["detonation_speed"] is None
    assert "nothing burns" in s["detonation_note"]
    # a run without a gas phase has no detonation keys
    assert "detonated" not in solve_piston(300.0, t_end=1e-8, length=1e-4, ncells=15,
                                           backend="numpy").summary()


# --- what users get: configuration keys, the CLI, the files ----------------------------

def test_gas_keys_in_a_configuration_and_the_cli(tmp_path, capsys):
    """piston.gas and its keys run the gas phase from a TOML file or the CLI; the run's
    config.toml reruns it; the ParaView series and the result carry the gas fields;
    keys that need a gas phase are refused without one."""
    import meshio

    from femhotspot.cli import main
    from femhotspot.config import load_config, save_config
    from femhotspot.transient import PistonResult, solve_piston_config

    out = tmp_path / "run"
    code = main(["piston", "--up", "300", "--t-end", "5e-8", "--length", "3e-4",
                 "--ncells", "60", "--snapshots", "3", "--gas", "air", "--gas-density",
                 "1.177", "--gas-pressure", "101325", "--out", str(out), "--quiet"])
    assert code == 0
    r = PistonResult.load(out / "result.npz")
    assert r.info["gas"] == "air" and r.Pg is not None and r.Pg[-1].max() > 101325.0
    assert r.fronts_history.shape == (5, r.steps + 1)
    # a damaged per-step history is refused on load
    bad = tmp_path / "bad.npz"
    import dataclasses

    dataclasses.replace(r, fronts_history=r.fronts_history[:4]).save(bad)
    with pytest.raises(InputError, match="'fronts_history' must have 5 rows"):
        PistonResult.load(bad)
    cfg = load_config(out / "config.toml")
    assert (cfg.piston.gas, cfg.piston.gas_density, cfg.piston.gas_pressure) == (
        "air", 1.177, 101325.0)
    again = solve_piston_config(cfg)
    assert np.array_equal(again.Pg, r.Pg) and np.array_equal(again.P, r.P)
    # the summary line says what the run to detonation came to
    capsys.readouterr()
    assert main(["piston", "--config", str(out / "config.toml"), "--out",
                 str(tmp_path / "again")]) == 0
    assert "no detonation: nothing burns" in capsys.readouterr().out
    vtu = sorted((out / "piston_series").glob("*.vtu"))[-1]
    mesh = meshio.read(vtu)
    assert np.allclose(mesh.point_data["Pg"], r.Pg[-1])
    assert set(("Y", "burnt")) <= set(mesh.point_data)
    # a configuration without gas writes no gas keys (old sweep ids stay)
    plain = tmp_path / "plain.toml"
    save_config(load_config(None, ["piston.t_end=1e-8"]), plain)
    assert "gas" not in plain.read_text()
    for bad, words in ((["piston.burn_rate=1.0"], "without a gas phase"),
                       (['piston.gas="xenon"'], "one of air, hmx-jwl"),
                       (['piston.gas="air"', "piston.burn_n=1.5"], "set burn_rate too")):
        with pytest.raises(InputError, match=words):
            load_config(None, ["piston.t_end=1e-8", *bad])


# --- (c) a manufactured solution, and a smooth one: the scheme's observed order ---------

@pytest.mark.parametrize("gas, burn", [(HMX_JWL, 0.0), (AIR, 0.0), (None, 0.0),
                                       (HMX_JWL, 20.0)],
                         ids=["products", "air", "gas-free", "burning"])
def test_a_manufactured_solution_converges_at_second_order(gas, burn):
    """Rung (c): the manufactured fields of femhotspot.transient.manufactured (every
    term of the bed's equations at work: both phases' shares of the work, the
    compaction against the gas with its work on it, the yield relaxation, and a surface
    burn of 20 m/s moving mass and energy to the gas, Y from 0.01 to 0.057) are
    recovered at the scheme's design order.  Measured between 50, 100 and 200 cells at
    a fixed CFL number (0.23), in the max norm: 2.00-2.10 for x, u, phi, phit, e and eg
    with the products, air or no gas in the pores, and with the burn (the grid is in
    the asymptotic range from 50 cells on); 1.9 is required of every field.  (With the
    burn after the step, the first version's split, the burning case fell to first
    order.)"""
    from femhotspot.transient.manufactured import Manufactured, observed_orders

    runs = [Manufactured(gas=gas, burn_rate=burn).run(n) for n in (50, 100, 200)]
    orders = observed_orders(runs)
    assert set(orders) == {"x", "u", "phi", "phit", "e"} | ({"eg"} if gas else set())
    for key, p in orders.items():
        assert min(p) > 1.9, (key, p, runs)
    assert all(r["cfl"] < 0.3 for r in runs)


@pytest.mark.parametrize("kw, words", [
    (dict(gas="air"), "must be a FluidEOS"),
    (dict(Y=0.0), r"Y = 0.0 must be a gas mass fraction in \(0, 0.5\)"),
    (dict(gas=None, burn_rate=5.0), "burns into a gas"),
    (dict(burn_rate=2000.0), "grains burn out before t_end"),
    (dict(length=-1.0), r"length must be a finite number > 0 \[m\]"),
    (dict(viscosity=(1.0,)), r"two numbers >= 0, \(q_quad, q_lin\)"),
    (dict(phi0=0.95), r"0 < phi - phit < kap = 0.03 fails"),
    (dict(phi0=0.5), r"outside \(0.655, 1\)"),
])
def test_a_manufactured_solution_refuses_what_it_cannot_be(kw, words):
    from femhotspot.transient.manufactured import Manufactured

    with pytest.raises(InputError, match=words):
        Manufactured(**kw)


def test_a_manufactured_solution_sees_a_defect_of_a_thousandth(monkeypatch):
    """The test above can fail: a compaction rate 0.1 % too large in the scheme (the
    sources keep the true one) leaves an error that no longer falls with the cell
    (observed orders 0.57 for phi and 0.38 for e between 100 and 200 cells)."""
    from femhotspot.transient import scheme
    from femhotspot.transient.manufactured import Manufactured, observed_orders

    true_rate = scheme.compaction_rate

    def off(*a):
        g, dg, dPs = true_rate(*a)
        return 1.001 * g, 1.001 * dg, dPs

    monkeypatch.setattr(scheme, "compaction_rate", off)
    orders = observed_orders([Manufactured().run(n) for n in (50, 100, 200)])
    assert min(orders["phi"]) < 1.0 and min(orders["e"]) < 1.0, orders


def test_a_smooth_two_phase_wave_converges_at_second_order():
    """A smoothly ramped 300 m/s piston (50 ns) into a bed with air at 1 bar: the
    compaction wave, and the gas compressed in it, are smooth, so the scheme's second
    order (Strang-split trapezoidal relaxation, the limited viscosity) must show in the
    two-phase fields too, with the solver's own start and its limited viscosity.  The L1
    differences of successive grids (100, 200, 400 cells, compared by mass on the
    coarse cells) fall at the observed order p = log2(e1 / e2): measured 2.17 for phi
    and 1.96 for the gas pressure; 1.8 is required."""
    from femhotspot.transient import ramp

    runs = {n: solve_piston(ramp(300.0, 50e-9, smooth=True), t_end=0.15e-6,
                            length=0.6e-3, ncells=n, backend="numpy", snapshots=2,
                            gas=AIR_STP) for n in (100, 200, 400)}

    def coarse(n, key, f):
        return getattr(runs[n], key)[-1].reshape(-1, f).mean(axis=1)

    for key in ("phi", "Pg"):
        e1 = np.mean(np.abs(coarse(100, key, 1) - coarse(200, key, 2)))
        e2 = np.mean(np.abs(coarse(200, key, 2) - coarse(400, key, 4)))
        assert np.log2(e1 / e2) > 1.8, (key, e1, e2)
    assert all(r.energy_error < 1e-13 for r in runs.values())


def test_a_sweep_of_burning_runs_draws_its_pop_plot(tmp_path):
    """Sweep rows with detonations give run distance and time to detonation against
    piston speed on log-log axes, one line per group (here R0), the cases that did not
    detonate left out; rows without detonation keys draw no such figure."""
    from femhotspot.plot.sweep import sweep_figures

    rows = []
    for R0, scale in ((5e-5, 1.0), (2.5e-5, 0.5)):
        for up, x in ((500.0, 8e-3), (800.0, 3e-3), (1200.0, 1e-3)):
            rows.append({"status": "ok", "up": up, "grain.R0": R0,
                         "wave_speed": 1e3, "run_distance": scale * x,
                         "time_to_detonation": scale * x / 5e3})
    rows.append({"status": "ok", "up": 300.0, "grain.R0": 5e-5, "wave_speed": 900.0,
                 "run_distance": None, "time_to_detonation": None})
    names = sweep_figures(rows, ["up", "grain.R0"], tmp_path)
    assert "detonation_vs_up.png" in names
    assert (tmp_path / "detonation_vs_up.png").stat().st_size > 10_000
    plain = [{k: v for k, v in r.items() if "detonation" not in k and k != "run_distance"}
             for r in rows]
    (tmp_path / "p").mkdir()
    assert "detonation_vs_up.png" not in sweep_figures(plain, ["up", "grain.R0"],
                                                       tmp_path / "p")


# --- the start-up: where and when the first parcel ignites, under refinement ----------

def test_a_ramped_start_ignites_at_a_grid_converged_time():
    """With a resolved ramp (1000 m/s reached smoothly in 20 ns) the first ignition
    (Henson's kinetics, the parcel at the piston face) converges with the grid at first
    order: 11.04, 10.43, 10.14 ns on cells of 6.7, 3.3, 1.7 um (observed order 1.09;
    9.99 ns at 0.8 um), where the burn and so the run to detonation begin.  An impulsive
    start's first ignition has no limit but zero (1.86, 1.23, 0.86 ns: the face cell's
    start-up shock, one cell thick, heats it faster the finer the cell): a grid's
    answer, not the bed's; a real piston has a rise, and the ignition time is its."""
    from femhotspot.transient import ramp

    def first(up, n):
        r = solve_piston(up, t_end=20e-9, length=0.3e-3, ncells=n, grain="fem", nr=10,
                         snapshots=3, kinetics="henson")
        assert int(np.nanargmin(r.t_ignition)) == 0       # the piston face's parcel
        return float(np.nanmin(r.t_ignition))

    ramped = [first(ramp(1000.0, 20e-9, smooth=True), n) for n in (45, 90, 180)]
    d1, d2 = ramped[0] - ramped[1], ramped[1] - ramped[2]
    assert d1 > d2 > 0.0 and np.log2(d1 / d2) > 0.8
    # the limit (Richardson, first order) is within 3 % of the finest grid's
    assert abs((2 * ramped[2] - ramped[1]) / ramped[2] - 1.0) < 0.03
    sudden = [first(1000.0, n) for n in (45, 90, 180)]
    assert sudden[0] > sudden[1] > sudden[2] and sudden[2] < 0.5 * sudden[0]
    assert sudden[2] < 0.1 * ramped[2]


def test_a_sweep_of_gas_runs_tabulates_their_run_to_detonation():
    """A sweep's rows (summary.csv) carry the detonation keys when its piston cases ran
    with a gas phase (they were left out, and the Pop plot with them), and a
    sensitivity study may ask for them."""
    from femhotspot.config import load_config
    from femhotspot.studies.sensitivity import _check_solver_outputs
    from femhotspot.studies.sweep import DETONATION_KEYS, sweep

    base = load_config(None, ["piston.t_end=2e-8", "piston.length=2e-4",
                              "piston.ncells=40", "piston.snapshots=3",
                              'piston.gas="air"', "piston.gas_density=1.177",
                              "piston.gas_pressure=101325"])
    res = sweep({"up": [300.0, 400.0]}, base)
    rows = res.rows()
    assert all(r["status"] == "ok" for r in rows)
    assert set(DETONATION_KEYS) <= set(rows[0])
    assert rows[0]["detonated"] is False and "nothing burns" in rows[0]["detonation_note"]
    _check_solver_outputs(["run_distance", "detonation_speed"], base)
    with pytest.raises(InputError):
        _check_solver_outputs(["run_distance"], load_config(None, ["piston.t_end=2e-8"]))

