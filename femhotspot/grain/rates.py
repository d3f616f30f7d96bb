"""Decomposition rate laws: the objects the reacting grain solver asks for its rates.

A law (after Cantera's rate objects) gives the rate of every progress variable and the
local implicit solve of one stage (:class:`RateLaw`); shipped are the one-step
Arrhenius law (:class:`ArrheniusRate`, the presets of :data:`femhotspot.KINETICS`),
sequential multi-step schemes (:class:`SequentialRate`, e.g. McGuire-Tarver's three
steps) and a pressure-dependent activation volume (:class:`ActivationVolumeRate`); a
law of one's own subclasses :class:`RateLaw` and runs checked
(:class:`CheckedRateLaw`).  The jitable formulas here (``rate_constant``,
``reaction_rate``, ``first_order_root``, ``step_ratio``) are the compiled kernel's too.
The implicit solver that calls the laws is :mod:`femhotspot.grain.reaction`, which
also re-exports every name of this module (the import paths of before).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .._fields import as_real
from ..errors import InputError, NumericalError
from ..material.kinetics import RGAS
from .rate_formulas import (
    chain_rate,
    chain_ratio,
    chain_step,
    first_order_root,
    local_reacted,
    rate_constant,
    reaction_rate,
    step_ratio,
)

__all__ = ["RateLaw", "ArrheniusRate", "SequentialRate", "ActivationVolumeRate",
           "CheckedRateLaw", "MCGUIRE_TARVER_Q", "check_rate_law", "local_reacted",
           "rate_constant", "reaction_rate", "first_order_root", "step_ratio", "chain_step",
           "chain_rate", "chain_ratio",
           "shipped_law", "law_of", "register_law"]


def _check_fields(law, fields: dict) -> None:
    """Check a shipped law's scalar fields: real numbers (not text, not flags), finite
    (``"< inf"``: or -inf), and ``"> 0"`` / ``">= 0"`` where so marked; InputError
    naming law and field."""
    name = type(law).__name__
    for f, (unit, sign) in fields.items():
        v = as_real(f"{name}.{f}", getattr(law, f), unit)
        if not (math.isfinite(v) or (sign == "< inf" and v == -math.inf)):
            raise InputError(f"{name}.{f} = {v!r} must be finite"
                             + (" (or -inf: Z = 0, no reaction)" if sign == "< inf" else ""))
        if (sign == "> 0" and not v > 0) or (sign == ">= 0" and not v >= 0):
            raise InputError(f"{name}.{f} = {v!r} must be {sign}"
                             + (f" [{unit}]" if unit not in ("-", "1") else ""))
        object.__setattr__(law, f, v)


class RateLaw:
    """A decomposition law of one progress variable, the reacted fraction lambda: the
    piece of the reacting grain that a new chemistry replaces (Cantera's rate objects).

    A law gives its rate and the rate's two derivatives; the implicit grain solver
    needs nothing else.  Subclass it and implement :meth:`rate` and
    :meth:`derivative`; :meth:`local_solve` (the node-local implicit equation of every
    stage) and :meth:`dlnk_dT` (the step control's hint) have general versions here,
    which a law may replace with closed forms (as :class:`ArrheniusRate` does).  Give
    the law to the solver as ``Reaction(..., law=...)`` or
    ``hotspot_ignition(..., rate_law=...)``; its heat release stays the Reaction's q.

    All methods take numpy arrays of equal shape (one value per node) and must be
    vectorised.

    A law of several progress variables (a multi-step scheme such as McGuire-Tarver's)
    sets ``n_progress`` = p > 1; its lambda then carries a last axis of length p at
    every node (shape (..., p)), and it implements, besides :meth:`rate` (shape
    (..., p)), :meth:`local_solve` (which returns d released / dT, shape (...)),
    :meth:`released` (the fraction of the heat of reaction set free, which enters the
    energy equation), :meth:`reacted` (the reacted fraction the ignition criteria
    measure), :meth:`heat_rate`, :meth:`dlnk_dT` and :meth:`step_ratio`.  The solver
    calls only these, so that a one-variable law passes through the same lines (where
    released and reacted are lambda itself) unchanged to the bit.
    :class:`SequentialRate` is the shipped example.
    """

    #: Progress variables per node (1: the reacted fraction lambda, no extra axis).
    n_progress = 1

    #: Whether the rate depends on the solid pressure; the solvers then bind it with
    #: :meth:`at` before every use (and need a pressure to bind).
    pressure_dependent = False

    def at(self, P: np.ndarray) -> RateLaw:
        """This law at the solid pressure P [Pa], an array of shape (spheres, 1) that
        broadcasts against the temperatures (spheres, nodes) of the spheres it is used
        on.  A law with ``pressure_dependent`` True returns a copy that holds P (e.g.
        ``dataclasses.replace(self, P=P)``); the default, for laws that do not depend
        on pressure, is the law itself.  ``released`` and ``reacted`` must not depend
        on P (the solver calls them unbound)."""
        return self

    def released(self, lam: np.ndarray) -> np.ndarray:
        """Fraction of the heat of reaction q set free [-], (...) from lam (...)
        (or (..., p)); lambda itself for a law of one variable."""
        if self.n_progress != 1:
            raise NotImplementedError(f"{type(self).__name__} has {self.n_progress} "
                                      "progress variables: it must define released()")
        return lam

    def reacted(self, lam: np.ndarray) -> np.ndarray:
        """The reacted fraction the ignition criteria measure [-]; lambda itself for a
        law of one variable."""
        if self.n_progress != 1:
            raise NotImplementedError(f"{type(self).__name__} has {self.n_progress} "
                                      "progress variables: it must define reacted()")
        return lam

    def heat_rate(self, T: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """d released / dt [1/s] (the rate itself for a law of one variable)."""
        if self.n_progress != 1:
            raise NotImplementedError(f"{type(self).__name__} has {self.n_progress} "
                                      "progress variables: it must define heat_rate()")
        return self.rate(T, lam)

    def rate(self, T: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """d(lambda)/dt [1/s] at temperature T [K] and reacted fraction lam [-]; zero
        at lam = 1."""
        raise NotImplementedError

    def derivative(self, T: np.ndarray, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(d rate / dT [1/(s K)], d rate / d lambda [1/s])."""
        raise NotImplementedError

    def local_solve(self, a: np.ndarray, h, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The root lambda in [a, 1] of lambda - a = h rate(T, lambda) (h the stage's
        time coefficient [s]) and d lambda / dT [1/K].

        General version: bisection on [a, 1] (64 halvings, round-off; the equation
        changes sign there for any non-negative rate), then the implicit function
        theorem for the derivative.  A law of several variables gives its own (the
        root is then of shape (..., p), the derivative that of :meth:`released`).
        """
        if self.n_progress != 1:
            raise NotImplementedError(f"{type(self).__name__} has {self.n_progress} "
                                      "progress variables: it must define local_solve()")
        h = np.broadcast_to(h, a.shape)
        lo, hi = a.copy(), np.ones_like(a)
        for _ in range(64):
            mid = 0.5 * (lo + hi)
            neg = mid - a - h * self.rate(T, mid) < 0.0
            lo = np.where(neg, mid, lo)
            hi = np.where(neg, hi, mid)
        lam = 0.5 * (lo + hi)
        dT, dl = self.derivative(T, lam)
        g = 1.0 - h * dl
        return lam, h * dT / np.where(np.abs(g) > 1e-300, g, 1e-300)

    def dlnk_dT(self, T: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """d ln(rate) / dT [1/K], the step control's measure of how fast the reaction's
        own heat speeds it up (T_a / T^2 for an Arrhenius law)."""
        r = self.rate(T, lam)
        dT, _ = self.derivative(T, lam)
        return np.where(r > 0.0, dT / np.where(r > 0.0, r, 1.0), 0.0)

    def step_ratio(self, q: float, dl: np.ndarray, T_lo: np.ndarray, lam: np.ndarray,
                   dlnk: float, dlambda: float) -> np.ndarray:
        """A node's step-control ratio (see :func:`step_ratio`)."""
        heat = q * np.abs(dl) * self.dlnk_dT(T_lo, lam)
        return np.maximum(heat / dlnk, np.abs(dl) / dlambda)


@dataclass(frozen=True)
class ArrheniusRate(RateLaw):
    """The shipped law: k(T) (1 - lambda)^n (lambda + seed)^m, k = exp(lnZ - Ta / T)
    (first order, n-th order, and with m > 0 the autocatalytic extended Prout-Tompkins
    form), with the closed-form local solves of :func:`local_reacted`.  The compiled
    reacting kernel runs it (as it runs the other shipped laws and a
    :class:`~femhotspot.grain.compiled.CompiledRate`)."""

    lnZ: float
    Ta: float
    order: float = 1.0
    m: float = 0.0
    seed: float = 0.0

    def __post_init__(self) -> None:
        # lnZ = -inf is Z = 0, the inert law (Reaction.rate_law of inert kinetics);
        # Ta = 0 a rate that does not depend on temperature
        _check_fields(self, {"lnZ": ("1", "< inf"), "Ta": ("K", ">= 0"),
                             "order": ("-", ">= 0"), "m": ("-", ">= 0"),
                             "seed": ("-", ">= 0")})

    def rate(self, T, lam):
        return reaction_rate(T, lam, self.lnZ, self.Ta, self.order, self.m, self.seed)

    def derivative(self, T, lam):
        r = self.rate(T, lam)
        rem = np.maximum(1.0 - lam, 0.0)
        dl = -self.order * np.where(rem > 0, rem, 1.0) ** (self.order - 1.0) * (
            rem > 0) * rate_constant(T, self.lnZ, self.Ta)
        if self.m:
            dl = dl * (lam + self.seed) ** self.m + r * self.m / (lam + self.seed)
        return r * self.Ta / np.maximum(T, 1.0) ** 2, dl

    def local_solve(self, a, h, T):
        k = rate_constant(T, self.lnZ, self.Ta)
        lam, dlam_dhk = local_reacted(a, h * k, self.order, self.m, self.seed)
        return lam, dlam_dhk * h * k * self.Ta / np.maximum(T, 1.0) ** 2

    def dlnk_dT(self, T, lam):
        return self.Ta / np.maximum(T, 1.0) ** 2

    def step_ratio(self, q, dl, T_lo, lam, dlnk, dlambda):
        return step_ratio(q, self.Ta, dl, T_lo, dlnk, dlambda)


@dataclass(frozen=True)
class SequentialRate(RateLaw):
    """A chain of first-order Arrhenius steps A_0 -> A_1 -> ... -> A_p (the form of
    McGuire and Tarver's three-step HMX scheme), a law of p progress variables.

    The progress variables are cumulative extents: x_j is the mass fraction that has
    passed step j, so 1 >= x_1 >= x_2 >= ... >= x_p >= 0, the species are
    A_0 = 1 - x_1, A_j = x_j - x_{j+1}, A_p = x_p, and

        dx_j/dt = k_j(T) (x_{j-1} - x_j),   x_0 = 1,   k_j = exp(lnZ_j - Ta_j / T).

    Each extent only grows and stays in [0, 1] (the solver's caps and its
    backward-Euler fallback rely on both).  Step j sets free the fraction ``heat[j]`` of
    the heat of reaction q (a negative one: an endothermic step); the fractions sum to
    one, so that ``released`` = sum_j heat_j x_j is 1 when all has reached A_p.
    ``reacted`` is x_p, the mass fraction of final products.  The backward-Euler node
    equation x - a = h rate(T, x) is lower triangular and solved exactly by forward
    substitution, x_j = (a_j + h k_j x_{j-1}) / (1 + h k_j) (the rate is linear in x,
    so an iterate slightly out of order, x_j > x_{j-1}, is solved consistently too).
    Its step hint is the largest Ta_j / T^2.

    The Reaction's q is the total heat; ``heat`` its split.  One HMX set is shipped,
    :meth:`mcguire_tarver` (LX-10, Tarver, Chidester and Nichols 1996, as LANL
    EOSlib transcribes it), with its total heat :data:`MCGUIRE_TARVER_Q`.

    Parameters
    ----------
    lnZ : tuple of float
        ln(Z_j [1/s]) per step (at least 2 steps).
    Ta : tuple of float
        Activation temperatures E_j / Rgas [K] per step (> 0).
    heat : tuple of float
        Fractions of q set free by each step [-], summing to 1.
    """

    lnZ: tuple
    Ta: tuple
    heat: tuple

    def __post_init__(self) -> None:
        from ..errors import InputError

        for name in ("lnZ", "Ta", "heat"):
            raw = getattr(self, name)
            items = raw if isinstance(raw, (tuple, list, np.ndarray)) else (raw,)
            if any(isinstance(x, (str, bytes, bool, np.bool_)) for x in np.ravel(items)):
                raise InputError(f"SequentialRate.{name} = {raw!r} must be a sequence of "
                                 "numbers, one per step (not text)")
            try:
                v = np.atleast_1d(np.asarray(raw, float))
            except (TypeError, ValueError):
                raise InputError(f"SequentialRate.{name} = {raw!r} must be a sequence of "
                                 "numbers, one per step") from None
            if v.ndim != 1 or not np.all(np.isfinite(v)):
                raise InputError(f"SequentialRate.{name} = {getattr(self, name)!r} must be "
                                 "a sequence of finite numbers, one per step")
            object.__setattr__(self, name, tuple(float(x) for x in v))
        p = len(self.lnZ)
        if not (len(self.Ta) == p and len(self.heat) == p):
            raise InputError(f"SequentialRate has {p} lnZ, {len(self.Ta)} Ta and "
                             f"{len(self.heat)} heat values; give one of each per step")
        if p < 2:
            raise InputError("SequentialRate needs at least 2 steps; a single first-order "
                             "step is ArrheniusRate(lnZ, Ta) (or the kinetics themselves)")
        if min(self.Ta) <= 0:
            raise InputError(f"SequentialRate.Ta = {self.Ta} must be > 0 [K] (E / Rgas)")
        if abs(sum(self.heat) - 1.0) > 1e-12:
            raise InputError(f"SequentialRate.heat = {self.heat} sums to "
                             f"{sum(self.heat):.15g}; the steps' fractions of the heat of "
                             "reaction must sum to 1 (scale the Reaction's q instead)")

    @classmethod
    def mcguire_tarver(cls) -> SequentialRate:
        """The McGuire-Tarver three-step decomposition of HMX, for LX-10 (94.5 % HMX,
        5.5 % Viton): Tarver, Chidester and Nichols, *Critical conditions for impact-
        and shock-induced hot spots in solid explosives*, J. Phys. Chem. 100 (1996)
        5794-5799, as transcribed in LANL EOSlib, src/Applications/
        ThreeStepReactionTime.C (in its history before commit 84f38b6):

        ====  ==============  ============  =================
        step  E [kcal/mol]    ln(Z [1/s])   Q [cal/g]
        ====  ==============  ============  =================
        1     52.7            48.7          -100 (endothermic)
        2     44.1            37.3          +300
        3     34.1            28.1          +1200
        ====  ==============  ============  =================

        Ta = E / R with EOSlib's R = 1.987e-3 kcal/(mol K) (26522, 22194, 17162 K);
        the heat fractions are Q_j / 1400 cal/g; use it with a Kinetics whose Q is
        :data:`MCGUIRE_TARVER_Q` (1400 cal/g = 5.8615 MJ/kg, EOSlib's calorie
        4.1868 J), e.g. ``KINETICS["henson"].replace(Q=MCGUIRE_TARVER_Q)`` (the law
        replaces the one-step rate; only Q is taken from the kinetics).

        Order: every step first order, as EOSlib codes it.  McGuire and Tarver's
        original scheme (7th Detonation Symposium, 1981) is usually quoted with a
        second-order third step (2 C -> D); the 1996 paper itself could not be
        reached here to check which its Table 1 uses, and :class:`SequentialRate` is a
        chain of first-order steps, so what is shipped is EOSlib's first-order form.
        Its constant-volume adiabatic explosion is checked against an independent
        integration of EOSlib's equations (tests/test_user_objects.py).
        """
        R = 1.987e-3
        E = (52.7, 44.1, 34.1)
        Q = (-100.0, 300.0, 1200.0)
        return cls(lnZ=(48.7, 37.3, 28.1), Ta=tuple(e / R for e in E),
                   heat=tuple(q / sum(Q) for q in Q))

    @property
    def n_progress(self) -> int:
        return len(self.lnZ)

    def _k(self, T):
        return np.stack([rate_constant(T, z, ta) for z, ta in zip(self.lnZ, self.Ta)],
                        axis=-1)

    def rate(self, T, lam):
        prev = np.concatenate([np.ones_like(lam[..., :1]), lam[..., :-1]], axis=-1)
        return np.stack([chain_rate(T, prev[..., j], lam[..., j], z, ta)
                         for j, (z, ta) in enumerate(zip(self.lnZ, self.Ta))], axis=-1)

    def derivative(self, T, lam):
        """(d rate / dT, shape (..., p); d rate / d lambda, shape (..., p, p))."""
        r = self.rate(T, lam)
        k = self._k(T)
        p = self.n_progress
        dl = np.zeros(lam.shape + (p,))
        idx = np.arange(p)
        dl[..., idx, idx] = -k
        dl[..., idx[1:], idx[:-1]] = k[..., 1:]
        return r * (np.asarray(self.Ta) / np.maximum(T, 1.0)[..., None] ** 2), dl

    def local_solve(self, a, h, T):
        h = np.broadcast_to(h, T.shape)
        x = np.empty_like(a)
        prev, dprev = 1.0, 0.0
        dR = np.zeros(T.shape)
        for j, (z, ta, f) in enumerate(zip(self.lnZ, self.Ta, self.heat)):
            xj, dxj = chain_step(a[..., j], prev, dprev, h, T, z, ta)
            x[..., j] = xj
            dR = dR + f * dxj
            prev, dprev = xj, dxj
        return x, dR

    def _heat_sum(self, x):
        """sum_j heat_j x_j over the last axis, summed in step order (as the compiled
        kernel sums it: a matmul may round differently, and the endothermic step's
        cancellation makes the step control feel the last bit)."""
        out = 0.0
        for j, f in enumerate(self.heat):
            out = out + x[..., j] * f
        return out

    def released(self, lam):
        return self._heat_sum(lam)

    def reacted(self, lam):
        return lam[..., -1]

    def heat_rate(self, T, lam):
        return self._heat_sum(self.rate(T, lam))

    def dlnk_dT(self, T, lam):
        return max(self.Ta) / np.maximum(T, 1.0) ** 2

    def step_ratio(self, q, dl, T_lo, lam, dlnk, dlambda):
        return chain_ratio(q, self._heat_sum(dl), np.abs(dl).max(axis=-1), max(self.Ta), T_lo,
                           dlnk, dlambda)


#: Total heat of the McGuire-Tarver three-step HMX law [J/kg]: 1400 cal/g with
#: EOSlib's calorie (4.1868 J); :meth:`SequentialRate.mcguire_tarver`.
MCGUIRE_TARVER_Q = 1400.0 * 4186.8


@dataclass(frozen=True)
class ActivationVolumeRate(RateLaw):
    """An n-th order Arrhenius law with an activation volume, a pressure-dependent law:

        k(T, P) = exp(lnZ - (Ta + P dV / Rgas) / T),    rate = k (1 - lambda)^n,

    so that ln k falls by P dV / (Rgas T) under the solid pressure P (dV > 0: pressure
    slows the reaction; dV < 0: it speeds it up).  The solvers bind the pressure with
    :meth:`at` (the hot spot's given pressure, the steady wave's solid pressure at each
    step, each piston cell's); its closed-form local solve is that of
    :class:`ArrheniusRate` with Ta + P dV / Rgas.  No HMX value of dV is shipped (none
    sourced here; Glascoe et al., J. Phys. Chem. A 113 (2009) 13548, measured the
    pressure dependence of HMX's decomposition up to 3.6 GPa).

    Parameters
    ----------
    lnZ : float
        ln(Z [1/s]).
    Ta : float
        Activation temperature at zero pressure, E / Rgas [K] (> 0).
    dV : float
        Activation volume [m3/mol].
    order : float
        Reaction order n [-].
    P : float or numpy.ndarray
        The bound solid pressure [Pa] (:meth:`at`; default 0).
    """

    lnZ: float
    Ta: float
    dV: float
    order: float = 1.0
    P: object = 0.0

    pressure_dependent = True

    def __post_init__(self) -> None:

        _check_fields(self, {"lnZ": ("1", None), "Ta": ("K", "> 0"), "dV": ("m3/mol", None),
                             "order": ("-", ">= 0")})

    def at(self, P):
        return dataclasses.replace(self, P=P)

    def activation(self) -> np.ndarray:
        """Ta + P dV / Rgas [K] at the bound pressure; it must stay positive."""
        Ta = self.Ta + np.asarray(self.P, float) * self.dV / RGAS
        if np.any(Ta <= 0.0):
            raise NumericalError(
                f"ActivationVolumeRate: Ta + P dV / Rgas = {float(np.min(Ta)):.4g} K <= 0 at "
                f"P = {float(np.max(np.abs(self.P))):.4g} Pa (dV = {self.dV:g} m3/mol): the "
                "law has no meaning there; a smaller |dV| or a bounded form is needed")
        return Ta

    def rate(self, T, lam):
        return reaction_rate(T, lam, self.lnZ, self.activation(), self.order, 0.0, 0.0)

    def derivative(self, T, lam):
        Ta = self.activation()
        r = self.rate(T, lam)
        rem = np.maximum(1.0 - lam, 0.0)
        dl = -self.order * np.where(rem > 0, rem, 1.0) ** (self.order - 1.0) * (
            rem > 0) * rate_constant(T, self.lnZ, Ta)
        return r * Ta / np.maximum(T, 1.0) ** 2, dl

    def local_solve(self, a, h, T):
        Ta = self.activation()
        k = rate_constant(T, self.lnZ, Ta)
        lam, dlam_dhk = local_reacted(a, h * k, self.order)
        return lam, dlam_dhk * h * k * Ta / np.maximum(T, 1.0) ** 2

    def dlnk_dT(self, T, lam):
        return self.activation() / np.maximum(T, 1.0) ** 2

    def step_ratio(self, q, dl, T_lo, lam, dlnk, dlambda):
        return step_ratio(q, self.activation(), dl, T_lo, dlnk, dlambda)


def law_of(kinetics) -> RateLaw | None:
    """The rate law a :class:`~femhotspot.material.kinetics.Kinetics` names
    (``kinetics.law``, :data:`~femhotspot.material.kinetics.LAWS`): None for the
    one-step Arrhenius law of its own fields (unset or ``"arrhenius"``: the solver then
    builds :class:`ArrheniusRate` from them), else the law object.  This is the registry
    behind ``kinetics.law`` in a configuration, ``--set`` and sweep axes."""
    law = getattr(kinetics, "law", None)
    if law in (None, "arrhenius") or kinetics.inert:
        return None
    if law == "activation-volume":
        return ActivationVolumeRate(lnZ=kinetics.lnZ, Ta=kinetics.T_activation,
                                    dV=kinetics.dV, order=kinetics.order)
    if law == "sequential":
        return SequentialRate(lnZ=kinetics.steps_lnZ,
                              Ta=tuple(e / RGAS for e in kinetics.steps_E),
                              heat=kinetics.steps_heat)
    if law == "mcguire-tarver":
        return SequentialRate.mcguire_tarver()
    from ..material.kinetics import LAW_BUILDERS

    if law not in LAW_BUILDERS:     # Kinetics checks the name; a registry emptied since
        raise InputError(f"kinetics.law = {law!r} is not a registered rate law in this "
                         "process (register_law it before the run, or name it in an "
                         "entry point)")
    try:
        built = LAW_BUILDERS[law](kinetics)
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 - a user's builder
        raise InputError(f"rate law {law!r}: its builder raised {type(exc).__name__}: "
                         f"{exc}") from None
    if not isinstance(built, RateLaw):
        raise InputError(f"rate law {law!r}: its builder returned {built!r}, not a "
                         "RateLaw (e.g. a femhotspot.grain.compiled.CompiledRate)")
    return built


def register_law(name: str, build, doc: str = "") -> None:
    """Name a rate law of one's own for configurations: with ``kinetics.law = name``
    (in a TOML file, ``--set`` or a sweep axis) a run uses ``build(kinetics)``, a
    :class:`RateLaw` (a :class:`~femhotspot.grain.compiled.CompiledRate` runs
    compiled), which reads its numbers from ``kinetics.law_params`` (and Z, E,
    order, ... as it likes).

    A registration lives in the process that made it: a process pool's spawned workers
    re-run the script's top level (register there, not under ``if __name__ ==
    "__main__"``); for Dask workers and the command line, name the law in an entry
    point of group ``femhotspot.rate_laws`` of an installed package instead
    (``my-law = "mypackage.laws:build"``).
    """
    from ..material.kinetics import LAW_BUILDERS, LAWS, SHIPPED_LAWS

    if not (isinstance(name, str) and name.strip()):
        raise InputError(f"register_law: name = {name!r} must be a non-empty string")
    if name in SHIPPED_LAWS:
        raise InputError(f"register_law: {name!r} is a shipped law; choose another name")
    if not callable(build):
        raise InputError(f"register_law: build = {build!r} must be a function "
                         "build(kinetics) -> RateLaw")
    LAWS[name] = doc or f"registered: {getattr(build, '__qualname__', build)!r}"
    LAW_BUILDERS[name] = build


#: The shipped laws: their own fields are checked on construction and their formulas
#: are ours, so the solver calls them directly.  Any other law runs through
#: :class:`CheckedRateLaw`.
def shipped_law(law: object) -> bool:
    return type(law) in (ArrheniusRate, SequentialRate, ActivationVolumeRate)


class CheckedRateLaw(RateLaw):
    """A user's :class:`RateLaw` with every value it returns checked where it is used.

    The implicit grain solver trusts what a law returns: a NaN or a scalar where an
    array was due, or a negative rate, made it iterate without end ("hangs") or say
    "not ignited" with a decomposition that ran backwards.  This wrapper, which
    :class:`Reaction` puts around any law that is not one of the shipped ones, checks
    each result's shape (that of lambda, or of ``released(lambda)``), that it is finite,
    and that the rate is >= 0, and turns a failure, or an exception of the law's own,
    into an InputError that names the law, the method and the temperatures it was
    called at.  Methods the law does not override take the general versions of
    :class:`RateLaw`, through the checked ``rate`` and ``derivative``.  It costs one
    ``isfinite`` per call (the numpy path; the compiled kernel runs the shipped laws and
    a CompiledRate, whose rates it checks itself and hands a bad sphere back to this
    path).
    """

    def __init__(self, law: RateLaw):
        self.law = law
        p = getattr(law, "n_progress", 1)
        if not (isinstance(p, (int, np.integer)) and not isinstance(p, bool) and p >= 1):
            raise InputError(f"rate law {law!r}: n_progress = {p!r} must be an integer >= 1")
        self.n_progress = int(p)
        self.pressure_dependent = bool(getattr(law, "pressure_dependent", False))

    def __repr__(self) -> str:
        return repr(self.law)

    def __eq__(self, other) -> bool:
        inner = other.law if isinstance(other, CheckedRateLaw) else other
        return self.law == inner

    def __hash__(self) -> int:
        return hash(self.law)

    def _own(self, name: str) -> bool:
        """Whether the wrapped law overrides RateLaw's general ``name``."""
        return getattr(type(self.law), name) is not getattr(RateLaw, name)

    def _call(self, name: str, T, *args):
        try:
            return getattr(self.law, name)(*args)
        except InputError:
            raise
        except NotImplementedError as exc:
            raise InputError(f"rate law {self.law!r} does not define {name}()"
                             + (f" ({exc})" if str(exc) else "")
                             + ": a RateLaw implements rate(T, lam) and derivative(T, lam) "
                             "(and, with several progress variables, local_solve, "
                             "released, reacted, heat_rate, dlnk_dT, step_ratio)") from None
        except Exception as exc:  # noqa: BLE001 - the law is the user's code
            hint = (f" (the law has n_progress = {self.n_progress}: lambda carries a last "
                    f"axis of {self.n_progress} per node)" if self.n_progress > 1 else "")
            raise InputError(f"rate law {self.law!r}: {name}() raised "
                             f"{type(exc).__name__}: {str(exc).strip()} {_where(T)}{hint}"
                             ) from exc

    def _check(self, name: str, value, shape, T, sign: bool = False) -> np.ndarray:
        v = np.asarray(value)
        if not np.issubdtype(v.dtype, np.number) or np.issubdtype(v.dtype, np.complexfloating):
            raise InputError(f"rate law {self.law!r}: {name}() returned {v.dtype} values; "
                             "it must return real numbers")
        if v.shape != tuple(shape):
            raise InputError(f"rate law {self.law!r}: {name}() returned shape {v.shape}, "
                             f"expected {tuple(shape)} (one value per node"
                             + (f" and progress variable, n_progress = {self.n_progress}"
                                if self.n_progress > 1 else "")
                             + "; a scalar does not do)")
        bad = ~np.isfinite(v)
        if bad.any():
            raise InputError(f"rate law {self.law!r}: {name}() returned "
                             f"{float(v[bad].flat[0])!r} {_where(T, bad)}; its values must "
                             "be finite")
        if sign and np.any(v < 0.0):
            neg = v < 0.0
            raise InputError(f"rate law {self.law!r}: {name}() returned "
                             f"{float(v[neg].flat[0]):.4g} < 0 {_where(T, neg)}; a "
                             "decomposition rate must be >= 0 (an endothermic step is a "
                             "negative heat fraction, not a negative rate)")
        return v

    def _lam_shape(self, T) -> tuple:
        T = np.asarray(T)
        return T.shape + ((self.n_progress,) if self.n_progress > 1 else ())

    def at(self, P):
        bound = self._call("at", None, P)
        if not isinstance(bound, RateLaw):
            raise InputError(f"rate law {self.law!r}: at(P) returned {bound!r}, not a "
                             "RateLaw")
        return CheckedRateLaw(bound)

    def rate(self, T, lam):
        return self._check("rate", self._call("rate", T, T, lam), np.shape(lam), T, True)

    def derivative(self, T, lam):
        out = self._call("derivative", T, T, lam)
        if not (isinstance(out, tuple) and len(out) == 2):
            raise InputError(f"rate law {self.law!r}: derivative() returned {type(out)}; "
                             "it must return a pair (d rate / dT, d rate / d lambda)")
        shape = np.shape(lam)
        dl_shape = shape + ((self.n_progress,) if self.n_progress > 1 else ())
        return (self._check("derivative (d rate / dT)", out[0], shape, T),
                self._check("derivative (d rate / d lambda)", out[1], dl_shape, T))

    def local_solve(self, a, h, T):
        if not self._own("local_solve"):
            return RateLaw.local_solve(self, a, h, T)
        out = self._call("local_solve", T, a, h, T)
        lam, d = out
        lam = self._check("local_solve (lambda)", lam, np.shape(a), T)
        return lam, self._check("local_solve (d released / dT)", d, np.shape(T), T)

    def _per_node(self, name: str, lam):
        """``released`` or ``reacted``: one value per node, (...) from lam (..., p)."""
        if not self._own(name):
            return getattr(RateLaw, name)(self, lam)
        lam = np.asarray(lam)
        shape = lam.shape[:-1] if self.n_progress > 1 else lam.shape
        return self._check(name, self._call(name, None, lam), shape, None)

    def released(self, lam):
        return self._per_node("released", lam)

    def reacted(self, lam):
        return self._per_node("reacted", lam)

    def heat_rate(self, T, lam):
        if not self._own("heat_rate"):
            return RateLaw.heat_rate(self, T, lam)
        return self._check("heat_rate", self._call("heat_rate", T, T, lam), np.shape(T), T)

    def dlnk_dT(self, T, lam):
        if not self._own("dlnk_dT"):
            return RateLaw.dlnk_dT(self, T, lam)
        v = np.broadcast_to(self._call("dlnk_dT", T, T, lam), np.shape(T))
        return self._check("dlnk_dT", v, np.shape(T), T)

    def step_ratio(self, q, dl, T_lo, lam, dlnk, dlambda):
        if not self._own("step_ratio"):
            return RateLaw.step_ratio(self, q, dl, T_lo, lam, dlnk, dlambda)
        v = self._call("step_ratio", T_lo, q, dl, T_lo, lam, dlnk, dlambda)
        return self._check("step_ratio", v, np.shape(T_lo), T_lo)


def _where(T, mask=None) -> str:
    """Where a law failed, for its message: the temperature(s) it was called at."""
    if T is None:
        return ""
    T = np.asarray(T, float)
    if mask is not None and np.shape(mask)[:T.ndim] == T.shape:
        sel = np.asarray(mask).reshape(T.shape + (-1,)).any(axis=-1)
        T = T[sel] if sel.any() else T
    if T.size == 0:
        return ""
    lo, hi = float(np.nanmin(T)), float(np.nanmax(T))
    return f"at T = {lo:.6g} K" if lo == hi else f"at T in [{lo:.6g}, {hi:.6g}] K"


def check_rate_law(law: object, inert_kinetics: bool) -> None:
    """Refuse a ``rate_law`` argument that is not a :class:`RateLaw`, or one given with
    inert kinetics (no heat of reaction to set free)."""
    from ..errors import InputError

    if not isinstance(law, RateLaw):
        raise InputError(f"rate_law = {law!r} is not a femhotspot.grain.reaction.RateLaw "
                         "(subclass it: rate(T, lam) and derivative(T, lam))")
    if inert_kinetics:
        raise InputError("rate_law needs kinetics with a heat of reaction (its Q is the "
                         "law's heat release): give e.g. kinetics='henson'")
