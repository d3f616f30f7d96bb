"""Physical parameters: frozen dataclasses in SI units and the HMX preset.

Every field carries its unit, its allowed range and its source in the dataclass
field metadata (``dataclasses.fields(HMX.compaction)[0].metadata``).  The defaults are
the granular-HMX values of the thesis (Jogi, LSU MSc thesis 2003: Table 4.1,
Appendices 1 and 2, and the MATLAB listing of Appendix 3), so ``Material()`` is the
HMX preset :data:`HMX`.  The solid's equation of state is any
:class:`~femhotspot.eos.SolidEOSBase` (the thesis' Hayes EOS by default, or a
:class:`~femhotspot.eos.MieGruneisenEOS`); the run configuration and TOML files are in
:mod:`femhotspot.config`.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass, field
from typing import Any

from .._fields import INF as _INF
from .._fields import Validated as _Validated
from .._fields import param as _p
from ..eos import EOS_KINDS, HayesEOS, MieGruneisenEOS, SolidEOSBase
from ..errors import InputError
from .kinetics import INERT, Kinetics, resolve_kinetics
from .sizes import GrainSizes

__all__ = [
    "SolidEOS",
    "HayesEOS",
    "MieGruneisenEOS",
    "Compaction",
    "GrainProperties",
    "Material",
    "HMX",
    "MATERIALS",
    "resolve_material",
    "check_section",
    "check_keys",
]

#: The thesis' solid EOS (the Hayes EOS); kept under its historical name.
SolidEOS = HayesEOS

@dataclass(frozen=True)
class Compaction(_Validated):
    """Compaction relations of the granular solid (thesis Appendix 2, eq. 3.5).

    Attributes
    ----------
    sigma0 : float
        Intergranular stress scale; 6.0 MPa replaces the quasi-static 2.3 MPa to fit
        the dynamic data of Sheffield et al. [Pa].
    kap : float
        Elastic volume-fraction limit of h(phie) [-].
    fp : float
        Free-pour solid volume fraction [-].
    cf : float
        Slope of the equilibrium no-load fraction f(phi) = fp + cf (phi - fp) [-].
    muc : float
        Compaction viscosity [kg/(m s)].
    """

    _section = "compaction"
    sigma0: float = _p(6.0e6, "Pa", 0, _INF, "App. 2 (modified from 2.3 MPa)",
                       "intergranular stress scale")
    kap: float = _p(0.03, "-", 0, 1, "App. 2", "elastic volume-fraction limit")
    fp: float = _p(0.655, "-", 0, 1, "Table 4.1; App. 2", "free-pour volume fraction")
    cf: float = _p(0.913, "-", 0, 1, "App. 2", "slope of f(phi)")
    muc: float = _p(100.0, "kg/(m s)", 0, _INF, "Table 4.1", "compaction viscosity")


@dataclass(frozen=True)
class GrainProperties(_Validated):
    """Grain, contact and thermal properties of the localization model (thesis 3.3).

    Attributes
    ----------
    R0 : float or GrainSizes
        Initial grain radius [m], or a distribution of radii
        (:class:`~femhotspot.material.sizes.GrainSizes`; a TOML table
        ``{radii = [...], mass_fractions = [...]}`` is read as one): each size class then
        has its own hot spot (:mod:`femhotspot.material.sizes`).
    gamma : float
        Contacts per grain [-].
    E : float
        Young's modulus of the solid [Pa].
    nu : float
        Poisson's ratio [-].
    Y : float
        Yield strength [Pa].
    k : float
        Thermal conductivity [W/(m K)] (listing, Appendix 3).
    Tm : float
        Melting temperature at atmospheric pressure [K].
    qm : float
        Latent heat of fusion [J/kg].
    pc_factor : float
        Contact-centre stress at the onset of plasticity, Pc = pc_factor Y [-].
    flow_factor : float
        Plastic flow stress PY = flow_factor Y [-].
    """

    _section = "grain"
    R0: float | GrainSizes = _p(
        25e-6, "m", 0, _INF, "Table 4.1", "initial grain radius",
        calibrated=(1e-6, 500e-6, "the grain sizes of granular HMX beds in "
                    "compaction and ignition studies, micron to sub-millimetre; "
                    "larger grains are not a continuum on the compaction "
                    "zone's scale"), distribution=True)
    gamma: float = _p(12.0, "-", 2, _INF, "Table 4.1", "contacts per grain", lo_open=False)
    E: float = _p(24e9, "Pa", 0, _INF, "Table 4.1", "Young's modulus")
    nu: float = _p(0.2, "-", -1, 0.5, "Table 4.1", "Poisson's ratio")
    Y: float = _p(0.37e9, "Pa", 0, _INF, "Table 4.1", "yield strength")
    k: float = _p(0.502, "W/(m K)", 0, _INF, "App. 3 listing", "thermal conductivity")
    Tm: float = _p(520.0, "K", 0, _INF, "Section 3.3.4; Table 4.1", "melting temperature")
    qm: float = _p(0.22e6, "J/kg", 0, _INF, "Section 3.3.4; Table 4.1", "latent heat")
    pc_factor: float = _p(1.6, "-", 0, _INF, "Section 3.3.2 (Hertz, onset of plasticity)",
                          "Pc / Y")
    flow_factor: float = _p(3.0, "-", 0, _INF, "Section 3.3.2", "PY / Y")

    def __post_init__(self) -> None:
        if isinstance(self.R0, dict):
            object.__setattr__(self, "R0", GrainSizes.from_dict(self.R0))
        super().__post_init__()

    @property
    def sizes(self) -> GrainSizes | None:
        """The grain-size distribution, or None for one radius."""
        return self.R0 if isinstance(self.R0, GrainSizes) else None

    def size_class(self, i: int) -> GrainProperties:
        """These properties with the single radius of size class ``i`` (the radius
        itself, class 0, for one radius)."""
        if self.sizes is None:
            if i != 0:
                raise IndexError(i)
            return self
        return dataclasses.replace(self, R0=self.sizes.radii[i])


@dataclass(frozen=True)
class Material:
    """A granular material: solid EOS, compaction relations, grain properties and the
    grain's decomposition kinetics (:class:`~femhotspot.material.kinetics.Kinetics`, inert by
    default; a preset name such as ``"henson"`` is accepted)."""

    solid: SolidEOSBase = field(default_factory=HayesEOS)
    compaction: Compaction = field(default_factory=Compaction)
    grain: GrainProperties = field(default_factory=GrainProperties)
    kinetics: Kinetics = field(default=INERT)

    def replace(self, **changes: Any) -> Material:
        """Return a copy with ``section__key=value`` or whole-section changes.

        Examples
        --------
        >>> m = HMX.replace(compaction__muc=50.0, grain__R0=50e-6)
        """
        sections: dict[str, dict[str, Any]] = {}
        whole: dict[str, Any] = {}
        for key, value in changes.items():
            if "__" in key:
                sec, name = key.split("__", 1)
                sections.setdefault(sec, {})[name] = value
            else:
                whole[key] = value
        merged = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for key in whole:
            owner = [sec for sec, v in merged.items() if dataclasses.is_dataclass(v)
                     and key in [f.name for f in dataclasses.fields(v)]]
            if key not in merged and owner:
                raise InputError(f"Material.replace({key}=...): '{key}' is a field of "
                                 f"[{owner[0]}], not a section; write "
                                 f"{owner[0]}__{key}=... (section__key)")
            check_section(key, merged)
        merged.update(whole)
        for sec, kv in sections.items():
            check_keys(sec, kv, type(merged[check_section(sec, merged)]))
            merged[sec] = dataclasses.replace(merged[sec], **kv)
        return Material(**merged)

    def __post_init__(self) -> None:
        object.__setattr__(self, "kinetics", resolve_kinetics(self.kinetics))
        kinds = {"solid": (SolidEOSBase, "femhotspot.HayesEOS or femhotspot.MieGruneisenEOS"),
                 "compaction": (Compaction, "femhotspot.Compaction"),
                 "grain": (GrainProperties, "femhotspot.GrainProperties")}
        for name, (cls, what) in kinds.items():
            value = getattr(self, name)
            if not isinstance(value, cls):
                raise InputError(f"material {name} must be a {what}, got "
                                 f"{type(value).__name__} ({value!r}); build one, e.g. "
                                 f"HMX.replace({name}=...)")
        if not isinstance(self.solid, HayesEOS) and self.compaction == Compaction():
            import warnings

            from ..errors import ExtrapolationWarning

            # sigma0 was tuned (2.3 -> 6 MPa) against dynamic data with the Hayes solid;
            # another solid changes the waves those parameters were tuned with
            warnings.warn(ExtrapolationWarning(
                f"the solid is a {type(self.solid).__name__} but the compaction "
                "parameters are the thesis' (sigma0, kap, muc fitted with its Hayes "
                "solid): the combination is not calibrated; fit them to your data or "
                "accept that the result extrapolates the model"), stacklevel=3)


#: The granular-HMX preset of the thesis (Table 4.1, Appendices 1-2, listing).
HMX = Material()

#: Named material presets (``material="HMX"`` anywhere a Material is expected).
MATERIALS: dict[str, Material] = {"HMX": HMX}


def resolve_material(material: Any) -> Material:
    """A :class:`Material`, or the preset that a name in :data:`MATERIALS` names."""
    if isinstance(material, Material):
        return material
    if isinstance(material, str):
        if material in MATERIALS:
            return MATERIALS[material]
        near = difflib.get_close_matches(material, list(MATERIALS), n=1, cutoff=0.3)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise InputError(f"material = {material!r} is not a preset{hint} Presets: "
                         f"{', '.join(MATERIALS)}; or pass a femhotspot.Material")
    raise InputError(f"material must be a femhotspot.Material or a preset name "
                     f"({', '.join(MATERIALS)}), got {type(material).__name__}")


def check_section(sec: str, valid: Any) -> str:
    """``sec`` if it is one of ``valid``; else an InputError naming the nearest one."""
    if sec not in valid:
        near = difflib.get_close_matches(sec, list(valid), n=1)
        hint = f"; did you mean [{near[0]}]?" if near else ""
        raise InputError(f"unknown section [{sec}]{hint} Valid sections: "
                         f"{', '.join(valid)}")
    return sec


def check_keys(sec: str, kv: dict[str, Any], cls: type) -> None:
    """Refuse keys that ``cls`` does not have, naming the nearest valid key."""
    names = [f.name for f in dataclasses.fields(cls)]
    for key in kv:
        if key not in names:
            # a wrong case first (wave.d for wave.D), then the nearest spelling
            near = [n for n in names if n.lower() == key.lower()] or \
                difflib.get_close_matches(key, names, n=1, cutoff=0.5)
            hint = f"; did you mean '{sec}.{near[0]}'?" if near else ""
            others = ""
            if sec == "solid":
                alt = [k for k, c in EOS_KINDS.items()
                       if key in [f.name for f in dataclasses.fields(c)]]
                if alt:
                    others = f" ('{key}' belongs to solid.eos = '{alt[0]}')"
            raise InputError(f"unknown key '{sec}.{key}'{hint}{others} Valid keys of "
                             f"[{sec}]: {', '.join(names)}")
