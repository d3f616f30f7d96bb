"""The end-state scan, compiled (imported only with numba and the Hayes solid).

:func:`femhotspot.steady.endstate.g_point` and
:func:`~femhotspot.steady.endstate.start_right` with the Hayes cold curve
(:func:`femhotspot.eos.hayes.hayes_cold_nd`) inlined: the formulas of the Python
path, so the two agree to round-off.  Both scans run down from the top of phi, each
point's density Newton warm-started from the point above's (2-3 iterations instead of
6-10), so the full scan and the top-down search for the last root see the same values
and the same last bracket.  A 3600-point scan costs ~0.5 ms against the array
formulas' ~2 ms; ``end_state(up=...)`` for a new material (about fifteen scans and a
Brent polish per root) takes ~6 ms (benchmarks/bench_endstate.py).
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from ..eos.hayes import hayes_cold_nd
from .endstate import g_point, start_right


@njit
def scan(grid, k, cp):
    """(g, rhos*) at every phi of ``grid``, scanning down from the top: each point's
    density from the point above's (right of its subsonic root: rhos* falls with phi
    on the way down), or from :func:`start_right` where that one had none."""
    n = grid.size
    g = np.empty(n)
    xs = np.empty(n)
    x_up = np.nan
    for i in range(n - 1, -1, -1):
        p = grid[i]
        g[i], xs[i] = _point(p, x_up, k, cp)
        x_up = xs[i]
    return g, xs


@njit
def _point(p, x_up, k, cp):
    """g_point at phi = p, warm-started from the density of the point above: Newton
    from the right of the convex branch, 2-3 iterations instead of 6-10 from
    start_right's guess; start_right's where the warm start has no subsonic root."""
    if np.isfinite(x_up):
        gi, xi = g_point(p, 1.001 * x_up, k, hayes_cold_nd, cp)
        if np.isfinite(gi):
            return gi, xi
    return g_point(p, start_right(p, k, hayes_cold_nd, cp), k, hayes_cold_nd, cp)


@njit
def last_change(grid, k, cp):
    """The largest sign change of g on ``grid``, scanning down from the top and
    skipping points where g is not finite: ``(i, j, g_i, g_j, x_i, x_j)`` with
    grid[i] < grid[j] consecutive finite points, or i = -1 when there is none.  The
    same bracket as the whole scan's last one, at a fraction of its cost."""
    j = -1
    gj = 0.0
    xj = 0.0
    x_up = np.nan
    for i in range(grid.size - 1, -1, -1):
        gi, xi = _point(grid[i], x_up, k, cp)
        x_up = xi
        if not np.isfinite(gi):
            continue
        if j >= 0 and np.sign(gi) * np.sign(gj) < 0:
            return i, j, gi, gj, xi, xj
        j, gj, xj = i, gi, xi
    return -1, -1, 0.0, 0.0, 0.0, 0.0


@njit
def g_at(p, x0, k, cp):
    """g at one phi = p, the density from ``x0``."""
    return g_point(p, x0, k, hayes_cold_nd, cp)[0]


@njit
def start(p, k, cp):
    """:func:`~femhotspot.steady.endstate.start_right` at phi = p."""
    return start_right(p, k, hayes_cold_nd, cp)
