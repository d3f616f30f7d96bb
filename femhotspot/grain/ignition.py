"""Single reacting hot spots: ignition of a hot sphere, and the critical hot-spot curve.

:func:`hotspot_ignition` follows one spherical hot spot of radius ``r_hot`` at
``T_hot`` inside a sphere of radius ``R`` at ``T_ambient`` (adiabatic outer surface:
a grain's own localization sphere; or a surface held at ``T_ambient``: a hot spot in a
large bed), conducting, melting and reacting with the grain models of
:mod:`femhotspot.grain` (the same FE and FD classes as the steady march and the
transient solver; reaction as in :mod:`femhotspot.grain.reaction`).  There is no bulk.

Choices (stated so they can be changed knowingly):

* ignition is judged by a stated criterion (``criterion``, :data:`CRITERIA`), and
  every result says which (``HotspotIgnition.criterion``, ``threshold``).  The
  default, ``"runaway"``, asks the hottest node to rise q / 2 = Q / (2 Cv) above the
  hot spot's initial temperature (697 K for HMX with Rogers' Q): the reaction has
  heated the hot spot beyond anything conduction gives back, halfway to its adiabatic
  burn.  ``"local"`` (a node reacted >= 0.5, the earlier definition) calls ignited a
  hot spot whose centre reacts and then quenches: 1500 K at 0.1 um in a held 1 um
  sphere (Henson) reaches reacted 0.5 at 5.75 ns, peaks at 1763 K < 2197 K and falls
  back to 300 K with 5e-5 of the sphere reacted; "runaway" says not ignited.  Where
  the hot spot does run away the two agree (3.34 ns for 1500 K at 1 um in 10 um; to
  1e-11, the burn takes one sub-step).  ``"mass"`` asks the sphere's reacted mass to
  reach twice the hot spot's (at most half the sphere): the burn has *spread* beyond
  the mass that was hot.  That needs the flame resolved (~0.1 um thick at HMX's
  adiabatic temperature): for 1000 K at 10 um in 100 um it gives 28.6, 12.0, 6.7 us
  at 100, 200, 400 uniform cells while "local" and "runaway" give 0.523 us on every
  grid from 25 cells; refine until it converges before quoting it.  The
  integration stops at the end of the output interval in which ignition happens;
* the initial field puts exactly the hot spot's enthalpy (latent heat included when
  T_hot > Tm) into s < r_hot / R with the finite elements' exact, monotone deposit
  (a hot spot smaller than the first cell is spread over it); the finite differences
  take T_hot at the nodes s_j <= r_hot / R (at least two nodes);
* ``t_end`` defaults to the conduction time of the outer sphere, R^2 / alpha: a hot
  spot that has not ignited by then has spread its heat over the whole sphere;
* :func:`critical_hotspot` defaults to a held surface at R = 10 r_hot (a hot spot in a
  bed that stays at T_ambient), within ``t_end`` = R^2 / alpha = 100 r_hot^2 / alpha.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._fields import as_int, as_real
from ..checks import warn_extrapolated
from ..errors import InputError
from ..material.kinetics import Kinetics, resolve_kinetics
from ..material.params import HMX, Material, resolve_material
from . import Enthalpy, build
from .reaction import RateLaw, Reaction, progress_axis, react, with_rate_law

__all__ = ["hotspot_ignition", "HotspotIgnition", "critical_hotspot", "CriticalHotspot"]


@dataclass(frozen=True)
class HotspotIgnition:
    """What :func:`hotspot_ignition` returns.

    Attributes
    ----------
    ignited : bool
        The ignition criterion was met before ``t_end``.
    t_ignition : float or None
        Time of ignition [s].
    r_ignition : float or None
        Radius of the node that led the ignition (most reacted; hottest for "runaway")
        [m].
    t : numpy.ndarray
        Output times [s].
    r : numpy.ndarray
        Node radii [m].
    T, reacted : numpy.ndarray
        Temperature [K] and reacted fraction [-] at (t, r) (for a rate law of several
        progress variables its ``reacted``, e.g. the final products of a
        :class:`~femhotspot.grain.reaction.SequentialRate`).
    T_max, reacted_max : numpy.ndarray
        Hottest node and largest reacted fraction at each output time [K, -].
    energy : numpy.ndarray
        Sphere-averaged enthalpy per unit mass minus the heat released, H - Q reacted
        (H - Q released for a law of several progress variables) [J/kg], at each output
        time, H measured from the solid at min(T_ambient, Tm) (constant for the FE model
        with an adiabatic surface: the ledger).
    info : dict
        Model, nodes, sub-steps, Newton iterations, rejected steps, seconds; with a law
        of several progress variables also ``"progress"``, shape (t, r, p) [-].
    criterion : str
        Ignition criterion that produced ``ignited`` and ``t_ignition``.
    threshold : float
        Its threshold: reacted fraction [-] ("local"), sphere mass fraction [-]
        ("mass"), or temperature [K] ("runaway").
    reacted_mass : numpy.ndarray
        Sphere-averaged reacted mass fraction at each output time [-].
    """

    ignited: bool
    t_ignition: float | None
    r_ignition: float | None
    t: np.ndarray
    r: np.ndarray
    T: np.ndarray
    reacted: np.ndarray
    T_max: np.ndarray
    reacted_max: np.ndarray
    energy: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)
    criterion: str = "runaway"
    threshold: float = float("nan")
    reacted_mass: np.ndarray | None = None


def _ignition_threshold(criterion: str, threshold: float | None, sh: float, T_hot: float,
                        q: float) -> float:
    """The stated default threshold of each criterion (module docstring), or the user's."""
    from .reaction import CRITERIA

    if criterion not in CRITERIA:
        raise InputError(f"criterion = {criterion!r}; use one of "
                         f"{', '.join(map(repr, CRITERIA))}")
    if threshold is not None:
        return as_real("threshold", threshold, CRITERIA[criterion])
    if criterion == "local":
        return 0.5
    if criterion == "mass":
        return min(2.0 * sh ** 3, 0.5)
    return T_hot + 0.5 * q


def _check_positive(name: str, value: Any, unit: str) -> float:
    v = as_real(name, value, unit)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name} = {value!r} [{unit}] must be a finite number > 0")
    return v


def hotspot_ignition(T_hot: float, r_hot: float, R: float, T_ambient: float = 300.0,
                     kinetics: Kinetics | str = "henson", outer: str = "adiabatic",
                     model: str = "fem", nr: int = 100, t_end: float | None = None,
                     element: str = "P1", material: Material | str = HMX,
                     melting: bool = True, rho: float | None = None, n_out: int = 200,
                     scheme: str = "trbdf2", dlnk: float = 0.05, dreacted: float = 0.02,
                     tol: float = 1e-12, mesh: str = "uniform",
                     grading: float = 2.0, criterion: str = "runaway",
                     threshold: float | None = None,
                     heat_capacity: str = "constant",
                     rate_law: RateLaw | None = None,
                     pressure: float | None = None) -> HotspotIgnition:
    """Follow one reacting spherical hot spot until it ignites or ``t_end``.

    Parameters
    ----------
    T_hot : float
        Initial hot-spot temperature [K] (> T_ambient).
    r_hot : float
        Hot-spot radius [m] (0 < r_hot <= R).
    R : float
        Radius of the surrounding sphere [m].
    T_ambient : float
        Temperature outside the hot spot (and of a held surface) [K].
    kinetics : Kinetics or str
        Decomposition law or preset name (:data:`femhotspot.KINETICS`).
    outer : {"adiabatic", "fixed"}
        Outer surface: no flux, or held at T_ambient.
    model : {"fem", "fd"}
        Grain model; ``element`` ("P1", "P2") for the finite elements.
    nr : int
        Radial cells.
    t_end : float, optional
        End time [s]; default R^2 / alpha.
    material : Material or str
        Thermal properties: k, Tm, qm from ``material.grain``, Cv and the density
        (``rho`` default: the solid's reference density rhos0) from ``material.solid``.
    melting : bool
        Isothermal melting at Tm.
    n_out : int
        Output times (log-spaced from 1e-6 t_end, plus 0).
    scheme : {"trbdf2", "euler"}
        Time scheme of the reacting steps.
    dlnk, dreacted : float
        Step control (:mod:`femhotspot.grain.reaction`).
    tol : float
        Relative residual of the implicit stages.
    mesh, grading : str, float
        Finite-element mesh kind (as ``hotspot.mesh``).
    criterion : {"runaway", "local", "mass"}
        Ignition criterion (module docstring).
    threshold : float, optional
        Its threshold; default: T_hot + Q / (2 Cv) [K] ("runaway"), 0.5 [-]
        ("local"), min(2 (r_hot/R)^3, 0.5) [-] ("mass").  Cv is the solid's (the
        reference Cv) whatever ``heat_capacity``: the runaway level is a stated level.
    heat_capacity : str or HeatCapacity
        The grain's Cv(T) (``hotspot.heat_capacity``; "constant": solid.Cv, the
        thesis; "hmx-eoslib": :data:`femhotspot.grain.enthalpy.HEAT_CAPACITIES`).
    rate_law : RateLaw, optional
        A decomposition law of one's own (:class:`femhotspot.grain.reaction.RateLaw`)
        in place of the kinetics' Arrhenius law; the heat release stays the
        kinetics' Q (which must not be inert).  A shipped law or a
        :class:`~femhotspot.grain.compiled.CompiledRate` runs compiled, a RateLaw
        subclass on numpy (``kinetics.law`` names a law instead).  A law of several
        progress variables (e.g. :class:`~femhotspot.grain.reaction.SequentialRate`)
        reports its ``reacted`` fraction in ``reacted`` and the progress variables
        themselves in ``info["progress"]`` (shape (times, nodes, p)); the energy
        ledger counts its ``released`` heat.
    pressure : float, optional
        The solid pressure the hot spot sits at [Pa], held constant: needed by a
        pressure-dependent rate law (``rate_law.pressure_dependent``, e.g.
        :class:`~femhotspot.grain.reaction.ActivationVolumeRate`), ignored otherwise.

    Returns
    -------
    HotspotIgnition
    """
    import time

    t_start = time.perf_counter()
    mat = resolve_material(material)
    kin = resolve_kinetics(kinetics)
    T_hot, T_ambient, r_hot, R, nr, n_out = _check_hotspot(
        T_hot, T_ambient, r_hot, R, outer, nr, n_out, model, scheme, melting, dlnk,
        dreacted, tol)
    warn_extrapolated("hotspot_ignition", T_hot)
    s, g = mat.solid, mat.grain
    rho = s.rhos0 if rho is None else _check_positive("rho", rho, "kg/m3")
    alpha = g.k / (rho * s.Cv)
    t_cond = R ** 2 / alpha
    t_end = t_cond if t_end is None else _check_positive("t_end", t_end, "s")
    rm = build(model, nr, element, mesh, grading)
    if not kin.inert:
        rm = rm.lumped()
    if outer == "fixed":
        rm = rm.held_outer()
    # the enthalpy is measured from a solid reference (min(T_ambient, Tm)), so that an
    # ambient above Tm is liquid at T_ambient, not a plateau state at Tm
    law = Enthalpy(Ts0=min(T_ambient, g.Tm), Cv=s.Cv, Tm=g.Tm, qm=g.qm,
                   melting=bool(melting), heat_capacity=heat_capacity)
    sh = r_hot / R
    thr = _ignition_threshold(criterion, threshold, sh, T_hot, kin.Q / s.Cv)
    rx = Reaction.from_kinetics(kin, s.Cv, dlnk, dreacted, criterion, thr)
    if rate_law is not None:
        rx = with_rate_law(rx, rate_law, inert_kinetics=kin.inert)
        pressure = _bound_pressure(rate_law, pressure)
    theta = _initial_field(rm, model, outer, r_hot / R, float(law.enthalpy(T_hot)),
                           float(law.enthalpy(T_ambient)))
    rl = rx.rate_law
    lam = np.zeros(theta.shape + progress_axis(rx))
    times = np.concatenate([[0.0], np.geomspace(1e-6 * t_end, t_end, n_out - 1)])
    U, X, t_ign, node, counts = _march(rm, theta, lam, times, t_cond, law, rx, scheme,
                                       tol, pressure, kin.inert)
    r_ign = None if node is None else float(rm.s[node] * R)
    subs, iters, rej = counts
    L = rl.reacted(X)
    t_out = times[:U.shape[0]]
    T = law.temperature(U)
    # a large heat of reaction (or rate) takes the burnt hot spot far past any state the
    # kinetics were measured in
    warn_extrapolated("the reacted hot spot", T=float(T.max()))
    energy = s.Cv * (rm.energy(U) - rx.q * rm.energy(rl.released(X)))
    return HotspotIgnition(
        ignited=t_ign is not None, t_ignition=t_ign, r_ignition=r_ign, t=t_out,
        r=rm.s * R, T=T, reacted=L, T_max=T.max(axis=1), reacted_max=L.max(axis=1),
        energy=np.atleast_1d(energy), criterion=criterion, threshold=thr,
        reacted_mass=np.atleast_1d(rm.average(L)),
        info={"model": rm.name, "nr": rm.ncells, "outer": outer, "t_end": t_end,
              "alpha": alpha, "substeps": subs, "iterations": iters, "rejected": rej,
              "seconds": time.perf_counter() - t_start, "kinetics": kin.name,
              "heat_capacity": ("constant" if law.heat_capacity is None
                                else law.heat_capacity.name),
              **({"progress": X} if rl.n_progress > 1 else {})})


def _check_hotspot(T_hot, T_ambient, r_hot, R, outer, nr, n_out, model, scheme, melting,
                   dlnk, dreacted, tol):
    """hotspot_ignition's inputs checked: (T_hot, T_ambient, r_hot, R, nr, n_out), or an
    InputError naming the one at fault."""
    T_hot = _check_positive("T_hot", T_hot, "K")
    T_ambient = _check_positive("T_ambient", T_ambient, "K")
    r_hot = _check_positive("r_hot", r_hot, "m")
    R = _check_positive("R", R, "m")
    if r_hot > R:
        raise InputError(f"r_hot = {r_hot:g} m exceeds R = {R:g} m; the hot spot must fit "
                         "inside its sphere (r_hot <= R)")
    if T_hot < T_ambient:
        raise InputError(f"T_hot = {T_hot:g} K is below T_ambient = {T_ambient:g} K; a hot "
                         "spot must be at least as hot as its surroundings")
    if outer not in ("adiabatic", "fixed"):
        raise InputError(f"outer = {outer!r}; use 'adiabatic' or 'fixed'")
    nr = as_int("nr", nr)
    if nr < 2:
        raise InputError(f"nr = {nr} radial cells: give at least 2 (as hotspot.nr)")
    n_out = as_int("n_out", n_out)
    if n_out < 2:
        raise InputError(f"n_out = {n_out} must be >= 2")
    if model not in ("fem", "fd"):
        raise InputError(f"model = {model!r}; use 'fem' or 'fd'")
    if scheme not in ("trbdf2", "euler"):
        raise InputError(f"scheme = {scheme!r}; use 'trbdf2' (default) or 'euler'")
    if not isinstance(melting, (bool, np.bool_)):
        raise InputError(f"melting = {melting!r} must be True or False (a string such as "
                         "'no' would count as true)")
    for name, value, hi in (("dlnk", dlnk, 1.0), ("dreacted", dreacted, 0.5),
                            ("tol", tol, 1e-3)):
        v = as_real(name, value, "-")
        if not (math.isfinite(v) and 0.0 < v <= hi):
            raise InputError(f"{name} = {value!r} must be in (0, {hi:g}] (step control and "
                             "tolerance of the reacting grain; defaults 0.05, 0.02, 1e-12)")
    return T_hot, T_ambient, r_hot, R, nr, n_out


def _bound_pressure(rate_law, pressure):
    """The pressure [Pa] a pressure-dependent law is bound at, checked (None for a law
    that does not depend on it)."""
    if not rate_law.pressure_dependent:
        return pressure
    if pressure is None:
        raise InputError(f"rate_law {type(rate_law).__name__} depends on the "
                         "pressure: give hotspot_ignition(..., pressure=P [Pa])")
    pressure = as_real("pressure", pressure, "Pa")
    if not (math.isfinite(pressure) and pressure >= 0.0):
        raise InputError(f"pressure = {pressure!r} [Pa] must be a finite number >= 0")
    from ..checks import P_EXTRAPOLATED

    if pressure > P_EXTRAPOLATED:
        import warnings

        from ..errors import ExtrapolationWarning

        warnings.warn(f"pressure = {pressure:.3g} Pa is beyond {P_EXTRAPOLATED:.3g} "
                      "Pa (HMX's detonation pressure is ~39 GPa; no decomposition "
                      "rate has been measured there): the rate law extrapolates",
                      ExtrapolationWarning, stacklevel=3)
    return pressure


def _initial_field(rm, model, outer, sh, theta_hot, theta_amb):
    """The hot spot of radius sh [-] at theta_hot in a sphere at theta_amb [K]."""
    if model == "fd":
        # nodal values: the finite differences' energy-scaled deposit would raise the
        # nodes inside above T_hot by O(h / s_h), and ignition is exponentially
        # sensitive to temperature
        theta = np.where(rm.s <= max(sh, rm.s[1]) * (1 + 1e-12), theta_hot, theta_amb)
    else:
        theta = theta_amb + (theta_hot - theta_amb) * sh ** 3 * rm.deposit_profile(min(sh, 1.0))
    if outer == "fixed":
        theta[-1] = theta_amb
    return theta


def _march(rm, theta, lam, times, t_cond, law, rx, scheme, tol, pressure, inert):
    """March the hot spot through ``times`` [s] until it ignites: (theta and lambda at
    every output time, t_ignition [s] or None, the node it ignited at or None,
    (substeps, iterations, rejected))."""
    out_theta, out_l = [theta.copy()], [lam.copy()]
    t_ign = node = None
    subs = iters = rej = 0
    h0 = None
    for k in range(1, times.size):
        dtau = (times[k] - times[k - 1]) / t_cond
        if inert:
            theta, _ = rm.step(theta, dtau, law, scheme, tol)
        else:
            theta, lam, info = react(rm, theta, lam, dtau, t_cond, law, rx, scheme, tol,
                                     where=f" at t = {times[k]:.4g} s", h0=h0, stop=True,
                                     pressure=pressure)
            h0 = float(info.h_last[0])
            subs, iters, rej = subs + info.substeps, iters + info.iterations, \
                rej + info.rejected
            if t_ign is None and np.isfinite(info.cross[0]):
                t_ign = float(times[k - 1] + info.cross[0] * (times[k] - times[k - 1]))
                node = int(info.cross_node[0])
        out_theta.append(theta.copy())
        out_l.append(lam.copy())
        if t_ign is not None:
            break
    return np.array(out_theta), np.array(out_l), t_ign, node, (subs, iters, rej)


@dataclass(frozen=True)
class CriticalHotspot:
    """What :func:`critical_hotspot` returns.

    Attributes
    ----------
    r_hot : float
        Hot-spot radius [m].
    T_crit : float
        Midpoint of the final bracket [K].
    T_lo, T_hi : float
        Hottest probe that did not ignite and coolest that did [K].
    t_end : float
        Time within which ignition was asked for [s].
    probes : list of (float, bool, float or None)
        (T_hot, ignited, t_ignition) of every probe.
    criterion : str
        Ignition criterion of the probes (:func:`hotspot_ignition`).
    """

    r_hot: float
    T_crit: float
    T_lo: float
    T_hi: float
    t_end: float
    probes: list = field(default_factory=list)
    criterion: str = "runaway"


def critical_hotspot(r_hot: float, R: float | None = None, T_ambient: float = 300.0,
                     kinetics: Kinetics | str = "henson", outer: str = "fixed",
                     t_end: float | None = None, T_lo: float | None = None,
                     T_hi: float = 4000.0, rtol: float = 2e-3,
                     **kwargs: Any) -> CriticalHotspot:
    """Lowest hot-spot temperature that ignites within ``t_end``, by bisection.

    Parameters
    ----------
    r_hot : float
        Hot-spot radius [m].
    R : float, optional
        Outer radius [m]; default 10 r_hot.
    T_ambient : float
        Surroundings [K].
    kinetics : Kinetics or str
    outer : {"fixed", "adiabatic"}
    t_end : float, optional
        Default R^2 / alpha.
    T_lo, T_hi : float
        Initial bracket [K]; default T_lo = T_ambient.  T_hi must ignite.
    rtol : float
        Relative width of the final bracket [-], in (0, 0.5].
    **kwargs
        Passed to :func:`hotspot_ignition` (model, nr, element, material, and
        ``criterion``: default "runaway", the hot spot heats itself q / 2 above T_hot).

    Returns
    -------
    CriticalHotspot

    Raises
    ------
    InputError
        If T_hi does not ignite (no critical temperature below it) or the kinetics
        are inert.
    """
    kin = resolve_kinetics(kinetics)
    if kin.inert:
        raise InputError("critical_hotspot needs reacting kinetics; kinetics is inert "
                         "(Z = 0): pick a preset such as 'henson'")
    r_hot = _check_positive("r_hot", r_hot, "m")
    R = 10.0 * r_hot if R is None else _check_positive("R", R, "m")
    T_ambient = _check_positive("T_ambient", T_ambient, "K")
    lo = T_ambient if T_lo is None else _check_positive("T_lo", T_lo, "K")
    hi = _check_positive("T_hi", T_hi, "K")
    if not lo < hi:
        raise InputError(f"the bracket T_lo = {lo:g} K, T_hi = {hi:g} K is empty; it needs "
                         "T_lo < T_hi (T_lo defaults to T_ambient)")
    rtol = _check_positive("rtol", rtol, "-")
    if rtol > 0.5:
        raise InputError(f"rtol = {rtol:g} must be in (0, 0.5]: it is the final bracket's "
                         "width relative to T_hi")
    criterion = kwargs.get("criterion", "runaway")
    probes = []

    def ignites(T):
        res = hotspot_ignition(T, r_hot, R, T_ambient, kin, outer, t_end=t_end, **kwargs)
        probes.append((float(T), res.ignited, res.t_ignition))
        return res, res.ignited

    res, ok = ignites(hi)
    if not ok:
        raise InputError(f"a hot spot of radius {r_hot:g} m at T_hi = {hi:g} K does not "
                         f"ignite within t_end = {res.info['t_end']:.3g} s; raise T_hi or "
                         "t_end")
    t_used = res.info["t_end"]
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        _, ok = ignites(mid)
        if ok:
            hi = mid
        else:
            lo = mid
    return CriticalHotspot(r_hot=r_hot, T_crit=0.5 * (lo + hi), T_lo=lo, T_hi=hi,
                           t_end=t_used, probes=probes, criterion=criterion)
