"""The per-node formulas of the rate laws, written once: jitable, so that the numpy
path calls them on arrays and the compiled reacting kernel (:mod:`._react_kernel`) on
floats.  The law objects that use them are :mod:`.rates` (which re-exports every name
here, the import paths of before)."""

from __future__ import annotations

import numpy as np

from .._jit import jitable, select

__all__ = ["rate_constant", "reaction_rate", "first_order_root", "step_ratio",
           "local_reacted", "chain_rate", "chain_ratio", "chain_step"]


@jitable
def rate_constant(T, lnZ, Ta):
    """k(T) = exp(lnZ - Ta / T) [1/s]; temperatures below 1 K count as 1 K (Newton
    iterates may pass through them)."""
    return np.exp(lnZ - Ta / np.maximum(T, 1.0))


@jitable
def reaction_rate(T, lam, lnZ, Ta, order, m, seed):
    """d(reacted)/dt = k(T) (1 - lambda)^n (lambda + seed)^m [1/s] (zero once a node
    has fully reacted, whatever the order)."""
    rem = np.maximum(1.0 - lam, 0.0)
    out = rate_constant(T, lnZ, Ta) * ((rem > 0.0) * rem ** order)
    return out * (lam + seed) ** m if m else out


@jitable
def first_order_root(a, hk):
    """Root of lambda - a = hk (1 - lambda) and its derivative d lambda / d hk."""
    # divided twice, not by the square: a huge hk (Z = 1e300) must not overflow
    return (a + hk) / (1.0 + hk), (1.0 - a) / (1.0 + hk) / (1.0 + hk)


@jitable
def step_ratio(q, Ta, dl, T_lo, dlnk, dlambda):
    """A node's step-control ratio: the rise of ln k by the reaction's own heat,
    q |dlambda| Ta / T^2, over ``dlnk``, or |dlambda| over ``dlambda`` (the larger;
    the step is accepted when the largest over the nodes is <= 1)."""
    heat = q * np.abs(dl) * Ta / np.maximum(T_lo, 1.0) ** 2
    return np.maximum(heat / dlnk, np.abs(dl) / dlambda)


@jitable
def _autocatalytic_root(a, hk, n, m, seed):
    """Bisection for lambda - a = hk (1 - lambda)^n (lambda + seed)^m on [a, 1] (64
    halvings) and dlambda/dhk; arrays or floats."""
    lo, hi = a + 0.0, a * 0.0 + 1.0
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        neg = mid - a - hk * (np.maximum(1.0 - mid, 0.0) ** n * (mid + seed) ** m) < 0.0
        lo, hi = select(neg, mid, lo), select(neg, hi, mid)
    lam = 0.5 * (lo + hi)
    f = np.maximum(1.0 - lam, 0.0) ** n * (lam + seed) ** m
    df = ((-n * np.maximum(1.0 - lam, 1e-300) ** (n - 1.0) * (lam + seed) ** m if n else 0.0)
          + np.maximum(1.0 - lam, 0.0) ** n * m * (lam + seed) ** (m - 1.0))
    g1 = 1.0 - hk * df
    return lam, f / select(np.abs(g1) > 1e-300, g1, 1e-300)


@jitable
def _nth_order_root(a, hk, n):
    """Bisection for lambda - a = hk (1 - lambda)^n on [a, 1] (its slope is unbounded
    at lambda = 1 for n < 1, which defeats Newton there; 64 halvings reach round-off)
    and dlambda/dhk; arrays or floats."""
    lo, hi = a + 0.0, a * 0.0 + 1.0
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        neg = mid - a - hk * (1.0 - mid) ** n < 0.0
        lo, hi = select(neg, mid, lo), select(neg, hi, mid)
    lam = 0.5 * (lo + hi)
    rem = np.maximum(1.0 - lam, 0.0)
    dg = 1.0 + hk * n * select(rem > 0, rem, 1e-300) ** (n - 1.0)
    return lam, rem ** n / dg


@jitable
def local_reacted(a, hk, n, m=0.0, seed=0.0):
    """Root lambda in [a, 1] of lambda - a = hk (1 - lambda)^n (lambda + seed)^m, and
    dlambda/d(hk), on arrays (the numpy path) or floats (the compiled kernel: one
    source for both).

    ``a`` must lie in [0, 1] and ``hk`` >= 0.  For m = 0 the root is unique; with the
    autocatalytic factor (m > 0) the equation may have several roots once hk is large,
    and bisection from [a, 1] returns one of them (the step control keeps hk small
    enough that the root next to a is the only one).
    """
    if m > 0.0:
        return _autocatalytic_root(a, hk, n, m, seed)
    if n == 1.0:
        return first_order_root(a, hk)
    if n == 0.0:
        raw = a + hk
        return np.minimum(raw, 1.0), select(raw < 1.0, 1.0, 0.0)
    # g(lam) = lam - a - hk (1 - lam)^n increases on [a, 1] from g(a) <= 0 to
    # g(1) = 1 - a >= 0
    return _nth_order_root(a, hk, n)


@jitable
def chain_rate(T, prev, lamj, lnZ, Ta):
    """dx_j/dt = k_j(T) (x_{j-1} - x_j) of a sequential chain [1/s]; arrays or floats."""
    return rate_constant(T, lnZ, Ta) * (prev - lamj)


@jitable
def chain_ratio(q, dR, big, top, T_lo, dlnk, dlambda):
    """A chain node's step-control ratio: the rise of the fastest ln k by the heat set
    free, q |dR| max(Ta) / T^2, over ``dlnk``, or the largest extent change ``big`` over
    ``dlambda`` (the larger); arrays or floats."""
    heat = q * np.abs(dR) * (top / np.maximum(T_lo, 1.0) ** 2)
    return np.maximum(heat / dlnk, big / dlambda)


@jitable
def chain_step(aj, prev, dprev, h, T, lnZ, Ta):
    """One step of a sequential chain's backward-Euler node solve, x_j = (a_j + h k_j
    x_{j-1}) / (1 + h k_j), and dx_j/dT from dx_{j-1}/dT = ``dprev``; arrays or floats
    (SequentialRate.local_solve and the compiled kernel)."""
    hk = h * rate_constant(T, lnZ, Ta)
    xj = (aj + hk * prev) / (1.0 + hk)
    dxj = ((prev - aj) / (1.0 + hk) / (1.0 + hk) * hk * Ta / np.maximum(T, 1.0) ** 2
           + hk / (1.0 + hk) * dprev)
    return xj, dxj
