"""Shared machinery of the radial grain models: banded operators and the enthalpy solve.

Both discretizations are written in the unit sphere 0 <= s = r / r0 <= 1 and in the
diffusion time tau = alpha t / r0^2 (alpha = k / (rho_g Cv)), with the enthalpy in
kelvin units u = H / Cv:

    M du/dtau + K T(u) = sources,         T(u) from :class:`~.enthalpy.Enthalpy`

M and K are banded (bandwidth 1 for P1 and finite differences, 2 for P2 with the
degrees of freedom sorted by radius).  The energy of a nodal field is ``weights @ u``,
the discrete integral of u s^2 ds; the sphere average is 3 ``weights @ u``.

Each implicit stage solves M u + c K T(u) = b for u.  For the finite elements the
constants are in the left null space of K (1 @ K = 0, the basis functions sum to one)
and ``weights = 1 @ M``, so every iterate of the Newton method below conserves the
energy exactly, converged or not; the finite-difference Laplacian conserves a
slightly different weighting, see :mod:`.fd`.

The nonlinearity T(u) is piecewise linear with slopes 1 and 0.  The solve is a
semismooth Newton iteration (Jacobian M + c K diag(T'(u))), exact as soon as no node
changes piece (so one linear solve without melting); a step that moves nodes between
pieces is backtracked until it lowers the residual, and if Newton stalls the
Chernoff / Jaeger-Kacur relaxation takes over:
(M + c K) theta_new = b - M u + M theta(u), u += theta_new - theta(u), convergent
because T' <= 1.  If a stage still fails, :meth:`RadialModel.step` retries with two
half steps.  Convergence: ||M u + c K T(u) - b|| below ``tol`` times
|| |M| |u| + c |K| |T(u)| + |b| || (default 1e-12), the bound of its round-off.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

from ..errors import NumericalError
from .enthalpy import Enthalpy

__all__ = ["RadialModel", "Banded"]

_dgbsv = lapack.dgbsv
GAMMA = 2.0 - math.sqrt(2.0)  # TR-BDF2 stage fraction: both stages share c = GAMMA dt / 2


class Banded:
    """A square banded matrix stored as diagonals (offsets -b..b).

    Parameters
    ----------
    dense_or_sparse : array or scipy sparse matrix
    bw : int
        Bandwidth.
    """

    def __init__(self, A, bw: int):
        A = A.toarray() if hasattr(A, "toarray") else np.asarray(A, float)
        n = A.shape[0]
        self.n, self.bw = n, bw
        self.ab = np.zeros((2 * bw + 1, n))
        for k in range(-bw, bw + 1):
            d = np.diagonal(A, k)
            if k >= 0:
                self.ab[bw - k, k:] = d
            else:
                self.ab[bw - k, :n + k] = d
        mask = np.ones_like(A, bool)
        for k in range(-bw, bw + 1):
            mask &= ~np.eye(n, k=k, dtype=bool)
        if np.any(A[mask] != 0):
            raise ValueError("matrix has entries outside the band")

    def matvec(self, x: np.ndarray, absolute: bool = False) -> np.ndarray:
        """A @ x, or |A| @ x with ``absolute`` (for round-off bounds)."""
        bw, n = self.bw, self.n
        if absolute:
            if getattr(self, "_absab", None) is None:
                self._absab = np.abs(self.ab)
            ab = self._absab
        else:
            ab = self.ab
        y = ab[bw] * x
        for k in range(1, bw + 1):
            y[:n - k] += ab[bw - k, k:] * x[k:]
            y[k:] += ab[bw + k, :n - k] * x[:n - k]
        return y

    def dense(self) -> np.ndarray:
        """The matrix as a dense array."""
        n, bw = self.n, self.bw
        A = np.zeros((n, n))
        for k in range(-bw, bw + 1):
            idx = np.arange(max(0, -k), min(n, n - k))
            A[idx, idx + k] = self.ab[bw - k, idx + k]
        return A


class RadialModel:
    """Interface and shared solver of a radial discretization of the unit sphere.

    Subclasses set ``s`` (node positions in [0, 1], increasing), ``M``, ``K``
    (:class:`Banded`), ``weights`` (energy measure) and implement
    :meth:`deposit_profile`.

    Attributes
    ----------
    s : numpy.ndarray
        Node (degree-of-freedom) positions r / r0 [-].
    weights : numpy.ndarray
        Energy weights: ``weights @ u`` approximates the integral of u s^2 ds [-].
    name : str
        Short label, e.g. ``"FE P1"``.
    ncells : int
        Radial cells (elements or finite-difference intervals).
    """

    s: np.ndarray
    M: Banded
    K: Banded
    weights: np.ndarray
    name: str = "radial model"
    ncells: int = 0

    # ----------------------------------------------------------------- sources
    def deposit_profile(self, s_h: float) -> np.ndarray:
        """Nodal increment of u per unit of sphere-averaged heat, deposited in s < s_h.

        The heat density is uniform in s < s_h and zero outside, with sphere average 1:
        density 1 / s_h^3.  The returned vector ``du`` satisfies
        ``3 * weights @ du == 1`` to round-off.
        """
        raise NotImplementedError

    def project(self, f) -> np.ndarray:
        """Nodal increment of u for a volumetric source density f(s) (for verification)."""
        raise NotImplementedError

    def energy(self, u: np.ndarray) -> float:
        """Sphere average 3 * integral of u s^2 ds of a nodal field [K]."""
        return 3.0 * float(self.weights @ u)

    def average(self, v: np.ndarray) -> float:
        """Volume average of any nodal field over the sphere."""
        return 3.0 * float(self.weights @ v)

    # ---------------------------------------------------------- implicit stage
    def _banded_solve(self, c: float, d: np.ndarray | None, rhs: np.ndarray) -> np.ndarray:
        """Solve (M + c K diag(d)) x = rhs (d = None: all ones) with LAPACK dgbsv."""
        bw = self.M.bw
        work = np.empty((3 * bw + 1, self.M.n))
        work[:bw] = 0.0
        if d is None:
            work[bw:] = self.M.ab + c * self.K.ab
        else:
            work[bw:] = self.M.ab + c * self.K.ab * d[None, :]
        _, _, x, info = _dgbsv(bw, bw, work, rhs, overwrite_ab=1)
        if info != 0:
            raise NumericalError(f"singular stage matrix (LAPACK dgbsv info = {info})")
        return x

    def solve_stage(self, c: float, b: np.ndarray, u0: np.ndarray, law: Enthalpy,
                    tol: float = 1e-12, where: str = "") -> tuple[np.ndarray, int]:
        """Solve M u + c K T(u) = b for u; return (u, iterations).

        Parameters
        ----------
        c : float
            Stage coefficient (time step times scheme weight) [-].
        b : numpy.ndarray
            Right-hand side.
        u0 : numpy.ndarray
            Starting guess.
        law : Enthalpy
        tol : float
            Relative residual tolerance.
        where : str
            Location text for the error message.
        """
        K = self.K
        # T(u) - Ts0 = d u + off on each linear piece (solid, plateau, liquid): the
        # Newton step from a guess solves (M + c K diag(d)) u = b - c K off exactly, and
        # is the solution if no node changed piece.
        if not law.melting:
            return self._banded_solve(c, None, b), 1
        piece = law.piece(u0)
        u = u0
        rn = math.inf
        for it in range(1, 41):
            d, off = law.linearization(piece)
            rhs = b - c * K.matvec(off) if off.any() else b
            un = self._banded_solve(c, None if d.all() else d, rhs)
            new_piece = law.piece(un)
            if np.array_equal(new_piece, piece):
                return un, it
            # Some node changed piece: backtrack along the step until the residual drops
            # (the first iteration from the guess is always taken).
            rnn, scale = self._residual(c, b, un, law)
            step = 1.0
            while rnn >= rn and step > 1e-3:
                step *= 0.5
                trial = u + step * (un - u)
                rnn, scale = self._residual(c, b, trial, law)
                if rnn < rn:
                    un = trial
            if rnn <= tol * scale:
                return un, it
            if rnn >= rn:
                break
            u, piece, rn = un, law.piece(un), rnn
        return self._relax(c, b, u, law, tol, where, it)

    def _residual(self, c: float, b: np.ndarray, u: np.ndarray,
                  law: Enthalpy) -> tuple[float, float]:
        """(||M u + c K T(u) - b||, || |M| |u| + c |K| |T(u)| + |b| ||): residual, scale.

        The scale bounds the terms that cancel in the residual, entry by entry, so the
        relative residual has a round-off floor of a few machine epsilons whatever the
        step size and the grid.
        """
        T = law.temperature(u) - law.Ts0
        Mu = self.M.matvec(u)
        KT = c * self.K.matvec(T)
        bound = self.M.matvec(np.abs(u), True) + c * self.K.matvec(np.abs(T), True) + np.abs(b)
        return float(np.linalg.norm(Mu + KT - b)), float(np.linalg.norm(bound)) + 1e-300

    def _relax(self, c, b, u, law, tol, where, it0):
        """Chernoff relaxation: globally convergent since 0 <= T' <= 1."""
        M = self.M
        Ts0 = law.Ts0
        rn, scale = math.inf, 1.0
        for k in range(1, 301):
            theta = law.temperature(u) - Ts0
            rhs = b - M.matvec(u) + M.matvec(theta)
            theta_new = self._banded_solve(c, None, rhs)
            u = u + theta_new - theta
            rn, scale = self._residual(c, b, u, law)
            if rn <= tol * scale:
                return u, it0 + k
        raise NumericalError(f"enthalpy solve did not converge{where}: residual "
                             f"{rn / scale:.3e} after {it0} Newton and 300 relaxation "
                             f"iterations (tolerance {tol:g})")

    # ------------------------------------------------------------ time steps
    def step(self, u: np.ndarray, dtau: float, law: Enthalpy, scheme: str = "trbdf2",
             tol: float = 1e-12, where: str = "", depth: int = 0) -> tuple[np.ndarray, int]:
        """Advance pure conduction M du/dtau + K T(u) = 0 over ``dtau``.

        ``scheme`` is ``"euler"`` (backward Euler) or ``"trbdf2"`` (TR-BDF2 with
        gamma = 2 - sqrt(2): L-stable, second order, both stages with the same
        coefficient).  If the enthalpy solve of a stage fails, the step is retried as
        two half steps (up to 6 halvings) before the failure is reported.
        Returns (u, nonlinear iterations).
        """
        try:
            return self._step(u, dtau, law, scheme, tol, where)
        except NumericalError:
            if depth >= 6:
                raise
            u1, n1 = self.step(u, 0.5 * dtau, law, scheme, tol, where, depth + 1)
            u2, n2 = self.step(u1, 0.5 * dtau, law, scheme, tol, where, depth + 1)
            return u2, n1 + n2

    def _step(self, u, dtau, law, scheme, tol, where):
        M, K = self.M, self.K
        Ts0 = law.Ts0
        if scheme == "euler":
            return self.solve_stage(dtau, M.matvec(u), u, law, tol, where)
        c = 0.5 * GAMMA * dtau
        Mu = M.matvec(u)
        b1 = Mu - c * K.matvec(law.temperature(u) - Ts0)
        ug, n1 = self.solve_stage(c, b1, u, law, tol, where)
        g2 = GAMMA * (2.0 - GAMMA)
        b2 = (M.matvec(ug) - (1.0 - GAMMA) ** 2 * Mu) / g2
        un, n2 = self.solve_stage(c, b2, ug, law, tol, where)
        return un, n1 + n2
