"""Comparison runs: finite elements (P1, P2) against finite differences on refined grids.

The bulk wave is integrated once and shared.  By default the march steps are refined
*with* the grid (``time_refinement="with-space"``: every step of the adaptive march is
split into nr / nr_min equal steps, so dt ~ h for schemes of order 2 in both): a
sequence on fixed steps mixes the time error into the grid error and its "orders" mean
nothing (with 938 fixed steps the FD sequence showed 7.7 and -6.5).  ``"fixed"`` keeps
every grid on the same steps, to see the spatial error at fixed dt.

Orders are estimated without a reference solution: from each three consecutive grids,
p = log(|T_n - T_2n| / |T_2n - T_4n|) / log 2 (Richardson), and by a least-squares fit
of log |T_n - T_2n| against log n over all grids.  A model's sequence is called
*asymptotic* when its successive differences shrink monotonically and keep their sign
and its last two three-grid orders agree within 0.5; only then is the Richardson
extrapolation T* = T_fine + (T_fine - T_coarse) / (2^p - 1) reported.

What limits the coupled order (the MMS orders of the radial solvers alone are P1 2.00,
P2 2.99, FD 2.00, see ``tests/test_grain.py``): the compaction source is uniform in
s < s_h and zero outside, so it has a jump at the moving contact edge rc that the
lumped deposit resolves to O(h) in the element that s_h cuts; the melting plateau is a
kink of T(H) that the nodal enthalpy method resolves to first order (the liquid
fraction converges at first order, see docs/validation.md); and the FD nodal deposit is
a staircase in s_h, which makes its peak wobble by a few tenths of a kelvin from grid to
grid (not asymptotic).  Observed: P1 ~2-3, P2 ~2 (not 3), all models to within 0.05 K
of each other at nr = 400.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from dataclasses import dataclass

import numpy as np

from ..config import RunConfig
from ..errors import InputError
from ..steady.coupling import march

__all__ = ["CompareRow", "compare", "observed_orders", "convergence", "Convergence",
           "MODELS"]

#: (label, model, element) of the compared discretizations.
MODELS = (("FE P1", "fem", "P1"), ("FE P2", "fem", "P2"), ("FD", "fd", "P1"))


@dataclass(frozen=True)
class CompareRow:
    """One comparison run.

    Attributes
    ----------
    label : str
        ``"FE P1"``, ``"FE P2"`` or ``"FD"``.
    nr : int
        Radial cells.
    ndofs : int
        Unknowns of the radial model.
    T_peak : float
        Peak grain temperature [K].
    xi_T_peak : float
        Where it occurs, from the wave's reference point (1 % of the phi rise) [m].
    liquid_fraction_max : float
        Largest liquid volume fraction of the sphere [-].
    energy_error_max : float
        Largest relative energy-ledger error [-].
    seconds : float
        Wall time of the grain march [s].
    steps : int
        xi steps of the march.
    refine : int
        Uniform split of every adaptive march step (time refined with space) [-].
    """

    label: str
    nr: int
    ndofs: int
    T_peak: float
    xi_T_peak: float
    liquid_fraction_max: float
    energy_error_max: float
    seconds: float
    steps: int
    refine: int = 1


def compare(config: RunConfig, nrs: list[int], models=MODELS,
            progress: bool = False, time_refinement: str = "with-space"
            ) -> list[CompareRow]:
    """Run every model of ``models`` on every grid of ``nrs`` for the wave of ``config``.

    Parameters
    ----------
    config : RunConfig
        Wave, material and numerics; the grain model fields are overridden per run.
    nrs : list of int
        Radial cell counts, e.g. ``[25, 50, 100, 200, 400]``.
    models : sequence of (label, model, element)
    progress : bool
        Show a tqdm progress bar over the runs.
    time_refinement : {"with-space", "fixed"}
        Split the march steps by nr / min(nrs) with the grid (default), or keep them.
    """
    if time_refinement not in ("with-space", "fixed"):
        raise InputError(f"time_refinement = {time_refinement!r}; use 'with-space' or "
                         "'fixed'")
    if not nrs or any(isinstance(n, bool) or not isinstance(n, int) or n < 2 for n in nrs):
        raise InputError(f"--nr must be a comma list of integers >= 2, got {nrs!r}")
    from ..steady.solve import solve_bulk

    # the bulk as a run of this configuration has it: one wave, or the two-wave
    # structure of a weak impact (with its omega_speed or mut), integrated once
    bulk = solve_bulk(config)
    sol = bulk.sol
    keep = (sol.xi_junction,) if bulk.two else ()
    runs = [(m, n) for m in models for n in sorted(set(nrs))]
    it = runs
    if progress:
        from tqdm import tqdm

        it = tqdm(runs, desc="compare", unit="run", delay=1.0)
    rows = []
    nmin = min(nrs)
    for (label, model, element), nr in it:
        refine = config.hotspot.refine
        if time_refinement == "with-space":
            refine *= max(1, round(nr / nmin))
        hs = dataclasses.replace(config.hotspot, model=model, element=element, nr=nr,
                                 mesh=config.hotspot.mesh if model == "fem" else "uniform",
                                 variant="corrected", refine=refine)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            # the FD ledger error is expected (and reported in the table)
            warnings.simplefilter("ignore")
            g = march(sol, hs, keep=keep)
        a = g.arrays
        i = int(np.argmax(a["march_T_max"]))
        rows.append(CompareRow(
            label=label, nr=nr, ndofs=g.info["ndofs"], T_peak=float(a["march_T_max"][i]),
            xi_T_peak=float(a["march_xi"][i] - sol.xi_reference),
            liquid_fraction_max=float(a["march_liquid_fraction"].max()),
            energy_error_max=float(a["march_energy_error"].max()),
            seconds=time.perf_counter() - t0, steps=g.info["steps"], refine=refine))
    return rows


@dataclass(frozen=True)
class Convergence:
    """Convergence of one model's peak temperature over the grids.

    Attributes
    ----------
    label : str
    nr : tuple of int
        The grids.
    T_peak : tuple of float
        Peak grain temperature on each [K].
    differences : tuple of float
        T_peak(n_k+1) - T_peak(n_k) [K].
    orders : tuple of float
        Three-grid (Richardson) orders, one per consecutive triple [-].
    fitted_order : float
        Least-squares slope of log |differences| against log nr (NaN with < 2) [-].
    asymptotic : bool
        Differences shrink monotonically with one sign and the last two orders agree
        within 0.5.
    extrapolated : float
        Richardson extrapolation from the three finest grids [K] (NaN unless asymptotic).
    """

    label: str
    nr: tuple
    T_peak: tuple
    differences: tuple
    orders: tuple
    fitted_order: float
    asymptotic: bool
    extrapolated: float


def convergence(rows: list[CompareRow]) -> dict[str, Convergence]:
    """Per model, the reference-free convergence analysis of the module docstring."""
    out = {}
    for label in dict.fromkeys(r.label for r in rows):
        rs = sorted((r for r in rows if r.label == label), key=lambda r: r.nr)
        n = np.array([r.nr for r in rs], float)
        T = np.array([r.T_peak for r in rs])
        d = np.diff(T)
        orders = []
        for k in range(len(d) - 1):
            ratio = n[k + 1] / n[k]
            ok = d[k] != 0 and d[k + 1] != 0 and d[k] * d[k + 1] > 0
            orders.append(math.log(abs(d[k] / d[k + 1])) / math.log(ratio) if ok
                          else math.nan)
        fitted = math.nan
        nz = np.abs(d) > 0
        if nz.sum() >= 2:
            fitted = float(-np.polyfit(np.log(n[1:][nz]), np.log(np.abs(d[nz])), 1)[0])
        asym = bool(len(d) >= 3 and np.all(np.sign(d) == np.sign(d[-1]))
                    and np.all(np.abs(d[1:]) < np.abs(d[:-1]))
                    and len(orders) >= 2 and all(math.isfinite(p) for p in orders[-2:])
                    and abs(orders[-1] - orders[-2]) < 0.5)
        extra = math.nan
        if asym:
            p = orders[-1]
            r = n[-1] / n[-2]
            extra = float(T[-1] + d[-1] / (r ** p - 1.0))
        out[label] = Convergence(label=label, nr=tuple(int(x) for x in n),
                                 T_peak=tuple(float(x) for x in T),
                                 differences=tuple(float(x) for x in d),
                                 orders=tuple(orders), fitted_order=fitted,
                                 asymptotic=asym, extrapolated=extra)
    return out


def observed_orders(rows: list[CompareRow]) -> dict[str, list[tuple[int, float, float]]]:
    """Per model: (nr, |T_peak(nr) - T_peak(next finer)| [K], three-grid order) per grid.

    The order on grid n uses n and the next two finer grids (NaN where it cannot be
    formed or the differences change sign).
    """
    out: dict[str, list[tuple[int, float, float]]] = {}
    for label, c in convergence(rows).items():
        lst = []
        for k, nr in enumerate(c.nr):
            err = abs(c.differences[k]) if k < len(c.differences) else math.nan
            p = c.orders[k] if k < len(c.orders) else math.nan
            lst.append((nr, err, p))
        out[label] = lst
    return out


def table(rows: list[CompareRow]) -> str:
    """The comparison as a plain-text table, with each model's convergence verdict."""
    orders = observed_orders(rows)
    conv = convergence(rows)
    head = (f"{'model':6s} {'nr':>5s} {'dofs':>5s} {'T_peak [K]':>11s} {'xi_peak [mm]':>12s} "
            f"{'liquid frac':>11s} {'ledger err':>10s} {'|dT| next':>10s} {'order':>6s} "
            f"{'time [s]':>8s} {'steps':>6s}")
    lines = [head, "-" * len(head)]
    for r in rows:
        _, err, p = next(o for o in orders[r.label] if o[0] == r.nr)
        ptxt = f"{p:6.2f}" if math.isfinite(p) else f"{'-':>6s}"
        etxt = f"{err:10.3f}" if math.isfinite(err) else f"{'-':>10s}"
        lines.append(f"{r.label:6s} {r.nr:5d} {r.ndofs:5d} {r.T_peak:11.3f} "
                     f"{r.xi_T_peak * 1e3:12.4f} {r.liquid_fraction_max:11.6f} "
                     f"{r.energy_error_max:10.2e} {etxt} {ptxt} {r.seconds:8.3f} "
                     f"{r.steps:6d}")
    lines.append("")
    for c in conv.values():
        if c.asymptotic:
            lines.append(f"{c.label}: asymptotic, order {c.orders[-1]:.2f} (least squares "
                         f"{c.fitted_order:.2f}), extrapolated T_peak {c.extrapolated:.3f} K")
        else:
            lines.append(f"{c.label}: not in the asymptotic range on these grids "
                         f"(least-squares slope {c.fitted_order:.2f}); no order is claimed")
    refine = sorted({r.refine for r in rows})
    lines.append(f"march steps split by {refine} with the grid" if len(refine) > 1
                 else "every grid on the same march steps (time error not refined)")
    return "\n".join(lines)
