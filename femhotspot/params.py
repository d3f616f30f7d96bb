"""Parameters: frozen dataclasses in SI units, the HMX preset, TOML load/save.

Every field carries its unit, its allowed range and its source in the dataclass
field metadata (``dataclasses.fields(HMX.solid)[0].metadata``).  The defaults are
the granular-HMX values of the thesis (Jogi, LSU MSc thesis 2003: Table 4.1,
Appendices 1 and 2, and the MATLAB listing of Appendix 3), so ``Material()`` is the
HMX preset :data:`HMX`.

Configuration is layered (defaults -> TOML file -> ``section.key=value``
overrides), and the fully resolved :class:`RunConfig` can be written back as
TOML next to every output so that a run can be reproduced.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from .errors import InputError

__all__ = [
    "SolidEOS",
    "Compaction",
    "GrainProperties",
    "Material",
    "WaveSettings",
    "BulkNumerics",
    "HotspotNumerics",
    "RunConfig",
    "HMX",
    "load_material",
    "save_material",
    "load_config",
    "save_config",
    "apply_overrides",
    "parse_value",
]

_INF = math.inf


def _p(default: Any, unit: str, lo: float, hi: float, source: str, doc: str,
       lo_open: bool = True, hi_open: bool = True) -> Any:
    """A numeric field with unit, range (lo, hi) and source metadata."""
    return field(default=default, metadata={
        "unit": unit, "range": (lo, hi, lo_open, hi_open), "source": source, "doc": doc})


def _c(default: Any, choices: tuple, doc: str) -> Any:
    """A field that takes one of a fixed set of values."""
    return field(default=default, metadata={"choices": choices, "doc": doc, "unit": ""})


def _range_text(lo: float, hi: float, lo_open: bool, hi_open: bool) -> str:
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    return f"{left}{lo:g}, {hi:g}{right}"


class _Validated:
    """Mixin: validate every field against its metadata after construction."""

    _section = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            name = f"{self._section}.{f.name}" if self._section else f.name
            if "choices" in f.metadata:
                if value not in f.metadata["choices"] and not (
                        f.metadata.get("path_ok") and isinstance(value, str)):
                    raise InputError(
                        f"{name} = {value!r} is not allowed; choose one of "
                        f"{', '.join(repr(c) for c in f.metadata['choices'])}")
                continue
            rng = f.metadata.get("range")
            if rng is None:
                continue
            if value is None and f.metadata.get("optional"):
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InputError(f"{name} must be a number [{f.metadata['unit']}], "
                                 f"got {value!r}")
            lo, hi, lo_open, hi_open = rng
            ok = math.isfinite(value) and (value > lo if lo_open else value >= lo) and (
                value < hi if hi_open else value <= hi)
            if not ok:
                unit = f" [{f.metadata['unit']}]" if f.metadata["unit"] else ""
                raise InputError(
                    f"{name} = {value!r}{unit} is outside the allowed range "
                    f"{_range_text(*rng)}; set it inside that range "
                    f"(HMX default: {f.default!r})")


@dataclass(frozen=True)
class SolidEOS(_Validated):
    """Hayes equation of state of the pure solid (thesis Appendix 1), Ps0 = 0.

    Attributes
    ----------
    rhos0 : float
        Ambient solid density [kg/m3].
    Ts0 : float
        Ambient temperature [K].
    Cv : float
        Specific heat at constant volume, solid and liquid alike [J/(kg K)].
    gov : float
        rhos0 times the Grueneisen coefficient; Grueneisen = gov / rhos [kg/m3].
    akto : float
        First Hayes parameter (isothermal bulk modulus at ambient) [Pa].
    N : float
        Second Hayes parameter [-].
    """

    _section = "solid"
    rhos0: float = _p(1900.0, "kg/m3", 0, _INF, "Table 4.1", "ambient solid density")
    Ts0: float = _p(300.0, "K", 0, _INF, "Table 4.1", "ambient temperature")
    Cv: float = _p(1500.0, "J/(kg K)", 0, _INF, "Table 4.1; App. 1", "specific heat")
    gov: float = _p(2100.0, "kg/m3", 0, _INF, "Table 4.1; App. 1",
                    "rhos0 x Grueneisen coefficient")
    akto: float = _p(1.35e10, "Pa", 0, _INF, "Table 4.1; App. 1", "Hayes parameter akto")
    N: float = _p(9.8, "-", 1, _INF, "App. 1", "Hayes exponent N")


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
    R0 : float
        Initial grain radius [m].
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
    R0: float = _p(25e-6, "m", 0, _INF, "Table 4.1", "initial grain radius")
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


@dataclass(frozen=True)
class Material:
    """A granular material: solid EOS, compaction relations, grain properties."""

    solid: SolidEOS = field(default_factory=SolidEOS)
    compaction: Compaction = field(default_factory=Compaction)
    grain: GrainProperties = field(default_factory=GrainProperties)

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
        merged.update(whole)
        for sec, kv in sections.items():
            _check_keys(sec, kv, type(merged[_check_section(sec, merged)]))
            merged[sec] = dataclasses.replace(merged[sec], **kv)
        return Material(**merged)


@dataclass(frozen=True)
class WaveSettings(_Validated):
    """Which wave to solve.

    Attributes
    ----------
    phi0 : float
        Initial solid volume fraction, fp < phi0 < 1 [-].
    D : float or None
        Wave speed [m/s]; give exactly one of D and up.
    up : float or None
        Piston (end-state particle) speed [m/s].
    omega : float
        Omega = muc / (rhos0 D^2 mut), ratio of relaxation rates of phi and phit [-].
    """

    _section = "wave"
    phi0: float = _p(0.81, "-", 0, 1, "Section 4.4", "initial solid volume fraction")
    D: float | None = field(default=748.2, metadata={
        "unit": "m/s", "range": (0, _INF, True, True), "optional": True,
        "source": "Section 4.4.1", "doc": "wave speed"})
    up: float | None = field(default=None, metadata={
        "unit": "m/s", "range": (0, _INF, True, True), "optional": True,
        "source": "Section 4.4.1", "doc": "piston speed"})
    omega: float = _p(1e4, "-", 0, _INF, "Section 4.4", "relaxation-rate ratio Omega")

    def __post_init__(self) -> None:
        super().__post_init__()
        if (self.D is None) == (self.up is None):
            raise InputError("wave: give exactly one of wave.D [m/s] and wave.up [m/s] "
                             "(set the other to none/omit it)")


@dataclass(frozen=True)
class BulkNumerics(_Validated):
    """Numerical settings of the bulk integration (see :mod:`femhotspot.bulk`).

    Attributes
    ----------
    method : str
        Stiff solve_ivp method.
    rtol, atol : float
        Relative and absolute tolerances of solve_ivp on (phi, phit, E_c, E_p, t*).
    head_perturbation : float
        Subsonic waves only: phi at the head is phi0 + head_perturbation [-].
    zone_fraction : float
        Compaction-zone end: where phi has completed this fraction of its rise [-].
    end_tolerance : float
        Integration stops where phi is within end_tolerance (phi_end - phi0) of the
        end state [-].
    """

    _section = "bulk"
    method: str = _c("BDF", ("BDF", "Radau"), "stiff solve_ivp method")
    rtol: float = _p(1e-10, "-", 0, 1e-2, "", "relative tolerance")
    atol: float = _p(1e-13, "-", 0, 1e-2, "", "absolute tolerance")
    head_perturbation: float = _p(1e-4, "-", 0, 1e-2, "App. 3 listing (phi0 + 1e-4)",
                                  "head perturbation of phi (subsonic)")
    zone_fraction: float = _p(0.999, "-", 0, 1, "", "fraction of the phi rise")
    end_tolerance: float = _p(1e-7, "-", 0, 1e-2, "", "stop criterion")


@dataclass(frozen=True)
class HotspotNumerics(_Validated):
    """Numerical settings of the grain (hot-spot) model (see :mod:`femhotspot.coupling`).

    Attributes
    ----------
    model : str
        ``"fem"`` (scikit-fem), ``"fd"`` (thesis finite differences) or ``"none"``.
    element : str
        ``"P1"`` or ``"P2"`` Lagrange elements (FE only).
    nr : int
        Number of radial cells (elements or finite-difference intervals).
    mesh : str
        ``"uniform"``, ``"graded"`` or the path of a meshio-readable mesh file.
    grading : float
        Grading exponent of the ``"graded"`` mesh, r_i = (i / nr)^grading [-].
    melting : bool
        Isothermal melting at Tm with latent heat qm; False ignores melting.
    splitting : str
        ``"strang"`` (second order) or ``"lie"`` (first order).
    scheme : str
        ``"trbdf2"`` (L-stable, second order) or ``"euler"`` (backward Euler).
    dT_step : float
        Largest temperature rise the compaction source may add at the hot spot in
        one step [K].
    refine : int
        Split every step of the march into this many equal steps (time-convergence
        studies) [-].
    nonlinear_tol : float
        Relative residual of the enthalpy solve at each stage [-].
    n_store : int
        Number of xi stations at which the grain field is stored (plus the peak).
    ledger_warn : float
        Largest relative energy-ledger error of the FE model before a warning [-].
    ledger_warn_fd : float
        The same for the FD model, whose ledger error is O(h^2) by construction
        (8.7e-4 at nr = 100 for the 106 m/s wave) [-].
    variant : str
        ``"corrected"`` (default) or ``"listing"``: the finite-difference model with the
        Appendix 3 listing's own choices (centre node T'' instead of 3 T'', unscaled
        nodal deposit, the whole compressive work as heat, supersonic sources divided by
        the post-shock density ratio), to reproduce and explain the thesis' numbers.
    """

    _section = "hotspot"
    model: str = _c("fem", ("fem", "fd", "none"), "grain model")
    element: str = _c("P1", ("P1", "P2"), "Lagrange element")
    nr: int = _p(100, "-", 2, 100000, "Section 4.3.2.1 (Nr = 100)", "radial cells",
                 lo_open=False)
    mesh: str = field(default="uniform", metadata={
        "choices": ("uniform", "graded"), "path_ok": True, "unit": "",
        "doc": "mesh kind or meshio file"})
    grading: float = _p(2.0, "-", 1, 10, "", "grading exponent", lo_open=False)
    melting: bool = field(default=True, metadata={"doc": "isothermal melting", "unit": ""})
    splitting: str = _c("strang", ("strang", "lie"), "operator splitting")
    scheme: str = _c("trbdf2", ("trbdf2", "euler"), "time scheme")
    dT_step: float = _p(5.0, "K", 0, 1e4, "", "source rise per step")
    refine: int = _p(1, "-", 1, 1000, "", "uniform step refinement", lo_open=False)
    nonlinear_tol: float = _p(1e-12, "-", 0, 1e-3, "", "enthalpy solve tolerance")
    n_store: int = _p(400, "-", 2, 10**7, "", "stored xi stations", lo_open=False)
    ledger_warn: float = _p(1e-6, "-", 0, 1, "", "ledger warning threshold (FE)")
    ledger_warn_fd: float = _p(1e-2, "-", 0, 1, "", "ledger warning threshold (FD)")
    variant: str = _c("corrected", ("corrected", "listing"), "model variant")

    def __post_init__(self) -> None:
        if self.variant == "listing" and self.model != "fd":
            raise InputError("hotspot.variant = 'listing' reproduces the thesis' finite "
                             "differences; use it with hotspot.model = 'fd'")
        for name in ("nr", "n_store", "refine"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise InputError(f"hotspot.{name} must be an integer, got {value!r}")
        if not isinstance(self.melting, bool):
            raise InputError(f"hotspot.melting must be true or false, got {self.melting!r}")
        super().__post_init__()


@dataclass(frozen=True)
class RunConfig:
    """Everything one run needs: material, wave, and numerical settings."""

    solid: SolidEOS = field(default_factory=SolidEOS)
    compaction: Compaction = field(default_factory=Compaction)
    grain: GrainProperties = field(default_factory=GrainProperties)
    wave: WaveSettings = field(default_factory=WaveSettings)
    bulk: BulkNumerics = field(default_factory=BulkNumerics)
    hotspot: HotspotNumerics = field(default_factory=HotspotNumerics)

    @property
    def material(self) -> Material:
        """The material part of the configuration."""
        return Material(solid=self.solid, compaction=self.compaction, grain=self.grain)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Plain nested dict (TOML-ready: ``None`` values are left out)."""
        out: dict[str, dict[str, Any]] = {}
        for f in dataclasses.fields(self):
            sec = getattr(self, f.name)
            out[f.name] = {k: v for k, v in dataclasses.asdict(sec).items() if v is not None}
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunConfig:
        """Build from a nested dict; unknown sections or keys raise InputError."""
        return _from_dict(cls, data)


#: The granular-HMX preset of the thesis (Table 4.1, Appendices 1-2, listing).
HMX = Material()

_SECTION_TYPES = {f.name: f for f in dataclasses.fields(RunConfig)}


def _check_section(sec: str, valid: Any) -> str:
    if sec not in valid:
        near = difflib.get_close_matches(sec, list(valid), n=1)
        hint = f"; did you mean [{near[0]}]?" if near else ""
        raise InputError(f"unknown section [{sec}]{hint} Valid sections: "
                         f"{', '.join(valid)}")
    return sec


def _check_keys(sec: str, kv: dict[str, Any], cls: type) -> None:
    names = [f.name for f in dataclasses.fields(cls)]
    for key in kv:
        if key not in names:
            near = difflib.get_close_matches(key, names, n=1, cutoff=0.5)
            hint = f"; did you mean '{sec}.{near[0]}'?" if near else ""
            raise InputError(f"unknown key '{sec}.{key}'{hint} Valid keys of [{sec}]: "
                             f"{', '.join(names)}")


def _coerce(cls: type, kv: dict[str, Any]) -> dict[str, Any]:
    """TOML has no None; ints given for floats are accepted."""
    out = dict(kv)
    if cls is WaveSettings and "up" in out and "D" not in out:
        out["D"] = None
    for f in dataclasses.fields(cls):
        if f.name in out and isinstance(out[f.name], str) and out[f.name].lower() == "none" \
                and f.metadata.get("optional"):
            out[f.name] = None
    return out


def _from_dict(cls: type, data: dict[str, Any]) -> Any:
    sections = {f.name: f for f in dataclasses.fields(cls)}
    kwargs = {}
    for sec, kv in data.items():
        _check_section(sec, sections)
        if not isinstance(kv, dict):
            raise InputError(f"[{sec}] must be a table of key = value pairs")
        sec_cls = sections[sec].default_factory  # type: ignore[misc]
        _check_keys(sec, kv, sec_cls)
        kwargs[sec] = sec_cls(**_coerce(sec_cls, kv))
    return cls(**kwargs)


def _read_toml(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise InputError(f"configuration file {str(p)!r} does not exist; "
                         "give the path of a TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{str(p)!r} is not valid TOML: {exc}") from None


def load_material(path: str | Path) -> Material:
    """Read a material (sections ``[solid]``, ``[compaction]``, ``[grain]``) from TOML."""
    return _from_dict(Material, _read_toml(path))


def _dump_toml(data: dict[str, Any], path: str | Path) -> None:
    import tomli_w

    from .io import atomic_write_bytes

    atomic_write_bytes(Path(path), tomli_w.dumps(data).encode())


def save_material(material: Material, path: str | Path) -> None:
    """Write a material as TOML (atomically)."""
    data = {f.name: dataclasses.asdict(getattr(material, f.name))
            for f in dataclasses.fields(material)}
    _dump_toml(data, path)


def load_config(path: str | Path | None = None,
                overrides: list[str] | tuple[str, ...] = ()) -> RunConfig:
    """Resolve a run configuration: defaults, then a TOML file, then overrides.

    Parameters
    ----------
    path : str or Path, optional
        TOML file with any of the sections of :class:`RunConfig`.
    overrides : sequence of str
        ``"section.key=value"`` strings applied last (values parsed as TOML).

    Returns
    -------
    RunConfig
    """
    data = _read_toml(path) if path is not None else {}
    return apply_overrides(RunConfig.from_dict(data), overrides)


def save_config(config: RunConfig, path: str | Path) -> None:
    """Write the fully resolved configuration as TOML (atomically)."""
    _dump_toml(config.to_dict(), path)


def parse_value(text: str) -> Any:
    """Parse one override value as TOML (numbers, booleans, strings, ``none``)."""
    t = text.strip()
    if t.lower() == "none":
        return None
    try:
        return tomllib.loads(f"v = {t}")["v"]
    except tomllib.TOMLDecodeError:
        return t


def apply_overrides(config: RunConfig, overrides: list[str] | tuple[str, ...]) -> RunConfig:
    """Apply ``section.key=value`` overrides to a configuration.

    Setting ``wave.D`` clears ``wave.up`` and vice versa, so that a single override
    switches between the two ways of naming a wave.
    """
    data = {sec: dict(kv) for sec, kv in config.to_dict().items()}
    for item in overrides:
        if "=" not in item or "." not in item.split("=", 1)[0]:
            raise InputError(f"override {item!r} must look like section.key=value, "
                             "for example wave.D=800")
        lhs, rhs = item.split("=", 1)
        sec, key = lhs.strip().split(".", 1)
        _check_section(sec, _SECTION_TYPES)
        _check_keys(sec, {key: None}, _SECTION_TYPES[sec].default_factory)  # type: ignore[arg-type]
        value = parse_value(rhs)
        if sec == "wave" and key in ("D", "up") and value is not None:
            data["wave"]["up" if key == "D" else "D"] = None
        data[sec][key] = value
    return RunConfig.from_dict(data)
