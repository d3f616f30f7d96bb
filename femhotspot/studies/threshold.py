"""Critical piston speed: the slowest steady compaction wave (or two-wave structure)
whose hot spots ignite.

:func:`ignition_threshold` brackets the piston speed up between a speed that does not
ignite and one that does, each probe a full coupled reacting wave
(:func:`femhotspot.solve`), and narrows the bracket by k-section: every round probes
``width`` speeds spaced evenly inside it, in parallel through the sweep executors (a
process pool or a Dask client's executor), and keeps the sub-interval where ignition
starts.  It assumes that ignition is monotone in up (a faster piston heats the hot
spots more; every probe is returned so this can be checked).

The search runs from just above the yield state's particle speed u_y (14.40 m/s at
phi0 = 0.81; from 16.2 m/s, :data:`START_FRACTION`): below the single-wave limit
(106.07 m/s) each probe is the steady two-wave structure
(:mod:`femhotspot.steady.twowave`), above it the single wave.  Below u_y the bed
does not yield (a viscoelastic wave, no plastic work); a bed whose weakest plastic
wave searched already ignites is reported as such (``below_steady_range``, which now
means only "below the search's start, near u_y") instead of inventing a number.

Relaxation time.  Two waves have two speeds, so Omega alone does not set the no-load
relaxation time.  Unless the base configuration gives ``wave.omega_speed`` or
``wave.mut``, the search refers ``wave.omega`` to D_min, the slowest single wave's
speed: one relaxation time mut = muc / (rhos0 D_min^2 Omega) for every probe, two-wave
or single (a bed has one), equal at the single-wave limit to the thesis' Omega at the
wave's own speed.  The result records it (``mut``).

Grain grid.  The threshold depends on the grain grid (nr = 16 put the 25 um bed below
106 m/s where nr = 30 and 100 put it at 109.5 m/s), so by default each threshold is
searched again on a grid twice as fine, in a narrow bracket around the first, until
two successive grids agree within ``grid_rtol`` (1 %) or ``max_nr`` is reached; the
result is the finest grid's, with every grid's bracket in ``grids`` and ``converged``
saying whether the last two agreed.  "Agree" means for certain: each grid's bracket
is narrowed to a quarter of grid_rtol (:data:`GRID_BRACKETS`; tighter than ``rtol``
where that is wider) and the largest difference the two brackets allow must be within
grid_rtol (:func:`grids_agree`).

:func:`threshold_map` repeats it over grain radii R0 and volume fractions phi0.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import RunConfig, apply_overrides
from ..errors import InputError, NumericalError
from ..material.sizes import GrainSizes, representative_radius
from ..steady.endstate import YIELD_GAP, single_wave_limit
from .sweep import (
    children_ignore_sigint,
    describe_failure,
    make_executor,
    run_case,
    shutdown_executor,
)

__all__ = ["ignition_threshold", "ThresholdResult", "threshold_map", "START_FRACTION",
           "GRID_BRACKETS", "grids_agree"]

#: Where the default search starts: u_y + START_FRACTION (up_min - u_y).  The plastic
#: wave weakens to nothing as up -> u_y and its length diverges (0.08 m at 20 m/s, 0.29 m
#: at 16 m/s, 65 m and a budget-stopped integration at 14.42 m/s), so the search starts
#: a little above u_y, at 16.2 m/s for phi0 = 0.81.
START_FRACTION = 0.02
#: With a grid check every bracket is narrowed to this fraction of ``grid_rtol``, so
#: that the test whether two grids agree (:func:`grids_agree`) is not decided by the
#: brackets' widths.
GRID_BRACKETS = 0.25


@dataclass
class ThresholdResult:
    """What :func:`ignition_threshold` returns.

    Attributes
    ----------
    up_threshold : float or None
        Slowest probed piston speed that ignites (the upper end of the final bracket,
        on the finest grain grid) [m/s]; None when none ignites or the weakest plastic
        wave already does.
    up_lo, up_hi : float or None
        Final bracket: fastest probe that did not ignite, slowest that did [m/s].  A
        bed whose slowest steady wave ignites has no lower end (``up_lo`` None, the
        threshold lies below ``up_hi``, the single-wave limit); one that does not
        ignite up to the search's top has no upper end (``up_hi`` None, ``up_lo`` the
        top).
    width : float or None
        up_hi - up_lo [m/s] (None without both ends).
    below_steady_range : bool
        The weakest plastic wave searched (the default lower end, just above u_y:
        :data:`START_FRACTION`) already ignites: the threshold lies below it, near or
        below u_y, where the bed does not yield.
    nr : int
        Radial cells of the grain grid the reported bracket was found on [-].
    converged : bool or None
        The last two grids' thresholds agree within ``grid_rtol`` (None: no grid check).
    grids : list of dict
        Every grid searched: ``nr``, ``up_lo``, ``up_hi`` [m/s].
    regime : str or None
        ``"two-wave"`` or ``"single"``: the structure at the threshold.
    mut : float or None
        The no-load relaxation time of every probe [s].
    notes : list of str
        What the search did not reach (a bracket wider than asked after
        ``max_rounds``).
    probes : list of dict
        Every probe: ``up`` [m/s], ``ignited``, ``t_ignition`` [s], ``T_peak`` [K],
        ``status``.
    seconds : float
        Wall time [s].
    """

    up_threshold: float | None
    up_lo: float | None
    up_hi: float | None
    width: float | None
    below_steady_range: bool
    phi0: float
    R0: float               # [m]; a distribution's mass-median radius
    probes: list = field(default_factory=list)
    seconds: float = 0.0
    nr: int | None = None
    converged: bool | None = None
    grids: list = field(default_factory=list)
    regime: str | None = None
    mut: float | None = None
    notes: list = field(default_factory=list)

    def as_row(self) -> dict[str, Any]:
        """One CSV row."""
        change = None
        if len(self.grids) >= 2 and self.grids[-1]["up_hi"] and self.grids[-2]["up_hi"]:
            change = self.grids[-1]["up_hi"] / self.grids[-2]["up_hi"] - 1.0
        return {"phi0": self.phi0, "R0": self.R0, "up_threshold": self.up_threshold,
                "up_lo": self.up_lo, "up_hi": self.up_hi, "width": self.width,
                "below_steady_range": self.below_steady_range, "regime": self.regime,
                "nr": self.nr, "converged": self.converged, "grid_change": change,
                "mut": self.mut, "probes": len(self.probes), "seconds": self.seconds}


def _probe_config(base: RunConfig, up: float) -> dict:
    cfg = apply_overrides(base, [f"wave.up={float(up)!r}"])
    return cfg.to_dict()


def _relaxation_base(base: RunConfig) -> tuple[RunConfig, float]:
    """The base configuration with its relaxation time fixed for every probe (see the
    module docstring) and that time mut [s]."""
    from ..material.scaling import relaxation_time
    from ..steady.endstate import minimum_wave_speed

    w, mat = base.wave, base.material
    if w.mut is not None:
        return base, float(w.mut)
    if w.omega_speed is None:
        dmin = minimum_wave_speed(w.phi0, mat)
        base = dataclasses.replace(base, wave=dataclasses.replace(w, omega_speed=dmin))
    w = base.wave
    return base, float(relaxation_time(w.omega, w.omega_speed, mat))


def ignition_threshold(base: RunConfig, up_lo: float | None = None, up_hi: float = 2000.0,
                       rtol: float = 0.01, executor: Any = None, width: int | None = None,
                       max_rounds: int = 30, progress: bool = False,
                       grid_check: bool = True, grid_rtol: float = 0.01,
                       max_nr: int = 400) -> ThresholdResult:
    """Slowest piston speed whose steady wave (or two-wave structure) ignites its hot
    spots, converged in the grain grid.

    Parameters
    ----------
    base : RunConfig
        Everything but the speed: reacting kinetics and a grain model are required
        (``kinetics.preset``, ``hotspot.model``); ``hotspot.dwell`` is honoured; the
        relaxation time as ``wave.mut`` or ``wave.omega`` with ``wave.omega_speed``
        (default: Omega referred to D_min; module docstring).
    up_lo : float, optional
        Lower end of the search [m/s]; default u_y + 2 % of the two-wave range
        (:data:`START_FRACTION`; 16.2 m/s at phi0 = 0.81).
    up_hi : float
        Upper end [m/s]; must ignite.
    rtol : float
        Stop when the bracket is narrower than rtol * up_hi [-].
    executor : None, int or concurrent.futures.Executor
        As for :func:`femhotspot.studies.sweep.sweep`; a pool of n workers probes n speeds per
        round.
    width : int, optional
        Speeds per round (default: the pool size, at least 1; 2 for an executor of
        unknown size).
    max_rounds : int
        Bound on the rounds.
    progress : bool
        A tqdm bar on stderr over the probes (the two ends, then ``width`` per round
        until the bracket is ``rtol`` wide), the current bracket beside it.
    grid_check : bool
        Search again on grids of 2, 4, ... times ``hotspot.nr`` cells until two
        successive thresholds agree within ``grid_rtol`` [-] or the grid would exceed
        ``max_nr`` [-] (module docstring).

    Returns
    -------
    ThresholdResult
    """
    t0 = time.perf_counter()
    rtol, grid_rtol, max_rounds, max_nr, width = _check_search(
        base, rtol, grid_rtol, max_rounds, max_nr, width, grid_check)
    phi0 = base.wave.phi0
    base, mut = _relaxation_base(base)
    start, lo, hi, limit = _search_range(base, up_lo, up_hi)
    # with a grid check the brackets are narrowed to a quarter of grid_rtol, so
    # that two grids can be told apart from two brackets' widths (module docstring)
    tol = min(rtol, GRID_BRACKETS * grid_rtol) if grid_check else rtol
    search = _Search(base, executor, width, max_rounds)
    if progress:
        search.open_bar(_stage_probes(lo, hi, tol, search.width), phi0)
    R0 = representative_radius(base.grain.R0)
    grids: list[dict] = []
    nr = int(base.hotspot.nr)
    converged = None
    clean = False
    try:
        below, top = search.run([lo, hi], base)
        if below or not top:
            clean = True
            # the end that is not a bracket end is None: a CSV row or a figure then
            # cannot show a band from u_y to the search's top; "below the steady
            # range" only when the lower end is the default, just above u_y; a given
            # up_lo that ignites bounds the threshold from above only
            return ThresholdResult(
                up_threshold=None, up_lo=None if below else hi,
                up_hi=lo if below else None, width=None,
                below_steady_range=bool(below) and up_lo is None, phi0=phi0, R0=R0,
                probes=search.probes, seconds=time.perf_counter() - t0, nr=nr, mut=mut)
        lo, hi = search.narrow(lo, hi, base, tol)
        grids.append({"nr": nr, "up_lo": lo, "up_hi": hi})
        while grid_check and 2 * nr <= max_nr:
            nr *= 2
            cfg = apply_overrides(base, [f"hotspot.nr={nr}"])
            a, b = search.bracket(lo, hi, cfg, tol, start)
            lo2, hi2 = search.narrow(a, b, cfg, tol)
            grids.append({"nr": nr, "up_lo": lo2, "up_hi": hi2})
            converged = grids_agree((lo, hi), (lo2, hi2), grid_rtol)
            lo, hi = lo2, hi2
            if converged:
                break
        clean = True
    finally:
        search.close(clean)
    return ThresholdResult(up_threshold=hi, up_lo=lo, up_hi=hi, width=hi - lo,
                           below_steady_range=False, phi0=phi0, R0=R0,
                           probes=search.probes, seconds=time.perf_counter() - t0, nr=nr,
                           converged=converged, grids=grids,
                           regime="two-wave" if hi < limit else "single", mut=mut,
                           notes=search.notes)


def _check_search(base, rtol, grid_rtol, max_rounds, max_nr, width, grid_check):
    """The search's settings, checked: (rtol, grid_rtol, max_rounds, max_nr, width),
    or an InputError naming the one at fault."""
    if not isinstance(base, RunConfig):
        raise InputError(f"base must be a RunConfig (femhotspot.config.load_config(...)), "
                         f"got {type(base).__name__}")
    if base.kinetics.inert:
        raise InputError("ignition-threshold needs reacting kinetics, and kinetics is inert "
                         "(Z = 0): set kinetics.preset (e.g. 'henson'), or leave it unset "
                         "for the command's default, henson")
    if base.hotspot.model == "none":
        raise InputError("ignition-threshold needs a grain model: hotspot.model = 'fem' or "
                         "'fd'")
    rtol = _loop_setting("rtol", rtol, float, 0.0, 1.0,
                         "a relative bracket width in (0, 1), e.g. 0.01")
    grid_rtol = _loop_setting("grid_rtol", grid_rtol, float, 0.0, 1.0,
                              "a relative tolerance in (0, 1), e.g. 0.01")
    max_rounds = _loop_setting("max_rounds", max_rounds, int, 1, None,
                               "an integer >= 1 (rounds of the k-section)")
    max_nr = _loop_setting("max_nr", max_nr, int, 1, None, "an integer >= 1")
    if grid_check and max_nr < 2 * int(base.hotspot.nr):
        raise InputError(f"max_nr = {max_nr} leaves no finer grid to check hotspot.nr = "
                         f"{base.hotspot.nr} against (the check needs max_nr >= "
                         f"{2 * int(base.hotspot.nr)}); raise max_nr, or turn the grid "
                         "check off (grid_check=False, --no-grid-check)")
    if width is not None:
        width = _loop_setting("width", width, int, 1, None,
                              "an integer >= 1 (speeds probed per round)")
    return rtol, grid_rtol, max_rounds, max_nr, width


def _search_range(base: RunConfig, up_lo, up_hi) -> tuple[float, float, float, float]:
    """(start, lo, hi, limit) [m/s]: the default lower end u_y + START_FRACTION of the
    two-wave range, the search's ends, checked, and the single-wave limit."""
    from ..steady.endstate import yield_state

    phi0 = base.wave.phi0
    limit = single_wave_limit(phi0=phi0, material=base.material)
    u_y = yield_state(phi0, base.material).u
    start = u_y + START_FRACTION * (limit - u_y)
    lo = start if up_lo is None else float(up_lo)
    hi = float(up_hi)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise InputError(f"the speed bracket [{lo:g}, {hi:g}] m/s must satisfy "
                         "0 < up_lo < up_hi")
    if lo <= u_y * (1.0 + YIELD_GAP):
        raise InputError(f"up_lo = {lo:.10g} m/s is not above the yield state's particle "
                         f"speed {u_y:.10g} m/s at phi0 = {phi0:g} by {YIELD_GAP:g} or "
                         "more: slower pistons do not make the bed yield (no plastic work "
                         "heats the grains), and just above it the plastic wave is "
                         "infinitely long; use a larger up_lo, or leave it unset")
    return start, lo, hi, limit


class _Search:
    """The probes of one threshold search: where they run (in this process or on an
    executor, ``width`` per round), what they found (``probes``, ``notes``) and the
    progress bar over them."""

    def __init__(self, base: RunConfig, executor, width, max_rounds: int):
        self.base = base
        self.ex, self.owned = make_executor(executor)
        if width is None:
            width = executor if isinstance(executor, int) and not isinstance(
                executor, bool) else (1 if self.ex is None else 2)
        self.width = width
        self.max_rounds = max_rounds
        self.probes: list[dict] = []
        self.notes: list[str] = []
        self.bar = None

    def open_bar(self, total: int, phi0: float) -> None:
        """A tqdm bar on stderr over ``total`` probes."""
        from tqdm import tqdm

        self.bar = tqdm(total=total, unit="probe", file=sys.stderr,
                        desc=f"threshold phi0 = {phi0:g}, R0 = {_r0_text(self.base.grain.R0)}")

    def expect(self, n: int) -> None:
        """The bar's total: the probes done plus ``n`` still expected for the stage
        that starts (a grid's bracket and narrowing), so that it neither runs past its
        total nor stops short of it (the description names the grid)."""
        if self.bar is not None:
            self.bar.total = self.bar.n + n
            self.bar.refresh()

    def _records(self, cfgs) -> list[dict]:
        if self.ex is None:
            return [run_case(c) for c in cfgs]
        with children_ignore_sigint():
            futs = [self.ex.submit(run_case, c, False, 1) for c in cfgs]
        recs = []
        for f in futs:
            try:
                recs.append(f.result())
            except Exception as exc:  # noqa: BLE001 - infrastructure, not the model
                raise NumericalError(f"an ignition-threshold probe was lost: "
                                     f"{describe_failure(exc)}") from None
        return recs

    def run(self, speeds, cfg_base: RunConfig) -> list[bool]:
        """Probe ``speeds`` [m/s] on ``cfg_base``; whether each ignited."""
        recs = self._records([_probe_config(cfg_base, u) for u in speeds])
        if self.bar is not None:
            # a bracket widened more often than planned: the total follows
            self.bar.total = max(self.bar.total, self.bar.n + len(recs))
            self.bar.update(len(recs))
        out = []
        for u, rec in zip(speeds, recs):
            if rec.get("status") != "ok":
                raise NumericalError(f"the probe at up = {u:.6g} m/s failed: "
                                     f"{rec.get('error')}")
            s = rec["summary"]
            p = {"up": float(u), "ignited": bool(s.get("ignited")),
                 "t_ignition": s.get("t_ignition"), "T_peak": s.get("T_peak"),
                 "status": rec["status"], "nr": int(cfg_base.hotspot.nr),
                 "regime": s.get("regime")}
            self.probes.append(p)
            out.append(p["ignited"])
        return out

    def narrow(self, lo: float, hi: float, cfg_base: RunConfig, tol: float):
        """The bracket [lo, hi] narrowed by k-section until it is ``tol`` wide relative
        to hi (or max_rounds have run: a note says so)."""
        for _round in range(self.max_rounds):
            if hi - lo <= tol * hi:
                break
            speeds = list(np.linspace(lo, hi, self.width + 2)[1:-1])
            got = self.run(speeds, cfg_base)
            grid = [lo] + speeds + [hi]
            flags = [False] + got + [True]
            first = flags.index(True)
            lo, hi = grid[first - 1], grid[first]
            if self.bar is not None:
                # on the left, where an 80-column line does not cut it off
                self.bar.set_description_str(
                    f"threshold {_r0_text(self.base.grain.R0)}: bracket "
                    f"[{lo:.2f}, {hi:.2f}] m/s nr {cfg_base.hotspot.nr}")
        if hi - lo > tol * hi:
            self.notes.append(
                f"nr {cfg_base.hotspot.nr}: the bracket is {hi - lo:.3g} m/s wide "
                f"({(hi - lo) / hi:.2g} of up_hi) after max_rounds = {self.max_rounds} "
                f"rounds, short of the {tol:g} asked for; raise max_rounds or rtol")
        return lo, hi

    def bracket(self, lo: float, hi: float, cfg: RunConfig, tol: float, start: float):
        """A bracket on a finer grid: a few widths around the coarser grid's [lo, hi],
        widened until its lower end does not ignite and its upper end does."""
        span = max(hi - lo, tol * hi)
        a, b = max(lo - 2 * span, start), hi + 2 * span
        self.expect(_stage_probes(a, b, tol, self.width))
        for _ in range(20):
            fa, fb = self.run([a, b], cfg)
            if not fa and fb:
                return a, b
            a, b = (max(a - 4 * span, start), a) if fa else (b, b + 4 * span)
            span *= 4
        raise NumericalError(  # pragma: no cover - ignition is monotone in up
            f"no ignition bracket on the nr = {cfg.hotspot.nr} grid")

    def close(self, clean: bool) -> None:
        """Close the bar (full, at the probes run, when the search finished) and an
        owned pool (its workers killed after an interruption)."""
        if self.bar is not None:
            if clean:
                self.bar.total = self.bar.n
                self.bar.refresh()
            self.bar.close()
        if self.owned:
            shutdown_executor(self.ex, kill=not clean)


def _stage_probes(lo: float, hi: float, tol: float, width: int) -> int:
    """Probes a bisection stage takes: its two ends, then ``width`` per round until the
    bracket is ``tol`` wide relative to its upper end (which ends near the threshold;
    ``lo`` is the estimate)."""
    rounds = max(0, math.ceil(math.log(max((hi - lo) / (tol * lo), 1.0))
                              / math.log(width + 1)))
    return 2 + width * rounds


def grids_agree(a: tuple[float, float], b: tuple[float, float], rtol: float) -> bool:
    """Whether two grids' thresholds, known only to lie in the brackets ``a`` and
    ``b`` [m/s], certainly agree within ``rtol`` [-]: the largest difference the two
    brackets allow, |mid_b - mid_a| + (width_a + width_b) / 2, is at most rtol x mid_b.

    Comparing the brackets' upper ends at the brackets' own width (1 % and 1 %, as
    before) said "converged" for thresholds up to twice the tolerance apart, and missed
    agreement as often; with the brackets narrowed to ``GRID_BRACKETS`` x rtol the
    test has room to decide."""
    ma, mb = 0.5 * (a[0] + a[1]), 0.5 * (b[0] + b[1])
    worst = abs(mb - ma) + 0.5 * ((a[1] - a[0]) + (b[1] - b[0]))
    return worst <= rtol * mb


def _loop_setting(name: str, value: Any, kind: type, lo: float, hi: float | None,
                  hint: str):
    """A loop setting of the search checked: its type, finite, and lo < value (< hi)
    for floats, lo <= value for integers; InputError naming it and the range."""
    from .._fields import as_int, as_real

    v = as_int(name, value) if kind is int else as_real(name, value)
    ok = (v >= lo) if kind is int else (math.isfinite(v) and lo < v and
                                         (hi is None or v < hi))
    if not ok:
        raise InputError(f"{name} = {value!r} is out of range: {hint}")
    return v


def _r0_text(R0: Any) -> str:
    return R0.label() if isinstance(R0, GrainSizes) else f"radius {1e6 * R0:g} um"


def threshold_map(base: RunConfig, R0: list[float], phi0: list[float],
                  **kwargs: Any) -> list[ThresholdResult]:
    """:func:`ignition_threshold` for every (phi0, R0) pair (R0 [m], phi0 [-])."""
    out = []
    for p in phi0:
        for r in R0:
            cfg = dataclasses.replace(base, wave=dataclasses.replace(base.wave, phi0=p),
                                      grain=dataclasses.replace(base.grain, R0=r))
            out.append(ignition_threshold(cfg, **kwargs))
    return out
