"""Comparison runs: finite elements (P1, P2) against finite differences on refined grids.

The bulk wave is integrated once and shared; each grain model then marches on the same
xi steps, so the differences between rows are those of the radial discretizations
alone.  Observed orders are measured against the finest grid of each model:
p = log(e_n / e_2n) / log(2n / n) with e_n = |T_peak(n) - T_peak(finest)|.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from dataclasses import dataclass

import numpy as np

from .bulk import integrate_bulk
from .config import RunConfig
from .coupling import march
from .endstate import end_state
from .errors import InputError

__all__ = ["CompareRow", "compare", "observed_orders", "MODELS"]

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
        Where it occurs [m].
    liquid_fraction_max : float
        Largest liquid volume fraction of the sphere [-].
    energy_error_max : float
        Largest relative energy-ledger error [-].
    seconds : float
        Wall time of the grain march [s].
    steps : int
        xi steps of the march.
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


def compare(config: RunConfig, nrs: list[int], models=MODELS,
            progress: bool = False) -> list[CompareRow]:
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
    """
    if not nrs or any(isinstance(n, bool) or not isinstance(n, int) or n < 2 for n in nrs):
        raise InputError(f"--nr must be a comma list of integers >= 2, got {nrs!r}")
    w = config.wave
    es = end_state(D=w.D, up=w.up, phi0=w.phi0, material=config.material)
    sol = integrate_bulk(phi0=w.phi0, material=config.material, omega=w.omega,
                         numerics=config.bulk, end=es)
    runs = [(m, n) for m in models for n in sorted(set(nrs))]
    it = runs
    if progress:
        from tqdm import tqdm

        it = tqdm(runs, desc="compare", unit="run", delay=1.0)
    rows = []
    for (label, model, element), nr in it:
        hs = dataclasses.replace(config.hotspot, model=model, element=element, nr=nr,
                                 mesh=config.hotspot.mesh if model == "fem" else "uniform",
                                 variant="corrected")
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            # the FD ledger error is expected (and reported in the table)
            warnings.simplefilter("ignore")
            g = march(sol, hs)
        a = g.arrays
        i = int(np.argmax(a["march_T_max"]))
        rows.append(CompareRow(
            label=label, nr=nr, ndofs=g.info["ndofs"], T_peak=float(a["march_T_max"][i]),
            xi_T_peak=float(a["march_xi"][i]),
            liquid_fraction_max=float(a["march_liquid_fraction"].max()),
            energy_error_max=float(a["march_energy_error"].max()),
            seconds=time.perf_counter() - t0, steps=g.info["steps"]))
    return rows


def observed_orders(rows: list[CompareRow]) -> dict[str, list[tuple[int, float, float]]]:
    """Per model: (nr, error against its finest grid [K], observed order) for each grid.

    The order on grid n is measured between n and the next finer grid; the two finest
    grids have none (NaN).
    """
    out: dict[str, list[tuple[int, float, float]]] = {}
    for label in dict.fromkeys(r.label for r in rows):
        rs = sorted((r for r in rows if r.label == label), key=lambda r: r.nr)
        ref = rs[-1].T_peak
        errs = [abs(r.T_peak - ref) for r in rs]
        lst = []
        for k, r in enumerate(rs):
            p = math.nan
            if k + 2 < len(rs) and errs[k] > 0 and errs[k + 1] > 0:
                p = math.log(errs[k] / errs[k + 1]) / math.log(rs[k + 1].nr / r.nr)
            lst.append((r.nr, errs[k], p))
        out[label] = lst
    return out


def table(rows: list[CompareRow]) -> str:
    """The comparison as a plain-text table."""
    orders = observed_orders(rows)
    head = (f"{'model':6s} {'nr':>5s} {'dofs':>5s} {'T_peak [K]':>11s} {'xi_peak [mm]':>12s} "
            f"{'liquid frac':>11s} {'ledger err':>10s} {'|T-T_fine|':>10s} {'order':>6s} "
            f"{'time [s]':>8s} {'steps':>6s}")
    lines = [head, "-" * len(head)]
    for r in rows:
        _, err, p = next(o for o in orders[r.label] if o[0] == r.nr)
        ptxt = f"{p:6.2f}" if math.isfinite(p) else f"{'-':>6s}"
        lines.append(f"{r.label:6s} {r.nr:5d} {r.ndofs:5d} {r.T_peak:11.3f} "
                     f"{r.xi_T_peak * 1e3:12.4f} {r.liquid_fraction_max:11.6f} "
                     f"{r.energy_error_max:10.2e} {err:10.3f} {ptxt} {r.seconds:8.3f} "
                     f"{r.steps:6d}")
    return "\n".join(lines)
