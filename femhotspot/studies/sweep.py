"""Parametric sweeps over any run parameter, on any ``concurrent.futures`` executor.

A sweep is a base :class:`~femhotspot.config.RunConfig` and axes
``{name: values}``; the cases are their cartesian product (or, with ``zip=True``, the
lists taken side by side).  An axis name is a short alias (``up, D, phi0, omega, muc,
R0, nr, element, model, melting``) or any ``section.key`` of the configuration.  Each
case is the fully resolved configuration; its identity is the SHA-256 of that
configuration's TOML, so a case is recognised whatever the axis order.

``executor=None`` runs serially, an int runs a process pool of that size, and any
:class:`concurrent.futures.Executor` works, a Dask cluster's included::

    from dask.distributed import Client
    with Client("tcp://scheduler:8786") as client:
        sweep({"up": speeds}, executor=client.get_executor())

A failing case does not stop the others.  Two kinds of failure are told apart:

* a **model failure** (``status = "failed"``): the case itself cannot be solved (bad
  input, a numerical failure of the model, any exception from the solver).  It is
  deterministic, so it is final: recorded with its message and not retried;
* an **infrastructure failure** (``status = "lost"``): the worker process died (the OOM
  killer, SIGKILL), the Dask scheduler or every worker went away, or no case finished
  within ``stall_timeout``.  Nothing is known about the case, so nothing is written
  for it and a rerun retries it.

With ``folder=`` every finished case (success or model failure) is written into its own
subfolder, whole or not at all, with the SHA-256 of each file in its ``case.json``; a
rerun reuses a case only if its record and files are intact (a damaged one is
recomputed).  The folder holds ``sweep.json`` (the axes and base settings: a different
sweep is refused) and is locked while a sweep runs in it, so two sweeps into one
folder cannot interfere (the second is refused with the first's pid).
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import itertools
import json
import math
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..config import RunConfig, apply_overrides
from ..errors import FemhotspotError, InputError, SweepLostError
from .records import default_write, file_hashes, load_case, lock_folder, write_record
from .workers import (
    children_ignore_sigint,
    describe_failure,
    make_executor,
    refuse_in_worker_start,
    shutdown_executor,
)

__all__ = ["ALIASES", "Case", "SweepResult", "sweep", "parse_axis", "make_cases",
           "SUMMARY_KEYS", "PISTON_KEYS", "DETONATION_KEYS"]

#: Short axis names and the configuration keys they stand for.
ALIASES = {
    "up": "wave.up", "D": "wave.D", "phi0": "wave.phi0", "omega": "wave.omega",
    "muc": "compaction.muc", "sigma0": "compaction.sigma0", "R0": "grain.R0",
    "d50": "grain.d50",
    "nr": "hotspot.nr", "element": "hotspot.element", "model": "hotspot.model",
    "melting": "hotspot.melting", "mesh": "hotspot.mesh",
}

#: Summary fields written to summary.csv (those a case has).
SUMMARY_KEYS = ("D", "up", "phi0", "omega", "muc", "supersonic", "phi_end", "phit_end",
                "rhos_end", "Ps_end", "zone_length", "rc_end", "r0_end",
                "plastic_strain_end", "hotspot_volume", "T_bulk_end", "S_compaction_max",
                "T_peak", "xi_T_peak", "liquid_fraction_max", "energy_error_max",
                "T_grain_end_max", "regime", "D_precursor", "precursor_length", "mut")
#: Summary fields of piston cases (``piston.t_end`` set), written to summary.csv.
PISTON_KEYS = ("wave_speed", "precursor_speed", "phi_between", "phi_plateau", "Ps_plateau",
               "T_peak", "energy_error", "mass_error", "ncells", "steps", "reached_right")
#: Added to summary.csv when some case ran reacting kinetics.  ``ignited`` means the
#: case's criterion was met, and criteria differ between solvers' defaults ("local" in
#: the marches, "runaway" for a single hot spot): the criterion and its threshold go
#: into every row beside it.  The head-measured times are monotone in piston speed
#: (the reference point moves from the plastic wave to the single wave at u_min).
IGNITION_KEYS = ("ignited", "ignition_criterion", "ignition_threshold", "t_ignition",
                 "t_ignition_from_head", "xi_ignition", "xi_ignition_from_head",
                 "r_ignition", "reacted_max", "x_ignition", "t_ignition_all",
                 "x_ignition_all", "ignition_delay")
#: The ignition keys only one kind of case has: a table of steady waves alone has no
#: piston columns (they were all NaN), one of pistons alone no steady-wave columns.
STEADY_IGNITION_ONLY = ("t_ignition_from_head", "xi_ignition", "xi_ignition_from_head",
                        "r_ignition")
PISTON_IGNITION_ONLY = ("x_ignition", "t_ignition_all", "x_ignition_all",
                        "ignition_delay")
#: Added to summary.csv when some piston case ran with a gas phase: its run to
#: detonation (:mod:`femhotspot.transient.detonation`).
DETONATION_KEYS = ("detonated", "detonation_speed", "run_distance", "time_to_detonation",
                   "peak_pressure", "detonation_note")


#: Largest number of cases of one sweep: each is a folder and a record; a sweep beyond
#: it is a typo (a COUNT of 100000000) far more often than an intent.
MAX_CASES = 100_000


def parse_axis(text: str) -> list[Any]:
    """Values of an axis: ``a,b,c``, ``START:STOP:COUNT`` (COUNT values, both ends
    included), or a comma list mixing both, e.g. ``80,106.08,300:1053:4``."""
    from ..config import parse_value

    vals: list[Any] = []
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        if item.count(":") == 2:
            a, b, n = item.split(":")
            try:
                start, stop, count = float(a), float(b), int(n)
            except ValueError:
                raise InputError(f"axis {text!r}: START:STOP:COUNT needs two numbers and "
                                 "an integer, e.g. 106.08:1053:32") from None
            if count < 1:
                raise InputError(f"axis {text!r}: COUNT must be >= 1")
            if count > MAX_CASES:
                raise InputError(f"axis {text!r}: COUNT = {count} is more than a sweep runs "
                                 f"(at most {MAX_CASES} cases); use fewer values or split "
                                 "the sweep")
            vals += [float(v) for v in np.linspace(start, stop, count)] if count > 1 \
                else [start]
        else:
            vals.append(parse_value(item))
    if not vals:
        raise InputError(f"axis {text!r} has no values")
    return vals


@dataclass(frozen=True)
class Case:
    """One case of a sweep.

    Attributes
    ----------
    params : dict
        The swept values, by axis name.
    config : RunConfig
        The fully resolved configuration.
    key : str
        SHA-256 (hex) of the resolved configuration's TOML.
    """

    params: dict
    config: RunConfig
    key: str

    @property
    def folder_name(self) -> str:
        """Subfolder name: the swept values, then a short hash."""
        parts = []
        for k, v in self.params.items():
            v = f"{v:.6g}" if isinstance(v, float) else str(v)
            parts.append(f"{k.split('.')[-1]}={v}")
        return ("_".join(parts) + "_" if parts else "") + self.key[:10]


def _config_key(cfg: RunConfig) -> str:
    import tomli_w

    text = tomli_w.dumps(cfg.to_dict())
    return hashlib.sha256(text.encode()).hexdigest()


def _override(name: str, value: Any) -> str:
    key = ALIASES.get(name, name)
    if "." not in key:
        raise InputError(f"sweep axis {name!r} is neither a short name "
                         f"({', '.join(ALIASES)}) nor a section.key of the configuration")
    if isinstance(value, str):
        return f"{key}={json.dumps(value)}"
    if isinstance(value, bool):
        return f"{key}={'true' if value else 'false'}"
    if isinstance(value, (int, np.integer)):
        return f"{key}={int(value)}"
    return f"{key}={float(value)!r}"


def make_cases(axes: Mapping[str, Sequence[Any]], base: RunConfig | None = None,
               zip_axes: bool = False) -> list[Case]:
    """Expand axes into resolved cases (duplicates removed, order kept)."""
    base = base or RunConfig()
    if not axes:
        raise InputError("a sweep needs at least one axis, e.g. {'up': [200, 500]}")
    names = list(axes)
    lists = [list(v) for v in axes.values()]
    for n, v in zip(names, lists):
        if not v:
            raise InputError(f"sweep axis {n!r} has no values")
    total = math.prod(len(v) for v in lists) if not zip_axes else len(lists[0])
    if total > MAX_CASES:
        raise InputError(f"the sweep has {total} cases, more than the {MAX_CASES} a sweep "
                         "runs (each is a folder); use fewer values or split the sweep")
    if zip_axes:
        if len({len(v) for v in lists}) != 1:
            raise InputError("zipped sweep axes must have equal lengths, got "
                             + ", ".join(f"{n}: {len(v)}" for n, v in zip(names, lists)))
        combos = list(zip(*lists))
    else:
        combos = list(itertools.product(*lists))
    cases, seen = [], set()
    for combo in combos:
        params = {n: (v.item() if isinstance(v, np.generic) else v)
                  for n, v in zip(names, combo)}
        cfg = apply_overrides(base, [_override(n, v) for n, v in params.items()])
        key = _config_key(cfg)
        if key not in seen:
            seen.add(key)
            cases.append(Case(params=params, config=cfg, key=key))
    return cases


def run_case(config_dict: dict, pack: bool = False, threads: int | None = None) -> dict:
    """Worker: solve one case; returns a record (never raises for bad cases).

    With ``pack`` the record carries the whole result as ``.npz`` bytes; ``threads``
    caps the compiled kernels' threads (1 in pool and Dask workers, see
    :func:`femhotspot._jit.numba_threads`).
    """
    import warnings

    from .._jit import numba_threads
    from ..steady.solve import solve
    from ..transient import solve_piston_config

    t0 = time.perf_counter()
    cfg = RunConfig.from_dict(config_dict)
    try:
        with warnings.catch_warnings(record=True) as caught, numba_threads(threads):
            warnings.simplefilter("always")
            res = solve_piston_config(cfg) if cfg.piston.transient else solve(cfg)
        rec = {"status": "ok", "summary": res.summary(),
               "warnings": [str(w.message) for w in caught],
               "seconds": time.perf_counter() - t0}
        if pack:
            rec["result"] = _pack(res)
        return rec
    except FemhotspotError as exc:
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
                "seconds": time.perf_counter() - t0}
    except (ArithmeticError, ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
        # a numerical method failing outside our own checks: still the case's own failure
        return {"status": "failed",
                "error": f"NumericalError: {type(exc).__name__}: {exc or 'no message'}",
                "seconds": time.perf_counter() - t0}


def _pack(res) -> bytes:
    import io

    buf = io.BytesIO()
    res.save(buf)
    return buf.getvalue()


@dataclass
class SweepResult:
    """The outcome of a sweep: one row per case.

    Attributes
    ----------
    cases : list of Case
    records : dict
        Per case key: ``status`` (``"ok"``, ``"failed"``: a model failure, final, or
        ``"lost"``: an infrastructure failure, retried on rerun), ``summary`` or
        ``error``, ``seconds``, and ``reused`` (True when a previous run had finished it).
    results : dict
        Per case key, the :class:`~femhotspot.WaveResult` (a piston case: its
        :class:`~femhotspot.PistonResult`), with ``keep_results=True``.
    """

    cases: list[Case]
    records: dict[str, dict] = field(default_factory=dict)
    results: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def load(cls, folder: str | Path) -> SweepResult:
        """The sweep a folder holds, read back without running anything: its cases from
        ``sweep.json`` (the axes and base settings), each case's record from its
        ``case.json`` where that record and its files are intact (the same check a
        rerun makes before reusing a case); a case without one is ``"missing"`` in
        :meth:`rows`.  ``results`` stays empty (each case's ``result.npz`` loads with
        :meth:`femhotspot.WaveResult.load` or :meth:`femhotspot.PistonResult.load`).

        Raises
        ------
        InputError
            The folder does not exist or holds no readable ``sweep.json``.
        """
        from ..config import RunConfig

        root = Path(folder)
        mpath = root / "sweep.json"
        if not root.is_dir():
            raise InputError(f"sweep folder {str(root)!r} does not exist (or is not a "
                             "folder)")
        try:
            manifest = json.loads(mpath.read_text())
            axes, zip_axes = manifest["axes"], bool(manifest["zip"])
            base = RunConfig.from_dict(manifest["base"])
        except FileNotFoundError:
            raise InputError(f"{str(root)!r} holds no sweep.json: not a sweep folder "
                             "(femhotspot sweep --out writes one)") from None
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise InputError(f"{str(mpath)!r} is damaged ({type(exc).__name__}: {exc}); "
                             "re-run the sweep into a new folder") from None
        cases = make_cases(axes, base, zip_axes)
        records = {}
        for c in cases:
            rec = load_case(root, c)
            if rec is not None:
                records[c.key] = rec
        return cls(cases=cases, records=records)

    @property
    def failed(self) -> list[Case]:
        """Cases that did not succeed (model failures and lost cases)."""
        return [c for c in self.cases if self.records.get(c.key, {}).get("status") != "ok"]

    @property
    def model_failures(self) -> list[Case]:
        """Cases whose model failed (final)."""
        return [c for c in self.cases
                if self.records.get(c.key, {}).get("status") == "failed"]

    @property
    def lost(self) -> list[Case]:
        """Cases lost to an infrastructure failure (retried by a rerun)."""
        return [c for c in self.cases if self.records.get(c.key, {}).get("status") == "lost"]

    def axis_columns(self) -> list[str]:
        """Column names of the swept axes in :meth:`rows`."""
        if not self.cases:
            return []
        return [_column(k) for k in self.cases[0].params]

    def axis_units(self) -> dict[str, str]:
        """Unit of each axis column of :meth:`rows`."""
        if not self.cases:
            return {}
        return {_column(k): axis_unit(k) for k in self.cases[0].params}

    def rows(self) -> list[dict[str, Any]]:
        """Tidy rows: the case's parameters, ``status``, summary fields, ``error``."""
        out = []
        kinds = {c.config.piston.transient for c in self.cases}
        keys = (SUMMARY_KEYS if False in kinds else ()) + (PISTON_KEYS if True in kinds
                                                          else ())
        if any("ignited" in r.get("summary", {}) for r in self.records.values()):
            skip = (() if True in kinds else PISTON_IGNITION_ONLY) + \
                (() if False in kinds else STEADY_IGNITION_ONLY)
            keys = keys + tuple(k for k in IGNITION_KEYS if k not in skip)
        if any("detonated" in r.get("summary", {}) for r in self.records.values()):
            keys = keys + DETONATION_KEYS
        for c in self.cases:
            rec = self.records.get(c.key, {"status": "missing"})
            row: dict[str, Any] = {"case": c.folder_name}
            row.update({_column(k): v for k, v in c.params.items()})
            row["status"] = rec["status"]
            s = rec.get("summary", {})
            for k in keys:
                v = s.get(k, math.nan)
                row.setdefault(k, math.nan if v is None else v)
            row["error"] = rec.get("error", "")
            out.append(row)
        return out

    def column(self, name: str) -> np.ndarray:
        """One numeric column over the cases (NaN for failed cases)."""
        return np.array([float(r[name]) if r["status"] == "ok" else math.nan
                         for r in self.rows()])

    def to_pandas(self):
        """The rows as a :class:`pandas.DataFrame` (needs pandas: ``femhotspot[data]``),
        one row per case; ``df.attrs["units"]`` maps each column to its unit."""
        from ..files import optional_module

        pd = optional_module("pandas")
        df = pd.DataFrame(self.rows())
        units = {**self.axis_units()}
        from ..steady.result import SUMMARY_UNITS

        units.update({k: v for k, v in SUMMARY_UNITS.items() if k in df.columns})
        df.attrs["units"] = {k: units[k] for k in df.columns if k in units}
        return df

    def to_csv(self, path: Path) -> None:
        """Write the tidy table (atomically); headers carry units in brackets."""
        import csv
        import io as _io

        from ..files import atomic_write_text
        from ..steady.result import SUMMARY_UNITS
        from ..transient import PISTON_UNITS

        rows = self.rows()
        keys = list(dict.fromkeys(k for r in rows for k in r))
        units = {**SUMMARY_UNITS, **PISTON_UNITS, **self.axis_units()}
        buf = _io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow([_header(k, units) for k in keys])
        for r in rows:
            w.writerow([f"{r[k]:.10g}" if isinstance(r.get(k), float) else r.get(k, "")
                        for k in keys])
        atomic_write_text(Path(path), buf.getvalue())


def axis_unit(name: str) -> str:
    """The unit of a sweep axis (alias or ``section.key``) from the field metadata."""
    from ..config import setting_unit

    key = ALIASES.get(name, name)
    if key == "grain.d50":
        return "m"      # a diameter, R0 = d50 / 2: no field of its own carries the unit
    return setting_unit(key)


def _header(column: str, units: dict[str, str]) -> str:
    unit = units.get(column, "")
    return f"{column} [{unit}]" if unit else column


def _column(name: str) -> str:
    """Table column of an axis: the alias, or the key part of ``section.key``."""
    return name if name in ALIASES else name.split(".")[-1]


#: Seconds without a finished case before a sweep says it is still waiting [s] (or
#: twice the longest wait for a case so far, if that is longer).
QUIET_NOTE = 60.0


def sweep(axes: Mapping[str, Iterable[Any]], base: RunConfig | None = None,
          executor: None | int | cf.Executor = None, zip: bool = False,
          folder: str | Path | None = None, progress: bool = False,
          write_case: Any = None, keep_results: bool = False,
          stall_timeout: float | None = 3600.0, force: bool = False) -> SweepResult:
    """Run a parametric sweep.

    Parameters
    ----------
    axes : mapping
        ``{name: values}``; names as in :data:`ALIASES` or ``section.key``; values a
        sequence, or a string as the CLI takes it (``"200"``, ``"100,200"``,
        ``"100:600:6"``, :func:`parse_axis`).
    base : RunConfig, optional
        The configuration the axes modify (default: the HMX defaults).
    executor : None, int or concurrent.futures.Executor
        Serial, a process pool of that size, or any executor (e.g. a
        ``dask.distributed.Client(...).get_executor()``).
    zip : bool
        Take the axes side by side instead of their cartesian product.
    folder : str or Path, optional
        Write each finished case into ``folder/<case>/`` and skip cases already there
        (resume); the folder is locked while the sweep runs and records its axes and
        base settings in ``sweep.json``.
    progress : bool
        A tqdm bar counting cases.
    write_case : callable, optional
        ``write_case(case, record, tmpdir)`` writes a finished case's files into a
        temporary folder that is then renamed into place (default: the files of
        ``femhotspot run`` without figures).
    keep_results : bool
        Keep every case's :class:`~femhotspot.WaveResult` in ``SweepResult.results``.
    stall_timeout : float or None
        Executors only: if no case finishes for this long [s], the cases still
        pending are recorded as ``"lost"`` (a lost scheduler, workers that all died) and
        the sweep returns; None waits for ever.
    force : bool
        Use a ``folder`` that holds another sweep or other files.

    Returns
    -------
    SweepResult

    Raises
    ------
    SweepLostError
        When every case this call ran was lost (no worker finished any: a pool that
        broke at start, a scheduler gone); its ``result`` holds the rows.  A common
        cause: a process pool re-imports the calling script in each worker, so a
        script must call ``sweep`` under ``if __name__ == "__main__":``.
    """
    refuse_in_worker_start("sweep")
    # a string axis is read as the CLI reads one ("200", "100,200", "100:600:6"), not
    # iterated character by character
    cases = make_cases({k: parse_axis(v) if isinstance(v, str) else list(v)
                        for k, v in axes.items()}, base, zip)
    if stall_timeout is not None and not (stall_timeout > 0):
        raise InputError(f"stall_timeout = {stall_timeout!r}: give seconds > 0 or None")
    result = SweepResult(cases=cases)
    root = Path(folder) if folder is not None else None
    lock = None
    if root is not None:
        lock = lock_folder(root, axes, base or RunConfig(), zip, force)
    try:
        todo = []
        for c in cases:
            rec = load_case(root, c) if root is not None else None
            if rec is not None:
                rec["reused"] = True
                result.records[c.key] = rec
            else:
                todo.append(c)
        _run_all(result, todo, root, executor, write_case, keep_results, progress,
                 stall_timeout, len(cases))
    finally:
        if lock is not None:
            lock.close()
    if todo and all(result.records.get(c.key, {}).get("status") == "lost" for c in todo):
        raise SweepLostError(_all_lost_message(result, todo, executor), result)
    return result


def _all_lost_message(result: SweepResult, todo: list, executor: Any) -> str:
    """Why no case of a sweep finished, in one paragraph."""
    causes = sorted({result.records[c.key].get("error", "") for c in todo})
    text = (f"sweep: all {len(todo)} cases it ran were lost, none finished: "
            f"{causes[0]}" + (f" (and {len(causes) - 1} other causes)" if len(causes) > 1
                              else ""))
    main = sys.modules.get("__main__")
    if "BrokenProcessPool" in " ".join(causes) and isinstance(executor, int):
        text += (". A process pool starts each worker by re-importing the calling script"
                 + (f" ({main.__file__})" if getattr(main, "__file__", None) else "")
                 + ": call sweep() under `if __name__ == \"__main__\":`, or use "
                 "executor=None")
    return text + ". The rows are in this error's .result; rerunning retries them"


def _run_all(result, todo, root, executor, write_case, keep_results, progress,
             stall_timeout, ncases) -> None:
    ex, owned = make_executor(executor)
    pack = keep_results or root is not None
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=ncases, initial=ncases - len(todo), desc="sweep", unit="case")
    clean = False
    try:
        if ex is None:
            for c in todo:
                _finish_case(result, root, c, run_case(c.config.to_dict(), pack), write_case,
                             keep_results)
                if bar:
                    bar.update()
        else:
            with children_ignore_sigint():
                futures = {ex.submit(run_case, c.config.to_dict(), pack, 1): c
                           for c in todo}
            pending = set(futures)
            quiet_since, noted = time.monotonic(), False
            gap = 0.0       # the longest wait for a case to finish so far [s]
            while pending:
                # a silence is said when it is longer than QUIET_NOTE and twice any
                # wait so far: cases of minutes (a run to detonation) finish minutes
                # apart, and saying so after each would be noise
                note = max(QUIET_NOTE, 2.0 * gap)
                # wait in slices, so that a long silence is said while it lasts (the
                # default stall_timeout is an hour)
                wait = note if stall_timeout is None else min(note, stall_timeout)
                done, pending = cf.wait(pending, timeout=wait,
                                        return_when=cf.FIRST_COMPLETED)
                quiet = time.monotonic() - quiet_since
                if not done and (stall_timeout is None or quiet < stall_timeout):
                    if not noted and quiet >= note:
                        import warnings

                        limit = ("for ever (stall_timeout None)" if stall_timeout is None
                                 else f"up to stall_timeout = {stall_timeout:g} s")
                        so_far = (f"; the longest wait before was {gap:.0f} s" if gap > 0
                                  else "")
                        warnings.warn(RuntimeWarning(
                            f"sweep: no case has finished for {quiet:.0f} s ({len(pending)} "
                            f"pending{so_far}); waiting {limit} (lost workers or "
                            "scheduler? a slow case?)"), stacklevel=2)
                        noted = True
                    continue
                if done:
                    gap = max(gap, quiet)
                    quiet_since, noted = time.monotonic(), False
                if not done:     # nothing finished for stall_timeout seconds
                    for fut in pending:
                        fut.cancel()
                        result.records[futures[fut].key] = _lost(
                            f"no case finished for {stall_timeout:g} s (lost scheduler or "
                            "workers?); rerun to retry")
                    break
                for fut in done:
                    c = futures[fut]
                    try:
                        rec = fut.result()
                    except BaseException as exc:  # noqa: BLE001 - the worker, not the case
                        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                            raise
                        rec = _lost(describe_failure(exc))
                    if rec.get("status") == "lost":
                        result.records[c.key] = {**rec, "reused": False}
                    else:
                        _finish_case(result, root, c, rec, write_case, keep_results)
                    if bar:
                        bar.update()
        clean = True
    finally:
        if bar:
            bar.close()
        if owned:
            shutdown_executor(ex, kill=not clean)


def _lost(text: str) -> dict:
    return {"status": "lost", "error": f"infrastructure: {text}", "seconds": math.nan}


def _finish_case(result: SweepResult, root: Path | None, case: Case, rec: dict,
                 write_case, keep_results: bool) -> None:
    import io

    from ..steady.bed import load_steady
    from ..transient import PistonResult

    rec = dict(rec)
    packed = rec.pop("result", None)
    rec["reused"] = False
    result.records[case.key] = rec
    if keep_results and packed is not None:
        kind = PistonResult.load if case.config.piston.transient else load_steady
        result.results[case.key] = kind(io.BytesIO(packed))
    if root is None:
        return
    from ..files import OutputFolder

    target = root / case.folder_name
    with OutputFolder(target, force=True) as tmp:
        if rec["status"] == "ok" and packed is not None:
            (write_case or default_write)(case, packed, tmp)
        rec_files = {**rec, "files": file_hashes(tmp)}
        write_record(tmp / "case.json", case, rec_files)


