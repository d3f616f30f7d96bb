"""WaveResult: the arrays of one solved wave, its headline numbers, lossless save/load."""

from __future__ import annotations

import dataclasses
import io as _io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..files import read_result_npz, save_result_npz

__all__ = ["WaveResult", "Diagnostics", "BULK_FIELDS", "GRAIN_FIELDS", "SUMMARY_UNITS"]

#: Unit of every key of :meth:`WaveResult.summary` ("-" for dimensionless, "" for
#: words and flags); written into summary.json and used for CSV headers and axes.
SUMMARY_UNITS = {
    "D": "m/s", "up": "m/s", "phi0": "-", "omega": "-", "muc": "kg/(m s)",
    "supersonic": "", "phi_end": "-", "phit_end": "-", "rhos_end": "kg/m3",
    "Ps_end": "Pa", "zone_length": "m", "zone_length_from_head": "m", "xi_reference": "m",
    "rc_end": "m", "r0_end": "m",
    "plastic_strain_end": "-", "hotspot_volume": "m3", "T_bulk_end": "K", "T_head": "K",
    "S_compaction_max": "W/m3", "T_peak": "K", "xi_T_peak": "m",
    "liquid_fraction_max": "-", "energy_error_max": "-", "T_grain_end_max": "K",
    "grain_model": "", "element": "", "nr": "-", "melting": "", "melting_law": "",
    "heat_capacity": "", "Tm_max": "K", "splitting": "",
    "scheme": "", "steps": "-", "mapping": "", "refinement_met": "",
    "kinetics": "", "rate_law": "", "ignited": "", "t_ignition": "s", "xi_ignition": "m",
    "t_ignition_from_head": "s", "xi_ignition_from_head": "m",
    "r_ignition": "m", "ignition_in": "", "reacted_max": "-", "dwell": "s",
    "ignition_criterion": "", "ignition_threshold": "-",
    "regime": "", "mut": "s", "D_precursor": "m/s", "phi_yield": "-", "u_yield": "m/s",
    "precursor_length": "m", "plateau_spread": "K", "heating": "",
}

#: Bulk arrays along xi (name -> unit).
BULK_FIELDS = {
    "xi": "m", "phi": "-", "phit": "-", "rhos": "kg/m3", "Ps": "Pa", "P": "Pa", "u": "m/s",
    "T_bulk": "K", "B": "J/kg", "n": "1/m3", "nc": "1/m3", "R": "m", "r0": "m", "rc": "m",
    "plastic_strain": "-", "S_compaction": "W/m3", "S_compression": "W/m3",
    "S_compression_work": "W/m3", "E_compaction": "J/kg", "E_compression": "J/kg",
    "E_compression_work": "J/kg", "t": "s",
}

#: Grain arrays (name -> unit); T, H, liquid_fraction are (len(grain_xi), len(grain_r)).
GRAIN_FIELDS = {
    "grain_xi": "m", "grain_r": "m", "T": "K", "H": "J/kg", "liquid_fraction": "-",
    "grain_energy_error": "-", "march_xi": "m", "march_T_max": "K",
    "march_liquid_fraction": "-", "march_energy_error": "-",
    "reacted": "-", "march_reacted_max": "-", "dwell_t": "s", "dwell_T_max": "K",
    "dwell_reacted_max": "-", "dwell_energy_error": "-",
}


@dataclass(frozen=True)
class Diagnostics:
    """What the solvers did for one wave (typed view of ``WaveResult.info``).

    Attributes
    ----------
    status : str
        ``"ok"``, or ``"warning"`` when the march stopped refining before every step met
        its criteria or the energy ledger exceeded its threshold.
    message : str
        Why the status is not ``"ok"`` (empty otherwise).
    bulk_nfev : int
        Right-hand-side evaluations of the bulk integration [-].
    bulk_points : int
        Output points of the bulk integration [-].
    bulk_seconds, seconds : float
        Wall time of the bulk solve and of the whole solve [s].
    grain_steps : int
        Steps of the grain march (0 without a grain model) [-].
    nonlinear_iterations : int
        Enthalpy Newton/relaxation iterations of the march [-].
    step_retries : int
        Grain steps split after a failed enthalpy solve [-].
    refinement_met : bool
        Every march step met the refinement criteria.
    ledger_error_max : float
        Largest relative ledger error (closes by construction: a solver check) [-].
    grain_seconds : float
        Wall time of the grain march [s].
    bulk_backend, grain_backend : str
        ``"numba"`` (compiled kernels) or ``"numpy"``; empty in files written before
        the kernels existed (and ``grain_backend`` without a grain model).
    """

    status: str
    message: str
    bulk_nfev: int
    bulk_points: int
    bulk_seconds: float
    seconds: float
    grain_steps: int = 0
    nonlinear_iterations: int = 0
    step_retries: int = 0
    refinement_met: bool = True
    ledger_error_max: float = 0.0
    grain_seconds: float = 0.0
    bulk_backend: str = ""
    grain_backend: str = ""

    @classmethod
    def from_info(cls, info: dict, result: Any = None) -> Diagnostics:
        """Build from a result's ``info`` dict (older files lack some keys)."""
        met = bool(info.get("refinement_met", True))
        ledger = float(info.get("ledger_error_max", 0.0))
        limit = math.inf
        cfg = getattr(result, "config", None)
        if cfg is not None and info.get("grain_model"):
            hs = cfg.hotspot
            limit = hs.ledger_warn_fd if info.get("grain_model") == "fd" else hs.ledger_warn
        msgs = []
        if not met:
            msgs.append("the grain march stopped refining before every step met its "
                        "criteria")
        if ledger > limit:
            msgs.append(f"the energy ledger error {ledger:.2e} exceeds its threshold "
                        f"{limit:g}")
        return cls(status="warning" if msgs else "ok", message="; ".join(msgs),
                   bulk_nfev=int(info.get("bulk_nfev", 0)),
                   bulk_points=int(info.get("bulk_points", 0)),
                   bulk_seconds=float(info.get("bulk_seconds", math.nan)),
                   seconds=float(info.get("seconds", math.nan)),
                   grain_steps=int(info.get("steps", 0)),
                   nonlinear_iterations=int(info.get("nonlinear_iterations", 0)),
                   step_retries=int(info.get("step_retries", 0)), refinement_met=met,
                   ledger_error_max=ledger,
                   grain_seconds=float(info.get("grain_seconds", 0.0)),
                   bulk_backend=str(info.get("bulk_backend", "")),
                   grain_backend=str(info.get("grain_backend", "")))


def _check_loaded(cls: type, arrays: dict, meta: dict, name: str) -> None:
    """Refuse a result file whose profiles do not share the xi axis or whose scalars
    are not numbers (a damaged or hand-edited file), naming what is wrong."""
    import numbers

    n = np.shape(arrays.get("xi"))
    for f in dataclasses.fields(cls):
        if f.default is not dataclasses.MISSING or \
                f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
            continue
        if "ndarray" in str(f.type):
            a = arrays.get(f.name)
            if a is None or np.shape(a) != n or len(n) != 1 or \
                    not np.issubdtype(np.asarray(a).dtype, np.number):
                raise InputError(f"{name} is damaged: its profile {f.name!r} has shape "
                                 f"{np.shape(a)}, not that of xi {n}; re-run the case to "
                                 "recreate it")
        elif f.name in meta:
            v = meta[f.name]
            want = bool if str(f.type) == "bool" else numbers.Real
            # a flag is no number (bool is an int to Python: D = true loaded as 1 m/s)
            if not isinstance(v, want) or (want is not bool and isinstance(v, bool)):
                raise InputError(f"{name} is damaged: {f.name!r} is {v!r}, not a "
                                 f"{'flag' if want is bool else 'number'}; re-run the "
                                 "case to recreate it")
            if f.name in _FINITE and not math.isfinite(v):
                raise InputError(f"{name} is damaged: {f.name!r} is {v!r}, not a finite "
                                 "number; re-run the case to recreate it")
    from ..files import check_result_arrays

    # the grain field on (grain_xi, grain_r), the march's records on march_xi, the
    # dwell's on dwell_t (an export of a grain T of the wrong shape failed in meshio)
    grid = ("grain_xi", "grain_r")
    check_result_arrays(name, arrays, {
        "grain_xi": (("grain_xi",), True, False), "grain_r": (("grain_r",), True, False),
        **{k: (grid, False, False) for k in ("T", "H", "liquid_fraction")},
        "reacted": (grid + ("...",), False, False),
        "march_xi": (("march",), True, False),
        **{k: (("march",), False, False) for k in ("march_T_max", "march_liquid_fraction",
                                                   "march_energy_error",
                                                   "march_reacted_max")},
        "dwell_t": (("dwell",), True, False),
        **{k: (("dwell",), False, False) for k in ("dwell_T_max", "dwell_reacted_max",
                                                   "dwell_energy_error")}})


#: Scalars of a WaveResult file that are always finite (a NaN D loaded and exported).
_FINITE = ("D", "up", "muc", "Csonic", "D_min")


@dataclass(frozen=True)
class WaveResult:
    """One steady compaction wave and (optionally) its grain-scale hot spots.

    Bulk arrays (length n, along xi; xi = 0 at the head, negative behind it):

    Attributes
    ----------
    xi : numpy.ndarray
        Position in the wave frame [m].
    phi, phit : numpy.ndarray
        Solid and no-load volume fractions [-].
    rhos : numpy.ndarray
        Solid density [kg/m3].
    Ps, P : numpy.ndarray
        Solid pressure and granular pressure phi Ps [Pa].
    u : numpy.ndarray
        Particle velocity in the lab frame [m/s].
    T_bulk : numpy.ndarray
        Bulk temperature [K].
    B : numpy.ndarray
        Compaction potential energy [J/kg].
    n, nc : numpy.ndarray
        Grain and localization-sphere number densities [1/m3].
    R, r0, rc : numpy.ndarray
        Grain, localization-sphere and hot-spot (localization-centre) radii [m].
    plastic_strain : numpy.ndarray
        (rc / r0)^3 [-].
    S_compaction, S_compression : numpy.ndarray
        Compaction dissipation and thermal compression heating rates per unit volume
        of the bed [W/m3].
    S_compression_work : numpy.ndarray
        The whole compressive work rate rho Ps d(1/rhos)/dt (the listing's "S_compression"),
        cold elastic energy included [W/m3].
    E_compaction, E_compression : numpy.ndarray
        Cumulative compaction and thermal compression heat per unit mass [J/kg].
    E_compression_work : numpy.ndarray
        Cumulative whole compressive work per unit mass, integral of Ps drhos / rhos^2
        (trapezoidal in rhos) [J/kg].
    t : numpy.ndarray
        Material time since the head [s].

    Grain arrays (None when the wave was solved with ``grain=None``):

    grain_xi : numpy.ndarray
        Stored stations [m] (subsampled; the station of the peak temperature is kept).
    grain_r : numpy.ndarray
        Radial nodes of the localization sphere, 0 at the contact [m].
    T, H, liquid_fraction : numpy.ndarray
        Grain temperature [K], specific enthalpy relative to Ts0 [J/kg] and liquid mass
        fraction [-] at (grain_xi, grain_r).
    grain_energy_error : numpy.ndarray
        Energy-ledger relative error at the stored stations [-].
    march_xi, march_T_max, march_liquid_fraction, march_energy_error : numpy.ndarray
        At every step of the march: position [m], peak grain temperature [K], liquid
        volume fraction of the sphere [-], ledger error [-].
    reacted, march_reacted_max : numpy.ndarray
        With reacting kinetics: reacted mass fraction at (grain_xi, grain_r) [-] and its
        largest value at every march step [-] (None when inert).  A reacting march stops
        at ignition (the inert bulk no longer describes the bed after it).
    dwell_t, dwell_T_max, dwell_reacted_max, dwell_energy_error : numpy.ndarray
        With ``hotspot.dwell`` > 0: the grain continued at the end state without
        sources: time since the head [s], hottest node [K], largest reacted fraction
        [-], ledger error [-].

    Scalars: ``D, up, phi0, omega, muc`` [m/s, m/s, -, -, kg/(m s)], ``supersonic``,
    ``Csonic``, ``D_min`` [m/s], ``zone_length`` [m] (from the reference point to where
    phi completed 99.9 % of its rise), ``xi_yield`` [m], ``xi_reference`` [m] (the
    reference point, where phi completed 1 % of its rise, behind the head at xi = 0;
    0 in files written before it existed, whose zone_length ran from the head),
    ``config`` (the resolved :class:`femhotspot.RunConfig`), ``info`` (a dict of solver
    diagnostics).

    The arrays keep the integration's origin, the head (xi = 0, t = 0); the positions
    and times of :meth:`summary` are measured from the reference point, which does not
    depend on the head perturbation (:mod:`femhotspot.steady.bulk`).
    """

    xi: np.ndarray
    phi: np.ndarray
    phit: np.ndarray
    rhos: np.ndarray
    Ps: np.ndarray
    P: np.ndarray
    u: np.ndarray
    T_bulk: np.ndarray
    B: np.ndarray
    n: np.ndarray
    nc: np.ndarray
    R: np.ndarray
    r0: np.ndarray
    rc: np.ndarray
    plastic_strain: np.ndarray
    S_compaction: np.ndarray
    S_compression: np.ndarray
    S_compression_work: np.ndarray
    E_compaction: np.ndarray
    E_compression: np.ndarray
    E_compression_work: np.ndarray
    t: np.ndarray
    D: float
    up: float
    phi0: float
    omega: float
    muc: float
    supersonic: bool
    Csonic: float
    D_min: float
    zone_length: float
    xi_yield: float
    xi_reference: float = 0.0
    regime: str = "single"
    mut: float | None = None
    D_precursor: float | None = None
    phi_yield: float | None = None
    precursor_length: float | None = None
    u_yield: float | None = None
    config: Any = field(repr=False, default=None)
    info: dict = field(repr=False, default_factory=dict)
    grain_xi: np.ndarray | None = field(repr=False, default=None)
    grain_r: np.ndarray | None = field(repr=False, default=None)
    T: np.ndarray | None = field(repr=False, default=None)
    H: np.ndarray | None = field(repr=False, default=None)
    liquid_fraction: np.ndarray | None = field(repr=False, default=None)
    grain_energy_error: np.ndarray | None = field(repr=False, default=None)
    march_xi: np.ndarray | None = field(repr=False, default=None)
    march_T_max: np.ndarray | None = field(repr=False, default=None)
    march_liquid_fraction: np.ndarray | None = field(repr=False, default=None)
    march_energy_error: np.ndarray | None = field(repr=False, default=None)
    reacted: np.ndarray | None = field(repr=False, default=None)
    march_reacted_max: np.ndarray | None = field(repr=False, default=None)
    dwell_t: np.ndarray | None = field(repr=False, default=None)
    dwell_T_max: np.ndarray | None = field(repr=False, default=None)
    dwell_reacted_max: np.ndarray | None = field(repr=False, default=None)
    dwell_energy_error: np.ndarray | None = field(repr=False, default=None)

    # ------------------------------------------------------------------ derived
    @property
    def diagnostics(self) -> Diagnostics:
        """The solver diagnostics as a typed record (:class:`Diagnostics`)."""
        return Diagnostics.from_info(self.info, self)

    @property
    def has_grain(self) -> bool:
        """True when the grain (hot-spot) model was solved."""
        return self.T is not None

    @property
    def S_compaction_mass(self) -> np.ndarray:
        """Compaction dissipation rate per unit mass [W/kg]."""
        return self.S_compaction / (self.phi * self.rhos)

    @property
    def S_compression_mass(self) -> np.ndarray:
        """Thermal compression heating rate per unit mass [W/kg]."""
        return self.S_compression / (self.phi * self.rhos)

    def to_xarray(self):
        """The wave as an :class:`xarray.Dataset` (needs xarray: ``femhotspot[data]``).

        Bulk arrays on the coordinate ``xi`` [m]; with a grain model the fields ``T``,
        ``H``, ``liquid_fraction`` (and ``reacted``) on (``grain_xi``, ``grain_r``) and
        the march's records on ``march_xi``.  Every variable has its ``units``
        attribute (CF's "1" for a dimensionless one); the summary's numbers are 0-d
        variables with their units (``ds["T_peak"]``), its words and flags the
        dataset's attributes, with the configuration as TOML (``config_toml``) and the
        whole summary as JSON (``summary_json``).  :func:`femhotspot.files.write_netcdf`
        writes it for any netCDF tool (NetCDF-4 with h5netcdf, else NetCDF-3).
        """

        from ..files import cf_units, optional_module, summary_dataset_parts

        xr = optional_module("xarray")
        coords = {"xi": ("xi", np.asarray(self.xi), {"units": "m",
                                                     "long_name": "position in the wave frame"})}
        data = {k: ("xi", np.asarray(getattr(self, k)), {"units": cf_units(u)})
                for k, u in BULK_FIELDS.items() if k != "xi" and getattr(self, k, None)
                is not None}
        if self.T is not None:
            coords["grain_xi"] = ("grain_xi", self.grain_xi, {"units": "m"})
            coords["grain_r"] = ("grain_r", self.grain_r, {"units": "m"})
            coords["march_xi"] = ("march_xi", self.march_xi, {"units": "m"})
            for k, u in GRAIN_FIELDS.items():
                v = getattr(self, k, None)
                if v is None or k in coords:
                    continue
                v = np.asarray(v)
                dims = (("grain_xi", "grain_r") if v.ndim == 2 else
                        ("march_xi",) if k.startswith("march_") else
                        ("grain_xi",) if v.size == self.grain_xi.size else None)
                if dims is not None:
                    data[k] = (dims, v, {"units": cf_units(u)})
        s = self.summary()
        scalars, attrs = summary_dataset_parts(s, SUMMARY_UNITS, {**coords, **data})
        data.update(scalars)
        if self.config is not None:
            import tomli_w

            attrs["config_toml"] = tomli_w.dumps(self.config.to_dict())
        attrs["summary_json"] = json.dumps(s, default=str)
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def __repr__(self) -> str:
        """One screen: the wave, its zone and, with a grain model, the hot spot (the
        arrays are attributes; ``summary()`` has every headline number)."""
        s = self.summary()
        kind = "supersonic" if self.supersonic else "subsonic"
        if self.regime == "elastic":
            kind += ", elastic: no plastic work"
        if self.regime == "two-wave":
            lines = [f"WaveResult: two waves, up = {self.up:.4f} m/s, phi0 = {self.phi0:g}: "
                     f"precursor D = {self.D_precursor:.4f} m/s to the yield state (phi "
                     f"{self.phi_yield:.5f}), plastic wave D = {self.D:.4f} m/s (omega "
                     f"{self.omega:.4g}, mut {self.mut:.3g} s)",
                     f"  plastic zone {1e3 * s['zone_length']:.4g} mm, precursor "
                     f"{1e3 * s['precursor_length']:.4g} mm (each from 1 % of its phi rise), "
                     f"phi_end {s['phi_end']:.5f}, Ps_end {s['Ps_end'] / 1e6:.4g} MPa, "
                     f"T_bulk_end {s['T_bulk_end']:.2f} K, {self.xi.size} xi points"]
        else:
            lines = [f"WaveResult: D = {self.D:.4f} m/s, up = {self.up:.4f} m/s ({kind}), "
                     f"phi0 = {self.phi0:g}, omega = {self.omega:g}",
                     f"  zone {1e3 * s['zone_length']:.4g} mm (from 1 % of the phi rise), "
                     f"phi_end {s['phi_end']:.5f}, Ps_end {s['Ps_end'] / 1e6:.4g} MPa, "
                     f"T_bulk_end {s['T_bulk_end']:.2f} K, {self.xi.size} xi points"]
        if self.T is not None:
            lines.append(f"  hot spot: T_peak {s['T_peak']:.2f} K, liquid fraction max "
                         f"{s['liquid_fraction_max']:.4g} ({s.get('grain_model')} "
                         f"{s.get('element')}, nr {s.get('nr')}), ledger "
                         f"{s['energy_error_max']:.1e}")
        if s.get("ignited") is not None:
            lines.append(f"  ignition ({s.get('ignition_criterion')}): "
                         + (f"at {1e9 * s['t_ignition']:.4g} ns" if s["ignited"] else "none"))
        return "\n".join(lines)

    def summary(self) -> dict[str, Any]:
        """Headline numbers (SI, temperatures in K).

        Keys: ``D, up, phi0, omega, supersonic, phi_end, phit_end, rhos_end, Ps_end,
        zone_length, zone_length_from_head, xi_reference, rc_end, r0_end,
        plastic_strain_end, hotspot_volume, T_bulk_end, regime, mut`` and, with a grain
        model, ``T_peak, xi_T_peak, liquid_fraction_max, energy_error_max`` and the grain
        settings.  A two-wave structure (``regime == "two-wave"``,
        :mod:`femhotspot.steady.twowave`): ``D`` is the plastic wave's (the slower),
        ``D_precursor`` the precursor's, ``phi_yield`` and ``u_yield`` the yield state
        between them, ``zone_length`` the plastic wave's (from its reference point),
        ``precursor_length`` the precursor's (from its own), ``plateau_spread`` [K] the
        bound on what a dwell on the plateau between the waves changes in ``T_peak``
        (None for one wave); an elastic wave (``regime == "elastic"``) says what heats it
        in ``heating``; with reacting kinetics ``ignited, t_ignition, xi_ignition`` (from the
        reference point), ``t_ignition_from_head, xi_ignition_from_head`` and the
        ``ignition_criterion`` with its ``ignition_threshold`` ([-], [K] for runaway).  Positions
        ``xi_*`` are measured from the reference point (negative behind it).
        """
        rc = float(self.rc[-1])
        out: dict[str, Any] = {
            "D": float(self.D), "up": float(self.up), "phi0": float(self.phi0),
            "omega": float(self.omega), "muc": float(self.muc),
            "supersonic": bool(self.supersonic),
            "phi_end": float(self.phi[-1]), "phit_end": float(self.phit[-1]),
            "rhos_end": float(self.rhos[-1]), "Ps_end": float(self.Ps[-1]),
            "zone_length": float(self.zone_length),
            "zone_length_from_head": float(self.zone_length - self.xi_reference),
            "xi_reference": float(self.xi_reference),
            "rc_end": rc, "r0_end": float(self.r0[-1]),
            "plastic_strain_end": float(self.plastic_strain[-1]),
            "hotspot_volume": 4.0 / 3.0 * np.pi * rc ** 3,
            "T_bulk_end": float(self.T_bulk[-1]),
            "T_head": float(self.T_bulk[0]),
            "S_compaction_max": float(np.max(self.S_compaction)),
            "regime": self.regime, "mut": self.mut,
            "D_precursor": self.D_precursor, "phi_yield": self.phi_yield,
            "u_yield": self.u_yield, "precursor_length": self.precursor_length,
        }
        if "heating" in self.info:
            out["heating"] = self.info["heating"]
        if self.has_grain:
            i = int(np.argmax(self.march_T_max))
            out.update({
                "T_peak": float(self.march_T_max[i]),
                "xi_T_peak": float(self.march_xi[i] - self.xi_reference),
                "liquid_fraction_max": float(np.max(self.march_liquid_fraction)),
                "energy_error_max": float(np.max(self.march_energy_error)),
                "T_grain_end_max": float(self.march_T_max[-1]),
                "plateau_spread": self.info.get("plateau_spread"),
            })
            for k in ("grain_model", "element", "nr", "melting", "melting_law",
                      "heat_capacity", "Tm_max", "splitting", "scheme",
                      "steps", "mapping", "refinement_met", "kinetics"):
                if k in self.info:
                    out[k] = self.info[k]
            if self.reacted is not None:
                if self.dwell_T_max is not None:
                    out["T_peak"] = max(out["T_peak"], float(np.max(self.dwell_T_max)))
                for k in ("ignited", "t_ignition", "xi_ignition", "r_ignition",
                          "ignition_in", "reacted_max", "dwell", "t_ignition_from_head",
                          "xi_ignition_from_head", "ignition_criterion",
                          "ignition_threshold", "rate_law"):
                    out[k] = self.info.get(k)
        return out

    # --------------------------------------------------------------- save/load
    def save(self, path: str | Path | _io.BytesIO) -> None:
        """Write a lossless ``.npz`` (atomically): every array and the metadata.

        ``path`` may also be a binary file object.
        """
        save_result_npz(self, path, "femhotspot.WaveResult")

    @classmethod
    def load(cls, path: str | Path | _io.BytesIO) -> WaveResult:
        """Read a result written by :meth:`save` (a path or a binary file object)."""
        from ..config import RunConfig

        arrays, meta, name = read_result_npz(path, "femhotspot.WaveResult")
        required = [f.name for f in dataclasses.fields(cls)
                    if f.default is dataclasses.MISSING
                    and f.default_factory is dataclasses.MISSING  # type: ignore[misc]
                    and f.name not in arrays and f.name not in meta and f.name != "config"]
        if required:
            raise InputError(f"{name} is damaged: it lacks {', '.join(required[:6])}"
                             f"{' ...' if len(required) > 6 else ''}; re-run the case to "
                             "recreate it")
        _check_loaded(cls, arrays, meta, name)
        kwargs: dict[str, Any] = {}
        for f in dataclasses.fields(cls):
            if f.name in arrays:
                kwargs[f.name] = arrays[f.name]
            elif f.name == "config":
                kwargs["config"] = (None if meta.get("config") is None
                                    else RunConfig.from_dict(meta["config"]))
            elif f.name in meta:
                kwargs[f.name] = meta[f.name]
        return cls(**kwargs)

