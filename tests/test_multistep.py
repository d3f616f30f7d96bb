"""Rate laws of several progress variables: SequentialRate (a chain of first-order
steps, the form of McGuire-Tarver's scheme) through the implicit reacting grain.

The checks: the isothermal extents against their closed form with the observed orders
of TR-BDF2 (2) and backward Euler (1); an adiabatic explosion with an endothermic first
step against a stiff quadrature of its ODEs; the energy ledger, which counts the
released heat; a chain whose second step never runs against the one-step law on the
scalar path (the same steps, the same result to round-off); and the refusals.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import femhotspot as fh
from femhotspot.errors import InputError
from femhotspot.grain import Enthalpy, build
from femhotspot.grain.ignition import hotspot_ignition
from femhotspot.grain.reaction import (
    ActivationVolumeRate,
    ArrheniusRate,
    CheckedRateLaw,
    RateLaw,
    Reaction,
    SequentialRate,
    react,
    react_backend,
)
from femhotspot.material.kinetics import KINETICS, RGAS

HMX = fh.HMX
CV = HMX.solid.Cv
KIN = KINETICS["henson"]
TA = KIN.E / RGAS


def _isothermal(dlambda: float, scheme: str):
    """Two steps at 600 K with k1 = 1e3, k2 = 3e3 [1/s] and no heat (q = 0), over 1 ms;
    the largest nodal error of (x1, x2) against the closed form."""
    T, Ta, k1, k2, t = 600.0, 1e4, 1e3, 3e3, 1e-3
    rl = SequentialRate(lnZ=(math.log(k1) + Ta / T, math.log(k2) + Ta / T), Ta=(Ta, Ta),
                        heat=(0.3, 0.7))
    model = build("fem", 8, "P1").lumped()
    law = Enthalpy(Ts0=T, Cv=CV, Tm=2000.0, qm=2e5, melting=False)
    rx = Reaction(q=0.0, lnZ=0.0, Ta=1.0, order=1.0, law=rl, dlambda=dlambda)
    n = model.s.size
    theta, lam, info = react(model, np.zeros(n), np.zeros((n, 2)), t, 1.0, law, rx,
                             scheme=scheme, backend="numpy")
    x1 = 1.0 - math.exp(-k1 * t)
    x2 = x1 - k1 / (k2 - k1) * (math.exp(-k1 * t) - math.exp(-k2 * t))
    assert np.all(theta == 0.0)          # no heat: the temperature stays put
    return float(np.abs(lam - [x1, x2]).max())


@pytest.mark.parametrize("scheme, order", [("trbdf2", 2.0), ("euler", 1.0)])
def test_isothermal_extents_converge_at_the_schemes_order(scheme, order):
    """Halving the step control's dlambda halves the steps; the error falls as h^order
    (observed 1.96 / 1.98 and 0.98 / 0.99), and TR-BDF2 at the default 0.02 is within
    2e-5 of the closed form (measured 1.2e-5)."""
    errs = [_isothermal(d, scheme) for d in (0.02, 0.01, 0.005)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - order) < 0.15), (errs, orders)
    if scheme == "trbdf2":
        assert errs[0] < 2e-5


def test_an_adiabatic_chain_explodes_as_its_ode():
    """A uniform adiabatic sphere at 600 K with an endothermic first step (-0.2 q) and an
    exothermic second (1.2 q): the time at which half the mass has reached the final
    products ("local" criterion on x2) is the Radau solution of the lumped ODEs within
    0.1 % (measured 0.017 %), and the ledger H - q released is conserved to 1e-10 of
    its scale (measured 5e-12)."""
    rl = SequentialRate(lnZ=(KIN.lnZ, KIN.lnZ - 1.0), Ta=(TA, 0.9 * TA), heat=(-0.2, 1.2))
    T0 = 600.0
    r = hotspot_ignition(T0, 10e-6, 10e-6, T_ambient=T0, kinetics=KIN, nr=8, t_end=1e4,
                         tol=1e-14, rate_law=rl, criterion="local")
    q = KIN.Q / CV
    law = Enthalpy(Ts0=HMX.grain.Tm, Cv=CV, Tm=HMX.grain.Tm, qm=HMX.grain.qm)
    theta0 = float(law.enthalpy(T0, 1.0))

    def rhs(t, y):
        x = y[None, :]
        T = law.temperature(np.array([theta0 + q * float(rl.released(x)[0])]))
        return rl.rate(T, x)[0]

    def half_products(t, y):
        return y[1] - 0.5

    half_products.terminal = True
    ode = solve_ivp(rhs, (0.0, 1e4), [0.0, 0.0], method="Radau", rtol=1e-11, atol=1e-14,
                    events=half_products)
    exact = float(ode.t_events[0][0])
    assert r.ignited and abs(r.t_ignition / exact - 1.0) < 1e-3, (r.t_ignition, exact)
    X = r.info["progress"]
    assert X.shape == (r.t.size, r.r.size, 2)
    assert np.array_equal(r.reacted, X[..., 1])
    assert np.all(X[..., 0] >= X[..., 1] - 1e-12)        # x1 >= x2: mass in order
    scale = max(np.max(np.abs(r.energy)), KIN.Q)
    assert np.ptp(r.energy) <= 1e-10 * scale


def test_a_chain_whose_second_step_never_runs_is_the_one_step_law():
    """Step 2 with Z = e^-50 1/s and no heat: a conducting 1100 K hot spot in a 300 K
    sphere takes the same steps through the vector path as ArrheniusRate through the
    scalar one (188 each), ignites ("runaway") at the same time to 1e-12 and holds the
    same temperatures to 1e-9 K (measured 7e-16, 4e-12 K: the local solves' products
    are rounded in another order)."""
    kw = dict(kinetics=KIN, nr=16, tol=1e-13, criterion="runaway")
    a = hotspot_ignition(1100.0, 2e-6, 20e-6, 300.0,
                         rate_law=SequentialRate((KIN.lnZ, -50.0), (TA, TA), (1.0, 0.0)),
                         **kw)
    b = hotspot_ignition(1100.0, 2e-6, 20e-6, 300.0, rate_law=ArrheniusRate(KIN.lnZ, TA),
                         **kw)
    assert a.ignited and b.ignited
    assert a.info["substeps"] == b.info["substeps"]
    assert abs(a.t_ignition / b.t_ignition - 1.0) < 1e-12
    assert a.T.shape == b.T.shape and np.abs(a.T - b.T).max() < 1e-9
    assert np.all(a.info["progress"][..., 1] < 1e-12)


def test_sequential_rate_local_solve_is_the_root_and_its_derivative():
    """The forward substitution solves x - a = h rate(T, x) to round-off, its
    d released / dT is the central difference (rtol 1e-6), and the rate's Jacobian
    the difference in each variable."""
    rng = np.random.default_rng(7)
    rl = SequentialRate((KIN.lnZ, KIN.lnZ + 2.0, KIN.lnZ - 3.0), (TA, 0.8 * TA, 1.1 * TA),
                        (-0.1, 0.4, 0.7))
    x1 = rng.uniform(0, 0.6, 300)
    a = np.stack([x1, x1 * rng.uniform(0, 1, 300), x1 * rng.uniform(0, 0.3, 300)], -1)
    T = rng.uniform(500, 900, 300)
    h = 10 ** rng.uniform(-5, -1, 300)
    x, dR = rl.local_solve(a, h, T)
    # the residual's round-off is that of x times (1 + h k)
    hk = h[:, None] * rl._k(T)
    assert (np.abs(x - a - h[:, None] * rl.rate(T, x)) / (1.0 + hk)).max() < 1e-14
    dT = 1e-5 * T       # truncation 2e-8, round-off 1e-8 (relative)
    up = rl.released(rl.local_solve(a, h, T + dT)[0])
    dn = rl.released(rl.local_solve(a, h, T - dT)[0])
    assert np.allclose(dR, (up - dn) / (2 * dT), rtol=1e-6, atol=1e-12)
    # the Jacobian of the rate: finite differences in each variable
    _, J = rl.derivative(T, x)
    for j in range(3):
        e = np.zeros(3)
        e[j] = 1e-6
        fd = (rl.rate(T, x + e) - rl.rate(T, x - e)) / 2e-6
        assert np.allclose(J[..., j], fd, rtol=1e-7, atol=1e-3)


def test_sequential_rate_bad_input():
    with pytest.raises(InputError, match="must sum to 1"):
        SequentialRate((1.0, 2.0), (1e4, 1e4), (0.5, 0.6))
    with pytest.raises(InputError, match="one of each per step"):
        SequentialRate((1.0, 2.0), (1e4,), (0.5, 0.5))
    with pytest.raises(InputError, match="at least 2 steps"):
        SequentialRate((1.0,), (1e4,), (1.0,))
    with pytest.raises(InputError, match=r"Ta = .* must be > 0"):
        SequentialRate((1.0, 2.0), (1e4, 0.0), (0.5, 0.5))
    rl = SequentialRate((KIN.lnZ, KIN.lnZ), (TA, TA), (0.5, 0.5))
    model = build("fem", 8, "P1").lumped()
    law = Enthalpy(Ts0=300.0, Cv=CV, Tm=520.0, qm=2.08e5)
    rx = Reaction(q=1000.0, lnZ=0.0, Ta=1.0, order=1.0, law=rl)
    n = model.s.size
    with pytest.raises(InputError, match=r"2 progress variable\(s\), so it must be \(9, 2\)"):
        react(model, np.zeros(n), np.zeros(n), 1e-3, 1.0, law, rx)
    # a chain runs compiled (the kernel's SEQUENTIAL law); a RateLaw subclass of one's
    # own does not, and backend="numba" says so
    assert react_backend(model, law, rate_law=rl) == (
        "numba" if fh._jit.HAVE_NUMBA else "numpy")

    class Own(RateLaw):
        def rate(self, T, lam):
            return np.zeros_like(T)

        def derivative(self, T, lam):
            return np.zeros_like(T), np.zeros_like(T)

    assert react_backend(model, law, rate_law=CheckedRateLaw(Own())) == "numpy"
    if fh._jit.HAVE_NUMBA:
        with pytest.raises(InputError, match="a RateLaw subclass runs the numpy path"):
            react_backend(model, law, backend="numba", rate_law=CheckedRateLaw(Own()))


# ------------------------------------------------- a rate law in the marching solvers
def test_a_rate_law_object_runs_the_coupled_wave():
    """solve_wave(rate_law=...): ArrheniusRate of the preset's constants is the preset
    run to the bit (the compiled reacting kernel both times); a chain whose second step
    never runs, judged by the hottest node ("runaway", 2500 K), runs compiled too and
    ignites at the same time to 1e-12 with the same grain temperatures to 1e-9 K
    (measured 2e-16, 9e-12 K), its ledger closing to 1e-10 as the preset's."""
    kw = dict(up=400.0, grain="fem", nr=50, kinetics="henson", ignition="runaway",
              ignition_threshold=2500.0)
    preset = fh.solve_wave(**kw)
    same = fh.solve_wave(**kw, rate_law=ArrheniusRate(KIN.lnZ, TA))
    chain = fh.solve_wave(**kw, rate_law=SequentialRate((KIN.lnZ, -50.0), (TA, TA),
                                                        (1.0, 0.0)))
    sp, ss, sc = preset.summary(), same.summary(), chain.summary()
    assert sp["ignited"] and sp["t_ignition"] == ss["t_ignition"]
    assert np.array_equal(preset.T, same.T)
    assert chain.info["grain_backend"] == ("numba" if fh._jit.HAVE_NUMBA else "numpy")
    assert sc["ignited"] and abs(sc["t_ignition"] / sp["t_ignition"] - 1.0) < 1e-12
    assert chain.T.shape == preset.T.shape and np.abs(chain.T - preset.T).max() < 1e-9
    assert chain.reacted.shape == preset.reacted.shape
    assert chain.info["ledger_error_max"] < 1e-10


def test_a_rate_law_object_runs_the_piston():
    """solve_piston(rate_law=...): a chain whose second step follows the first at once
    (Z = e^60 1/s, all heat in the first) ignites the same 96 parcels at the same times
    as the preset's one-step law (1e-12; measured 4e-15), with its reacted fraction the
    products' and the grain ledger closing to 1e-10 (measured 7e-13)."""
    kw = dict(t_end=0.08e-6, length=0.35e-3, grain="fem", nr=8, kinetics="henson",
              snapshots=5)
    preset = fh.solve_piston(500.0, **kw)
    chain = fh.solve_piston(500.0, **kw, rate_law=SequentialRate((KIN.lnZ, 60.0), (TA, TA),
                                                                  (1.0, 0.0)))
    lit = np.isfinite(preset.t_ignition)
    assert lit.sum() > 50 and np.array_equal(lit, np.isfinite(chain.t_ignition))
    assert np.max(np.abs(chain.t_ignition[lit] / preset.t_ignition[lit] - 1.0)) < 1e-12
    assert abs(chain.summary()["reacted_max"] - preset.summary()["reacted_max"]) < 1e-9
    assert chain.info["grain_ledger_error"] < 1e-10
    # the summary names the kinetics and the law that ran
    assert preset.summary()["kinetics"] == "henson"
    assert chain.summary()["rate_law"].startswith("SequentialRate(")


def test_a_rate_law_object_needs_grains_and_a_heat_of_reaction():
    law = SequentialRate((KIN.lnZ, KIN.lnZ), (TA, TA), (0.5, 0.5))
    with pytest.raises(InputError, match="rate_law needs kinetics with a heat"):
        fh.solve_wave(up=300.0, grain="fem", nr=8, rate_law=law)
    with pytest.raises(InputError, match="rate_law acts in the grains"):
        fh.solve_wave(up=300.0, kinetics="henson", rate_law=law)
    with pytest.raises(InputError, match="is not a femhotspot.grain.reaction.RateLaw"):
        fh.solve_wave(up=300.0, grain="fem", nr=8, kinetics="henson", rate_law=len)
    with pytest.raises(InputError, match="in the grains, and this run has none"):
        fh.solve_piston(300.0, 1e-8, kinetics="henson", rate_law=law)
    with pytest.raises(InputError, match="rate_law acts in the grains"):
        fh.solve_piston(300.0, 1e-8, rate_law=law)
    with pytest.raises(InputError, match="rate_law needs kinetics with a heat"):
        fh.solve_piston(300.0, 1e-8, grain="fem", nr=8, rate_law=law)


# ------------------------------------------------------------ pressure-dependent laws
@dataclasses.dataclass(frozen=True)
class _Recording(ActivationVolumeRate):
    """ActivationVolumeRate that records every pressure the solver binds."""

    seen: list = dataclasses.field(default_factory=list, compare=False)

    def at(self, P):
        self.seen.append(np.array(P, float).ravel())
        return super().at(P)


def test_a_pressure_dependent_law_at_a_held_pressure_is_the_shifted_arrhenius_law():
    """hotspot_ignition(pressure=P): ActivationVolumeRate(dV) at 2 GPa is ArrheniusRate
    with Ta + P dV / Rgas (the same ignition time, 1e-12; measured identical), 2.8x
    later than at no pressure for dV = 5 cm3/mol; without a pressure it is refused."""
    P, dV = 2e9, 5e-6
    kw = dict(kinetics=KIN, nr=32)
    a = hotspot_ignition(1100.0, 2e-6, 20e-6, 300.0, rate_law=ActivationVolumeRate(
        KIN.lnZ, TA, dV), pressure=P, **kw)
    b = hotspot_ignition(1100.0, 2e-6, 20e-6, 300.0,
                         rate_law=ArrheniusRate(KIN.lnZ, TA + P * dV / RGAS), **kw)
    c = hotspot_ignition(1100.0, 2e-6, 20e-6, 300.0, **kw)
    assert a.ignited and abs(a.t_ignition / b.t_ignition - 1.0) < 1e-12
    assert 2.0 < a.t_ignition / c.t_ignition < 4.0
    with pytest.raises(InputError, match=r"depends on the pressure: give hotspot_ignition"):
        hotspot_ignition(1100.0, 2e-6, 20e-6, 300.0, rate_law=ActivationVolumeRate(
            KIN.lnZ, TA, dV), **kw)
    with pytest.raises(InputError, match="pressure = .* must be a finite number >= 0"):
        hotspot_ignition(1100.0, 2e-6, 20e-6, 300.0, rate_law=ActivationVolumeRate(
            KIN.lnZ, TA, dV), pressure=-1.0, **kw)


def test_the_marching_solvers_bind_the_solid_pressure():
    """The steady wave binds each step's solid pressure (every bound value within the
    wave's Ps range, rising along the march) and the piston each
    cell's (their median the plateau's); with dV = 0 both ignite as the preset (1e-12), and
    a positive activation volume (5 cm3/mol) delays ignition in both."""
    kw = dict(up=400.0, grain="fem", nr=50, kinetics="henson", ignition="runaway",
              ignition_threshold=2500.0)
    preset = fh.solve_wave(**kw)
    zero = fh.solve_wave(**kw, rate_law=_Recording(KIN.lnZ, TA, 0.0))
    rec = _Recording(KIN.lnZ, TA, 5e-6)
    slow = fh.solve_wave(**kw, rate_law=rec)
    t0 = preset.summary()["t_ignition"]
    assert abs(zero.summary()["t_ignition"] / t0 - 1.0) < 1e-12
    # measured +0.9 %: the wave's hot spot is heated by plastic work faster than the
    # 30 % slower chemistry (P dV / (Rgas T) = 0.36 at 2000 K and 1.2 GPa) matters
    assert slow.summary()["t_ignition"] > 1.003 * t0
    seen = np.concatenate(rec.seen)
    assert seen.min() >= preset.Ps.min() * (1 - 1e-12)
    assert seen.max() <= preset.Ps.max() * (1 + 1e-12)
    # one pressure per march step, rising with the compaction from the head's (1.3 MPa)
    # to the ignition point's (0.36 GPa; the march stops there)
    assert np.all(np.diff(seen) >= -1e-9 * seen.max()) and seen.max() > 100 * seen.min()

    pk = dict(t_end=0.08e-6, length=0.35e-3, grain="fem", nr=8, kinetics="henson",
              snapshots=5)
    p0 = fh.solve_piston(500.0, **pk)
    pz = fh.solve_piston(500.0, **pk, rate_law=_Recording(KIN.lnZ, TA, 0.0))
    rec = _Recording(KIN.lnZ, TA, 5e-6)
    ps = fh.solve_piston(500.0, **pk, rate_law=rec)
    lit = np.isfinite(p0.t_ignition)
    assert np.array_equal(lit, np.isfinite(pz.t_ignition))
    assert np.max(np.abs(pz.t_ignition[lit] / p0.t_ignition[lit] - 1.0)) < 1e-12
    assert np.nanmin(ps.t_ignition) > np.nanmin(p0.t_ignition)
    # the cells' solid pressures: their median is the plateau's (measured 1.648 against
    # 1.701 GPa), the largest the impulsive start's overshoot (2.35 x the steady Ps)
    seen = np.concatenate(rec.seen)
    assert abs(np.median(seen) / p0.summary()["Ps_plateau"] - 1.0) < 0.05
    assert seen.min() >= 0.0 and seen.max() < 3.0 * fh.end_state(up=500.0).Ps
