"""The fluid EOS of the gas phase and its Chapman-Jouguet state (issue 33, items 2 and
the reference of 4d): closed forms where they exist, two independent routes and the
thermodynamic identities where they do not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from femhotspot.eos.products import (
    HMX_JWL,
    JWLProducts,
    StiffenedGas,
    chapman_jouguet,
)
from femhotspot.errors import InputError, NumericalError


@pytest.mark.parametrize("gamma,q,rho0", [(3.0, 5e6, 1000.0), (1.4, 2e6, 1.2),
                                          (2.5, 5.8e6, 1235.0)])
def test_polytropic_cj_is_the_closed_form(gamma, q, rho0):
    """P0 = 0: D^2 = 2 (gamma^2 - 1) q, P = rho0 D^2 / (gamma + 1),
    rho = rho0 (gamma + 1) / gamma (Fickett and Davis, the strong-detonation limit)."""
    cj = chapman_jouguet(StiffenedGas(gamma=gamma, q=q), rho0)
    D = math.sqrt(2.0 * (gamma ** 2 - 1.0) * q)
    assert cj.D == pytest.approx(D, rel=1e-10)
    assert cj.P == pytest.approx(rho0 * D ** 2 / (gamma + 1.0), rel=1e-9)
    assert cj.rho == pytest.approx(rho0 * (gamma + 1.0) / gamma, rel=1e-9)
    assert cj.gamma == pytest.approx(gamma, rel=1e-9)


@pytest.mark.parametrize("eos,rho0", [(HMX_JWL, HMX_JWL.rho_ref), (HMX_JWL, 0.65 * 1900.0),
                                      (HMX_JWL, 0.81 * 1900.0),
                                      (StiffenedGas(gamma=2.8, P_inf=1e9, q=4e6), 1500.0)])
def test_the_cj_state_is_sonic_on_the_hugoniot(eos, rho0):
    """Independent routes agree: the sonic root against the least Rayleigh-line speed
    (1e-9), u + c = D, the jump conditions hold at the state (1e-12), and the sound
    speed is the isentrope's slope (central differences along de = P drho / rho^2,
    error O(h^2): 1e-7)."""
    cj = chapman_jouguet(eos, rho0)
    assert cj.D_min == pytest.approx(cj.D, rel=1e-9)
    assert cj.u + cj.c == pytest.approx(cj.D, rel=1e-9)
    # mass, momentum, energy across the wave from rest at (rho0, 0, P0 = 0)
    assert rho0 * cj.D == pytest.approx(cj.rho * (cj.D - cj.u), rel=1e-12)
    assert cj.P == pytest.approx(rho0 * cj.D * cj.u, rel=1e-12)
    assert cj.e == pytest.approx(0.5 * cj.P * (1.0 / rho0 - 1.0 / cj.rho), rel=1e-12)
    assert float(eos.pressure(cj.rho, cj.e)) == pytest.approx(cj.P, rel=1e-12)
    h = 1e-4 * cj.rho
    de = cj.P * h / cj.rho ** 2
    c2 = (float(eos.pressure(cj.rho + h, cj.e + de)) - float(eos.pressure(cj.rho - h, cj.e - de))
          ) / (2.0 * h)
    assert math.sqrt(c2) == pytest.approx(cj.c, rel=1e-7)


def test_hmx_products_cj_states():
    """HMX_JWL at its reference density: 9.083 km/s, 40.5 GPa, gamma 2.87 (HMX near
    crystal density is commonly quoted at ~9.1 km/s and ~39-42 GPa); in porous beds the
    CJ speed falls with the density: 5.97, 6.71, 7.46 km/s at 65, 73, 81 % of 1900
    kg/m3 (the JWL is used there outside its fit)."""
    tmd = chapman_jouguet(HMX_JWL, HMX_JWL.rho_ref)
    assert tmd.D == pytest.approx(9083.2, rel=1e-4)
    assert tmd.P == pytest.approx(40.506e9, rel=1e-4)
    beds = [chapman_jouguet(HMX_JWL, f * 1900.0).D for f in (0.65, 0.73, 0.81)]
    assert np.allclose(beds, [5970.9, 6711.5, 7461.9], rtol=1e-4)
    assert beds[0] < beds[1] < beds[2] < tmd.D


def test_products_eos_identities():
    """energy() inverts pressure(); the Hugoniot pressure satisfies the energy jump."""
    rho = np.linspace(1500.0, 3500.0, 9)
    e = np.linspace(-2e6, 6e6, 9)
    for eos in (HMX_JWL, StiffenedGas(gamma=1.4, P_inf=3e8, q=1e6)):
        P = eos.pressure(rho, e)
        assert np.allclose(eos.energy(rho, P), e, rtol=1e-12, atol=1e-6)
        PH = eos.hugoniot_pressure(rho, 1200.0, 0.0, 1e5)
        eH = eos.energy(rho, PH)
        assert np.allclose(eH, 0.5 * (PH + 1e5) * (1.0 / 1200.0 - 1.0 / rho), rtol=1e-11)


def test_bad_fluid_input_is_named():
    with pytest.raises(InputError, match="R1 = 1 must exceed R2 = 2"):
        JWLProducts(A=1e11, B=1e9, R1=1.0, R2=2.0, omega=0.3, rho_ref=1900.0, E_det=5e6)
    with pytest.raises(InputError, match=r"JWLProducts.omega = -0.3 must be a finite number > 0"):
        JWLProducts(A=1e11, B=1e9, R1=4.0, R2=1.0, omega=-0.3, rho_ref=1900.0, E_det=5e6)
    with pytest.raises(InputError, match="gamma = 1.0 must be a finite number > 1"):
        StiffenedGas(gamma=1.0)
    with pytest.raises(InputError, match="P_inf = -1.0 must be >= 0"):
        StiffenedGas(gamma=1.4, P_inf=-1.0)
    with pytest.raises(InputError, match="rho0 = -1.0 must be a finite number > 0"):
        chapman_jouguet(HMX_JWL, -1.0)
    # a gas that releases nothing from rest has no detonation
    with pytest.raises(NumericalError, match="no sonic point"):
        chapman_jouguet(StiffenedGas(gamma=1.4, q=-1e5), 1.2, 0.0, 1e5)


@pytest.mark.parametrize("eos, rho0, P0", [
    (HMX_JWL, 5.0, 2e7), (HMX_JWL, 1500.0, 1e10), (HMX_JWL, 2400.0, 4e10),
    (StiffenedGas(gamma=1.4), 1.2, 1e5), (StiffenedGas(gamma=4.4, P_inf=6e8), 1000.0, 1e5),
])
def test_isentrope_is_de_equals_minus_p_dv(eos, rho0, P0):
    """The closed-form isentropes (JWL: P = A exp(-R1 V) + B exp(-R2 V) + C V^-(omega+1);
    stiffened gas: (P + P_inf) rho^-gamma const) pass through their state, satisfy
    de/drho = P / rho^2 (central differences, 1e-7: their own error), and compose (an
    isentrope from any of its points is itself, to 1e-12)."""
    e0 = float(eos.energy(rho0, P0))
    assert float(eos.isentrope(rho0, e0, rho0)) == pytest.approx(e0, rel=1e-13, abs=1e-6)
    for f in (0.2, 0.7, 1.3, 2.0):
        r = rho0 * f
        h = 1e-5 * r
        up, down = eos.isentrope(rho0, e0, r + h), eos.isentrope(rho0, e0, r - h)
        de = float(up - down) / (2 * h)
        e = float(eos.isentrope(rho0, e0, r))
        P = float(eos.pressure(r, e))
        assert de == pytest.approx(P / r ** 2, rel=1e-7)
        back = float(eos.isentrope(r, e, rho0))
        assert back == pytest.approx(e0, rel=1e-12, abs=1e-6 * abs(e0) + 1e-3)
