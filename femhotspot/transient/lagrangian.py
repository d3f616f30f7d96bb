"""The piston-driven transient compaction solver (bulk), in the Lagrangian coordinate.

TRANSIENT.md restated: per cell (mass dm) the bed's specific volume v = 1/rho, specific
internal energy e = es + B, phi and phit; per node position x and velocity u.

Scheme (one step of size dt):

1. **Hydro, compatible predictor-corrector.**  The pressure P + q is predicted at the
   half step (x moved by dt/2 u^n, e by -(P + q) dv); the corrector uses that one
   half-step pressure both in the node forces, u^{n+1} = u^n + dt F / m, and in the work
   on each cell, de = -(P + q)^{n+1/2} (v^{n+1} - v^n), with v^{n+1} - v^n = dt (u_bar_R
   - u_bar_L) / dm and u_bar = (u^n + u^{n+1}) / 2.  The sum of internal and kinetic
   energy then changes by exactly the piston's work (to round-off): the telescoping sum
   of the module's derivation in tests/test_transient.py.  q is a von Neumann-Richtmyer
   artificial viscosity, quadratic plus a small linear term, on compressing cells only,
   scaled by a monotonic limiter (Christensen 1990) that removes it where the velocity
   is smooth on the grid and keeps it whole at a shock.
2. **Relaxations, implicit at fixed (v, e)** (no work is done, so e is unchanged and the
   energy ledger is untouched), Strang-split around the hydro step (relax dt/2, hydro
   dt, relax dt/2; the halves of consecutive steps merged into one relaxation, kept
   apart at snapshots): phi by the trapezoidal rule, solved by a vectorised Newton
   iteration per cell, with phit eliminated by its exact solution over the step for phi
   linear in time while the cell yields (f(phi) > phit).  Neither relaxation limits dt
   (mut ~ 1e-11 s at Omega = 1e4).  With the limiter this is second order (observed
   1.7-2.0 on a smooth start); ``relaxation="euler"`` is the first-order scheme of
   before (backward Euler after the hydro step; with ``q_limiter=False`` its numbers
   are, bit for bit, those of the scheme before the change, checked then).
3. **Time step** from the CFL condition on the solid sound speed (plus q).

Omega needs a speed (TRANSIENT.md): the material constant of a transient run is the
relaxation time ``mut`` [s]; ``omega`` is converted with mut = muc / (rhos0 D^2 omega)
and the steady wave speed D of the (constant) piston, or an explicit ``omega_speed``.

Unloading and tension: phit never decreases (compaction is irreversible) and phi
relaxes back elastically.  A granular bed carries (almost) no tension: ``tension``
[Pa] (default 0) is the largest tensile mixture stress -phi Ps it holds.  A cell that
the relaxation leaves below it separates at once, at fixed (v, e): phi falls (below
phit: the grains part, phie = 0, no intergranular stress and no stored energy, whose
share of e the solid takes over) until phi Ps = -tension (``Bed.separate``).  phit
keeps its value (compaction is irreversible).  A separated cell compressed again
closes its gaps by the compaction law, phi (1 - phi) Ps / muc, its solid loaded
meanwhile: the model has no contact-free closing, so such a cell is stiffer than the
grains would be until phi is back at phit.  The relaxation itself has no floor at
phit either: where the solid is in tension it relaxes below phit by the same law.

Backends: the step runs compiled (:mod:`._kernel`, numba, when installed; the Hayes
solid) or on whole arrays (``backend="numpy"``), the same operations in the same order
on the same formulas (:mod:`.scheme`, written once), so the two agree to round-off
(tests/test_kernel.py).  The
compiled step computes only the cells the disturbance has reached (a step carries it
one node further); the cells beyond stay exactly at rest.

Boundaries (:mod:`.boundary`): the piston on the left, a unilateral contact
(:func:`.boundary.piston_face`: it pushes with its velocity history but cannot pull;
where the bed's face would be in tension against it, or ahead of it, the face is a free
surface, until the piston catches it up); on the right a boundary object: a rigid wall
(``"wall"``), a free surface (``"free"``), ``"open"`` (default: a wall far enough away
that nothing reaches it, which the result checks, ``reached_right``), a pressure or a
velocity history (``Traction(p)``, ``Velocity(u)``), a dashpot (``Impedance(Z)``) or
a :class:`.boundary.Boundary` of one's own.  Both backends run the same end-node
formula, and the work through the right end is in the energy account
(``info["work_right"]``).
"""

from __future__ import annotations

import contextlib
import math
import time
from typing import Any

import numpy as np

from .._fields import as_int, as_real
from ..checks import check_omega, check_phi0, check_positive
from ..eos.products import JWLProducts, StiffenedGas
from ..errors import FemhotspotError, InputError
from ..material.kinetics import resolve_kinetics
from ..material.params import HMX, Material, resolve_material
from ..material.scaling import relaxation_time
from ..steady.endstate import end_state, yield_state
from .bed import Bed
from .boundary import (
    Boundary,
    resolve_boundary,
)
from .controller import Controller, step_limit
from .gas import GasPhase, gas_phase
from .piston import peak_speed, piston_history
from .result import PISTON_UNITS, PistonResult
from .steppers import GasJitStepper, JitStepper, NumpyStepper

__all__ = ["PistonResult", "solve_piston", "solve_piston_config", "relaxation_time",
           "PISTON_UNITS"]

#: Largest CFL number accepted [-]: the step is explicit, beyond 1 it fails (tests
#: raise it to see the failure reported).
CFL_MAX = 1.0


def _check_budget(history, t_end: float, phi0: float, length: float, ncells: int,
                  right: Boundary, snapshots: int, cfl: float, grains: bool,
                  material: Material, es_max: Any = None) -> None:
    """Refuse, before any step, a run that cannot finish: a piston that would travel
    through its bed against a wall, snapshots that do not fit in memory, or more steps
    than the run allows (from bounds: the ambient sound speed over the initial cell,
    and the end state's sound speed over its compressed cell)."""
    import os

    t = np.linspace(0.0, t_end, 4097)
    up = np.array([history(x) for x in t])
    travel = float(np.sum(0.5 * (up[1:] + up[:-1]) * np.diff(t)))
    # closing every pore and compressing the solid fourfold takes (1 - phi0 / 4) of
    # the bed: beyond that no equation of state of a molecular solid has a state
    if right.closed and travel > (1.0 - 0.25 * phi0) * length:
        raise InputError(
            f"the piston would travel {travel:.3g} m into a bed of {length:.3g} m closed "
            f"at its far end (right = {right.name!r}): more than closing its pores and "
            f"compressing its solid fourfold can give ({(1.0 - 0.25 * phi0) * length:.3g} "
            "m); lengthen the bed, shorten t_end, or use right = 'free'")
    arrays = 8 + (3 if grains else 0)
    need = float(snapshots) * (ncells + 1) * 8.0 * arrays
    try:
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        mem = 16e9
    if need > 0.5 * mem:
        fit = max(2, int(0.5 * mem / ((ncells + 1) * 8.0 * arrays)))
        raise InputError(f"snapshots = {snapshots} of {ncells} cells need {need / 1e9:.3g} "
                         f"GB, more than half this machine's memory ({mem / 1e9:.3g} GB); "
                         f"use snapshots <= {fit}")
    # the CFL step is at most cfl dx / cs with cs at least the solid's ambient sound
    # speed and dx at most the initial cell: a lower bound of the step count
    cs0 = material.solid.ambient_sound_speed()
    steps_min = t_end * cs0 / (cfl * length / ncells)
    max_steps = step_limit(ncells)
    if steps_min > max_steps:
        raise InputError(f"the run needs at least {steps_min:.3g} steps ({ncells} cells of "
                         f"{length / ncells:.3g} m, CFL on the sound speed {cs0:.4g} m/s), "
                         f"more than the {max_steps} allowed; shorten t_end or use fewer, "
                         "larger cells")
    if es_max is None:
        return
    # behind the wave the cells are compressed and the solid stiffer: the step follows
    # the end state's sound speed over its compressed cell (185x the ambient bound at
    # 1e5 m/s, 1.8x at 500 m/s)
    try:
        c_end = float(material.solid.sound_speed(es_max.rhos, es_max.T_bulk))
    except (ValueError, FloatingPointError):
        return
    comp = es_max.phi * es_max.rhos / (phi0 * material.solid.rhos0)
    steps_est = steps_min * max(c_end * comp / cs0, 1.0)
    if not math.isfinite(steps_est):
        return
    if steps_est > max_steps:
        raise InputError(f"the run needs about {steps_est:.3g} steps (the end state's sound "
                         f"speed {c_end:.4g} m/s over cells compressed {comp:.3g}x), more "
                         f"than the {max_steps} allowed; shorten t_end, use fewer cells, or "
                         "a slower piston")


def _start_length(es, phi0: float, mut: float, material: Material) -> float | None:
    """How far from the piston the impulsive start marks the parcels [m]: the steady
    wave's zone at the piston's largest speed, from its reference point (1 % of the phi
    rise, ``BulkNumerics.reference_fraction``) to 99.9 % of it (``zone_fraction``); for
    a two-wave structure the plastic wave's (its rise from the yield state), the wave
    that heats the grains; None if it cannot be solved.

    Measured from the reference point, not from the head: the head is where the
    integration's perturbation put it (1e-4 / 1e-5 / 1e-6 gave 1.082 / 1.213 / 1.343
    mm at 500 m/s), the reference point is physical (0.917 mm at 500 m/s for all
    three).

    The rule behind the piston run's headline hot-spot numbers (PistonResult.summary):
    a parcel that starts within one zone length of the piston is compacted before the
    wave has its steady structure (at 500 m/s, 2617 K at 0.2 mm against the steady
    2537 K, within 0.4 % from 0.8 mm on; at 60 m/s, two waves, 923 K at 0.5 mm, 574 K
    at 10 mm and 565 K at 20 mm against the steady 562.5 K, FE P1 nr 20), so it is left
    out of ``T_peak`` and ``t_ignition`` (kept as ``T_peak_all``, ``t_ignition_all``).
    """
    from ..config import BulkNumerics
    from ..material.scaling import plastic_omega
    from ..steady.bulk import integrate_bulk

    frac = BulkNumerics().zone_fraction
    omega = plastic_omega(mut, es.D, material)
    try:
        if es.regime == "two-wave" and es.precursor is not None:
            from ..steady.twowave import integrate_two_wave

            sol = integrate_two_wave(end=es, phi0=phi0, material=material, omega=omega)
            sol = sol.plastic
        else:
            sol = integrate_bulk(phi0=phi0, material=material, omega=omega, end=es)
        length = float(sol.zone_length(frac) + sol.xi_reference)
    except FemhotspotError:
        return None
    return length if math.isfinite(length) and length > 0.0 else None


def _use_kernel(backend: str, material: Material, gas: GasPhase | None = None) -> bool:
    """Whether the compiled step runs: ``backend`` "auto", "numba" or "numpy"."""
    from .._jit import use_numba

    solid = hasattr(material.solid, "kernel_params")
    if gas is not None:
        fluid = type(gas.eos) in (JWLProducts, StiffenedGas)
        return use_numba(backend, solid and fluid,
                         f"supports the Hayes solid with JWLProducts or StiffenedGas in "
                         f"the pores only, not {type(material.solid).__name__} with "
                         f"{type(gas.eos).__name__}")
    return use_numba(backend, solid,
                     f"supports the Hayes solid only, not {type(material.solid).__name__}")


def _relaxation(mut, omega, omega_speed, u_max, phi0, material):
    """The relaxation time mut [s] of a piston run and the wave speed D_ref [m/s] that
    Omega refers to (None when mut is given)."""
    D_ref = None
    if mut is None:
        omega = check_omega(omega)
        if omega_speed is None:
            # the wave a history drives is set by its largest speed: a piston that
            # stops ends at rest, and the final speed's wave (a 1 mm/s viscoelastic
            # one) would give a relaxation time ~10x too long and cells ~3x too coarse
            try:
                es = end_state(up=u_max, phi0=phi0, material=material)
                D_ref = es.D if es.regime in ("single", "elastic") else None
            except InputError:
                D_ref = None
            if D_ref is None:
                raise InputError(f"omega needs a wave speed to become a relaxation time "
                                 f"(mut = muc / (rhos0 D^2 omega)), and the piston's largest "
                                 f"speed {u_max:.6g} m/s drives no single steady wave to take "
                                 "it from (it lies in the two-wave regime); give "
                                 "omega_speed [m/s] or mut [s]")
        else:
            D_ref = check_positive("omega_speed", omega_speed, "m/s")
        mut = relaxation_time(omega, D_ref, material)
    else:
        mut = check_positive("mut", mut, "s")
    return mut, D_ref


def _bed_size(u_max, phi0, material, t_end, length, ncells):
    """The end state at the largest piston speed, the bed length [m], its cells and
    the compaction length L [m] (defaults: the fastest wave's reach, ten cells per L)."""
    # the default bed and cells follow the fastest wave the piston drives (the
    # precursor of a two-wave structure), not the speed omega refers to
    es_max = end_state(up=u_max, phi0=phi0, material=material)
    D_est = es_max.precursor.D if es_max.regime == "two-wave" else es_max.D
    L = material.compaction.muc / (material.solid.rhos0 * D_est)
    if length is None:
        length = 2.0 * 1.2 * D_est * t_end
    length = check_positive("length", length, "m")
    if length < 1e-9:
        raise InputError(f"length = {length:g} m: a bed shorter than 1 nm holds no grains; "
                         "give the bed length in metres (e.g. 3e-3)")
    if ncells is None:
        # ten cells per compaction length, and never fewer than the ten the scheme needs
        ncells = max(10, int(math.ceil(10.0 * length / L)))
    ncells = as_int("ncells", ncells)
    if ncells < 10:
        raise InputError(f"ncells = {ncells}: give at least 10 cells")
    if length / ncells > 0.5 * L:
        raise InputError(f"ncells = {ncells} gives cells of {length / ncells:.3g} m, more "
                         f"than half the compaction length L = muc/(rhos0 D) = {L:.3g} m: "
                         f"the wave would not be resolved; use ncells >= "
                         f"{math.ceil(2.0 * length / L)}")
    if ncells > 2_000_000:
        raise InputError(f"ncells = {ncells} is too many; shorten the bed or t_end")
    return es_max, length, ncells, L


def solve_piston(up: Any, t_end: float, phi0: float = 0.81, material: Material | str = HMX,
                 omega: float = 1e4, omega_speed: float | None = None,
                 mut: float | None = None, length: float | None = None,
                 ncells: int | None = None, right: str | Boundary = "open",
                 snapshots: int = 200,
                 cfl: float = 0.4, q_quad: float = 1.0, q_lin: float = 0.3,
                 q_limiter: bool = True, relaxation: str = "trapezoid",
                 grain: str | None = None, element: str = "P1", nr: int = 50,
                 melting: bool = True, grain_dT: float = 5.0, grain_dtau: float = 0.1,
                 kinetics: Any = None, progress: bool = False,
                 backend: str = "auto", ignition: str = "local",
                 ignition_threshold: float | None = None,
                 tension: float = 0.0, heat_capacity: str = "constant",
                 stop_at_ignition: bool = False, rate_law: Any = None,
                 gas: GasPhase | None = None) -> PistonResult:
    """Drive a granular bed with a piston and follow the compaction in time (bulk only).

    Parameters
    ----------
    up : float, callable or (n, 2) array
        Piston speed [m/s]: constant, ``up(t)``, or (t [s], up [m/s]) pairs.
    t_end : float
        End time [s].
    phi0 : float
        Initial solid volume fraction [-].
    material : Material or str
    omega : float
        Omega of the steady model [-], converted to mut with ``omega_speed``.
    omega_speed : float, optional
        The wave speed D [m/s] that ``omega`` refers to; default the steady wave speed
        of the piston's largest speed (single-wave or elastic regime only; a piston that
        stops is referred to the wave it drove, not to rest).
    mut : float, optional
        No-load relaxation time [s]; overrides ``omega``.
    length : float, optional
        Bed length [m]; default: twice the distance a wave at 1.2 x the steady speed
        runs in t_end.
    ncells : int, optional
        Cells; default: 10 per compaction length L = muc / (rhos0 D).
    right : {"open", "wall", "free"} or Boundary
        The right end (:mod:`.boundary`): "open" (default) a wall that nothing must
        reach (``reached_right`` says if it was), "wall" a rigid wall, "free" a free
        surface, or a boundary object: ``Traction(p)``, ``Velocity(u)``,
        ``Impedance(Z)`` or a :class:`~.boundary.Boundary` subclass of one's own.
    snapshots : int
        Stored snapshots (evenly spaced in time, both ends included).
    cfl : float
        CFL number [-] in (0, 1]: ``dt = cfl min(dx / (cs + 4 q_quad abs(du)))``, the solid
        sound speed plus the quadratic viscosity's signal speed.  The linear term
        (q_lin) is not in the bound; it is stable with it at q_lin <= 0.3 and the
        default 0.4 (every test runs there), not proven for larger q_lin.
    q_quad, q_lin : float
        Quadratic and linear artificial-viscosity coefficients [-].  With q_lin = 0.3
        the solid shock at the head of a supersonic wave rises monotonically over ~4
        cells (0.05 left +-20 % post-shock oscillations in Ps that would feed the hot
        spots); the subsonic 500 m/s structure is unchanged by it (tests).
    q_limiter : bool
        Scale q by the monotonic limiter of :meth:`Bed.viscosity`: q vanishes where the
        velocity is smooth on the grid (second order in a dispersed wave) and stays
        whole at a shock.
    relaxation : {"trapezoid", "euler"}
        ``"trapezoid"`` (default): the relaxations by the trapezoidal rule, Strang-split
        around the hydro step (relax dt/2, hydro dt, relax dt/2): second order in space
        and time with the limiter.  ``"euler"``: backward Euler after the hydro step,
        first order (the scheme before; kept for comparison).
    grain : {None, "none", "fem", "fd"} or RadialModel
        A localization sphere in every cell (:mod:`.hotspots`), batched; None or
        "none" (the configuration's spelling): bulk only; a radial model object is
        used as given (``nr``, ``element`` ignored).
    element, nr, melting :
        Grain-model settings, as in :func:`femhotspot.solve_wave`.
    heat_capacity : str
        The grains' Cv(T), as ``hotspot.heat_capacity`` ("constant": solid.Cv;
        "hmx-eoslib").  The bulk keeps its EOS's constant Cv.
    grain_dT : float
        Largest hot-spot temperature rise per (sub-cycled) grain step [K].
    grain_dtau : float
        Largest grain step as a fraction of the hot spot's conduction time [-].
    kinetics : Kinetics or str, optional
        Decomposition kinetics of the grains (default the material's, inert for HMX);
        with reacting kinetics each cell records its ignition time
        (``PistonResult.t_ignition``, ``summary()["ignited"]``).
    rate_law : RateLaw, optional
        A decomposition law of one's own (:class:`femhotspot.grain.reaction.RateLaw`,
        one progress variable or several) in place of the kinetics' Arrhenius law, with
        their heat of reaction (reacting kinetics and a grain model needed).
    progress : bool
        A tqdm bar over time.
    backend : {"auto", "numba", "numpy"}
        The bulk step: ``"numba"`` compiles it (:mod:`._kernel`; Hayes solid; with a
        gas phase :mod:`._gaskernel`, JWLProducts or StiffenedGas in the pores; numba
        is a dependency), ``"numpy"`` runs it on whole arrays; ``"auto"`` (default)
        takes numba when it is installed and supports the materials.  The two agree
        to round-off (tests); numba is ~10x faster at thousands of cells.  The grains
        and the surface burn are the same batched numpy models either way.
    ignition, ignition_threshold : str, float, optional
        Ignition criterion of reacting grains and its threshold, as ``hotspot.ignition``
        and ``hotspot.ignition_threshold`` (default "local": a node reacted >= 0.5);
        the result's ``info`` names them.
    tension : float
        Tension cut-off [Pa]: the largest tensile mixture stress the bed carries before
        its grains separate (module docstring); default 0.
    stop_at_ignition : bool
        With reacting grains: end the run at the first snapshot after a parcel ignites
        (``t`` then ends there, ``info["stopped_at_ignition"]`` is True); a parcel that
        summary() counts, one that started beyond ``start_length`` (the start-up's
        parcels, heated by the piston's start, run on).  The inert bed
        no longer describes the bed after ignition, and a sweep for the time and
        distance to ignition need not pay for the rest of the window; ``t_ignition`` is
        the grain's own, not the snapshot's.

    Returns
    -------
    PistonResult
    """
    t0_wall = time.perf_counter()
    material = resolve_material(material)
    if kinetics is not None:
        material = material.replace(kinetics=kinetics)
    phi0 = check_phi0(phi0, material)
    t_end = check_positive("t_end", t_end, "s", "give the end time of the run")
    if t_end < 1e-15:
        raise InputError(f"t_end = {t_end:g} s is below 1 fs, shorter than any step the bed "
                         "can take; give the end time of the run in seconds (e.g. 1e-6)")
    # the CLI and the configuration check these ranges; the API must too
    for name, value, lo, hi, hint in (
            ("cfl", cfl, 0.0, CFL_MAX, f"a CFL number in (0, {CFL_MAX:g}]; default 0.4"),
            ("q_quad", q_quad, 0.0, 100.0, "a viscosity coefficient in [0, 100]; default 1"),
            ("q_lin", q_lin, 0.0, 100.0, "a viscosity coefficient in [0, 100]; default 0.3")):
        x = as_real(name, value, "-")
        if not (math.isfinite(x) and (lo < x if name == "cfl" else lo <= x) and x <= hi):
            raise InputError(f"{name} = {value!r} is out of range: {hint}")
    history = piston_history(up)
    right = resolve_boundary(right)
    snapshots = as_int("snapshots", snapshots)
    if snapshots < 2:
        raise InputError("snapshots must be >= 2")
    u_max = peak_speed(history, t_end)
    if u_max <= 0.0:
        raise InputError("the piston never moves (up = 0 throughout)")
    mut, D_ref = _relaxation(mut, omega, omega_speed, u_max, phi0, material)
    es_max, length, ncells, L = _bed_size(u_max, phi0, material, t_end, length, ncells)
    _check_budget(history, t_end, phi0, length, ncells, right, snapshots, cfl,
                  grain is not None, material, es_max)
    if relaxation not in ("trapezoid", "euler"):
        raise InputError(f"relaxation = {relaxation!r}; use 'trapezoid' (second order, "
                         "the default) or 'euler' (first order)")
    strang = relaxation == "trapezoid"
    if gas is not None and not isinstance(gas, GasPhase):
        raise InputError(f"gas = {gas!r} must be a GasPhase (femhotspot.transient.gas) or "
                         "None, e.g. GasPhase(AIR, density=1.177, pressure=101325)")
    use_jit = _use_kernel(backend, material, gas)
    if isinstance(grain, str) and grain.lower() == "none":
        grain = None        # the configuration's and the CLI's spelling
    if grain is None and kinetics is not None and not resolve_kinetics(kinetics).inert:
        raise InputError("kinetics react in the grains, and this run has none: give "
                         "grain='fem' or 'fd' (CLI: --grain fem), or leave kinetics out")
    tension = as_real("tension", tension, "Pa")
    if not (math.isfinite(tension) and tension >= 0.0):
        raise InputError(f"tension = {tension!r} [Pa] must be a finite number >= 0 (the "
                         "tensile stress the bed carries before its grains separate; 0, "
                         "the default, for a granular bed)")
    if not isinstance(stop_at_ignition, (bool, np.bool_)):
        raise InputError(f"stop_at_ignition = {stop_at_ignition!r} must be True or False")
    bed = Bed(material, phi0, ncells, length, mut, q_quad, q_lin, q_limiter, tension, gas)
    hs = None
    start_length = None
    if grain is not None:
        start_length = _start_length(es_max, phi0, mut, material)
        from ..grain import RadialModel
        from .hotspots import CellHotspots, ClassHotspots

        if not isinstance(grain, RadialModel) and grain not in ("fem", "fd"):
            raise InputError(f"grain = {grain!r}; use None, 'fem', 'fd' or a radial model "
                             "object (femhotspot.grain.RadialModel)")
        # a bed of several grain sizes: one sphere per class in every cell
        kind = CellHotspots if material.grain.sizes is None else ClassHotspots
        hs = kind(ncells, material, grain, element, as_int("nr", nr), bool(melting),
                          check_positive("grain_dT", grain_dT, "K"),
                          dtau_step=check_positive("grain_dtau", grain_dtau, "-"),
                          ignition=ignition, ignition_threshold=ignition_threshold,
                          heat_capacity=heat_capacity, rate_law=rate_law)
    if gas is not None and gas.burn is not None and (hs is None or not hs.reacting):
        raise InputError("gas.burn burns the parcels that ignite, and this run has no "
                         "reacting grains to ignite them: give kinetics (e.g. 'henson') and "
                         "grain='fem' or 'fd', or leave burn out")
    if rate_law is not None and hs is None:
        raise InputError("rate_law acts in the grains, and this run has none: give "
                         "grain='fem' or 'fd' (and reacting kinetics)")
    if stop_at_ignition and (hs is None or not hs.reacting):
        raise InputError("stop_at_ignition = True needs reacting grains to stop at: give "
                         "kinetics (e.g. 'henson') and grain='fem' or 'fd' (CLI: "
                         "--kinetics henson --grain fem), or leave stop_at_ignition out")
    watch = None
    if stop_at_ignition:
        # the parcels whose ignition summary() reports (PistonResult._formed): a start-up
        # parcel's ignition is the impulsive start's, not the wave's, and does not stop it
        # (every parcel when start_length is unknown; none when the bed is shorter than
        # it: then no ignition summary() reports can happen, and the run goes on)
        x0 = (np.cumsum(bed.dm) - 0.5 * bed.dm) / bed.rho0
        watch = x0 >= start_length if start_length is not None else np.ones(x0.size, bool)
    stepper = ((JitStepper if gas is None else GasJitStepper) if use_jit else NumpyStepper)
    ctrl = Controller(bed, hs, history, t_end, snapshots, progress, stop_at_ignition, watch,
                       right, up_max=u_max)
    from .._jit import one_blas_thread

    with one_blas_thread() if use_jit else contextlib.nullcontext():
        ctrl.run(lambda: stepper(bed, strang, relaxation, right, cfl, hs is not None),
                 strang)
    return _piston_result(ctrl, material, phi0, mut, u_max, t_end, length, L, D_ref,
                          relaxation, q_limiter, tension, use_jit, start_length,
                          heat_capacity, time.perf_counter() - t0_wall)


def _piston_result(ctrl: Controller, material, phi0, mut, u_max, t_end, length, L,
                   D_ref, relaxation, q_limiter, tension, use_jit, start_length,
                   heat_capacity, seconds) -> PistonResult:
    """The :class:`PistonResult` of a finished run."""
    bed, hs, history = ctrl.bed, ctrl.hs, ctrl.history
    ncells = bed.phi.size
    far = slice(int(0.95 * ncells), ncells)
    # relative to the run's own amplitudes: the frozen (no-compaction) sound front of
    # an impulsive start outruns every wave and reaches any finite bed with an
    # exponentially small foot (1e-8 of up at 60 m/s in 24 mm) that changes nothing
    reach_u, reach_phi = 1e-4 * u_max, 1e-4 * max(float(bed.phi.max()) - phi0, 1e-12)
    u_far = float(np.max(np.abs(bed.u[far])))
    phi_far = float(np.max(np.abs(bed.phi[far] - phi0)))
    reached = bool(u_far > reach_u or phi_far > reach_phi)
    mass_err = abs(float(bed.dm.sum()) - ctrl.mass0) / ctrl.mass0
    arrays = {k: (np.array(v) if v else None) for k, v in ctrl.store.items()}
    if hs is not None and hs.reacting:
        arrays["t_ignition"] = hs.t_ignition.copy()
    if hs is not None and material.grain.sizes is not None:
        arrays["class_R0"] = np.array(material.grain.sizes.radii)
        arrays["class_mass_fraction"] = np.array(material.grain.sizes.mass_fractions)
        arrays["class_T_peak"] = np.array([p.T_peak for p in hs.parts])
        if hs.reacting:
            arrays["class_t_ignition"] = hs.class_t_ignition
    if ctrl.fronts:
        arrays["fronts_history"] = np.array(ctrl.fronts).T
    info_extra = {}
    if bed.gas is not None:
        info_extra = {"gas": bed.gas.eos.name, "gas_density": float(bed.gas.density),
                      "gas_pressure": float(bed.gas.pressure),
                      "burn": repr(bed.gas.burn), "mass_burnt": bed.mass_burnt,
                      "energy_carried": bed.energy_carried}
    if hs is not None:
        _, _, _, Tfin, _ = bed.thermo(bed.v, bed.e, bed.phi, bed.phit, bed.eg)
        info_extra = {**info_extra, "grain_steps": hs.steps,
                      "grain_ledger_error": hs.ledger_error(Tfin),
                      "grain_model": hs.model.name, "nr": hs.model.ncells,
                      "start_length": start_length, "heat_capacity": heat_capacity}
        if hs.reacting:
            info_extra.update({"ignition_criterion": hs.rx.criterion,
                               "ignition_threshold": hs.rx.threshold,
                               "kinetics": material.kinetics.name,
                               "rate_law": repr(hs.rx.rate_law)})
    m = np.cumsum(bed.dm) - 0.5 * bed.dm
    from ..checks import warn_extrapolated

    warn_extrapolated(f"the piston run (largest piston speed {u_max:.6g} m/s)",
                      T=float(np.nanmax(arrays["T_bulk"])),
                      P=float(np.nanmax(arrays["Ps"])))
    return PistonResult(t=ctrl.out_t, m=m, energy_error=ctrl.err, mass_error=mass_err,
                        steps=ctrl.steps, seconds=seconds, mut=mut,
                        reached_right=reached, phi0=phi0,
                        info={"work": ctrl.work, "work_right": ctrl.stepper.work_right,
                              "right": ctrl.right.name, "length": length, "L": L,
                              "D_ref": D_ref,
                              "up_max": float(u_max), "up_end": float(history(t_end)),
                              "relaxation": relaxation, "q_limiter": bool(q_limiter),
                              "tension": tension,
                              "backend": "numba" if use_jit else "numpy",
                              "rhos0": float(material.solid.rhos0),
                              "cell_steps": ctrl.stepper.cell_steps,
                              "u_far": u_far, "phi_far": phi_far,
                              "phi_yield": _phi_yield(phi0, material),
                              "t_end": float(t_end), "stopped_at_ignition": ctrl.stopped,
                              **info_extra},
                        **arrays)


def _phi_yield(phi0: float, material: Material) -> float | None:
    """phi of the yield state (the two-wave precursor's end state), or None."""
    try:
        return float(yield_state(phi0=phi0, material=material).phi)
    except FemhotspotError:
        return None


def solve_piston_config(config: Any, up: Any = None, progress: bool = False) -> PistonResult:
    """Run the piston case that a :class:`~femhotspot.config.RunConfig` describes.

    The configuration is transient when ``config.piston.t_end`` is set (see
    :class:`~femhotspot.config.PistonSettings`); ``femhotspot piston --config/--set`` and a
    sweep's piston cases run through here.

    Parameters
    ----------
    config : RunConfig
    up : float, callable or (n, 2) array, optional
        A piston history that replaces ``config.wave.up`` [m/s] (a table or a callable
        cannot be written in TOML).
    progress : bool
        A tqdm bar over time.
    """
    from ..config import HotspotNumerics, RunConfig

    if not isinstance(config, RunConfig):
        raise InputError(f"config must be a RunConfig, got {type(config).__name__}")
    pc, w = config.piston, config.wave
    if not pc.transient:
        raise InputError("this configuration is steady: set piston.t_end [s] to run it as "
                         "a piston (e.g. --set piston.t_end=2e-5)")
    if not config.material.kinetics.inert and pc.grain == "none":
        raise InputError(f"kinetics {config.material.kinetics.name!r} react in the grains, "
                         "and this piston run has none: set piston.grain = 'fem' (CLI: "
                         "--grain fem), or leave the kinetics out")
    if config.hotspot.melting_law != "constant" and pc.grain != "none":
        raise InputError(f"hotspot.melting_law = {config.hotspot.melting_law!r} is not in "
                         "the piston solver yet (its grains melt at grain.Tm); use it with "
                         "the steady wave, or set hotspot.melting_law = 'constant'")
    if config.hotspot.nr != HotspotNumerics().nr and pc.grain != "none":
        raise InputError(f"hotspot.nr = {config.hotspot.nr} is the steady wave's radial "
                         f"grid; a piston run's grains use piston.nr (now {pc.nr}): set "
                         f"piston.nr={config.hotspot.nr} (CLI: --nr) instead")
    if up is None:
        if pc.up_table is not None:
            up = np.array(pc.up_table, dtype=float)
        elif w.up is None:
            raise InputError(f"a piston run needs the piston speed wave.up [m/s] (or a "
                             f"history piston.up_table), not the wave speed wave.D = "
                             f"{w.D!r} (set wave.up=...)")
        else:
            up = w.up
    if pc.rise is not None and pc.rise > 0.0:
        if pc.up_table is not None:
            raise InputError(f"piston.rise = {pc.rise:g} s and piston.up_table both shape "
                             "the piston's start; give one (a table carries its own rise)")
        if not isinstance(up, (int, float, np.floating, np.integer)):
            raise InputError(f"piston.rise = {pc.rise:g} s ramps a constant piston speed "
                             "(wave.up); a given history carries its own rise")
        from .piston import ramp

        up = ramp(float(up), pc.rise, smooth=True)
    # wave.omega_speed / wave.mut are the relaxation time of both solvers;
    # piston.omega_speed / piston.mut are their older spelling, still read
    omega_speed, mut = w.omega_speed, w.mut
    for name, old in (("omega_speed", pc.omega_speed), ("mut", pc.mut)):
        new = getattr(w, name)
        if old is not None and new is not None and old != new:
            raise InputError(f"piston.{name} = {old!r} and wave.{name} = {new!r} disagree; "
                             f"give wave.{name} only (piston.{name} is its older name)")
    omega_speed = omega_speed if omega_speed is not None else pc.omega_speed
    mut = mut if mut is not None else pc.mut
    if mut is not None and (omega_speed is not None or w.omega != 1e4):
        raise InputError(f"mut = {mut:g} s contradicts omega = {w.omega:g}"
                         + (f" at omega_speed = {omega_speed:g} m/s" if omega_speed else "")
                         + "; give the relaxation time one way: wave.mut [s], or "
                         "wave.omega [-] with wave.omega_speed [m/s]")
    return solve_piston(up, pc.t_end, phi0=w.phi0, material=config.material, omega=w.omega,
                        omega_speed=omega_speed, mut=mut, length=pc.length,
                        ncells=pc.ncells, right=pc.right, snapshots=pc.snapshots,
                        cfl=pc.cfl, q_quad=pc.q_quad, q_lin=pc.q_lin,
                        grain=None if pc.grain == "none" else pc.grain,
                        element=config.hotspot.element, nr=pc.nr,
                        melting=config.hotspot.melting, grain_dT=pc.grain_dT,
                        grain_dtau=pc.grain_dtau, relaxation=pc.relaxation,
                        q_limiter=pc.q_limiter, ignition=config.hotspot.ignition,
                        tension=pc.tension, heat_capacity=config.hotspot.heat_capacity,
                        stop_at_ignition=bool(pc.stop_at_ignition),
                        ignition_threshold=config.hotspot.ignition_threshold,
                        progress=progress,
                        gas=gas_phase(pc.gas, pc.gas_density, pc.gas_pressure, pc.burn_rate,
                                      pc.burn_pressure, pc.burn_n))
