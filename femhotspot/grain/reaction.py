"""The reacting grain: conduction, melting and decomposition solved together, implicitly.

With the reacted mass fraction ``reacted`` (lambda below; not the liquid fraction) at
every node, the grain model of :mod:`femhotspot.grain.base` becomes

    M dtheta/dtau + K (T(theta) - Ts0) = q W dlambda/dtau,
    dlambda/dt = k(T) (1 - lambda)^n,      k(T) = Z exp(-T_a / T),

with q = Q / Cv [K], T_a = E / Rgas [K], t = tau r0^2 / alpha, and W the row sums of
M (the lumped mass: the finite-element weights, ones for the finite differences), so
that the reaction releases exactly q W @ dlambda into the energy measure: for the
finite elements, ``weights @ theta - q weights @ lambda`` is conserved to round-off by
every step, converged or not.

Each implicit stage (backward Euler, or the two TR-BDF2 stages, as for conduction)
solves for theta and lambda at once.  lambda is eliminated node by node: the stage
equation lambda - a = h k(T(theta)) (1 - lambda)^n (a the stage's base value, h its
physical time coefficient) has one root in [a, 1] (closed form for n = 0 and 1,
monotone Newton otherwise), so the nodal residual

    F(theta) = M theta + c K (T(theta) - Ts0) - q W (lambda(theta) - a) - b

is solved by a damped Newton iteration with the exact Jacobian
M + c K diag(T'(theta)) - diag(q W dlambda/dtheta), banded like the conduction matrices (one
LAPACK band solve for the whole batch of spheres).

Step control follows the runaway instead of skipping it: a step is accepted when the
reaction's own heat raised ln k by at most ``dlnk`` at every node (q dlambda T_a / T^2)
and lambda rose by at most ``dlambda``; otherwise, or when Newton fails, it is
retried with a smaller step; accepted steps grow by at most 2x.  Each sphere of a
batch has its own step sequence.

Ignition is the first time a sphere's *progress measure* reaches its threshold, located
within the step by linear interpolation of that measure.  The measure is the choice of
``Reaction.criterion`` (:data:`CRITERIA`):

* ``"local"``: the largest reacted fraction of any node (threshold 0.5).  It answers
  "did a node burn?", and calls ignited a small hot spot that burns one node and then
  quenches as conduction takes its heat away.
* ``"mass"``: the sphere's mass-averaged reacted fraction (threshold: a mass fraction,
  e.g. twice the initial hot spot's share of the sphere: the reaction has spread beyond
  the mass that was hot).  A quenched hot spot never gets there.
* ``"runaway"``: the hottest node's temperature (threshold [K], a stated level such as
  the initial peak plus half the reaction's adiabatic rise q / 2: the reaction has
  heated the hot spot beyond what conduction can remove).

``react`` takes the threshold per sphere, so that a batch of different hot spots can
each be judged against its own mass.

The rate laws themselves live in :mod:`femhotspot.grain.rates` (this module
re-exports them: ``from femhotspot.grain.reaction import SequentialRate`` still works).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from .._deprecate import renamed_argument
from .._jit import jitable, select
from ..errors import InputError, NumericalError
from .base import RadialModel, per_sphere
from .enthalpy import Enthalpy
from .rates import (
    MCGUIRE_TARVER_Q,
    ActivationVolumeRate,
    ArrheniusRate,
    CheckedRateLaw,
    RateLaw,
    SequentialRate,
    check_rate_law,
    first_order_root,
    law_of,
    local_reacted,
    rate_constant,
    reaction_rate,
    shipped_law,
    step_ratio,
)
from .stage import (
    GAMMA,
    LINE_SEARCH_HALVINGS,
    NEWTON_ITERATIONS,
    ROUNDOFF_FLOOR,
    bdf2_extrapolation,
    capped_trapezoid,
    newton_diagonal,
    reacting_trapezoid_rhs,
)

__all__ = ["Reaction", "RateLaw", "ArrheniusRate", "SequentialRate", "ActivationVolumeRate",
           "CheckedRateLaw", "MCGUIRE_TARVER_Q",
           "local_reacted", "react",
           "reaction_weights", "HMIN", "CRITERIA",
           "progress", "progress_axis", "with_rate_law", "check_rate_law", "march_threshold",
           "rate_constant",
           "reaction_rate", "first_order_root",
           "react_backend",
           "step_ratio", "step_factor", "substep", "accepted", "first_crossing",
           "crossing_time"]

#: Ignition criteria (see the module docstring) and the unit of their threshold.
CRITERIA: dict[str, str] = {"local": "-", "mass": "-", "runaway": "K"}

#: Smallest sub-step, as a fraction of the step asked for [-].
HMIN = 1e-10


# The per-node formulas below are written once: numpy calls them on arrays, the compiled
# reacting march (grain/_kernel.py) on floats.


@jitable
def step_factor(ratio, ok, failed):
    """The next step over this one: grow an accepted step by up to 2x (0.9 / ratio),
    shrink a rejected one to 0.1-0.7x, or to 0.25x after a failed solve or a
    non-finite ratio (per sphere; arrays or floats)."""
    grow = np.where(ratio > 0, 0.9 / np.maximum(ratio, 1e-300), 2.0)
    bad = np.logical_or(failed, np.logical_not(np.isfinite(ratio)))
    return np.where(ok, np.clip(grow, 0.2, 2.0),
                    np.where(bad, 0.25, np.clip(grow, 0.1, 0.7)))


@jitable
def substep(h, total, done):
    """(the sub-step to take [tau], forced): the one asked for within what is left of
    the step; at or below the floor HMIN of the step it is forced (taken with backward
    Euler and accepted whatever the step criteria say, as long as it converges)."""
    hh = np.minimum(h, total - done)
    hmin = HMIN * total
    forced = hh <= hmin
    return select(forced, np.minimum(hmin, total - done), hh), forced


@jitable
def accepted(failed, ratio, forced, finite):
    """A sub-step is kept: its stages converged to finite fields, and its step-control
    ratio is finite and at most 1 (or the step was forced)."""
    return np.logical_and(np.logical_and(np.logical_not(failed), np.isfinite(ratio)),
                          np.logical_and(np.logical_or(ratio <= 1.0, forced), finite))


@jitable
def first_crossing(cross, m0, m1, thr):
    """The progress measure crosses its threshold in this sub-step, for the first time."""
    return np.logical_and(np.isnan(cross), np.logical_and(m0 < thr, m1 >= thr))


@jitable
def crossing_time(m0, m1, thr, done, hh, total):
    """When it crossed, as a fraction of the whole step: linear in the measure between
    the sub-step's ends."""
    return (done + (thr - m0) / (m1 - m0) * hh) / total


@dataclass(frozen=True)
class Reaction:
    """The kinetics in the grain model's units.

    Attributes
    ----------
    q : float
        Heat of reaction in kelvin units, Q / Cv [K].
    lnZ : float
        ln(Z [1/s]).
    Ta : float
        Activation temperature E / Rgas [K].
    order : float
        Reaction order n [-].
    m, seed : float
        Autocatalytic factor (reacted + seed)^m [-] (m = 0: none).
    dlnk, dlambda : float
        Step control (see the module docstring) [-].
    threshold : float
        Ignition threshold of ``criterion``: a node's reacted fraction ("local") [-],
        the sphere's reacted mass fraction ("mass") [-], or the hottest node's
        temperature ("runaway") [K].
    criterion : {"local", "mass", "runaway"}
        Ignition criterion (module docstring); default "local", reacted >= 0.5 at a node.
    law : RateLaw, optional
        A rate law replacing the Arrhenius law of lnZ, Ta, order, m and seed (which
        then only label the law); None: :class:`ArrheniusRate` of those fields.  A law
        of several progress variables (``law.n_progress`` > 1) splits q among its
        steps (:meth:`RateLaw.released`).
    """

    q: float
    lnZ: float
    Ta: float
    order: float
    dlnk: float = 0.05
    dlambda: float = 0.02
    threshold: float = 0.5
    m: float = 0.0
    seed: float = 0.0
    criterion: str = "local"
    law: RateLaw | None = None

    @functools.cached_property
    def rate_law(self) -> RateLaw:
        """The law the solver uses (``law``, or the Arrhenius law of the fields), made
        once: a grain step asks for it several times, and building it checks its
        fields (~30 us)."""
        if self.law is not None:
            return self.law
        return ArrheniusRate(self.lnZ, self.Ta, self.order, self.m, self.seed)

    def __post_init__(self) -> None:

        if self.law is not None:
            if not isinstance(self.law, RateLaw):
                raise InputError(f"Reaction(law={self.law!r}): law must be a "
                                 "femhotspot.grain.reaction.RateLaw (or None for the "
                                 "Arrhenius law of lnZ, Ta, order)")
            if not (shipped_law(self.law) or isinstance(self.law, CheckedRateLaw)):
                object.__setattr__(self, "law", CheckedRateLaw(self.law))
        if self.criterion not in CRITERIA:
            raise InputError(f"ignition criterion = {self.criterion!r} is not one of "
                             f"{', '.join(map(repr, CRITERIA))}")
        ok = self.threshold > 0 and (self.criterion == "runaway" or self.threshold <= 1)
        if not (np.isfinite(self.threshold) and ok):
            rng = "> 0 [K]" if self.criterion == "runaway" else "in (0, 1] [-]"
            raise InputError(f"the ignition threshold of criterion {self.criterion!r} is "
                             f"{self.threshold!r}; it must be {rng}")

    @classmethod
    def from_kinetics(cls, kinetics, Cv: float, dlnk: float = 0.05,
                      dlambda: float = 0.02, criterion: str = "local",
                      threshold: float = 0.5) -> Reaction:
        """From a :class:`femhotspot.material.kinetics.Kinetics` and the specific heat
        [J/(kg K)]; the law is the one the kinetics names (``kinetics.law``,
        :func:`~femhotspot.grain.rates.law_of`)."""
        return cls(q=kinetics.Q / Cv, lnZ=kinetics.lnZ, Ta=kinetics.T_activation,
                   order=float(kinetics.order), dlnk=dlnk, dlambda=dlambda,
                   threshold=float(threshold), criterion=criterion,
                   m=float(getattr(kinetics, "m", 0.0)),
                   seed=float(getattr(kinetics, "seed", 0.0)), law=law_of(kinetics))

    def rate_constant(self, T: np.ndarray) -> np.ndarray:
        """k(T) [1/s]; temperatures below 1 K are treated as 1 K (Newton iterates)."""
        return rate_constant(T, self.lnZ, self.Ta)

    def rate(self, T: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """d(reacted)/dt [1/s] (zero once a node has fully reacted, whatever the order)."""
        return self.rate_law.rate(T, lam)


def progress_axis(rx: Reaction | None) -> tuple[int, ...]:
    """The trailing shape of the reacted field per node: () for no reaction or a law of
    one progress variable, (p,) for a law of p."""
    if rx is None:
        return ()
    p = rx.rate_law.n_progress
    return (p,) if p > 1 else ()


def with_rate_law(rx: Reaction | None, law: object, inert_kinetics: bool = False) -> Reaction:
    """``rx`` with ``law`` as its rate law (the ``rate_law`` argument of the solvers),
    after checking that it is a :class:`RateLaw` and that there is a heat of reaction
    for it to set free (``rx`` None or ``inert_kinetics``: the kinetics are inert)."""
    check_rate_law(law, inert_kinetics or rx is None)
    return dataclasses.replace(rx, law=law)


@renamed_argument("u", "theta")
def progress(model: RadialModel, law: Enthalpy, rx: Reaction, theta: np.ndarray,
             lam: np.ndarray) -> np.ndarray:
    """The ignition criterion's measure per sphere, for (nb, n) fields (module docstring)."""
    if rx.criterion == "local":
        return rx.rate_law.reacted(lam).max(axis=1)
    if rx.criterion == "mass":
        return np.atleast_1d(model.average(rx.rate_law.reacted(lam)))
    return law.temperature(theta).max(axis=1)


def march_threshold(criterion: str, threshold: float | None) -> float:
    """The threshold of an ignition criterion in the marching solvers (wave, piston).

    There a hot spot has no initial temperature or mass to measure from (plastic work
    builds it), so: "local" 0.5 [-]; "mass" 0.5 of the localization sphere [-] (half the
    grain's own mass has reacted); "runaway" has no default (a temperature [K] that
    plastic work alone does not reach, e.g. the inert run's T_peak + Q / (2 Cv), must be
    given).  ``threshold`` None or 0 means the default.
    """

    if criterion not in CRITERIA:
        raise InputError(f"hotspot.ignition = {criterion!r} is not an ignition criterion; "
                         f"use one of {', '.join(map(repr, CRITERIA))}")
    if threshold:
        return float(threshold)
    if criterion == "runaway":
        raise InputError("hotspot.ignition = 'runaway' needs hotspot.ignition_threshold "
                         "[K], a temperature that plastic work alone does not reach (e.g. "
                         "the inert run's T_peak + Q / (2 Cv)); there is no default")
    return 0.5


def _lead_node(rx: Reaction, law: Enthalpy, theta: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """The node that leads the ignition: most reacted, or hottest for "runaway"."""
    if rx.criterion == "runaway":
        return np.argmax(law.temperature(theta), axis=1)
    return np.argmax(rx.rate_law.reacted(lam), axis=1)


def reaction_weights(model: RadialModel) -> np.ndarray:
    """W: the lumped mass (row sums of M), zero at a held node (see ``held_outer``)."""
    w = model.held_weights
    if w is None:
        w = model.M.matvec(np.ones(model.s.size))
    return w


def _bound(rate_law: RateLaw, P: np.ndarray | None, rows=slice(None)) -> RateLaw:
    """The rate law at the pressures of the batch rows ``rows`` (itself when P is None)."""
    return rate_law if P is None else rate_law.at(P[rows][:, None])


def _stage(model: RadialModel, c: np.ndarray, h: np.ndarray, b: np.ndarray, a: np.ndarray,
           theta0: np.ndarray, law: Enthalpy, rx: Reaction, W: np.ndarray, tol: float,
           P: np.ndarray | None = None):
    """Solve the reacting stage for a batch; returns (theta, lambda, iterations, failed).

    ``iterations`` is summed over the spheres (each sphere's own Newton iterations, as
    the compiled march counts them); ``P``: the solid pressure per sphere [Pa] for a
    pressure-dependent law, else None.
    """
    Ts0 = law.Ts0
    rate_law = rx.rate_law

    def evaluate(theta, rows):
        """Residual and the pieces of its Jacobian for the batch rows ``rows``."""
        ar, br, cr, hr = a[rows], b[rows], c[rows, None], h[rows, None]
        Tr = law.excess(theta)
        T = Ts0 + Tr
        lam, jac = _bound(rate_law, P, rows).local_solve(ar, hr, T)
        dR = rate_law.released(lam) - rate_law.released(ar)
        F, rn, scale = model.stage_residual(cr, br, theta, Tr, rx.q * W * dR)
        return [F, rn, scale, lam, jac]

    nb = theta0.shape[0]
    theta = theta0.copy()
    F, rn, sc, lam, jac = evaluate(theta, np.arange(nb))
    done = rn <= tol * sc
    failed = np.zeros(nb, bool)
    iters = 0
    for _ in range(NEWTON_ITERATIONS):
        act = np.nonzero(~done & ~failed)[0]
        if act.size == 0:
            break
        iters += act.size
        slope = law.slope(theta[act])
        extra = newton_diagonal(rx.q * W, jac[act], slope)
        delta = model.banded_solve(c[act], None if slope.all() else slope, -F[act], extra)
        ua = theta[act]
        step = np.ones(act.size)
        taken = np.zeros(act.size, bool)
        for _ls in range(LINE_SEARCH_HALVINGS):
            trial = ua + step[:, None] * delta
            Ft, rt, st, lt, jt = evaluate(trial, act)
            take = ~taken & (rt < rn[act])
            if take.any():
                i = act[take]
                theta[i], F[i], rn[i], sc[i], lam[i], jac[i] = (
                    trial[take], Ft[take], rt[take], st[take], lt[take], jt[take])
                taken |= take
            if taken.all():
                break
            step = np.where(taken, step, 0.5 * step)
        conv = rn[act] <= tol * sc[act]
        done[act[conv]] = True
        stuck = ~taken & ~conv
        # no descent along the Newton direction: the round-off floor if the residual is
        # already tiny, a failure (the step is retried smaller) otherwise
        floor = rn[act] <= ROUNDOFF_FLOOR * tol * sc[act]
        done[act[stuck & floor]] = True
        failed[act[stuck & ~floor]] = True
    return theta, lam, iters, failed | ~done


def _per_row(x, lam):
    """A per-sphere array shaped to multiply lam, (nb, n) or (nb, n, p)."""
    return x.reshape((-1,) + (1,) * (lam.ndim - 1))


def _one_step(model, theta, lam, h, tpt, law, rx, W, scheme, tol, euler=None, P=None):
    """One reacting step of size h [tau] for a batch: (theta, lambda, iterations, failed).

    ``euler`` (bool per sphere) forces backward Euler for those spheres (they take no
    TR-BDF2 stage); ``P`` the solid pressure per sphere for a pressure-dependent law
    (else None).
    """
    nb = theta.shape[0]
    be = np.full(nb, scheme == "euler") if euler is None else euler | (scheme == "euler")
    Mu = model.M.matvec(theta)
    un, ln = theta.copy(), lam.copy()
    failed = np.zeros(nb, bool)
    iters = 0
    tr = np.nonzero(~be)[0]
    if tr.size:
        ut, lt, iters, ft, bt = _trbdf2(model, theta[tr], lam[tr], Mu[tr], h[tr], tpt[tr],
                                        law, rx, W, tol, None if P is None else P[tr])
        un[tr], ln[tr], failed[tr] = ut, lt, ft
        be[tr] = bt
    if be.any():
        i = np.nonzero(be)[0]
        ub, lb, n3, f3 = _stage(model, h[i], h[i] * tpt[i], Mu[i], lam[i], theta[i], law, rx, W,
                                tol, None if P is None else P[i])
        un[i], ln[i], failed[i] = ub, lb, f3
        iters += n3
    return un, ln, iters, failed


def _trbdf2(model, theta, lam, Mu, h, tpt, law, rx, W, tol, P):
    """The two TR-BDF2 stages for a batch: (theta, lambda, iterations, failed, and the
    spheres that must take a backward-Euler step instead)."""
    rl = rx.rate_law
    c = 0.5 * GAMMA * h
    cp = c * tpt
    T0 = law.temperature(theta)
    r0 = _bound(rl, P).rate(T0, lam)
    # The explicit half of the trapezoid may not take a node past complete reaction;
    # capping it there keeps the stage conservative (b1 uses the capped value).
    a1 = capped_trapezoid(lam, _per_row(cp, lam), r0)
    b1 = reacting_trapezoid_rhs(Mu, c[:, None], model.K.matvec(law.excess(theta)), rx.q * W,
                                rl.released(a1), rl.released(lam))
    ug, lg, n1, f1 = _stage(model, c, cp, b1, a1, theta, law, rx, W, tol, P)
    a2 = bdf2_extrapolation(lg, lam)
    # BDF2 extrapolates lambda; past 1 (a node completing within the step) it would not
    # conserve energy if capped, so such spheres take a backward-Euler step instead
    # (first order only where the reaction completes).
    be = np.any(a2 > 1.0, axis=tuple(range(1, a2.ndim)))
    a2 = np.minimum(a2, 1.0)
    b2 = bdf2_extrapolation(model.M.matvec(ug), Mu)
    un, ln, n2, f2 = _stage(model, c, cp, b2, a2, ug, law, rx, W, tol, P)
    return un, ln, n1 + n2, f1 | f2, be


@dataclass
class ReactInfo:
    """What :func:`react` did: sub-steps, Newton iterations, rejected steps, and the
    first crossing of the threshold (fraction of the step, node index; nan/-1 if none).

    The counts are summed over the spheres of the batch, each sphere's own (the same
    on both backends): ``substeps`` accepted, ``iterations`` Newton iterations of
    every stage, ``rejected`` steps retried smaller, ``forced`` steps accepted at the
    smallest sub-step, ``burnt`` nodes burnt out in place there.
    """

    substeps: int
    iterations: int
    rejected: int
    forced: int
    burnt: int
    cross: np.ndarray
    cross_node: np.ndarray
    h_last: np.ndarray
    done: np.ndarray


@renamed_argument("u", "theta")
def react(model: RadialModel, theta: np.ndarray, lam: np.ndarray, dtau, t_per_tau,
          law: Enthalpy, rx: Reaction, scheme: str = "trbdf2", tol: float = 1e-12,
          where: str = "", h0=None, stop: bool = False, threshold=None,
          backend: str = "auto",
          pressure=None) -> tuple[np.ndarray, np.ndarray, ReactInfo]:
    """Advance conduction, melting and reaction over ``dtau`` with step control.

    Parameters
    ----------
    model : RadialModel
    theta, lam : numpy.ndarray
        Enthalpy [K], (n,) or (nb, n), and reacted fraction [-] of the same shape, or
        for a law of p > 1 progress variables (``rx.rate_law.n_progress``) its
        progress, of shape (n, p) or (nb, n, p).
    dtau : float or array
        Diffusion time to advance [-], per sphere.
    t_per_tau : float or array
        Physical time per unit of tau, r0^2 / alpha [s], per sphere.
    law : Enthalpy
    rx : Reaction
    scheme : {"trbdf2", "euler"}
    tol : float
        Relative residual of each stage.
    where : str
        Location text for error messages.
    h0 : float or array, optional
        First sub-step to try [-] (default: the whole step).
    stop : bool
        Stop each sphere as soon as it has crossed the threshold (``info.done`` then
        tells how far each got, as a fraction of ``dtau``).
    threshold : float or array, optional
        Ignition threshold per sphere, in the unit of ``rx.criterion`` (default
        ``rx.threshold``).
    backend : {"auto", "numba", "numpy"}
        "auto": the compiled march of :func:`femhotspot.grain._kernel.react_batch` when
        numba is installed and the case fits it (a banded model, bandwidth <= 2, and a
        constant Cv), the numpy loop below otherwise.  The two take the same steps with
        the same formulas (the jitable ones of this module) and agree to round-off
        (tests/test_grain_kernel.py); a sphere the kernel cannot finish (a node that
        must burn out in place at the smallest sub-step, a singular stage) is redone
        by the numpy loop from its starting state.
    pressure : float or array, optional
        The solid pressure [Pa] per sphere, held over the step; needed by a rate law
        with ``pressure_dependent`` (bound with :meth:`RateLaw.at`), ignored otherwise.

    Returns
    -------
    theta, lam : numpy.ndarray
    info : ReactInfo
        ``cross`` is the time since the start of the step at which the sphere's
        progress measure (:func:`progress`) first reached its threshold, as a fraction
        of ``dtau`` (NaN if it did not, or if it was past it already at the start: a
        crossing is counted once); ``cross_node`` the node that led.
    """
    single = theta.ndim == 1
    theta = np.atleast_2d(theta).copy()
    lam = np.asarray(lam, float)
    lam = (lam[None] if single else lam).copy()
    p = rx.rate_law.n_progress
    want = theta.shape + ((p,) if p > 1 else ())
    if lam.shape != want:
        from ..errors import InputError

        extra = f", plus one of length {p}" if p > 1 else ""
        raise InputError(f"react: lam has shape {lam.shape[1:] if single else lam.shape}; "
                         f"the rate law {type(rx.rate_law).__name__} has {p} progress "
                         f"variable(s), so it must be "
                         f"{want[1:] if single else want} (the enthalpy's shape{extra})")
    nb = theta.shape[0]
    total = per_sphere(dtau, nb).astype(float)
    tpt = per_sphere(t_per_tau, nb).astype(float)
    h = total.copy() if h0 is None else np.minimum(per_sphere(h0, nb), total)
    h = np.where(h > 0, h, total)
    thr = per_sphere(rx.threshold if threshold is None else threshold, nb).astype(float)
    P = None
    if rx.rate_law.pressure_dependent:
        if pressure is None:
            from ..errors import InputError

            raise InputError(f"the rate law {type(rx.rate_law).__name__} depends on the "
                             "pressure: give react(..., pressure=P [Pa]) (per sphere)")
        P = per_sphere(pressure, nb).astype(float)
    kern = _react_kernel(model, law, scheme, backend, rx.law)
    if kern is None:
        theta, lam, info = _react_numpy(model, theta, lam, total, tpt, h, thr, law, rx, scheme, tol,
                                        where, stop, P)
    else:
        theta, lam, info = _react_compiled(kern, model, theta, lam, total, tpt, h, thr, law, rx,
                                           scheme, tol, where, stop, P)
    if single:
        return theta[0], lam[0], info
    return theta, lam, info


_CRIT = {"local": 0, "mass": 1, "runaway": 2}


def react_backend(model: RadialModel, law: Enthalpy, scheme: str = "trbdf2",
                  backend: str = "auto", rate_law: RateLaw | None = None) -> str:
    """Which path :func:`react` takes for this model, enthalpy law and rate law:
    "numba" or "numpy".

    The kernel runs every shipped law (:class:`ArrheniusRate`,
    :class:`ActivationVolumeRate`, :class:`SequentialRate`) and a law of one's own
    written as compiled functions (:class:`~femhotspot.grain.compiled.CompiledRate`);
    a :class:`RateLaw` subclass of one's own runs the numpy path.  ``backend``
    "numba" for a case the kernel does not cover (a model of bandwidth > 2, a Cv(T),
    melting points per sphere, a RateLaw subclass) raises an InputError naming it.
    """
    from .._jit import use_numba

    fits = (model.M.bw == model.K.bw <= 2 and law.heat_capacity is None
            and np.ndim(law.theta_melt) == 0 and scheme in ("trbdf2", "euler")
            and (rate_law is None or _kernel_law(rate_law) is not None))
    return "numba" if use_numba(
        backend, fits, "runs the reacting grain of a banded model (bandwidth <= 2) with a "
        "constant heat capacity, one melting point and a shipped rate law or a "
        "CompiledRate (a RateLaw subclass runs the numpy path)",
        what="the grain backend") else "numpy"


def _kernel_law(rate_law: RateLaw):
    """The law the compiled kernel runs for ``rate_law`` (a checked CompiledRate's own
    law), or None for a law it does not cover."""
    from .compiled import CompiledRate

    inner = rate_law.law if isinstance(rate_law, CheckedRateLaw) else rate_law
    if type(inner) in (ArrheniusRate, ActivationVolumeRate, SequentialRate, CompiledRate):
        return inner
    return None


def _law_arguments(kern, rl: RateLaw, nb: int, P):
    """(kind, LP, prm, f3) of a law for :func:`~._react_kernel.react_batch`."""
    from .compiled import CompiledRate, placeholder

    f3 = placeholder()
    LP = np.zeros((nb, 5))
    prm = np.zeros(0)
    if type(rl) is SequentialRate:
        kind = kern.SEQUENTIAL
        prm = np.array(rl.lnZ + rl.Ta + rl.heat, float)
    elif type(rl) is CompiledRate:
        kind = kern.USER
        f3 = rl.c_function()
        prm = np.ascontiguousarray(rl.params, float)
    elif type(rl) is ActivationVolumeRate:
        kind = kern.ARRHENIUS
        LP[:] = rl.lnZ, 0.0, rl.order, 0.0, 0.0
        LP[:, 1] = rl.at(P).activation()     # each sphere's Ta + P dV / Rgas, checked
    else:
        kind = kern.ARRHENIUS
        LP[:] = rl.lnZ, rl.Ta, float(rl.order), float(rl.m), float(rl.seed)
    return kind, LP, prm, f3


def _react_kernel(model: RadialModel, law: Enthalpy, scheme: str, backend: str,
                  rate_law: RateLaw | None = None):
    """The compiled reacting march module, or None where numpy runs."""
    if react_backend(model, law, scheme, backend, rate_law) == "numpy":
        return None
    from . import _react_kernel

    return _react_kernel


def _react_compiled(kern, model, theta, lam, total, tpt, h, thr, law, rx, scheme, tol, where,
                    stop, P=None):
    """:func:`react` through the compiled kernel; numpy redoes the spheres it returns."""
    nb = theta.shape[0]
    code = np.zeros(nb, np.int64)
    counts = np.zeros((nb, 4), np.int64)
    cross = np.full(nb, np.nan)
    node = np.full(nb, -1, np.int64)
    done = np.zeros(nb)
    h = h.copy()
    kind, LP, prm, f3 = _law_arguments(kern, _kernel_law(rx.rate_law), nb, P)
    # the kernel's progress is (nb, n, p) whatever the law: a view for one variable
    LAM = lam if lam.ndim == 3 else lam[..., None]
    kern.react_batch(model.M.ab, model.K.ab, model.M._absab, model.K._absab,
                     reaction_weights(model), model.weights, theta, LAM, total, tpt, h, thr,
                     scheme == "trbdf2", law.melting, law.Ts0, float(law.theta_melt),
                     law.latent, rx.q, kind, LP, prm, f3, rx.dlnk, rx.dlambda,
                     _CRIT[rx.criterion], tol, stop, code, counts, cross, node, done)
    subs, iters, rej, nforced = (int(x) for x in counts.sum(axis=0))
    nburnt = 0
    redo = np.nonzero(code != kern.OK)[0]
    if redo.size:
        ur, lr, ir = _react_numpy(model, theta[redo], lam[redo], total[redo], tpt[redo],
                                  h[redo], thr[redo], law, rx, scheme, tol, where, stop,
                                  None if P is None else P[redo])
        theta[redo], lam[redo] = ur, lr
        cross[redo], node[redo], done[redo] = ir.cross, ir.cross_node, ir.done
        h[redo] = ir.h_last
        subs, iters, rej = subs + ir.substeps, iters + ir.iterations, rej + ir.rejected
        nforced, nburnt = nforced + ir.forced, ir.burnt
    return theta, lam, ReactInfo(substeps=subs, iterations=iters, rejected=rej, forced=nforced,
                                 burnt=nburnt, cross=cross, cross_node=node,
                                 h_last=np.maximum(h, HMIN * total), done=done)


def _react_numpy(model, theta, lam, total, tpt, h, thr, law, rx, scheme, tol, where, stop,
                 P=None):
    """The numpy loop of :func:`react` on (nb, n) fields (``theta``, ``lam`` updated in
    place); ``h`` the first sub-step per sphere, ``P`` the solid pressure per sphere
    for a pressure-dependent law (else None)."""
    nb = theta.shape[0]
    W = reaction_weights(model)
    h = h.copy()
    done = np.zeros(nb)
    cross = np.full(nb, np.nan)
    node = np.full(nb, -1)
    subs = iters = rej = nforced = nburnt = 0
    eps = 1e-13
    while True:
        going = done < total * (1.0 - eps)
        if stop:
            going &= ~np.isfinite(cross)
        act = np.nonzero(going)[0]
        if act.size == 0:
            break
        # Past runaway the chemistry can outrun any resolvable time step (k grows like
        # exp(T_a dT / T^2)): steps at the floor hmin are taken with backward Euler and
        # accepted whatever the step criteria say, as long as they converge.
        hh, forced = substep(h[act], total[act], done[act])
        hmin = HMIN * total[act]
        Pa = None if P is None else P[act]
        un, ln, it, failed = _one_step(model, theta[act], lam[act], hh, tpt[act], law, rx, W,
                                       scheme, tol, forced, Pa)
        if np.any(forced & failed):
            # Newton cannot follow the runaway even at hmin: nodes that explode faster
            # than that burn out in place, adiabatically
            # and conservatively (theta += q (1 - lambda) at the node), and the step is
            # retried; without such nodes the failure is reported.
            bad = act[forced & failed]
            T = law.temperature(theta[bad])
            # the node's adiabatic explosion time T^2 / (T_a q rate) is below ~3 hmin:
            # there backward Euler has no root any more (its node equation loses its
            # solution when h rate q T_a / T^2 exceeds 1/e)
            tiny = hmin[forced & failed][:, None] * tpt[bad][:, None]
            rl = _bound(rx.rate_law, P, bad)
            burn = (tiny * rl.heat_rate(T, lam[bad]) * rx.q
                    * rl.dlnk_dT(T, lam[bad]) >= 0.3) & \
                (rl.released(lam[bad]) < 1.0) & (W > 0.0)
            if not burn.any(axis=1).all():
                raise NumericalError(
                    f"the reacting grain step failed{where} at the smallest sub-step "
                    f"({HMIN:g} of the step) for sphere(s) {bad.tolist()[:5]}; the "
                    "reaction runs away faster than it can be followed (lower the "
                    "activation energy or the heat of reaction, or refine the outer "
                    "steps)")
            ub, lb = theta[bad], lam[bad]
            ub = np.where(burn, ub + rx.q * (1.0 - rl.released(lb)), ub)
            lb = np.where(burn if lb.ndim == 2 else burn[..., None], 1.0, lb)
            theta[bad], lam[bad] = ub, lb
            nburnt += int(burn.sum())
            failed = failed & ~forced
            m1 = progress(model, law, rx, ub, lb)
            first = np.isnan(cross[bad]) & (m1 >= thr[bad])
            cross[bad[first]] = done[bad[first]] / total[bad[first]]
            node[bad[first]] = _lead_node(rx, law, ub[first], lb[first])
            continue
        iters += it
        T0 = law.temperature(theta[act])
        T1 = law.temperature(un)
        dl = ln - lam[act]
        ratio = _bound(rx.rate_law, Pa).step_ratio(rx.q, dl, np.minimum(T0, T1), lam[act],
                                                   rx.dlnk, rx.dlambda).max(axis=1)
        ok = accepted(failed, ratio, forced, np.all(np.isfinite(un), axis=1))
        nforced += int((forced & ok).sum())
        acc = act[ok]
        if acc.size:
            m0 = progress(model, law, rx, theta[acc], lam[acc])
            m1 = progress(model, law, rx, un[ok], ln[ok])
            ta = thr[acc]
            newly = first_crossing(cross[acc], m0, m1, ta)
            if newly.any():
                i = acc[newly]
                cross[i] = crossing_time(m0[newly], m1[newly], ta[newly], done[i],
                                         hh[ok][newly], total[i])
                node[i] = _lead_node(rx, law, un[ok][newly], ln[ok][newly])
            theta[acc] = un[ok]
            lam[acc] = ln[ok]
            done[acc] += hh[ok]
            subs += acc.size
        factor = step_factor(ratio, ok, failed)
        rej += int((~ok).sum())
        h[act] = hh * factor
    info = ReactInfo(substeps=subs, iterations=iters, rejected=rej, forced=nforced, burnt=nburnt,
                     cross=cross, cross_node=node, h_last=np.maximum(h, HMIN * total),
                     done=done / total)
    return theta, lam, info

