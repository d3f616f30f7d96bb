"""The steady bulk compaction wave (thesis Sections 4.1, 4.3; MODEL.md sections 3-4).

In the wave frame (xi = x - D t, v = u - D < 0), with xi* = xi / L,
L = muc / (rhos0 D), the state at each xi is (phi, phit) and the algebraic solid
density rhos* from the energy line (:func:`femhotspot.steady.rayleigh.density_scalar`,
Newton from the right of the convex subsonic branch, bracketed).  The ODEs

    dphi/dxi*  = phi (1 - phi) (Ps* - beta*) / v*
    dphit/dxi* = Omega max(f(phi) - phit, 0) / v*

are integrated from the wave head xi = 0 toward negative xi with
``scipy.integrate.solve_ivp`` (a stiff method: BDF by default, Radau on request) and a
terminal event at the end state; with numba and the Hayes solid, BDF runs compiled
(:mod:`._bdf_kernel`: SciPy's BDF and event handling restated, the same wave at the
ODE tolerance, 10x faster), SciPy's own staying the reference (``backend="numpy"``,
or :data:`BDF_BACKEND` = "scipy").  Three quadratures ride along as extra ODE components:

    E_c*  compaction dissipation per unit mass,  dE_c = ((Ps-beta) dphi + beta dphit)/(rhos phi)
    E_p*  thermal compression heating per unit mass, dE_p = Cv T Grueneisen drhos / rhos
    t*    material time t D / L, dt* = dxi* / v*

Choices (and why):

* **Yield switch.**  phit relaxes only while f(phi) > phit (the listing tests
  ``phi0 > f(phi)`` instead, which would let phit fall back if phi ever decreased).
  The switch makes the right-hand side non-smooth at the yield point phi_y, so the
  integration stops there with an event and restarts with the plastic system: the
  corner is located to solver precision instead of being stepped over.  Beyond the
  yield point (phi >= phi_y) phit relaxes by the linear law Omega (f(phi) - phit)
  without the max(., 0): a steady wave compacts monotonically, so f(phi) - phit stays
  >= 0 on its trajectory (tests/test_two_wave.py checks every accepted state), and the
  kink of max(., 0) at f(phi) = phit made BDF chatter in the near-equilibrium tail of
  slow waves (40 000 steps instead of 500 for the plastic wave of a 30 m/s piston).
* **Subsonic head.**  The ambient state is an equilibrium; as in the listing the
  integration starts at phi = phi0 + ``head_perturbation`` (1e-4), with rhos from the
  energy line (the listing keeps rhos* = 1 there).  Near the head phi - phi0 grows like
  exp(lambda abs(xi*)), so a perturbation delta shifts the whole structure by
  ln(delta'/delta) / lambda in xi*, and changes nothing else; see
  :func:`head_growth_rate` and docs/validation.md.
* **Supersonic head.**  For D > Csonic the wave starts from the shock jump (frozen phi,
  phit): the larger root of the energy line at phi = phi0, B = 0.
* **Compression heating.**  E_p is the *thermal* part of the compressive work, the
  isentropic temperature rise Cv T Gamma drhos/rhos, not the whole work
  Ps d(1/rhos) that the listing deposits (which includes cold elastic energy).  With it,
  E_c + E_p = Cv (T_bulk - T_head) holds along the wave, which the grain model's
  energy ledger relies on; the whole work is kept as ``E_compression_work``.
* **Reference point.**  The head of a subsonic wave is a numerical choice (where the
  perturbation put it), so lengths and times are measured from a physical point: where
  phi has completed ``reference_fraction`` (1 %) of its rise (for a supersonic wave a
  hair behind the shock).  Ahead of the yield point the state obeys one autonomous ODE
  in phi, so every perturbation gives the same trajectory, translated: measured from
  the reference, the structure does not depend on it (tests/test_bulk.py).  A head
  perturbation above a tenth of that level of the rise (an elastic wave of a slow
  piston rises by ~1e-3) is lowered to it; the value used is ``head_perturbation``.
* **Zone length.**  The compaction zone ends where phi has completed ``zone_fraction``
  (99.9 %) of its rise from phi0 to the end state; its length is measured from the
  reference point (:meth:`BulkSolution.zone_length` measures from the head).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.integrate import BDF, solve_ivp
from scipy.linalg.lapack import dgetrs as _dgetrs
from scipy.optimize import brentq
from scipy.sparse import issparse

from .._jit import jitable
from ..checks import check_omega, check_phi0, check_speed
from ..config import BulkNumerics
from ..errors import InputError, IntegrationError
from ..material import compaction as cmp
from ..material.params import HMX, Material
from ..material.scaling import WaveScales
from .endstate import EndState, WaveState, end_state, single_wave_limit
from .rayleigh import (
    call_cold,
    density_newton,
    density_rate,
    energy_line,
    rate_terms,
    solve_density,
)

__all__ = ["BulkSolution", "integrate_bulk", "head_growth_rate", "bulk_fields"]

#: State vector layout.
PHI, PHIT, EC, EP, TIME = range(5)


class _BDF(BDF):
    """SciPy's BDF with its LU back-substitution called straight from LAPACK.

    ``scipy.linalg.lu_solve`` checks its arguments on every call (~15 us, a quarter of
    a step of this 5-component system); the solver's own factors need no checks, and
    ``dgetrs`` is the routine lu_solve calls, so the steps are the same to the bit.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        if callable(getattr(self, "solve_lu", None)) and not issparse(self.J):
            def solve_lu(LU, b):
                x, info = _dgetrs(LU[0], LU[1], b, overwrite_b=1)
                return x

            self.solve_lu = solve_lu


_METHODS = {"BDF": _BDF, "Radau": "Radau"}

#: The integrator of a compiled right-hand side with method BDF: "auto", the compiled
#: BDF (:mod:`._bdf_kernel`); "scipy", SciPy's (the reference, for comparisons).
BDF_BACKEND = "auto"


_sum = np.add.reduce   # finite iff every entry is (the entries are O(1))


class _OutOfBudget(Exception):
    """Raised inside the right-hand side when bulk.max_nfev is exhausted."""


@jitable
def rhs_terms(phi, phit, last, omega, phi_floor, sig, mass, mom, h0, kap, fp, cf, g0, a3,
              phi_yield, cold, cp):
    """The right-hand side (dphi, dphit, dE_c*, dE_p*, dt*)/dxi* at (phi, phit), floats.

    ``last`` holds the previous density root (warm start, updated in place), ``cold``,
    ``cp`` the solid's cold curve (see :func:`femhotspot.steady.rayleigh.density_newton`); the
    other arguments are the wave's constants.  One source for the Python right-hand
    side of :func:`_rhs_factory` and the compiled one of :mod:`femhotspot.steady._bulk_kernel`.
    """
    nan = math.nan
    # A granular bed carries no tension: phie < 0 (reached only by the solver's
    # finite-difference Jacobian probes at the head) means beta = B = 0.
    pe = max(phi - phit, 0.0)
    if not (0.0 < phi < 1.0):
        return nan, nan, nan, nan, nan
    pe_c = kap * (1.0 - 1e-6)
    ext = pe - pe_c
    if ext > 0.0:
        # Trial states of the implicit solver beyond the elastic limit: continue
        # h and B by their Taylor expansion at kap (1 - 1e-6), far beyond any
        # physical state (beta there exceeds Ps by orders of magnitude).
        h, Bh, dh = cmp.h_and_B_scalar(pe_c, kap)
        h, Bh = h + dh * ext, Bh + h * ext + 0.5 * dh * ext * ext
    else:
        h, Bh, _ = cmp.h_and_B_scalar(pe, kap)
    Bs = sig * Bh
    x = density_newton(phi, Bs, mass, mom, h0, g0, a3, last[0], cold, cp)
    if not (x == x) and phi < phi_floor:
        x = density_newton(phi_floor, Bs, mass, mom, h0, g0, a3, last[0], cold, cp)
    if not (x == x):
        return nan, nan, nan, nan, nan
    last[0] = x
    cc = mom / phi
    cm = mass / phi
    ix = 1.0 / x
    Ps = cc - cm * cm * ix
    v = -cm * ix
    beta = sig * x * phi * h
    dphi = phi * (1.0 - phi) * (Ps - beta) / v
    # below the yield point phit is frozen; above it it relaxes by the linear law (see
    # "Yield switch" in the module docstring)
    dphit = omega * (fp + cf * (phi - fp) - phit) / v if phi >= phi_yield else 0.0
    dEc = ((Ps - beta) * dphi + beta * dphit) / (x * phi)
    dx, Ts = rate_terms(x, phi, dphi, sig * h * (dphi - dphit), Bs, mass, mom, h0, g0, a3,
                        cold, cp)
    dEp = (g0 * Ts + a3) * dx * ix * ix
    return dphi, dphit, dEc, dEp, 1.0 / v


def _compiled(material: Material, backend: str):
    """The compiled right-hand-side module if ``backend`` asks for it and it applies."""
    from .._jit import use_numba
    from ..eos.hayes import HayesEOS

    if not use_numba(backend, isinstance(material.solid, HayesEOS),
                     f"supports the Hayes solid only, not {type(material.solid).__name__} "
                     "(its cold energy is a quadrature)", what="bulk backend"):
        return None
    from . import _bulk_kernel

    return _bulk_kernel


def _rhs_factory(sc: WaveScales, material: Material, omega: float, x0: float,
                 phi_floor: float = 0.0, backend: str = "auto"):
    """Right-hand side in xi* (scalar, pure-float arithmetic for speed).

    ``phi_floor`` is phi at the head.  The wave only compacts (phi grows from the head),
    but the stiff solver's finite-difference Jacobian probes states with phi a little
    *below* the head's; just above Csonic the post-shock state is nearly sonic and such
    a probe has no subsonic density at all (the energy line loses its larger root).
    Below the floor the density is therefore taken at phi_floor (continuous there), so
    the probes stay finite; no state of the integrated trajectory is affected.

    With numba and the Hayes solid the same formulas (:func:`rhs_terms`) run compiled
    (``backend="auto"``), ~10x faster per call; ``backend="numpy"`` forces Python.
    """
    c = material.compaction
    consts = (float(omega), float(phi_floor), sc.sig, sc.mass, sc.mom, sc.h0, c.kap, c.fp,
              c.cf, sc.g0, sc.a3, cmp.yield_fraction(sc.phi0, c))
    kern = _compiled(material, backend)
    if kern is not None:
        last_a = np.array([float(x0)])
        cp = material.solid.cold_nd_params(sc.D)

        def rhs_compiled(xi, y):
            return kern.rhs(y, last_a, consts, cp)

        rhs_compiled.many = lambda Y: kern.rates(Y, last_a, consts, cp)
        # what the compiled integrator (._bdf_kernel) calls the same formulas with
        rhs_compiled.kernel_args = (last_a, consts, cp)
        return rhs_compiled
    last = [x0]
    cold = sc.cold

    def rhs(xi, y):
        return np.array(rhs_terms(y[0], y[1], last, *consts, call_cold, cold))

    rhs.many = lambda Y: np.array([rhs(0.0, Y[:, i]) for i in range(Y.shape[1])]).T
    return rhs


def _unstable_slope(sc: WaveScales, material: Material, omega: float, phi: float,
                    phit: float, backend: str) -> float:
    """dphit/dphi along the unstable direction of the equilibrium (phi, phit) [-].

    The plastic system is smooth there (the linear relaxation law; see "Yield switch"),
    so its 2 x 2 Jacobian in (phi, phit) by central differences has one eigenvalue
    < 0 in xi*: the direction in which a wave leaves the state as xi* decreases.
    """
    x0 = float(solve_density(np.array([phi]), np.array([sc.sig * float(
        cmp.h_integral(phi - phit, material.compaction.kap))]), sc, x0=np.array([1.5]))[0])
    rhs = _rhs_factory(sc, material, omega, x0, phi - 1e-3, backend)
    h = 1e-7 * phi
    J = np.empty((2, 2))
    for k in range(2):
        e = np.zeros(5)
        e[k] = h
        # centred a hair above phi: below the yield point phit is frozen (a kink)
        y = np.array([phi + 2.0 * h, phit, 0.0, 0.0, 0.0])
        J[:, k] = (rhs(0.0, y + e)[:2] - rhs(0.0, y - e)[:2]) / (2 * h)
    w, V = np.linalg.eig(J)
    k = int(np.argmin(w.real))
    if not w[k].real < 0.0 or V[0, k] == 0.0:
        hint = (f" at Omega = {omega:.3g}, far outside the 0.1-1e4 the thesis uses: a "
                "relaxation time mut (or Omega) that extreme leaves the state no direction "
                "to relax along in double precision; check mut / omega" if not
                1e-6 <= omega <= 1e12 else "")
        raise IntegrationError("the upstream state of the wave has no unstable direction "
                               f"(no wave leaves it){hint}", xi=0.0,
                               message="stable upstream")
    return float((V[1, k] / V[0, k]).real)


def head_growth_rate(D: float, phi0: float = 0.81, material: Material = HMX,
                     delta: float = 1e-7) -> float:
    """Spatial growth rate lambda of phi - phi0 at a subsonic head [1/L].

    phi - phi0 ~ delta exp(lambda abs(xi*)) near the head: a change of the head
    perturbation from delta to delta' shifts the structure by ln(delta/delta') / lambda
    (in units of L = muc / (rhos0 D)).
    """
    sc = WaveScales.of(D, phi0, material)
    rhs = _rhs_factory(sc, material, 0.0, 1.0)
    y = np.array([phi0 + delta, phi0, 0.0, 0.0, 0.0])
    return float(-rhs(0.0, y)[0] / delta)


@dataclass(frozen=True)
class BulkSolution:
    """The integrated bulk wave (nondimensional internals, SI accessors).

    Attributes
    ----------
    scales : WaveScales
    material : Material
    omega : float
        Relaxation-rate ratio [-].
    end : EndState
        The algebraic end state for the same D.
    xi_star : numpy.ndarray
        Solver output positions xi / L (0 at the head, decreasing) [-].
    y : numpy.ndarray
        States (5, n) at ``xi_star``: phi, phit, E_c*, E_p*, t*.
    xi_yield : float
        xi* at which phi reached the yield point (NaN if it did not) [-].
    head_x : float
        rhos* at the head (post-shock value for supersonic waves) [-].
    supersonic : bool
    nfev : int
        Right-hand-side evaluations.
    backend : str
        ``"numba"`` (compiled right-hand side) or ``"numpy"``.
    head_perturbation : float
        The perturbation of phi at a subsonic head actually used [-] (0 when supersonic).
    reference_fraction : float
        Level of the phi rise that defines the reference point [-].
    phi_start : float
        phi of the state ahead, from which the rise is measured [-]: phi0, or phi_y for
        the plastic wave of a two-wave structure (NaN: phi0).
    """

    scales: WaveScales
    material: Material
    omega: float
    end: EndState
    xi_star: np.ndarray
    y: np.ndarray
    xi_yield: float
    head_x: float
    supersonic: bool
    nfev: int
    _segments: tuple
    backend: str = "numpy"
    head_perturbation: float = 0.0
    reference_fraction: float = 0.01
    phi_start: float = float("nan")

    @property
    def xi(self) -> np.ndarray:
        """Positions [m] (0 at the head, negative behind it)."""
        return self.xi_star * self.scales.length

    @property
    def xi_end(self) -> float:
        """Position where the integration stopped [m]."""
        return float(self.xi_star[-1] * self.scales.length)

    def state(self, xi: np.ndarray | float) -> np.ndarray:
        """Dense-output state (5, n) at positions ``xi`` [m] (SciPy's continuous extension)."""
        xs = np.atleast_1d(np.asarray(xi, float)) / self.scales.length
        lo, hi = float(self.xi_star[-1]), 0.0
        slack = 1e-9 * abs(lo)
        if np.any(xs < lo - slack) or np.any(xs > hi + slack):
            raise InputError(f"xi outside the integrated wave [{self.xi_end:.6g}, 0] m")
        xs = np.clip(xs, lo, hi)   # metres -> L units may move the ends by an ulp
        out = np.empty((5, xs.size))
        done = np.zeros(xs.size, bool)
        for (lo, hi, sol), table in zip(self._segments, self._tables):
            m = (xs <= lo) & (xs >= hi) & ~done  # lo > hi: xi* decreases along the wave
            if m.any():
                out[:, m] = sol(xs[m]) if table is None else _eval_table(table, sol, xs[m])
                done |= m
        if not done.all():
            raise InputError(f"xi outside the integrated wave [{self.xi_end:.6g}, 0] m")
        return out

    @cached_property
    def _tables(self) -> tuple:
        return tuple(_bdf_table(sol) for _, _, sol in self._segments)

    def fields(self, xi: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """All bulk fields (SI) at ``xi`` [m] (default: the solver's output points)."""
        if xi is None:
            return bulk_fields(self.xi_star, self.y, self.scales, self.material, self.omega,
                               self.head_x)
        xs = np.atleast_1d(np.asarray(xi, float))
        return bulk_fields(xs / self.scales.length, self.state(xs), self.scales,
                           self.material, self.omega, self.head_x)

    def thermal(self, xi: np.ndarray) -> dict[str, np.ndarray]:
        """Cumulative heats, bulk temperature, time and density at ``xi`` [m] (dense output).

        Returns ``E_c`` [J/kg], ``T_bulk`` [K], ``t`` [s], ``rhos`` [kg/m3], ``u`` [m/s],
        ``Ps`` [Pa].
        """
        xs = np.atleast_1d(np.asarray(xi, float))
        y = self.state(xs)
        sc = self.scales
        x, Ps, v, _, _, Ts = _thermo(y, sc, self.material, self.head_x)
        return {"E_c": y[EC] * sc.energy, "T_bulk": sc.temperature(Ts),
                "t": y[TIME] * sc.length / sc.D, "rhos": x * sc.rhos0, "u": sc.D * (1.0 + v),
                "Ps": Ps * sc.pressure}

    def xi_at(self, fraction: float) -> float:
        """Position [m] (<= 0) at which phi first completed ``fraction`` of its rise from
        phi0 to the end state (NaN if it never did; 0 if the head is already there)."""
        phi0 = self.scales.phi0 if math.isnan(self.phi_start) else self.phi_start
        phie = self.end.phi
        target = phi0 + fraction * (phie - phi0)
        phi = self.y[PHI]
        i = int(np.argmax(phi >= target))
        if phi[i] < target:
            return float("nan")
        if i == 0:
            return 0.0

        def g(xs):
            return float(self.state(xs * self.scales.length)[PHI, 0]) - target

        xs = brentq(g, self.xi_star[i], self.xi_star[i - 1], xtol=1e-12 * abs(self.xi_star[i]))
        return float(xs * self.scales.length)

    def zone_length(self, fraction: float) -> float:
        """Distance behind the head at which phi completed ``fraction`` of its rise [m]."""
        return -self.xi_at(fraction)

    @cached_property
    def xi_reference(self) -> float:
        """The reference point [m] (<= 0): where phi completed ``reference_fraction`` of
        its rise (see the module docstring)."""
        return self.xi_at(self.reference_fraction)

    @cached_property
    def t_reference(self) -> float:
        """Material time from the head to the reference point [s]."""
        return float(self.thermal(np.array([self.xi_reference]))["t"][0])


def _bdf_table(sol) -> tuple | None:
    """The BDF steps' interpolating polynomials of one ``OdeSolution`` as arrays.

    SciPy evaluates a dense output with one Python call per solver step touched (~8 us
    each; the coupling march evaluates ~900 points three times).  Its BDF interpolant
    of step k is y = D_0 + sum_j D_j prod_{i<j} (t - t_shift_i) / denom_i; gathered here
    (orders padded to 5 with zero differences) it is evaluated for all points at once,
    equal to SciPy's values to round-off.  None (SciPy's own evaluation) for other
    interpolants or a SciPy whose BDF interpolant lacks these attributes.
    """
    if getattr(sol, "table", None) is not None:      # the compiled integrator's
        return sol.table
    ints = list(getattr(sol, "interpolants", ()))
    keys = ("order", "t_shift", "denom", "D")
    if not ints or not all(all(hasattr(i, k) for k in keys) for i in ints):
        return None
    m, n = len(ints), ints[0].D.shape[1]
    ts = np.zeros((m, 5))
    den = np.ones((m, 5))
    D = np.zeros((m, 6, n))
    used = np.zeros((m, 5), bool)
    for k, itp in enumerate(ints):
        o = int(itp.order)
        if o > 5 or itp.D.shape[0] < o + 1:
            return None
        ts[k, :o], den[k, :o], D[k, :o + 1] = itp.t_shift, itp.denom, itp.D[:o + 1]
        used[k, :o] = True
    return ts, den, D, used


def _eval_table(table, sol, t: np.ndarray) -> np.ndarray:
    """Evaluate ``sol`` at ``t`` from :func:`_bdf_table`, choosing each point's step as
    ``OdeSolution.__call__`` does."""
    ts, den, D, used = table
    seg = np.searchsorted(sol.ts_sorted, t, side=getattr(sol, "side", "left")) - 1
    seg = np.clip(seg, 0, sol.n_segments - 1)
    if not sol.ascending:
        seg = sol.n_segments - 1 - seg
    x = np.where(used[seg], (t[:, None] - ts[seg]) / den[seg], 0.0)
    p = np.cumprod(x, axis=1)
    return (D[seg, 0] + np.einsum("pj,pjn->pn", p, D[seg, 1:])).T


def _thermo(y: np.ndarray, sc: WaveScales, material: Material, head_x: float):
    """(rhos*, Ps*, v*, B*, es*, T*) of nondimensional states y (vectorised)."""
    c = material.compaction
    phi, phit = y[PHI], y[PHIT]
    pe = np.maximum(phi - phit, 0.0)
    Bs = sc.sig * cmp.h_integral(pe, c.kap)
    x = solve_density(phi, Bs, sc, x0=np.maximum(1.5, 1.2 * head_x))
    cc, b = sc.line(phi)
    Ps = cc - b / x
    v = -np.sqrt(b) / x
    es = sc.h0 - Bs - Ps / x - 0.5 * v * v
    _, _, Ts = energy_line(x, cc, b, Bs, sc)
    return x, Ps, v, Bs, es, Ts


def bulk_fields(xi_star: np.ndarray, y: np.ndarray, sc: WaveScales, material: Material,
                omega: float, head_x: float) -> dict[str, np.ndarray]:
    """Dimensional bulk fields from nondimensional states (vectorised).

    Returns a dict of arrays: ``xi`` [m], ``phi``, ``phit``, ``rhos`` [kg/m3], ``Ps`` [Pa],
    ``P`` [Pa], ``u`` (lab frame) [m/s], ``v`` (wave frame) [m/s], ``T_bulk`` [K],
    ``B`` [J/kg], ``es`` [J/kg], ``beta`` [Pa], ``E_c``, ``E_p``, ``E_compression_work``
    [J/kg] (cumulative from the head), ``t`` (material time since the head) [s],
    ``dEc_dt``, ``dEp_dt``, ``dWp_dt`` (per unit mass) [W/kg].
    """
    c = material.compaction
    phi, phit = y[PHI], y[PHIT]
    pe = np.maximum(phi - phit, 0.0)
    x, Ps, v, Bs, es, Ts = _thermo(y, sc, material, head_x)
    beta = sc.sig * x * phi * cmp.h(pe, c.kap)
    # rates along xi* from the same right-hand side as the integration
    dy = _rhs_factory(sc, material, omega, float(x[0])).many(np.ascontiguousarray(y))
    L, D = sc.length, sc.D
    e2 = sc.energy
    # d/dt = v d/dxi = (v* D / L) d/dxi*
    rate = v * D / L
    work_rate = Ps / (x * x) * _drho_dxi(y, dy, x, Bs, sc, material) * rate
    return {
        "xi": xi_star * L,
        "phi": phi, "phit": phit,
        "rhos": x * sc.rhos0,
        "Ps": Ps * sc.pressure, "P": phi * Ps * sc.pressure,
        "u": D * (1.0 + v), "v": D * v,
        "T_bulk": sc.temperature(Ts),
        "B": Bs * e2, "es": es * e2, "beta": beta * sc.pressure,
        "E_c": y[EC] * e2, "E_p": y[EP] * e2,
        "E_compression_work": _cumtrapz(Ps / (x * x), x) * e2,
        "t": y[TIME] * L / D,
        "dEc_dt": dy[EC] * rate * e2, "dEp_dt": dy[EP] * rate * e2,
        "dWp_dt": work_rate * e2,
    }


def _drho_dxi(y, dy, x, Bs, sc, material):
    """drhos*/dxi* by implicit differentiation of the energy line (vectorised)."""
    pe = np.maximum(y[PHI] - y[PHIT], 0.0)
    dB = sc.sig * cmp.h(pe, material.compaction.kap) * (dy[PHI] - dy[PHIT])
    return density_rate(x, y[PHI], dy[PHI], dB, Bs, sc)[0]


def _cumtrapz(f: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.zeros_like(f)
    out[1:] = np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(x))
    return out


def integrate_bulk(D: float | None = None, up: float | None = None, phi0: float = 0.81,
                   material: Material = HMX, omega: float = 1e4,
                   numerics: BulkNumerics | None = None,
                   end: EndState | None = None, backend: str = "auto",
                   upstream: WaveState | None = None) -> BulkSolution:
    """Integrate the steady bulk wave from its head to the end state.

    Parameters
    ----------
    D, up : float, optional
        Wave speed or piston speed [m/s] (exactly one).
    phi0 : float
        Initial solid volume fraction [-].
    material : Material
    omega : float
        Relaxation-rate ratio Omega [-].
    numerics : BulkNumerics, optional
        Solver method, tolerances, head perturbation, stop criterion.
    end : EndState, optional
        Precomputed end state for the same wave (saves the root search).
    backend : {"auto", "numba", "numpy"}
        The right-hand side compiled with numba (Hayes solid; "auto" when numba is
        installed) or in Python; both evaluate the same formulas to the same bits.
    upstream : WaveState, optional
        The steady state the wave runs into, instead of the ambient bed: the yield
        state, for the plastic wave of a two-wave structure
        (:mod:`femhotspot.steady.twowave`).  ``end`` must then be given (its headline
        state is where this wave ends; its ``D`` this wave's speed).  That state is an
        equilibrium too and the wave starts from it, phi perturbed as at a subsonic
        head, with its conservation constants (:meth:`WaveScales.of`); phit starts at
        ``upstream.phit``.

    Returns
    -------
    BulkSolution

    Raises
    ------
    InputError
        Bad input, or a wave in the two-wave regime (the message names the limit).
    IntegrationError
        The integration failed; carries the xi reached [m] and the solver's message.
    """
    numerics = numerics or BulkNumerics()
    phi0 = check_phi0(phi0, material)
    omega = check_omega(omega)
    end = _wave_end(D, up, phi0, material, end, upstream)
    D = end.D
    sc = WaveScales.of(D, phi0, material, upstream=upstream)
    phiy = cmp.yield_fraction(phi0, material.compaction)
    supersonic = D > material.solid.ambient_sound_speed() and upstream is None
    phi_start, phit_start = ((phi0, phi0) if upstream is None else
                             (float(upstream.phi), float(upstream.phit)))
    phi_head, phit_start, x_head = _head(sc, material, omega, numerics, end, upstream,
                                         supersonic, phi_start, phit_start, phiy,
                                         backend)
    y0 = np.array([phi_head, phit_start, 0.0, 0.0, 0.0])
    events = _end_events(end, phi_start, phit_start, numerics.end_tolerance, phiy)
    xs_all, ys_all = [np.array([0.0])], [y0[:, None]]
    segments = []
    nfev = 0
    xi_yield = float("nan")
    start = 0.0
    elastic_only = end.regime == "elastic"
    budget = [numerics.max_nfev]
    deadline = time.monotonic() + numerics.max_seconds
    phases = (("elastic",) if elastic_only else ("plastic",) if phi_head >= phiy else
              ("elastic", "plastic"))
    for phase in phases:
        om = 0.0 if phase == "elastic" else omega
        rhs = _rhs_factory(sc, material, om, x_head, phi_head, backend)
        ev = events[0] if (phase == "plastic" or elastic_only) else events[1]
        sol = _integrate_phase(rhs, start, y0, ev, numerics, sc, phase, budget, deadline)
        nfev += sol.nfev
        reached = float(sol.t[-1])
        segments.append((start, reached, sol.sol))
        xs_all.append(sol.t[1:])
        ys_all.append(sol.y[:, 1:])
        start = reached
        y0 = sol.y[:, -1].copy()
        if phase == "elastic":
            xi_yield = reached
            y0[PHI] = phiy
    xi_star = np.concatenate(xs_all)
    y = np.concatenate(ys_all, axis=1)
    return BulkSolution(scales=sc, material=material, omega=float(omega), end=end,
                        xi_star=xi_star, y=y, xi_yield=xi_yield, head_x=x_head,
                        supersonic=supersonic, nfev=nfev, _segments=tuple(segments),
                        backend="numpy" if _compiled(material, backend) is None else "numba",
                        head_perturbation=float(phi_head - phi_start),
                        reference_fraction=float(numerics.reference_fraction),
                        phi_start=float(phi_start))


def _wave_end(D, up, phi0, material, end, upstream) -> EndState:
    """The end state of the wave (found, or the one given), refused in the two-wave
    regime unless the wave starts from an upstream state."""
    if end is None:
        if upstream is not None:
            raise InputError("integrate_bulk: a wave from an upstream state needs its end "
                             "state (end=...)")
        end = end_state(D=D, up=up, phi0=phi0, material=material)
    D = check_speed("D", end.D)
    if end.regime == "two-wave" and upstream is None:
        raise InputError(
            f"D = {D:.4f} m/s (up = {end.up:.4f} m/s) is in the two-wave regime for "
            f"phi0 = {phi0}: no single steady wave exists below D_min = {end.D_min:.4f} m/s; "
            f"use D > {end.D_min:.4f} m/s or up >= "
            f"{single_wave_limit(phi0, material):.4f} m/s")
    return end


def _head(sc, material, omega, numerics, end, upstream, supersonic, phi_start,
          phit_start, phiy, backend) -> tuple[float, float, float]:
    """(phi, phit, rhos / rhos0) where the integration starts: the perturbed head of a
    subsonic wave or of a wave from an upstream state, or the post-shock state of a
    supersonic one."""
    c = material.compaction
    D = end.D
    if upstream is not None:
        delta = min(numerics.head_perturbation,
                    0.1 * numerics.reference_fraction * (end.phi - phi_start))
        # along the unstable direction of the upstream equilibrium, so that the wave
        # leaves it on its own trajectory (a kick in phi alone first relaxes phit and
        # lets phi fall back by ~1e-9)
        slope = _unstable_slope(sc, material, omega, phi_start, phit_start, backend)
        phi_head = phi_start + delta
        phit_start = phit_start + slope * delta
        x_head = float(solve_density(
            np.array([phi_head]),
            np.array([sc.sig * float(cmp.h_integral(phi_head - phit_start, c.kap))]),
            sc, x0=np.array([1.5]))[0])
        if not math.isfinite(x_head):
            raise IntegrationError(f"no subsonic state at the head of the wave of D = {D:.6g} "
                                   "m/s into the upstream state", xi=0.0,
                                   message="no head state")
    elif supersonic:
        phi_head = phi_start
        x_head = float(solve_density(np.array([phi_start]), np.array([0.0]), sc,
                                     x0=np.array([1.5]))[0])
    else:
        # the structure measured from the reference point does not depend on the
        # perturbation; it must only start below that point
        delta = min(numerics.head_perturbation,
                    0.1 * numerics.reference_fraction * (end.phi - phi_start))
        phi_head = phi_start + delta
        if phi_head >= phiy:
            raise InputError(f"bulk.head_perturbation = {numerics.head_perturbation} reaches "
                             f"the yield point; use a value below {phiy - phi_start:.3g}")
        x_head = float(solve_density(np.array([phi_head]),
                                     np.array([sc.sig * float(cmp.h_integral(
                                         phi_head - phi_start, c.kap))]),
                                     sc, x0=np.array([1.5]))[0])
    return phi_head, phit_start, x_head


def _end_events(end, phi_start, phit_start, tol, phiy):
    """The integration's terminal events: (the end state reached within ``tol`` of the
    rise, the yield point crossed)."""
    dphi_tot = end.phi - phi_start
    dphit_tot = end.phit - phit_start

    def at_end(xi, y):
        d = abs(end.phi - y[PHI]) / dphi_tot
        if dphit_tot > 0.0:     # an elastic wave ends with phit = phi0
            d = max(d, abs(end.phit - y[PHIT]) / dphit_tot)
        return d - tol

    at_end.terminal = True
    # the same events for the compiled integrator (._bdf_kernel): kind and numbers
    at_end.kernel = (0, np.array([end.phi, end.phit, dphi_tot, dphit_tot, tol]))

    def at_yield(xi, y):
        return y[PHI] - phiy

    at_yield.terminal = True
    at_yield.direction = 1
    at_yield.kernel = (1, np.array([phiy, 0.0, 0.0, 0.0, 0.0]))
    return at_end, at_yield


def _integrate_phase(rhs, start, y0, event, numerics, sc, phase, budget, deadline):
    """One phase (elastic or plastic) of the integration, from xi* = start towards the
    back of the wave until ``event``; the budget (a one-item list of right-hand-side
    evaluations left) and the deadline are shared by the phases.  Failures raise
    IntegrationError with where they happened."""
    # The stall near the yield point of slow waves is long: allow ample room.
    xi_max = 1e9
    if (numerics.method == "BDF" and BDF_BACKEND == "auto"
            and getattr(rhs, "kernel_args", None) is not None
            and getattr(event, "kernel", None) is not None):
        from . import _bdf_kernel

        return _bdf_kernel.solve_phase(rhs, start, y0, event, numerics, sc, phase, budget,
                                       deadline, xi_max)
    reached_ok = [start]

    def tracked(xi, y):
        budget[0] -= 1
        if budget[0] < 0 or (budget[0] % 1024 == 0 and time.monotonic() > deadline):
            raise _OutOfBudget
        out = rhs(xi, y)
        if xi < reached_ok[0] and math.isfinite(_sum(out)):
            reached_ok[0] = xi
        return out

    try:
        with np.errstate(all="ignore"):
            sol = solve_ivp(tracked, (start, -xi_max), y0, method=_METHODS[numerics.method],
                            rtol=numerics.rtol, atol=numerics.atol, dense_output=True,
                            events=[event])
    except _OutOfBudget:
        where = reached_ok[0] * sc.length
        raise IntegrationError(
            f"bulk integration stopped at its budget (bulk.max_nfev = "
            f"{numerics.max_nfev} right-hand-side evaluations, bulk.max_seconds = "
            f"{numerics.max_seconds:g} s) in the {phase} region near xi = {where:.6g} m "
            "without reaching the end state; raise them if the wave is really that "
            "long", xi=where, message="budget exhausted") from None
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        where = reached_ok[0] * sc.length
        raise IntegrationError(
            f"bulk integration failed in the {phase} region near xi = {where:.6g} m: "
            f"{exc}", xi=where, message=str(exc)) from None
    reached = float(sol.t[-1])
    if sol.status < 0 or not np.all(np.isfinite(sol.y)):
        raise IntegrationError(
            f"bulk integration failed in the {phase} region at xi = "
            f"{reached * sc.length:.6g} m (phi = {sol.y[PHI, -1]:.8f}): {sol.message}",
            xi=reached * sc.length, message=sol.message)
    if sol.status == 0:
        raise IntegrationError(
            f"bulk integration did not reach the end state within xi = "
            f"{reached * sc.length:.6g} m ({phase} region, phi = {sol.y[PHI, -1]:.8f})",
            xi=reached * sc.length, message=sol.message)
    return sol

