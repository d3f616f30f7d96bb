"""The grain's implicit conduction step, written once for numpy and the compiled march.

A step of M dtheta/dtau + K T(theta) = 0 (backward Euler, or TR-BDF2 with both stages
at the coefficient c = gamma dtau / 2) solves stages M theta + c K T(theta) = b.  T is
piecewise linear in theta (solid, melting plateau, liquid, and the segments of a
tabulated Cv(T)), so the stage is solved by a semismooth Newton iteration on the pieces:
from a guess, (M + c K diag(d)) theta = b - c K off is the exact solution when no node
changes piece; otherwise the step is backtracked until the residual drops, and a stage
that stalls falls back to the Chernoff relaxation (globally convergent; Elliott 1987,
Nochetto and Verdi 1988), with mu >= max T' (1 for a constant Cv):
(M + c mu K) e_new = mu (b - M theta) + M e(theta), theta += (e_new - e) / mu, e = T - Ts0.

The control flow (:func:`step`, :func:`stage`, :func:`relax`) is batched over spheres
with active sets and written in the subset of numpy that numba compiles, so it runs in
two ways:

* from Python, on the model and the law themselves (:class:`~.base.RadialModel`,
  :class:`~.enthalpy.Enthalpy`): the primitives below call their methods, LAPACK's
  band solvers on all spheres at once.  This is the readable reference and the no-numba
  path, and it alone knows the tabulated heat capacities;
* inlined into the compiled march (:func:`femhotspot.grain._kernel.march_inert`), on
  tuples: ``ops = (Mab, Kab, |Mab|, |Kab|)`` in LAPACK band storage and
  ``law = (melting, Ts0, um, lat)`` of the constant-Cv melting law
  (:func:`~.enthalpy.melt_piece` and its kin); the primitives' compiled forms
  (numba overloads) loop over the rows with the band algorithms of :mod:`._band`,
  the LAPACK routines restated.

So a change to the iteration is made here, once; the two ways agree to round-off (the
residual norms are summed in another order; they decide convergence, never a value).
The compiled form is batched too, and a single sphere pays for it: a stage of a
101-node sphere costs ~1.2x what the per-node loop it replaces did (3.4 against 2.8 us),
of an 11-node one ~1.9x (1.8 against 0.9 us), in small-array allocations; a coupled
wave's grain march takes 15-16 ms against 12-14, the wave ~15 % longer
(benchmarks/bench_wave.py).  The reacting stage in the same form cost 1.5-2x on its
benchmarks (benchmarks/bench_rate_laws.py), so only its formulas are here (the
residual, its scale, the Newton diagonal, the trapezoid and TR-BDF2's extrapolation,
below), called by both of its forms (:mod:`.reaction`, :mod:`._react_kernel`); its
control flow is written twice: see docs/architecture.md.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import HAVE_NUMBA, jitable

__all__ = ["GAMMA", "step", "stage", "relax", "bdf2_extrapolation", "capped_trapezoid",
           "reacting_trapezoid_rhs", "residual_terms", "scale_terms", "newton_diagonal",
           "NEWTON_ITERATIONS", "LINE_SEARCH_HALVINGS", "ROUNDOFF_FLOOR"]

GAMMA = 2.0 - math.sqrt(2.0)  # TR-BDF2 stage fraction: both stages share c = GAMMA dt / 2

#: The reacting stage's Newton iterations, its line search's halvings, and the factor
#: of the tolerance below which a residual without descent is the round-off floor.
NEWTON_ITERATIONS, LINE_SEARCH_HALVINGS, ROUNDOFF_FLOOR = 40, 12, 10.0


# ------------------------------------------------------------ the step's formulas
# Written once, per node: numpy calls them on arrays (a per-sphere c as (nb, 1)), the
# compiled kernels on floats.  The reacting stage's control flow is written twice
# (grain/reaction.py batched, grain/_react_kernel.py per sphere; docs/architecture.md
# says why), its formulas here once.

@jitable
def bdf2_extrapolation(x_stage, x0):
    """TR-BDF2's second stage: (x_gamma - (1 - gamma)^2 x_0) / (gamma (2 - gamma)), the
    right-hand side from M theta and the extrapolated progress alike."""
    return (x_stage - (1.0 - GAMMA) ** 2 * x0) / (GAMMA * (2.0 - GAMMA))


@jitable
def capped_trapezoid(lam, cp, rate):
    """The explicit half of the trapezoid, lambda + c' rate, capped at complete
    reaction (the stage stays conservative: b1 uses the capped value)."""
    return np.minimum(lam + cp * rate, 1.0)


@jitable
def reacting_trapezoid_rhs(Mu, c, KE, qW, R_start, R_now):
    """b1 = M theta - c K (T - Ts0) + q W (R(a1) - R(lambda)) [K]."""
    return Mu - c * KE + qW * (R_start - R_now)


@jitable
def residual_terms(Mu, c, KT, source, b):
    """The stage residual M theta + c K T - source - b (source 0 when inert)."""
    return Mu + c * KT - source - b


@jitable
def scale_terms(aMu, c, aKT, source, b):
    """Its round-off bound |M| |theta| + c |K| |T| + |source| + |b|."""
    return aMu + c * aKT + np.abs(source) + np.abs(b)


@jitable
def newton_diagonal(qW, jac, slope):
    """The reaction's diagonal of the stage Jacobian, -q W (dR/dT) T'(theta)."""
    return -qW * jac * slope


# ---------------------------------------------------------------- the primitives
# From Python: ``ops`` is a RadialModel and ``law`` an Enthalpy.  Compiled: the tuples
# of the module docstring, through the overloads at the end of the module.

def is_linear(law) -> bool:
    """T(theta) is linear: one banded solve per stage."""
    return law.linear


def temperature_excess(law, theta):
    """T(theta) - Ts0 [K], formed through T as the residual has always formed it."""
    return law.temperature(theta) - law.Ts0


def piece(law, theta):
    """The linear piece of T(theta) per node (int8)."""
    return law.piece(theta)


def linearization(law, pieces):
    """(d, off) with T(theta) - Ts0 = d theta + off on the given pieces."""
    return law.linearization(pieces)


def slope_max(law) -> float:
    """max T' [-], the Chernoff relaxation's mu."""
    return law.slope_max


def band_solve(ops, c, d, rhs):
    """(x, ok): x = (M + c_i K diag(d_i))^-1 rhs_i for every sphere i; ``ok`` False
    if a stage matrix is singular (compiled; LAPACK's error is raised from Python)."""
    return ops.banded_solve(c, None if d.all() else d, rhs), True


def m_product(ops, x):
    """M x, row by row."""
    return ops.M.matvec(x)


def k_product(ops, x):
    """K x, row by row."""
    return ops.K.matvec(x)


def residual_norms(ops, law, c, b, theta):
    """Per sphere ``||M theta + c K T(theta) - b||`` and its round-off scale
    ``|| |M| |theta| + c |K| |T(theta)| + |b| || + 1e-300``
    (:meth:`~.base.RadialModel.stage_residual`)."""
    _, rn, scale = ops.stage_residual(c[:, None], b, theta, temperature_excess(law, theta))
    return rn, scale


def rows_all(mask):
    """Per row: all entries true."""
    return np.all(mask, axis=1)


# ---------------------------------------------------------------- the iteration

def step(ops, law, theta, dtau, trbdf2, tol):
    """One conduction step of every sphere over ``dtau`` (nb,): (theta, iterations,
    failed mask); a failed sphere is retried by the caller with halved steps."""
    if not trbdf2:
        return stage(ops, law, dtau, m_product(ops, theta), theta, tol)
    c = 0.5 * GAMMA * dtau
    Mu = m_product(ops, theta)
    b1 = Mu - c[:, None] * k_product(ops, temperature_excess(law, theta))
    ug, n1, f1 = stage(ops, law, c, b1, theta, tol)
    b2 = bdf2_extrapolation(m_product(ops, ug), Mu)
    un, n2, f2 = stage(ops, law, c, b2, ug, tol)
    return un, n1 + n2, f1 | f2


def stage(ops, law, c, b, theta0, tol):
    """Solve M theta + c K T(theta) = b for theta, from theta0: (theta, iterations,
    failed mask).  ``c`` (nb,), ``b`` and ``theta0`` (nb, n)."""
    nb = b.shape[0]
    if is_linear(law):
        x, ok = band_solve(ops, c, np.ones(b.shape), b)
        return x, 1, np.full(nb, not ok)
    out = theta0.copy()
    theta = theta0.copy()
    pieces = piece(law, theta)
    rn = np.full(nb, np.inf)
    active = np.arange(nb)
    stalled = np.zeros(nb, np.bool_)
    iters = 0
    for it in range(1, 41):
        if active.size == 0:
            break
        iters = it
        full = active.size == nb
        ca = c if full else c[active]
        ba = b if full else b[active]
        ua = theta if full else theta[active]
        pa = pieces if full else pieces[active]
        d, off = linearization(law, pa)
        rhs = ba - ca[:, None] * k_product(ops, off) if off.any() else ba
        un, ok = band_solve(ops, ca, d, rhs)
        if not ok:
            failed = np.zeros(nb, np.bool_)
            failed[active] = True
            return out, iters, failed
        same = rows_all(piece(law, un) == pa)
        if same.all():
            out[active] = un
            active = active[:0]
            break
        # Some node changed piece: backtrack along the step until the residual drops
        # (the first iteration from the guess is always taken).
        rnn, scale = residual_norms(ops, law, ca, ba, un)
        ra = rn[active]
        step_ = np.ones(active.size)
        back = ~same & (rnn >= ra)
        while back.any() and step_[back].min() > 1e-3:
            step_ = np.where(back, 0.5 * step_, step_)
            trial = ua + step_[:, None] * (un - ua)
            rt, st = residual_norms(ops, law, ca, ba, trial)
            better = back & (rt < ra)
            i = np.nonzero(better)[0]
            un[i] = trial[i]
            rnn = np.where(better, rt, rnn)
            scale = np.where(better, st, scale)
            back &= ~better
        done = same | (rnn <= tol * scale)
        stall = ~done & (rnn >= ra)
        i = np.nonzero(done)[0]
        out[active[i]] = un[i]
        i = np.nonzero(stall)[0]
        stalled[active[i]] = True
        out[active[i]] = ua[i]
        i = np.nonzero(~done & ~stall)[0]
        theta[active[i]] = un[i]
        pieces[active[i]] = piece(law, un[i])
        rn[active[i]] = rnn[i]
        active = active[i]
    stalled[active] = True
    out[active] = theta[active]
    failed = np.zeros(nb, np.bool_)
    if stalled.any():
        i = np.nonzero(stalled)[0]
        ur, nrel, bad = relax(ops, law, c[i], b[i], out[i], tol)
        out[i] = ur
        failed[i] = bad
        iters += nrel
    return out, iters, failed


def relax(ops, law, c, b, theta, tol):
    """The Chernoff relaxation from theta: (theta, iterations, failed mask)."""
    mu = slope_max(law)
    nb = b.shape[0]
    active = np.arange(nb)
    theta = theta.copy()
    k = 0
    for k in range(1, 301):  # noqa: B007 (k is the count reported)
        ua = theta[active]
        tex = temperature_excess(law, ua)
        rhs = mu * (b[active] - m_product(ops, ua)) + m_product(ops, tex)
        tex_new, ok = band_solve(ops, mu * c[active], np.ones(ua.shape), rhs)
        if not ok:
            break
        ua = ua + (tex_new - tex) / mu
        theta[active] = ua
        rn, scale = residual_norms(ops, law, c[active], b[active], ua)
        active = active[rn > tol * scale]
        if active.size == 0:
            break
    failed = np.zeros(nb, np.bool_)
    failed[active] = True
    return theta, k, failed


if HAVE_NUMBA:
    from numba.extending import overload, register_jitable

    from . import _band
    from .enthalpy import melt_linearization, melt_piece, melt_temperature

    # The compiled forms of the primitives: ``law`` = (melting, Ts0, um, lat), ``ops`` =
    # (Mab, Kab, |Mab|, |Kab|); each fills one array per call, node by node.

    @overload(is_linear)
    def _is_linear(law):  # noqa: ANN001, ANN202 (numba's typing hook)
        return lambda law: not law[0]

    @overload(temperature_excess)
    def _temperature_excess(law, theta):  # noqa: ANN001, ANN202
        def impl(law, theta):  # noqa: ANN001, ANN202
            melting, Ts0, um, lat = law
            out = np.empty(theta.shape)
            o, t = out.reshape(-1), theta.reshape(-1)
            for i in range(t.size):
                o[i] = (melt_temperature(t[i], Ts0, um, lat) if melting else Ts0 + t[i]) - Ts0
            return out
        return impl

    @overload(piece)
    def _piece(law, theta):  # noqa: ANN001, ANN202
        def impl(law, theta):  # noqa: ANN001, ANN202
            melting, _, um, lat = law
            out = np.zeros(theta.shape, np.int8)
            if melting:
                o, t = out.reshape(-1), theta.reshape(-1)
                for i in range(t.size):
                    o[i] = melt_piece(t[i], um, lat)
            return out
        return impl

    @overload(linearization)
    def _linearization(law, pieces):  # noqa: ANN001, ANN202
        def impl(law, pieces):  # noqa: ANN001, ANN202
            d = np.empty(pieces.shape)
            off = np.empty(pieces.shape)
            dd, oo, p = d.reshape(-1), off.reshape(-1), pieces.reshape(-1)
            for i in range(p.size):
                dd[i], oo[i] = melt_linearization(p[i], law[2], law[3])
            return d, off
        return impl

    @overload(slope_max)
    def _slope_max(law):  # noqa: ANN001, ANN202
        return lambda law: 1.0

    @overload(band_solve)
    def _band_solve(ops, c, d, rhs):  # noqa: ANN001, ANN202
        def impl(ops, c, d, rhs):  # noqa: ANN001, ANN202
            x = np.empty(rhs.shape)
            ok = True
            for r in range(rhs.shape[0]):
                if _band.band_solve(ops[0], ops[1], c[r], d[r], _band.NO_EXTRA, rhs[r],
                                    x[r]) != 0:
                    ok = False
            return x, ok
        return impl

    @register_jitable
    def _rows_product(ab, x):
        y = np.empty(x.shape)
        for r in range(x.shape[0]):
            _band.matvec(ab, x[r], y[r])
        return y

    @overload(m_product)
    def _m_product(ops, x):  # noqa: ANN001, ANN202
        return lambda ops, x: _rows_product(ops[0], x)

    @overload(k_product)
    def _k_product(ops, x):  # noqa: ANN001, ANN202
        return lambda ops, x: _rows_product(ops[1], x)

    @overload(residual_norms)
    def _residual_norms(ops, law, c, b, theta):  # noqa: ANN001, ANN202
        def impl(ops, law, c, b, theta):  # noqa: ANN001, ANN202
            T = temperature_excess(law, theta)
            nb, n = theta.shape
            rn = np.empty(nb)
            scale = np.empty(nb)
            for r in range(nb):
                Mu, KT, bM, bK = _band.stage_products(ops[0], ops[1], ops[2], ops[3],
                                                      theta[r], T[r])
                r2 = 0.0
                s2 = 0.0
                for i in range(n):
                    f = residual_terms(Mu[i], c[r], KT[i], 0.0, b[r, i])
                    s = scale_terms(bM[i], c[r], bK[i], 0.0, b[r, i])
                    r2 += f * f
                    s2 += s * s
                rn[r] = math.sqrt(r2)
                scale[r] = math.sqrt(s2) + 1e-300
            return rn, scale
        return impl

    @overload(rows_all)
    def _rows_all(mask):  # noqa: ANN001, ANN202
        def impl(mask):  # noqa: ANN001, ANN202
            out = np.ones(mask.shape[0], np.bool_)
            for r in range(mask.shape[0]):
                for i in range(mask.shape[1]):
                    if not mask[r, i]:
                        out[r] = False
                        break
            return out
        return impl

    step = register_jitable(step)
    stage = register_jitable(stage)
    relax = register_jitable(relax)
