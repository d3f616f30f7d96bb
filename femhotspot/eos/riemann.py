"""The exact Riemann problem of a stiffened gas: the reference solution of the gas phase
alone (shock tube, both wave families), against which a discretisation of the pores'
gas is verified.

A stiffened gas (:class:`~femhotspot.eos.products.StiffenedGas`, P = (gamma - 1) rho
(e + q) - gamma P_inf; an ideal gas with P_inf = 0) behaves as an ideal gas in the
shifted pressure P + P_inf (the energy offset q drops out of a wave that does not
react), so Toro's exact solver (*Riemann Solvers and Numerical Methods for Fluid
Dynamics*, 3rd ed., Springer 2009, chapter 4) carries over with P + P_inf in place of P
(Ivings, Causon and Toro, Int. J. Numer. Meth. Fluids 28 (1998) 395).  Each side may be
its own gas.  The star pressure solves f_L(p) + f_R(p) + u_R - u_L = 0 by Newton's
method from the two-rarefaction guess, safeguarded by bisection on a bracket; each f_K
is the shock branch (Rankine-Hugoniot) above p_K and the rarefaction branch (isentrope)
below it.  :func:`riemann_sample` gives (rho, u, P) at x / t.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, NumericalError
from .products import StiffenedGas

__all__ = ["RiemannSolution", "riemann", "riemann_sample"]


def _f(p, rho, P, gas):
    """f_K(p) and its derivative: the velocity jump across the K wave to pressure p."""
    g, pinf = gas.gamma, gas.P_inf
    pb, pkb = p + pinf, P + pinf
    c = math.sqrt(g * pkb / rho)
    if p > P:                                  # shock
        A = 2.0 / ((g + 1.0) * rho)
        B = (g - 1.0) / (g + 1.0) * pkb
        s = math.sqrt(A / (pb + B))
        return (p - P) * s, s * (1.0 - 0.5 * (p - P) / (pb + B))
    z = (g - 1.0) / (2.0 * g)                  # rarefaction
    r = (pb / pkb) ** z
    return 2.0 * c / (g - 1.0) * (r - 1.0), r / (rho * c) * (pkb / pb)


@dataclass(frozen=True)
class RiemannSolution:
    """The exact solution of a Riemann problem.

    Attributes
    ----------
    P_star, u_star : float
        Pressure [Pa] and velocity [m/s] between the two waves.
    rho_star_L, rho_star_R : float
        Densities either side of the contact [kg/m3].
    left, right : tuple
        The initial states (rho [kg/m3], u [m/s], P [Pa]).
    gas_L, gas_R : StiffenedGas
    waves : tuple of str
        ("shock" or "rarefaction") for the left and the right wave.
    iterations : int
        Newton iterations of the star pressure.
    """

    P_star: float
    u_star: float
    rho_star_L: float
    rho_star_R: float
    left: tuple
    right: tuple
    gas_L: StiffenedGas
    gas_R: StiffenedGas
    waves: tuple
    iterations: int


def _star_density(p, rho, P, gas):
    g, pinf = gas.gamma, gas.P_inf
    ratio = (p + pinf) / (P + pinf)
    if p > P:
        k = (g - 1.0) / (g + 1.0)
        return rho * (ratio + k) / (k * ratio + 1.0)
    return rho * ratio ** (1.0 / g)


def _check_state(name, state, gas):
    if not (isinstance(state, (tuple, list)) and len(state) == 3):
        raise InputError(f"riemann: {name} = {state!r} must be (rho [kg/m3], u [m/s], P [Pa])")
    rho, u, P = (float(x) for x in state)
    if not (math.isfinite(rho) and rho > 0 and math.isfinite(u) and math.isfinite(P)):
        raise InputError(f"riemann: {name} = {state!r} needs rho > 0 and finite u, P")
    if not P + gas.P_inf > 0.0:
        raise InputError(f"riemann: {name} pressure P = {P:g} Pa must exceed -P_inf = "
                         f"{-gas.P_inf:g} Pa")
    return rho, u, P


def riemann(left, right, gas_L: StiffenedGas, gas_R: StiffenedGas | None = None,
            tol: float = 1e-14) -> RiemannSolution:
    """Solve the Riemann problem of two stiffened-gas states (module docstring).

    Parameters
    ----------
    left, right : tuple of float
        (rho [kg/m3], u [m/s], P [Pa]) either side of x = 0 at t = 0.
    gas_L, gas_R : StiffenedGas
        The gas of each side (``gas_R`` default: ``gas_L``).
    tol : float
        Relative change of the star pressure that ends the iteration [-].

    Raises
    ------
    InputError
        A bad state, or data that open a vacuum (the two rarefactions cannot meet).
    NumericalError
        The iteration did not converge (it says where it stood).
    """
    gas_R = gas_L if gas_R is None else gas_R
    for g in (gas_L, gas_R):
        if not isinstance(g, StiffenedGas):
            raise InputError(f"riemann: the gas must be a StiffenedGas, got {g!r}")
    rl, ul, pl = _check_state("left", left, gas_L)
    rr, ur, pr = _check_state("right", right, gas_R)
    cl = math.sqrt(gas_L.gamma * (pl + gas_L.P_inf) / rl)
    cr = math.sqrt(gas_R.gamma * (pr + gas_R.P_inf) / rr)
    du = ur - ul
    pmin = -min(gas_L.P_inf, gas_R.P_inf)
    # the pressure positivity condition (Toro 4.40), with P + P_inf
    if gas_L.P_inf == gas_R.P_inf and 2.0 * cl / (gas_L.gamma - 1.0) + \
            2.0 * cr / (gas_R.gamma - 1.0) <= du:
        raise InputError(f"riemann: the data open a vacuum (u_R - u_L = {du:g} m/s is at "
                         "least the two rarefactions' escape speeds 2 c / (gamma - 1)); "
                         "no star state exists")

    def F(p):
        a, da = _f(p, rl, pl, gas_L)
        b, db = _f(p, rr, pr, gas_R)
        return a + b + du, da + db

    # two-rarefaction guess (Toro 4.46) for one gas, else the mean; bracket [lo, hi]
    if gas_L == gas_R:
        g, pinf = gas_L.gamma, gas_L.P_inf
        z = (g - 1.0) / (2.0 * g)
        num = cl + cr - 0.5 * (g - 1.0) * du
        den = cl / (pl + pinf) ** z + cr / (pr + pinf) ** z
        p = (num / den) ** (1.0 / z) - pinf if num > 0 else 0.5 * (pl + pr)
    else:
        p = 0.5 * (pl + pr)
    lo = pmin + 1e-300
    hi = max(pl, pr, p)
    while F(hi)[0] < 0.0:
        hi = 2.0 * hi + abs(pmin) + 1.0
    p = min(max(p, lo), hi)
    it = 0
    for it in range(1, 201):  # noqa: B007 (it is the count reported)
        val, d = F(p)
        if val > 0.0:
            hi = p
        else:
            lo = p
        nxt = p - val / d if d > 0.0 else 0.5 * (lo + hi)
        if not lo <= nxt <= hi:
            nxt = 0.5 * (lo + hi)
        done = abs(nxt - p) <= tol * max(abs(nxt) + max(gas_L.P_inf, gas_R.P_inf), 1e-300)
        p = nxt
        if done:
            break
    else:
        raise NumericalError(f"riemann: the star pressure did not converge (at P = {p:.10g} "
                             f"Pa, residual {F(p)[0]:.3g} m/s, after 200 iterations)")
    fl, _ = _f(p, rl, pl, gas_L)
    fr, _ = _f(p, rr, pr, gas_R)
    u = 0.5 * (ul + ur) + 0.5 * (fr - fl)
    return RiemannSolution(
        P_star=p, u_star=u, rho_star_L=_star_density(p, rl, pl, gas_L),
        rho_star_R=_star_density(p, rr, pr, gas_R), left=(rl, ul, pl), right=(rr, ur, pr),
        gas_L=gas_L, gas_R=gas_R,
        waves=("shock" if p > pl else "rarefaction", "shock" if p > pr else "rarefaction"),
        iterations=it)


def _side(s, xi, sign):
    """(rho, u, P) at xi = x / t on one side of the contact (sign -1 left, +1 right)."""
    if sign < 0:
        (rho, u, P), gas, rs = s.left, s.gas_L, s.rho_star_L
    else:
        (rho, u, P), gas, rs = s.right, s.gas_R, s.rho_star_R
    g, pinf = gas.gamma, gas.P_inf
    c = math.sqrt(g * (P + pinf) / rho)
    ps, us = s.P_star, s.u_star
    if ps > P:                                                   # shock
        S = u + sign * c * math.sqrt((g + 1.0) / (2.0 * g) * (ps + pinf) / (P + pinf)
                                     + (g - 1.0) / (2.0 * g))
        return (rho, u, P) if sign * (xi - S) > 0 else (rs, us, ps)
    cs = c * ((ps + pinf) / (P + pinf)) ** ((g - 1.0) / (2.0 * g))
    head, tail = u + sign * c, us + sign * cs
    if sign * (xi - head) > 0:
        return rho, u, P
    if sign * (xi - tail) < 0:
        return rs, us, ps
    # inside the fan: u -/+ 2 c / (gamma - 1) constant, the flow sonic on the ray
    k = 2.0 / (g + 1.0)
    cf = k * (c - sign * 0.5 * (g - 1.0) * (u - xi))
    uf = k * (-sign * c + 0.5 * (g - 1.0) * u + xi)
    rf = rho * (cf / c) ** (2.0 / (g - 1.0))
    return rf, uf, (P + pinf) * (cf / c) ** (2.0 * g / (g - 1.0)) - pinf


def riemann_sample(sol: RiemannSolution, xi) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rho [kg/m3], u [m/s], P [Pa]) at the rays xi = x / t [m/s] of a solution."""
    xi = np.atleast_1d(np.asarray(xi, float))
    out = np.array([_side(sol, x, -1 if x <= sol.u_star else 1) for x in xi])
    return out[:, 0], out[:, 1], out[:, 2]
