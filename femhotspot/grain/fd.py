"""The thesis' finite-difference method of lines on a uniform radial grid (Section 4.3.2.1).

Nodes s_j = j h, j = 0..nr, h = 1 / nr (the listing's ``nrgridps = 100`` points are
nr = 99 intervals).  Second-order central differences of the spherical Laplacian,

    (L T)_j = ((1 + 1/j) T_{j+1} - 2 T_j + (1 - 1/j) T_{j-1}) / h^2,   0 < j < nr
    (L T)_0 = 6 (T_1 - T_0) / h^2        (the spherical limit 3 T''; the listing uses T'')
    (L T)_nr = 2 (T_{nr-1} - T_nr) / h^2 (adiabatic: mirror node)

and the same enthalpy treatment and time stepping as the finite-element model (the
listing's melt logic, ``0.0<Y<1.0``, is not a range test in MATLAB and is not copied).

Energy.  This Laplacian conserves exactly sum_j c_j theta_j with c_0 = 0, c_j = j^2 h^3 and
c_nr = nr (nr - 1) h^3 / 2, whose total (1 - h^2) / 3 falls short of the sphere's 1/3:
it is not the integral of the grid function.  We measure the grain energy of both
models the same way, as the integral of s^2 times the piecewise-linear interpolant of
the nodal values, so the finite-difference ledger drifts at O(h^2) (8.7e-4 at
nr = 100 in the 106 m/s wave, the largest of the thesis' cases; ``hotspot.ledger_warn_fd``
= 1e-2): that, not round-off, limits it.

Sources are nodal: the compaction heat goes to the nodes with s_j <= s_h (at least the
first two nodes), uniformly, scaled so that the deposited energy in that measure is
exact; the listing deposits (r0/rc)^3 at those nodes unscaled, which misplaces an
O(h / s_h) fraction of the energy while the hot spot spans only a few nodes.
"""

from __future__ import annotations

import numpy as np

from .._deprecate import renamed_argument
from ..errors import InputError
from .base import Banded, RadialModel

__all__ = ["FiniteDifference", "conserved_weights"]


def _p1_weights(s: np.ndarray) -> np.ndarray:
    """Integral of s^2 times each P1 hat function on the grid s (exact)."""
    w = np.zeros_like(s)
    a, b = s[:-1], s[1:]
    h = b - a
    # hat rising on [a, b] toward b and falling toward a: integral of s^2 * shape
    left = h * (b ** 2 / 12 + a * b / 6 + a ** 2 / 4)      # shape (b - s)/h at node a
    right = h * (a ** 2 / 12 + a * b / 6 + b ** 2 / 4)     # shape (s - a)/h at node b
    w[:-1] += left
    w[1:] += right
    return w


def conserved_weights(nr: int) -> np.ndarray:
    """Weights c with c @ L = 0 for the finite-difference Laplacian on nr intervals."""
    h = 1.0 / nr
    j = np.arange(nr + 1, dtype=float)
    c = j ** 2
    c[-1] = nr * (nr - 1) / 2.0
    return c * h ** 3


class FiniteDifference(RadialModel):
    """Method of lines on ``nr`` uniform intervals (nr + 1 nodes).

    Parameters
    ----------
    nr : int
        Number of intervals.
    listing : bool
        Reproduce the listing instead: centre node 2 (T_1 - T_0) / h^2 (that is T'',
        a third of the spherical limit) and the unscaled nodal deposit 1 / s_h^3 at the
        nodes s_j <= s_h.
    """

    def __init__(self, nr: int, listing: bool = False):
        if isinstance(nr, bool) or not isinstance(nr, (int, np.integer)) or nr < 2:
            raise InputError(f"hotspot.nr must be an integer >= 2, got {nr!r}")
        self.name = "FD (listing)" if listing else "FD"
        self.listing = listing
        self.ncells = int(nr)
        n = nr + 1
        h = 1.0 / nr
        self.s = np.linspace(0.0, 1.0, n)
        j = np.arange(1, nr, dtype=float)
        centre = 2.0 if listing else 6.0
        main = np.concatenate([[-centre], np.full(nr - 1, -2.0), [-2.0]])
        upper = np.concatenate([[centre], 1.0 + 1.0 / j])
        lower = np.concatenate([1.0 - 1.0 / j, [2.0]])
        self.M = Banded.from_diagonals({-1: np.zeros(n - 1), 0: np.ones(n),
                                        1: np.zeros(n - 1)}, n)
        self.K = Banded.from_diagonals({-1: -lower / h ** 2, 0: -main / h ** 2,
                                        1: -upper / h ** 2}, n)
        self.weights = _p1_weights(self.s)
        self.h = h

    def deposit_profile(self, s_h: float | np.ndarray) -> np.ndarray:
        sh = np.atleast_1d(np.asarray(s_h, float))
        if not np.all(sh > 0.0):
            raise InputError(f"heated radius fraction must be > 0, got {s_h}")
        sh = np.minimum(sh, 1.0)
        s = self.s[None, :]
        if self.listing:
            dtheta = np.where(s <= sh[:, None], 1.0 / sh[:, None] ** 3, 0.0)
        else:
            heated = s <= np.maximum(sh, self.s[1] * (1 + 1e-12))[:, None]
            dtheta = np.where(heated, 1.0, 0.0)
            dtheta /= 3.0 * (dtheta @ self.weights)[:, None]
        dtheta[sh >= 1.0] = 1.0
        return dtheta if np.ndim(s_h) else dtheta[0]

    def project(self, f) -> np.ndarray:
        return np.asarray(f(self.s), float)

    def interpolate(self, f) -> np.ndarray:
        """Nodal values of f(s)."""
        return np.asarray(f(self.s), float)

    @renamed_argument("u", "theta")
    def l2_error(self, theta: np.ndarray, exact) -> float:
        """Discrete L2 error sqrt(sum w_j (theta_j - exact(s_j))^2) with the energy weights."""
        return float(np.sqrt(self.weights @ (theta - exact(self.s)) ** 2))
