"""A steady wave through a bed of several grain sizes: one hot spot per size class.

When ``grain.R0`` is a :class:`~femhotspot.material.sizes.GrainSizes`, :func:`solve`
integrates the bulk wave once (the bulk model has no grain radius) and marches one
localization sphere per size class through it (:func:`solve_classes`), each with its
own radius, conduction time and share of the compaction dissipation (the partition of
:mod:`femhotspot.material.sizes`).  Each class is a whole :class:`WaveResult`: with the
``"equal-energy"`` partition it is, bit for bit, the single-size run of its radius.

Why one march per class rather than one batched march: the march's steps follow each
hot spot's own conduction time (r0^2 scales with R^2, see
:mod:`femhotspot.steady.coupling`), so a shared step grid would either over-resolve
the coarse grains or under-resolve the fine ones and lose the exact single-size
equivalence; a bed has a handful of classes, so the cost is a handful of marches.
(The transient solver keeps one set of spheres per class, each batched over the
parcels, which already sub-cycle on their own steps.)
"""

from __future__ import annotations

import dataclasses
import io as _io
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..files import atomic_write_bytes, json_default
from ..material.sizes import GrainSizes
from .result import WaveResult

__all__ = ["BedResult", "solve_classes", "load_steady", "CLASS_KEYS"]

#: Per-class summary lists of a bed (each a list over the classes, radius ascending).
CLASS_KEYS = ("class_R0", "class_mass_fraction", "class_energy_factor", "class_T_peak",
              "class_liquid_fraction_max", "class_ignited", "class_t_ignition")

#: Summary keys that describe one class's geometry, not the bed's (left out at bed level;
#: the classes' own summaries have them).
_PER_CLASS_ONLY = ("rc_end", "r0_end", "hotspot_volume", "plastic_strain_end")


@dataclass
class BedResult:
    """A steady wave through a bed of several grain sizes.

    Attributes
    ----------
    sizes : GrainSizes
        The size classes (radius ascending).
    classes : list of WaveResult
        One complete result per class (its ``config.grain.R0`` is the class radius);
        their bulk arrays are the same wave.
    config : RunConfig
        The configuration of the bed (``grain.R0`` the distribution).
    info : dict
        ``classes``, ``partition``, ``seconds`` and the bulk solver's diagnostics.
    """

    sizes: GrainSizes
    classes: list[WaveResult]
    config: Any = None
    info: dict[str, Any] = field(default_factory=dict)

    # the bulk of the bed is any class's bulk (they share it)
    def __getattr__(self, name: str) -> Any:
        if name in ("sizes", "classes", "config", "info") or name.startswith("__"):
            raise AttributeError(name)
        if name in ("D", "up", "phi0", "omega", "muc", "regime", "mut", "supersonic",
                    "Csonic", "D_min", "zone_length", "xi_reference", "xi_yield", "xi",
                    "phi", "phit", "rhos", "Ps", "P", "u", "T_bulk", "B", "t",
                    "D_precursor", "phi_yield", "u_yield", "precursor_length",
                    "S_compaction", "S_compression", "E_compaction", "E_compression"):
            return getattr(self.classes[0], name)
        raise AttributeError(f"BedResult has no attribute {name!r}: per-class fields are "
                             f"in result.classes[i].{name}")

    @property
    def has_grain(self) -> bool:
        """Whether the classes carry grain hot spots."""
        return self.classes[0].has_grain

    @property
    def reacting(self) -> bool:
        return self.has_grain and self.classes[0].reacted is not None

    def class_rows(self) -> list[dict[str, Any]]:
        """One row per class: ``R0`` [m], ``mass_fraction`` [-], ``energy_factor`` [-],
        ``T_peak`` [K], ``liquid_fraction_max`` [-], ``ignited``, ``t_ignition`` [s]."""
        f = self.sizes.energy_factors()
        rows = []
        for i, r in enumerate(self.classes):
            s = r.summary()
            rows.append({"R0": self.sizes.radii[i],
                         "mass_fraction": self.sizes.mass_fractions[i],
                         "energy_factor": float(f[i]), "T_peak": s.get("T_peak"),
                         "liquid_fraction_max": s.get("liquid_fraction_max"),
                         "ignited": s.get("ignited"), "t_ignition": s.get("t_ignition")})
        return rows

    def summary(self) -> dict[str, Any]:
        """The bulk's headline numbers, the bed's hot spot and per-class lists.

        Bed keys: ``classes``, ``partition``, ``R0_median`` [m]; with a grain model
        ``T_peak`` (the hottest class's) [K], ``R0_T_peak`` [m], ``xi_T_peak`` [m],
        ``liquid_fraction_max``, ``energy_error_max`` (the largest class ledger); with
        reacting kinetics ``ignited_mass_fraction`` [-], ``ignited`` (the bed's rule,
        ``GrainSizes.ignition_fraction``), ``t_ignition`` / ``xi_ignition`` of the first
        class to ignite and its radius ``R0_ignition`` [m].  Per-class lists:
        :data:`CLASS_KEYS`.
        """
        first = self.classes[0].summary()
        out = {k: v for k, v in first.items() if k not in _PER_CLASS_ONLY}
        rows = self.class_rows()
        out.update({"classes": self.sizes.classes, "partition": self.sizes.partition,
                    "R0_median": self.sizes.median,
                    "class_R0": [r["R0"] for r in rows],
                    "class_mass_fraction": [r["mass_fraction"] for r in rows],
                    "class_energy_factor": [r["energy_factor"] for r in rows]})
        if not self.has_grain:
            return out
        sums = [r.summary() for r in self.classes]
        hot = int(np.argmax([s["T_peak"] for s in sums]))
        out.update({"T_peak": sums[hot]["T_peak"], "R0_T_peak": self.sizes.radii[hot],
                    "xi_T_peak": sums[hot]["xi_T_peak"],
                    "T_grain_end_max": max(s["T_grain_end_max"] for s in sums),
                    "liquid_fraction_max": max(s["liquid_fraction_max"] for s in sums),
                    "energy_error_max": max(s["energy_error_max"] for s in sums),
                    "class_T_peak": [s["T_peak"] for s in sums],
                    "class_liquid_fraction_max": [s["liquid_fraction_max"] for s in sums]})
        if self.reacting:
            flags = [bool(s.get("ignited")) for s in sums]
            out["ignited_mass_fraction"] = self.sizes.ignited_mass_fraction(flags)
            out["ignited"] = self.sizes.bed_ignited(flags)
            out["class_ignited"] = flags
            out["class_t_ignition"] = [s.get("t_ignition") for s in sums]
            lit = [i for i, f in enumerate(flags) if f]
            for k in ("t_ignition", "xi_ignition", "r_ignition", "ignition_in",
                      "t_ignition_from_head", "xi_ignition_from_head"):
                out[k] = None
            out["R0_ignition"] = None
            if lit:
                i = min(lit, key=lambda j: sums[j]["t_ignition"])
                for k in ("t_ignition", "xi_ignition", "r_ignition", "ignition_in",
                          "t_ignition_from_head", "xi_ignition_from_head"):
                    out[k] = sums[i].get(k)
                out["R0_ignition"] = self.sizes.radii[i]
            out["reacted_max"] = max(s.get("reacted_max") or 0.0 for s in sums)
        return out

    def __repr__(self) -> str:
        s = self.summary()
        txt = (f"BedResult({self.sizes.label()}, D = {s['D']:.6g} m/s, up = {s['up']:.6g} "
               f"m/s, phi0 = {s['phi0']:g}, partition {self.sizes.partition}")
        if "T_peak" in s:
            txt += f", T_peak = {s['T_peak']:.1f} K at R0 = {1e6 * s['R0_T_peak']:.3g} um"
        if "ignited_mass_fraction" in s:
            txt += f", ignited mass fraction {s['ignited_mass_fraction']:.3g}"
        return txt + ")"

    # ------------------------------------------------------------- save/load
    def save(self, path: str | Path | _io.BytesIO) -> None:
        """Write one ``.npz`` (atomically) holding every class's lossless result.

        Each class is stored as its own :meth:`WaveResult.save` bytes (``class_<i>``),
        so :meth:`load` gives back the classes exactly.
        """
        arrays = {}
        for i, r in enumerate(self.classes):
            buf = _io.BytesIO()
            r.save(buf)
            arrays[f"class_{i}"] = np.frombuffer(buf.getvalue(), np.uint8)
        meta = {"format": "femhotspot.BedResult", "version": 1,
                "sizes": dataclasses.asdict(self.sizes),
                "config": None if self.config is None else self.config.to_dict(),
                "info": self.info}
        buf = _io.BytesIO()
        np.savez(buf, __meta__=np.array(json.dumps(meta, default=json_default)), **arrays)
        if hasattr(path, "write"):
            path.write(buf.getvalue())
        else:
            atomic_write_bytes(Path(path), buf.getvalue())

    @classmethod
    def load(cls, path: str | Path | _io.BytesIO) -> BedResult:
        """Read a result written by :meth:`save`."""
        import zipfile

        from ..config import RunConfig

        name = "the result data" if hasattr(path, "read") else repr(str(path))
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z["__meta__"]))
                blobs = {k: z[k].tobytes() for k in z.files if k != "__meta__"}
        except FileNotFoundError:
            raise InputError(f"result file {name} does not exist") from None
        except (ValueError, KeyError, OSError, EOFError, zipfile.BadZipFile) as exc:
            raise InputError(f"{name} is not a readable femhotspot bed result (.npz): "
                             f"{type(exc).__name__}: {exc}; re-run the case") from None
        if not isinstance(meta, dict) or meta.get("format") != "femhotspot.BedResult":
            raise InputError(f"{name} is not a femhotspot bed result file")
        sizes = GrainSizes.from_dict({k: v for k, v in meta["sizes"].items()
                                      if v is not None})
        n = sizes.classes
        if sorted(blobs) != sorted(f"class_{i}" for i in range(n)):
            raise InputError(f"{name} is damaged: it should hold {n} classes; re-run it")
        classes = [WaveResult.load(_io.BytesIO(blobs[f"class_{i}"])) for i in range(n)]
        cfg = None if meta.get("config") is None else RunConfig.from_dict(meta["config"])
        return cls(sizes=sizes, classes=classes, config=cfg, info=meta.get("info", {}))


def solve_classes(config: Any, bulk: Any, progress: bool = False, grain_model: Any = None,
                  stacklevel: int = 2, t_start: float | None = None,
                  rate_law: Any = None) -> BedResult:
    """March one hot spot per size class of ``config.grain.R0`` through ``bulk``.

    Parameters
    ----------
    config : RunConfig
        Its ``grain.R0`` is a :class:`GrainSizes`.
    bulk : femhotspot.steady.solve.Bulk
        The bed's bulk wave (:func:`femhotspot.steady.solve.solve_bulk`).
    progress, grain_model, stacklevel, rate_law
        As for :func:`femhotspot.steady.solve.solve`; one grain model object and one
        rate law serve every class (the model is in units of the sphere radius).

    Returns
    -------
    BedResult
    """
    from .solve import assemble

    t0 = time.perf_counter() if t_start is None else t_start
    sizes = config.grain.sizes
    factors = sizes.energy_factors()
    classes = []
    for i in range(sizes.classes):
        cfg_i = dataclasses.replace(config, grain=config.grain.size_class(i))
        r = assemble(cfg_i, bulk, progress=progress, grain_model=grain_model,
                     stacklevel=stacklevel + 1, factor=float(factors[i]),
                     rate_law=rate_law)
        # the class's own figures and files name it (radius ascending, 1-based)
        r.info["size_class"] = (f"size class {i + 1} of {sizes.classes}, mass fraction "
                                f"{100 * float(sizes.mass_fractions[i]):.3g} %")
        classes.append(r)
    info = {"classes": sizes.classes, "partition": sizes.partition,
            "seconds": time.perf_counter() - t0, "bulk_seconds": bulk.seconds}
    return BedResult(sizes=sizes, classes=classes, config=config, info=info)


def load_steady(path: str | Path | _io.BytesIO) -> WaveResult | BedResult:
    """Read a steady result file: a :class:`WaveResult` or a :class:`BedResult`
    (whichever ``save`` wrote it)."""
    if hasattr(path, "read"):
        data = path.read()
        path = _io.BytesIO(data)
    try:
        with np.load(path, allow_pickle=False) as z:
            bed = "__meta__" in z.files and \
                '"femhotspot.BedResult"' in str(z["__meta__"])[:200]
    except Exception:  # noqa: BLE001 - WaveResult.load says what is wrong with it
        bed = False
    if hasattr(path, "seek"):
        path.seek(0)
    return (BedResult if bed else WaveResult).load(path)
