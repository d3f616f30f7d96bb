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

A failing case does not stop the others: it is recorded with its error.  With
``folder=`` every finished case (success or failure) is written into its own
subfolder, whole or not at all, and a rerun skips it (resume after an interruption).
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import itertools
import json
import math
import shutil
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .config import RunConfig, apply_overrides
from .errors import FemhotspotError, InputError

__all__ = ["ALIASES", "Case", "SweepResult", "sweep", "parse_axis", "make_cases",
           "SUMMARY_KEYS"]

#: Short axis names and the configuration keys they stand for.
ALIASES = {
    "up": "wave.up", "D": "wave.D", "phi0": "wave.phi0", "omega": "wave.omega",
    "muc": "compaction.muc", "sigma0": "compaction.sigma0", "R0": "grain.R0",
    "nr": "hotspot.nr", "element": "hotspot.element", "model": "hotspot.model",
    "melting": "hotspot.melting", "mesh": "hotspot.mesh",
}

#: Summary fields written to summary.csv (those a case has).
SUMMARY_KEYS = ("D", "up", "phi0", "omega", "muc", "supersonic", "phi_end", "phit_end",
                "rhos_end", "Ps_end", "zone_length", "rc_end", "r0_end",
                "plastic_strain_end", "hotspot_volume", "T_bulk_end", "S_compaction_max",
                "T_peak", "xi_T_peak", "liquid_fraction_max", "energy_error_max",
                "T_grain_end_max")


def parse_axis(text: str) -> list[Any]:
    """Values of an axis: ``a,b,c``, ``START:STOP:COUNT`` (COUNT values, both ends
    included), or a comma list mixing both, e.g. ``80,106.08,300:1053:4``."""
    from .config import parse_value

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


def _run_case(config_dict: dict, pack: bool = False) -> dict:
    """Worker: solve one case; returns a record (never raises for bad cases).

    With ``pack`` the record carries the whole result as ``.npz`` bytes.
    """
    import time
    import warnings

    from .solve import solve

    t0 = time.perf_counter()
    cfg = RunConfig.from_dict(config_dict)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = solve(cfg)
        rec = {"status": "ok", "summary": res.summary(),
               "warnings": [str(w.message) for w in caught],
               "seconds": time.perf_counter() - t0}
        if pack:
            rec["result"] = _pack(res)
        return rec
    except FemhotspotError as exc:
        return {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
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
        Per case key: ``status`` (``"ok"`` or ``"failed"``), ``summary`` or ``error``,
        ``seconds``, and ``reused`` (True when a previous run had finished it).
    results : dict
        Per case key, the :class:`~femhotspot.WaveResult` (with ``keep_results=True``).
    """

    cases: list[Case]
    records: dict[str, dict] = field(default_factory=dict)
    results: dict[str, Any] = field(default_factory=dict)

    @property
    def failed(self) -> list[Case]:
        """Cases that failed."""
        return [c for c in self.cases if self.records.get(c.key, {}).get("status") != "ok"]

    def axis_columns(self) -> list[str]:
        """Column names of the swept axes in :meth:`rows`."""
        if not self.cases:
            return []
        return [_column(k) for k in self.cases[0].params]

    def rows(self) -> list[dict[str, Any]]:
        """Tidy rows: the case's parameters, ``status``, summary fields, ``error``."""
        out = []
        for c in self.cases:
            rec = self.records.get(c.key, {"status": "missing"})
            row: dict[str, Any] = {"case": c.folder_name}
            row.update({_column(k): v for k, v in c.params.items()})
            row["status"] = rec["status"]
            s = rec.get("summary", {})
            for k in SUMMARY_KEYS:
                row.setdefault(k, s.get(k, math.nan))
            row["error"] = rec.get("error", "")
            out.append(row)
        return out

    def column(self, name: str) -> np.ndarray:
        """One numeric column over the cases (NaN for failed cases)."""
        return np.array([float(r[name]) if r["status"] == "ok" else math.nan
                         for r in self.rows()])

    def to_csv(self, path: Path) -> None:
        """Write the tidy table (atomically)."""
        import csv
        import io as _io

        from .io import atomic_write_text

        rows = self.rows()
        keys = list(dict.fromkeys(k for r in rows for k in r))
        buf = _io.StringIO()
        w = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in r.items()})
        atomic_write_text(Path(path), buf.getvalue())


def _column(name: str) -> str:
    """Table column of an axis: the alias, or the key part of ``section.key``."""
    return name if name in ALIASES else name.split(".")[-1]


def _executor(executor):
    if executor is None:
        return None, False
    if isinstance(executor, bool):
        raise InputError("executor must be None, an int or a concurrent.futures.Executor")
    if isinstance(executor, int):
        if executor < 1:
            raise InputError(f"executor = {executor}: a process pool needs >= 1 worker")
        import multiprocessing

        ctx = multiprocessing.get_context("spawn")   # safe with threads (BLAS, tqdm)
        return cf.ProcessPoolExecutor(max_workers=executor, mp_context=ctx), True
    if isinstance(executor, cf.Executor):
        return executor, False
    raise InputError(f"executor must be None, an int or a concurrent.futures.Executor, "
                     f"got {type(executor).__name__}")


def sweep(axes: Mapping[str, Iterable[Any]], base: RunConfig | None = None,
          executor: None | int | cf.Executor = None, zip: bool = False,
          folder: str | Path | None = None, progress: bool = False,
          write_case: Any = None, keep_results: bool = False) -> SweepResult:
    """Run a parametric sweep.

    Parameters
    ----------
    axes : mapping
        ``{name: values}``; names as in :data:`ALIASES` or ``section.key``.
    base : RunConfig, optional
        The configuration the axes modify (default: the HMX defaults).
    executor : None, int or concurrent.futures.Executor
        Serial, a process pool of that size, or any executor (e.g. a
        ``dask.distributed.Client(...).get_executor()``).
    zip : bool
        Take the axes side by side instead of their cartesian product.
    folder : str or Path, optional
        Write each finished case into ``folder/<case>/`` and skip cases already there.
    progress : bool
        A tqdm bar counting cases.
    write_case : callable, optional
        ``write_case(case, record, tmpdir)`` writes a finished case's files into a
        temporary folder that is then renamed into place (default: the files of
        ``femhotspot run`` without figures).
    keep_results : bool
        Keep every case's :class:`~femhotspot.WaveResult` in ``SweepResult.results``.

    Returns
    -------
    SweepResult
    """
    cases = make_cases({k: list(v) for k, v in axes.items()}, base, zip)
    result = SweepResult(cases=cases)
    root = Path(folder) if folder is not None else None
    if root is not None:
        root.mkdir(parents=True, exist_ok=True)
        for stale in root.glob(".*.partial"):   # left by an interrupted run
            shutil.rmtree(stale, ignore_errors=True)
    todo = []
    for c in cases:
        rec = _load_case(root, c) if root is not None else None
        if rec is not None:
            rec["reused"] = True
            result.records[c.key] = rec
        else:
            todo.append(c)
    ex, owned = _executor(executor)
    pack = keep_results or root is not None
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(cases), initial=len(cases) - len(todo), desc="sweep",
                   unit="case")
    try:
        if ex is None:
            for c in todo:
                _finish_case(result, root, c, _run_case(c.config.to_dict(), pack), write_case,
                             keep_results)
                if bar:
                    bar.update()
        else:
            futures = {ex.submit(_run_case, c.config.to_dict(), pack): c for c in todo}
            for fut in cf.as_completed(futures):
                c = futures[fut]
                try:
                    rec = fut.result()
                except Exception as exc:  # a worker that died: record, keep going
                    rec = {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
                _finish_case(result, root, c, rec, write_case, keep_results)
                if bar:
                    bar.update()
    finally:
        if bar:
            bar.close()
        if owned:
            ex.shutdown(wait=True, cancel_futures=True)
    return result


def _finish_case(result: SweepResult, root: Path | None, case: Case, rec: dict,
                 write_case, keep_results: bool) -> None:
    import io

    from .result import WaveResult

    rec = dict(rec)
    packed = rec.pop("result", None)
    rec["reused"] = False
    result.records[case.key] = rec
    if keep_results and packed is not None:
        result.results[case.key] = WaveResult.load(io.BytesIO(packed))
    if root is None:
        return
    from .io import OutputFolder

    target = root / case.folder_name
    with OutputFolder(target, force=True) as tmp:
        if rec["status"] == "ok" and packed is not None:
            (write_case or _default_write)(case, packed, tmp)
        _write_record(tmp / "case.json", case, rec)


def _write_record(path: Path, case: Case, rec: dict) -> None:
    from .io import atomic_write_text, json_default

    data = {"key": case.key, "params": case.params, **rec}
    atomic_write_text(path, json.dumps(data, indent=2, default=json_default) + "\n")


def _default_write(case: Case, packed: bytes, tmp: Path) -> None:
    import io

    from .io import export_result
    from .result import WaveResult

    res = WaveResult.load(io.BytesIO(packed))
    export_result(res, tmp, figures=False)


def _load_case(root: Path, case: Case) -> dict | None:
    p = root / case.folder_name / "case.json"
    if not p.exists():
        return None
    try:
        data = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    if data.get("key") != case.key:
        return None
    return {k: v for k, v in data.items() if k not in ("key", "params")}



