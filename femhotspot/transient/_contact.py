"""The bed's tension cut-off: it carries no more tension than its cut-off (the piston's
one-sided contact is :func:`.boundary.piston_face`).

The grains' separation is one root, found the
same way on each backend's own cell thermodynamics (``Bed.separate``,
``_kernel._separate``): f(phi) = phi Ps + tension at fixed (v, e), which rises as phi
falls (the solid is compressed back and the stored energy released), is bracketed by
[0.8^k phi, phi] and solved by the Illinois variant of regula falsi (superlinear,
never leaves its bracket) until the bracket is :data:`SEPARATION_ULPS` ulp wide, or
its compressive end is within :data:`SEPARATION_RESIDUAL` of the tension it removes,
or :data:`SEPARATION_ITERATIONS` iterations have run; that end (f >= 0) is returned,
so no cell is left below the cut-off.
"""

from __future__ import annotations

from .._jit import jitable

__all__ = ["illinois_step", "SEPARATION_ITERATIONS", "SEPARATION_ULPS",
           "SEPARATION_RESIDUAL"]

#: Largest number of regula-falsi iterations of the grains' separation: bisection
#: alone would need 60 on a bracket 0.2 phi wide.
SEPARATION_ITERATIONS = 60

#: Bracket width [ulp of phi] at which the separation's iteration stops.
SEPARATION_ULPS = 4.0

#: The separation also stops when its compressive end's f is below this fraction of
#: the tension f(phi) it started from [-]: the stress left is compressive and 1e-9 of
#: what was removed (near the root f is round-off noise, and the bracket's two ends
#: can take many steps to reach 4 ulp).
SEPARATION_RESIDUAL = 1e-9


@jitable
def illinois_step(lo: float, flo: float, hi: float, fhi: float) -> float:
    """The next iterate of the Illinois regula falsi on [lo, hi] (f(lo) >= 0 > f(hi)):
    the secant point, or the midpoint where round-off puts it outside the bracket."""
    m = (lo * fhi - hi * flo) / (fhi - flo)
    if not (lo < m < hi):
        m = 0.5 * (lo + hi)
    return m
