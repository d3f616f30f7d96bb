"""Validation of the arguments that every entry point shares: the one copy of each.

Each check accepts Python and numpy real scalars, refuses anything else with the
package's own :class:`~femhotspot.errors.InputError` naming the parameter, and returns
a plain float.
"""

from __future__ import annotations

import math
from typing import Any

from ._fields import as_real
from .errors import InputError
from .material.params import Material

__all__ = ["check_phi0", "check_speed", "check_omega", "check_positive"]

#: Speeds below this are refused: the wave scales (L = muc/(rhos0 D), D^2) overflow.
MIN_SPEED = 1e-3


def check_positive(name: str, value: Any, unit: str, hint: str = "") -> float:
    """A finite number > 0 [unit]."""
    v = as_real(name, value, unit)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name} must be a finite number > 0 [{unit}], got {value!r}"
                         + (f"; {hint}" if hint else ""))
    return v


def check_speed(name: str, value: Any) -> float:
    """A speed [m/s]: finite and at least :data:`MIN_SPEED`."""
    v = as_real(name, value, "m/s")
    if not (math.isfinite(v) and v >= MIN_SPEED):
        raise InputError(f"{name} must be a finite speed >= {MIN_SPEED:g} m/s, "
                         f"got {value!r}")
    return v


def check_omega(value: Any) -> float:
    """Omega = muc / (rhos0 D^2 mut) [-]: finite and > 0."""
    return check_positive("omega", value, "-", "the thesis uses 1e4, 1 and 0.1")


def check_phi0(phi0: Any, material: Material) -> float:
    """The initial solid volume fraction of a bed of ``material`` [-]."""
    c = material.compaction
    v = as_real("phi0", phi0, "-")
    if not math.isfinite(v) or not (c.fp < v < 1.0):
        raise InputError(
            f"phi0 = {phi0!r} is outside ({c.fp:g}, 1): the initial solid volume fraction "
            f"must exceed the free-pour fraction fp = {c.fp:g} and be below 1")
    limit = min(c.fp + c.cf * c.kap / (1.0 - c.cf), c.fp + c.cf * (1.0 - c.fp))
    if v >= limit:
        raise InputError(
            f"phi0 = {v} is too dense for this material: above {limit:.5f} the bed "
            f"reaches the elastic limit phie = kap = {c.kap:g} before its yield point; "
            "use a smaller phi0")
    return v


#: Solid pressure [Pa] above which the unreacted solid EOS is an extrapolation: HMX's
#: Chapman-Jouguet pressure is ~39 GPa; above ~50 GPa unreacted HMX does not exist
#: long enough to have a state.
P_EXTRAPOLATED = 50e9

#: Temperature [K] above which a state is an extrapolation: far beyond any measured
#: decomposition of HMX (the kinetics presets are fitted below ~1000 K).
T_EXTRAPOLATED = 5000.0


#: The right-end boundaries a configuration names by text (``piston.right``): the kind
#: of a "kind:value" spec, and the value's unit and allowed range.
BOUNDARY_SPECS = {"traction": ("Pa", -math.inf, False), "velocity": ("m/s", -math.inf, False),
                  "impedance": ("Pa s/m", 0.0, True)}


def parse_boundary_spec(text: Any, name: str = "right") -> tuple[str, float | None]:
    """(kind, value) of a right-end spec: "open", "wall", "free" (value None), or
    "traction:P" [Pa], "velocity:U" [m/s], "impedance:Z" [Pa s/m, > 0]; else an
    InputError naming ``name``, the forms allowed and the fix."""
    forms = ("'open', 'wall', 'free', 'traction:P' (outside pressure [Pa]), 'velocity:U' "
             "(end speed [m/s]) or 'impedance:Z' (dashpot [Pa s/m], > 0)")
    if isinstance(text, str) and text in ("open", "wall", "free"):
        return text, None
    kind, sep, rest = text.partition(":") if isinstance(text, str) else ("", "", "")
    if not sep or kind.strip() not in BOUNDARY_SPECS:
        raise InputError(f"{name} = {text!r} is not a boundary; use {forms}")
    unit, lo, strict = BOUNDARY_SPECS[kind.strip()]
    try:
        value = float(rest)
    except ValueError:
        raise InputError(f"{name} = {text!r}: {rest!r} is not a number [{unit}]; use "
                         f"{forms}") from None
    if not math.isfinite(value) or (value <= lo if strict else value < lo):
        raise InputError(f"{name} = {text!r}: the value must be finite"
                         + (f" and > {lo:g}" if strict else "") + f" [{unit}]")
    return kind.strip(), value


def warn_extrapolated(where: str, T: float | None = None, P: float | None = None) -> bool:
    """Warn (:class:`~femhotspot.errors.ExtrapolationWarning`) when T [K] or P [Pa] is
    beyond :data:`T_EXTRAPOLATED` / :data:`P_EXTRAPOLATED`; True if it warned."""
    import warnings

    from .errors import ExtrapolationWarning

    parts = []
    if T is not None and T > T_EXTRAPOLATED:
        parts.append(f"T = {T:.3g} K > {T_EXTRAPOLATED:g} K (beyond any measured "
                     "decomposition; the kinetics are fitted below ~1000 K)")
    if P is not None and P > P_EXTRAPOLATED:
        parts.append(f"Ps = {P:.3g} Pa > {P_EXTRAPOLATED:.3g} Pa (beyond HMX's detonation "
                     "pressure, ~39 GPa, where the unreacted solid EOS has no meaning)")
    if parts:
        warnings.warn(f"{where}: {'; '.join(parts)}: the result extrapolates the model",
                      ExtrapolationWarning, stacklevel=3)
    return bool(parts)
