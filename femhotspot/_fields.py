"""Field metadata and validation shared by every parameter dataclass.

Each numeric field carries its unit, its allowed range and its source in the dataclass
field metadata; :class:`Validated` checks every field after construction and turns
numpy scalars into plain Python numbers (so that ``np.float32(0.8)`` is accepted and a
configuration still writes as TOML).  This module sits below every physics module.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import field
from typing import Any

import numpy as np

from .errors import InputError

__all__ = ["param", "choice", "range_text", "Validated", "as_real", "as_int"]

INF = math.inf


def param(default: Any, unit: str, lo: float, hi: float, source: str, doc: str,
          lo_open: bool = True, hi_open: bool = True,
          calibrated: tuple[float, float, str] | None = None,
          distribution: bool = False) -> Any:
    """A numeric field with unit, range (lo, hi) and source metadata.

    ``distribution``: the field may also hold a distribution of values (an object with
    ``validate_field(name, check)``, e.g. :class:`femhotspot.GrainSizes`), each value
    then checked against the range.

    ``calibrated`` (lo, hi, why): the range in which the model's other parameters were
    fitted or used; a value outside it is accepted (it is in the allowed range) with an
    :class:`~femhotspot.errors.ExtrapolationWarning` that says why.
    """
    meta = {"unit": unit, "range": (lo, hi, lo_open, hi_open), "source": source, "doc": doc}
    if calibrated is not None:
        meta["calibrated"] = calibrated
    if distribution:
        meta["distribution"] = True
    return field(default=default, metadata=meta)


def choice(default: Any, choices: tuple, doc: str, source: str = "",
           check: Any = None) -> Any:
    """A field that takes one of a fixed set of values, or with ``check`` (a function
    of (value, name) that raises InputError) the values it accepts, ``choices`` then
    naming their forms."""
    meta = {"choices": choices, "doc": doc, "unit": ""}
    if source:
        meta["source"] = source
    if check is not None:
        meta["check"] = check
    return field(default=default, metadata=meta)


def range_text(lo: float, hi: float, lo_open: bool, hi_open: bool) -> str:
    """Interval notation, e.g. ``(0, inf)`` or ``[1, 10]``."""
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    return f"{left}{lo:g}, {hi:g}{right}"


def as_real(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a Python float: ints, floats and numpy real scalars; not bool, not str.

    Raises
    ------
    InputError
        Naming ``name`` and the unit, when ``value`` is not a real number.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
            type(value).__name__ == "bool_":
        u = f" [{unit}]" if unit else ""
        raise InputError(f"{name} must be a number{u}, got {value!r} "
                         f"({type(value).__name__})")
    return float(value)


def as_int(name: str, value: Any) -> int:
    """``value`` as a Python int (ints and numpy integers only)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InputError(f"{name} must be an integer, got {value!r}")
    return int(value)


class Validated:
    """Mixin: validate every field against its metadata after construction.

    Subclasses set ``_section`` (the TOML section name used in messages).  Integer
    fields are those whose default is an int; numeric fields are normalised to Python
    ``float``/``int`` so that numpy scalars round-trip through TOML.
    """

    _section = ""

    def __new__(cls, *args: Any, **kwargs: Any):
        # the dataclass __init__ would refuse an unknown keyword with a bare TypeError;
        # name the nearest field and list them all instead
        if kwargs:
            import difflib

            names = [f.name for f in dataclasses.fields(cls)]
            for key in kwargs:
                if key not in names:
                    near = [n for n in names if n.lower() == key.lower()] or \
                        difflib.get_close_matches(key, names, n=1, cutoff=0.5)
                    hint = f" (did you mean {near[0]!r}?)" if near else ""
                    raise InputError(f"{cls.__name__} has no field {key!r}{hint}. Its "
                                     f"fields: {', '.join(names)}")
        return super().__new__(cls)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            name = f"{self._section}.{f.name}" if self._section else f.name
            if "check" in f.metadata:
                f.metadata["check"](value, name)
                continue
            if "choices" in f.metadata:
                if not isinstance(value, str) or (
                        value not in f.metadata["choices"] and not f.metadata.get("path_ok")):
                    hint = ("; the kind of solid is its class: pass solid=femhotspot."
                            "MieGruneisenEOS(...) (or --set solid.eos=... in a "
                            "configuration), not a changed eos field"
                            if f.name == "eos" else "")
                    raise InputError(
                        f"{name} = {value!r} is not allowed; choose one of "
                        f"{', '.join(repr(c) for c in f.metadata['choices'])}{hint}")
                continue
            if isinstance(f.default, bool):
                if not isinstance(value, (bool, np.bool_)):
                    raise InputError(f"{name} = {value!r} must be true or false")
                object.__setattr__(self, f.name, bool(value))
                continue
            rng = f.metadata.get("range")
            if rng is None:
                continue
            if value is None and f.metadata.get("optional"):
                continue
            if hasattr(value, "validate_field") and f.metadata.get("distribution"):
                # a distribution of values (grain.R0 as GrainSizes): each is checked as
                # the scalar field would be
                value.validate_field(name, lambda v, f=f, name=name: self._check(f, name, v))
                continue
            value = self._check(f, name, value)
            object.__setattr__(self, f.name, value)

    @staticmethod
    def _check(f: dataclasses.Field, name: str, value: Any) -> Any:
        """``value`` of field ``f`` as a Python number, checked against its range."""
        rng = f.metadata["range"]
        unit = f.metadata["unit"]
        if f.metadata.get("integer") or (isinstance(f.default, int)
                                         and not isinstance(f.default, bool)):
            value = as_int(name, value)
        else:
            value = as_real(name, value, unit)
        lo, hi, lo_open, hi_open = rng
        ok = math.isfinite(value) and (value > lo if lo_open else value >= lo) and (
            value < hi if hi_open else value <= hi)
        if not ok:
            u = f" [{unit}]" if unit else ""
            raise InputError(
                f"{name} = {value!r}{u} is outside the allowed range "
                f"{range_text(*rng)}; set it inside that range "
                f"(default: {f.default!r})")
        cal = f.metadata.get("calibrated")
        if cal is not None and not cal[0] <= value <= cal[1]:
            import warnings

            from .errors import ExtrapolationWarning

            u = f" {unit}" if unit else ""
            warnings.warn(ExtrapolationWarning(
                f"{name} = {value:g}{u} is outside the range {cal[0]:g}-{cal[1]:g}{u} "
                f"({cal[2]}): the result extrapolates the model"), stacklevel=5)
        return value
