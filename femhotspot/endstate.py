"""End states, the inverse piston problem, Hugoniot loci and the shock jump.

Thesis Sections 4.2 and 4.3.1; MODEL.md sections 4 and 5.

The three conservation laws integrate to algebraic constants across a steady wave
(state ahead: phi = phit = phi0, rhos* = 1, v* = -1, Ps = 0, e = 0):

    rhos* phi v* = -phi0
    Ps* = phi0/phi - phi0^2 / (rhos* phi^2)                  (Rayleigh line)
    es* + B* + Ps*/rhos* + v*^2/2 = 1/2                      (energy)

For given (phi, phit) the Rayleigh line and the energy line, closed by the Hayes
EOS, leave one scalar equation F(rhos*) = 0 for the solid density.  F is U-shaped in
rhos*: its minimum is the sonic point (relative flow speed = solid sound speed), its
larger root is the subsonic branch and its smaller root the supersonic one.  Every
state in the wave (the ambient state of a subsonic wave, the post-shock state of a
supersonic one and all states behind it) lies on the subsonic branch, so
:func:`solve_density` always returns the larger root, by Newton from the right (F is
convex there) with a bisection safeguard.  For phi = phi0, B = 0 and D > Csonic that
larger root is exactly the shock jump (the smaller one, rhos* = 1, is the state ahead).

End states add Ps = beta and phit = f(phi) (phit = phi0 while f(phi) <= phi0: the
bed has not yielded).  With g(phi) = Ps* - beta* along that locus the end states are
the roots of g on (phi0, phi_max).  Near the yield point phi_y = fp + (phi0-fp)/cf,
g has a corner and, just below the minimum single-wave speed, two roots ~1e-4 apart
on either side of it; :func:`end_state_roots` scans with geometric spacing toward
phi_y so that it does not miss them.  The minimum single-wave speed D_min is the D at
which the Rayleigh line passes through the yield point, g(phi_y; D) = 0 (748.17 m/s
for phi0 = 0.81): below it the structure from the head stalls at the elastic root (a
viscoelastic precursor followed by a slower viscoplastic wave, "two-wave").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from . import compaction as cmp
from . import eos
from .errors import InputError, NumericalError
from .params import HMX, Material
from .scaling import WaveScales

__all__ = [
    "RootState",
    "EndState",
    "ShockState",
    "Hugoniot",
    "solve_density",
    "end_state",
    "end_state_roots",
    "minimum_wave_speed",
    "piston_speed",
    "wave_speed",
    "shock_jump",
    "hugoniot",
    "check_phi0",
    "check_speed",
]


# --------------------------------------------------------------------------- checks
def check_phi0(phi0: float, material: Material) -> float:
    """Validate the initial solid volume fraction; return it as float."""
    c = material.compaction
    if isinstance(phi0, bool) or not isinstance(phi0, (int, float, np.floating)) \
            or not math.isfinite(phi0):
        raise InputError(f"phi0 must be a finite number in ({c.fp}, 1), got {phi0!r}")
    phi0 = float(phi0)
    if not (c.fp < phi0 < 1.0):
        raise InputError(
            f"phi0 = {phi0} is outside ({c.fp:g}, 1): the initial solid volume fraction "
            f"must exceed the free-pour fraction fp = {c.fp:g} and be below 1")
    limit = c.fp + c.cf * c.kap / (1.0 - c.cf)
    if phi0 >= min(limit, c.fp + c.cf * (1.0 - c.fp)):
        raise InputError(
            f"phi0 = {phi0} is too dense for this material: above "
            f"{min(limit, c.fp + c.cf * (1 - c.fp)):.5f} the bed reaches the elastic limit "
            f"phie = kap = {c.kap:g} before its yield point; use a smaller phi0")
    return phi0


def check_speed(name: str, value: float) -> float:
    """Validate a speed [m/s]: finite and > 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
            or not math.isfinite(value) or value <= 0:
        raise InputError(f"{name} must be a finite speed > 0 [m/s], got {value!r}")
    return float(value)


# ------------------------------------------------------------------ density solve
def _F(x, c, b, Bs, sc: WaveScales):
    """Energy-line residual F(rhos*) and dF/drhos* (nondimensional), vectorised."""
    n = sc.N
    xn1 = x ** (n - 1.0)
    ix = 1.0 / x
    Ts = 0.5 - Bs - c * ix + 0.5 * b * ix * ix + sc.a3 * (1.0 - ix) - sc.a4 * (
        xn1 - (n - 1.0) * (1.0 - ix) - 1.0)
    F = sc.g0 * Ts + (sc.ak / n) * (xn1 * x - 1.0) - c + b * ix
    dTs = (c + sc.a3) * ix * ix - b * ix ** 3 - sc.a4 * (n - 1.0) * (xn1 * ix - ix * ix)
    dF = sc.g0 * dTs + sc.ak * xn1 - b * ix * ix
    return F, dF, Ts


def solve_density(phi: ArrayLike, Bstar: ArrayLike, sc: WaveScales,
                  x0: ArrayLike | None = None, tol: float = 1e-14) -> np.ndarray:
    """Solid density ratio rhos* on the subsonic branch of the energy line.

    Parameters
    ----------
    phi : array_like
        Solid volume fraction [-].
    Bstar : array_like
        Compaction potential energy B / D^2 [-].
    sc : WaveScales
    x0 : array_like, optional
        Starting guess(es) to the right of the root; default: found by doubling.
    tol : float
        Relative step tolerance of the Newton iteration.

    Returns
    -------
    numpy.ndarray
        rhos* (NaN where no subsonic state exists: the flow would be choked).
    """
    phi, Bs = np.broadcast_arrays(np.asarray(phi, float), np.asarray(Bstar, float))
    c = sc.phi0 / phi
    b = c * c
    x = np.full(phi.shape, 1.5) if x0 is None else np.broadcast_to(
        np.asarray(x0, float), phi.shape).copy()
    F, dF, _ = _F(x, c, b, Bs, sc)
    for _ in range(200):
        bad = (F <= 0) | (dF <= 0)
        if not bad.any():
            break
        x = np.where(bad, x * 1.25, x)
        F, dF, _ = _F(x, c, b, Bs, sc)
    hi = x.copy()
    lo = np.zeros_like(x)
    ok = np.ones(x.shape, bool)
    for _ in range(100):
        step = F / dF
        done = np.abs(step) <= tol * x
        if done.all():
            break
        xn = x - step
        # Newton from the right of a convex branch never leaves (lo, hi); if it would,
        # bisect instead.
        outside = (xn <= lo) | (xn > hi) | ~np.isfinite(xn)
        xn = np.where(outside, 0.5 * (lo + hi), xn)
        x = np.where(done, x, xn)
        F, dF, _ = _F(x, c, b, Bs, sc)
        hi = np.where(F > 0, np.minimum(hi, x), hi)
        lo = np.where(F < 0, np.maximum(lo, x), lo)
    ok &= dF > 0
    # Left of the sonic point the larger root does not exist (min F > 0).
    ok &= np.abs(F) <= 1e-10 * (1.0 + np.abs(sc.ak) * x ** sc.N)
    return np.where(ok, x, np.nan)


def density_scalar(phi: float, Bs: float, sc: WaveScales, x: float) -> float:
    """Scalar, warm-started version of :func:`solve_density` for ODE right-hand sides.

    ``x`` is the previous root; returns NaN when the subsonic root is lost.
    """
    c = sc.phi0 / phi
    b = c * c
    n, g0, a3, a4, ak = sc.N, sc.g0, sc.a3, sc.a4, sc.ak
    hi = math.inf
    lo = 0.0
    for _ in range(60):
        xn1 = x ** (n - 1.0)
        ix = 1.0 / x
        Ts = 0.5 - Bs - c * ix + 0.5 * b * ix * ix + a3 * (1.0 - ix) - a4 * (
            xn1 - (n - 1.0) * (1.0 - ix) - 1.0)
        F = g0 * Ts + (ak / n) * (xn1 * x - 1.0) - c + b * ix
        dF = g0 * ((c + a3) * ix * ix - b * ix ** 3 - a4 * (n - 1.0) * (xn1 * ix - ix * ix)) \
            + ak * xn1 - b * ix * ix
        if F > 0:
            hi = min(hi, x)
        elif F < 0:
            lo = max(lo, x)
        if dF <= 0:
            if F < 0:  # left of the sonic point: move right
                xn = 2.0 * x if hi == math.inf else 0.5 * (x + hi)
            else:
                return math.nan
        else:
            xn = x - F / dF
            if abs(xn - x) <= 1e-15 * x:
                return xn
            if not (lo < xn <= hi):
                xn = 0.5 * (lo + hi) if hi < math.inf else 2.0 * x
        x = xn
    return x if abs(F) < 1e-12 else math.nan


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

    The headline attributes are those of the fully compacted (largest-phi, plastic)
    root.  In the ``"two-wave"`` regime a single steady wave does not exist: the
    structure from the head stalls at the elastic root ``roots[0]``.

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
        ``"single"`` or ``"two-wave"``.
    roots : tuple of RootState
        Every end-state root, by increasing phi.
    D_min : float
        Minimum wave speed of a single steady wave for this phi0 [m/s].
    Csonic : float
        Ambient solid sound speed [m/s].
    supersonic : bool
        D > Csonic: a shock heads the wave.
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

    def as_dict(self) -> dict:
        """JSON-ready dict of the headline numbers and the roots."""
        out = {k: getattr(self, k) for k in (
            "D", "up", "phi0", "phi", "phit", "rhos", "Ps", "P", "T_bulk", "regime",
            "D_min", "Csonic", "supersonic")}
        out["roots"] = [r.__dict__.copy() for r in self.roots]
        return out


def _endstate_g(phi: np.ndarray, sc: WaveScales, material: Material):
    """g(phi) = Ps* - beta* on the end-state locus, with rhos* and phit."""
    c = material.compaction
    phit = np.maximum(sc.phi0, cmp.f(phi, c))
    pe = phi - phit
    Bs = cmp.h_integral(pe, c.kap) * sc.sig
    x = solve_density(phi, Bs, sc)
    Ps = sc.phi0 / phi - sc.phi0 ** 2 / (x * phi ** 2)
    beta = sc.sig * x * phi * cmp.h(pe, c.kap)
    return Ps - beta, x, phit


def _root_state(phi: float, sc: WaveScales, material: Material) -> RootState:
    g, x, phit = _endstate_g(np.array([phi]), sc, material)
    x, phit = float(x[0]), float(phit[0])
    Ps = sc.phi0 / phi - sc.phi0 ** 2 / (x * phi ** 2)
    v = -sc.phi0 / (x * phi)
    pe = phi - phit
    Bs = sc.sig * float(cmp.h_integral(pe, material.compaction.kap))
    Ts = 0.5 - Bs - Ps / x - 0.5 * v * v + sc.a3 * (1 - 1 / x) - sc.a4 * (
        x ** (sc.N - 1) - (sc.N - 1) * (1 - 1 / x) - 1)
    return RootState(
        phi=phi, phit=phit, rhos=x * sc.rhos0, Ps=Ps * sc.pressure, P=phi * Ps * sc.pressure,
        up=sc.D * (1.0 + v), T_bulk=float(sc.temperature(Ts)),
        branch="elastic" if phit <= sc.phi0 else "plastic")


def _scan_grid(phi0: float, phiy: float, phimax: float) -> np.ndarray:
    """Abscissae dense near phi0, on both sides of phi_y, and near phi_max."""
    d = np.geomspace(1e-13, 1.0, 400)
    el = phiy - (phiy - phi0) * d[::-1]
    pl = phiy + (phimax - phiy) * d
    top = phimax - (phimax - phiy) * d
    lin = np.linspace(phi0, phimax, 2001)[1:-1]
    grid = np.unique(np.concatenate([phi0 + (phiy - phi0) * d, el, [phiy], pl, top, lin]))
    return grid[(grid > phi0) & (grid < phimax)]


def end_state_roots(D: float, phi0: float = 0.81,
                    material: Material = HMX) -> tuple[RootState, ...]:
    """Every end-state root for wave speed D [m/s], by increasing phi."""
    D = check_speed("D", D)
    phi0 = check_phi0(phi0, material)
    c = material.compaction
    sc = WaveScales.of(D, phi0, material)
    phiy = cmp.yield_fraction(phi0, c)
    phimax = min(cmp.max_fraction(c), 1.0) * (1 - 1e-12)
    grid = _scan_grid(phi0, phiy, phimax)
    g, _, _ = _endstate_g(grid, sc, material)
    fin = np.isfinite(g)
    grid, g = grid[fin], g[fin]
    roots = []
    idx = np.nonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0)[0]

    def gs(p):
        return float(_endstate_g(np.array([p]), sc, material)[0][0])

    for i in idx:
        r = brentq(gs, grid[i], grid[i + 1], xtol=1e-15, rtol=1e-15, maxiter=200)
        roots.append(_root_state(r, sc, material))
    return tuple(roots)


def _yield_residual(D: float, phi0: float, material: Material) -> float:
    sc = WaveScales.of(D, phi0, material)
    phiy = cmp.yield_fraction(phi0, material.compaction)
    g, _, _ = _endstate_g(np.array([phiy]), sc, material)
    return float(g[0])


def minimum_wave_speed(phi0: float = 0.81, material: Material = HMX) -> float:
    """Minimum speed of a single steady compaction wave, D_min [m/s].

    The D at which the Rayleigh line passes through the yield point (748.17 m/s for
    HMX at phi0 = 0.81).
    """
    phi0 = check_phi0(phi0, material)
    cs = eos.ambient_sound_speed(material.solid)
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


def _final_root(D: float, phi0: float, material: Material) -> RootState:
    roots = end_state_roots(D, phi0, material)
    if not roots:
        raise NumericalError(f"no end state found for D = {D} m/s, phi0 = {phi0}")
    return roots[-1]


def piston_speed(D: float, phi0: float = 0.81, material: Material = HMX) -> float:
    """Piston speed up [m/s] of the fully compacted end state at wave speed D [m/s]."""
    return _final_root(D, phi0, material).up


def wave_speed(up: float, phi0: float = 0.81, material: Material = HMX) -> float:
    """Wave speed D [m/s] of a single steady wave driven at piston speed up [m/s].

    Raises
    ------
    InputError
        If up is below the single-wave limit (two-wave regime).
    """
    up = check_speed("up", up)
    phi0 = check_phi0(phi0, material)
    dmin = minimum_wave_speed(phi0, material)
    upmin = piston_speed(dmin * (1 + 1e-12), phi0, material)
    if up < upmin:
        raise InputError(
            f"up = {up:g} m/s is below the single-wave limit up_min = {upmin:.3f} m/s "
            f"(D_min = {dmin:.3f} m/s) for phi0 = {phi0}: such a piston drives an unsteady "
            "two-wave structure (an elastic precursor and a slower plastic wave), which "
            f"this steady-wave model does not describe; use up >= {upmin:.3f} m/s, or a "
            "different phi0")
    hi = max(2.0 * dmin, 4.0 * up)
    while piston_speed(hi, phi0, material) < up:
        hi *= 2.0

    def res(D):
        return piston_speed(D, phi0, material) - up

    return float(brentq(res, dmin * (1 + 1e-12), hi, xtol=1e-11, rtol=1e-14))


def end_state(D: float | None = None, up: float | None = None, phi0: float = 0.81,
              material: Material = HMX) -> EndState:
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
    phi0 = check_phi0(phi0, material)
    if up is not None:
        D = wave_speed(up, phi0, material)
    D = check_speed("D", D)
    roots = end_state_roots(D, phi0, material)
    if not roots:
        raise NumericalError(f"no end state found for D = {D} m/s, phi0 = {phi0}")
    dmin = minimum_wave_speed(phi0, material)
    final = roots[-1]
    regime = "single" if len(roots) == 1 else "two-wave"
    cs = eos.ambient_sound_speed(material.solid)
    return EndState(D=D, up=final.up, phi0=phi0, phi=final.phi, phit=final.phit,
                    rhos=final.rhos, Ps=final.Ps, P=final.P, T_bulk=final.T_bulk,
                    regime=regime, roots=roots, D_min=dmin, Csonic=cs,
                    supersonic=D > cs)


# ---------------------------------------------------------------------- shock
@dataclass(frozen=True)
class ShockState:
    """State just behind the shock that heads a supersonic wave (SI).

    Attributes
    ----------
    D : float
        Shock (wave) speed [m/s].
    rhos : float
        Post-shock solid density [kg/m3].
    Ps : float
        Post-shock solid pressure [Pa].
    T : float
        Post-shock temperature [K].
    es : float
        Post-shock specific energy [J/kg].
    u : float
        Post-shock particle velocity in the lab frame [m/s].
    v : float
        Post-shock velocity in the wave frame, u - D [m/s].
    """

    D: float
    rhos: float
    Ps: float
    T: float
    es: float
    u: float
    v: float


def shock_jump(D: float, phi0: float = 0.81, material: Material = HMX) -> ShockState:
    """Rankine-Hugoniot jump of the pure solid at frozen phi = phit = phi0 (eqs. 4.37-4.39).

    For D <= Csonic there is no shock and the ambient state is returned.
    """
    D = check_speed("D", D)
    if not (0 < phi0 <= 1):
        raise InputError(f"phi0 must be in (0, 1], got {phi0!r}")
    sc = WaveScales.of(D, phi0, material)
    cs = eos.ambient_sound_speed(material.solid)
    s = material.solid
    if D <= cs:
        return ShockState(D=D, rhos=s.rhos0, Ps=0.0, T=s.Ts0, es=0.0, u=0.0, v=-D)
    x = float(solve_density(np.array([phi0]), np.array([0.0]), sc, x0=np.array([1.5]))[0])
    if not np.isfinite(x) or x <= 1.0:
        raise NumericalError(f"shock jump failed for D = {D} m/s")
    v = -1.0 / x
    Ps = 1.0 - 1.0 / x
    es = 0.5 - Ps / x - 0.5 * v * v
    rhos = x * s.rhos0
    T = float(eos.temperature(rhos, es * sc.energy, s))
    return ShockState(D=D, rhos=rhos, Ps=Ps * sc.pressure, T=T, es=es * sc.energy,
                      u=D * (1.0 + v), v=D * v)


# -------------------------------------------------------------------- Hugoniot
@dataclass(frozen=True)
class Hugoniot:
    """Hugoniot loci of end states (Figure 4.4), SI units.

    Attributes
    ----------
    phi0 : float
        Initial solid volume fraction [-].
    D, up : numpy.ndarray
        Wave and piston speeds of the granular end states [m/s].
    phi, phit, rhos, Ps, P, V, T_bulk : numpy.ndarray
        End-state fractions [-], solid density [kg/m3], solid and granular pressure
        [Pa], granular specific volume 1/(phi rhos) [m3/kg], temperature [K].
    solid_D, solid_up, solid_P, solid_V : numpy.ndarray
        Hugoniot of the pure solid (shock jumps, D > Csonic) [m/s, m/s, Pa, m3/kg].
    D_min : float
        Minimum single-wave speed [m/s].
    """

    phi0: float
    D: np.ndarray
    up: np.ndarray
    phi: np.ndarray
    phit: np.ndarray
    rhos: np.ndarray
    Ps: np.ndarray
    P: np.ndarray
    V: np.ndarray
    T_bulk: np.ndarray
    solid_D: np.ndarray
    solid_up: np.ndarray
    solid_P: np.ndarray
    solid_V: np.ndarray
    D_min: float


def hugoniot(phi0: float = 0.81, material: Material = HMX, D: ArrayLike | None = None,
             D_max: float = 5000.0, n: int = 60) -> Hugoniot:
    """Trace the Hugoniot loci in the P-V and D-up planes by sweeping D.

    Parameters
    ----------
    phi0 : float
        Initial solid volume fraction [-].
    material : Material
    D : array_like, optional
        Wave speeds [m/s]; default ``n`` speeds from D_min to ``D_max``.
    D_max : float
        Largest wave speed of the default sweep [m/s].
    n : int
        Number of speeds of the default sweep.
    """
    phi0 = check_phi0(phi0, material)
    dmin = minimum_wave_speed(phi0, material)
    if D is None:
        Ds = dmin + (D_max - dmin) * np.linspace(0.0, 1.0, n) ** 2
        Ds[0] = dmin * (1 + 1e-9)
    else:
        Ds = np.asarray(D, dtype=float)
        for d in Ds:
            check_speed("D", d)
    rows = [_final_root(float(d), phi0, material) for d in Ds]
    s = material.solid
    cs = eos.ambient_sound_speed(s)
    sD = np.linspace(cs * (1 + 1e-6), max(D_max, 1.2 * cs), n)
    sh = [shock_jump(float(d), 1.0, material) for d in sD]
    return Hugoniot(
        phi0=phi0, D=Ds, up=np.array([r.up for r in rows]),
        phi=np.array([r.phi for r in rows]), phit=np.array([r.phit for r in rows]),
        rhos=np.array([r.rhos for r in rows]), Ps=np.array([r.Ps for r in rows]),
        P=np.array([r.P for r in rows]),
        V=np.array([1.0 / (r.phi * r.rhos) for r in rows]),
        T_bulk=np.array([r.T_bulk for r in rows]),
        solid_D=sD, solid_up=np.array([x.u for x in sh]), solid_P=np.array([x.Ps for x in sh]),
        solid_V=np.array([1.0 / x.rhos for x in sh]), D_min=dmin)
