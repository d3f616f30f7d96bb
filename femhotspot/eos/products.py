"""Fluid equations of state, for the detonation products and the gas in the pores, and
the Chapman-Jouguet state they give a bed (the first rung of the gas phase).

Every fluid here is of Mie-Grueneisen form in the specific internal energy e,

    P(rho, e) = P_r(rho) + G rho (e - e_r(rho)),        G constant,

with a reference curve (P_r, e_r) and a Grueneisen coefficient G, so that its Hugoniot
from any state has a closed form (:meth:`FluidEOS.hugoniot_pressure`) and its sound
speed is c^2 = dP/drho|_e + (P / rho^2) dP/de|_rho.  Energies are measured from the
ambient solid explosive, the origin of the solid EOS, so that the products set free
their heat of detonation through the reference curve: a cell that reacts at fixed
(rho, e) rises to the products' pressure at that (rho, e).

* :class:`JWLProducts`, Jones-Wilkins-Lee,

      P = A (1 - G / (R1 v)) exp(-R1 v) + B (1 - G / (R2 v)) exp(-R2 v) + G rho (e + E_det),

  v = rho_ref / rho, G = omega.  Shipped: :data:`HMX_JWL`, HMX at rho_ref = 1901.2 kg/m3
  from Souers and Haselman, *Detonation equation of state at LLNL, 1993*, UCRL-ID-116113,
  p. 5-19, as LANL EOSlib carries it (``DATA/JWL.data``, ``EOS:JWL=HMX3500``): A =
  858.0805 GPa, B = 7.546531 GPa, R1 = 4.306, R2 = 0.80, omega = 0.3, E_det = 11.0 GPa
  times V0 = 0.525976 cm3/g (5.786 MJ/kg).  EOSlib measures e from its own origin, in which
  the reactant at (V0, P0) has e0 = 0.174655 MJ/kg and the offset is E_det - e0; measured
  from the reactant itself, as here, the offset is E_det.  A JWL is fitted to the
  expansion of products from the CJ state of the full-density explosive (cylinder tests),
  so at the CJ states of porous beds (65-81 % TMD) it is used outside its fit.
* :class:`StiffenedGas`, P = (gamma - 1) rho (e + q) - gamma P_inf (an ideal gas with
  P_inf = 0; q a heat of formation), the form of published two-phase decks for either
  phase.

:func:`chapman_jouguet` finds the CJ detonation of a fluid from an initial state (the
bed's density, e = 0, P0): the point of its Hugoniot where the Rayleigh line is tangent,
i.e. the products move sonically, D - u = c.  It is found twice, by two independent
routes that must agree: the sonic condition solved for the density (Brent's method on a
bracket from a scan), and the minimum of the Rayleigh-line speed D over the Hugoniot
(bounded scalar minimisation, which needs no sound speed).  For a polytropic gas with
P0 = 0 it has the closed form D^2 = 2 (gamma^2 - 1) q, P = rho0 D^2 / (gamma + 1)
(tests/test_products.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._jit import jitable
from ..errors import InputError, NumericalError

__all__ = ["FluidEOS", "JWLProducts", "StiffenedGas", "HMX_JWL", "CJState",
           "chapman_jouguet", "mg_pressure", "mg_sound2", "jwl_reference", "jwl_isentrope",
           "stiffened_isentrope", "JWL_KIND", "STIFFENED_KIND"]

#: The kinds of fluid of :meth:`JWLProducts.kernel_params` and
#: :meth:`StiffenedGas.kernel_params` (their first entry): what a compiled step
#: (femhotspot.transient) dispatches on.
JWL_KIND, STIFFENED_KIND = 0.0, 1.0


@jitable
def mg_pressure(pr, er, G, rho, e):
    """P = P_r + G rho (e - e_r) [Pa] of a Mie-Grueneisen fluid at (rho [kg/m3], e [J/kg])
    from its reference curve (P_r [Pa], e_r [J/kg]) and G [-]."""
    return pr + G * rho * (e - er)


@jitable
def mg_sound2(pr, dpr, er, der, G, rho, e):
    """The squared isentropic sound speed c^2 = dP/drho|_e + P dP/de|_rho / rho^2
    [m2/s2] of a Mie-Grueneisen fluid from its reference curve and slopes
    (:meth:`FluidEOS.reference`)."""
    P = pr + G * rho * (e - er)
    return dpr + G * (e - er) - G * rho * der + P * G / rho


@jitable
def jwl_pr(A, B, R1, R2, w, v, e1, e2):
    """P_r [Pa] of a JWL fluid at v = rho_ref / rho, e1 = exp(-R1 v), e2 = exp(-R2 v)."""
    return A * (1.0 - w / (R1 * v)) * e1 + B * (1.0 - w / (R2 * v)) * e2


@jitable
def jwl_reference(A, B, R1, R2, w, rho_ref, rho):
    """(P_r [Pa], dP_r/drho [m2/s2]) of a JWL fluid at rho [kg/m3] (its e_r is the
    constant -E_det)."""
    v = rho_ref / rho
    e1, e2 = np.exp(-R1 * v), np.exp(-R2 * v)
    pr = jwl_pr(A, B, R1, R2, w, v, e1, e2)
    dpr_dv = (A * e1 * (w / (R1 * v * v) - R1 + w / v)
              + B * e2 * (w / (R2 * v * v) - R2 + w / v))
    return pr, dpr_dv * (-v / rho)


@jitable
def jwl_isentrope(A, B, R1, R2, w, rho_ref, E_det, rho0, e0, rho):
    """The energy [J/kg] at rho [kg/m3] on the JWL isentrope through (rho0, e0): every
    JWL isentrope is P = A exp(-R1 V) + B exp(-R2 V) + C V^-(omega + 1), V = rho_ref /
    rho, with e = -E_det + (A/R1 exp(-R1 V) + B/R2 exp(-R2 V) + C V^-omega / omega) /
    rho_ref."""
    V0 = rho_ref / rho0
    V = rho_ref / rho
    ab0 = A / R1 * np.exp(-R1 * V0) + B / R2 * np.exp(-R2 * V0)
    ab = A / R1 * np.exp(-R1 * V) + B / R2 * np.exp(-R2 * V)
    C = w * (rho_ref * (e0 + E_det) - ab0) * V0 ** w
    return -E_det + (ab + C * V ** (-w) / w) / rho_ref


@jitable
def stiffened_isentrope(g, P_inf, q, rho0, e0, rho):
    """The energy [J/kg] at rho [kg/m3] on the stiffened gas's isentrope through
    (rho0, e0): (P + P_inf) rho^-gamma is constant on it."""
    P0 = mg_pressure(0.0 - g * P_inf, 0.0 - q, g - 1.0, rho0, e0)
    P = (P0 + P_inf) * (rho / rho0) ** g - P_inf
    return (P + g * P_inf) / ((g - 1.0) * rho) - q


class FluidEOS:
    """A Mie-Grueneisen fluid in energy form (module docstring).  Subclasses give
    ``G`` and :meth:`reference` (P_r, dP_r/drho, e_r, de_r/drho at rho)."""

    G: float

    def reference(self, rho: np.ndarray) -> tuple[np.ndarray, ...]:
        """(P_r [Pa], dP_r/drho [m2/s2], e_r [J/kg], de_r/drho [J m3/kg2]) at rho."""
        raise NotImplementedError

    def pressure(self, rho: ArrayLike, e: ArrayLike) -> np.ndarray:
        """P(rho [kg/m3], e [J/kg]) [Pa]."""
        r = np.asarray(rho, float)
        pr, _, er, _ = self.reference(r)
        return mg_pressure(pr, er, self.G, r, np.asarray(e, float))

    def energy(self, rho: ArrayLike, P: ArrayLike) -> np.ndarray:
        """e(rho [kg/m3], P [Pa]) [J/kg], the inverse of :meth:`pressure`."""
        r = np.asarray(rho, float)
        pr, _, er, _ = self.reference(r)
        return er + (np.asarray(P, float) - pr) / (self.G * r)

    def sound_speed(self, rho: ArrayLike, e: ArrayLike) -> np.ndarray:
        """Isentropic sound speed sqrt(dP/drho|_e + P dP/de|_rho / rho^2) [m/s]; NaN
        where the fluid is not stable (c^2 <= 0)."""
        r = np.asarray(rho, float)
        e = np.asarray(e, float)
        c2 = mg_sound2(*self.reference(r), self.G, r, e)
        return np.sqrt(np.where(c2 > 0.0, c2, np.nan))

    def isentrope(self, rho0: ArrayLike, e0: ArrayLike, rho: ArrayLike) -> np.ndarray:
        """The energy [J/kg] at density rho [kg/m3] on the isentrope through (rho0 [kg/m3],
        e0 [J/kg]) (de = -P d(1/rho) exactly).  Closed form for the shipped fluids; a
        subclass without one raises NotImplementedError (the gas phase then takes the
        trapezoidal rule)."""
        raise NotImplementedError

    def max_compression(self, rho0: float) -> float:
        """The density its Hugoniot from rho0 tends to at infinite pressure,
        rho0 (G + 2) / G [kg/m3]."""
        return rho0 * (self.G + 2.0) / self.G

    def hugoniot_pressure(self, rho: ArrayLike, rho0: float, e0: float = 0.0,
                          P0: float = 0.0) -> np.ndarray:
        """P on the Hugoniot from (rho0, e0, P0) at density rho [Pa]: the energy jump
        e - e0 = (P + P0) (1/rho0 - 1/rho) / 2 with e from :meth:`energy`, solved for P
        (linear in P for a Mie-Grueneisen fluid)."""
        r = np.asarray(rho, float)
        pr, _, er, _ = self.reference(r)
        dv = 1.0 / rho0 - 1.0 / r
        return (e0 - er + pr / (self.G * r) + 0.5 * P0 * dv) / (1.0 / (self.G * r) - 0.5 * dv)


@dataclass(frozen=True)
class JWLProducts(FluidEOS):
    """Jones-Wilkins-Lee detonation products (module docstring), SI units.

    Parameters
    ----------
    A, B : float
        [Pa] (A > B > 0 for products).
    R1, R2 : float
        [-] (R1 > R2 > 0).
    omega : float
        Grueneisen coefficient [-] (> 0).
    rho_ref : float
        The density the fit refers to (v = rho_ref / rho) [kg/m3].
    E_det : float
        Energy offset: the products' energy at infinite expansion lies E_det below
        the reactant's [J/kg].
    name, source : str
        Label and where the numbers come from.
    """

    A: float
    B: float
    R1: float
    R2: float
    omega: float
    rho_ref: float
    E_det: float
    name: str = "jwl"
    source: str = ""

    def __post_init__(self) -> None:
        for f, lo in (("A", 0.0), ("B", 0.0), ("R1", 0.0), ("R2", 0.0), ("omega", 0.0),
                      ("rho_ref", 0.0)):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > lo):
                raise InputError(f"JWLProducts.{f} = {v!r} must be a finite number > {lo:g}")
        if not self.R1 > self.R2:
            raise InputError(f"JWLProducts: R1 = {self.R1:g} must exceed R2 = {self.R2:g} "
                             "(the fast and the slow exponential)")
        if not (isinstance(self.E_det, (int, float)) and math.isfinite(self.E_det)):
            raise InputError(f"JWLProducts.E_det = {self.E_det!r} must be a finite number "
                             "[J/kg]")

    @property
    def G(self) -> float:
        return float(self.omega)

    def kernel_params(self) -> tuple[float, ...]:
        """The constants a compiled step takes: (:data:`JWL_KIND`, A, B, R1, R2, omega,
        rho_ref, E_det, 0, 0, 0), the last three a stiffened gas's places."""
        return (JWL_KIND, float(self.A), float(self.B), float(self.R1), float(self.R2),
                float(self.omega), float(self.rho_ref), float(self.E_det), 0.0, 0.0, 0.0)

    def pressure(self, rho: ArrayLike, e: ArrayLike) -> np.ndarray:
        # the reference curve's pressure alone (its slope, which reference() also
        # gives, is not needed here): the same bits at half the cost
        r = np.asarray(rho, float)
        v = self.rho_ref / r
        pr = jwl_pr(self.A, self.B, self.R1, self.R2, self.omega, v,
                    np.exp(-self.R1 * v), np.exp(-self.R2 * v))
        return mg_pressure(pr, -self.E_det, self.G, r, np.asarray(e, float))

    def reference(self, rho):
        r = np.asarray(rho, float)
        pr, dpr = jwl_reference(self.A, self.B, self.R1, self.R2, self.omega, self.rho_ref, r)
        er = np.full(np.shape(r), -self.E_det)
        return pr, dpr, er, np.zeros(np.shape(r))

    def isentrope(self, rho0, e0, rho):
        return jwl_isentrope(self.A, self.B, self.R1, self.R2, self.omega, self.rho_ref,
                             self.E_det, np.asarray(rho0, float), np.asarray(e0, float),
                             np.asarray(rho, float))


@dataclass(frozen=True)
class StiffenedGas(FluidEOS):
    """P = (gamma - 1) rho (e + q) - gamma P_inf (module docstring), SI units.

    Parameters
    ----------
    gamma : float
        Ratio of specific heats [-] (> 1).
    P_inf : float
        Stiffening pressure [Pa] (>= 0; 0 is an ideal gas).
    q : float
        Energy offset (the heat it sets free) [J/kg].
    """

    gamma: float
    P_inf: float = 0.0
    q: float = 0.0
    name: str = "stiffened gas"
    source: str = ""

    def __post_init__(self) -> None:
        if not (isinstance(self.gamma, (int, float)) and self.gamma > 1.0
                and math.isfinite(self.gamma)):
            raise InputError(f"StiffenedGas.gamma = {self.gamma!r} must be a finite number "
                             "> 1")
        for f in ("P_inf", "q"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InputError(f"StiffenedGas.{f} = {v!r} must be a finite number")
        if self.P_inf < 0.0:
            raise InputError(f"StiffenedGas.P_inf = {self.P_inf!r} must be >= 0 [Pa]")

    @property
    def G(self) -> float:
        return float(self.gamma - 1.0)

    def kernel_params(self) -> tuple[float, ...]:
        """The constants a compiled step takes: (:data:`STIFFENED_KIND`, 0, 0, 1, 1,
        gamma - 1, 1, 0, gamma, P_inf, q), the JWL's places unused."""
        return (STIFFENED_KIND, 0.0, 0.0, 1.0, 1.0, self.G, 1.0, 0.0, float(self.gamma),
                float(self.P_inf), float(self.q))

    def reference(self, rho):
        r = np.asarray(rho, float)
        z = np.zeros(np.shape(r))
        return z - self.gamma * self.P_inf, z, z - self.q, z

    def isentrope(self, rho0, e0, rho):
        return stiffened_isentrope(float(self.gamma), float(self.P_inf), float(self.q),
                                   np.asarray(rho0, float), np.asarray(e0, float),
                                   np.asarray(rho, float))


_SOUERS = ("Souers and Haselman, Detonation equation of state at LLNL, 1993 (UCRL-ID-116113), "
           "p. 5-19, as LANL EOSlib DATA/JWL.data EOS:JWL=HMX3500 carries it")

#: HMX detonation products (module docstring).
HMX_JWL = JWLProducts(A=858.0805e9, B=7.546531e9, R1=4.306, R2=0.80, omega=0.3,
                      rho_ref=1.0 / 0.525976e-3, E_det=11.0e9 * 0.525976e-3, name="HMX",
                      source=_SOUERS)


@dataclass(frozen=True)
class CJState:
    """The Chapman-Jouguet detonation of a fluid from an initial state.

    Attributes
    ----------
    D : float
        Detonation speed [m/s].
    P, rho, e, u, c : float
        The CJ state: pressure [Pa], density [kg/m3], specific energy [J/kg], particle
        speed [m/s] and sound speed [m/s] (u + c = D).
    rho0, e0, P0 : float
        The initial state.
    D_min : float
        D found the other way, as the least Rayleigh-line speed on the Hugoniot [m/s]
        (agrees with D to ~1e-10).
    """

    D: float
    P: float
    rho: float
    e: float
    u: float
    c: float
    rho0: float
    e0: float
    P0: float
    D_min: float

    @property
    def gamma(self) -> float:
        """The CJ state's effective polytropic exponent rho0 D^2 / P - 1 [-]."""
        return self.rho0 * self.D ** 2 / (self.P - self.P0) - 1.0


def chapman_jouguet(eos: FluidEOS, rho0: float, e0: float = 0.0, P0: float = 0.0,
                    scan: int = 2000) -> CJState:
    """The CJ detonation of ``eos`` from (rho0 [kg/m3], e0 [J/kg], P0 [Pa]) (module
    docstring): the sonic point of the Hugoniot, checked against the least
    Rayleigh-line speed.

    Raises
    ------
    InputError
        A bad initial state.
    NumericalError
        No CJ point on the Hugoniot (the fluid releases no energy from that state, or
        the two routes disagree by more than 1e-6).
    """
    from scipy.optimize import brentq, minimize_scalar

    for name, v, lo in (("rho0", rho0, 0.0), ("P0", P0, -math.inf)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > lo):
            raise InputError(f"chapman_jouguet: {name} = {v!r} must be a finite number"
                             + (" > 0" if lo == 0.0 else ""))
    rho_max = eos.max_compression(rho0)

    def mass_flux2(r):
        P = eos.hugoniot_pressure(r, rho0, e0, P0)
        return (P - P0) / (1.0 / rho0 - 1.0 / r), P

    def sonic(r):
        m2, P = mass_flux2(r)
        e = eos.energy(r, P)
        c = eos.sound_speed(r, e)
        return float(r * r * c * c - m2)

    grid = rho0 + (rho_max - rho0) * np.linspace(1e-6, 1.0 - 1e-6, scan)
    m2, P = mass_flux2(grid)
    with np.errstate(invalid="ignore"):
        f = np.array([sonic(r) for r in grid])
    ok = np.isfinite(f) & (m2 > 0.0) & (P > P0)
    # the CJ point: where the flow behind turns from subsonic (strong branch, dense
    # side: rho c > m) to supersonic; the scan runs from the dense end down
    hits = [k for k in range(scan - 1, 0, -1)
            if ok[k] and ok[k - 1] and f[k] > 0.0 >= f[k - 1]]
    if not hits:
        raise NumericalError(f"chapman_jouguet: no sonic point on the Hugoniot of {eos!r} "
                             f"from rho0 = {rho0:g} kg/m3 (does it release energy there?)")
    k = hits[0]
    r_cj = brentq(sonic, grid[k - 1], grid[k], xtol=1e-13 * rho0, rtol=1e-15, maxiter=200)
    m2_cj, P_cj = mass_flux2(r_cj)
    D = math.sqrt(m2_cj) / rho0
    e_cj = float(eos.energy(r_cj, P_cj))
    u = D * (1.0 - rho0 / r_cj)
    c = float(eos.sound_speed(r_cj, e_cj))
    lo, hi = grid[max(k - 20, 0)], grid[min(k + 20, scan - 1)]
    best = minimize_scalar(lambda r: math.sqrt(max(float(mass_flux2(r)[0]), 0.0)) / rho0,
                           bounds=(lo, hi), method="bounded",
                           options={"xatol": 1e-10 * rho0})
    D_min = float(best.fun)
    if abs(D_min / D - 1.0) > 1e-6 or abs(u + c - D) > 1e-6 * D:
        raise NumericalError(f"chapman_jouguet: the sonic point (D = {D:.8g} m/s, u + c = "
                             f"{u + c:.8g} m/s) and the least Rayleigh speed ({D_min:.8g} "
                             "m/s) disagree")
    return CJState(D=D, P=float(P_cj), rho=float(r_cj), e=e_cj, u=u, c=c, rho0=rho0,
                   e0=e0, P0=P0, D_min=D_min)
