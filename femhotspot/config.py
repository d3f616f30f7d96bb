"""Run configuration: what to solve and how, layered TOML files and overrides.

Configuration is layered (defaults -> TOML file -> ``section.key=value``
overrides), and the fully resolved :class:`RunConfig` can be written back as
TOML next to every output so that a run can be reproduced.  The physical parameters
are in :mod:`femhotspot.material.params`; the ``[solid]`` section's ``eos`` key selects the
equation of state (``"hayes"``, the default, or ``"mie-gruneisen"``).
"""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from ._fields import INF as _INF
from ._fields import Validated as _Validated
from ._fields import choice as _c
from ._fields import param as _p
from .checks import parse_boundary_spec
from .eos import EOS_KINDS, HayesEOS, SolidEOSBase
from .errors import InputError
from .material.kinetics import INERT, Kinetics, resolve_kinetics
from .material.params import (
    Compaction,
    GrainProperties,
    Material,
    check_keys,
    check_section,
    resolve_material,
)


def _optional(unit: str, lo: float, hi: float, doc: str, integer: bool = False) -> Any:
    """An optional numeric field (None = the solver's own default)."""
    return field(default=None, metadata={"unit": unit, "range": (lo, hi, True, True),
                                         "optional": True, "source": "", "doc": doc,
                                         "integer": integer})


__all__ = [
    "setting_unit",
    "WaveSettings",
    "BulkNumerics",
    "HotspotNumerics",
    "PistonSettings",
    "RunConfig",
    "load_material",
    "save_material",
    "load_config",
    "save_config",
    "apply_overrides",
    "parse_value",
]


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
        Omega = muc / (rhos0 D^2 mut), ratio of relaxation rates of phi and phit [-],
        referred to the wave's own speed D unless ``omega_speed`` is set.
    omega_speed : float or None
        The wave speed that ``omega`` refers to [m/s]: mut = muc / (rhos0
        omega_speed^2 omega) is then the relaxation time of every wave (both waves of
        a two-wave structure, every speed of a sweep, the transient run).  A two-wave
        structure needs this or ``mut``.
    mut : float or None
        The no-load relaxation time [s] itself, instead of ``omega`` (give one of them:
        with a non-default omega or with omega_speed it is refused as contradictory).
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
    omega_speed: float | None = _optional("m/s", 0, _INF, "wave speed omega refers to")
    mut: float | None = _optional("s", 0, _INF, "no-load relaxation time")

    def __post_init__(self) -> None:
        super().__post_init__()
        if (self.D is None) == (self.up is None):
            raise InputError("wave: give exactly one of wave.D [m/s] and wave.up [m/s] "
                             "(set the other to none/omit it)")
        if self.mut is not None and (self.omega_speed is not None or self.omega != 1e4):
            raise InputError(f"wave: mut = {self.mut:g} s contradicts omega = "
                             f"{self.omega:g}" + (f" at omega_speed = {self.omega_speed:g} "
                                                  "m/s" if self.omega_speed else "")
                             + "; give the relaxation time one way: wave.mut [s], or "
                             "wave.omega [-] with wave.omega_speed [m/s]")

    def omega_for(self, D: float | None, material: Any) -> float:
        """Omega [-] of a wave of speed ``D`` [m/s] (None: a two-wave structure, which
        needs ``omega_speed`` or ``mut``; :func:`femhotspot.material.scaling.omega_from`)."""
        from .material.scaling import omega_from

        return omega_from(None if self.mut is not None else self.omega, self.omega_speed,
                          self.mut, D, material)


@dataclass(frozen=True)
class BulkNumerics(_Validated):
    """Numerical settings of the bulk integration (see :mod:`femhotspot.steady.bulk`).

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
    reference_fraction : float
        The wave's reference point: where phi has completed this fraction of its rise
        [-].  Zone length, ignition time and the positions of ``summary()`` are measured
        from it, so that they do not depend on ``head_perturbation`` (which only
        translates a subsonic structure); a subsonic head perturbation is capped at a
        tenth of this level of the rise so that the reference lies inside the wave.
    end_tolerance : float
        Integration stops where phi is within end_tolerance (phi_end - phi0) of the
        end state [-].
    max_nfev : int
        Bound on right-hand-side evaluations of the whole integration (a typical wave
        needs 3-4 thousand); past it the solve stops with an error that says where [-].
    max_seconds : float
        Wall-time bound of the integration [s] (checked every 1024 evaluations).
    """

    _section = "bulk"
    method: str = _c("BDF", ("BDF", "Radau"), "stiff solve_ivp method")
    rtol: float = _p(1e-10, "-", 0, 1e-2, "", "relative tolerance")
    atol: float = _p(1e-13, "-", 0, 1e-2, "", "absolute tolerance")
    head_perturbation: float = _p(1e-4, "-", 0, 1e-2, "App. 3 listing (phi0 + 1e-4)",
                                  "head perturbation of phi (subsonic)")
    zone_fraction: float = _p(0.999, "-", 0, 1, "", "fraction of the phi rise")
    reference_fraction: float = _p(0.01, "-", 0, 0.5, "",
                                   "phi-rise level of the reference point")
    end_tolerance: float = _p(1e-7, "-", 0, 1e-2, "", "stop criterion")
    max_nfev: int = _p(2_000_000, "-", 100, 10**9, "", "evaluation budget", lo_open=False)
    max_seconds: float = _p(600.0, "s", 0, 1e7, "", "wall-time budget")


@dataclass(frozen=True)
class HotspotNumerics(_Validated):
    """Numerical settings of the grain (hot-spot) model (see :mod:`femhotspot.steady.coupling`).

    Attributes
    ----------
    model : str
        ``"fem"`` (scikit-fem), ``"fd"`` (thesis finite differences), ``"none"``, or
        ``"custom"``: a radial model object passed to the solver (``solve_wave(grain=
        model)``), which this setting only records.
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
    melting_law : str
        ``"constant"`` (default: Tm = grain.Tm, as the thesis) or ``"lindemann"``: Tm
        rises with the local solid density by Lindemann's law with the solid EOS's
        Grueneisen coefficient (:func:`femhotspot.grain.enthalpy.lindemann_tm`; 597 K
        at rhos/rhos0 = 1.1 for HMX).  Steady march only.
    heat_capacity : str
        ``"constant"`` (default: solid.Cv, the thesis and the Hayes EOS) or
        ``"hmx-eoslib"``: beta-HMX's Cv(T) from LANL EOSlib (971 J/(kg K) at 300 K, 1660
        at 1000 K; :data:`femhotspot.grain.enthalpy.HEAT_CAPACITIES`), in the grain's
        heat equation only: the bulk EOS keeps its constant Cv, so the grain receives
        the bulk's thermal *energy* (the ledger closes in energy) and turns it into its
        own temperature.  Steady march, piston and hotspot_ignition; the compiled march
        covers the constant law only (a Cv(T) march runs on numpy).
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
    max_seconds : float
        Wall-time bound of the grain march [s]; past it the march stops with an error
        that says where.
    diffusion_fraction : float
        Step criterion: a step's diffusion time is below this fraction of the hot
        spot's own conduction time s_h^2 [-].
    growth_limit : float
        Step criterion: s_h^3 grows by less than this fraction per step [-].
    refine_passes : int
        Passes of step splitting before the march gives up refining (with a
        :class:`~femhotspot.errors.RefinementWarning` and ``refinement_met = False``) [-].
    max_steps : int
        Largest number of march steps the refinement may create [-].
    variant : str
        ``"corrected"`` (default) or ``"listing"``: the finite-difference model with the
        Appendix 3 listing's own choices (centre node T'' instead of 3 T'', unscaled
        nodal deposit, the whole compressive work as heat, supersonic sources divided by
        the post-shock density ratio), to reproduce and explain the thesis' numbers.
    mapping : str
        How the contact radius rc(xi) maps onto the grain model's sphere, which keeps
        the head radius r0(0): ``"mass"`` heats the fraction s_h = rc / r0(xi) of it
        (the hot spot's share of the sphere's *mass*, which the incompressible,
        mass-conserving sphere must keep); ``"head"`` heats s_h = rc / r0(0), the
        listing's choice (``rnotgran = rnot(i)``), which compares the current contact
        radius with the undeformed sphere and so under-estimates the heated fraction
        as the grains compress (a smaller, hotter hot spot).  ``"auto"`` (default) is
        ``"head"`` for ``variant = "listing"`` and ``"mass"`` otherwise.
    dwell : float
        With reacting kinetics: time for which the grain model continues at the end
        state after the compaction zone, with no bulk sources, so that ignition delays
        longer than the zone transit are caught [s].
    chem_dlnk : float
        Step control of the reacting grain: the largest rise of ln k (k the rate
        constant) that the reaction's own heat may cause at any node in one sub-step
        [-]; the error of the ignition time scales with it (second order).
    chem_dreacted : float
        Step control: the largest change of the reacted fraction at any node in one
        sub-step [-].
    ignition : str
        Ignition criterion of the reacting grain (:mod:`femhotspot.grain.reaction`):
        ``"local"`` (default: a node reacted >= ignition_threshold, 0.5), ``"mass"``
        (the localization sphere's reacted mass fraction >= ignition_threshold, default
        0.5) or ``"runaway"`` (the hottest node above ignition_threshold [K], which
        must be given).  "local" stays the default here, unlike
        :func:`femhotspot.hotspot_ignition`: the localization sphere is adiabatic and
        heated by plastic work all along, so the heat of a burnt node stays in the
        grain; every result reports the criterion it used.
    ignition_threshold : float
        Threshold of ``ignition`` in its unit ([-] for local and mass, [K] for
        runaway); 0 takes the criterion's default.
    """

    _section = "hotspot"
    model: str = _c("fem", ("fem", "fd", "none", "custom"), "grain model")
    element: str = _c("P1", ("P1", "P2"), "Lagrange element")
    nr: int = _p(100, "-", 2, 100000, "Section 4.3.2.1 (Nr = 100)", "radial cells",
                 lo_open=False)
    mesh: str = field(default="uniform", metadata={
        "choices": ("uniform", "graded"), "path_ok": True, "unit": "",
        "doc": "mesh kind or meshio file"})
    grading: float = _p(2.0, "-", 1, 10, "", "grading exponent", lo_open=False)
    melting: bool = field(default=True, metadata={"doc": "isothermal melting", "unit": ""})
    melting_law: str = _c("constant", ("constant", "lindemann"), "melting temperature law")
    heat_capacity: str = _c("constant", ("constant", "hmx-eoslib"), "grain heat capacity")
    splitting: str = _c("strang", ("strang", "lie"), "operator splitting")
    scheme: str = _c("trbdf2", ("trbdf2", "euler"), "time scheme")
    dT_step: float = _p(5.0, "K", 0, 1e4, "", "source rise per step")
    refine: int = _p(1, "-", 1, 1000, "", "uniform step refinement", lo_open=False)
    nonlinear_tol: float = _p(1e-12, "-", 0, 1e-3, "", "enthalpy solve tolerance")
    n_store: int = _p(400, "-", 2, 10**7, "", "stored xi stations", lo_open=False)
    ledger_warn: float = _p(1e-6, "-", 0, 1, "", "ledger warning threshold (FE)")
    ledger_warn_fd: float = _p(1e-2, "-", 0, 1, "", "ledger warning threshold (FD)")
    max_seconds: float = _p(3600.0, "s", 0, 1e7, "", "wall-time budget")
    diffusion_fraction: float = _p(0.1, "-", 0, 10, "", "diffusion step criterion")
    growth_limit: float = _p(0.05, "-", 0, 10, "", "hot-spot growth step criterion")
    refine_passes: int = _p(6, "-", 1, 50, "", "refinement passes", lo_open=False)
    max_steps: int = _p(400_000, "-", 10, 10**8, "", "largest march step count",
                        lo_open=False)
    variant: str = _c("corrected", ("corrected", "listing"), "model variant")
    mapping: str = _c("auto", ("auto", "mass", "head"), "heated-fraction mapping")
    dwell: float = _p(0.0, "s", 0, 1e6, "", "grain dwell after the zone", lo_open=False)
    chem_dlnk: float = _p(0.05, "-", 0, 1, "", "reaction step control (ln k)")
    chem_dreacted: float = _p(0.02, "-", 0, 0.5, "", "reaction step control (reacted)")
    ignition: str = _c("local", ("local", "mass", "runaway"), "ignition criterion")
    ignition_threshold: float = _p(0.0, "", 0, 1e5, "", "ignition threshold (0: default)",
                                   lo_open=False)

    def __post_init__(self) -> None:
        if self.variant == "listing" and self.model != "fd":
            raise InputError("hotspot.variant = 'listing' reproduces the thesis' finite "
                             "differences; use it with hotspot.model = 'fd'")
        if not isinstance(self.melting, (bool, np.bool_)):
            raise InputError(f"hotspot.melting must be true or false, got {self.melting!r}")
        object.__setattr__(self, "melting", bool(self.melting))
        super().__post_init__()
        if self.ignition != "runaway" and self.ignition_threshold > 1:
            raise InputError(f"hotspot.ignition_threshold = {self.ignition_threshold:g} "
                             f"is a fraction [-] for hotspot.ignition = {self.ignition!r} "
                             "and must be in [0, 1] (0: the default 0.5); a temperature "
                             "[K] goes with ignition = 'runaway'")

    @property
    def heated_fraction(self) -> str:
        """The resolved mapping, ``"mass"`` or ``"head"``."""
        if self.mapping != "auto":
            return self.mapping
        return "head" if self.variant == "listing" else "mass"


@dataclass(frozen=True)
class PistonSettings(_Validated):
    """A transient piston run (:func:`femhotspot.solve_piston`), section ``[piston]``.

    A configuration is transient when ``t_end`` is set: the piston then moves at
    ``wave.up`` (``wave.D`` cannot name a piston run), with ``wave.phi0`` and
    ``wave.omega``, the material sections, ``hotspot.model / element / nr / melting``
    and ``[kinetics]``.  Unset optional fields take :func:`~femhotspot.solve_piston`'s
    defaults (bed length, cells per compaction length, omega's reference speed).  A
    steady configuration (``t_end`` unset) writes no ``[piston]`` table, so the identity
    of every steady sweep case is what it was before piston runs existed.

    Attributes
    ----------
    t_end : float or None
        End time [s]; None = a steady run.
    length : float or None
        Bed length [m].
    ncells : int or None
        Lagrangian cells.
    right : str
        Right boundary: "open", "wall", "free", or "traction:P" (a constant outside
        pressure [Pa]), "velocity:U" (a constant end speed [m/s]), "impedance:Z" (a
        dashpot [Pa s/m]; Z = rho c of a medium beyond the bed lets a wave of that
        impedance leave) (:mod:`femhotspot.transient.boundary`).
    snapshots : int
        Stored snapshots.
    grain : {"none", "fem", "fd"}
        A localization sphere in every cell.  Its own key, not ``hotspot.model``: the
        steady run's default (one FE sphere) would cost ncells spheres here; the spheres
        share ``hotspot.element`` and ``hotspot.melting`` with the steady model.
    nr : int
        Radial cells of each cell's sphere (``hotspot.nr`` is the steady run's).
    cfl, q_quad, q_lin : float
        CFL number and artificial-viscosity coefficients [-].
    grain_dT : float
        Largest hot-spot temperature rise per grain step [K].
    grain_dtau : float
        Largest grain step as a fraction of the hot spot's conduction time [-].
    relaxation : {"trapezoid", "euler"}
        Second-order (Strang, trapezoidal) or first-order relaxation step.
    q_limiter : bool
        Limit the artificial viscosity where the velocity is smooth.
    omega_speed, mut : float or None
        The older spelling of ``wave.omega_speed`` [m/s] and ``wave.mut`` [s], still
        read by piston runs; use the ``[wave]`` keys, which both solvers share.
    tension : float
        Tension cut-off: the largest tensile mixture stress the bed carries before its
        grains separate [Pa] (default 0: a granular bed carries none).
    rise : float or None
        Rise time [s] of the piston to ``wave.up`` along the smooth quintic ramp
        (:func:`femhotspot.transient.ramp`); unset or 0: an impulsive start, whose
        "wall heating" is hotter than any steady hot spot and can ignite the first
        parcels early (``femhotspot piston --rise``).
    stop_at_ignition : bool or None
        End a reacting run at the first snapshot after a parcel ignites (the
        ``stop_at_ignition`` of :func:`~femhotspot.solve_piston`; unset: False).
        ``rise`` and ``stop_at_ignition`` are written only when set, so piston sweep cases
        made before they existed keep their ids.
    up_table : tuple of (float, float) or None
        A piston history as rows (t [s], up [m/s]), linear between them (``femhotspot
        piston --up-table FILE.csv`` stores its table here, so that the run's
        config.toml reruns it); when set, the piston follows it instead of ``wave.up``.
    gas : {"air", "hmx-jwl"} or None
        A gas phase in the pores (:mod:`femhotspot.transient.gas`), by its equation of
        state; unset: the gas-free bed.  ``gas_density`` [kg/m3] and ``gas_pressure``
        [Pa] its initial state (unset: a vacuum); ``burn_rate`` [m/s] the surface burn of
        ignited parcels at ``burn_pressure`` [Pa] (unset: 1e9) with exponent ``burn_n``
        (unset: 1), r = burn_rate (Pg / burn_pressure)^burn_n (unset: no surface burn).
        Written only when set, as ``rise``.
    """

    _section = "piston"
    t_end: float | None = _optional("s", 0, 1.0, "end time (set: a transient run)")
    length: float | None = _optional("m", 0, 1e3, "bed length")
    ncells: int | None = _optional("-", 9, 2_000_001, "Lagrangian cells", integer=True)
    right: str = _c("open", ("open", "wall", "free", "traction:P", "velocity:U",
                             "impedance:Z"), "right boundary", check=parse_boundary_spec)
    snapshots: int = _p(200, "-", 2, 10**6, "", "stored snapshots", lo_open=False)
    cfl: float = _p(0.4, "-", 0, 1, "", "CFL number on the solid sound speed",
                    hi_open=False)
    q_quad: float = _p(1.0, "-", 0, 100, "", "quadratic artificial viscosity",
                       lo_open=False)
    q_lin: float = _p(0.3, "-", 0, 100, "", "linear artificial viscosity", lo_open=False)
    grain: str = _c("none", ("none", "fem", "fd"), "a localization sphere in every cell")
    nr: int = _p(50, "-", 2, 100000, "", "radial cells of each cell's sphere",
                 lo_open=False)
    grain_dT: float = _p(5.0, "K", 0, 1e4, "", "hot-spot rise per grain step")
    grain_dtau: float = _p(0.1, "-", 0, 100, "", "grain step / conduction time")
    relaxation: str = _c("trapezoid", ("trapezoid", "euler"), "relaxation scheme")
    q_limiter: bool = field(default=True, metadata={"doc": "limited viscosity", "unit": ""})
    omega_speed: float | None = _optional("m/s", 0, _INF, "wave speed omega refers to")
    mut: float | None = _optional("s", 0, _INF, "no-load relaxation time")
    tension: float = _p(0.0, "Pa", 0, 1e10, "", "tension cut-off", lo_open=False)
    rise: float | None = field(default=None, metadata={
        "optional": True, "unit": "s", "range": (0.0, 1.0, False, True), "source": "",
        "doc": "smooth rise time of the piston to wave.up (0: impulsive)", "integer": False})
    stop_at_ignition: bool | None = field(default=None, metadata={
        "optional": True, "unit": "", "doc": "end a reacting run after the first ignition"})
    up_table: tuple | None = field(default=None, metadata={
        "optional": True, "unit": "s, m/s",
        "doc": "piston history: rows (t [s], up [m/s]), instead of wave.up"})
    gas: str | None = field(default=None, metadata={
        "optional": True, "unit": "", "doc": "gas in the pores: air or hmx-jwl"})
    gas_density: float | None = field(default=None, metadata={
        "optional": True, "unit": "kg/m3", "range": (0.0, 1e4, False, True), "source": "",
        "doc": "initial pore gas density (0: a vacuum)", "integer": False})
    gas_pressure: float | None = field(default=None, metadata={
        "optional": True, "unit": "Pa", "range": (0.0, 1e10, False, True), "source": "",
        "doc": "initial pore gas pressure", "integer": False})
    burn_rate: float | None = _optional("m/s", 0, 1e5, "surface burn rate at burn_pressure")
    burn_pressure: float | None = _optional("Pa", 0, 1e12, "burn_rate's reference pressure")
    burn_n: float | None = field(default=None, metadata={
        "optional": True, "unit": "-", "range": (0.0, 2.0, False, False), "source": "",
        "doc": "surface burn's pressure exponent", "integer": False})

    def __post_init__(self) -> None:
        super().__post_init__()
        from .material.pores import gas_phase

        gas_phase(self.gas, self.gas_density, self.gas_pressure, self.burn_rate,
                  self.burn_pressure, self.burn_n)     # refuse bad gas keys here
        if self.stop_at_ignition is not None:
            if not isinstance(self.stop_at_ignition, (bool, np.bool_)):
                raise InputError(f"piston.stop_at_ignition = {self.stop_at_ignition!r} "
                                 "must be true or false")
            object.__setattr__(self, "stop_at_ignition", bool(self.stop_at_ignition))
        if self.up_table is None:
            return
        try:
            rows = tuple((float(t), float(u)) for t, u in self.up_table)
        except (TypeError, ValueError):
            raise InputError("piston.up_table must be rows of two numbers, (t [s], up "
                             "[m/s]), e.g. [[0.0, 0.0], [1e-7, 300.0]]") from None
        t = np.array([r[0] for r in rows])
        u = np.array([r[1] for r in rows])
        if len(rows) < 2 or not (np.all(np.isfinite(t)) and np.all(np.isfinite(u))) \
                or np.any(np.diff(t) <= 0) or np.any(u < 0) or t[0] < 0:
            raise InputError("piston.up_table needs at least two rows (t [s], up [m/s]) "
                             "with finite values, t >= 0 increasing and up >= 0")
        object.__setattr__(self, "up_table", rows)

    @property
    def transient(self) -> bool:
        """Whether the configuration is a piston run."""
        return self.t_end is not None


@dataclass(frozen=True)
class RunConfig:
    """Everything one run needs: material, wave, and numerical settings."""

    solid: SolidEOSBase = field(default_factory=HayesEOS)
    compaction: Compaction = field(default_factory=Compaction)
    grain: GrainProperties = field(default_factory=GrainProperties)
    wave: WaveSettings = field(default_factory=WaveSettings)
    bulk: BulkNumerics = field(default_factory=BulkNumerics)
    hotspot: HotspotNumerics = field(default_factory=HotspotNumerics)
    kinetics: Kinetics = field(default=INERT)
    piston: PistonSettings = field(default_factory=PistonSettings)

    def __post_init__(self) -> None:
        object.__setattr__(self, "kinetics", resolve_kinetics(self.kinetics))
        kinds = {"solid": SolidEOSBase, "compaction": Compaction, "grain": GrainProperties,
                 "wave": WaveSettings, "bulk": BulkNumerics, "hotspot": HotspotNumerics,
                 "kinetics": Kinetics, "piston": PistonSettings}
        for name, cls in kinds.items():
            value = getattr(self, name)
            if not isinstance(value, cls):
                raise InputError(f"RunConfig.{name} must be a {cls.__name__}, got "
                                 f"{type(value).__name__}")

    @property
    def material(self) -> Material:
        """The material part of the configuration."""
        return Material(solid=self.solid, compaction=self.compaction, grain=self.grain,
                        kinetics=self.kinetics)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Plain nested dict (TOML-ready: ``None`` values are left out)."""
        out: dict[str, dict[str, Any]] = {}
        for f in dataclasses.fields(self):
            if f.name == "piston" and not self.piston.transient:
                continue    # steady runs keep the TOML (and sweep case ids) they had
            sec = getattr(self, f.name)
            out[f.name] = _without_none(dataclasses.asdict(sec))
        if self.piston.transient and self.hotspot.nr == HotspotNumerics().nr:
            # a piston run's grid is piston.nr: one nr in its TOML, not two
            # (solve_piston_config refuses a hotspot.nr set beside it)
            out["hotspot"].pop("nr", None)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunConfig:
        """Build from a nested dict; unknown sections or keys raise InputError."""
        return _from_dict(cls, data)


_SECTION_TYPES = {f.name: f for f in dataclasses.fields(RunConfig)}


def _without_none(d: dict[str, Any]) -> dict[str, Any]:
    """``d`` without None values, nested tables too (TOML has no None); tuples become
    lists (a distribution's radii)."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if v is None:
            continue
        if isinstance(v, dict):
            v = _without_none(v)
        elif isinstance(v, tuple):
            v = list(v)
        out[k] = v
    return out


def _solid_class(kv: dict[str, Any]) -> type:
    """The EOS class a ``[solid]`` table asks for (key ``eos``, default ``"hayes"``)."""
    import difflib

    kind = kv.get("eos", "hayes")
    if kind not in EOS_KINDS:
        near = difflib.get_close_matches(str(kind), list(EOS_KINDS), n=1, cutoff=0.3)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise InputError(f"solid.eos = {kind!r} is not an equation of state{hint} "
                         f"Choose one of {', '.join(repr(k) for k in EOS_KINDS)}")
    return EOS_KINDS[kind]


def _section_class(sec: str, kv: dict[str, Any], default: type) -> type:
    return _solid_class(kv) if sec == "solid" else default


def _section_type(sec: str, kv: dict[str, Any], f: dataclasses.Field) -> type:
    """The dataclass of a section (fields with a plain default give its type)."""
    default = f.default_factory if f.default_factory is not dataclasses.MISSING \
        else type(f.default)
    return _section_class(sec, kv, default)  # type: ignore[arg-type]


def _coerce(cls: type, kv: dict[str, Any]) -> dict[str, Any]:
    """TOML has no None: the word ``none`` clears an optional field; ``[kinetics]``
    may start from a preset (``preset = "henson"``) and change some of its values."""
    out = dict(kv)
    if cls is Kinetics and "preset" in out:
        base = dataclasses.asdict(resolve_kinetics(out.pop("preset")))
        base.update(out)
        out = base
    if cls is WaveSettings and "up" in out and "D" not in out:
        out["D"] = None
    for f in dataclasses.fields(cls):
        if f.name in out and isinstance(out[f.name], str) and out[f.name].lower() == "none" \
                and f.metadata.get("optional"):
            out[f.name] = None
    return out


#: ``grain.d50``: the grain diameter [m], as the field quotes a bed ("a 100 um HMX"
#: means particles 100 um across); the model's parameter is the radius R0 = d50 / 2,
#: which is what is stored (and what config.toml writes back).
DIAMETER_KEY = "d50"


def _diameter_to_radius(kv: dict[str, Any], where: str) -> dict[str, Any]:
    """A ``[grain]`` table with ``d50`` [m] replaced by ``R0`` = d50 / 2 (both given,
    or a d50 that is not a positive number, is an InputError)."""
    if DIAMETER_KEY not in kv:
        return kv
    out = dict(kv)
    d = out.pop(DIAMETER_KEY)
    if "R0" in out and out["R0"] is not None:
        raise InputError(f"{where}: give grain.R0 (the radius [m]) or grain.d50 (the "
                         "diameter [m]), not both")
    if isinstance(d, bool) or not isinstance(d, (int, float)) or not (math.isfinite(d)
                                                                      and d > 0):
        raise InputError(f"{where}: grain.d50 = {d!r} must be a diameter > 0 [m] (e.g. "
                         "100e-6 for a 100 um bed; R0 = d50 / 2); a size distribution is "
                         "given by its radii, grain.R0 = {...}")
    out["R0"] = 0.5 * float(d)
    return out


def _from_dict(cls: type, data: dict[str, Any]) -> Any:
    if not isinstance(data, dict):
        raise InputError("a configuration must be a table of [section] tables")
    sections = {f.name: f for f in dataclasses.fields(cls)}
    kwargs = {}
    for sec, kv in data.items():
        check_section(sec, sections)
        if not isinstance(kv, dict):
            raise InputError(f"[{sec}] must be a table of key = value pairs")
        if sec == "grain":
            kv = _diameter_to_radius(kv, "[grain]")
        sec_cls = _section_type(sec, kv, sections[sec])
        check_keys(sec, {k: v for k, v in kv.items()
                         if not (sec_cls is Kinetics and k == "preset")}, sec_cls)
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
    except IsADirectoryError:
        raise InputError(f"configuration file {str(p)!r} is a folder; give the path of a "
                         "TOML file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{str(p)!r} is not valid TOML: {exc}") from None


def load_material(path: str | Path) -> Material:
    """Read a material (sections ``[solid]``, ``[compaction]``, ``[grain]``) from TOML."""
    return _from_dict(Material, _read_toml(path))


def _dump_toml(data: dict[str, Any], path: str | Path) -> None:
    import tomli_w

    from .files import atomic_write_bytes

    atomic_write_bytes(Path(path), tomli_w.dumps(data).encode())


def save_material(material: Material | str, path: str | Path) -> None:
    """Write a material (or the built-in one a name such as ``"HMX"`` names) as TOML,
    atomically."""
    material = resolve_material(material)
    data = {f.name: _without_none(dataclasses.asdict(getattr(material, f.name)))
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
    """Parse one override value as TOML (numbers, booleans, strings).

    A word that is not TOML stays a string: ``none`` is the string ``"none"``, which
    clears an optional field (``wave.D=none``) and is a valid choice elsewhere
    (``hotspot.model=none``).
    """
    t = text.strip()
    try:
        return tomllib.loads(f"v = {t}")["v"]
    except tomllib.TOMLDecodeError:
        return t


def apply_overrides(config: RunConfig, overrides: list[str] | tuple[str, ...]) -> RunConfig:
    """Apply ``section.key=value`` overrides to a configuration.

    Setting ``wave.D`` clears ``wave.up`` and vice versa, so that a single override
    switches between the two ways of naming a wave; setting ``solid.eos`` to another
    equation of state starts that section from the new EOS's defaults.
    """
    data = {sec: dict(kv) for sec, kv in config.to_dict().items()}
    for item in overrides:
        if not isinstance(item, str) or "=" not in item or "." not in item.split("=", 1)[0]:
            raise InputError(f"override {item!r} must look like section.key=value, "
                             "for example wave.D=800")
        lhs, rhs = item.split("=", 1)
        sec, key = lhs.strip().split(".", 1)
        check_section(sec, _SECTION_TYPES)
        value = parse_value(rhs)
        if sec == "solid" and key == "eos":
            if value != data["solid"].get("eos", "hayes"):
                _solid_class({"eos": value})
                data["solid"] = {}
        if sec == "kinetics" and key == "preset":
            data["kinetics"] = dataclasses.asdict(resolve_kinetics(value))
            continue
        if sec == "grain" and key == DIAMETER_KEY:
            # the diameter sets the radius (an override replaces an earlier R0)
            data.setdefault("grain", {})
            data["grain"]["R0"] = _diameter_to_radius({DIAMETER_KEY: value},
                                                      f"override {item!r}")["R0"]
            continue
        data.setdefault(sec, {})
        cls = _section_type(sec, data[sec], _SECTION_TYPES[sec])
        check_keys(sec, {key: None}, cls)
        if sec == "wave" and key in ("D", "up") and not (
                isinstance(value, str) and value.lower() == "none"):
            data["wave"]["up" if key == "D" else "D"] = None
        data[sec][key] = value
    return RunConfig.from_dict(data)


def setting_unit(key: str) -> str:
    """The unit of a setting ``section.key`` from its field's metadata ("" for a word,
    a flag or an unknown name; "-" for a dimensionless number)."""
    if "." not in key:
        return ""
    sec, field_name = key.split(".", 1)
    cfg = RunConfig()
    classes = {"wave": [type(cfg.wave)], "bulk": [type(cfg.bulk)],
               "hotspot": [type(cfg.hotspot)], "compaction": [type(cfg.compaction)],
               "grain": [type(cfg.grain)], "piston": [type(cfg.piston)],
               "solid": list(EOS_KINDS.values())}
    for cls in classes.get(sec, []):
        for f in dataclasses.fields(cls):
            if f.name == field_name:
                return f.metadata.get("unit", "")
    return ""
