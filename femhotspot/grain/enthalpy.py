"""Enthalpy <-> temperature and liquid fraction: the one place that maps them.

The grain model works with the enthalpy in kelvin units, theta = H / Cv, where H is the
specific enthalpy relative to the *solid* at the reference temperature Ts0 [J/kg]
(thesis Section 3.3.4, isothermal melting, the same Cv for solid and liquid):

    T = Ts0 + theta         theta <= Tm - Ts0                   (solid)
    T = Tm                  Tm - Ts0 < theta < Tm - Ts0 + L     (melting plateau)
    T = Ts0 + theta - L     theta >= Tm - Ts0 + L               (liquid)

with L = qm / Cv (146.7 K for HMX) and the liquid mass fraction
lambda = clip((theta - (Tm - Ts0)) / L, 0, 1).  With melting switched off, T = Ts0 + theta
everywhere and lambda = 0.

The thesis holds Tm at its ambient value.  :func:`lindemann_tm` gives the pressure
shift as an option (``hotspot.melting_law = "lindemann"``, steady march): Tm may be an
array (one value per sphere, or per stored station, broadcast against theta), and a law
is built per step from the local solid density.

The reference must be solid: with melting on, Ts0 <= Tm is required (a reference
inside the plateau would make theta = 0 a partly molten state at Tm, whatever the
temperature asked for).  A state hotter than the reference, an ambient above Tm
included, is theta = :meth:`Enthalpy.enthalpy` (T), liquid when T > Tm.

Temperature-dependent heat capacity (``hotspot.heat_capacity``).  The thesis holds Cv
constant (1.5 kJ/(kg K), the Hayes EOS's).  A :class:`HeatCapacity` Cv(T) replaces the
solid (and, as in the thesis, the liquid) branch T_s(theta) by the inverse of

    Cv_ref theta = H_s(T) = integral from Ts0 to T of Cv(T') dT',

keeping theta = H / Cv_ref in units of the reference Cv_ref = ``Cv`` (so every energy of the
bulk, the ledger and the reaction heat keep their kelvin units), and the melting
plateau where H_s reaches H_s(Tm): theta_melt = H_s(Tm) / Cv_ref, T = T_s(theta) below it and
T_s(theta - L) above the plateau.  T_s is tabulated on knots uniform in theta (spacing
equivalent to ~0.5 K), linear between them, so T(theta) stays piecewise linear and the
semismooth Newton of :mod:`femhotspot.grain.base` is exact on it as before; the table's own error
(below 1e-3 K, tests/test_heat_capacity.py) is far below any discretization error.
Below half the reference temperature and above 6000 K the heat capacity is held at
its value there (linear extension of the table).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._deprecate import renamed_argument, renamed_attribute
from .._jit import jitable, select
from ..errors import InputError

__all__ = ["Enthalpy", "HeatCapacity", "HEAT_CAPACITIES", "heat_capacity_law",
           "lindemann_tm", "melt_temperature", "melt_excess", "melt_piece",
           "melt_liquid_fraction", "melt_linearization", "melt_slope"]


# The constant-Cv melting law's formulas, once: Enthalpy calls them on arrays, the
# compiled grain kernels (grain/_kernel.py) node by node.  um = Tm - Ts0 is the onset
# of melting and lat = L = qm / Cv the plateau's width [K].

@jitable
def melt_temperature(theta, Ts0, um, lat):
    """T(theta) [K]: Ts0 + theta on the solid, Tm on the plateau, Ts0 + theta - L on the liquid."""
    return Ts0 + np.minimum(theta, um) + np.maximum(theta - um - lat, 0.0)


@jitable
def melt_excess(theta, um, lat):
    """T(theta) - Ts0 [K], formed without Ts0 (no round-off of Ts0 where theta is tiny)."""
    return np.minimum(theta, um) + np.maximum(theta - um - lat, 0.0)


@jitable
def melt_piece(theta, um, lat):
    """The linear piece of T(theta): 0 solid, 1 plateau, 2 liquid (theta exactly at the onset
    counts as solid, exactly at the plateau's end as liquid: T is continuous there)."""
    return select(theta > um, select(theta >= um + lat, 2, 1), 0)


@jitable
def melt_slope(theta, um, lat):
    """dT/dtheta [-]: 0 strictly inside the plateau, 1 elsewhere."""
    return select((theta > um) & (theta < um + lat), 0.0, 1.0)


@jitable
def melt_liquid_fraction(theta, um, lat):
    """Liquid mass fraction lambda(theta) = clip((theta - um) / L, 0, 1) [-]."""
    return np.minimum(np.maximum((theta - um) / lat, 0.0), 1.0)


@jitable
def melt_linearization(piece, um, lat):
    """(d, off) with T(theta) - Ts0 = d theta + off on the given piece [-, K]."""
    return (select(piece == 1, 0.0, 1.0),
            select(piece == 1, um, select(piece == 2, -lat, 0.0)))


#: Top of the temperature range [K] a heat-capacity law must cover (the enthalpy table's).
_T_TOP = 6000.0


@dataclass(frozen=True)
class HeatCapacity:
    """A specific heat Cv(T) = scale T^3 / (a3 T^3 + a2 T^2 + a1 T + a0) [J/(kg K)].

    The rational form is LANL EOSlib's (``SCv`` of its GenHayes equations of state,
    src/EOStypes/GenHayes/SubsVe/BMparamsFunc.C).  It tends to scale / a3 (the classical
    limit) at high T.  Its T^3 (Debye-like) rise holds only where a0 + a1 T dominates the
    denominator, below about a1 / a2: for HMX's coefficients (a1 / a2 = 1.7e-3 K) that
    is far below any temperature a run sees.  Between there and a2 / a3 (437 K for HMX)
    the a2 T^2 term dominates and Cv grows about linearly, scale T / a2 (HMX: 971
    J/(kg K) at 300 K, 1296 at 520 K); above a2 / a3 it levels off towards scale / a3.

    The coefficients are checked on construction: finite numbers, and Cv(T) > 0 and
    finite over 1-6000 K, the range the enthalpy table covers (a negative, zero or NaN
    law failed later with an IndexError or an OverflowError).

    Attributes
    ----------
    name : str
        Label reported in results.
    a0, a1, a2, a3 : float
        Coefficients of the denominator, in the units that make ``scale`` T^3 / (...) a
        heat capacity [J/(kg K)] with T in kelvin.
    scale : float
        Unit factor [J/(kg K)] per unit of the fraction (1e6 for EOSlib's MJ/(kg K)).
    source : str
        Where the numbers come from.
    """

    name: str
    a0: float
    a1: float
    a2: float
    a3: float
    scale: float = 1.0e6
    source: str = ""

    def __post_init__(self) -> None:
        import math

        from .._fields import as_real

        for f in ("a0", "a1", "a2", "a3", "scale"):
            v = as_real(f"HeatCapacity {self.name!r}: {f}", getattr(self, f))
            if not math.isfinite(v):
                raise InputError(f"HeatCapacity {self.name!r}: {f} = {v!r} must be finite")
            object.__setattr__(self, f, v)
        T = np.geomspace(1.0, _T_TOP, 400)
        with np.errstate(all="ignore"):
            cv = self(T)
        bad = ~(np.isfinite(cv) & (cv > 0.0))
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(f"HeatCapacity {self.name!r}: Cv({T[i]:.4g} K) = {float(cv[i]):.4g} "
                             "J/(kg K); the heat capacity must be > 0 and finite over "
                             f"1-{_T_TOP:g} K (check the signs and units of a0..a3 and "
                             "scale)")

    def __call__(self, T: ArrayLike) -> np.ndarray:
        """Cv(T) [J/(kg K)] for T [K] > 0."""
        T = np.asarray(T, dtype=float)
        return self.scale * T ** 3 / (((self.a3 * T + self.a2) * T + self.a1) * T + self.a0)


#: Heat-capacity laws by the name ``hotspot.heat_capacity`` takes ("constant": None, the
#: solid's Cv).  "hmx-eoslib": beta-HMX, the Birch-Murnaghan entry of LANL EOSlib's
#: DATA/HMX.data (cv(1) = 0.5265, 307.3; cv(3) = 1.831e5, 419.4 in MJ/(kg K)):
#: 971 J/(kg K) at 300 K, 1296 at 520 K (Tm), 1660 at 1000 K, 2384 in the limit, against
#: the thesis' constant 1500.  Fitted at the reference density (EOSlib scales T by a
#: Debye temperature Theta_D(V) that rises under compression; that shift is left out).
HEAT_CAPACITIES: dict[str, HeatCapacity | None] = {
    "constant": None,
    "hmx-eoslib": HeatCapacity("hmx-eoslib", a0=0.5265, a1=307.3, a2=1.831e5, a3=419.4,
                               source="LANL EOSlib DATA/HMX.data, BirchMurnaghan=HMX"),
}


def heat_capacity_law(law: str | HeatCapacity | None) -> HeatCapacity | None:
    """A heat-capacity law from its name (:data:`HEAT_CAPACITIES`) or as given."""
    if law is None or isinstance(law, HeatCapacity):
        return law
    try:
        return HEAT_CAPACITIES[law]
    except KeyError:
        raise InputError(f"hotspot.heat_capacity = {law!r} is not a heat-capacity law; "
                         f"use one of {sorted(HEAT_CAPACITIES)} (or a "
                         "femhotspot.grain.HeatCapacity)") from None


# knots of the tabulated T_s(theta): spacing in theta (~0.5 K of temperature at Cv ~ Cv_ref);
# the table's top temperature (_T_TOP, above) is the range covered before the linear extension
_DU_KNOT = 0.5


@functools.lru_cache(maxsize=64)
def _solid_table(hc: HeatCapacity, Ts0: float, Cv_ref: float) -> tuple[float, float, np.ndarray]:
    """(x0, dx, y): T_s(x) - Ts0 = y at the knots x0 + i dx, for theta = H_s / Cv_ref."""
    T_lo = 0.5 * Ts0
    # H_s(T) on a fine temperature grid through Ts0 (H_s(Ts0) = 0 exactly), by Simpson's
    # rule per cell (Cv is smooth), then inverted at knots uniform in theta, one of them at
    # theta = 0 (so T(0) = Ts0 exactly)
    below = np.linspace(T_lo, Ts0, max(int((Ts0 - T_lo) / 0.25), 1) + 1)
    above = np.linspace(Ts0, _T_TOP, int((_T_TOP - Ts0) / 0.25) + 1)
    T = np.concatenate((below[:-1], above))
    Tm = 0.5 * (T[1:] + T[:-1])
    cells = np.diff(T) * (hc(T[1:]) + 4.0 * hc(Tm) + hc(T[:-1])) / 6.0
    H = np.concatenate(([0.0], np.cumsum(cells)))
    H -= H[below.size - 1]
    x = H / Cv_ref
    i0 = int(np.ceil(x[0] / _DU_KNOT))
    xk = _DU_KNOT * np.arange(i0, int(x[-1] / _DU_KNOT) + 1)
    yk = np.interp(xk, x, T) - Ts0
    return float(xk[0]), _DU_KNOT, yk


def lindemann_tm(Tm0: float, rhos: ArrayLike, rhos0: float, gov: float) -> np.ndarray:
    """Melting temperature at solid density rhos by Lindemann's law [K].

    Lindemann's criterion in Gilvarry's differential form (J. J. Gilvarry, Phys. Rev.
    102, 308, 1956; the form behind the Kraut-Kennedy relation),
    d ln Tm / d ln rhos = 2 (Gamma - 1/3), integrated with the solid EOS's own
    Grueneisen coefficient Gamma = gov / rhos (constant Gamma rhos, both of our solids):

        Tm = Tm0 (rhos0 / rhos)^(2/3) exp(2 gov (1 / rhos0 - 1 / rhos)),

    whose linearization is Kraut-Kennedy's Tm0 (1 + 2 (Gamma0 - 1/3) dV/V0).  For HMX
    (Tm0 = 520 K, Table 4.1; gov = 2100 kg/m3, Gamma0 = 1.105) it gives 559 K at
    rhos/rhos0 = 1.05 and 597 K at 1.10 (the 500 m/s plateau, 1.6 GPa).  What it rests
    on: Lindemann's law is a rule for simple solids, not measured for HMX, and HMX
    decomposes near its melting point (measured 550 K at 1 atm against the thesis'
    520 K): an estimate of the trend, to be replaced by a measured melting curve when
    one is given.

    Parameters
    ----------
    Tm0 : float
        Melting temperature at rhos0 [K].
    rhos : array_like
        Solid density [kg/m3].
    rhos0, gov : float
        Reference density and Gamma rhos of the solid EOS [kg/m3].
    """
    r = np.asarray(rhos, dtype=float)
    if not np.all(r > 0.0):       # NaN too
        raise InputError(f"lindemann_tm: rhos must be > 0 [kg/m3], got "
                         f"{float(np.ravel(r)[~(np.ravel(r) > 0.0)][0])!r}")
    if np.any(r > 3.0 * gov):
        import warnings

        from ..errors import ExtrapolationWarning

        # d ln Tm / d ln rhos = 2 (gov / rhos - 1/3) changes sign at rhos = 3 gov:
        # beyond it the integrated law falls (324 K at 53x compression, below Tm0)
        warnings.warn(f"lindemann_tm: rhos up to {float(np.max(r)):.4g} kg/m3, past 3 gov = "
                      f"{3.0 * gov:.4g} kg/m3 where the integrated law turns over (Tm falls "
                      "with compression there): outside its range", ExtrapolationWarning,
                      stacklevel=2)
    return Tm0 * (rhos0 / r) ** (2.0 / 3.0) * np.exp(2.0 * gov * (1.0 / rhos0 - 1.0 / r))


@dataclass(frozen=True)
class Enthalpy:
    """The enthalpy-temperature relation of the grain.

    Attributes
    ----------
    Ts0 : float
        Ambient temperature [K].
    Cv : float
        Specific heat [J/(kg K)].
    Tm : float or numpy.ndarray
        Melting temperature [K] (an array broadcasts against theta: one per sphere or row).
    qm : float
        Latent heat [J/kg].
    melting : bool
        Melting on or off.
    heat_capacity : HeatCapacity or str, optional
        Cv(T) of the grain (:data:`HEAT_CAPACITIES`); None or "constant": Cv
        everywhere (the thesis).  ``Cv`` stays the unit of theta.
    """

    Ts0: float
    Cv: float
    Tm: float
    qm: float
    melting: bool = True
    heat_capacity: HeatCapacity | str | None = None

    def __post_init__(self) -> None:
        hc = heat_capacity_law(self.heat_capacity)
        object.__setattr__(self, "heat_capacity", hc)
        # the tabulated solid branch (None: T_s(theta) = Ts0 + theta)
        object.__setattr__(self, "_tab", None if hc is None else
                           _solid_table(hc, float(self.Ts0), float(self.Cv)))
        if self.melting and not np.all(self.Ts0 <= np.asarray(self.Tm)):
            raise InputError(
                f"the grain's enthalpy reference Ts0 = {self.Ts0:g} K lies above its "
                f"melting point Tm = {np.min(self.Tm):g} K: the reference state must be solid "
                "(Ts0 <= Tm). Lower the ambient temperature solid.Ts0, raise grain.Tm, "
                "or switch melting off (hotspot.melting = false)")

        if self._tab is not None:
            x0, dx, y = self._tab
            if np.any(np.asarray(self.Tm) - self.Ts0 > y[-1]):
                raise InputError(f"grain.Tm = {np.max(self.Tm):g} K lies above the "
                                 f"tabulated heat capacity's range ({_T_TOP:g} K)")
        um = (np.asarray(self.Tm, dtype=float) - self.Ts0) if self._tab is None else \
            self._xs(np.asarray(self.Tm, dtype=float) - self.Ts0)
        object.__setattr__(self, "_um", um if np.ndim(um) else float(um))

    # ------------------------------------------------ the solid branch T_s(x) - Ts0
    def _segment(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(t, i): x in knot units and its table segment (clipped: the end segments
        extend linearly)."""
        x0, dx, y = self._tab
        t = (x - x0) / dx
        return t, np.clip(np.floor(t), 0, y.size - 2).astype(np.int64)

    def _es(self, x: np.ndarray) -> np.ndarray:
        """T_s(x) - Ts0, the solid branch without melting."""
        if self._tab is None:
            return x
        y = self._tab[2]
        t, i = self._segment(x)
        return y[i] + (t - i) * (y[i + 1] - y[i])

    def _es_slope(self, x: np.ndarray) -> np.ndarray:
        """dT_s/dx = Cv_ref / Cv(T_s(x)) on the table's segments."""
        if self._tab is None:
            return np.ones_like(x)
        _, dx, y = self._tab
        _, i = self._segment(x)
        return (y[i + 1] - y[i]) / dx

    def _xs(self, e: np.ndarray) -> np.ndarray:
        """The inverse of :meth:`_es`: x with T_s(x) - Ts0 = e."""
        if self._tab is None:
            return e
        x0, dx, y = self._tab
        xk = x0 + dx * np.arange(y.size)
        lo = x0 + (e - y[0]) * dx / (y[1] - y[0])
        hi = xk[-1] + (e - y[-1]) * dx / (y[-1] - y[-2])
        return np.where(e < y[0], lo, np.where(e > y[-1], hi, np.interp(e, y, xk)))

    @property
    def linear(self) -> bool:
        """T(theta) is linear (constant Cv, no melting): one linear solve per stage."""
        return not self.melting and self._tab is None

    @property
    def slope_max(self) -> float:
        """The largest dT/dtheta [-] (1 for a constant Cv): the Chernoff relaxation's
        parameter."""
        if self._tab is None:
            return 1.0
        _, dx, y = self._tab
        return max(float(np.max(np.diff(y))) / dx, 1.0)

    u_melt = renamed_attribute("u_melt", "theta_melt", "the grain's enthalpy H / Cv is "
                               "theta, u is the bulk's velocity")

    @property
    def theta_melt(self) -> float:
        """theta at the onset of melting, H_s(Tm) / Cv (Tm - Ts0 for a constant Cv) [K]."""
        return self._um

    @property
    def latent(self) -> float:
        """Latent heat in kelvin units, qm / Cv [K]."""
        return self.qm / self.Cv

    @renamed_argument("u", "theta")
    def temperature(self, theta: ArrayLike) -> np.ndarray:
        """Temperature T(theta) [K] for enthalpy theta = H / Cv [K]."""
        theta = np.asarray(theta, dtype=float)
        if self._tab is not None:
            return self.Ts0 + self.excess(theta)
        if not self.melting:
            return self.Ts0 + theta
        return melt_temperature(theta, self.Ts0, self.theta_melt, self.latent)

    @renamed_argument("u", "theta")
    def excess(self, theta: ArrayLike) -> np.ndarray:
        """T(theta) - Ts0 [K], computed without forming T (no round-off of Ts0 when theta is
        tiny: a barely heated grain's residuals stay relative)."""
        theta = np.asarray(theta, dtype=float)
        if self._tab is not None:
            if not self.melting:
                return self._es(theta)
            um, lat = self.theta_melt, self.latent
            em = np.asarray(self.Tm, dtype=float) - self.Ts0
            return np.where(theta <= um, self._es(theta),
                            np.where(theta < um + lat, em, self._es(theta - lat)))
        if not self.melting:
            return theta.copy()
        return melt_excess(theta, self.theta_melt, self.latent)

    @renamed_argument("u", "theta")
    def slope(self, theta: ArrayLike) -> np.ndarray:
        """dT/dtheta: 0 strictly inside the melting plateau, Cv_ref / Cv(T) elsewhere (1 for
        a constant Cv)."""
        theta = np.asarray(theta, dtype=float)
        if self._tab is not None:
            if not self.melting:
                return self._es_slope(theta)
            um, lat = self.theta_melt, self.latent
            return np.where(theta <= um, self._es_slope(theta),
                            np.where(theta < um + lat, 0.0, self._es_slope(theta - lat)))
        if not self.melting:
            return np.ones_like(theta)
        return melt_slope(theta, self.theta_melt, self.latent)

    @renamed_argument("u", "theta")
    def piece(self, theta: ArrayLike) -> np.ndarray:
        """Which linear piece of T(theta) each value lies on.

        For a constant Cv: 0 solid, 1 plateau, 2 liquid; with a tabulated Cv(T),
        phase + 3 i with i the table segment.  A value exactly at the onset of melting
        counts as solid, one exactly at the end of the plateau as liquid (T is
        continuous there).
        """
        theta = np.asarray(theta, dtype=float)
        if self._tab is not None:
            if not self.melting:
                return 3 * self._segment(theta)[1]
            um, lat = self.theta_melt, self.latent
            phase = (theta > um).astype(np.int64) + (theta >= um + lat)
            x = np.where(phase == 2, theta - lat, theta)
            return np.where(phase == 1, 1, phase + 3 * self._segment(x)[1])
        if not self.melting:
            return np.zeros(theta.shape, dtype=np.int8)
        return melt_piece(theta, self.theta_melt, self.latent).astype(np.int8)

    def linearization(self, piece: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(d, off) with T(theta) - Ts0 = d theta + off on the given pieces."""
        if self._tab is not None:
            x0, dx, y = self._tab
            phase, i = piece % 3, piece // 3
            sl = (y[i + 1] - y[i]) / dx
            start = x0 + i * dx + np.where(phase == 2, self.latent, 0.0)
            em = np.asarray(self.Tm, dtype=float) - self.Ts0
            return (np.where(phase == 1, 0.0, sl),
                    np.where(phase == 1, em, y[i] - sl * start))
        return melt_linearization(piece, self.theta_melt, self.latent)

    @renamed_argument("u", "theta")
    def liquid_fraction(self, theta: ArrayLike) -> np.ndarray:
        """Liquid mass fraction lambda(theta) [-]."""
        theta = np.asarray(theta, dtype=float)
        if not self.melting:
            return np.zeros_like(theta)
        return melt_liquid_fraction(theta, self.theta_melt, self.latent)

    def enthalpy(self, T: ArrayLike, liquid: ArrayLike = 0.0) -> np.ndarray:
        """theta = H / Cv [K] of a state of temperature T [K] and liquid fraction ``liquid``.

        At T = Tm any liquid fraction in [0, 1] is allowed; elsewhere the phase follows
        from T.
        """
        T = np.asarray(T, dtype=float)
        xs = self._xs(T - self.Ts0)
        if not self.melting:
            return xs
        lat = self.latent
        return np.where(T < self.Tm, xs,
                        np.where(T > self.Tm, xs + lat,
                                 self.theta_melt + np.asarray(liquid, float) * lat))

    @renamed_argument("u", "theta")
    def H(self, theta: ArrayLike) -> np.ndarray:
        """Specific enthalpy H = Cv theta [J/kg]."""
        return self.Cv * np.asarray(theta, dtype=float)
