"""Reacting hot spots: kinetics, the implicit reacting grain solve, ignition.

Tolerances: the adiabatic-explosion times are compared with the exact quadrature of
the lumped ODE at 1 % (the step control dlnk = 0.05 gives ~1e-4 with TR-BDF2); the
Frank-Kamenetskii parameters with the classical values at 1 % (bisection bracket
0.4 %, grid error of 16 P1 cells ~0.1 %, Arrhenius-vs-exponential error O(RT0/E) =
0.2 %); the single grain's ledger H - Q reacted at 1e-10 of Q reacted (stages solved
to 1e-14 relative there, a few thousand of them).
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad

import femhotspot as fh
from femhotspot.errors import InputError
from femhotspot.grain import Enthalpy, FiniteElement
from femhotspot.grain.ignition import critical_hotspot, hotspot_ignition
from femhotspot.grain.reaction import ArrheniusRate, RateLaw, Reaction, local_reacted, react
from femhotspot.material.kinetics import KINETICS, RGAS

HMX = fh.HMX
CV = HMX.solid.Cv


# ------------------------------------------------------------- local solve
def test_local_reacted_autocatalytic():
    rng = np.random.default_rng(2)
    a = rng.uniform(0, 0.9, 50)
    hk = 10 ** rng.uniform(-6, -1, 50)
    lam, d = local_reacted(a, hk, 1.0, 1.0, 1e-2)
    f = (1 - lam) * (lam + 1e-2)
    assert np.all(np.abs(lam - a - hk * f) <= 1e-14 * (1 + hk))
    eps = 1e-5 * hk
    lp, _ = local_reacted(a, hk + eps, 1.0, 1.0, 1e-2)
    lm, _ = local_reacted(a, hk - eps, 1.0, 1.0, 1e-2)
    assert np.allclose(d, (lp - lm) / (2 * eps), rtol=1e-4, atol=1e-9)


@pytest.mark.parametrize("n", [0.0, 0.5, 1.0, 2.0])
def test_local_reacted_solves_its_equation(n):
    rng = np.random.default_rng(1)
    a = rng.uniform(0, 0.9, 50)
    hk = 10 ** rng.uniform(-6, 3, 50)
    lam, d = local_reacted(a, hk, n)
    assert np.all((lam >= a) & (lam <= 1.0))
    rem = np.maximum(1 - lam, 0)
    res = lam - a - hk * rem ** n
    ok = lam < 1.0
    # residual at the round-off of lambda times the equation's slope g'(lambda)
    slope = 1.0 + hk[ok] * n * rem[ok] ** (n - 1.0) if n else np.ones(ok.sum())
    assert np.all(np.abs(res[ok]) <= 1e-14 * slope * (1.0 + hk[ok])), n
    eps = 1e-5 * hk
    lp, _ = local_reacted(a, hk + eps, n)
    lm, _ = local_reacted(a, hk - eps, n)
    fd = (lp - lm) / (2 * eps)
    ok &= lp < 1.0
    assert np.allclose(d[ok], fd[ok], rtol=1e-4, atol=1e-9)


# ------------------------------------------------------ adiabatic explosion
def _exact_time(kin, T0, law, thr=0.5):
    """Exact t(lambda = thr) of the lumped ODE, latent heat included via T(u)."""
    q = kin.Q / CV
    u0 = float(law.enthalpy(T0, 1.0 if T0 > law.Tm else 0.0))

    def f(lam):
        T = float(law.temperature(u0 + q * lam))
        return 1.0 / (kin.Z * (1 - lam) ** kin.order * (lam + kin.seed) ** kin.m
                      * math.exp(-kin.E / (RGAS * T)))

    pts = []
    if law.melting and u0 < law.theta_melt:
        pts = [(law.theta_melt - u0) / q, (law.theta_melt + law.latent - u0) / q]
    pts = [p for p in pts if 0 < p < thr]
    return quad(f, 0, thr, points=pts or None, limit=400, epsabs=0, epsrel=1e-12)[0]


@pytest.mark.parametrize("name, T0", [("henson", 600.0), ("rogers", 560.0),
                                      ("henson", 480.0)])
def test_adiabatic_explosion_time_and_ledger(name, T0):
    kin = KINETICS[name]
    # the enthalpy reference is solid (at most Tm): 600 K starts in the liquid
    law = Enthalpy(Ts0=min(T0, HMX.grain.Tm), Cv=CV, Tm=HMX.grain.Tm, qm=HMX.grain.qm)
    r = hotspot_ignition(T0, 10e-6, 10e-6, T_ambient=T0, kinetics=kin, nr=8, t_end=1e4,
                         tol=1e-14)
    exact = _exact_time(kin, T0, law)
    assert r.ignited
    assert abs(r.t_ignition / exact - 1) < 0.01, (r.t_ignition, exact)
    # H - Q reacted is conserved: grain energy = initial + Q x reacted mass
    scale = max(np.max(np.abs(r.energy)), kin.Q * r.reacted_max.max())
    assert np.ptp(r.energy) <= 1e-10 * scale


def test_autocatalytic_adiabatic_explosion():
    """Extended Prout-Tompkins form (1 - reacted)(reacted + 0.01): the induction is
    slower (the rate starts 100x lower) and follows the exact integral as well."""
    kin = KINETICS["henson"].replace(name="henson-pt", m=1.0, seed=0.01)
    T0 = 600.0
    law = Enthalpy(Ts0=HMX.grain.Tm, Cv=CV, Tm=HMX.grain.Tm, qm=HMX.grain.qm)
    r = hotspot_ignition(T0, 10e-6, 10e-6, T_ambient=T0, kinetics=kin, nr=8, t_end=1e4,
                         tol=1e-14)
    exact = _exact_time(kin, T0, law)
    assert r.ignited and abs(r.t_ignition / exact - 1) < 0.01, (r.t_ignition, exact)
    plain = _exact_time(KINETICS["henson"], T0, law)
    assert r.t_ignition > 10 * plain


@pytest.mark.parametrize("T0", [600.0, 700.0])
def test_semenov_asymptote(T0):
    kin = KINETICS["henson"]
    r = hotspot_ignition(T0, 5e-6, 5e-6, T_ambient=T0, kinetics=kin, nr=4, t_end=1e4)
    k0 = kin.Z * math.exp(-kin.E / (RGAS * T0))
    t_sem = CV * RGAS * T0 ** 2 / (kin.Q * kin.E * k0)
    eps = RGAS * T0 / kin.E
    err = abs(r.t_ignition / t_sem - 1)
    assert err < 3 * eps, (err, eps)


# ------------------------------------------------------------ Frank-Kamenetskii
def _runaway(model, delta, tau_end=40.0):
    T0, Ta, G = 300.0, 500 * 300.0, 1e4       # E / (R T0) = 500: exponential limit
    rx = Reaction(q=G * T0 ** 2 / Ta, lnZ=math.log(delta / G) + Ta / T0, Ta=Ta, order=0.0)
    law = Enthalpy(Ts0=T0, Cv=1.0, Tm=1e9, qm=0.0, melting=False)
    u = np.zeros(model.s.size)
    lam = np.zeros_like(u)
    t, h0 = 0.0, None
    while t < tau_end:
        u, lam, info = react(model, u, lam, 1.0, 1.0, law, rx, h0=h0, stop=True)
        if np.isfinite(info.cross[0]):
            return True
        t, h0 = t + 1.0, info.h_last[0]
    return False


@pytest.mark.parametrize("geometry, exact", [("sphere", 3.3220), ("slab", 0.8785)])
def test_frank_kamenetskii_critical_parameter(geometry, exact):
    """The discrete critical parameter lies within 1 % of Frank-Kamenetskii's: 1 % below
    it the held sphere (slab) settles, 1 % above it runs away (a subcritical run never
    runs away, so the tau_end cut can only err on the supercritical side, which it
    does not).  Two runs bracket it as tightly as the bisection to 1 % did, in a sixth
    of the time."""
    model = FiniteElement(np.linspace(0, 1, 17), "P1", geometry=geometry).lumped()
    model = model.held_outer()
    assert not _runaway(model, 0.99 * exact)
    assert _runaway(model, 1.01 * exact)


# ------------------------------------------------ models agree and converge
def test_fe_p1_p2_fd_ignition_times_converge():
    """A 1 um hot spot at 1050 K in a 5 um sphere: conduction and reaction compete, so
    the ignition time depends on the grid.  FE P1 and P2 converge at observed orders
    near 2 and 1.6 (successive differences, nr = 20..160); the finite differences
    approach P1 at first order (their nodal initial field has an O(h) edge)."""
    # criterion "local": the time at which the centre burns is the grid-convergent
    # quantity (the burn then quenches in the 450 K held sphere, so "runaway" and "mass"
    # are not met)
    kw = dict(T_hot=1050.0, r_hot=1e-6, R=5e-6, T_ambient=450.0, kinetics="henson",
              t_end=1e-3, criterion="local")
    nrs = (20, 40, 80, 160)
    t = {}
    for model, element in (("fem", "P1"), ("fem", "P2"), ("fd", "P1")):
        t[model, element] = []
        for nr in nrs:
            r = hotspot_ignition(**kw, model=model, element=element, nr=nr)
            assert r.ignited
            t[model, element].append(r.t_ignition)
    for key in (("fem", "P1"), ("fem", "P2")):
        v = np.array(t[key])
        d = np.abs(np.diff(v))
        orders = np.log2(d[:-1] / d[1:])
        print(key, "observed orders", orders)
        assert np.all(orders > 1.3), (key, orders)
    p1, p2, fd = (np.array(t[k]) for k in (("fem", "P1"), ("fem", "P2"), ("fd", "P1")))
    gap = np.abs(fd / p1 - 1)
    assert np.all(np.diff(gap) < 0) and gap[-1] < 0.02, gap
    assert abs(p2[-1] / p1[-1] - 1) < 0.01


# -------------------------------------------------------- critical curve
def test_critical_hotspot_curve_falls_with_radius():
    res = [critical_hotspot(r, kinetics="henson", nr=24, rtol=1e-2)
           for r in (0.1e-6, 1e-6, 10e-6, 100e-6)]
    T = [c.T_crit for c in res]
    assert all(a > b for a, b in zip(T, T[1:])), T
    assert all(c.criterion == "runaway" for c in res)


# ------------------------------------------------------- ignition criterion
def test_a_quenched_hot_spot_is_not_called_ignited():
    """1500 K, 0.1 um in a held 1 um sphere (Henson): its centre reaches reacted 0.5 at
    5.75 ns ("local" calls that ignition), peaks at 1763 K and cools back to the
    ambient with 5e-5 of the sphere reacted.  The default criterion ("runaway": the
    hottest node q / 2 above T_hot) says not ignited, and says which criterion."""
    kw = dict(T_hot=1500.0, r_hot=0.1e-6, R=1e-6, outer="fixed", nr=100)
    r = hotspot_ignition(**kw)
    q = KINETICS["henson"].Q / CV
    assert r.criterion == "runaway" and r.threshold == pytest.approx(1500.0 + q / 2)
    assert not r.ignited and r.t_ignition is None
    assert r.T_max.max() < r.threshold
    assert r.T_max[-1] < 310.0 and r.reacted_mass[-1] < 1e-4
    loc = hotspot_ignition(**kw, criterion="local")
    assert loc.ignited and loc.criterion == "local" and loc.threshold == 0.5
    assert 5e-9 < loc.t_ignition < 6.5e-9, loc.t_ignition
    mass = hotspot_ignition(**kw, criterion="mass")
    assert not mass.ignited and mass.threshold == pytest.approx(2e-3)


def test_a_growing_hot_spot_ignites_by_every_criterion():
    """1000 K, 10 um in a held 100 um sphere runs away: "runaway" and "local" agree
    (the centre's burn takes a sub-step), and the spread of the burn to twice the hot
    spot's mass ("mass") comes later."""
    kw = dict(T_hot=1000.0, r_hot=10e-6, R=100e-6, outer="fixed", nr=100)
    run = hotspot_ignition(**kw)
    loc = hotspot_ignition(**kw, criterion="local")
    mass = hotspot_ignition(**kw, criterion="mass")
    assert run.ignited and loc.ignited and mass.ignited
    assert run.t_ignition == pytest.approx(loc.t_ignition, rel=1e-6)
    assert mass.t_ignition > 10 * loc.t_ignition
    assert mass.reacted_mass[-1] >= mass.threshold


def test_ignition_criterion_bad_input():
    with pytest.raises(InputError, match="criterion"):
        hotspot_ignition(1500.0, 1e-6, 10e-6, criterion="burnt")
    with pytest.raises(InputError, match="threshold"):
        hotspot_ignition(1500.0, 1e-6, 10e-6, criterion="local", threshold=1.5)
    with pytest.raises(InputError, match="T_lo < T_hi"):
        critical_hotspot(1e-6, T_lo=2000.0, T_hi=1500.0)
    with pytest.raises(InputError, match="rtol"):
        critical_hotspot(1e-6, rtol=0.9)


def test_hotspot_ignition_bad_input():
    with pytest.raises(InputError, match="r_hot"):
        hotspot_ignition(1000.0, 2e-6, 1e-6)
    with pytest.raises(InputError, match="T_hot"):
        hotspot_ignition(200.0, 1e-6, 2e-6)
    with pytest.raises(InputError, match="outer"):
        hotspot_ignition(1000.0, 1e-6, 2e-6, outer="open")
    with pytest.raises(InputError, match="inert"):
        critical_hotspot(1e-6, kinetics="inert")




# ---------------------------------------------- ambient above the melting point
@pytest.mark.parametrize("model", ["fem", "fd"])
def test_sphere_held_at_an_ambient_above_tm_stays_there(model):
    """A uniform 600 K sphere (Tm = 520 K) whose surface is held at 600 K stays at
    600 K: the ambient is liquid at 600 K, not a plateau state at Tm (it ended at
    520 K when the enthalpy was measured from T_ambient)."""
    r = hotspot_ignition(600.0, 20e-6, 20e-6, T_ambient=600.0, kinetics="inert",
                         outer="fixed", nr=20, model=model)
    assert np.all(np.abs(r.T - 600.0) < 1e-9 * 600.0)


@pytest.mark.parametrize("T_ambient", [600.0, 700.0])
def test_hot_spot_above_tm_ends_at_the_energy_average(T_ambient):
    """An 800 K hot spot of half the radius in an adiabatic sphere at 600 or 700 K (both
    liquid, above Tm + qm / Cv = 666.7 K or on the plateau's far side) ends at the
    energy average: the liquid's T is linear in H, so T_end = 1/8 800 + 7/8 T_amb."""
    r = hotspot_ignition(800.0, 10e-6, 20e-6, T_ambient=T_ambient, kinetics="inert",
                         outer="adiabatic", nr=40)
    law = Enthalpy(Ts0=300.0, Cv=CV, Tm=HMX.grain.Tm, qm=HMX.grain.qm)
    # the average enthalpy, measured from the solid at 300 K, and its temperature
    u_avg = 0.125 * law.enthalpy(800.0) + 0.875 * law.enthalpy(T_ambient)
    T_avg = float(law.temperature(u_avg))
    # the conduction time t_end = R^2 / alpha leaves ~exp(-20.2) of the initial
    # spread (the slowest adiabatic mode, 4.493^2 = 20.2); FE P1 conserves energy
    assert np.max(np.abs(r.T[-1] - T_avg)) < 1e-6 * T_avg
    assert r.T[0].min() == pytest.approx(T_ambient, rel=1e-12)


def test_melting_law_refuses_a_reference_above_tm():
    with pytest.raises(InputError, match="Ts0 = 600 K lies above its melting point"):
        Enthalpy(Ts0=600.0, Cv=CV, Tm=520.0, qm=2.2e5)
    Enthalpy(Ts0=600.0, Cv=CV, Tm=520.0, qm=2.2e5, melting=False)   # no plateau: fine


# ------------------------------------------------------------ rate-law objects
class _PowerArrhenius(RateLaw):
    """k(T) = Z (T / 1000 K)^b exp(-Ta / T), first order: a law of one's own, given only
    by its rate and derivatives (the solver's general local solve and step hint)."""

    def __init__(self, Z, Ta, b):
        self.Z, self.Ta, self.b = Z, Ta, b

    def k(self, T):
        return self.Z * (T / 1000.0) ** self.b * np.exp(-self.Ta / T)

    def rate(self, T, lam):
        return self.k(T) * np.maximum(1.0 - lam, 0.0)

    def derivative(self, T, lam):
        return (self.rate(T, lam) * (self.b / T + self.Ta / T ** 2),
                -self.k(T) * (lam < 1.0))


def test_a_rate_law_of_ones_own_plugs_into_the_grain_solver():
    """A RateLaw subclass (rate and derivative only) drives the implicit reacting grain
    unchanged: the adiabatic explosion time of a uniform sphere is the exact quadrature
    of its lumped ODE (1 %, as for the shipped laws above)."""
    kin = KINETICS["henson"]
    law_T = Enthalpy(Ts0=HMX.grain.Tm, Cv=CV, Tm=HMX.grain.Tm, qm=HMX.grain.qm)
    rl = _PowerArrhenius(Z=kin.Z, Ta=kin.E / RGAS, b=2.0)
    T0 = 600.0
    r = hotspot_ignition(T0, 10e-6, 10e-6, T_ambient=T0, kinetics=kin, nr=8, t_end=1e4,
                         tol=1e-14, rate_law=rl, criterion="local")
    q = kin.Q / CV
    u0 = float(law_T.enthalpy(T0, 1.0))
    exact = quad(lambda lam: 1.0 / float(rl.rate(law_T.temperature(u0 + q * lam), lam)),
                 0, 0.5, epsabs=0, epsrel=1e-12, limit=400)[0]
    assert r.ignited and abs(r.t_ignition / exact - 1) < 0.01, (r.t_ignition, exact)
    # the (T/1000)^2 factor at 600 K slows it by ~1/0.36 against the plain law
    plain = hotspot_ignition(T0, 10e-6, 10e-6, T_ambient=T0, kinetics=kin, nr=8, t_end=1e4,
                             tol=1e-14, criterion="local")
    assert 2.0 < r.t_ignition / plain.t_ignition < 3.5


def test_the_general_local_solve_is_the_closed_form_of_the_shipped_law():
    """RateLaw's bisection and implicit derivative reproduce ArrheniusRate's closed
    forms (first order and autocatalytic), and its step hint the Ta / T^2."""
    rng = np.random.default_rng(4)
    a = rng.uniform(0, 0.9, 200)
    T = rng.uniform(400, 1500, 200)
    h = 10 ** rng.uniform(-9, -4, 200)
    kin = KINETICS["henson"]
    for law in (ArrheniusRate(kin.lnZ, kin.T_activation),
                ArrheniusRate(kin.lnZ, kin.T_activation, 1.0, 1.0, 1e-2)):
        lam, d = law.local_solve(a, h, T)
        lg, dg = RateLaw.local_solve(law, a, h, T)
        assert np.all(np.abs(lg - lam) <= 1e-14)
        ok = lam < 1.0 - 1e-9
        assert np.allclose(dg[ok], d[ok], rtol=1e-8, atol=1e-300)
        lam_mid = 0.5 * (a + lam)
        assert np.allclose(RateLaw.dlnk_dT(law, T, lam_mid), law.dlnk_dT(T, lam_mid),
                           rtol=1e-12)


def test_rate_law_bad_input():
    with pytest.raises(InputError, match="rate_law = .* is not a femhotspot.grain.reaction"):
        hotspot_ignition(900.0, 1e-6, 10e-6, nr=8, rate_law=lambda T, lam: 0.0)
    with pytest.raises(InputError, match="rate_law needs kinetics with a heat"):
        hotspot_ignition(900.0, 1e-6, 10e-6, nr=8, kinetics="inert",
                         rate_law=_PowerArrhenius(1e10, 1e4, 0.0))
    from femhotspot.grain import build
    from femhotspot.grain.reaction import react_backend

    law = Enthalpy(Ts0=300.0, Cv=CV, Tm=520.0, qm=2.08e5)
    model = build("fem", 8, "P1").lumped()
    assert react_backend(model, law, rate_law=_PowerArrhenius(1e10, 1e4, 0.0)) == "numpy"
    if fh._jit.HAVE_NUMBA:
        with pytest.raises(InputError, match="a RateLaw subclass runs the numpy path"):
            react_backend(model, law, backend="numba", rate_law=_PowerArrhenius(1, 1, 0))
