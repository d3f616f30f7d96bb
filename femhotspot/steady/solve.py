"""The public entry points: :func:`solve_wave` (keywords) and :func:`solve` (a RunConfig).

The data flow is one way: parameters -> end state -> bulk wave (SciPy) ->
localization geometry and heat sources -> grain heating (operator-split march) ->
:class:`WaveResult`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from ..config import BulkNumerics, HotspotNumerics, RunConfig, WaveSettings
from ..errors import InputError, IntegrationError, NumericalError
from ..grain import RadialModel, grain_settings
from ..material.localization import geometry, volumetric_rates
from ..material.params import HMX, Material, resolve_material
from ..material.scaling import relaxation_time
from .bulk import BulkSolution, integrate_bulk
from .endstate import end_state
from .result import WaveResult

__all__ = ["solve_wave", "solve", "config_from_kwargs", "solve_bulk", "assemble", "Bulk"]


def config_from_kwargs(*, up: float | None = None, D: float | None = None, phi0: float = 0.81,
                       material: Material | str = HMX, omega: float | None = None,
                       omega_speed: float | None = None, mut: float | None = None,
                       muc: float | None = None, grain: Any = None,
                       element: str = "P1", nr: int = 100, melting: bool = True,
                       splitting: str = "strang", bulk: BulkNumerics | None = None,
                       hotspot: HotspotNumerics | None = None, kinetics: Any = None,
                       **hotspot_options: Any) -> RunConfig:
    """Build the :class:`RunConfig` that :func:`solve_wave` runs (same keywords)."""
    material = resolve_material(material)
    if muc is not None:
        material = material.replace(compaction__muc=muc)
    if kinetics is not None:
        material = material.replace(kinetics=kinetics)
    if D is None and up is None:
        raise InputError("give one of D (wave speed) [m/s] or up (piston speed) [m/s]")
    if mut is not None and (omega is not None or omega_speed is not None):
        raise InputError(f"solve_wave: mut = {mut!r} s and omega = {omega!r}"
                         + (f" (omega_speed = {omega_speed!r} m/s)" if omega_speed else "")
                         + " both given; give the relaxation time one way: mut [s], or "
                         "omega [-] with omega_speed [m/s]")
    wave = WaveSettings(phi0=phi0, D=D, up=up, omega=1e4 if omega is None else omega,
                        omega_speed=omega_speed, mut=mut)
    extra: dict[str, Any] = {}
    if isinstance(grain, RadialModel):
        # the configuration records what the object is; the object itself is passed on
        extra = grain_settings(grain)
        model, nr = extra.pop("model"), extra.pop("nr")
        element = extra.pop("element", element)
    else:
        model = "none" if grain is None else grain
    base = hotspot or HotspotNumerics()
    names = [f.name for f in dataclasses.fields(HotspotNumerics)]
    for key in hotspot_options:
        if key not in names:
            import difflib

            near = difflib.get_close_matches(key, names, n=1, cutoff=0.5)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise InputError(f"solve_wave: unknown option {key!r}{hint}; grain-model "
                             f"options are {', '.join(names)}")
    try:
        hs = dataclasses.replace(base, model=model, element=element, nr=nr, melting=melting,
                                 splitting=splitting, **{**extra, **hotspot_options})
    except TypeError as exc:
        names = [f.name for f in dataclasses.fields(HotspotNumerics)]
        raise InputError(f"solve_wave: {exc}; grain-model options are {', '.join(names)}"
                         ) from None
    return RunConfig(solid=material.solid, compaction=material.compaction,
                     grain=material.grain, wave=wave, bulk=bulk or BulkNumerics(), hotspot=hs,
                     kinetics=material.kinetics)


def solve_wave(*, up: float | None = None, D: float | None = None, phi0: float = 0.81,
               material: Material | str = HMX, omega: float | None = None,
               omega_speed: float | None = None, mut: float | None = None,
               muc: float | None = None,
               grain: Any = None, element: str = "P1", nr: int = 100,
               melting: bool = True, splitting: str = "strang",
               bulk: BulkNumerics | None = None, hotspot: HotspotNumerics | None = None,
               kinetics: Any = None, progress: bool = False,
               rate_law: Any = None,
               **hotspot_options: Any) -> WaveResult:
    """Solve one steady compaction wave and, optionally, its grain-scale hot spots.

    Every argument is a keyword: ``solve_wave(up=106.08)`` or ``solve_wave(D=748.2)``.

    Parameters
    ----------
    up : float, optional
        Piston speed [m/s] (give this or D).
    D : float, optional
        Wave speed [m/s].
    phi0 : float
        Initial solid volume fraction [-].
    material : Material or str
        Material parameters (default the HMX preset) or a preset name (``"HMX"``);
        change any with ``material.replace(section__key=value)``.
    omega : float, optional
        Omega = muc / (rhos0 D^2 mut), the relaxation-rate ratio [-] (default 1e4),
        referred to the wave's own speed D unless ``omega_speed`` is given.
    omega_speed : float, optional
        The wave speed [m/s] that ``omega`` refers to: the relaxation time is then
        mut = muc / (rhos0 omega_speed^2 omega), the same for every wave (as in
        :func:`femhotspot.solve_piston`).  A piston in the two-wave regime
        (u_yield < up < up_min) drives two waves of two speeds and needs this or
        ``mut``.
    mut : float, optional
        The no-load relaxation time [s] instead of ``omega`` (not with it).
    muc : float, optional
        Compaction viscosity [kg/(m s)]; default the material's (100).
    grain : {None, "fem", "fd"} or RadialModel
        Grain model: None for the bulk only, ``"fem"`` for scikit-fem radial
        elements, ``"fd"`` for the thesis' finite-difference method of lines, or a
        radial model object (``femhotspot.grain.FiniteElement(vertices, "P2")``, a
        :class:`~femhotspot.grain.RadialModel` of your own), marched as given; the
        configuration records its kind and cell count
        (:func:`femhotspot.grain.grain_settings`), and ``nr``/``element`` are then
        ignored.
    element : {"P1", "P2"}
        Lagrange element of the FE model.
    nr : int
        Radial cells of the localization sphere.
    melting : bool
        Isothermal melting at Tm with latent heat qm.
    splitting : {"strang", "lie"}
        Operator splitting of source and conduction per xi step.
    bulk : BulkNumerics, optional
        Bulk solver settings (method, rtol, atol, head perturbation, ...).
    hotspot : HotspotNumerics, optional
        Base grain-model settings; the keywords above override it.
    kinetics : Kinetics or str, optional
        Decomposition kinetics of the grain (a :class:`femhotspot.Kinetics` or a preset
        name such as ``"henson"``); default the material's (inert for HMX).  With
        reacting kinetics the result reports ignition (``summary()["ignited"]``, ...);
        ``dwell=...`` [s] continues the grains after the zone.
    progress : bool
        Show a tqdm progress bar over the grain march.
    rate_law : RateLaw, optional
        A decomposition law of one's own (:class:`femhotspot.grain.reaction.RateLaw`,
        e.g. a :class:`~femhotspot.grain.reaction.SequentialRate` of several steps) in
        place of the kinetics' Arrhenius law, with the kinetics' heat of reaction (they
        must not be inert; a grain model is needed).  A shipped law or a
        :class:`~femhotspot.grain.compiled.CompiledRate` runs compiled, a RateLaw
        subclass on numpy (``kinetics.law`` names a law in a configuration).
    **hotspot_options
        Any further :class:`HotspotNumerics` field (``mesh``, ``scheme``, ``dT_step``, ...).

    Returns
    -------
    WaveResult
        For a piston in the two-wave regime, both waves on one axis
        (``regime == "two-wave"``; :mod:`femhotspot.steady.twowave`); below the yield
        state's particle speed the single viscoelastic wave (``regime == "elastic"``).
    """
    cfg = config_from_kwargs(up=up, D=D, phi0=phi0, material=material, omega=omega,
                             omega_speed=omega_speed, mut=mut, muc=muc,
                             grain=grain, element=element, nr=nr, melting=melting,
                             splitting=splitting, bulk=bulk, hotspot=hotspot,
                             kinetics=kinetics, **hotspot_options)
    model = grain if isinstance(grain, RadialModel) else None
    return solve(cfg, progress=progress, grain_model=model, rate_law=rate_law, _stacklevel=3)


def solve(config: RunConfig, progress: bool = False, grain_model: RadialModel | None = None,
          _stacklevel: int = 2, rate_law: Any = None) -> WaveResult:
    """Solve the wave that a resolved :class:`RunConfig` describes.

    Parameters
    ----------
    config : RunConfig
    progress : bool
        Show a tqdm progress bar over the grain march.
    grain_model : RadialModel, optional
        A radial model object to march instead of the one ``config.hotspot`` builds
        (``config.hotspot.model`` is "custom" for a model of neither built-in kind).
    rate_law : RateLaw, optional
        A rate law object for the grains (as :func:`solve_wave`).
    """
    t_start = time.perf_counter()
    if rate_law is not None:
        from ..grain.reaction import check_rate_law

        check_rate_law(rate_law, config.material.kinetics.inert)
        if config.hotspot.model == "none":
            raise InputError("rate_law acts in the grains, and this run has none "
                             "(hotspot.model = 'none'): give grain='fem' or 'fd'")
    if config.hotspot.model == "custom" and grain_model is None:
        raise InputError("hotspot.model = 'custom' names a radial model passed as an "
                         "object: pass it (solve(config, grain_model=...) or "
                         "solve_wave(grain=<RadialModel>)), or set hotspot.model to "
                         "'fem' or 'fd'")
    bulk = solve_bulk(config)
    if config.grain.sizes is not None:
        from .bed import solve_classes

        return solve_classes(config, bulk, progress=progress, grain_model=grain_model,
                             stacklevel=_stacklevel + 1, t_start=t_start, rate_law=rate_law)
    return assemble(config, bulk, progress=progress, grain_model=grain_model,
                    stacklevel=_stacklevel + 1, t_start=t_start, rate_law=rate_law)


@dataclasses.dataclass
class Bulk:
    """The bulk part of a solve, shared by every grain-size class: the end state, the
    integrated wave (one wave or both of a two-wave structure), Omega and its cost."""

    end: Any
    sol: Any
    two: bool
    omega: float
    seconds: float


def solve_bulk(config: RunConfig) -> Bulk:
    """End state and bulk wave of ``config`` (nothing here depends on the grain radius)."""
    t_start = time.perf_counter()
    material = config.material
    w = config.wave
    es = end_state(D=w.D, up=w.up, phi0=w.phi0, material=material)
    two = es.regime == "two-wave" and es.precursor is not None
    given = w.omega_speed is not None or w.mut is not None
    if two and not given:
        from .endstate import single_wave_limit

        raise InputError(
            f"up = {es.up:g} m/s lies in the two-wave regime of phi0 = {w.phi0:g} "
            f"({es.precursor.u:.4f} < up < {single_wave_limit(w.phi0, material):.4f} m/s): "
            f"a precursor at {es.precursor.D:.2f} m/s and a plastic wave at {es.D:.2f} m/s."
            " Omega = muc / (rhos0 D^2 mut) needs the wave speed it refers to: give "
            f"omega_speed [m/s] (e.g. {es.precursor.D:.2f}, the slowest single wave's) or "
            "mut [s] (wave.omega_speed / wave.mut in a configuration file, --omega-speed / "
            "--mut on the command line)")
    omega = w.omega_for(es.D, material)
    if two:
        from .twowave import integrate_two_wave

        try:
            sol: Any = integrate_two_wave(end=es, phi0=w.phi0, material=material,
                                          omega=omega, numerics=config.bulk)
        except IntegrationError as exc:
            u_y = es.precursor.u
            gap = (es.up - u_y) / u_y
            if gap >= 0.01:
                raise
            # the plastic wave vanishes as up -> u_y and its structure grows without
            # bound: say so, rather than only what the integrator met (EL03)
            raise IntegrationError(
                f"{exc}; the plastic wave of up = {es.up:.10g} m/s, {gap:.2g} above the "
                f"yield speed u_y = {u_y:.10g} m/s, is nearly no wave: its jump vanishes "
                "and its structure grows without bound as up -> u_y (0.29 m at 16 m/s, "
                "65 m at 14.42 m/s); end_state(up=...) gives its end state, and the "
                "steady structure needs a faster piston (ignition-threshold starts at "
                "u_y + 2 % of the two-wave range)", xi=exc.xi,
                message=exc.message) from None
    else:
        sol = integrate_bulk(phi0=w.phi0, material=material, omega=omega,
                             numerics=config.bulk, end=es)
    return Bulk(end=es, sol=sol, two=two, omega=omega,
                seconds=time.perf_counter() - t_start)


class ClassBulk:
    """The bulk wave as one grain-size class sees it: its own material (its radius) and
    ``factor`` times the bed's compaction dissipation (the ``"surface"`` partition of
    :mod:`femhotspot.material.sizes`; the extra heat is thermal energy of the class).

    With ``factor == 1`` :meth:`thermal` returns the bulk's own arrays, so the class is
    bit for bit the single-size run of its radius.
    """

    def __init__(self, sol: Any, material: Material, factor: float = 1.0):
        self._sol, self.material, self.factor = sol, material, float(factor)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._sol, name)

    def thermal(self, xi: np.ndarray) -> dict[str, np.ndarray]:
        th = self._sol.thermal(xi)
        if self.factor != 1.0:
            extra = (self.factor - 1.0) * th["E_c"]
            th["T_bulk"] = th["T_bulk"] + extra / self.material.solid.Cv
            th["E_c"] = th["E_c"] + extra
        return th


def assemble(config: RunConfig, bulk: Bulk, progress: bool = False,
             grain_model: RadialModel | None = None, stacklevel: int = 2,
             t_start: float | None = None, factor: float = 1.0,
             rate_law: Any = None) -> WaveResult:
    """March the grains of ``config`` (one radius) through ``bulk`` and build the result.

    ``factor``: the share of the bed's compaction dissipation per unit mass this grain
    receives (1 but for a size class of the ``"surface"`` partition); ``rate_law``: a
    rate law object for the grains (:func:`solve_wave`).
    """
    t_start = time.perf_counter() if t_start is None else t_start
    _stacklevel = stacklevel     # the body's warnings point one frame up, at solve's caller
    material = config.material
    w = config.wave
    es, two, omega = bulk.end, bulk.two, bulk.omega
    sol = bulk.sol if factor == 1.0 and material == bulk.sol.material \
        else ClassBulk(bulk.sol, material, factor)
    t_bulk = bulk.seconds
    fields = _bulk_arrays(sol, material, factor)
    grain_part: dict[str, Any] = {}
    info: dict[str, Any] = {"bulk_nfev": sol.nfev, "bulk_points": int(sol.xi.size),
                            "bulk_seconds": t_bulk, "bulk_backend": sol.backend}
    if config.hotspot.model != "none":
        from .coupling import march

        keep = (sol.xi_junction,) if two else ()
        g = march(sol, config.hotspot, progress=progress, model=grain_model,
                  stacklevel=_stacklevel + 1, keep=keep, rate_law=rate_law)
        grain_part = g.arrays
        info.update(g.info)
        if two:
            j = int(np.argmin(np.abs(g.arrays["grain_xi"] - sol.xi_junction)))
            T_j = g.arrays["T"][j]
            info["plateau_spread"] = float(T_j.max() - T_j.min())
            info["T_grain_yield_max"] = float(T_j.max())
    # measured from the reference point, not from the (numerical) head
    xi_ref = sol.xi_reference
    zone = sol.zone_length(config.bulk.zone_fraction) + xi_ref
    info.update({"head_perturbation": sol.head_perturbation, "t_reference": sol.t_reference,
                 "reference_fraction": sol.reference_fraction})
    extra: dict[str, Any] = {}
    if two:
        frac = config.bulk.zone_fraction
        extra = {"D_precursor": float(es.precursor.D), "phi_yield": float(es.precursor.phi),
                 "precursor_length": float(sol.precursor_length(frac)),
                 "u_yield": float(es.precursor.u)}
        info.update({"t_junction": sol.t_junction, "junction_heat": sol.junction_heat,
                     "precursor_reference": float(sol.precursor.xi_reference),
                     "plastic_head_perturbation": sol.plastic.head_perturbation})
    elif es.regime == "elastic":
        info["heating"] = ("compression and the compaction viscosity only: the bed stays "
                           "below yield, so there is no plastic work (phit = phi0)")
    info.update(_clamp_record(fields, material, _stacklevel + 1))
    if 2.0 * material.grain.R0 > zone:
        import warnings

        from ..errors import ExtrapolationWarning

        warnings.warn(f"the grains (diameter {2e3 * material.grain.R0:.3g} mm) are larger "
                      f"than the compaction zone ({zone * 1e3:.3g} mm): the model treats "
                      "the bed as a continuum on the grain scale, which it is not here",
                      ExtrapolationWarning, stacklevel=_stacklevel + 1)
    info["seconds"] = time.perf_counter() - t_start
    res = WaveResult(
        **fields, **grain_part, D=float(es.D), up=float(es.up), phi0=float(w.phi0),
        omega=float(omega), muc=float(material.compaction.muc),
        regime=str(es.regime), mut=float(relaxation_time(omega, es.D, material)), **extra,
        supersonic=bool(sol.supersonic), Csonic=material.solid.ambient_sound_speed(),
        D_min=float(es.D_min), zone_length=zone, xi_reference=xi_ref,
        xi_yield=float(sol.xi_yield * sol.scales.length), config=config,
        info=info)
    _check_finite(res)
    return res


def _clamp_record(fields: dict[str, Any], material: Any, stacklevel: int) -> dict:
    """What the bulk model's bounds did to the accepted wave, recorded (and warned
    about where a bound shaped it).

    The right-hand side takes phie = phi - phit < 0 as 0 (no tension) and continues h
    and B past kap (1 - 1e-6) by their Taylor expansion; both are meant for the
    implicit solver's trial states only.  The contact radius rc is capped at the
    sphere radius r0 (:mod:`femhotspot.material.localization`).  ``phie_min`` [-],
    ``phie_max_over_kap`` [-] and ``rc_capped_stations`` [-] (stations where the
    uncapped rc exceeded r0) and ``rc_uncapped_over_r0_max`` [-] say whether an
    accepted state met them.
    """
    import warnings

    pe = fields["phi"] - fields["phit"]
    kap = material.compaction.kap
    rcu = fields.pop("_rc_uncapped")
    ratio = rcu / fields["r0"]
    rec = {"phie_min": float(pe.min()), "phie_max_over_kap": float(pe.max() / kap),
           "rc_capped_stations": int(np.sum(ratio > 1.0)),
           "rc_uncapped_over_r0_max": float(ratio.max())}
    if rec["phie_min"] < -1e-9 or rec["phie_max_over_kap"] > 1.0 - 1e-6:
        warnings.warn(f"the accepted wave reached a bound of the compaction model (phie "
                      f"from {rec['phie_min']:.3g} to {rec['phie_max_over_kap']:.6g} kap; "
                      "phie < 0 is taken as 0 and h is extrapolated past kap): the "
                      "profile there is the bound's, not the model's", RuntimeWarning,
                      stacklevel=stacklevel)
    return rec


def _bulk_arrays(sol: BulkSolution, material: Material | None = None,
                 factor: float = 1.0) -> dict[str, np.ndarray]:
    f = sol.fields()
    E_c = f["E_c"] if factor == 1.0 else factor * f["E_c"]
    geo = geometry(sol.scales.phi0, sol.scales.D, f["rhos"], f["u"], E_c,
                   sol.material if material is None else material, phi=f["phi"])
    return {"_rc_uncapped": geo["rc_uncapped"],
        "xi": f["xi"], "phi": f["phi"], "phit": f["phit"], "rhos": f["rhos"], "Ps": f["Ps"],
        "P": f["P"], "u": f["u"], "T_bulk": f["T_bulk"], "B": f["B"],
        "n": geo["n"], "nc": geo["nc"], "R": geo["R"], "r0": geo["r0"], "rc": geo["rc"],
        "plastic_strain": geo["plastic_strain"],
        "S_compaction": volumetric_rates(f["phi"], f["rhos"], f["dEc_dt"]),
        "S_compression": volumetric_rates(f["phi"], f["rhos"], f["dEp_dt"]),
        "S_compression_work": volumetric_rates(f["phi"], f["rhos"], f["dWp_dt"]),
        "E_compaction": f["E_c"], "E_compression": f["E_p"],
        "E_compression_work": f["E_compression_work"], "t": f["t"],
    }


def _check_finite(res: WaveResult) -> None:
    for f in dataclasses.fields(res):
        v = getattr(res, f.name)
        if isinstance(v, np.ndarray) and v.dtype.kind == "f" and not np.all(np.isfinite(v)):
            bad = int(np.argmax(~np.isfinite(v.ravel())))
            raise NumericalError(f"non-finite values in result field {f.name!r} "
                                 f"(first at flat index {bad}); this is a bug, please report")
    if not (math.isfinite(res.zone_length) and math.isfinite(res.xi_reference)):
        raise NumericalError("the compaction zone length could not be located")
