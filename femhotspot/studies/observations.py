"""Observations for a calibration: rows of controls and measured quantities.

:func:`read_observations` reads them from a CSV file (header units such as ``D [km/s]``
converted, a unit that is not the column's refused, a column given twice refused) or
takes dicts; :func:`merge_repeats` counts a row repeated exactly once.  What the rows
may hold (:data:`OBSERVABLES`, the controls by dotted name or :data:`CONTROL_ALIASES`)
is described in :mod:`femhotspot.studies.calibrate`, which fits the model to them.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..config import RunConfig, load_config
from ..errors import InputError

__all__ = ["OBSERVABLES", "PISTON_OBSERVABLES", "CONTROL_ALIASES", "UNIT_FACTORS",
           "Observation",
           "read_observations", "merge_repeats", "column_unit", "field_of"]

#: Observed quantities a row may hold, and their units.
OBSERVABLES = {"D": "m/s", "phi_end": "-", "Ps_end": "Pa", "zone_length": "m",
               "beta": "Pa", "run_distance": "m", "time_to_detonation": "s"}

#: The observed quantities of a piston run to detonation (a row of them is modelled by
#: the base configuration's piston run, :func:`femhotspot.transient.solve_piston_config`).
PISTON_OBSERVABLES = ("run_distance", "time_to_detonation")


#: Short names of the controls (the CLI's and the thesis' spelling) -> dotted names.
CONTROL_ALIASES = {"up": "wave.up", "phi0": "wave.phi0", "omega": "wave.omega",
                   "omega_speed": "wave.omega_speed", "mut": "wave.mut",
                   "R0": "grain.R0"}


@dataclass(frozen=True)
class Observation:
    """One row of data.

    Attributes
    ----------
    controls : dict
        Dotted setting -> value (``wave.up`` [m/s], ``wave.phi0`` [-], ...); for a
        quasi-static row also ``phi`` [-].
    observed : dict
        Observed quantity (a key of :data:`OBSERVABLES`) -> value.
    sigma : dict
        Observed quantity -> standard deviation (same unit), where given.
    row : int
        Row number in the data (1 = the first data row), for messages.
    """

    controls: dict
    observed: dict
    sigma: dict
    row: int

    @property
    def quasistatic(self) -> bool:
        return "beta" in self.observed

    @property
    def piston(self) -> bool:
        """Whether the row observes a piston run's run to detonation."""
        return any(q in self.observed for q in PISTON_OBSERVABLES)


def _number(text: Any, what: str) -> float | None:
    if text is None:
        return None
    if isinstance(text, str):
        t = text.strip()
        if t == "":
            return None
        try:
            return float(t)
        except ValueError:
            raise InputError(f"{what} = {text!r} is not a number") from None
    if isinstance(text, bool):
        raise InputError(f"{what} = {text!r} is not a number")
    return float(text)


#: Units a CSV header may give in brackets, and their factor to the SI unit the column
#: is read in: ``D [km/s]`` is converted, ``D [furlong]`` refused.
UNIT_FACTORS = {"m/s": ("m/s", 1.0), "km/s": ("m/s", 1e3), "mm/us": ("m/s", 1e3),
                "Pa": ("Pa", 1.0), "kPa": ("Pa", 1e3), "MPa": ("Pa", 1e6),
                "GPa": ("Pa", 1e9), "m": ("m", 1.0), "mm": ("m", 1e-3), "um": ("m", 1e-6),
                "cm": ("m", 1e-2), "s": ("s", 1.0), "us": ("s", 1e-6), "ns": ("s", 1e-9),
                "-": ("-", 1.0), "1": ("-", 1.0), "K": ("K", 1.0), "Pa s": ("Pa s", 1.0),
                "kg/m3": ("kg/m3", 1.0)}


def column_unit(name: str) -> str | None:
    """The SI unit a column is read in: an observed quantity's, its sigma's, or a
    control's from the setting's metadata (None when the name is no setting)."""
    if name.startswith("sigma_"):
        name = name[len("sigma_"):]
    if name in OBSERVABLES:
        return OBSERVABLES[name]
    if name == "phi":
        return "-"
    dotted = CONTROL_ALIASES.get(name, name)
    try:
        _, f = field_of(load_config(None), dotted)
    except InputError:
        return None
    return f.metadata.get("unit")


def _header_units(header: list, source: str) -> dict:
    """Column header -> (name, factor): ``name [unit]`` is read as name, its values
    times the factor to the unit the column is read in; a unit that does not belong to
    the column is an InputError naming it; a column given twice too."""
    out, seen = {}, {}
    for h in header:
        text = (h or "").strip()
        name, unit = text, None
        if "[" in text:
            name, rest = text.split("[", 1)
            name, unit = name.strip(), rest.rstrip("]").strip()
        if name in seen:
            raise InputError(f"{source}: the column {name!r} appears twice (columns "
                             f"{seen[name] + 1} and {header.index(h) + 1}); give each "
                             "quantity once")
        seen[name] = header.index(h)
        factor = 1.0
        if unit:
            want = column_unit(name)
            got = UNIT_FACTORS.get(unit)
            if want is not None and (got is None or got[0] != want):
                known = ", ".join(k for k, v in UNIT_FACTORS.items() if v[0] == want)
                raise InputError(f"{source}: column {text!r}: {name} is read in "
                                 f"{want}, and {unit!r} is not a unit of it that this "
                                 f"reader converts ({known}); convert the column, or "
                                 "write its unit as one of these")
            factor = got[1] if got is not None else 1.0
        out[h] = (name, factor)
    return out


def _scaled(v: Any, factor: float) -> Any:
    """A cell scaled by its column's unit factor (empty cells and text left as they
    are, for the row checks to name)."""
    if factor == 1.0 or not isinstance(v, str) or not v.strip():
        return v
    try:
        return repr(float(v) * factor)
    except ValueError:
        return v


def read_observations(observations: str | Path | Iterable[Mapping[str, Any]]
                      ) -> list[Observation]:
    """Rows of a CSV file (a header row; a unit in brackets is read: ``D [m/s]`` as it
    is, ``D [km/s]`` converted, one that is not the column's refused,
    :data:`UNIT_FACTORS`) or dicts, checked: each row needs at least one observed
    quantity, every value finite, a sigma positive, a quasi-static row its ``phi``;
    a column given twice is refused (:func:`merge_repeats` then counts a row that
    repeats an earlier one exactly only once).

    Raises
    ------
    InputError
        Naming the row and the column.
    """
    if isinstance(observations, (str, Path)):
        p = Path(observations)
        if not p.is_file():
            raise InputError(f"observations file {str(p)!r} does not exist (or is not a "
                             "file); give a CSV with a header row, e.g. 'phi0,up,D,sigma_D'")
        try:
            with p.open(newline="", encoding="utf-8") as fh:
                reader = csv.DictReader(fh)
                header = list(reader.fieldnames or [])
                raw = [r for r in reader if any((v or "").strip() for v in r.values()
                                                if isinstance(v, str))]
        except UnicodeDecodeError:
            raise InputError(f"observations file {str(p)!r} is not a text CSV file (it is "
                             "not UTF-8 text); give a CSV with a header row, e.g. "
                             "'phi0,up,D,sigma_D'") from None
        factors = _header_units(header, str(p))
        rows = [{factors[k][0]: _scaled(v, factors[k][1]) for k, v in r.items()
                 if k is not None} for r in raw]
        source = repr(str(p))
    else:
        rows = [dict(r) for r in observations]
        source = "the observations"
    if not rows:
        raise InputError(f"{source} hold no rows")
    out = []
    names = set(OBSERVABLES)
    for n, r in enumerate(rows, start=1):
        controls, observed, sigma = {}, {}, {}
        for key, value in r.items():
            key = str(key)
            v = _number(value, f"row {n}, column {key!r}")
            if v is None:
                continue
            if not math.isfinite(v):
                raise InputError(f"row {n}, column {key!r} = {value!r}: give a finite "
                                 "number, or leave the cell empty")
            if key in names:
                observed[key] = v
            elif key.startswith("sigma_"):
                q = key[len("sigma_"):]
                if q not in names:
                    raise InputError(f"row {n}: column {key!r} is the sigma of {q!r}, which "
                                     f"is not an observed quantity ({', '.join(names)})")
                if not v > 0:
                    raise InputError(f"row {n}, {key} = {v:g}: a standard deviation must "
                                     "be > 0 (leave it empty for relative weights)")
                sigma[q] = v
            elif key == "phi":
                controls["phi"] = v
            else:
                dotted = CONTROL_ALIASES.get(key, key)
                if dotted.count(".") != 1:
                    raise InputError(
                        f"row {n}, column {key!r} is neither an observed quantity "
                        f"({', '.join(OBSERVABLES)}), a sigma_<quantity>, nor a control "
                        f"({', '.join(CONTROL_ALIASES)} or a dotted setting section.key, "
                        "e.g. compaction.muc)")
                controls[dotted] = v
        if not observed:
            raise InputError(f"row {n} of {source} has no observed quantity; give at least "
                             f"one of {', '.join(OBSERVABLES)} (columns)")
        for q in sigma:
            if q not in observed:
                raise InputError(f"row {n}: sigma_{q} is given but {q} is not")
        if "beta" in observed:
            if "phi" not in controls:
                raise InputError(f"row {n}: a quasi-static row (beta) needs phi, the solid "
                                 "volume fraction on the loading curve")
            if len(observed) > 1:
                raise InputError(f"row {n} mixes a quasi-static beta with wave observations "
                                 f"({', '.join(q for q in observed if q != 'beta')}); give "
                                 "them in separate rows")
            if not 0 < controls["phi"] < 1:
                raise InputError(f"row {n}: phi = {controls['phi']:g} must lie in (0, 1)")
        elif any(q in observed for q in PISTON_OBSERVABLES):
            other = [q for q in observed if q not in PISTON_OBSERVABLES]
            if other:
                mine = ", ".join(q for q in observed if q in PISTON_OBSERVABLES)
                raise InputError(f"row {n} mixes a piston run's {mine} with steady-wave "
                                 f"observations ({', '.join(other)}); give them in "
                                 "separate rows")
            if "wave.D" in controls or "phi" in controls:
                raise InputError(f"row {n}: a piston row (run_distance, "
                                 "time_to_detonation) is controlled by the piston's speed "
                                 "up [m/s] (and phi0), not by wave.D or phi")
            if "wave.up" not in controls:
                raise InputError(f"row {n}: a piston row (run_distance, "
                                 "time_to_detonation) needs its piston speed up [m/s]")
        elif "phi" in controls:
            raise InputError(f"row {n}: phi is the control of a quasi-static (beta) row; a "
                             "wave row is controlled by phi0 and up (or D)")
        elif "wave.up" not in controls and "wave.D" not in controls:
            raise InputError(f"row {n}: a wave row needs its piston speed up [m/s] (or the "
                             "wave speed wave.D [m/s] when D is not what it observes)")
        out.append(Observation(controls=controls, observed=observed, sigma=sigma, row=n))
    return out


def merge_repeats(obs: list[Observation]) -> tuple[list[Observation], str | None]:
    """``obs`` with every row that repeats an earlier one exactly (the same controls,
    observed values and sigmas) left out, and a note naming them (None if none).

    A row given three times is one measurement, not three: counted three times, one
    row fitted one parameter "exactly" and the residual-scaled error bar came out as
    4e-5 Pa on a sigma0 of 5.41 MPa.  Repeated measurements that differ, as real
    repeats do, are all kept."""
    seen: dict = {}
    keep, dropped = [], []
    for o in obs:
        key = (tuple(sorted(o.controls.items())), tuple(sorted(o.observed.items())),
               tuple(sorted(o.sigma.items())))
        if key in seen:
            dropped.append((o.row, seen[key]))
            continue
        seen[key] = o.row
        keep.append(o)
    if not dropped:
        return obs, None
    pairs = ", ".join(f"row {a} (= row {b})" for a, b in dropped)
    return keep, (f"{len(dropped)} row(s) repeat an earlier row exactly and are counted "
                  f"once: {pairs}; a repeated row is one measurement, and counting it "
                  "again would shrink the error bars without new data")


# ------------------------------------------------------------------ the parameters
def field_of(config: RunConfig, name: str):
    if name.count(".") != 1:
        raise InputError(f"fit parameter {name!r} must be a dotted setting, section.key "
                         "(e.g. compaction.sigma0)")
    sec, key = name.split(".")
    section = getattr(config, sec, None) if sec in {f.name for f in
                                                   dataclasses.fields(config)} else None
    if section is None or not dataclasses.is_dataclass(section):
        raise InputError(f"fit parameter {name!r}: there is no section {sec!r} (sections: "
                         f"{', '.join(f.name for f in dataclasses.fields(config))})")
    fields = {f.name: f for f in dataclasses.fields(section)}
    if key not in fields:
        import difflib

        near = difflib.get_close_matches(key, list(fields), n=1)
        hint = f"; did you mean {sec}.{near[0]}?" if near else ""
        raise InputError(f"fit parameter {name!r}: {sec} has no setting {key!r}{hint}")
    return section, fields[key]
