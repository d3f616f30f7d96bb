"""A decomposition law of one's own that runs compiled: :class:`CompiledRate`.

A :class:`~femhotspot.grain.rates.RateLaw` subclass runs the numpy path (its methods are
Python, called on arrays).  A law written instead as three scalar functions of
``(T, lam, params)``, in the subset of Python that numba compiles (``math.exp``,
arithmetic, ``params[i]``),

    rate(T, lam, params)          d lambda / dt [1/s]
    rate_dT(T, lam, params)       d rate / dT [1/(s K)]
    rate_dlam(T, lam, params)     d rate / d lambda [1/s]

runs in the compiled reacting kernel (:mod:`._react_kernel`) at the speed of the shipped
laws: numba compiles each function once into a C-callable (``numba.cfunc``), and the
kernel calls them through function pointers, so that one compiled kernel, cached on
disk, serves every such law.  The node's implicit stage equation
lambda - a = h rate(T, lambda) is solved by :func:`user_root`, Newton's iteration
safeguarded by the bracket [a, 1]; the numpy path (a model the kernel does not cover,
and a sphere the kernel hands back) calls the very same compiled functions and the same
root, node by node, so the two paths agree to round-off.  Without numba the functions
run as Python, node by node (slow, the same numbers).

A law of one progress variable only (a chain of steps is
:class:`~femhotspot.grain.rates.SequentialRate`).  Like any law of one's own it is
checked where it is used (:class:`~femhotspot.grain.rates.CheckedRateLaw`): a rate
that is negative or not finite stops the run with an error naming the law.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from .._jit import HAVE_NUMBA, address, jitable
from ..errors import InputError
from .rates import RateLaw

__all__ = ["CompiledRate", "user_root"]

#: Newton iterations of :func:`user_root` before it settles for the bracket's midpoint.
ROOT_ITERATIONS = 100


@jitable
def user_root(f3, prm, buf, a, h, T):
    """The root lambda in [a, 1] of lambda - a = h rate(T, lambda) of a compiled law and
    d lambda / dT [1/K] there (the implicit function theorem).

    Newton's iteration from lambda = a, safeguarded: the bracket [lo, hi] keeps the
    sign change of g = lambda - a - h rate (g(a) <= 0 <= g(1) for a rate >= 0 that
    vanishes at lambda = 1), and a step that would leave it is a bisection.  It stops
    when g = 0, after a Newton step below 1e-9 (quadratic convergence: the error is
    then ~1e-18), or when a step or the bracket is below 1e-15.  ``f3(T, lam,
    address(prm), prm.size, address(buf))`` puts the rate and its two derivatives in
    ``buf`` (:func:`femhotspot._jit.address`).  A rate that is negative or not finite
    gives lambda = NaN (the caller's checks then name the law).
    """
    ptr = address(prm)
    n = prm.size
    bp = address(buf)
    lo, hi = a, 1.0
    lam = a
    step = 1.0
    newton = False
    for _ in range(ROOT_ITERATIONS):
        f3(T, lam, ptr, n, bp)
        r = buf[0]
        if not (r >= 0.0 and math.isfinite(r)):
            return math.nan, math.nan
        g = lam - a - h * r
        if g == 0.0:
            step = 0.0
            break
        if g < 0.0:
            lo = lam
        else:
            hi = lam
        dg = 1.0 - h * buf[2]
        newton = dg > 0.0
        nxt = lam - g / dg if newton else 0.5 * (lo + hi)
        if not (lo <= nxt <= hi):
            nxt, newton = 0.5 * (lo + hi), False
        step = abs(nxt - lam)
        lam = nxt
        # Newton converges quadratically: after a step below 1e-9 the error is below
        # ~1e-18 (times the law's curvature), round-off for lambda in [0, 1]
        if (newton and step <= 1e-9) or step <= 1e-15 or hi - lo <= 1e-15:
            break
    if step > 1e-9 or not newton and step > 0.0:
        f3(T, lam, ptr, n, bp)      # the derivatives at the root itself
    # else those of the last iterate, within 1e-9 of the root: they only enter the
    # stage's Newton matrix
    g1 = 1.0 - h * buf[2]
    return lam, h * buf[1] / (g1 if abs(g1) > 1e-300 else 1e-300)


def _signature():
    from numba import types

    ptr = types.CPointer(types.float64)
    return types.void(types.float64, types.float64, ptr, types.int64, ptr)


def _c_callable(funcs):
    """The three ``f(T, lam, params)`` compiled as one C-callable f3(T, lam, pointer,
    length, out) that writes rate, d rate / dT and d rate / d lambda into out[0:3] (one
    call: the compiler shares what the three have in common, an exponential)."""
    import numba

    rate, dT, dl = (numba.njit(f) for f in funcs)

    @numba.cfunc(_signature())
    def c(T, lam, ptr, n, out):  # noqa: ANN001, ANN202
        p = numba.carray(ptr, (n,))
        o = numba.carray(out, (3,))
        o[0] = rate(T, lam, p)
        o[1] = dT(T, lam, p)
        o[2] = dl(T, lam, p)

    return c


def _python_callable(funcs):
    """The same as Python: f3(T, lam, params, length, out)."""
    rate, dT, dl = funcs

    def f3(T, lam, prm, n, out):  # noqa: ANN001, ANN202
        out[0] = float(rate(T, lam, prm))
        out[1] = float(dT(T, lam, prm))
        out[2] = float(dl(T, lam, prm))
    return f3


def placeholder():
    """A C-callable of the law signature for a kernel call without a law of one's own
    (never called)."""
    global _PLACEHOLDER
    if _PLACEHOLDER is None:
        def zero(T, lam, prm):  # noqa: ANN001, ANN202
            return 0.0
        _PLACEHOLDER = _c_callable((zero, zero, zero))
    return _PLACEHOLDER


_PLACEHOLDER = None

#: The C-callables compiled in this process, by their three functions.
_COMPILED: dict[tuple, object] = {}


def _gist(exc: Exception) -> str:
    """The line of a numba error that says what failed (its first lines are boilerplate)."""
    import re

    lines = [re.sub(r"\x1b\[[0-9;]*m", "", x).strip() for x in str(exc).splitlines()]
    lines = [x for x in lines if x and not x.startswith(("Failed in", "During:", "File"))]
    return lines[0][:300] if lines else "no message"


class CompiledRate(RateLaw):
    """A rate law of one progress variable given as compiled scalar functions (module
    docstring), with its parameters.

    Parameters
    ----------
    rate, rate_dT, rate_dlam : callable
        ``f(T [K], lam [-], params) -> float``: d lambda / dt [1/s] (>= 0, zero at
        lam = 1), its derivatives by T [1/(s K)] and by lambda [1/s]; numba-compilable
        (math functions, arithmetic, indexing ``params``).
    params : sequence of float
        The law's numbers, passed to the functions as a float64 array.
    name : str, optional
        A label (default: the rate function's name).

    Examples
    --------
    A first-order Arrhenius law written by hand (it runs compiled, at the speed of
    :class:`~femhotspot.grain.rates.ArrheniusRate`)::

        import math
        def rate(T, lam, p):
            return math.exp(p[0] - p[1] / max(T, 1.0)) * max(1.0 - lam, 0.0)
        def rate_dT(T, lam, p):
            k = math.exp(p[0] - p[1] / max(T, 1.0))
            return k * max(1.0 - lam, 0.0) * p[1] / max(T, 1.0) ** 2
        def rate_dlam(T, lam, p):
            return -math.exp(p[0] - p[1] / max(T, 1.0)) if lam < 1.0 else 0.0
        law = CompiledRate(rate, rate_dT, rate_dlam, params=(29.35, 17921.0))

    (each function stands alone: one that calls another needs that one decorated with
    ``numba.njit``).
    """

    def __init__(self, rate: Callable, rate_dT: Callable, rate_dlam: Callable,
                 params: Sequence[float] = (), name: str | None = None):
        for what, f in (("rate", rate), ("rate_dT", rate_dT), ("rate_dlam", rate_dlam)):
            if not callable(f):
                raise InputError(f"CompiledRate: {what} = {f!r} must be a function "
                                 "f(T, lam, params) -> float")
        try:
            prm = np.array(params, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InputError(f"CompiledRate: params = {params!r} must be a sequence of "
                             "numbers") from None
        if not np.all(np.isfinite(prm)):
            raise InputError(f"CompiledRate: params = {list(prm)} must be finite")
        self.funcs = (rate, rate_dT, rate_dlam)
        self.params = prm
        self.name = name or getattr(rate, "__name__", "law")
        self._c = None

    def __repr__(self) -> str:
        return f"CompiledRate({self.name}, params={list(self.params)})"

    def __getstate__(self) -> dict:
        # the C-callable is this process's machine code: a worker compiles its own
        state = dict(self.__dict__)
        state["_c"] = None
        return state

    def __eq__(self, other) -> bool:
        return (isinstance(other, CompiledRate) and self.funcs == other.funcs
                and np.array_equal(self.params, other.params))

    def __hash__(self) -> int:
        return hash((self.funcs, self.params.tobytes()))

    def c_function(self):
        """The C-callable the kernel calls (compiled on first use, once per process for
        the same three functions: a law built afresh for every run, as a registered
        law's builder does, compiles once)."""
        if self._c is None and self.funcs in _COMPILED:
            self._c = _COMPILED[self.funcs]
        if self._c is None:
            try:
                self._c = _COMPILED[self.funcs] = _c_callable(self.funcs)
            except Exception as exc:  # noqa: BLE001 - numba's typing errors are long
                raise InputError(f"{self!r}: numba cannot compile its functions "
                                 f"({type(exc).__name__}: {_gist(exc)}); write them with "
                                 "math functions and arithmetic on floats and params[i], "
                                 "and make a function they call numba.njit") from None
        return self._c

    def _f3(self):
        """The function the per-node loops call: compiled when numba is there."""
        return self.c_function() if HAVE_NUMBA else _python_callable(self.funcs)

    def _nodes(self, T, lam) -> np.ndarray:
        """(rate, d rate / dT, d rate / d lambda) at every node."""
        T, lam = np.broadcast_arrays(np.asarray(T, float), np.asarray(lam, float))
        out = np.empty((3, T.size))
        # copies: a broadcast view must not reach the compiled loop (numpy warns that
        # such views will stop being writeable)
        Tf, lf = np.array(T).reshape(-1), np.array(lam).reshape(-1)
        if HAVE_NUMBA:
            from . import _react_kernel

            _react_kernel.user_values(self._f3(), self.params, Tf, lf, out)
        else:
            f3, buf = self._f3(), np.empty(3)
            for i in range(Tf.size):
                f3(Tf[i], lf[i], self.params, self.params.size, buf)
                out[:, i] = buf
        return out.reshape((3,) + T.shape)

    def rate(self, T, lam):
        return self._nodes(T, lam)[0]

    def derivative(self, T, lam):
        v = self._nodes(T, lam)
        return v[1], v[2]

    def local_solve(self, a, h, T):
        a, h, T = np.broadcast_arrays(np.asarray(a, float), np.asarray(h, float),
                                      np.asarray(T, float))
        lam = np.empty(a.size)
        dT = np.empty(a.size)
        flat = [np.array(x).reshape(-1) for x in (a, h, T)]
        if HAVE_NUMBA:
            from . import _react_kernel

            _react_kernel.user_roots(self._f3(), self.params, *flat, lam, dT)
        else:
            f3, buf = self._f3(), np.empty(3)
            for i in range(a.size):
                lam[i], dT[i] = user_root(f3, self.params, buf, flat[0][i], flat[1][i],
                                          flat[2][i])
        bad = ~np.isfinite(lam)
        if bad.any():
            i = int(np.argmax(bad))
            r = float(self._nodes(flat[2][i], flat[0][i])[0])
            raise InputError(f"{self!r}: rate(T = {flat[2][i]:.6g} K, lam = "
                             f"{flat[0][i]:.6g}) = {r!r}; a decomposition rate must be "
                             "finite and >= 0")
        return lam.reshape(a.shape), dT.reshape(a.shape)
