"""Grain-size distributions: a bed of several grain radii (``grain.R0`` as a distribution).

A :class:`GrainSizes` is a table of size classes, each a radius R_i [m] and the share
w_i [-] of the bed's solid mass its grains hold (the w_i sum to 1).  It stands wherever
one grain radius does: ``HMX.replace(grain__R0=GrainSizes.lognormal(50e-6, 0.4, 5))``,
``--set 'grain.R0={radii = [25e-6, 100e-6], mass_fractions = [0.3, 0.7]}'``, or in TOML::

    [grain]
    R0 = {radii = [25e-6, 100e-6], mass_fractions = [0.3, 0.7], partition = "equal-energy"}

What depends on the radius, and what does not
    The bulk compaction model (the two-phase relations, the compaction law, the end
    states) contains no grain radius: one bulk wave serves every class.  The
    localization geometry (grain radius R, sphere radius r0, Hertz radius rc(0), the
    contact's growth) and the grain's conduction time r0^2 rho Cv / k scale with R_i:
    each class has its own localization sphere and hot spot, marched through the same
    bulk wave (steady) or the same parcel histories (transient).

How the dissipated energy is shared (``partition``)
    ``"equal-energy"`` (the default): every class receives the bed's compaction
    dissipation and compression heat per unit mass, so each class is exactly the
    single-size run of its radius (the tests check it bit for bit), and the bed's
    energy is conserved for any mass fractions.  The size effect is then the
    conduction time alone: a larger grain loses less of its hot spot to conduction.

    ``"surface"``: the compaction dissipation per unit mass of class i is proportional
    to its contact area per unit mass, ~ 1/R_i (gamma contacts of area ~ R_i^2 on a
    grain of mass ~ R_i^3), scaled so that sum_i w_i E_c,i equals the bed's E_c (the
    energy is still conserved): f_i = (1/R_i) / sum_j (w_j / R_j).  It is the choice
    when the plastic work at the contacts is taken to follow their area (the finer
    grains of a bimodal bed carry more of the contacts); the compression heat, the
    solid's own thermodynamics, stays equal in every class.  Neither partition is in
    the thesis, which has one radius; the first is the conservative reading of its
    model (a grain does not know its neighbours' size), the second a bound on how much
    the fine grains can gain.

The ignited mass fraction and the bed's ignition
    A bed's ``ignited_mass_fraction`` is the sum of the w_i of the classes that ignite;
    the bed counts as ignited (``summary()["ignited"]``, which the ignition-threshold
    search bisects on) when that fraction reaches ``ignition_fraction``; None (the
    default) means when the first class ignites, whichever it is.

Lognormal beds
    :meth:`GrainSizes.lognormal` splits a mass distribution in which ln R is normal
    (mass-median radius ``median``, standard deviation ``sigma`` of ln R) into
    ``classes`` classes of equal mass, each represented by the median radius of its
    share (the normal quantiles at (i + 1/2) / classes): the ignited mass fraction
    then resolves in steps of 1 / classes, and the tails beyond the outer classes'
    medians are lumped into them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["GrainSizes", "PARTITIONS", "grain_sizes", "representative_radius"]

#: The energy partitions among size classes (module docstring).
PARTITIONS = ("equal-energy", "surface")

#: Largest number of size classes (each is a grain march of its own).
MAX_CLASSES = 64


def _floats(name: str, values: Any) -> tuple[float, ...]:
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise InputError(f"GrainSizes {name} must be a list of numbers, got {values!r}")
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise InputError(f"GrainSizes {name} must be numbers, got {v!r} "
                             f"({type(v).__name__})")
        out.append(float(v))
    return tuple(out)


@dataclass(frozen=True)
class GrainSizes:
    """A bed's grain-size classes: radii [m] and the solid mass fraction of each [-].

    Build one with :meth:`table` or :meth:`lognormal` (the constructor takes the same
    fields as :meth:`table`).  The classes are kept in ascending radius.

    Attributes
    ----------
    radii : tuple of float
        Grain radius of each class [m], ascending, each > 0.
    mass_fractions : tuple of float
        Share of the bed's solid mass in each class [-], each >= 0, summing to 1
        (within 1e-9; they are then normalised exactly).
    partition : {"equal-energy", "surface"}
        How the bed's compaction dissipation is shared among classes (module
        docstring).
    ignition_fraction : float or None
        Mass fraction [-] in (0, 1] that must ignite for the bed to count as ignited;
        None: the first class that ignites.
    """

    radii: tuple[float, ...]
    mass_fractions: tuple[float, ...]
    partition: str = "equal-energy"
    ignition_fraction: float | None = None

    def __post_init__(self) -> None:
        r = _floats("radii", self.radii)
        w = _floats("mass_fractions", self.mass_fractions)
        if not r:
            raise InputError("GrainSizes needs at least one size class (radii = [...])")
        if len(r) != len(w):
            raise InputError(f"GrainSizes has {len(r)} radii and {len(w)} mass fractions; "
                             "give one mass fraction per radius")
        if len(r) > MAX_CLASSES:
            raise InputError(f"GrainSizes has {len(r)} classes (> {MAX_CLASSES}); each is a "
                             "grain march of its own: use fewer")
        bad = [x for x in r if not (math.isfinite(x) and x > 0.0)]
        if bad:
            raise InputError(f"GrainSizes radii must be finite and > 0 [m], got {bad[0]!r}")
        if len(set(r)) != len(r):
            raise InputError(f"GrainSizes radii {list(r)} repeat a radius; merge the classes "
                             "(add their mass fractions)")
        badw = [x for x in w if not (math.isfinite(x) and x >= 0.0)]
        if badw:
            raise InputError(f"GrainSizes mass fractions must be finite and >= 0 [-], got "
                             f"{badw[0]!r}")
        total = math.fsum(w)
        if abs(total - 1.0) > 1e-9:
            raise InputError(f"GrainSizes mass fractions sum to {total:.12g}, not 1; give "
                             "shares of the bed's solid mass that add up to 1")
        order = sorted(range(len(r)), key=lambda i: r[i])
        object.__setattr__(self, "radii", tuple(r[i] for i in order))
        object.__setattr__(self, "mass_fractions", tuple(w[i] / total for i in order))
        if self.partition not in PARTITIONS:
            raise InputError(f"GrainSizes partition = {self.partition!r}; use one of "
                             f"{', '.join(repr(p) for p in PARTITIONS)}")
        f = self.ignition_fraction
        if f is not None:
            if isinstance(f, bool) or not isinstance(f, (int, float, np.floating)) or \
                    not (0.0 < float(f) <= 1.0):
                raise InputError(f"GrainSizes ignition_fraction = {f!r} must be a number in "
                                 "(0, 1] (the ignited mass fraction at which the bed counts "
                                 "as ignited), or None for the first class to ignite")
            object.__setattr__(self, "ignition_fraction", float(f))

    # ------------------------------------------------------------ constructors
    @classmethod
    def table(cls, radii: Any, mass_fractions: Any, partition: str = "equal-energy",
              ignition_fraction: float | None = None) -> GrainSizes:
        """Size classes from a table of radii [m] and mass fractions [-].

        Examples
        --------
        >>> GrainSizes.table([25e-6, 100e-6], [0.3, 0.7]).classes
        2
        """
        return cls(tuple(_floats("radii", radii)),
                   tuple(_floats("mass_fractions", mass_fractions)), partition,
                   ignition_fraction)

    @classmethod
    def lognormal(cls, median: float, sigma: float, classes: int = 5,
                  partition: str = "equal-energy",
                  ignition_fraction: float | None = None) -> GrainSizes:
        """Equal-mass classes of a lognormal mass distribution of radii.

        Parameters
        ----------
        median : float
            Mass-median grain radius [m].
        sigma : float
            Standard deviation of ln R [-] (> 0).
        classes : int
            Number of equal-mass classes (1 to 64); class i has the radius
            median exp(sigma z_i), z_i the normal quantile at (i + 1/2) / classes.
        partition, ignition_fraction
            As in :class:`GrainSizes`.
        """
        from scipy.stats import norm

        for name, v in (("median", median), ("sigma", sigma)):
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or \
                    not (math.isfinite(v) and v > 0):
                raise InputError(f"GrainSizes.lognormal {name} = {v!r} must be a finite "
                                 f"number > 0 ({'[m]' if name == 'median' else '[-]'})")
        if isinstance(classes, bool) or not isinstance(classes, (int, np.integer)) or \
                not (1 <= classes <= MAX_CLASSES):
            raise InputError(f"GrainSizes.lognormal classes = {classes!r} must be an integer "
                             f"from 1 to {MAX_CLASSES}")
        z = norm.ppf((np.arange(classes) + 0.5) / classes)
        return cls(tuple(float(median) * np.exp(float(sigma) * z)),
                   tuple(np.full(classes, 1.0 / classes)), partition, ignition_fraction)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GrainSizes:
        """From a TOML table: ``{radii, mass_fractions}`` or ``{median, sigma, classes}``,
        with optional ``partition`` and ``ignition_fraction``."""
        known = {"radii", "mass_fractions", "median", "sigma", "classes", "partition",
                 "ignition_fraction"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InputError(f"grain.R0 table has unknown key(s) {', '.join(unknown)}; a "
                             "distribution is {radii = [...], mass_fractions = [...]} or "
                             "{median = ..., sigma = ..., classes = ...}, with optional "
                             "partition and ignition_fraction")
        extra = {k: data[k] for k in ("partition", "ignition_fraction") if k in data}
        if "radii" in data or "mass_fractions" in data:
            if "median" in data or "sigma" in data:
                raise InputError("grain.R0: give a table (radii, mass_fractions) or a "
                                 "lognormal (median, sigma, classes), not both")
            if "radii" not in data or "mass_fractions" not in data:
                raise InputError("grain.R0 table needs both radii [m] and mass_fractions [-]")
            return cls.table(data["radii"], data["mass_fractions"], **extra)
        if "median" in data and "sigma" in data:
            return cls.lognormal(data["median"], data["sigma"], data.get("classes", 5),
                                 **extra)
        raise InputError("grain.R0 as a table needs radii and mass_fractions, or median, "
                         "sigma (and classes) for a lognormal")

    # ------------------------------------------------------------- properties
    @property
    def classes(self) -> int:
        """Number of size classes."""
        return len(self.radii)

    @property
    def median(self) -> float:
        """Mass-median radius [m]: the smallest class radius at which the cumulative mass
        fraction reaches 1/2 (the label of a distribution in tables and figures)."""
        c = np.cumsum(self.mass_fractions)
        return float(self.radii[int(np.searchsorted(c, 0.5 - 1e-12))])

    def energy_factors(self) -> np.ndarray:
        """f_i: class i receives f_i times the bed's compaction dissipation per unit mass
        [-]; sum_i w_i f_i = 1 (module docstring)."""
        if self.partition == "equal-energy":
            return np.ones(self.classes)
        inv = 1.0 / np.asarray(self.radii)
        return inv / float(np.dot(self.mass_fractions, inv))

    def ignited_mass_fraction(self, ignited: Any) -> float:
        """Sum of the mass fractions of the classes flagged in ``ignited`` [-]."""
        flags = np.asarray(ignited, bool)
        return float(np.dot(np.asarray(self.mass_fractions), flags))

    def bed_ignited(self, ignited: Any) -> bool:
        """Whether the bed counts as ignited, from the per-class flags (the rule of
        ``ignition_fraction``)."""
        m = self.ignited_mass_fraction(ignited)
        if self.ignition_fraction is None:
            return bool(np.any(np.asarray(ignited, bool)))
        return m >= self.ignition_fraction * (1.0 - 1e-12)

    def validate_field(self, name: str, check: Any) -> None:
        """Check every radius as the scalar field ``name`` would be (``check(value)``)."""
        for r in self.radii:
            check(r)

    def label(self) -> str:
        """A short description, e.g. ``"3 classes of radius 25-100 um"`` (radii, as
        everywhere in the model; a bed is quoted by its diameters, twice these)."""
        if self.classes == 1:
            return f"radius {1e6 * self.radii[0]:.4g} um"
        return (f"{self.classes} classes of radius {1e6 * self.radii[0]:.3g}-"
                f"{1e6 * self.radii[-1]:.3g} um")


def grain_sizes(R0: Any) -> GrainSizes | None:
    """The distribution ``R0`` holds, or None for a single radius."""
    return R0 if isinstance(R0, GrainSizes) else None


def representative_radius(R0: Any) -> float:
    """One radius [m] to label a run by: the radius, or a distribution's mass median."""
    return R0.median if isinstance(R0, GrainSizes) else float(R0)
