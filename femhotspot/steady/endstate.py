"""End states of steady compaction waves and the inverse piston problem.

Thesis Section 4.2; MODEL.md sections 4 and 5.  The density of each state comes from
the one energy-line solve, :mod:`femhotspot.steady.rayleigh`; the Hugoniot loci and the solid
shock jump are in :mod:`femhotspot.steady.hugoniot`.

End states add Ps = beta and phit = f(phi) (phit = phi0 while f(phi) <= phi0: the
bed has not yielded) to the three conservation constants.  With g(phi) = Ps* - beta*
along that locus the end states are the roots of g on (phi0, phi_max).  Near the yield
point phi_y = fp + (phi0-fp)/cf, g has a corner and, just below the minimum
single-wave speed, two roots ~1e-4 apart on either side of it (one elastic just below
phi_y, one plastic just above); :func:`end_state_roots` scans with geometric spacing
toward phi_y so that it does not miss them.  The minimum single-wave speed D_min is the
D at which the Rayleigh line passes through the yield point, g(phi_y; D) = 0
(748.17 m/s for phi0 = 0.81): below it the structure from the head stalls at the
elastic root (a viscoelastic precursor followed by a slower viscoplastic wave,
"two-wave").  Every speed is a keyword argument (``end_state(D=748.2)`` or
``end_state(up=106.08)``), so a wave speed is never taken for a piston speed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from .._jit import jitable
from ..checks import check_phi0, check_speed, warn_extrapolated
from ..errors import InputError, NumericalError
from ..material import compaction as cmp
from ..material.compaction import h_integral_scalar
from ..material.params import HMX, Material, resolve_material
from ..material.scaling import WaveScales
from .rayleigh import (
    call_cold,
    density_newton,
    density_scalar,
    energy_line,
    line_terms,
    solve_density,
)

__all__ = [
    "RootState",
    "YIELD_GAP",
    "EndState",
    "end_state",
    "end_state_roots",
    "minimum_wave_speed",
    "piston_speed",
    "wave_speed",
    "single_wave_limit",
    "WaveState",
    "yield_state",
    "plastic_wave",
    "two_wave_state",
    "ENDSTATE_UNITS",
]


# ------------------------------------------------------------------- end states
@dataclass(frozen=True)
class RootState:
    """One end-state root (SI units).

    Attributes
    ----------
    phi, phit : float
        Solid and no-load volume fractions [-].
    rhos : float
        Solid density [kg/m3].
    Ps : float
        Solid pressure [Pa].
    P : float
        Granular pressure phi Ps [Pa].
    up : float
        Particle (piston) speed in the lab frame [m/s].
    T_bulk : float
        Bulk temperature [K].
    branch : str
        ``"elastic"`` (phit = phi0) or ``"plastic"`` (phit = f(phi)).
    """

    phi: float
    phit: float
    rhos: float
    Ps: float
    P: float
    up: float
    T_bulk: float
    branch: str


@dataclass(frozen=True)
class EndState:
    """The end state of a steady compaction wave (SI units, temperatures in K).

    The headline attributes are those of the fully compacted (largest-phi) root.
    Regimes: ``"single"``, one steady viscoplastic wave; ``"elastic"``, one steady
    viscoelastic wave that never reaches the yield point (the piston is slower than
    the yield state's particle speed, ~14.4 m/s for HMX at phi0 = 0.81; phit stays
    phi0); ``"two-wave"``, no single steady wave: the structure from the head stalls
    at the elastic root ``roots[0]`` (a precursor followed by a slower plastic wave).

    Attributes
    ----------
    D : float
        Wave speed [m/s].
    up : float
        Piston speed [m/s].
    phi0 : float
        Initial solid volume fraction [-].
    phi, phit : float
        End-state solid and no-load volume fractions [-].
    rhos : float
        End-state solid density [kg/m3].
    Ps : float
        End-state solid pressure [Pa].
    P : float
        End-state granular pressure phi Ps [Pa].
    T_bulk : float
        End-state bulk temperature [K].
    regime : str
        ``"single"``, ``"elastic"`` or ``"two-wave"``.
    roots : tuple of RootState
        Every end-state root, by increasing phi; for a piston in the two-wave regime
        the states its two waves end at (the yield state, the final state).
    D_min : float
        Minimum wave speed of a single steady wave for this phi0 [m/s].
    Csonic : float
        Ambient solid sound speed [m/s].
    supersonic : bool
        D > Csonic: a shock heads the wave.
    precursor, plastic : WaveState or None
        Given a piston speed ``up`` in the two-wave regime (between the yield state's
        particle speed and the single-wave limit): the viscoelastic precursor (speed
        D_min, state behind it: the yield state) and the slower viscoplastic wave (its
        speed and the final state).  The headline ``D`` is then the plastic wave's
        speed and the headline state the final one.
    """

    D: float
    up: float
    phi0: float
    phi: float
    phit: float
    rhos: float
    Ps: float
    P: float
    T_bulk: float
    regime: str
    roots: tuple[RootState, ...] = field(repr=False)
    D_min: float
    Csonic: float
    supersonic: bool
    # the precursor shows in the repr (a two-wave state is not the single wave its
    # headline numbers resemble); the plastic wave is the headline itself
    precursor: WaveState | None = field(default=None)
    plastic: WaveState | None = field(default=None, repr=False)

    def as_dict(self) -> dict:
        """JSON-ready dict of the headline numbers and, for a single or elastic wave,
        its roots; for a piston in the two-wave regime both waves (``precursor``,
        ``plastic``) and ``D_precursor``, ``phi_yield`` instead of the roots (those of
        the Rayleigh line from the ambient at the plastic wave's speed, which no wave
        follows).  Units: :data:`ENDSTATE_UNITS`."""
        out = {k: getattr(self, k) for k in (
            "D", "up", "phi0", "phi", "phit", "rhos", "Ps", "P", "T_bulk", "regime",
            "D_min", "Csonic", "supersonic")}
        if self.precursor is None:
            out["roots"] = [r.__dict__.copy() for r in self.roots]
        else:
            out["D_precursor"] = self.precursor.D
            out["phi_yield"] = self.precursor.phi
        for name in ("precursor", "plastic"):
            w = getattr(self, name)
            if w is not None:
                out[name] = w.__dict__.copy()
        return out


#: Units of :meth:`EndState.as_dict` ("-" dimensionless, "" labels and flags; the
#: entries of ``roots``, ``precursor`` and ``plastic`` carry the units of the same names).
ENDSTATE_UNITS = {"D": "m/s", "up": "m/s", "phi0": "-", "phi": "-", "phit": "-",
                  "rhos": "kg/m3", "Ps": "Pa", "P": "Pa", "T_bulk": "K", "regime": "",
                  "D_min": "m/s", "Csonic": "m/s", "supersonic": "", "D_precursor": "m/s",
                  "phi_yield": "-", "u": "m/s", "e": "J/kg", "branch": ""}


@dataclass(frozen=True)
class WaveState:
    """One steady wave of a two-wave structure and the state behind it (SI).

    Attributes
    ----------
    D : float
        Wave speed in the lab frame [m/s].
    phi, phit : float
        Solid and no-load volume fractions behind it [-].
    rhos : float
        Solid density [kg/m3].
    Ps, P : float
        Solid and granular pressure [Pa].
    u : float
        Particle speed in the lab frame [m/s].
    T_bulk : float
        Temperature [K].
    e : float
        Specific energy of the bed, es + B [J/kg].
    """

    D: float
    phi: float
    phit: float
    rhos: float
    Ps: float
    P: float
    u: float
    T_bulk: float
    e: float


def _endstate_g(phi: np.ndarray, sc: WaveScales, material: Material):
    """g(phi) = Ps* - beta* on the end-state locus, with rhos* and phit."""
    c = material.compaction
    phit = np.maximum(sc.phi0, cmp.f(phi, c))
    pe = phi - phit
    Bs = cmp.h_integral(pe, c.kap) * sc.sig
    x = solve_density(phi, Bs, sc)
    c_, b_ = sc.line(phi)
    Ps = c_ - b_ / x
    beta = sc.sig * x * phi * cmp.h(pe, c.kap)
    return Ps - beta, x, phit


def g_consts(sc: WaveScales, material: Material) -> tuple[float, ...]:
    """The constants of :func:`g_point`: (phi0, fp, cf, kap, ln kap, sig, mass, mom,
    h0, g0, a3)."""
    c = material.compaction
    return (float(sc.phi0), float(c.fp), float(c.cf), float(c.kap), math.log(c.kap),
            float(sc.sig), float(sc.mass), float(sc.mom), float(sc.h0), float(sc.g0),
            float(sc.a3))


@jitable
def start_right(p, k, cold, cp):
    """A density ratio right of the subsonic root at phi = p for B = 0's line: 1.5,
    grown by 1.25 until F > 0 on the rising branch (:func:`solve_density`'s start)."""
    c = k[7] / p
    m = k[6] / p
    x = 1.5
    for _ in range(200):
        pc, dpc, ec = cold(x, cp)
        F, dF, _ = line_terms(x, c, m * m, k[8], 0.0, k[9], k[10], pc, dpc, ec)
        if F > 0 and dF > 0:
            break
        x = x * 1.25
    return x


@jitable
def g_point(p, x0, k, cold, cp):
    """(g, rhos*) at one phi = p: :func:`_endstate_g` on floats, the density by the
    scalar Newton solve from ``x0`` (right of the subsonic root); the constants
    ``k`` of :func:`g_consts`, the cold curve ``cold(x, cp)``."""
    phit = max(k[0], k[1] + k[2] * (p - k[1]))
    pe = p - phit
    kap = k[3]
    Bs = h_integral_scalar(pe, kap, k[4]) * k[5]
    x = density_newton(p, Bs, k[6], k[7], k[8], k[9], k[10], x0, cold, cp)
    c = k[7] / p
    m = k[6] / p
    return (c - m * m / x) - k[5] * x * p * (-pe * math.log(kap - pe) / (kap - pe)), x


def _root_state(phi: float, sc: WaveScales, material: Material,
                x0: float | None = None) -> RootState:
    """The state at an end-state root phi, its density by the scalar Newton solve from
    ``x0`` (right of the subsonic root; default :func:`start_right`'s), by the array
    solve where that fails."""
    c = material.compaction
    phit = max(sc.phi0, float(c.fp + c.cf * (phi - c.fp)))
    if x0 is None:
        x0 = start_right(phi, g_consts(sc, material), call_cold, sc.cold)
    Bs = cmp.h_integral_scalar(phi - phit, float(c.kap), math.log(c.kap)) * sc.sig
    x = density_scalar(phi, Bs, sc, x0)
    if not math.isfinite(x):
        _, xa, pa = _endstate_g(np.array([phi]), sc, material)
        x, phit = float(xa[0]), float(pa[0])
    cc, b = sc.line(phi)
    Ps = cc - b / x
    v = -math.sqrt(b) / x
    pe = phi - phit
    Bs = sc.sig * float(cmp.h_integral(pe, material.compaction.kap))
    _, _, Ts = energy_line(x, cc, b, Bs, sc)
    return RootState(
        phi=phi, phit=phit, rhos=x * sc.rhos0, Ps=Ps * sc.pressure, P=phi * Ps * sc.pressure,
        up=sc.D * (1.0 + v), T_bulk=float(sc.temperature(Ts)),
        branch="elastic" if phit <= sc.phi0 else "plastic")


@lru_cache(maxsize=64)
def _scan_grid(phi0: float, phiy: float, phimax: float) -> np.ndarray:
    """Abscissae dense near phi0, on both sides of phi_y, and near phi_max (cached, and
    read-only: a wave-speed solve scans one bed's grid ~15 times)."""
    d = np.geomspace(1e-13, 1.0, 400)
    el = phiy - (phiy - phi0) * d[::-1]
    pl = phiy + (phimax - phiy) * d
    top = phimax - (phimax - phiy) * d
    lin = np.linspace(phi0, phimax, 2001)[1:-1]
    grid = np.unique(np.concatenate([phi0 + (phiy - phi0) * d, el, [phiy], pl, top, lin]))
    grid = grid[(grid > phi0) & (grid < phimax)]
    grid.setflags(write=False)
    return grid


def end_state_roots(*, D: float, phi0: float = 0.81,
                    material: Material | str = HMX) -> tuple[RootState, ...]:
    """Every end-state root for wave speed D [m/s], by increasing phi."""
    material = resolve_material(material)
    D = check_speed("D", D)
    phi0 = check_phi0(phi0, material)
    return tuple(_roots(D, phi0, material))


#: Suffix lengths of the scan grid that :func:`_roots` tries, with ``last_only``, before
#: the whole grid: the final (plastic) root lies near the top of phi.
SUFFIXES = (96, 400, 1200)


def _roots(D: float, phi0: float, material: Material, last_only: bool = False
           ) -> list[RootState]:
    """The end-state roots at D on the scan grid (:func:`_scan_grid`), each polished by
    Brent's method; with ``last_only`` only the largest, found on the shortest suffix
    of the grid that holds a sign change (the largest sign change of a suffix that has
    one is the whole grid's: g is evaluated point by point, so the same points give the
    same values and the same root), which spares most of the scan's cost for the
    callers that want the final state (the wave-speed solve calls it ~10 times).

    With numba and the Hayes solid the scan is compiled (:mod:`._endstate_kernel`, the
    formulas :func:`g_point` and :func:`start_right` inlined): its g agrees with the
    array formulas to round-off, so the sign changes and the roots are theirs
    (tests/test_endstate.py compares the two)."""
    c = material.compaction
    sc = WaveScales.of(D, phi0, material)
    phiy = cmp.yield_fraction(phi0, c)
    phimax = min(cmp.max_fraction(c), 1.0) * (1 - 1e-12)
    grid = _scan_grid(phi0, phiy, phimax)
    kern, k, cp = _point_kernel(sc, material)
    if last_only and kern is not None:
        i, j, gi, gj, xi, xj = kern.last_change(grid, k, cp)
        if i < 0:
            return []
        return [_polish(0, grid[[i, j]], np.array([gi, gj]), np.array([xi, xj]), sc,
                        material, (kern, k, cp))]
    sizes = [n for n in SUFFIXES if n < grid.size] + [grid.size] if last_only \
        else [grid.size]
    for n in sizes:
        sub = grid[grid.size - n:]
        if kern is not None:
            g, xs = kern.scan(sub, k, cp)
        else:
            g, xs, _ = _endstate_g(sub, sc, material)
        fin = np.isfinite(g)
        sub, g, xs = sub[fin], g[fin], xs[fin]
        idx = np.nonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0)[0]
        if idx.size:
            break
    return [_polish(i, sub, g, xs, sc, material, (kern, k, cp))
            for i in (idx[-1:] if last_only else idx)]


#: ``backend`` of the end-state scan: "auto" (compiled for the Hayes solid when numba
#: is installed), "numpy" (the array formulas, the reference) or "numba".
SCAN_BACKEND = "auto"


def _point_kernel(sc: WaveScales, material: Material):
    """``(kernel module or None, g_consts, cold-curve constants)`` for the scan."""
    from .._jit import use_numba
    from ..eos.hayes import HayesEOS

    k = g_consts(sc, material)
    if use_numba(SCAN_BACKEND, isinstance(material.solid, HayesEOS),
                 "supports the Hayes solid only", what="end-state scan backend"):
        from . import _endstate_kernel

        return _endstate_kernel, k, material.solid.cold_nd_params(sc.D)
    return None, k, sc.cold


def _polish(i: int, grid: np.ndarray, g: np.ndarray, xs: np.ndarray, sc: WaveScales,
            material: Material, point=None) -> RootState:
    """The root in the scan's bracket (grid[i], grid[i + 1]), by Brent's method to
    1e-15 on the scalar formula :func:`g_point` (compiled with the scan's kernel;
    microseconds a call, not the millisecond of a one-element array solve)."""
    kern, k, cp = point if point is not None else _point_kernel(sc, material)

    if kern is not None:
        def gs(p, x0):
            return kern.g_at(p, x0, k, cp)
    else:
        def gs(p, x0):
            return g_point(p, x0, k, call_cold, cp)[0]

    def gv(p, _x0):
        return float(_endstate_g(np.array([p]), sc, material)[0][0])

    # Newton from the right of the convex energy line finds its subsonic root
    x0 = 1.01 * float(max(xs[i], xs[i + 1]))
    a, b = float(grid[i]), float(grid[i + 1])
    # where g is at round-off over the bracket (a root at the yield point, where two
    # merge) the polish's formulas may not see the scan's sign change: the array
    # formulas then, and where neither does, the bracket end nearer zero is the root
    # to working precision
    for fn in (gs, gv):
        if np.sign(fn(a, x0)) * np.sign(fn(b, x0)) < 0:
            r = brentq(fn, a, b, args=(x0,), xtol=1e-15, rtol=1e-15, maxiter=200)
            break
    else:
        r = a if abs(g[i]) <= abs(g[i + 1]) else b
    return _root_state(r, sc, material, x0 if fn is gs else None)


def _yield_residual(D: float, phi0: float, material: Material) -> float:
    """g at the yield point for wave speed D: zero at D_min (the scalar formula,
    compiled with the scan's kernel; NaN where the flow would be choked)."""
    sc = WaveScales.of(D, phi0, material)
    phiy = cmp.yield_fraction(phi0, material.compaction)
    kern, k, cp = _point_kernel(sc, material)
    if kern is not None:
        return float(kern.g_at(phiy, kern.start(phiy, k, cp), k, cp))
    return float(g_point(phiy, start_right(phiy, k, call_cold, cp), k, call_cold, cp)[0])


def minimum_wave_speed(phi0: float = 0.81, material: Material | str = HMX) -> float:
    """Minimum speed of a single steady compaction wave, D_min [m/s].

    The D at which the Rayleigh line passes through the yield point (748.17 m/s for
    HMX at phi0 = 0.81).
    """
    material = resolve_material(material)
    return _minimum_wave_speed(check_phi0(phi0, material), material)


@lru_cache(maxsize=256)
def _minimum_wave_speed(phi0: float, material: Material) -> float:
    # cached: every end state asks for it (to name its regime), a sweep for the same
    # bed; a material is a frozen dataclass, equal and hashable by its values
    cs = material.solid.ambient_sound_speed()
    lo, hi = 1.0, cs
    glo = _yield_residual(lo, phi0, material)
    ghi = _yield_residual(hi, phi0, material)
    if not (np.isfinite(ghi) and ghi > 0):
        raise NumericalError(f"no single-wave limit found below Csonic = {cs:.1f} m/s "
                             f"for phi0 = {phi0}")
    while not (np.isfinite(glo) and glo < 0):
        lo = 0.5 * (lo + hi)
        glo = _yield_residual(lo, phi0, material)
        if hi - lo < 1e-6:
            raise NumericalError(f"no single-wave limit bracket for phi0 = {phi0}")
    return float(brentq(_yield_residual, lo, hi, args=(phi0, material), xtol=1e-10,
                        rtol=1e-14))


def final_root(D: float, phi0: float, material: Material) -> RootState:
    """The fully compacted end state (the largest-phi root) at D [m/s]."""
    roots = _roots(check_speed("D", D), check_phi0(phi0, material), material,
                   last_only=True)
    if not roots:
        c = material.compaction
        full = (1.0 - c.cf) * (1.0 - c.fp)
        if c.kap >= full:
            # the yield line reaches phi = 1 at a finite intergranular stress: a wave
            # stronger than that stress has no end state in this model
            raise NumericalError(
                f"no end state found for D = {D} m/s, phi0 = {phi0}: with compaction.kap "
                f"= {c.kap:g} >= (1 - cf)(1 - fp) = {full:.6g} the bed reaches full "
                "density at a finite stress, and a wave this strong has no end state; "
                f"use kap < {full:.6g} (HMX: 0.03), or a weaker wave")
        raise NumericalError(f"no end state found for D = {D} m/s, phi0 = {phi0}")
    return roots[-1]


def piston_speed(*, D: float, phi0: float = 0.81, material: Material | str = HMX) -> float:
    """Piston speed up [m/s] of the fully compacted end state at wave speed D [m/s]."""
    return final_root(D, phi0, resolve_material(material)).up


def single_wave_limit(phi0: float = 0.81, material: Material | str = HMX) -> float:
    """Slowest piston up_min [m/s] that drives a single steady wave (106.07 m/s for HMX)."""
    material = resolve_material(material)
    dmin = minimum_wave_speed(phi0, material)
    return final_root(dmin * (1 + 1e-12), check_phi0(phi0, material), material).up


def wave_speed(*, up: float, phi0: float = 0.81, material: Material | str = HMX) -> float:
    """Wave speed D [m/s] of a single steady wave driven at piston speed up [m/s].

    Raises
    ------
    InputError
        If up is below the single-wave limit (two-wave regime).
    """
    material = resolve_material(material)
    up = check_speed("up", up)
    phi0 = check_phi0(phi0, material)
    dmin = minimum_wave_speed(phi0, material)
    roots_y = end_state_roots(D=dmin * (1 - 1e-12), phi0=phi0, material=material)
    up_yield = roots_y[0].up if roots_y else 0.0
    if up < up_yield:
        return _elastic_wave_speed(up, phi0, material, dmin)
    if up <= yield_state(phi0, material).u:
        # up = u_y (to the last digits): the elastic wave that just reaches the yield
        # state, at D_min (it was refused as "outside the two-wave regime"); a hair
        # below it, where that wave's root is the first (at D_min itself it merges)
        return dmin * (1 - 1e-12)
    upmin = final_root(dmin * (1 + 1e-12), phi0, material).up
    if up < upmin:
        raise InputError(
            f"up = {up:g} m/s is below the single-wave limit up_min = {upmin:.3f} m/s "
            f"(D_min = {dmin:.3f} m/s) for phi0 = {phi0}: such a piston drives a "
            "two-wave structure (an elastic precursor and a slower plastic wave), not a "
            "single steady wave; end_state(up=...) gives both waves, and the steady "
            f"solver needs up >= {upmin:.3f} m/s or a different phi0")
    # bracket D from above: halve a too-fast guess (no end state there: the Rayleigh
    # line passes the solid's compression limit), double a too-slow one
    hi = max(2.0 * dmin, 4.0 * up)
    lo_ok = dmin * (1 + 1e-12)
    while True:
        roots = _roots(hi, phi0, material, last_only=True)
        if not roots:
            if hi <= 2.0 * lo_ok:
                break
            hi = 0.5 * (hi + lo_ok)
            continue
        if roots[-1].up >= up:
            break
        if not _roots(2.0 * hi, phi0, material, last_only=True):
            # the fastest wave with an end state is slower than this piston needs
            up_top = roots[-1].up
            raise InputError(
                f"up = {up:g} m/s is beyond the steady model's range for phi0 = {phi0}: "
                f"the fastest wave with an end state (D ~ {hi:.4g} m/s) has up = "
                f"{up_top:.4g} m/s; beyond it the Rayleigh line passes the solid EOS's "
                "compression limit; use a smaller up")
        hi *= 2.0

    def res(D):
        return final_root(D, phi0, material).up - up

    return float(brentq(res, dmin * (1 + 1e-12), hi, xtol=1e-11, rtol=1e-14))


def yield_state(phi0: float = 0.81, material: Material | str = HMX) -> WaveState:
    """The viscoelastic precursor of a two-wave structure and the yield state behind it.

    The precursor is the steady elastic wave whose end state is exactly the yield point
    phi_y = fp + (phi0 - fp)/cf (phit = phi0): its speed is D_min [m/s] (748.17 m/s and
    u = 14.40 m/s for HMX at phi0 = 0.81).
    """
    material = resolve_material(material)
    phi0 = check_phi0(phi0, material)
    dmin = minimum_wave_speed(phi0, material)
    phiy = cmp.yield_fraction(phi0, material.compaction)
    r = _root_state(phiy, WaveScales.of(dmin, phi0, material), material)
    e = float(material.solid.energy(r.rhos, r.T_bulk)) + float(
        cmp.B(phiy - phi0, material.compaction, material.solid.rhos0))
    return WaveState(D=dmin, phi=phiy, phit=r.phit, rhos=r.rhos, Ps=r.Ps, P=r.P, u=r.up,
                     T_bulk=r.T_bulk, e=e)


def plastic_wave(D2: float, upstream: WaveState, material: Material) -> WaveState | None:
    """The fully compacted end state of a steady wave of speed D2 [m/s] running into
    ``upstream`` (the yield state), or None if there is none.

    Jump conditions in the frame of the wave (mass, momentum, energy): the energy line
    of :mod:`femhotspot.steady.rayleigh` with the upstream state's constants
    (:meth:`WaveScales.of` with ``upstream``), vectorised over a scan in phi, closed by
    Ps = beta and phit = f(phi); of the roots in phi the largest is taken, as for single
    waves (the trivial one, phi = phi_y, is the upstream state itself).
    :func:`femhotspot.steady.rayleigh.jump_density` solves the same jump in SI (a test
    checks that the two agree).
    """
    c, s = material.compaction, material.solid
    phi0 = float(upstream.phit)          # the yield state has phit = phi0 of the bed
    sc = WaveScales.of(D2, phi0, material, upstream=upstream)

    def g(phi2):
        phi2 = np.atleast_1d(np.asarray(phi2, float))
        pe = phi2 - cmp.f(phi2, c)
        Bs = sc.sig * cmp.h_integral(pe, c.kap)
        x = solve_density(phi2, Bs, sc)
        cc, b = sc.line(phi2)
        return cc - b / x - sc.sig * x * phi2 * cmp.h(pe, c.kap), x, Bs

    phimax = cmp.max_fraction(c) * (1 - 1e-12)
    grid = upstream.phi + (phimax - upstream.phi) * np.geomspace(1e-10, 1.0, 60)
    gv = g(grid)[0]
    fin = np.isfinite(gv)
    sg = np.sign(np.where(fin, gv, 0.0))
    idx = np.nonzero((sg[:-1] * sg[1:] < 0) & fin[:-1] & fin[1:])[0]
    if idx.size == 0:
        return None
    i = int(idx[-1])
    last = [float(g(grid[i + 1])[1][0])]

    def g1(p):
        # the scalar, warm-started energy-line Newton: ~40 calls per root
        pe = p - float(cmp.f(p, c))
        h, Bh, _ = cmp.h_and_B_scalar(pe, c.kap)
        Bs = sc.sig * Bh
        x = density_newton(p, Bs, sc.mass, sc.mom, sc.h0, sc.g0, sc.a3, last[0], call_cold,
                           sc.cold)
        last[0] = x
        cc, b = sc.line(p)
        return cc - b / x - sc.sig * x * p * h

    a, b = grid[i], grid[i + 1]
    f = g1
    if g1(b) * g1(a) > 0.0:
        # a wave so weak (up within ~1e-7 of u_y) that its residual at the bracket is
        # round-off: the scalar Newton and the vectorised scan differ in its sign there
        # (SciPy's bracket error reached the user); the scan's own residual brackets it
        def f(p):
            return float(g(p)[0][0])
    phi2 = float(brentq(f, a, b, xtol=1e-15, rtol=1e-15, maxiter=200))
    _, x, Bs = g(phi2)
    x, Bs = float(x[0]), float(Bs[0])
    cc, b = sc.line(phi2)
    Ps = (cc - b / x) * sc.pressure
    v2 = -math.sqrt(b) / x * D2
    B = Bs * sc.energy
    es = (sc.h0 - Bs - (cc - b / x) / x - 0.5 * b / (x * x)) * sc.energy
    return WaveState(D=D2, phi=phi2, phit=float(cmp.f(phi2, c)), rhos=x * s.rhos0, Ps=Ps,
                     P=phi2 * Ps, u=D2 + v2, T_bulk=float(s.temperature(x * s.rhos0, es)),
                     e=es + B)


#: Closest relative distance above the yield state's particle speed u_y at which a
#: two-wave end state is computed (closer, the plastic wave's jump is round-off).
YIELD_GAP = 1e-6


def two_wave_state(*, up: float, phi0: float = 0.81, material: Material | str = HMX
                   ) -> tuple[WaveState, WaveState]:
    """Precursor and plastic wave driven by a piston of speed up [m/s] in the two-wave
    regime (u_yield < up < up_min; 14.40 < up < 106.07 m/s for HMX at phi0 = 0.81).

    Returns (precursor, plastic): the precursor at D_min brings the bed to the yield
    state; the plastic wave, slower, brings it from there to the fully compacted state
    whose particle speed is up.  At up -> up_min the two waves merge into the single
    wave at D_min (a test checks the continuity).
    """
    material = resolve_material(material)
    up = check_speed("up", up)
    phi0 = check_phi0(phi0, material)
    pre = yield_state(phi0, material)
    upmin = single_wave_limit(phi0, material)
    if not (pre.u <= up <= upmin * (1.0 + 1e-12)):
        raise InputError(f"up = {up:.10g} m/s is outside the two-wave regime "
                         f"[{pre.u:.10g}, {upmin:.10g}) m/s for phi0 = {phi0}: below it "
                         "the bed does not yield (one elastic wave), above it one "
                         "compaction wave runs (end_state(up=...) takes either)")
    if up < pre.u * (1.0 + YIELD_GAP):
        raise InputError(
            f"up = {up:.10g} m/s is within {YIELD_GAP:g} of the yield state's particle "
            f"speed u_y = {pre.u:.10g} m/s (phi0 = {phi0}): the plastic wave's jump "
            "vanishes there (phi rises by less than 3e-8 above the yield state) and its "
            "structure is infinitely long (65 m at 14.42 m/s); give up <= u_y for the "
            f"elastic wave, or up >= {pre.u * (1.0 + YIELD_GAP):.10g} m/s")
    hi = pre.D * (1.0 - 1e-9)
    top = plastic_wave(hi, pre, material)
    if top is None:  # pragma: no cover - the limit always has its plastic wave
        raise NumericalError(f"no plastic wave at the single-wave limit for phi0 = {phi0}")
    if up >= top.u:
        # between the last plastic wave resolved (D a hair below D_min) and the limit
        # itself: the merged structure (both waves at D_min), continuous there
        return pre, top

    def res(D2):
        w = plastic_wave(D2, pre, material)
        return (w.u if w is not None else pre.u) - up

    lo = hi
    for _ in range(200):
        lo *= 0.95
        if res(lo) < 0.0:
            break
    else:  # pragma: no cover
        raise NumericalError(f"no plastic-wave speed bracket for up = {up} m/s")
    D2 = float(brentq(res, lo, hi, xtol=1e-10, rtol=1e-14))
    return pre, plastic_wave(D2, pre, material)


def _elastic_wave_speed(up: float, phi0: float, material: Material, dmin: float) -> float:
    """D of the single viscoelastic wave of piston speed up < up_yield [m/s]."""
    def up_elastic(D):
        roots = end_state_roots(D=D, phi0=phi0, material=material)
        return roots[0].up if roots and roots[0].branch == "elastic" else 0.0

    hi = dmin * (1 - 1e-12)
    lo = hi
    for _ in range(200):
        lo *= 0.9
        if up_elastic(lo) < up:
            break
    else:  # pragma: no cover - the elastic branch always reaches up -> 0
        raise NumericalError(f"no elastic wave speed bracket for up = {up} m/s")
    return float(brentq(lambda D: up_elastic(D) - up, lo, hi, xtol=1e-11, rtol=1e-14))


def _two_wave_end_state(up: float, phi0: float, material: Material) -> EndState:
    pre, pla = two_wave_state(up=up, phi0=phi0, material=material)
    # the states the two waves end at (the roots of the Rayleigh line from the ambient
    # bed at the plastic wave's speed belong to no wave of the structure)
    roots = tuple(RootState(phi=w.phi, phit=w.phit, rhos=w.rhos, Ps=w.Ps, P=w.P, up=w.u,
                            T_bulk=w.T_bulk, branch=b)
                  for w, b in ((pre, "elastic"), (pla, "plastic")))
    return EndState(D=pla.D, up=pla.u, phi0=phi0, phi=pla.phi, phit=pla.phit, rhos=pla.rhos,
                    Ps=pla.Ps, P=pla.P, T_bulk=pla.T_bulk, regime="two-wave", roots=roots,
                    D_min=pre.D, Csonic=material.solid.ambient_sound_speed(),
                    supersonic=False, precursor=pre, plastic=pla)


def end_state(*, D: float | None = None, up: float | None = None, phi0: float = 0.81,
              material: Material | str = HMX) -> EndState:
    """End state of a steady compaction wave given D or up.

    Parameters
    ----------
    D : float, optional
        Wave speed [m/s].
    up : float, optional
        Piston speed [m/s] (inverse solve for D).
    phi0 : float
        Initial solid volume fraction, fp < phi0 < 1 [-].
    material : Material

    Returns
    -------
    EndState
    """
    if (D is None) == (up is None):
        raise InputError("give exactly one of D (wave speed) [m/s] and up (piston speed) "
                         "[m/s]")
    material = resolve_material(material)
    phi0 = check_phi0(phi0, material)
    if up is not None:
        up = check_speed("up", up)
        pre = yield_state(phi0, material)
        upmin = single_wave_limit(phi0, material)
        if pre.u < up < upmin:
            return _snap_up(_two_wave_end_state(up, phi0, material), up)
        D = wave_speed(up=up, phi0=phi0, material=material)
    D = check_speed("D", D)
    roots = end_state_roots(D=D, phi0=phi0, material=material)
    dmin = minimum_wave_speed(phi0, material)
    if not roots:
        if D > dmin:
            raise InputError(
                f"no end state found for D = {D:g} m/s in a bed of phi0 = {phi0}: the "
                "Rayleigh line meets the solid's compression limit before any end state "
                f"(D is far above the steady range that starts at D_min = {dmin:.6g} "
                "m/s); use a smaller D, or give up (piston speed)")
        raise InputError(
            f"no steady compaction wave has speed D = {D:g} m/s in a bed of phi0 = {phi0}: "
            "the Rayleigh line meets no end state (the wave would be slower than the "
            f"bed's slowest elastic wave); use a larger D or give up (piston speed)")
    final = roots[-1]
    if up is not None and roots[0].branch == "elastic" and math.isclose(
            roots[0].up, up, rel_tol=1e-6):
        # a piston slower than the yield state's particle speed: the single steady
        # viscoelastic wave, which ends at the first (elastic) root
        final, regime = roots[0], "elastic"
    elif len(roots) > 1:
        regime = "two-wave"
    else:
        regime = "elastic" if final.branch == "elastic" else "single"
    cs = material.solid.ambient_sound_speed()
    warn_extrapolated(f"end state of D = {D:.6g} m/s", final.T_bulk, final.Ps)
    es = EndState(D=D, up=final.up, phi0=phi0, phi=final.phi, phit=final.phit,
                  rhos=final.rhos, Ps=final.Ps, P=final.P, T_bulk=final.T_bulk,
                  regime=regime, roots=roots, D_min=dmin, Csonic=cs, supersonic=D > cs)
    return es if up is None else _snap_up(es, up)


def _snap_up(es: EndState, up: float) -> EndState:
    """The state for a requested piston speed reports that speed: the inverse solve
    meets it to ~1e-13 relative (60 m/s came back as 59.999999999995225), and the state
    is the root's; a miss beyond 1e-9 is left visible."""
    if math.isclose(es.up, up, rel_tol=1e-9):
        return dataclasses.replace(es, up=float(up))
    return es
