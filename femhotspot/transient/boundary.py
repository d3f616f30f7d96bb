"""The two ends of the piston solver's bed, as objects (PyClaw's ``BC`` objects).

Left: the piston, a unilateral contact driven by its velocity history (``up`` of
:func:`~femhotspot.transient.solve_piston`; :func:`piston_face`).

Right: a :class:`Boundary`, given as ``solve_piston(right=...)``; the strings "open",
"wall" and "free" (the configuration's ``piston.right``) are shortcuts for
:class:`Open`, :class:`Wall` and :class:`Free`.  A boundary is one of two kinds:

- **velocity**: the last node moves with a prescribed speed (:class:`Wall`,
  :class:`Open`: at rest; :class:`Velocity`: a speed history);
- **traction**: the last node feels an outside pressure p_out plus an impedance term
  Z u (:class:`Free`: none; :class:`Traction`: a pressure history; :class:`Impedance`:
  a dashpot Z [Pa s/m], Z = rho c of a medium beyond the bed absorbs an acoustic wave
  of that impedance without reflection).

A boundary of one's own subclasses :class:`Boundary` and implements :meth:`~Boundary.value`
(a function of time and the end node's position and velocity, called once per step on
the Python side).  Both steppers, numpy and compiled, then run the one node formula
:func:`end_node` with that value, and count the work done on the bed through the end
(:func:`end_work`) in the energy account, so every boundary, a user's included, runs
on both backends and is checked by the same energy ledger.

Choices: a traction's pressure is taken at the middle of the step (second order, like
the piston's trapezoidal position); a prescribed velocity is the end-of-step value (as
the piston's); the impedance term is implicit in the node's mean velocity, so a
dashpot of any Z is stable at the bed's CFL step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from .._jit import jitable
from ..checks import parse_boundary_spec
from ..errors import InputError

__all__ = ["Boundary", "Wall", "Open", "Free", "Traction", "Velocity", "Impedance",
           "resolve_boundary", "check_boundary", "check_end_value", "end_node", "end_work",
           "piston_face", "VELOCITY", "TRACTION"]

#: The two kinds of end (:attr:`Boundary.kind`).
VELOCITY, TRACTION = 0, 1

#: The largest end speed [m/s] and end pressure [Pa] a run accepts: twice HMX's
#: detonation speed (9.1 km/s) and 2.5x its CJ pressure (~39 GPa), far outside the
#: range of the solid's equation of state; beyond them the first step's relaxation
#: failed with a message about Newton iterations that named neither the end nor the
#: value.
END_SPEED_MAX, END_PRESSURE_MAX = 2.0e4, 1.0e11


def check_end_value(b: Boundary, v: float, t: float) -> float:
    """``v``, the value of the right end ``b`` at time t [s], if it is finite and within
    :data:`END_SPEED_MAX` / :data:`END_PRESSURE_MAX`; else an InputError naming both."""
    unit = "m/s" if b.kind == VELOCITY else "Pa"
    if not math.isfinite(v):
        raise InputError(f"the right boundary {b!r} gave {v!r} at t = {t:.6g} s; its "
                         f"value(t, dt, x, u) must be a finite number [{unit}]")
    bound = END_SPEED_MAX if b.kind == VELOCITY else END_PRESSURE_MAX
    if abs(v) > bound:
        what = "speed" if b.kind == VELOCITY else "pressure"
        raise InputError(f"the right boundary {b!r} gave {v:.4g} {unit} at t = {t:.6g} s, "
                         f"a {what} beyond {bound:g} {unit}: far outside the range of the "
                         "solid's equation of state (HMX detonates at 9.1 km/s, ~39 GPa); "
                         "give an end load within it")
    return v


@jitable
def end_node(kind, u0, Pi, m, dt, value, Z):
    """The bed's last node over a step: (end velocity, mean velocity) [m/s].

    Parameters
    ----------
    kind : int
        :data:`VELOCITY` (the node moves at ``value``) or :data:`TRACTION` (an outside
        pressure ``value`` + Z ubar acts on it).
    u0 : float
        The node's velocity at the start of the step [m/s].
    Pi : float
        Pressure plus viscosity of the last cell in the step [Pa].
    m : float
        The node's mass [kg/m2].
    dt : float
        Step [s].
    value : float
        Prescribed velocity [m/s] or outside pressure [Pa].
    Z : float
        Impedance [Pa s/m] of a traction end (0 for none).
    """
    if kind == VELOCITY:
        u1 = value
    elif Z == 0.0:
        u1 = u0 + dt * (Pi - value) / m
    else:
        # m (u1 - u0) = dt (Pi - value - Z (u0 + u1) / 2), solved for u1
        u1 = (u0 + dt * (Pi - value - 0.5 * Z * u0) / m) / (1.0 + 0.5 * dt * Z / m)
    return u1, 0.5 * (u0 + u1)


@jitable
def end_work(kind, u0, u1, ubar, Pi, m, dt, value, Z):
    """Work [J/m2] done on the bed through its last node over a step (:func:`end_node`):
    a prescribed velocity's, m (u1^2 - u0^2) / 2 - dt Pi ubar; a traction's,
    -dt (value + Z ubar) ubar."""
    if kind == VELOCITY:
        return 0.5 * m * (u1 * u1 - u0 * u0) - dt * Pi * ubar
    return -dt * (value + Z * ubar) * ubar


@jitable
def piston_face(u0: float, x0: float, Pi0: float, m0: float, dt: float, xp: float,
                up_old: float, up_new: float) -> tuple[float, float, float, float]:
    """The bed's first node against the piston: a unilateral contact.

    The piston can push the bed but not pull it.  The node is first advanced as a free
    surface (no stress outside: m0 du = -dt Pi0); if that leaves it ahead of the
    piston's new position (the face would be in tension against the piston, or is
    flying ahead of it), it is free; otherwise it is in contact and moves with the
    piston, placed exactly at the piston's face.  The piston's own position advances by
    the trapezoidal rule on its speed, as the node did when it was glued, so that a face
    in contact all along is the earlier prescribed-velocity boundary to the bit.

    Parameters
    ----------
    u0, x0 : float
        Node velocity [m/s] and position [m] at the start of the step.
    Pi0 : float
        Pressure plus viscosity of the first cell in the step [Pa].
    m0 : float
        Mass of the node [kg/m2].
    dt : float
        Step [s].
    xp, up_old, up_new : float
        Piston position [m] at the start and its speed at the start and end [m/s].

    Returns
    -------
    u1, ubar, x1, xp1 : float
        The node's end velocity, its mean velocity over the step (x1 = x0 + dt ubar;
        the first cell's volume and energy use it), its end position, and the piston's
        end position.  The piston's work on the bed is dt Pi0 ubar + m0 (u1^2 - u0^2) / 2
        in both cases (zero when free).
    """
    xp1 = xp + dt * 0.5 * (up_old + up_new)
    uf = u0 - dt * Pi0 / m0
    xf = x0 + dt * 0.5 * (u0 + uf)
    if xf > xp1:
        return uf, 0.5 * (u0 + uf), xf, xp1
    if x0 == xp:
        ub = 0.5 * (u0 + up_new)
        return up_new, ub, x0 + dt * ub, xp1
    # the piston catches up with a face that had separated: it lands on the piston
    return up_new, (xp1 - x0) / dt, xp1, xp1


class Boundary:
    """The bed's right end.  Subclass it for a boundary of one's own.

    Attributes
    ----------
    name : str
        Label recorded in the result (``info["right"]``).
    kind : int
        :data:`VELOCITY` or :data:`TRACTION`.
    impedance : float
        Z [Pa s/m] of a traction end: the outside pressure is value + Z u.
    closed : bool
        The end stays where it is (a wall): the run checks that the piston's travel
        fits into the bed.
    moves : bool
        The end node may move from the start (every cell is then computed from the
        first step on, not only those the disturbance has reached).
    constant : float or None
        The value of an end whose :meth:`value` never changes (the solver then does
        not call it each step), or None.
    """

    name = "custom"
    kind = TRACTION
    impedance = 0.0
    closed = False
    moves = True
    constant: float | None = None

    def value(self, t: float, dt: float, x: float, u: float) -> float:
        """The prescribed velocity [m/s] (velocity kind) or outside pressure [Pa]
        (traction kind) for the step from t to t + dt [s], given the end node's
        position x [m] and velocity u [m/s] at t."""
        raise NotImplementedError("a Boundary subclass must implement value(t, dt, x, u)")

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


def _history(name: str, what: str, unit: str, f: float | Callable[[float], float]):
    """A number or a callable of time, checked once at t = 0."""
    if callable(f):
        try:
            v0 = float(f(0.0))
        except Exception as exc:     # a user's function: report what it raised
            raise InputError(f"{name}: the {what} function failed at t = 0 ({exc!r}); it "
                             f"must take the time [s] and return the {what} [{unit}]") from exc
        if not math.isfinite(v0):
            raise InputError(f"{name}: the {what} at t = 0 is {v0!r}; it must be finite "
                             f"[{unit}]")
        return f
    try:
        v = float(f)
    except (TypeError, ValueError):
        raise InputError(f"{name}: the {what} must be a number [{unit}] or a function of "
                         f"time [s], got {f!r}") from None
    if not math.isfinite(v):
        raise InputError(f"{name}: the {what} must be finite [{unit}], got {f!r}")
    return lambda t: v


class Wall(Boundary):
    """A rigid wall: the last node stays at rest (the compaction wave reflects)."""

    name = "wall"
    kind = VELOCITY
    closed = True
    moves = False
    constant = 0.0

    def value(self, t, dt, x, u):
        return 0.0


class Open(Wall):
    """A wall far enough away that nothing reaches it (the default): the result says
    whether the disturbance did (``PistonResult.reached_right``)."""

    name = "open"


class Free(Boundary):
    """A free surface: no stress outside the bed (it moves from the start, pushed by
    the round-off pressure of the bed at rest)."""

    name = "free"
    constant = 0.0

    def value(self, t, dt, x, u):
        return 0.0


class Traction(Boundary):
    """An outside pressure on the last node, a number or a function of time p(t) [Pa]
    (positive pushes the bed back towards the piston), taken at the middle of each
    step."""

    name = "traction"

    def __init__(self, pressure: float | Callable[[float], float]) -> None:
        self.pressure = _history("Traction", "pressure", "Pa", pressure)

    def value(self, t, dt, x, u):
        return float(self.pressure(t + 0.5 * dt))

    def __repr__(self) -> str:
        return f"Traction({self.pressure!r})"


class Velocity(Boundary):
    """A prescribed velocity of the last node, a number or a function of time u(t)
    [m/s] (negative moves it towards the piston), taken at the end of each step."""

    name = "velocity"
    kind = VELOCITY

    def __init__(self, speed: float | Callable[[float], float]) -> None:
        self.speed = _history("Velocity", "speed", "m/s", speed)

    def value(self, t, dt, x, u):
        return float(self.speed(t + dt))

    def __repr__(self) -> str:
        return f"Velocity({self.speed!r})"


@dataclass(frozen=True, repr=True)
class Impedance(Boundary):
    """A dashpot: outside pressure pressure + Z u with Z [Pa s/m] > 0 (Z = rho c of a
    medium beyond the bed transmits a wave of that impedance without reflection:
    a non-reflecting end for an acoustic wave in a bed of impedance Z)."""

    Z: float
    pressure: float = 0.0
    name = "impedance"

    def __post_init__(self) -> None:
        for k, unit in (("Z", "Pa s/m"), ("pressure", "Pa")):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InputError(f"Impedance: {k} = {v!r} must be a finite number [{unit}]")
        if self.Z <= 0.0:
            raise InputError(f"Impedance: Z = {self.Z!r} must be > 0 [Pa s/m] (rho c of the "
                             "medium beyond the bed; use Free() for none)")

    @property
    def impedance(self) -> float:  # type: ignore[override]
        return float(self.Z)

    def value(self, t, dt, x, u):
        return float(self.pressure)


_SHORTCUTS = {"open": Open, "wall": Wall, "free": Free}


def resolve_boundary(right: str | Boundary) -> Boundary:
    """A :class:`Boundary` from an object, the shortcuts "open", "wall", "free", or the
    configuration's text forms "traction:P" [Pa], "velocity:U" [m/s] and
    "impedance:Z" [Pa s/m] (a constant pressure, speed or dashpot)."""
    if isinstance(right, Boundary):
        return check_boundary(right)
    if not isinstance(right, str):
        raise InputError(f"right = {right!r}; use 'open', 'wall', 'free', a text form "
                         "('traction:P', 'velocity:U', 'impedance:Z') or a boundary "
                         "object (femhotspot.transient.boundary: Wall(), Free(), "
                         "Traction(p), Velocity(u), Impedance(Z), or a Boundary subclass)")
    kind, value = parse_boundary_spec(right)
    if value is None:
        return _SHORTCUTS[kind]()
    return {"traction": Traction, "velocity": Velocity,
            "impedance": lambda z: Impedance(Z=z)}[kind](value)


def check_boundary(b: Boundary) -> Boundary:
    """Refuse a boundary object whose attributes the steppers cannot use, naming the
    attribute and its allowed values (a user's subclass sets them itself): ``kind``
    :data:`VELOCITY` or :data:`TRACTION`, ``impedance`` a finite Z >= 0 [Pa s/m] (a
    negative dashpot feeds energy into the bed), ``constant`` None or a finite number,
    ``closed`` and ``moves`` flags."""
    name = repr(b)
    kind = b.kind
    if isinstance(kind, bool) or kind not in (VELOCITY, TRACTION):
        raise InputError(f"the right boundary {name}: kind = {kind!r}; it must be VELOCITY "
                         f"({VELOCITY}, a prescribed speed) or TRACTION ({TRACTION}, an "
                         "outside pressure), from femhotspot.transient.boundary")
    Z = b.impedance
    if isinstance(Z, bool) or not isinstance(Z, (int, float)) or not math.isfinite(Z) \
            or Z < 0.0:
        raise InputError(f"the right boundary {name}: impedance = {Z!r}; it must be a "
                         "finite number >= 0 [Pa s/m] (rho c of the medium beyond the end; "
                         "0 for none; a negative one would feed energy into the bed)")
    if Z > 0.0 and kind != TRACTION:
        raise InputError(f"the right boundary {name}: impedance = {Z!r} on a VELOCITY end; "
                         "a dashpot acts on a TRACTION end only")
    c = b.constant
    if c is not None:
        if isinstance(c, bool) or not isinstance(c, (int, float)) or not math.isfinite(c):
            raise InputError(f"the right boundary {name}: constant = {c!r}; it must be "
                             "None (value() is called every step) or a finite number "
                             "[m/s or Pa]")
        check_end_value(b, float(c), 0.0)
    for flag in ("closed", "moves"):
        if not isinstance(getattr(b, flag), bool):
            raise InputError(f"the right boundary {name}: {flag} = {getattr(b, flag)!r} "
                             "must be True or False")
    return b
