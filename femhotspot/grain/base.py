"""Shared machinery of the radial grain models: banded operators and the enthalpy solve.

Both discretizations are written in the unit sphere 0 <= s = r / r0 <= 1 and in the
diffusion time tau = alpha t / r0^2 (alpha = k / (rho_g Cv)), with the enthalpy in
kelvin units theta = H / Cv:

    M dtheta/dtau + K T(theta) = sources,         T(theta) from :class:`~.enthalpy.Enthalpy`

M and K are banded (bandwidth 1 for P1 and finite differences, 2 for P2 with the
degrees of freedom sorted by radius).  The energy of a nodal field is ``weights @ theta``,
the discrete integral of theta s^2 ds; the sphere average is 3 ``weights @ theta``.

Each implicit stage solves M theta + c K T(theta) = b for theta.  For the finite elements the
constants are in the left null space of K (1 @ K = 0, the basis functions sum to one)
and ``weights = 1 @ M``, so every iterate of the Newton method below conserves the
energy exactly, converged or not; the finite-difference Laplacian conserves a
slightly different weighting, see :mod:`.fd`.

The nonlinearity T(theta) is piecewise linear with slopes 1 and 0 (with a tabulated Cv(T),
slopes Cv_ref / Cv(T) on the table's segments).  The solve is a
semismooth Newton iteration (Jacobian M + c K diag(T'(theta))), exact as soon as no node
changes piece (so one linear solve without melting); a step that moves nodes between
pieces is backtracked until it lowers the residual, and if Newton stalls the
Chernoff / Jaeger-Kacur relaxation takes over:
(M + c K) e_new = b - M theta + M e(theta), theta += e_new - e(theta) with
e = T - Ts0, convergent because T' <= 1 (scaled by the largest slope for a Cv(T)).  If a
stage still fails, :meth:`RadialModel.step` retries that sphere with two half steps.  Convergence:
``||M theta + c K T(theta) - b||`` below ``tol`` times
``|| |M| |theta| + c |K| |T(theta)| + |b| ||`` (default 1e-12), the bound of its round-off.

Batches.  Every operation takes one sphere, theta of shape (n,), or a batch of spheres,
theta of shape (nb, n), each with its own step dtau (and, in the caller, its own radius and
sources).  A batch is solved as one banded system of size nb n: the per-sphere band
matrices are laid side by side in LAPACK's band storage, where the entries that would
couple the last node of one sphere to the first of the next are the (zero) out-of-range
corners of each sphere's band, so the system is block diagonal by construction.  The
Newton iteration runs on the spheres that have not converged yet; a sphere is never
touched after it has converged, so a batch of N gives the N single-sphere results to
round-off.  The iteration itself is written once, in :mod:`.stage`, for this numpy
path and the compiled march alike.  Matrices are kept banded end to end (memory
O(n bw), never O(n^2)).
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.linalg import lapack

from .._deprecate import renamed_argument
from ..errors import NumericalError
from . import stage as _stage
from .enthalpy import Enthalpy
from .stage import GAMMA  # noqa: F401 (its old home)

__all__ = ["RadialModel", "Banded"]

_dgbsv = lapack.dgbsv
_dgtsv = lapack.dgtsv


class Banded:
    """A square banded matrix stored as diagonals (LAPACK band storage, offsets -b..b).

    Parameters
    ----------
    A : scipy sparse matrix or array
        The matrix; only its diagonals within the band are read (a sparse matrix is
        never densified).
    bw : int
        Bandwidth.
    """

    def __init__(self, A, bw: int):
        A = sparse.csr_matrix(A)
        n = A.shape[0]
        self.n, self.bw = n, bw
        self.ab = np.zeros((2 * bw + 1, n))
        for k in range(-bw, bw + 1):
            d = A.diagonal(k)
            if k >= 0:
                self.ab[bw - k, k:] = d
            else:
                self.ab[bw - k, :n + k] = d
        outside = sparse.triu(A, bw + 1).count_nonzero() + sparse.tril(A, -bw - 1).count_nonzero()
        if outside:
            raise ValueError("matrix has entries outside the band")
        self._absab = np.abs(self.ab)

    @classmethod
    def from_diagonals(cls, diagonals: dict[int, np.ndarray], n: int) -> Banded:
        """Build from ``{offset: values}`` (values of length ``n - abs(offset)``)."""
        bw = max(abs(k) for k in diagonals)
        return cls(sparse.diags(list(diagonals.values()), list(diagonals.keys()),
                                shape=(n, n), format="csr"), bw)

    def matvec(self, x: np.ndarray, absolute: bool = False) -> np.ndarray:
        """A @ x (x of shape (n,) or (nb, n)), or ``|A| @ x`` with ``absolute``."""
        bw, n = self.bw, self.n
        ab = self._absab if absolute else self.ab
        y = ab[bw] * x
        for k in range(1, bw + 1):
            y[..., :n - k] += ab[bw - k, k:] * x[..., k:]
            y[..., k:] += ab[bw + k, :n - k] * x[..., :n - k]
        return y

    def tosparse(self) -> sparse.csr_matrix:
        """The matrix as a scipy sparse matrix."""
        n, bw = self.n, self.bw
        diags, offs = [], []
        for k in range(-bw, bw + 1):
            idx = np.arange(max(0, -k), min(n, n - k))
            diags.append(self.ab[bw - k, idx + k])
            offs.append(k)
        return sparse.diags(diags, offs, shape=(n, n), format="csr")

    def dense(self) -> np.ndarray:
        """The matrix as a dense array (for small test matrices only)."""
        return self.tosparse().toarray()


def per_sphere(x: np.ndarray, nb: int) -> np.ndarray:
    """Per-sphere scalars as an (nb,) array."""
    return np.broadcast_to(np.asarray(x, float), (nb,))


class RadialModel:
    """Interface and shared solver of a radial discretization of the unit sphere.

    Subclasses set ``s`` (node positions in [0, 1], increasing), ``M``, ``K``
    (:class:`Banded`), ``weights`` (energy measure) and implement
    :meth:`deposit_profile`.  Fields are (n,) for one sphere or (nb, n) for a batch.

    Attributes
    ----------
    s : numpy.ndarray
        Node (degree-of-freedom) positions r / r0 [-].
    weights : numpy.ndarray
        Energy weights: ``weights @ theta`` approximates the integral of theta s^2 ds [-].
    name : str
        Short label, e.g. ``"FE P1"``.
    ncells : int
        Radial cells (elements or finite-difference intervals).
    held_weights : numpy.ndarray or None
        The reaction's source weights of a model with a held surface (the row sums of
        its M with the held node's set to zero, :meth:`held_outer`); None: the row sums
        of M.
    """

    s: np.ndarray
    M: Banded
    K: Banded
    weights: np.ndarray
    name: str = "radial model"
    ncells: int = 0
    held_weights: np.ndarray | None = None
    #: Spheres whose step had to be split after a failed enthalpy solve (a counter).
    retries: int = 0

    # ----------------------------------------------------------------- sources
    def deposit_profile(self, s_h: float | np.ndarray) -> np.ndarray:
        """Nodal increment of theta per unit of sphere-averaged heat, deposited in s < s_h.

        The heat density is uniform in s < s_h and zero outside, with sphere average 1:
        density 1 / s_h^3.  The returned ``dtheta`` (shape (n,), or (nb, n) for an array
        ``s_h``) satisfies ``3 * dtheta @ weights == 1`` to round-off.
        """
        raise NotImplementedError

    def project(self, f) -> np.ndarray:
        """Nodal increment of theta for a volumetric source density f(s) (for verification)."""
        raise NotImplementedError

    @renamed_argument("u", "theta")
    def energy(self, theta: np.ndarray) -> float | np.ndarray:
        """Sphere average 3 * integral of theta s^2 ds of a nodal field [K] (per sphere)."""
        e = 3.0 * (theta @ self.weights)
        return float(e) if np.ndim(e) == 0 else e

    def average(self, v: np.ndarray) -> float | np.ndarray:
        """Volume average of any nodal field over the sphere (per sphere)."""
        return self.energy(v)

    #: True for the mass-lumped copy made by :meth:`lumped` (used by the reacting solve).
    is_lumped: bool = False

    def lumped(self) -> RadialModel:
        """A copy with a diagonal (lumped) mass matrix, for the reacting grain.

        A stiff node-local source (the decomposition) next to a consistent mass matrix
        makes the implicit stage nearly singular and non-monotone at runaway (the
        centre node, whose consistent mass row is mostly off-diagonal, runs away
        alone); with a lumped mass each node's reaction heats that node only.  P1 and
        the finite differences lump by row sums (for P1 these are the energy weights,
        so the energy measure is unchanged); P2, whose row sums are negative at the
        centre, uses diagonal scaling (Hinton-Rock-Zienkiewicz): w_i = M_ii *
        (total / sum_j M_jj), positive, and these become the energy weights of the
        copy.  Second-order accuracy in space is kept.
        """
        import copy

        m = copy.copy(self)
        n, bw = self.M.n, self.M.bw
        rows = self.M.matvec(np.ones(n))
        if np.all(rows > 0):
            w = rows
        else:
            diag = self.M.ab[bw].copy()
            w = diag * (rows.sum() / diag.sum())
        L = copy.copy(self.M)
        L.ab = np.zeros_like(self.M.ab)
        L.ab[bw] = w
        L._absab = np.abs(L.ab)
        m.M = L
        if w is not rows:
            m.weights = w
        m.is_lumped = True
        m.name = self.name + " lumped"
        return m

    def held_outer(self) -> RadialModel:
        """A copy of this model whose outer node (s = 1) keeps its initial value.

        The outer surface is held at a fixed temperature (Dirichlet) by replacing the
        last rows of M and K with those of the identity and of zero, so every stage
        returns the node's starting value there.  Heat then leaves (or enters) through
        the surface: the energy of the sphere is no longer conserved.  The reaction
        source at the held node is dropped (the bath absorbs it).
        """
        import copy

        m = copy.copy(self)
        n, bw = self.M.n, self.M.bw
        i = n - 1
        for name, diag in (("M", 1.0), ("K", 0.0)):
            A = copy.copy(getattr(self, name))
            A.ab = A.ab.copy()
            for j in range(max(0, i - bw), n):
                A.ab[bw + i - j, j] = 0.0
            A.ab[bw, i] = diag
            A._absab = np.abs(A.ab)
            setattr(m, name, A)
        w = m.M.matvec(np.ones(n))
        w[-1] = 0.0
        m.held_weights = w
        m.name = self.name + " (held surface)"
        return m

    # ---------------------------------------------------------- implicit stage
    def banded_solve(self, c: np.ndarray, d: np.ndarray | None,
                      rhs: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
        """Solve (M + c_i K diag(d_i) + diag(extra_i)) x_i = rhs_i for all spheres i in
        one dgbsv call.

        ``c`` (nb,), ``d`` (nb, n) or None (all ones), ``rhs`` (nb, n), ``extra``
        (nb, n) or None (the reaction's Jacobian, see :mod:`.reaction`).
        """
        bw, n = self.M.bw, self.M.n
        nb = rhs.shape[0]
        Kab = self.K.ab[:, None, :] * np.asarray(c, float)[None, :, None]   # (2bw+1, nb, n)
        if d is not None:
            Kab = Kab * d[None, :, :]
        if bw == 1:
            # tridiagonal (P1, FD): LAPACK's dgtsv, the same elimination with partial
            # pivoting as dgbsv without its band bookkeeping (2-3x faster); the blocks'
            # couplings across spheres are the zero corners of the band storage
            ab = (self.M.ab[:, None, :] + Kab).reshape(3, nb * n)
            diag = ab[1].copy()
            if extra is not None:
                diag += extra.reshape(-1)
            _, _, _, x, info = _dgtsv(ab[2, :-1].copy(), diag, ab[0, 1:].copy(),
                                      rhs.reshape(-1).copy(), overwrite_dl=1, overwrite_d=1,
                                      overwrite_du=1, overwrite_b=1)
            if info != 0:
                raise NumericalError(f"singular stage matrix (LAPACK dgtsv info = {info})")
            return x.reshape(nb, n)
        work = np.empty((3 * bw + 1, nb * n))
        work[:bw] = 0.0
        work[bw:] = (self.M.ab[:, None, :] + Kab).reshape(2 * bw + 1, nb * n)
        if extra is not None:
            work[2 * bw] += extra.reshape(-1)
        _, _, x, info = _dgbsv(bw, bw, work, rhs.reshape(-1), overwrite_ab=1)
        if info != 0:
            raise NumericalError(f"singular stage matrix (LAPACK dgbsv info = {info})")
        return x.reshape(nb, n)

    @renamed_argument("u0", "theta0")
    def solve_stage(self, c, b: np.ndarray, theta0: np.ndarray, law: Enthalpy,
                    tol: float = 1e-12, where: str = "") -> tuple[np.ndarray, int]:
        """Solve M theta + c K T(theta) = b for theta; return (theta, iterations).

        Parameters
        ----------
        c : float or array
            Stage coefficient (time step times scheme weight) [-], per sphere.
        b : numpy.ndarray
            Right-hand side, (n,) or (nb, n).
        theta0 : numpy.ndarray
            Starting guess, same shape.
        law : Enthalpy
        tol : float
            Relative residual tolerance.
        where : str
            Location text for the error message.

        Raises
        ------
        NumericalError
            If a sphere does not converge (``.failed`` holds the batch indices).
        """
        single = b.ndim == 1
        b2, theta2 = np.atleast_2d(b), np.atleast_2d(theta0)
        c2 = per_sphere(c, b2.shape[0])
        theta, it, failed = self._solve_stage(c2, b2, theta2, law, tol)
        if failed.any():
            err = NumericalError(f"enthalpy solve did not converge{where}")
            err.failed = np.nonzero(failed)[0]
            raise err
        return (theta[0] if single else theta), it

    def _solve_stage(self, c, b, theta0, law, tol):
        """Batched stage solve: (theta, iterations, failed mask) (:func:`.stage.stage`)."""
        return _stage.stage(self, law, c, b, theta0, tol)

    def stage_residual(self, c, b, theta, T, source=None):
        """The residual ``F = M theta + c K T - source - b`` of a stage, ``||F||`` and its
        round-off scale ``|| |M| |theta| + c |K| |T| + |source| + |b| || + 1e-300``, per
        sphere: written once for the inert stage (:meth:`_residual`, no source) and the
        reacting one (the reaction's heat q W dR, :func:`femhotspot.grain.reaction`),
        as the compiled kernels share :func:`femhotspot.grain._band.stage_products`.
        ``c`` broadcasts against the rows ((nb, 1)); ``T`` is T(theta) - Ts0."""
        src = 0.0 if source is None else source
        F = _stage.residual_terms(self.M.matvec(theta), c, self.K.matvec(T), src, b)
        bound = _stage.scale_terms(self.M.matvec(np.abs(theta), True), c,
                                   self.K.matvec(np.abs(T), True), src, b)
        return F, np.linalg.norm(F, axis=-1), np.linalg.norm(bound, axis=-1) + 1e-300

    def _relax(self, c, b, theta, law, tol):
        """Chernoff relaxation, batched: (theta, iterations, failed mask)
        (:func:`.stage.relax`)."""
        return _stage.relax(self, law, c, b, theta, tol)

    # ------------------------------------------------------------ time steps
    @renamed_argument("u", "theta")
    def step(self, theta: np.ndarray, dtau, law: Enthalpy, scheme: str = "trbdf2",
             tol: float = 1e-12, where: str = "", depth: int = 0) -> tuple[np.ndarray, int]:
        """Advance pure conduction M dtheta/dtau + K T(theta) = 0 over ``dtau``.

        ``theta`` is (n,) or (nb, n) and ``dtau`` a float or (nb,) array.  ``scheme`` is
        ``"euler"`` (backward Euler) or ``"trbdf2"`` (TR-BDF2 with gamma = 2 - sqrt(2):
        L-stable, second order, both stages with the same coefficient).  A sphere whose
        enthalpy solve fails is retried as two half steps (up to 6 halvings) before the
        failure is reported; the other spheres of the batch keep their full step.
        Returns (theta, nonlinear iterations).
        """
        single = theta.ndim == 1
        theta2 = np.atleast_2d(theta)
        dt = per_sphere(dtau, theta2.shape[0]).copy()
        out, it = self._step_batch(theta2, dt, law, scheme, tol, where, depth)
        return (out[0] if single else out), it

    def _step_batch(self, theta, dtau, law, scheme, tol, where, depth):
        un, it, failed = self._step(theta, dtau, law, scheme, tol)
        if failed.any():
            if depth >= 6:
                raise NumericalError(
                    f"enthalpy solve did not converge{where} (sphere(s) "
                    f"{np.nonzero(failed)[0].tolist()[:5]} of the batch, after 6 step "
                    f"halvings; tolerance {tol:g})")
            idx = np.nonzero(failed)[0]
            self.retries += idx.size
            half = 0.5 * dtau[idx]
            theta1, n1 = self._step_batch(theta[idx], half, law, scheme, tol, where, depth + 1)
            theta2, n2 = self._step_batch(theta1, half, law, scheme, tol, where, depth + 1)
            un[idx] = theta2
            it += n1 + n2
        return un, it

    def _step(self, theta, dtau, law, scheme, tol):
        return _stage.step(self, law, theta, dtau, scheme != "euler", tol)
