"""The grain's temperature-dependent heat capacity (hotspot.heat_capacity, issue 21).

The enthalpy law tabulates T_s(u) from Cv(T) (femhotspot.grain.enthalpy); these tests
check the table against quadrature, the tabulated path against the analytic one on a
constant Cv, the adiabatic sphere's end state against the energy balance, and that the
bulk-grain energy ledger still closes with a Cv(T) in the grain only.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

import femhotspot as fh
from femhotspot._jit import HAVE_NUMBA
from femhotspot.errors import InputError
from femhotspot.grain import build
from femhotspot.grain.enthalpy import HEAT_CAPACITIES, Enthalpy, HeatCapacity
from femhotspot.steady.coupling import _march_kernel

HMX_CV = HEAT_CAPACITIES["hmx-eoslib"]
Ts0, CV, TM, QM = 300.0, 1500.0, 520.0, 2.2e5
#: a Cv(T) that is the constant 1500 J/(kg K): the tabulated path on the analytic law
FLAT = HeatCapacity("flat", a0=0.0, a1=0.0, a2=0.0, a3=1e6 / CV)


def _eoslib_cv(T):
    """EOSlib's SCv (BMparamsFunc.C) with DATA/HMX.data's coefficients, in J/(kg K)."""
    cv = (5.265e-1, 3.073e2, 1.831e5, 4.194e2)
    return 1e6 * T ** 3 / (((cv[3] * T + cv[2]) * T + cv[1]) * T + cv[0])


def test_preset_is_eoslib_hmx():
    T = np.array([150.0, 300.0, 520.0, 1000.0, 3000.0])
    np.testing.assert_allclose(HMX_CV(T), _eoslib_cv(T), rtol=1e-14)
    assert HMX_CV(300.0) == pytest.approx(971.1, abs=0.1)
    assert HMX_CV(1000.0) == pytest.approx(1659.8, abs=0.1)


@pytest.mark.parametrize("melting", [False, True])
def test_table_against_quadrature(melting):
    """u(T) = (integral of Cv from Ts0 to T [+ qm]) / Cv_ref and its inverse, both to
    1e-3 K (the table's knots are 0.5 K apart; its interpolation error is ~1e-4 K)."""
    law = Enthalpy(Ts0, CV, TM, QM, melting, "hmx-eoslib")
    assert float(law.temperature(0.0)) == Ts0 and float(law.enthalpy(Ts0)) == 0.0
    for T in (200.0, 299.0, 301.0, 450.0, 519.9, 520.1, 800.0, 1500.0, 4000.0):
        H = quad(_eoslib_cv, Ts0, T, epsabs=1e-10, epsrel=1e-13)[0]
        if melting and T > TM:
            H += QM
        assert float(law.enthalpy(T)) == pytest.approx(H / CV, abs=1e-3), T
        assert float(law.temperature(H / CV)) == pytest.approx(T, abs=1e-3), T
    if melting:
        um = quad(_eoslib_cv, Ts0, TM, epsrel=1e-13)[0] / CV
        assert law.theta_melt == pytest.approx(um, abs=1e-3)
        u = np.linspace(law.theta_melt + 1e-6, law.theta_melt + law.latent - 1e-6, 7)
        np.testing.assert_array_equal(law.temperature(u), TM)
        np.testing.assert_allclose(law.liquid_fraction(u), (u - law.theta_melt) / law.latent)


def test_linearization_matches_the_law():
    """The Newton's pieces: d u + off is T(u) - Ts0 and d its slope, everywhere."""
    law = Enthalpy(Ts0, CV, TM, QM, True, "hmx-eoslib")
    u = np.linspace(-200.0, 4000.0, 200001)
    d, off = law.linearization(law.piece(u))
    np.testing.assert_allclose(d * u + off, law.excess(u), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(d, law.slope(u))
    # the slope is Cv_ref / Cv(T): 1.545 at the ambient, 0 on the plateau
    assert float(law.slope(0.25)) == pytest.approx(CV / HMX_CV(300.0), rel=1e-3)
    assert law.slope_max > 1.5


@pytest.mark.parametrize("melting", [False, True])
def test_tabulated_constant_equals_analytic(melting):
    """A Cv(T) that is constant, through the table, reproduces the analytic law's
    conduction with melting to round-off (the table and the Newton on its pieces)."""
    m = build("fem", 40)
    a = Enthalpy(Ts0, CV, TM, QM, melting)
    b = Enthalpy(Ts0, CV, TM, QM, melting, FLAT)
    ua = ub = np.where(m.s < 0.3, a.enthalpy(1200.0), 0.0)
    for _ in range(50):
        ua, _ = m.step(ua, 0.004, a)
        ub, _ = m.step(ub, 0.004, b)
    np.testing.assert_allclose(b.temperature(ub), a.temperature(ua), rtol=0, atol=1e-8)


def test_tabulated_constant_ignition_time():
    kw = dict(T_hot=1000.0, r_hot=10e-6, R=100e-6, nr=60, criterion="local")
    a = fh.hotspot_ignition(**kw)
    b = fh.hotspot_ignition(**kw, heat_capacity=FLAT)
    assert b.ignited and b.t_ignition == pytest.approx(a.t_ignition, rel=1e-7)
    assert b.info["heat_capacity"] == "flat"


@pytest.mark.parametrize("melting", [False, True])
def test_adiabatic_sphere_ends_at_the_energy_average(melting):
    """An 800 K hot spot in a 300 K adiabatic sphere ends uniform at the T whose
    enthalpy is the sphere's average (from quadrature of Cv), energy kept to 1e-12."""
    law = Enthalpy(Ts0, CV, TM, QM, melting, "hmx-eoslib")
    m = build("fem", 60)
    u = np.where(m.s < 0.4, law.enthalpy(800.0), 0.0)
    E = m.energy(u)
    for _ in range(120):
        u, _ = m.step(u, 0.02, law)
    assert m.energy(u) == pytest.approx(E, rel=1e-12)

    def H(T):
        h = quad(_eoslib_cv, Ts0, T, epsrel=1e-13)[0] / CV
        return h + (QM / CV if melting and T > TM else 0.0)

    T_end = brentq(lambda T: H(T) - E, Ts0, 800.0)
    if melting and H(TM) - 1e-9 < E < H(TM + 1e-9):
        T_end = TM
    T = law.temperature(u)
    assert np.ptp(T) < 1e-6
    assert T.mean() == pytest.approx(T_end, abs=2e-3)
    # and the constant Cv ends elsewhere: the test sees the heat capacity
    const = Enthalpy(Ts0, CV, TM, QM, melting)
    assert abs(float(const.temperature(E)) - T_end) > 5.0


def test_relaxation_reaches_the_newton_solution():
    """The Chernoff fallback, scaled by the largest slope, converges to the stage's
    solution where T' > 1 (a cold Cv(T) grain)."""
    law = Enthalpy(Ts0, CV, TM, QM, True, "hmx-eoslib")
    m = build("fem", 40)
    u0 = np.where(m.s < 0.5, law.enthalpy(160.0), law.enthalpy(1500.0))[None, :]
    c = np.array([2.0])
    b = m.M.matvec(u0)
    ur, _, bad = m._relax(c, b, u0, law, 1e-12)
    un, _ = m.solve_stage(c, b, u0, law)
    assert not bad.any()
    # both meet the relative residual 1e-12; the stage matrix at c = 2 (condition
    # ~1e3) leaves them ~1e-9 apart, relative
    np.testing.assert_allclose(ur, un, rtol=1e-8)


def test_steady_wave_ledger_and_report():
    """A Cv(T) in the grain only: the grain receives the bulk's thermal energy, so the
    ledger closes as tightly as with the constant Cv; the summary names the law."""
    const = fh.solve_wave(up=300.0, grain="fem", nr=40).summary()
    r = fh.solve_wave(up=300.0, grain="fem", nr=40, heat_capacity="hmx-eoslib")
    s = r.summary()
    assert s["heat_capacity"] == "hmx-eoslib" and const["heat_capacity"] == "constant"
    assert s["energy_error_max"] < 1e-12
    assert r.info["grain_backend"] == "numpy"
    # a hot spot above ~600 K has Cv(T) > 1500: it is cooler than with the constant Cv
    assert s["T_peak"] < const["T_peak"] - 50.0
    if HAVE_NUMBA:
        with pytest.raises(InputError, match=r"Cv\(T\)"):
            _march_kernel(build("fem", 20), False, "numba", cv_of_t=True)
    with pytest.raises(InputError, match="heat_capacity"):
        fh.solve_wave(up=300.0, grain="fem", nr=20, heat_capacity="hmx")


def test_with_lindemann_melting():
    r = fh.solve_wave(up=300.0, grain="fem", nr=30, heat_capacity="hmx-eoslib",
                      melting_law="lindemann")
    assert r.summary()["energy_error_max"] < 1e-12
    # Tm rises with the solid density (548.6 K at the 300 m/s end state, 0.3 GPa)
    assert r.summary()["Tm_max"] > TM + 20.0
    assert r.summary()["melting_law"] == "lindemann"


def test_piston_grains_take_the_heat_capacity():
    kw = dict(grain="fem", nr=20, ncells=150, length=1.5e-3)
    a = fh.solve_piston(300.0, 3e-7, **kw)
    b = fh.solve_piston(300.0, 3e-7, heat_capacity="hmx-eoslib", **kw)
    assert b.summary()["heat_capacity"] == "hmx-eoslib"
    assert b.info["grain_ledger_error"] < 1e-10
    assert b.summary()["T_peak_all"] < a.summary()["T_peak_all"] - 50.0
