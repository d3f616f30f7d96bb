"""Optional numba: formulas written once, compiled into kernels when numba is installed.

A formula decorated with :func:`jitable` is an ordinary Python function (numpy calls it
on arrays, the ODE right-hand sides on floats) that numba can also inline into a
compiled kernel (``numba.extending.register_jitable``); so a compiled path uses the very
formulas of the numpy path, never a copy.  Without numba (or with the environment
variable ``FEMHOTSPOT_NUMBA=0``) :data:`HAVE_NUMBA` is False, :func:`jitable` returns the
function unchanged, and every solver runs its numpy path.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["HAVE_NUMBA", "address", "clip", "compile_notice", "jitable", "missing_numba_note",
           "njit", "numba_status",
           "one_blas_thread",
           "numba_threads", "refresh_cache", "select", "use_numba"]

_reason = ""
try:
    if os.environ.get("FEMHOTSPOT_NUMBA", "1").strip() == "0":
        raise ImportError("disabled by FEMHOTSPOT_NUMBA=0")
    import numba as _numba
    from numba.extending import register_jitable as _register_jitable
except ImportError as exc:       # optional: the numpy paths need nothing of it
    _numba = None
    _register_jitable = None
    _reason = str(exc)

#: True when numba is importable and not disabled by ``FEMHOTSPOT_NUMBA=0``.
HAVE_NUMBA: bool = _numba is not None


def refresh_cache(package: Path | None = None) -> bool:
    """Drop numba's on-disk cache of the package when any of its sources changed.

    numba keys a cached kernel on the time stamp of the file that defines it, not on
    the jitable formulas it inlines from other modules (steady/bulk.py,
    grain/reaction.py, ...): after an edit there, the old machine code would run,
    silently.  So a hash of every ``.py`` file of the package is kept next to the
    cache (``__pycache__/numba-sources.sha1``); when it differs, the cache files
    (``*.nbi``, ``*.nbc``) of the package are removed and recompiled on first use.
    Only where the package folder is writable (an editable or source install, the
    only kind whose files change without a reinstall; a reinstall renews every time
    stamp, which numba sees).  Returns True if the cache was dropped.
    """
    import hashlib

    pkg = Path(__file__).parent if package is None else Path(package)
    stamp = pkg / "__pycache__" / "numba-sources.sha1"
    try:
        digest = hashlib.sha1()
        for f in sorted(pkg.rglob("*.py")):
            digest.update(f.relative_to(pkg).as_posix().encode())
            digest.update(f.read_bytes())
        new = digest.hexdigest()
        if stamp.is_file() and stamp.read_text().strip() == new:
            return False
        if not os.access(pkg, os.W_OK):
            return False
        for f in [*pkg.rglob("*.nbi"), *pkg.rglob("*.nbc")]:
            f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_name(f"{stamp.name}.{os.getpid()}.tmp")
        tmp.write_text(new + "\n")
        os.replace(tmp, stamp)
        return True
    except OSError:          # a read-only or vanished cache folder: numba copes alone
        return False


if HAVE_NUMBA:
    refresh_cache()


def jitable(func: Callable) -> Callable:
    """Mark a formula as usable both from Python and from compiled kernels."""
    return _register_jitable(func) if _register_jitable is not None else func


def select(cond: Any, a: Any, b: Any) -> Any:
    """``np.where(cond, a, b)`` for a formula written once: on arrays it is np.where;
    compiled on floats it is a branch returning a float (numba's own np.where would
    return a 0-d array, allocated per call)."""
    return np.where(cond, a, b)


def clip(x: Any, lo: float, hi: float) -> Any:
    """``min(max(x, lo), hi)`` on floats or arrays (numba has no np.clip of floats);
    the same values as np.clip where x is not NaN."""
    return np.minimum(np.maximum(x, lo), hi)


def address(a: Any) -> Any:
    """A float64 array as a compiled law's functions take it (:class:`~femhotspot.grain.
    rates.CompiledRate`): the array itself from Python, its data pointer compiled (the
    C-callable functions see a pointer and a length)."""
    return a


if _numba is not None:
    from numba.core import types as _types
    from numba.extending import overload as _overload

    @_overload(address)
    def _address_compiled(a):  # noqa: ANN001, ANN202 (numba's typing hook)
        def pointer(a):  # noqa: ANN001, ANN202
            return a.ctypes
        return pointer

    @_overload(select)
    def _select_compiled(cond, a, b):  # noqa: ANN001, ANN202 (numba's typing hook)
        if isinstance(cond, _types.Boolean):
            def branch(cond, a, b):  # noqa: ANN001, ANN202
                return a if cond else b
            return branch

        def where(cond, a, b):  # noqa: ANN001, ANN202
            return np.where(cond, a, b)
        return where

    clip = _register_jitable(clip)


def njit(*args: Any, **kwargs: Any) -> Callable:
    """``numba.njit(cache=True, ...)``; only called where :data:`HAVE_NUMBA` is True."""
    if _numba is None:
        raise RuntimeError(f"numba is not available ({_reason})")
    kwargs.setdefault("cache", True)
    return _numba.njit(*args, **kwargs)


def use_numba(backend: str, supported: bool, unsupported: str = "",
              what: str = "backend") -> bool:
    """Whether a compiled path runs: ``backend`` "auto" (numba when installed and the
    case is ``supported``), "numba" (or a clear error) or "numpy".

    ``unsupported`` says what the compiled path does not cover (for the error), ``what``
    names the setting in the messages.
    """
    from .errors import InputError

    if backend not in ("auto", "numba", "numpy"):
        raise InputError(f"{what} = {backend!r}; use 'auto' (numba when installed), "
                         "'numba' or 'numpy'")
    if backend == "numba":
        if _numba is None:
            raise InputError(f"{what} = 'numba' but {numba_status()}; install it with "
                             f"pip install numba (a dependency of femhotspot) or use {what} = "
                             "'auto'")
        if not supported:
            raise InputError(f"{what} = 'numba' {unsupported}; use {what} = 'auto'")
    return backend != "numpy" and _numba is not None and supported


def missing_numba_note() -> str | None:
    """One line for a user whose numba failed to import (None when it is in use or was
    switched off on purpose with ``FEMHOTSPOT_NUMBA=0``)."""
    if _numba is not None or _reason.startswith("disabled by"):
        return None
    return (f"numba is not importable ({_reason}): the compiled kernels are off and runs "
            "take the numpy path (the same results, piston runs ~6-10x slower); "
            "pip install numba to restore them")


#: What the command line prints when its first kernel compiles (:func:`compile_notice`).
COMPILE_NOTE = ("compiling the numba kernels this command needs: the first run after an "
                "install or an edit of the package takes a minute or two more on 2 cores "
                "(cached on disk after; FEMHOTSPOT_NUMBA=0 runs without them, slower)")


@contextmanager
def compile_notice(notify: Callable[[], None]) -> Iterator[None]:
    """Call ``notify()`` once, when numba starts compiling a kernel of the package inside
    the block (not when it loads one from its disk cache).

    The command line prints :data:`COMPILE_NOTE` through it on a terminal's stderr, so
    that the minute of a first run (after an install, an edit, a new CPU or numba
    version) is not a silent hang.  numba's event API (``numba:compile``) fires on
    compilation only; a kernel of another package does not count.  Without numba the
    block runs as it is.
    """
    if _numba is None:
        yield
        return
    from numba.core import event

    class _First(event.Listener):
        fired = False

        def on_start(self, ev) -> None:  # noqa: ANN001
            if self.fired:
                return
            data = ev.data if isinstance(ev.data, dict) else {}
            func = getattr(data.get("dispatcher"), "py_func", None)
            if (getattr(func, "__module__", None) or "").split(".")[0] == __name__.split(".")[0]:
                self.fired = True
                notify()

        def on_end(self, ev) -> None:  # noqa: ANN001
            pass

    listener = _First()
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)


def numba_status() -> str:
    """One line for logs and benchmarks: the numba version, or why it is not used."""
    if _numba is None:
        return f"numba: not used ({_reason or 'not installed'})"
    return f"numba {_numba.__version__}"


@contextmanager
def numba_threads(n: int | None) -> Iterator[None]:
    """Run the compiled kernels of this thread on ``n`` threads (None: numba's default).

    Sweep workers use 1: the pool already runs one case per core, and GNU OpenMP's
    spinning threads of several workers on the same cores slow every case down (seen:
    a 2-worker piston sweep 6x slower with each case on 2 threads).  Thread-local, so
    the threads of one Dask worker each set their own.
    """
    if _numba is None or n is None:
        yield
        return
    old = _numba.get_num_threads()
    _numba.set_num_threads(max(1, min(int(n), _numba.config.NUMBA_NUM_THREADS)))
    try:
        yield
    finally:
        _numba.set_num_threads(old)


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """Keep the BLAS library (OpenBLAS, MKL) on one thread while compiled kernels run
    on several (threadpoolctl).

    numpy's dot products of more than ~10,000 elements run on OpenBLAS's threads, which
    then spin waiting for more work; on cores that numba's threads need at once, each
    parallel pass of a kernel waits for them.  The first 0.4 us of a 100 mm piston run
    with a gas phase (benchmarks/bench_long_bed.py) took 25 ms a step on 16,600 cells
    and 27 ms on 12,000 with both on 2 cores, 5.3 ms with numba on one thread, and 3.9
    ms with BLAS on one thread (2.7 ms on 8300 cells, below OpenBLAS's threshold, in
    every case); the per-step energy sums are all BLAS does there, and they gain
    nothing from threads.  Nothing is limited when numba runs on one thread."""
    if _numba is None or _numba.get_num_threads() <= 1:
        yield
        return
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _cores_busy(threads: int) -> bool:
    """Whether the machine's 1-minute load average says the other processes keep
    ``threads`` - 1 cores busy (it counts this process's one running thread too);
    False where there is no load average (Windows)."""
    try:
        load = os.getloadavg()[0]
    except (OSError, AttributeError):
        return False
    return load >= threads - 0.5


class ThreadTuner:
    """The thread count of a repeated compiled kernel call, chosen by measurement.

    numba's threads wait for each other at the end of every parallel pass; on a busy
    machine (a sweep beside other work, a laptop) a descheduled thread makes the others
    wait a scheduler quantum, and a 1200-cell piston run took 10-40x longer on 2
    threads than on one (TRIALS.md; seen again here: 24.6 s against 0.59 s).  The
    tuner times the calls: it runs ``probe`` calls on one thread, then up to ``probe``
    on all, keeps the faster for the next ``period`` calls, and probes again, so that a
    run is never much slower than its best thread count, whatever else the machine
    does.  The results do not depend on the thread count (tests/test_kernel.py).

    What the probe itself costs on a busy machine is bounded (issue 32 item 5: the
    probes alone left a run 1.6-2.5x slower than one thread): the one-thread probe
    comes first, and the all-thread probe stops after ``EARLY`` calls whose mean is
    already ``LOSE`` x the one-thread mean, or at once after one that stalled
    (``STALL`` x), so that a busy machine's probes make one slow call per ``period``;
    where the load average already shows every core busy there is no probe at all.
    The period does not grow while one thread keeps winning: a piston run's work grows
    with the wave (its first calls compute a few cells, where one thread wins), and a
    longer period kept it on one thread long after two had become faster (9.5 s
    against 5.3 s for the 200 m/s steady-limit run).

    Use: ``n = tuner.start()`` before the call (it sets numba's thread count for this
    thread), ``tuner.stop()`` after it, in a ``finally`` (it restores the count).
    """

    #: calls on one thread before the first probe: a run this short stays on one, as
    #: its few all-thread calls would not earn back what they cost (a 0.5 us,
    #: 1200-cell piston run, ~1000 calls, was 17 % slower on 2 threads on an idle
    #: machine, 3 % faster with the warm-up)
    WARM = 256
    #: all-thread probe calls after which a clear loss ends the probe
    EARLY = 4
    #: "clearly slower": the all-thread mean over the one-thread mean
    LOSE = 1.2
    #: one all-thread call this many times the one-thread mean is a stall (a thread
    #: descheduled for a quantum, ~20 ms against 0.2 ms): the probe ends at once
    STALL = 10.0
    def __init__(self, probe: int = 32, period: int = 2048, warm: int | None = None) -> None:
        self.most = int(_numba.get_num_threads()) if _numba is not None else 1
        self.probe, self.period = int(probe), int(period)
        self.calls = 0
        self.n = self.most
        warm = self.WARM if warm is None else int(warm)
        self.plan: list[int] = [1] * warm if self.most > 1 else []
        self.timing: dict[int, list[float]] = {}
        self._t0 = 0.0
        self.history: list[int] = []         # the count chosen at each decision

    def start(self) -> int:
        """The thread count for the next call (numba's count is set to it)."""
        import time

        if self.most > 1:
            if not self.plan:
                self._decide()
            self.n = self.plan.pop(0)
            _numba.set_num_threads(self.n)
        self._t0 = time.perf_counter()
        return self.n

    def stop(self) -> None:
        """Record the call's time (and end an all-thread probe that is clearly lost)."""
        import time

        if self.most > 1:
            self.timing.setdefault(self.n, []).append(time.perf_counter() - self._t0)
            _numba.set_num_threads(self.most)
            many = self.timing.get(self.most, [])
            ones = self.timing.get(1, [])
            if self.n == self.most and self.plan and len(ones) >= self.probe:
                one = float(np.mean(ones))
                if (many[-1] > self.STALL * one or len(many) >= self.EARLY
                        and np.mean(many) > self.LOSE * one):
                    self.plan = []      # lost: the decision comes at the next start

    def _decide(self) -> None:
        ones, many = self.timing.get(1, []), self.timing.get(self.most, [])
        if len(ones) >= self.probe and many:
            # the mean, not the median: a run's time is the sum of its calls, and on a
            # busy machine the all-thread calls' cost is in their tail (a descheduled
            # thread stalls a call by a scheduler quantum), which a median ignores
            best = 1 if float(np.mean(ones)) <= float(np.mean(many)) else self.most
            self.history.append(best)
            self.timing = {}
            self.plan = [best] * self.period
        elif _cores_busy(self.most):
            # every core already has a runnable process besides this one: all threads
            # would wait for a descheduled one; not even a probe
            self.history.append(1)
            self.timing = {}
            self.plan = [1] * self.period
        else:
            # one thread first: on a busy machine the all-thread calls are the slow ones;
            # the warm-up's calls do not count (a growing wave's first calls are cheap)
            self.timing = {}
            self.plan = [1] * self.probe + [self.most] * self.probe
