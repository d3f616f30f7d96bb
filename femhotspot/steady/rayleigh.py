"""The energy-line solve: the one place that finds the solid density of a wave state.

The three conservation laws integrate to algebraic constants across a steady wave
(state ahead: phi = phit = phi0, rhos* = 1, v* = -1, Ps = 0, e = 0):

    rhos* phi v* = -phi0
    Ps* = phi0/phi - phi0^2 / (rhos* phi^2)                  (Rayleigh line)
    es* + B* + Ps*/rhos* + v*^2/2 = 1/2                      (energy)

A wave that runs into another steady state (the plastic wave of a two-wave structure
runs into the yield state) has the same three lines with that state's constants:
mass flux ``mass``, momentum flux ``mom`` and total enthalpy ``h0``
(:class:`femhotspot.material.scaling.WaveScales`), so that with c = mom/phi and
b = (mass/phi)^2 the Rayleigh line is Ps* = c - b/rhos*, v* = -sqrt(b)/rhos* and the
energy line es* = h0 - B* - c/rhos* + b/(2 rhos*^2).  From the ambient bed c = phi0/phi,
b = c^2 and h0 = 1/2: every formula below is written once, for any upstream state.

For given (phi, B) these and the EOS, Ps* = Pc*(x) + g0 (es* - ec*(x)) with
x = rhos*, leave one scalar equation

    F(x) = g0 T*(x) + Pc*(x) - Ps*_Rayleigh(x) = 0,    T* = es* - ec* = Cv (T - Ts0) / D^2.

F is U-shaped in x: its minimum is the sonic point (relative flow speed = solid sound
speed), its larger root is the subsonic branch and its smaller root the supersonic
one.  Every state in the wave (the ambient state of a subsonic wave, the post-shock
state of a supersonic one and all states behind it) lies on the subsonic branch, so
the solvers here return the larger root, by Newton from the right (F is convex there)
with a bisection safeguard.  For phi = phi0, B = 0 and D > Csonic the larger root is
exactly the shock jump (the smaller one, x = 1, is the state ahead).

The derivative uses the consistency relation dec*/dx = (Pc* - a3) / x^2 of every EOS
behind :class:`femhotspot.eos.SolidEOSBase`, so an EOS supplies only its cold curve.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from .._jit import jitable
from ..material.scaling import WaveScales

__all__ = ["energy_line", "solve_density", "density_scalar", "density_rate", "line_terms",
           "density_newton", "rate_terms"]


def energy_line(x, c, b, Bs, sc: WaveScales):
    """Energy-line residual F(x), dF/dx and T* at x = rhos* (floats or arrays).

    Parameters
    ----------
    x : float or array
        Solid density ratio rhos / rhos0 [-].
    c, b : float or array
        The Rayleigh-line constants at phi, :meth:`WaveScales.line` (phi0 / phi and its
        square from the ambient bed) [-].
    Bs : float or array
        B / D^2 [-].
    sc : WaveScales

    Returns
    -------
    F, dF, Ts
        Residual [-], its derivative in x [-], and T* = Cv (T - Ts0) / D^2 [-].
    """
    pc, dpc, ec = sc.cold(x)
    return line_terms(x, c, b, sc.h0, Bs, sc.g0, sc.a3, pc, dpc, ec)


@jitable
def line_terms(x, c, b, h0, Bs, g0, a3, pc, dpc, ec):
    """(F, dF/dx, T*) of :func:`energy_line` from the cold curve's (Pc*, dPc*/dx, ec*);
    ``h0`` is the wave's total-enthalpy constant (1/2 from the ambient bed)."""
    ix = 1.0 / x
    Ts = h0 - Bs - c * ix + 0.5 * b * ix * ix - ec
    F = g0 * Ts + pc - c + b * ix
    dTs = c * ix * ix - b * ix * ix * ix - (pc - a3) * ix * ix
    dF = g0 * dTs + dpc - b * ix * ix
    return F, dF, Ts


@jitable
def call_cold(x, cold):
    """``cold(x)``: the cold-curve argument of the generic formulas for a Python callable
    (compiled kernels pass a compiled curve and its constants instead)."""
    return cold(x)


def solve_density(phi: ArrayLike, Bstar: ArrayLike, sc: WaveScales,
                  x0: ArrayLike | None = None, tol: float = 1e-14) -> np.ndarray:
    """Solid density ratio rhos* on the subsonic branch of the energy line (vectorised).

    Parameters
    ----------
    phi : array_like
        Solid volume fraction [-].
    Bstar : array_like
        Compaction potential energy B / D^2 [-].
    sc : WaveScales
    x0 : array_like, optional
        Starting guess(es) to the right of the root; default: found by growing 1.5.
    tol : float
        Relative step tolerance of the Newton iteration.

    Returns
    -------
    numpy.ndarray
        rhos* (NaN where no subsonic state exists: the flow would be choked).
    """
    phi, Bs = np.broadcast_arrays(np.asarray(phi, float), np.asarray(Bstar, float))
    c, b = sc.line(phi)
    x = np.full(phi.shape, 1.5) if x0 is None else np.broadcast_to(
        np.asarray(x0, float), phi.shape).copy()
    with np.errstate(invalid="ignore", over="ignore"):
        F, dF, _ = energy_line(x, c, b, Bs, sc)
        for _ in range(200):
            bad = (F <= 0) | (dF <= 0)
            if not bad.any():
                break
            x = np.where(bad, x * 1.25, x)
            F, dF, _ = energy_line(x, c, b, Bs, sc)
        hi = x.copy()
        lo = np.zeros_like(x)
        for _ in range(100):
            step = F / dF
            done = np.abs(step) <= tol * x
            if done.all():
                break
            xn = x - step
            # Newton from the right of a convex branch never leaves (lo, hi); if it
            # would, bisect instead.
            outside = (xn <= lo) | (xn > hi) | ~np.isfinite(xn)
            xn = np.where(outside, 0.5 * (lo + hi), xn)
            x = np.where(done, x, xn)
            F, dF, _ = energy_line(x, c, b, Bs, sc)
            hi = np.where(F > 0, np.minimum(hi, x), hi)
            lo = np.where(F < 0, np.maximum(lo, x), lo)
        ok = dF > 0
        # Left of the sonic point the larger root does not exist (min F > 0).
        pc, _, _ = sc.cold(x)
        ok &= np.abs(F) <= 1e-10 * (1.0 + np.abs(pc) + sc.g0 * np.abs(sc.a3))
    return np.where(ok, x, np.nan)


def density_scalar(phi: float, Bs: float, sc: WaveScales, x: float) -> float:
    """Scalar, warm-started :func:`solve_density` for ODE right-hand sides.

    ``x`` is the previous root; returns NaN when the subsonic root is lost.
    """
    return density_newton(phi, Bs, sc.mass, sc.mom, sc.h0, sc.g0, sc.a3, x, call_cold,
                          sc.cold)


@jitable
def density_newton(phi, Bs, mass, mom, h0, g0, a3, x, cold, cp):
    """:func:`density_scalar` on floats, with the cold curve ``cold(x, cp)`` (one source
    for the Python right-hand sides and the compiled ones); ``mass``, ``mom``, ``h0``
    are the wave's constants (:class:`WaveScales`)."""
    c = mom / phi
    m = mass / phi
    b = m * m
    hi = math.inf
    lo = 0.0
    F = math.nan
    for _ in range(60):
        pc, dpc, ec = cold(x, cp)
        F, dF, _ = line_terms(x, c, b, h0, Bs, g0, a3, pc, dpc, ec)
        if F > 0:
            hi = min(hi, x)
        elif F < 0:
            lo = max(lo, x)
        if not dF > 0:
            if F < 0:  # left of the sonic point: move right
                xn = 2.0 * x if hi == math.inf else 0.5 * (x + hi)
            else:
                return math.nan
        else:
            xn = x - F / dF
            if abs(xn - x) <= 1e-15 * x:
                return xn
            if not (lo < xn <= hi):
                xn = 0.5 * (lo + hi) if hi < math.inf else 2.0 * x
        x = xn
    return x if abs(F) < 1e-12 else math.nan


def density_rate(x, phi, dphi, dB, Bs, sc: WaveScales):
    """dx/dxi* along the wave by implicit differentiation of F(x; phi, B) = 0.

    ``dphi`` and ``dB`` are dphi/dxi* and dB*/dxi*; floats or arrays.
    Returns (dx/dxi*, T*).
    """
    return rate_terms(x, phi, dphi, dB, Bs, sc.mass, sc.mom, sc.h0, sc.g0, sc.a3,
                      call_cold, sc.cold)


@jitable
def rate_terms(x, phi, dphi, dB, Bs, mass, mom, h0, g0, a3, cold, cp):
    """:func:`density_rate` with the cold curve ``cold(x, cp)`` (floats or arrays)."""
    c = mom / phi
    m = mass / phi
    b = m * m
    pc, dpc, ec = cold(x, cp)
    _, dFdx, Ts = line_terms(x, c, b, h0, Bs, g0, a3, pc, dpc, ec)
    ix = 1.0 / x
    dFdc = -g0 * ix - 1.0
    dFdb = 0.5 * g0 * ix * ix + ix
    dFdphi = (-dFdc * c - 2.0 * dFdb * b) / phi
    return -(dFdphi * dphi - g0 * dB) / dFdx, Ts


# ------------------------------------------------- a general upstream state (SI)
def jump_density(phi: float, B: float, m: float, momentum: float, enthalpy: float,
                 solid) -> float:
    """Solid density [kg/m3] behind a steady wave from a general upstream state.

    The same energy line as :func:`energy_line`, in SI and with the constants of any
    upstream state: mass flux ``m`` = rho v [kg/(m2 s)] (v < 0 in the wave frame),
    momentum flux ``momentum`` = P + m v [Pa] and total enthalpy ``enthalpy`` =
    e + P/rho + v^2/2 [J/kg].  For (phi, B) the state behind has rho = phi rhos,
    P = phi Ps, v = m / rho and

        F(rhos) = Ps_EOS(rhos, es) - (momentum - m^2/rho) / phi,
        es = enthalpy - B - (momentum - m^2/rho)/rho - v^2/2,

    whose larger root (the subsonic branch, as in the module docstring) is returned;
    NaN if there is none.  From the ambient state it reproduces :func:`solve_density`
    (a test checks it); the two-wave end states use it from the yield state.
    """
    from scipy.optimize import brentq, minimize_scalar

    def F(rhos):
        rho = phi * rhos
        v = m / rho
        P = momentum - m * v
        es = enthalpy - B - P / rho - 0.5 * v * v
        return float(solid.pressure_from_energy(rhos, es)) - P / phi

    r0 = solid.rhos0
    hi = 1.5 * r0
    rmax = min(solid.max_density(), 20.0 * r0) * (1.0 - 1e-12)
    while F(hi) <= 0.0 and hi < rmax:
        hi = min(1.25 * hi, rmax)
    if not F(hi) > 0.0:
        return math.nan
    lo_bound = 0.2 * r0
    res = minimize_scalar(F, bounds=(lo_bound, hi), method="bounded",
                          options={"xatol": 1e-12 * r0})
    lo = float(res.x)
    if not F(lo) < 0.0:
        return math.nan
    return float(brentq(F, lo, hi, xtol=1e-14 * r0, rtol=1e-15, maxiter=200))
