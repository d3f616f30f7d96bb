"""scikit-fem radial elements for the localization sphere 0 <= s = r / r0 <= 1.

Weak form of dtheta/dtau = (1/s^2) d/ds (s^2 dT/ds) + q with adiabatic (natural) ends:

    integral u' v s^2 ds + integral T' v' s^2 ds = integral q v s^2 ds

on a :class:`skfem.MeshLine` with Lagrange P1 or P2 elements.  The spherical weight
s^2 enters through ``w.x[0] ** 2``; the quadrature order 2p + 2 integrates the mass and
stiffness forms exactly.  Both matrices are assembled once, sorted by radius into
banded form, and the mass matrix is Cholesky-factored once.

Heat deposition is exact in energy and monotone: the density 1 / s_h^3 on s < s_h is
integrated against each basis function element by element, the element that s_h cuts
included (Gauss-Legendre on the covered part, exact for these polynomial integrands),
and the load b is turned into nodal increments with the lumped (row-sum) mass,
du_i = b_i / w_i, w = M 1.  Since the basis functions sum to one, sum b_i is the
deposited energy and weights @ dtheta = sum b_i exactly; since 0 <= b_i <= w_i / s_h^3,
0 <= du_i <= 1 / s_h^3: no node is cooled and none overshoots the heat density.  The
consistent projection M^-1 b, which the first version used, overshoots by ~20 % at
the centre node and delivers 5-10 % of a small hot spot's energy as negative (cooling)
increments (``deposit="consistent"`` keeps it, for the comparison in the tests).
P2 vertex functions change sign, so their loads over a cut element can be negative:
P2 deposits the P1-lumped increments of the piecewise-linear mesh through its own
nodes (nonnegative) and rescales them so that 3 weights @ dtheta = 1 holds exactly; since
the centre node's P2 weight is negative, a hot spot smaller than the first element is
spread over that element (as the finite differences spread it over two nodes).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.linalg import cholesky_banded, lapack
from skfem import Basis, BilinearForm, ElementLineP1, ElementLineP2, LinearForm, MeshLine, asm
from skfem.helpers import dot, grad

from .._deprecate import renamed_argument
from ..errors import InputError
from .base import Banded, RadialModel

_dpbtrs = lapack.dpbtrs

__all__ = ["FiniteElement", "make_mesh", "load_mesh", "shipped_meshes", "spherical_mass",
           "spherical_laplace"]


@BilinearForm
def spherical_mass(u, v, w):
    """Mass form with the spherical weight: u v s^2."""
    return u * v * w.x[0] ** 2


@BilinearForm
def spherical_laplace(u, v, w):
    """Conduction form with the spherical weight: grad u . grad v s^2."""
    return dot(grad(u), grad(v)) * w.x[0] ** 2


@BilinearForm
def slab_mass(u, v, w):
    """Mass form of a plane slab (verification against planar analytic solutions)."""
    return u * v


@BilinearForm
def slab_laplace(u, v, w):
    """Conduction form of a plane slab."""
    return dot(grad(u), grad(v))


_FORMS = {"sphere": (spherical_mass, spherical_laplace, 2), "slab": (slab_mass, slab_laplace, 0)}


def make_mesh(kind: str, nr: int, grading: float = 2.0) -> np.ndarray:
    """Vertices of a radial mesh of [0, 1].

    Parameters
    ----------
    kind : str
        ``"uniform"``, ``"graded"`` (s_i = (i/nr)^grading: fine at the contact, where the
        hot spot forms) or the path of a meshio-readable file (see :func:`load_mesh`).
    nr : int
        Number of cells (ignored for a file).
    grading : float
        Grading exponent (>= 1).
    """
    if kind == "uniform":
        return np.linspace(0.0, 1.0, nr + 1)
    if kind == "graded":
        return np.linspace(0.0, 1.0, nr + 1) ** grading
    return load_mesh(kind)


def shipped_meshes() -> list[str]:
    """Names of the radial meshes installed with femhotspot (``femhotspot.meshes``)."""
    from importlib.resources import files

    return sorted(f.name for f in files("femhotspot.meshes").iterdir()
                  if f.name.endswith(".msh"))


def _shipped_mesh(p: Path) -> Path | None:
    """The installed mesh of that file name (``x.msh``, ``x`` or ``meshes/x.msh``)."""
    from importlib.resources import as_file, files

    for name in (p.name, p.name + ".msh"):
        if name in shipped_meshes():
            with as_file(files("femhotspot.meshes") / name) as real:
                return Path(real)
    return None


def load_mesh(path: str | Path) -> np.ndarray:
    """Read a 1-D radial mesh with meshio; return its vertices scaled to [0, 1].

    A path that does not exist is looked up by its file name among the shipped meshes
    (:func:`shipped_meshes`), so ``"sphere_graded_100.msh"`` and
    ``"meshes/sphere_graded_100.msh"`` work from any folder and in a wheel install.
    The file must hold ``line`` cells along the first coordinate, starting at 0 (the
    contact); it is scaled by its largest coordinate, so a mesh of [0, 1] (as shipped in
    ``meshes/``) or of [0, r0] in metres both work.
    """
    import meshio

    p = Path(path)
    if not p.exists():
        p = _shipped_mesh(p)
    if p is None:
        raise InputError(f"hotspot.mesh = {str(path)!r}: no such file; use 'uniform', "
                         "'graded', the path of a meshio-readable mesh or the name of a "
                         f"shipped one ({', '.join(shipped_meshes())})")
    try:
        m = meshio.read(p)
    except Exception as exc:  # meshio raises many types for unreadable files
        raise InputError(f"hotspot.mesh: meshio cannot read {str(p)!r}: {exc}") from None
    lines = [c.data for c in m.cells if c.type == "line"]
    if not lines:
        raise InputError(f"hotspot.mesh: {str(p)!r} has no 'line' cells")
    idx = np.unique(np.concatenate(lines).ravel())
    x = np.unique(m.points[idx, 0])
    if x.size < 3 or abs(x[0]) > 1e-12 * abs(x[-1]) or x[-1] <= 0:
        raise InputError(f"hotspot.mesh: {str(p)!r} must span [0, R] with R > 0 and at "
                         "least two cells (0 is the contact)")
    return x / x[-1]


class FiniteElement(RadialModel):
    """Lagrange P1/P2 elements on a :class:`skfem.MeshLine` of the unit sphere.

    Parameters
    ----------
    vertices : array_like
        Mesh vertices in [0, 1], increasing, starting at 0 and ending at 1.
    element : {"P1", "P2"}
    geometry : {"sphere", "slab"}
        ``"sphere"`` (weight s^2, the localization sphere) or ``"slab"`` (weight 1), the
        latter for verification against planar solutions such as Neumann's Stefan problem.
    """

    def __init__(self, vertices, element: str = "P1", geometry: str = "sphere"):
        v = np.asarray(vertices, float)
        if v.ndim != 1 or v.size < 2 or v[0] != 0.0 or v[-1] != 1.0 or np.any(np.diff(v) <= 0):
            raise InputError("radial mesh vertices must increase from 0 to 1")
        if element not in ("P1", "P2"):
            raise InputError(f"hotspot.element = {element!r}; use 'P1' or 'P2'")
        if geometry not in _FORMS:
            raise InputError(f"geometry = {geometry!r}; use 'sphere' or 'slab'")
        mass_form, laplace_form, self._wpow = _FORMS[geometry]
        self.p = 1 if element == "P1" else 2
        self.name = f"FE {element}"
        self.vertices = v
        self.ncells = v.size - 1
        self.mesh = MeshLine(v)
        self.basis = Basis(self.mesh, ElementLineP1() if self.p == 1 else ElementLineP2(),
                           intorder=2 * self.p + 2)
        perm = np.argsort(self.basis.doflocs[0], kind="stable")
        self._perm = perm
        self.s = self.basis.doflocs[0][perm]
        Mfull = asm(mass_form, self.basis).tocsr()[perm][:, perm]
        Kfull = asm(laplace_form, self.basis).tocsr()[perm][:, perm]
        self.M = Banded(Mfull, self.p)
        self.K = Banded(Kfull, self.p)
        del Mfull
        self.weights = self.M.matvec(np.ones(self.s.size))
        # Cholesky factor of M in upper banded form (factor once).
        upper = self.M.ab[: self.p + 1]
        self._chol = cholesky_banded(upper, lower=False)
        ne = v.size - 1
        self._edofs = (np.arange(ne)[:, None] * self.p + np.arange(self.p + 1)[None, :])
        gx, gw = np.polynomial.legendre.leggauss(self.p + 3)
        self._gx, self._gw = 0.5 * (gx + 1.0), 0.5 * gw
        self._full = self._element_loads(v[:-1], v[1:], v[:-1], v[1:])
        self._sub = None

    def _shape(self, t: np.ndarray) -> np.ndarray:
        """Local Lagrange functions at reference points t in [0, 1] (rows: local dofs)."""
        if self.p == 1:
            return np.stack([1.0 - t, t])
        return np.stack([(1.0 - t) * (1.0 - 2.0 * t), 4.0 * t * (1.0 - t), t * (2.0 * t - 1.0)])

    def _element_loads(self, a, b, lo, hi) -> np.ndarray:
        """Integral of phi_i s^2 over [lo, hi] within elements [a, b] (vectorised)."""
        a, b, lo, hi = (np.atleast_1d(np.asarray(z, float)) for z in (a, b, lo, hi))
        s = lo[:, None] + (hi - lo)[:, None] * self._gx[None, :]   # (ne, nq)
        t = (s - a[:, None]) / (b - a)[:, None]
        phi = self._shape(t)                                      # (nloc, ne, nq)
        wq = (hi - lo)[:, None] * self._gw[None, :] * s ** self._wpow
        return np.einsum("len,en->el", phi, wq)                   # (ne, nloc)

    def _solve_mass(self, b: np.ndarray) -> np.ndarray:
        x, info = _dpbtrs(self._chol, b, lower=0)
        if info != 0:
            raise RuntimeError(f"LAPACK dpbtrs failed (info = {info})")
        return x

    def deposit_loads(self, s_h: float | np.ndarray) -> np.ndarray:
        """Loads b_i = integral over s < s_h of phi_i s^2 ds (exact), (n,) or (nb, n)."""
        if self._wpow != 2:
            raise InputError("deposit_profile is defined for the sphere geometry only")
        sh = np.atleast_1d(np.asarray(s_h, float))
        if not np.all(sh > 0.0):
            raise InputError(f"heated radius fraction must be > 0, got {s_h}")
        sh = np.minimum(sh, 1.0)
        v = self.vertices
        ne = v.size - 1
        ec = np.clip(np.searchsorted(v, sh, side="right") - 1, 0, ne - 1)
        # Whole elements below the cut element ec: nodes left of its first dof get their
        # whole weight; its first dof gets the right-hand load of element ec - 1. Then
        # the covered part of ec.  O(nb n) memory.
        first = ec * self.p
        idx = np.arange(self.s.size)[None, :]
        b = np.where(idx < first[:, None], self.weights[None, :], 0.0)
        right = np.where(ec > 0, self._full[np.maximum(ec - 1, 0), self.p], 0.0)
        rows = np.arange(sh.size)
        b[rows, first] += right
        part = self._element_loads(v[ec], v[ec + 1], v[ec], sh)          # (nb, nloc)
        b[rows[:, None], self._edofs[ec]] += part   # distinct dofs within each row
        return b if np.ndim(s_h) else b[0]

    def deposit_profile(self, s_h: float | np.ndarray,
                        deposit: str = "lumped") -> np.ndarray:
        sh3 = np.minimum(np.asarray(s_h, float), 1.0) ** 3
        if deposit == "lumped" and self.p == 2:
            if getattr(self, "_sub", None) is None:
                self._sub = FiniteElement(self.s, "P1")
            # The centre node's P2 weight integral(phi_0 s^2) is negative: a hot spot
            # smaller than the first element is spread over that element.
            dtheta = self._sub.deposit_profile(np.maximum(s_h, self.vertices[1]))
            return dtheta / (3.0 * (dtheta @ self.weights))[..., None] if np.ndim(s_h) else \
                dtheta / (3.0 * float(dtheta @ self.weights))
        b = self.deposit_loads(s_h)
        if deposit == "lumped":
            dtheta = b / self.weights
        elif deposit == "consistent":
            dtheta = self._solve_mass(np.atleast_2d(b).T).T.reshape(b.shape)
        else:
            raise InputError(f"deposit = {deposit!r}; use 'lumped' or 'consistent'")
        return dtheta / (sh3[..., None] if np.ndim(s_h) else sh3)

    def project(self, f) -> np.ndarray:
        wpow = self._wpow

        @LinearForm
        def load(v, w):
            return f(w.x[0]) * v * w.x[0] ** wpow

        b = asm(load, self.basis)[self._perm]
        return self._solve_mass(b)

    def interpolate(self, f) -> np.ndarray:
        """Nodal interpolant of f(s) (degrees of freedom sorted by radius)."""
        return np.asarray(f(self.s), float)

    @renamed_argument("u", "theta")
    def l2_error(self, theta: np.ndarray, exact) -> float:
        """sqrt(integral (theta_h - exact)^2 s^2 ds) by quadrature of order 2p + 6."""
        unsorted = np.empty_like(theta)
        unsorted[self._perm] = theta
        b = Basis(self.mesh, self.basis.elem, intorder=2 * self.p + 6)
        theta_h = np.asarray(b.interpolate(unsorted))
        x = np.asarray(b.global_coordinates())[0]
        err = (theta_h - exact(x)) ** 2 * x ** self._wpow
        return float(np.sqrt(np.sum(err * b.dx)))
