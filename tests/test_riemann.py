"""The exact Riemann solver of a stiffened gas (issue 33, item 4b's reference): Toro's
tabulated solutions, and the jump conditions and invariants of every wave it builds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from femhotspot.eos.products import StiffenedGas
from femhotspot.eos.riemann import riemann, riemann_sample
from femhotspot.errors import InputError

AIR = StiffenedGas(gamma=1.4)
WATER = StiffenedGas(gamma=4.4, P_inf=6e8)      # the stiffened-gas water of many decks

# Toro, Riemann Solvers and Numerical Methods for Fluid Dynamics (2009), Table 4.3:
# (left, right, p*, u*, rho*L, rho*R).  His iteration stops at a relative change of
# 1e-6 and the table prints 6 digits (test 5 starts from its states so rounded), so
# the comparison is at 1e-5.
TORO = [
    ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 0.30313, 0.92745, 0.42632, 0.26557),
    ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), 0.00189, 0.0, 0.02185, 0.02185),
    ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), 460.894, 19.5975, 0.57506, 5.99924),
    ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), 46.0950, -6.19633, 5.99242, 0.57511),
    ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950), 1691.64, 8.68975,
     14.2823, 31.0426),
]


@pytest.mark.parametrize("case", TORO, ids=[f"toro-{i + 1}" for i in range(5)])
def test_toro_table(case):
    L, R, p, u, rl, rr = case
    s = riemann(L, R, AIR)
    assert s.P_star == pytest.approx(p, rel=1e-5 if p > 0.01 else 3e-3)
    assert s.u_star == pytest.approx(u, rel=1e-5, abs=1e-6)
    assert s.rho_star_L == pytest.approx(rl, rel=1e-4)
    assert s.rho_star_R == pytest.approx(rr, rel=1e-4)


def _energy(gas, rho, P):
    return (P + gas.gamma * gas.P_inf) / ((gas.gamma - 1.0) * rho) - gas.q


@pytest.mark.parametrize("gas,L,R", [
    (AIR, (1.0, 0.0, 1.0), (0.125, 0.0, 0.1)),                 # rarefaction | shock
    (AIR, (5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.095)),  # shock | shock
    (AIR, (1.0, -2.0, 0.4), (1.0, 2.0, 0.4)),                  # rarefaction | rarefaction
    (WATER, (1000.0, 0.0, 1e9), (1000.0, 0.0, 1e5)),           # water shock tube
    (WATER, (1000.0, 0.0, 1e5), (1000.0, 0.0, 1e9)),
])
def test_every_wave_keeps_its_jump_conditions(gas, L, R):
    """Across a shock mass, momentum and energy fluxes are continuous in its frame
    (1e-10); across a fan the isentrope (P + P_inf) / rho^gamma and the Riemann
    invariant u +- 2 c / (gamma - 1) hold (1e-10); at the contact P and u are
    continuous; far from the waves the data are untouched."""
    s = riemann(L, R, gas)
    rl, ul, pl = L
    rr, ur, pr = R
    g, pinf = gas.gamma, gas.P_inf
    cl, cr = math.sqrt(g * (pl + pinf) / rl), math.sqrt(g * (pr + pinf) / rr)
    for side, (rho, u, P), rs, c, sign in (("L", L, s.rho_star_L, cl, -1),
                                           ("R", R, s.rho_star_R, cr, 1)):
        ps, us = s.P_star, s.u_star
        if s.waves[0 if side == "L" else 1] == "shock":
            S = (rs * us - rho * u) / (rs - rho)            # the shock speed from mass
            m = rho * (u - S)
            assert m == pytest.approx(rs * (us - S), rel=1e-10)
            assert P + m * (u - S) == pytest.approx(ps + m * (us - S), rel=1e-10)
            h0 = _energy(gas, rho, P) + P / rho + 0.5 * (u - S) ** 2
            h1 = _energy(gas, rs, ps) + ps / rs + 0.5 * (us - S) ** 2
            assert h0 == pytest.approx(h1, rel=1e-10)
            # the sampled solution has the shock where the jumps put it
            d = 1e-9 * (abs(S) + c)
            before, after = riemann_sample(s, [S - d, S + d])[0]
            assert (before, after) == pytest.approx((rho, rs) if side == "L" else (rs, rho))
        else:
            xi = np.linspace(u + sign * c, us + sign * math.sqrt(g * (ps + pinf) / rs), 7)
            rf, uf, pf = riemann_sample(s, xi)
            ent = (pf + pinf) / rf ** g
            assert np.allclose(ent, (P + pinf) / rho ** g, rtol=1e-10)
            cf = np.sqrt(g * (pf + pinf) / rf)
            inv = uf - sign * 2.0 * cf / (g - 1.0)
            assert np.allclose(inv, u - sign * 2.0 * c / (g - 1.0), rtol=1e-10, atol=1e-10)
            # a ray inside the fan is sonic: u -+ c = xi
            assert np.allclose(uf + sign * cf, xi, rtol=1e-10, atol=1e-9 * c)
    far = riemann_sample(s, [-1e6, 1e6])
    assert np.allclose([far[0][0], far[1][0], far[2][0]], L)
    assert np.allclose([far[0][1], far[1][1], far[2][1]], R)
    near = riemann_sample(s, [s.u_star - 1e-9, s.u_star + 1e-9])
    assert np.allclose(near[2], s.P_star, rtol=1e-12) and np.allclose(near[1], s.u_star)


def test_bad_riemann_input_is_named():
    with pytest.raises(InputError, match="open a vacuum"):
        riemann((1.0, -20.0, 0.4), (1.0, 20.0, 0.4), AIR)
    with pytest.raises(InputError, match=r"left = \(1.0, 0.0\) must be"):
        riemann((1.0, 0.0), (1.0, 0.0, 1.0), AIR)
    with pytest.raises(InputError, match="needs rho > 0"):
        riemann((0.0, 0.0, 1.0), (1.0, 0.0, 1.0), AIR)
    with pytest.raises(InputError, match="must exceed -P_inf"):
        riemann((1000.0, 0.0, -7e8), (1000.0, 0.0, 1e5), WATER)
    with pytest.raises(InputError, match="must be a StiffenedGas"):
        riemann((1.0, 0.0, 1.0), (1.0, 0.0, 1.0), "air")
