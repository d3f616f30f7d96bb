"""Condensed-phase decomposition kinetics of the grain: one-step Arrhenius laws.

The reacted mass fraction (``reacted`` in code; MODEL.md's lambda is the liquid
fraction) obeys at every node of the grain model

    d(reacted)/dt = Z (1 - reacted)^n (reacted + seed)^m exp(-E / (Rgas T))

and releases Q per unit mass reacted into the grain's enthalpy (dH = Q d(reacted),
i.e. du = (Q / Cv) d(reacted) in the kelvin units of :mod:`femhotspot.grain`).  Solid
and melt react alike (the presets below do not distinguish them).  The default
:data:`INERT` (Z = 0, Q = 0) switches the chemistry off, so every inert result stays
what it was.

A one-step global law is an *estimate*: the presets fit slow thermal-decomposition
(cook-off, DSC/TGA) data at 450-600 K and are extrapolated here to hot-spot
temperatures of 1000 K and more, where the real chemistry is multi-step.

The presets (:data:`KINETICS`) carry their source in each field's metadata (as the
HMX material does):

``"henson"``
    Henson, Asay, Smilowitz and Dickson, *Ignition chemistry in HMX from thermal
    explosion to detonation*, LA-UR-01-3499 (AIP Conf. Proc. 620, 2002): first order,
    E = 149 kJ/mol, ln(Z [1/s]) = 29.35, as LANL EOSlib carries it
    (``DATA/HEburn.data``, ``HErate:Arrhenius=HMX.BM``, unscaled; EOSlib's
    ``ArrheniusHE.data`` scales the rate for its own calibrations, which we do not
    copy).  Henson et al. give no heat of reaction; Q is Rogers' (below), a stated
    choice.
``"rogers"``
    R. N. Rogers, *Thermochemistry of explosives*, Thermochim. Acta 11 (1975) 131-139,
    as tabulated in Dobratz and Crawford, *LLNL Explosives Handbook*, UCRL-52997
    (1985): first order, E = 52.7 kcal/mol = 220.5 kJ/mol, Z = 5e19 1/s,
    Q = 500 cal/g = 2.092 MJ/kg.  (Values as the handbook tabulates them; the primary
    paper was not available to check them against.)
``"inert"``
    Z = 0, Q = 0.

The factor (reacted + seed)^m is the optional autocatalytic (extended Prout-Tompkins)
form (m = 0, the default, is the plain n-th order law; m > 0 needs seed > 0, or nothing
ever starts).  Not implemented: a separate melt rate.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from typing import Any

from .._fields import INF as _INF
from .._fields import Validated as _Validated
from .._fields import param as _p
from ..errors import InputError

__all__ = ["Kinetics", "KINETICS", "INERT", "RGAS", "LAWS", "LAW_BUILDERS", "ENTRY_POINTS",
           "load_entry_points", "resolve_kinetics"]

#: Molar gas constant [J/(mol K)] (CODATA 2018, exact).
RGAS = 8.314462618

_CAL = 4.184  # J per thermochemical calorie

#: The rate laws a kinetics can name (``kinetics.law``), and the fields each reads;
#: :func:`femhotspot.grain.rates.law_of` builds them.  Unset (None) is "arrhenius".
LAWS: dict[str, str] = {
    "arrhenius": "one step, Z (1 - reacted)^order (reacted + seed)^m exp(-E / (Rgas T)): "
                 "Z, E, order, m, seed",
    "activation-volume": "one step, Z (1 - reacted)^order exp(-(E + P dV) / (Rgas T)) at "
                         "the solid pressure P: Z, E, order, dV",
    "sequential": "a chain of first-order steps A0 -> A1 -> ... (steps_lnZ, steps_E, "
                  "steps_heat: one value per step; Z and E label the law)",
    "mcguire-tarver": "McGuire-Tarver's three steps for HMX (LX-10; Tarver, Chidester and "
                      "Nichols 1996, as LANL EOSlib carries them); Q is the total heat",
}

#: The laws shipped with femhotspot (the others are registered: :data:`LAW_BUILDERS`).
SHIPPED_LAWS = tuple(LAWS)

#: The builders of registered laws of one's own: name -> build(kinetics) -> RateLaw
#: (:func:`femhotspot.grain.rates.register_law`, or the entry points of group
#: :data:`ENTRY_POINTS`).
LAW_BUILDERS: dict[str, Any] = {}

#: The entry-point group a package names its rate laws in (``name = "module:build"``).
ENTRY_POINTS = "femhotspot.rate_laws"

#: The fields that only some laws read, and those laws (``law_params``: any
#: registered law).
_LAW_FIELDS = {"dV": ("activation-volume",), "steps_lnZ": ("sequential",),
               "steps_E": ("sequential",), "steps_heat": ("sequential",)}


def load_entry_points() -> None:
    """Register the rate laws installed packages name in :data:`ENTRY_POINTS` (each
    entry point a ``build(kinetics) -> RateLaw``); a broken one is reported when a
    configuration names it."""
    from importlib.metadata import entry_points

    try:
        found = entry_points(group=ENTRY_POINTS)
    except TypeError:                     # Python < 3.10 has no group keyword
        found = entry_points().get(ENTRY_POINTS, [])
    for ep in found:
        if ep.name in LAWS:
            continue
        try:
            build = ep.load()
        except Exception as exc:  # noqa: BLE001 - a user's package
            raise InputError(f"rate law {ep.name!r} (entry point {ep.value}) cannot be "
                             f"loaded: {type(exc).__name__}: {exc}") from None
        LAWS[ep.name] = f"registered by entry point {ep.value}"
        LAW_BUILDERS[ep.name] = build


def _check_law(value: Any, name: str) -> None:
    if value is None or value in LAWS:
        return
    if isinstance(value, str):
        load_entry_points()
        if value in LAWS:
            return
    near = difflib.get_close_matches(str(value), list(LAWS), n=1, cutoff=0.3)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    raise InputError(f"{name} = {value!r} is not a rate law{hint} Choose one of "
                     f"{', '.join(map(repr, LAWS))} (unset: 'arrhenius'), or register "
                     "one of your own (femhotspot.grain.rates.register_law, or an entry "
                     f"point of group {ENTRY_POINTS!r})")


def _check_steps(value: Any, name: str) -> None:
    """A list of numbers, one per step (or None)."""
    if value is None:
        return
    items = value if isinstance(value, (list, tuple)) else None
    if items is None or not items or any(
            isinstance(x, (str, bytes, bool)) or not isinstance(x, (int, float))
            or not math.isfinite(x) for x in items):
        raise InputError(f"{name} = {value!r} must be a list of finite numbers, one per "
                         "step (e.g. [48.7, 37.3, 28.1])")


def _optional(unit: str, lo: float, hi: float, doc: str) -> Any:
    """An optional numeric field (None: unset, left out of the TOML)."""
    return field(default=None, metadata={"unit": unit, "range": (lo, hi, True, True),
                                         "source": "user", "doc": doc, "optional": True})


def _steps(unit: str, doc: str) -> Any:
    return field(default=None, metadata={"check": _check_steps, "unit": unit, "doc": doc,
                                         "optional": True})


@dataclass(frozen=True)
class Kinetics(_Validated):
    """A one-step Arrhenius decomposition law (SI units).

    Attributes
    ----------
    name : str
        Label (a preset name, or anything for user laws).
    Z : float
        Pre-exponential factor [1/s] (0 switches the reaction off).
    E : float
        Activation energy [J/mol].
    Q : float
        Heat of reaction released into the grain per unit mass reacted [J/kg].
    order : float
        Reaction order n in (1 - reacted)^n [-]; 0 is a reaction without reactant
        depletion until it is complete (as in Frank-Kamenetskii's theory).
    m : float
        Autocatalytic exponent in (reacted + seed)^m [-] (0: none).
    seed : float
        Autocatalytic seed [-] (> 0 when m > 0).
    law : str, optional
        The rate law by name (:data:`LAWS`): unset or ``"arrhenius"``, the one-step
        law of the fields above; ``"activation-volume"`` (with ``dV``),
        ``"sequential"`` (with ``steps_lnZ``, ``steps_E``, ``steps_heat``) or
        ``"mcguire-tarver"`` (the preset of that name).  Q stays the heat of reaction
        (a multi-step law splits it among its steps).
    dV : float, optional
        Activation volume [m3/mol] of law ``"activation-volume"``.
    steps_lnZ, steps_E, steps_heat : tuple of float, optional
        Law ``"sequential"``: ln(Z_j [1/s]), E_j [J/mol] and the fraction of Q each
        step sets free [-] (summing to 1), one value per step (at least 2).
    law_params : tuple of float, optional
        The numbers of a registered law of one's own (its builder reads them).
    """

    _section = "kinetics"
    name: str = field(default="inert", metadata={"doc": "label", "unit": ""})
    Z: float = _p(0.0, "1/s", 0, _INF, "inert default", "pre-exponential factor",
                  lo_open=False)
    E: float = _p(0.0, "J/mol", 0, _INF, "inert default", "activation energy",
                  lo_open=False)
    Q: float = _p(0.0, "J/kg", 0, _INF, "inert default", "heat of reaction",
                  lo_open=False)
    order: float = _p(1.0, "-", 0, 10, "inert default", "reaction order", lo_open=False)
    m: float = _p(0.0, "-", 0, 10, "inert default", "autocatalytic exponent",
                  lo_open=False)
    seed: float = _p(0.0, "-", 0, 1, "inert default", "autocatalytic seed", lo_open=False)
    law: str | None = field(default=None, metadata={
        "check": _check_law, "unit": "", "optional": True, "choices": tuple(LAWS),
        "doc": "rate law by name (unset: the one-step Arrhenius law)"})
    dV: float | None = _optional("m3/mol", -1e-3, 1e-3,
                                 "activation volume (law 'activation-volume')")
    steps_lnZ: tuple | None = _steps("1", "ln(Z_j [1/s]) per step (law 'sequential')")
    steps_E: tuple | None = _steps("J/mol", "activation energy per step (law 'sequential')")
    steps_heat: tuple | None = _steps("-", "fraction of Q per step (law 'sequential')")
    law_params: tuple | None = _steps("", "the numbers of a registered law of one's own")

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise InputError(f"kinetics.name must be a string, got {self.name!r}")
        super().__post_init__()
        for name in ("steps_lnZ", "steps_E", "steps_heat", "law_params"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, tuple(float(x) for x in v))
        self._check_law_fields()
        if self.m > 0 and self.seed == 0 and self.Z > 0:
            raise InputError(f"kinetics.m = {self.m:g} (autocatalytic) needs kinetics.seed "
                             "> 0: with seed = 0 the rate is zero at reacted = 0 and "
                             "nothing ever reacts; set e.g. seed = 1e-3")

    def _check_law_fields(self) -> None:
        """The fields of the law named, present; no field of another law."""
        law = self.law or "arrhenius"
        if self.law_params is not None and law in SHIPPED_LAWS:
            raise InputError(f"kinetics.law_params is set, and kinetics.law = {law!r} "
                             "does not read it (it is for a registered law of one's own); "
                             "unset law_params")
        for name, laws in _LAW_FIELDS.items():
            if getattr(self, name) is not None and law not in laws:
                raise InputError(f"kinetics.{name} is set, and only law "
                                 f"{' or '.join(map(repr, laws))} reads it (kinetics.law "
                                 f"is {law!r}); set kinetics.law, or unset {name}")
        if law not in ("arrhenius",) and self.m != 0.0:
            raise InputError(f"kinetics.m = {self.m:g}: the autocatalytic factor is part "
                             f"of the 'arrhenius' law only, and kinetics.law is {law!r}")
        if law == "activation-volume" and self.dV is None:
            raise InputError("kinetics.law = 'activation-volume' needs kinetics.dV "
                             "[m3/mol], the activation volume (no HMX value is shipped)")
        if law == "sequential":
            steps = [getattr(self, k) for k in ("steps_lnZ", "steps_E", "steps_heat")]
            if any(v is None for v in steps):
                raise InputError("kinetics.law = 'sequential' needs kinetics.steps_lnZ, "
                                 "steps_E [J/mol] and steps_heat, one value per step")
            lens = {len(v) for v in steps}
            if len(lens) != 1 or lens.pop() < 2:
                raise InputError(f"kinetics.steps_lnZ, steps_E and steps_heat have "
                                 f"{', '.join(str(len(v)) for v in steps)} values; give "
                                 "the same number, at least 2 (one per step)")
            if min(self.steps_E) <= 0:
                raise InputError(f"kinetics.steps_E = {list(self.steps_E)} must be > 0 "
                                 "[J/mol]")
            if abs(sum(self.steps_heat) - 1.0) > 1e-12:
                raise InputError(f"kinetics.steps_heat = {list(self.steps_heat)} sums to "
                                 f"{sum(self.steps_heat):.15g}; the steps' fractions of Q "
                                 "must sum to 1 (scale kinetics.Q instead)")

    @property
    def inert(self) -> bool:
        """True when nothing reacts (Z = 0): the grain model runs without chemistry."""
        return self.Z == 0.0

    @property
    def T_activation(self) -> float:
        """E / Rgas [K]."""
        return self.E / RGAS

    @property
    def lnZ(self) -> float:
        """ln(Z [1/s]) (-inf when inert)."""
        return math.log(self.Z) if self.Z > 0 else -math.inf

    def rate_constant(self, T):
        """k(T) = Z exp(-E / (Rgas T)) [1/s] (numpy arrays welcome)."""
        import numpy as np

        if self.inert:
            return np.zeros_like(np.asarray(T, float))
        return np.exp(self.lnZ - self.T_activation / np.asarray(T, float))

    def replace(self, **changes: Any) -> Kinetics:
        """Copy with some fields changed (validated)."""
        names = [f.name for f in dataclasses.fields(self)]
        for key in changes:
            if key not in names:
                near = difflib.get_close_matches(key, names, n=1)
                hint = f"; did you mean {near[0]!r}?" if near else ""
                raise InputError(f"kinetics has no field {key!r}{hint}")
        return dataclasses.replace(self, **changes)


_HENSON_SRC = ("Henson, Asay, Smilowitz, Dickson, LA-UR-01-3499 (2002), via LANL EOSlib "
               "DATA/HEburn.data HErate:Arrhenius=HMX.BM")
_ROGERS_SRC = ("Rogers, Thermochim. Acta 11 (1975) 131, as tabulated in Dobratz & "
               "Crawford, LLNL Explosives Handbook UCRL-52997 (1985)")


def _preset(name: str, Z: float, E: float, Q: float, order: float,
            sources: dict[str, str]) -> Kinetics:
    """Build a preset and record the source of each of its values in :data:`SOURCES`."""
    SOURCES[name] = sources
    return Kinetics(name=name, Z=Z, E=E, Q=Q, order=order)


#: Source of each preset value: ``SOURCES[preset][field]``.
SOURCES: dict[str, dict[str, str]] = {}

INERT = _preset("inert", 0.0, 0.0, 0.0, 1.0,
                {k: "no reaction" for k in ("Z", "E", "Q", "order")})

#: Named kinetics presets.
KINETICS: dict[str, Kinetics] = {
    "inert": INERT,
    "henson": _preset("henson", math.exp(29.35), 149e3, 500.0 * _CAL * 1e3, 1.0,
                      {"Z": _HENSON_SRC, "E": _HENSON_SRC, "order": _HENSON_SRC,
                       "Q": "not given by Henson et al.; Rogers' value: " + _ROGERS_SRC}),
    "rogers": _preset("rogers", 5e19, 52.7 * _CAL * 1e3, 500.0 * _CAL * 1e3, 1.0,
                      {k: _ROGERS_SRC for k in ("Z", "E", "Q", "order")}),
}

# McGuire-Tarver's three steps (femhotspot.grain.rates.SequentialRate.mcguire_tarver,
# which holds the steps): Q the total heat, 1400 cal/g with EOSlib's calorie; Z and E
# are the first step's and only label the law
_MT_SRC = ("Tarver, Chidester and Nichols, J. Phys. Chem. 100 (1996) 5794, LX-10, as LANL "
           "EOSlib src/Applications/ThreeStepReactionTime.C carries it")
SOURCES["mcguire-tarver"] = {"Z": _MT_SRC + " (step 1; the law has three)",
                             "E": _MT_SRC + " (step 1)", "Q": _MT_SRC + " (the total)",
                             "order": _MT_SRC, "law": _MT_SRC}
KINETICS["mcguire-tarver"] = Kinetics(
    name="mcguire-tarver", Z=math.exp(48.7), E=52.7 / 1.987e-3 * RGAS, Q=1400.0 * 4186.8,
    order=1.0, law="mcguire-tarver")


def resolve_kinetics(kinetics: Any) -> Kinetics:
    """A :class:`Kinetics`, or the preset a name in :data:`KINETICS` names."""
    if isinstance(kinetics, Kinetics):
        return kinetics
    if isinstance(kinetics, str):
        if kinetics in KINETICS:
            return KINETICS[kinetics]
        near = difflib.get_close_matches(kinetics, list(KINETICS), n=1, cutoff=0.3)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise InputError(f"kinetics = {kinetics!r} is not a preset{hint} Presets: "
                         f"{', '.join(KINETICS)}; or pass a femhotspot.Kinetics")
    if kinetics is None:
        return INERT
    raise InputError(f"kinetics must be a femhotspot.Kinetics or a preset name "
                     f"({', '.join(KINETICS)}), got {type(kinetics).__name__}")
