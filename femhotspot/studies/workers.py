"""The executors a sweep (and the threshold, calibration and sensitivity studies) runs
its cases on: a spawned process pool whose workers die with their parent and leave
SIGINT to it, or the caller's Executor (a Dask client's included); how a worker-side
failure reads; how an owned pool is shut down after an interruption."""

from __future__ import annotations

import concurrent.futures as cf
import os
import time

from ..errors import InputError

__all__ = ["children_ignore_sigint", "make_executor", "describe_failure",
           "refuse_in_worker_start", "shutdown_executor"]


def refuse_in_worker_start(what: str) -> None:
    """Stop a worker that is starting a study while it re-imports the main script.

    A script that starts a study without the ``if __name__ == "__main__":`` guard starts
    it again in every spawned worker, during the worker's start-up.  multiprocessing
    refuses only when that second study spawns a process, after its pool has made its
    queues' semaphores; the parent then breaks the pool and kills the workers, and a
    worker killed holding them makes the resource tracker warn of leaked semaphores
    after the parent's own error (a race, seen on loaded machines).  Stopping first,
    by the flag multiprocessing's own check reads (``_inheriting``, set for the whole
    start-up), leaves no semaphores.  It raises SystemExit with the message, not an
    exception with a traceback: nothing in the worker can catch it, and one line per
    worker reads better than two interleaved tracebacks before the parent's error.

    Raises
    ------
    SystemExit
        With the message, in a worker's start-up only; elsewhere this does nothing.
    """
    import multiprocessing

    if getattr(multiprocessing.current_process(), "_inheriting", False):
        raise SystemExit(
            f"femhotspot worker (pid {os.getpid()}): {what} was called while this "
            "process-pool worker started, re-importing the main script; the worker "
            "stops. Call it under `if __name__ == \"__main__\":`")


def _watch_parent(parent: int) -> None:
    """Pool worker initializer: exit when the sweep process ``parent`` is gone, and leave
    SIGINT to the parent.

    A SIGKILLed parent cannot shut its pool down; without this its workers would run on,
    orphaned, holding the caller's pipes open.  The parent's pid is passed in (not read
    here) because a worker may be orphaned before its initializer even runs.
    """
    import signal
    import threading

    if os.getppid() != parent:
        os._exit(1)
    # Ctrl-C reaches the whole process group: the sweep (the parent) handles it and
    # stops its workers; a worker that took it too would print a KeyboardInterrupt
    # traceback for every case it was running
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch():
        while True:
            time.sleep(0.5)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, daemon=True, name="femhotspot-parent-watch").start()


class children_ignore_sigint:
    """Context: SIGINT ignored while pool workers are spawned, so that they start with
    it ignored (an ignored signal stays ignored across exec, and Python keeps it so).

    A Ctrl-C reaches the whole process group; a worker still importing femhotspot when
    it arrives would print a KeyboardInterrupt traceback before its initializer could
    set the same.  The sweep itself keeps SIGINT (outside this context, which spans the
    submissions only).  Only the main thread may change signal handlers: elsewhere this
    does nothing.
    """

    def __enter__(self):
        import signal
        import threading

        self._old = None
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGINT, signal.SIG_IGN)
        return self

    def __exit__(self, *exc):
        import signal

        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        return False


def make_executor(executor):
    """(executor, owned) from what ``sweep(executor=...)`` takes: None (run in this
    process), an int (a spawned process pool of that many workers, owned: the caller
    shuts it down) or an Executor (the caller's, a Dask client's included)."""
    if executor is None:
        return None, False
    if isinstance(executor, bool):
        raise InputError("executor must be None, an int or a concurrent.futures.Executor")
    if isinstance(executor, int):
        if executor < 1:
            raise InputError(f"executor = {executor}: a process pool needs >= 1 worker")
        import multiprocessing

        refuse_in_worker_start("a study on a process pool")
        ctx = multiprocessing.get_context("spawn")   # safe with threads (BLAS, tqdm)
        return cf.ProcessPoolExecutor(max_workers=executor, mp_context=ctx,
                                      initializer=_watch_parent,
                                      initargs=(os.getpid(),)), True
    if isinstance(executor, cf.Executor):
        return executor, False
    raise InputError(f"executor must be None, an int or a concurrent.futures.Executor, "
                     f"got {type(executor).__name__}")


def describe_failure(exc: BaseException) -> str:
    """A worker-side failure in words (BrokenProcessPool, CancelledError, KilledWorker...)."""
    name = type(exc).__name__
    text = str(exc)
    hints = {"BrokenProcessPool": "a worker process died (killed, or out of memory)",
             "CancelledError": "the task was cancelled (the Dask scheduler went away?)",
             "KilledWorker": "Dask workers died while running the case",
             "CommClosedError": "the connection to the Dask scheduler was lost",
             "TimeoutError": "the executor timed out"}
    base = hints.get(name, "the executor failed")
    return f"{name}: {base}" + (f" ({text})" if text else "") + "; rerun to retry"


def shutdown_executor(ex, kill: bool) -> None:
    """Shut an owned process pool down; after an interruption, kill its workers too."""
    if not kill:
        ex.shutdown(wait=True, cancel_futures=True)
        return
    procs = list(getattr(ex, "_processes", {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        try:
            proc.kill()
        except (OSError, AttributeError):
            pass
