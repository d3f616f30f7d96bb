"""Fault injection for sweeps (issue 10): killed workers, lost schedulers, two sweeps in
one folder, damaged files.  Everything runs on loopback and is bounded in time."""

import concurrent.futures as cf
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

import femhotspot as fh
from femhotspot.config import RunConfig, apply_overrides
from femhotspot.errors import SweepLostError
from femhotspot.studies.sweep import sweep
from femhotspot.studies.workers import make_executor

FAST = apply_overrides(RunConfig(), ["hotspot.nr=20"])
# ~1.6 s of computing a case and ~0.1 s of writing it, so that the cases still run when
# the first one is written: P2, nr = 50, every march step split in ten, on the numpy
# march (SLOW_ENV: without the compiled kernels, whose speed is not what these test)
SLOW = ["--set", "hotspot.element=P2", "--set", "hotspot.nr=50", "--set", "hotspot.refine=10"]
SLOW_ENV = {**os.environ, "FEMHOTSPOT_NUMBA": "0"}


def start_sweep(folder, *extra, cwd):
    return subprocess.Popen([sys.executable, "-m", "femhotspot.cli", "sweep", "--quiet",
                             "--out", str(folder), *extra], cwd=cwd, env=SLOW_ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def children(pid):
    """Pids of the direct children of ``pid`` that are multiprocessing workers."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            cmd = (d / "cmdline").read_bytes()
        except (OSError, ValueError, IndexError):
            continue
        if ppid == pid and b"spawn_main" in cmd:
            out.append(int(d.name))
    return out


def wait_for(pred, timeout, step=0.05):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = pred()
        if value:
            return value
        time.sleep(step)
    return None


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return Path(f"/proc/{pid}/stat").exists() and " Z " not in Path(
        f"/proc/{pid}/stat").read_text()


pytestmark = pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc (Linux)")


# --------------------------------------------------------- killed pool worker
def test_killed_worker_is_an_infrastructure_failure_retried_on_rerun(tmp_path):
    folder = tmp_path / "sw"
    args = ["--up", "150:600:10", "--workers", "2", *SLOW]
    p = start_sweep(folder, *args, cwd=tmp_path)
    workers = wait_for(lambda: children(p.pid) if len(children(p.pid)) == 2 else None, 60)
    assert workers, "no pool workers appeared"
    # let a case or two finish, then play the OOM killer
    wait_for(lambda: list(folder.glob("*/case.json")), 60)
    os.kill(workers[0], signal.SIGKILL)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 4, err
    assert "infrastructure failure" in err and "rerun" in err.lower()
    done = {d.name for d in folder.iterdir() if (d / "case.json").exists()}
    for d in done:      # only finished cases were written, each one whole
        assert json.loads((folder / d / "case.json").read_text())["status"] == "ok"
    assert len(done) < 10
    r = subprocess.run([sys.executable, "-m", "femhotspot.cli", "sweep", "--quiet",
                        "--out", str(folder), *args], cwd=tmp_path, capture_output=True,
                       text=True, timeout=180)
    assert r.returncode == 0, r.stderr
    rows = (folder / "summary.csv").read_text().splitlines()
    assert len(rows) == 11 and all(",ok," in row for row in rows[1:])


def test_sigkilled_sweep_leaves_no_orphaned_workers(tmp_path):
    p = start_sweep(tmp_path / "sw", "--up", "150:600:12", "--workers", "2", *SLOW,
                    cwd=tmp_path)
    workers = wait_for(lambda: children(p.pid) if len(children(p.pid)) == 2 else None, 60)
    assert workers
    p.kill()
    p.communicate(timeout=30)
    gone = wait_for(lambda: not any(alive(w) for w in workers), 20)
    assert gone, "pool workers outlived their SIGKILLed sweep"


# ----------------------------------------------------------- stalls and Dask
class NeverExecutor(cf.Executor):
    """Futures that never complete: what a sweep sees when every Dask worker is gone."""

    def submit(self, fn, *args, **kwargs):
        return cf.Future()


def test_stalled_executor_is_reported_not_waited_on_for_ever():
    t0 = time.monotonic()
    with pytest.raises(SweepLostError, match="all 2 cases it ran were lost") as info:
        sweep({"up": [200.0, 300.0]}, FAST, executor=NeverExecutor(), stall_timeout=1.0)
    assert time.monotonic() - t0 < 10
    res = info.value.result
    assert len(res.lost) == 2 and not res.model_failures
    assert all("no case finished for 1 s" in res.records[c.key]["error"] for c in res.lost)


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _case_seconds(tmp_path) -> float:
    """Wall time of one SLOW case on this machine now, as a process of its own (its
    imports included): the baseline that the stall timeout of a test is scaled to, so
    that a busy machine (load 10-25: no case finished within a fixed 15 s) does not
    fail the test."""
    t0 = time.monotonic()
    subprocess.run([sys.executable, "-m", "femhotspot.cli", "run", "--up", "150",
                    "--quiet", "--no-figures", "--out", str(tmp_path / "baseline"), *SLOW],
                   cwd=tmp_path, env=SLOW_ENV, check=True, capture_output=True,
                   timeout=600)
    return time.monotonic() - t0


def test_lost_dask_scheduler_is_an_infrastructure_failure(tmp_path):
    pytest.importorskip("distributed")
    # the stall timeout several cases long, measured: the sweep must not give up before
    # its first case finishes, however busy the machine
    stall = max(15.0, 4.0 * _case_seconds(tmp_path))
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = {**SLOW_ENV, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    sched = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                              "--host", "127.0.0.1", "--port", str(port),
                              "--no-dashboard"], cwd=tmp_path, env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", addr,
                               "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                               "--host", "127.0.0.1"], cwd=tmp_path, env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        folder = tmp_path / "sw"
        p = start_sweep(folder, "--up", "150:600:10", "--scheduler", addr,
                        "--stall-timeout", f"{stall:.0f}", *SLOW, cwd=tmp_path)
        assert wait_for(lambda: list(folder.glob("*/case.json")), 6 * stall), \
            p.communicate()[1]
        sched.kill()
        _, err = p.communicate(timeout=120 + 2 * stall)
        assert p.returncode == 4, err
        assert "infrastructure" in err
        # one paragraph, not distributed's asyncio traceback (trials DK05, SP06)
        assert "Traceback" not in err and len(err.strip().splitlines()) <= 4, err
    finally:
        for proc in (worker, sched):
            proc.kill()
            proc.wait(timeout=30)


# ------------------------------------------------------- one folder, two sweeps
def test_second_sweep_into_a_busy_folder_is_refused_and_the_first_finishes(tmp_path):
    folder = tmp_path / "sw"
    args = ["--up", "150:600:4", *SLOW]
    first = start_sweep(folder, *args, cwd=tmp_path)
    assert wait_for(lambda: (folder / ".sweep.lock").exists()
                    and (folder / ".sweep.lock").read_text().strip(), 60)
    second = subprocess.run([sys.executable, "-m", "femhotspot.cli", "sweep", "--quiet",
                             "--out", str(folder), *args], cwd=tmp_path, capture_output=True,
                            text=True, timeout=60)
    assert second.returncode == 2
    assert f"in use by another sweep (pid {first.pid})" in second.stderr
    _, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    rows = (folder / "summary.csv").read_text().splitlines()
    assert len(rows) == 5 and all(",ok," in row for row in rows[1:])


# -------------------------------------------------------------- damaged files
def test_damaged_case_files_are_recomputed_and_reported(tmp_path):
    folder = tmp_path / "sw"
    first = sweep({"up": [200.0, 300.0]}, FAST, folder=folder)
    assert not first.failed
    case = first.cases[0]
    npz = folder / case.folder_name / "result.npz"
    npz.write_bytes(npz.read_bytes()[:100])                 # truncated
    r = subprocess.run([sys.executable, "-m", "femhotspot.cli", "export", str(npz),
                        "--out", str(tmp_path / "ex")], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and "damaged" in r.stderr and "Traceback" not in r.stderr
    (folder / first.cases[1].folder_name / "case.json").write_text("{not json")
    again = sweep({"up": [200.0, 300.0]}, FAST, folder=folder)
    assert not any(again.records[c.key]["reused"] for c in again.cases)
    fh.WaveResult.load(npz)                                  # whole again


def test_model_failures_are_final_and_the_same_serial_or_pooled(tmp_path):
    bad = apply_overrides(FAST, ["bulk.max_nfev=200"])      # a deterministic failure
    serial = sweep({"up": [200.0, 300.0]}, bad)
    pooled = sweep({"up": [200.0, 300.0]}, bad, executor=2)
    for res in (serial, pooled):
        assert len(res.model_failures) == 2 and not res.lost
    assert [serial.records[c.key]["error"] for c in serial.cases] == \
        [pooled.records[c.key]["error"] for c in pooled.cases]
    folder = tmp_path / "sw"
    sweep({"up": [200.0]}, bad, folder=folder)
    again = sweep({"up": [200.0]}, bad, folder=folder)
    assert again.records[again.cases[0].key]["reused"]     # not retried: it is final


def test_unguarded_script_with_a_pool_raises_with_the_cause(tmp_path):
    """The README tour pasted into a script without the __main__ guard: the spawned
    workers re-import it and die; the sweep says so instead of returning NaN rows."""
    script = tmp_path / "tour.py"
    script.write_text(
        "from femhotspot.config import RunConfig, apply_overrides\n"
        "from femhotspot.studies.sweep import sweep\n"
        "sweep({'up': [200.0, 300.0]}, apply_overrides(RunConfig(), ['hotspot.nr=20']),\n"
        "      executor=2)\n")
    r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode != 0
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("femhotspot.errors.SweepLostError: sweep: all 2 cases"), last
    assert "BrokenProcessPool" in last and 'if __name__ == "__main__":' in last
    assert str(script) in last
    # a worker that reaches the re-imported sweep stops at its first line with one line
    # of its own, before that sweep makes a pool: no multiprocessing traceback, and no
    # semaphores for the resource tracker to report leaked after the parent's error
    # (one or both say so: the parent may stop the second while it still imports)
    assert r.stderr.count("sweep was called while this process-pool worker started") >= 1
    assert "bootstrapping phase" not in r.stderr and "leaked" not in r.stderr


def test_a_worker_starting_a_sweep_stops_before_it_makes_a_pool(monkeypatch):
    """The worker-side half of the guard above, in this process: while multiprocessing
    says the process is a starting worker, sweep stops before any pool exists."""
    import multiprocessing

    made = []
    monkeypatch.setattr(cf, "ProcessPoolExecutor", lambda *a, **k: made.append(a))
    monkeypatch.setattr(multiprocessing.current_process(), "_inheriting", True,
                        raising=False)
    with pytest.raises(SystemExit, match=r"sweep was called while this process-pool "
                                         r"worker started.*__name__ == \"__main__\""):
        sweep({"up": [200.0, 300.0]}, FAST, executor=2)
    with pytest.raises(SystemExit, match="a study on a process pool was called"):
        make_executor(2)
    assert made == []


def test_ctrl_c_to_a_pooled_sweep_is_one_message_and_a_prompt_exit(tmp_path):   # FT09
    """Ctrl-C reaches the whole process group: the workers leave it to the sweep, which
    stops them; no worker tracebacks, exit 130 within seconds, the folder resumable."""
    folder = tmp_path / "sw"
    p = subprocess.Popen([sys.executable, "-m", "femhotspot.cli", "sweep", "--quiet",
                          "--out", str(folder), "--up", "150:600:8", "--workers", "2",
                          *SLOW], cwd=tmp_path, env=SLOW_ENV, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, start_new_session=True)
    workers = wait_for(lambda: children(p.pid) if len(children(p.pid)) == 2 else None, 60)
    assert workers
    time.sleep(1.0)                           # the workers are inside their cases
    t0 = time.monotonic()
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert time.monotonic() - t0 < 30
    assert p.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert "rerun the same command to resume" in err
    assert wait_for(lambda: not any(alive(w) for w in workers), 20)


class PacedExecutor(cf.Executor):
    """Futures that complete one after another, ``pace`` seconds apart, with the record
    of a finished case: a pool of slow cases, whose timing is the test's alone."""

    def __init__(self, pace: float, record: dict):
        self.pace, self.record, self.n = pace, record, 0

    def submit(self, fn, *args, **kwargs):
        import threading

        self.n += 1
        fut = cf.Future()
        threading.Timer(self.pace * self.n, fut.set_result, (dict(self.record),)).start()
        return fut


def test_cases_minutes_apart_are_not_a_silence_after_each(monkeypatch):
    """Cases that take long (a run to detonation: minutes) finish long apart: the
    sweep says a silence once, before the first finishes, and not after each of the
    others, which come no later than twice the longest wait so far."""
    import warnings

    from femhotspot.studies import sweep as sw

    record = sw.run_case(FAST.to_dict())
    assert record["status"] == "ok"
    monkeypatch.setattr(sw, "QUIET_NOTE", 0.3)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        res = sweep({"up": [200.0, 250.0, 300.0, 350.0]}, FAST,
                    executor=PacedExecutor(1.0, record), stall_timeout=30.0)
    notes = [str(w.message) for w in seen if "no case has finished" in str(w.message)]
    assert len(notes) == 1 and "(4 pending)" in notes[0], notes
    assert len(res.records) == 4


def test_a_long_silence_is_said_while_the_sweep_waits(monkeypatch):          # DK03
    from femhotspot.studies import sweep as sw

    monkeypatch.setattr(sw, "QUIET_NOTE", 0.5)
    with pytest.warns(RuntimeWarning, match=r"no case has finished for \d+ s \(2 pending\); "
                                            r"waiting up to stall_timeout = 2 s"):
        with pytest.raises(SweepLostError):
            sweep({"up": [200.0, 300.0]}, FAST, executor=NeverExecutor(), stall_timeout=2.0)
