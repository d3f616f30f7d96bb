"""The end-state scan, compiled (imported only with numba and the Hayes solid).

:func:`femhotspot.steady.endstate.g_point` and
:func:`~femhotspot.steady.endstate.start_right` with the Hayes cold curve
(:func:`femhotspot.eos.hayes.hayes_cold_nd`) inlined: the formulas of the Python
path, so the two agree to round-off.  A 3000-point scan costs ~0.2 ms instead of the
array formulas' ~2 ms of numpy overhead, which is what ``end_state(up=...)`` for a new
material spends its time on (about fifteen scans and a Brent polish per root).
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from ..eos.hayes import hayes_cold_nd
from .endstate import g_point, start_right


@njit
def scan(grid, k, cp):
    """(g, rhos*) at every phi of ``grid``, each point's density from its own start."""
    n = grid.size
    g = np.empty(n)
    xs = np.empty(n)
    for i in range(n):
        p = grid[i]
        g[i], xs[i] = g_point(p, start_right(p, k, hayes_cold_nd, cp), k, hayes_cold_nd,
                              cp)
    return g, xs


@njit
def last_change(grid, k, cp):
    """The largest sign change of g on ``grid``, scanning down from the top and
    skipping points where g is not finite: ``(i, j, g_i, g_j, x_i, x_j)`` with
    grid[i] < grid[j] consecutive finite points, or i = -1 when there is none.  The
    same bracket as the whole scan's last one, at a fraction of its cost."""
    j = -1
    gj = 0.0
    xj = 0.0
    for i in range(grid.size - 1, -1, -1):
        p = grid[i]
        gi, xi = g_point(p, start_right(p, k, hayes_cold_nd, cp), k, hayes_cold_nd, cp)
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
