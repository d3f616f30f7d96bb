"""Issue 10: hostile input and interrupted runs leave the old state or the new one."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import femhotspot as fh
from femhotspot.cli import main


def cli(*args, cwd=None, timeout=120):
    return subprocess.run([sys.executable, "-m", "femhotspot.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)


# ----------------------------------------------------------------- regimes
@pytest.mark.parametrize("D", [500.0, 550.0])
def test_elastic_only_end_state_is_a_single_viscoelastic_wave(D):
    es = fh.end_state(D=D)
    assert es.regime == "elastic" and len(es.roots) == 1 and es.phit == 0.81
    w = fh.solve_wave(D=D, grain="fem", nr=30)      # ends, and quickly (was > 10 min)
    assert math.isclose(w.phi[-1], es.phi, rel_tol=1e-6)
    assert np.all(w.phit == 0.81)
    assert w.summary()["T_peak"] < 520.0


def test_slow_piston_drives_the_elastic_wave_below_the_yield_speed():
    es = fh.end_state(up=5.0)
    assert es.regime == "elastic" and math.isclose(es.up, 5.0, rel_tol=1e-9)
    assert es.phit == 0.81 and es.D < fh.minimum_wave_speed(0.81)
    assert fh.end_state(up=50.0).regime == "two-wave"
    with pytest.raises(fh.InputError, match="two-wave"):
        fh.solve_wave(up=50.0)


def test_no_steady_wave_at_all_is_refused_with_its_reason():
    with pytest.raises(fh.InputError, match="no steady compaction wave"):
        fh.end_state(D=500.0, phi0=0.95)


@pytest.mark.parametrize("D", [2766.765, 2766.77, 2767.0, 2767.5])
def test_waves_just_above_csonic_are_continuous_with_those_below(D):
    below = fh.solve_wave(D=2766.0)
    w = fh.solve_wave(D=D)
    assert w.supersonic and np.all(np.isfinite(w.phi))
    assert math.isclose(w.phi[-1], fh.end_state(D=D).phi, rel_tol=1e-7)
    assert abs(w.zone_length - below.zone_length) < 0.02 * below.zone_length


def test_bulk_solve_has_an_evaluation_budget():
    with pytest.raises(fh.IntegrationError, match="bulk.max_nfev = 500"):
        fh.solve_wave(D=748.2, bulk=fh.BulkNumerics(max_nfev=500))


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize("args, match", [
    (["hugoniot", "--n", "0", "--out", "h"], "at least 2"),
    (["hugoniot", "--D-max", "inf", "--out", "h"], "D_max"),
    (["sweep", "--up", "200,300", "--workers", "0", "--out", "s"], "--workers 0"),
    (["endstate", "--D", "1e-300"], "D must be a finite speed"),
    (["run", "--set", "hotspot.model=nonsense", "--out", "r"], "hotspot.model"),
    (["run", "--set", "solid.eos=hays", "--out", "r"], "did you mean 'hayes'"),
    (["run", "--set", "solid.c0=2000", "--out", "r"], "mie-gruneisen"),
    ([], "no command given"),
])
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, args, match):
    r = cli(*args, cwd=tmp_path)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert match in r.stderr
    assert "Traceback" not in r.stderr
    assert not any(p.name in ("h", "s", "r") for p in tmp_path.iterdir())


def test_none_is_a_word_where_it_is_a_choice(tmp_path):
    out = tmp_path / "bulkonly"
    assert main(["run", "--D", "3500", "--set", "hotspot.model=none", "--out", str(out),
                 "--quiet", "--no-figures"]) == 0
    assert json.loads((out / "summary.json").read_text())["summary"]["D"] == 3500.0
    cfg = fh.load_config(overrides=["wave.D=none", "wave.up=200"])
    assert cfg.wave.D is None and cfg.wave.up == 200.0


def test_fit_refuses_fractions_outside_0_1(tmp_path):
    from femhotspot.studies.quasistatic import fit_intergranular_stress

    with pytest.raises(fh.InputError, match=r"phi\[2\] = 1.5"):
        fit_intergranular_stress([0.7, 0.8, 1.5, 0.9], [1e5, 2e5, 3e5, 4e5])


def test_numerical_failures_exit_3_not_2(tmp_path, monkeypatch, capsys):
    import importlib

    solve_mod = importlib.import_module("femhotspot.solve")

    def boom(*a, **k):
        raise ValueError("f(a) and f(b) must have different signs")   # what brentq says

    monkeypatch.setattr(solve_mod, "integrate_bulk", boom)
    assert main(["run", "--out", str(tmp_path / "x"), "--quiet"]) == 3
    assert "numerical failure: ValueError" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


# --------------------------------------------------------- folders, signals
def test_out_must_not_be_the_current_folder(tmp_path):
    (tmp_path / "keep.txt").write_text("mine")
    for target in (".", str(tmp_path)):
        r = cli("run", "--out", target, "--force", "--quiet", cwd=tmp_path)
        assert r.returncode == 2 and "current folder" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]
    assert not (tmp_path.parent / "summary.json").exists()


def test_sigterm_during_run_leaves_nothing_and_says_so(tmp_path):
    # a run long enough to be killed mid-way (fine radial grid), then SIGTERM
    p = subprocess.Popen([sys.executable, "-m", "femhotspot.cli", "run", "--quiet",
                          "--set", "hotspot.nr=3000", "--out", "out"], cwd=tmp_path,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # the folder appears when the solve is done and the writing starts: on a loaded
    # machine with numba's cache cold (a fresh checkout) that took over 60 s; wait for
    # it or for the process to end, whichever comes first, up to 10 min
    deadline = time.monotonic() + 600
    while (time.monotonic() < deadline and p.poll() is None
           and not list(tmp_path.glob(".out.*.partial"))):
        time.sleep(0.05)
    assert list(tmp_path.glob(".out.*.partial")), (
        "the run never started writing" if p.poll() is None
        else f"the run ended (exit {p.returncode}) before it was seen writing")
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143 and "terminated" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("signal_exc, code, word", [("_Terminated", 143, "terminated"),
                                                     ("KeyboardInterrupt", 130, "interrupted")])
def test_signal_inside_a_writers_cleanup_is_reported_as_the_signal(
        tmp_path, monkeypatch, capsys, signal_exc, code, word):
    # The CI failure of the test above: SIGTERM landed while numpy's savez closed a
    # zip member, and ZipFile.close raised ValueError from its finally clause with the
    # signal as __context__; the CLI reported a numerical failure (exit 3).
    import femhotspot.cli as fcli
    import femhotspot.io as fio

    interruption = getattr(fcli, signal_exc, None) or KeyboardInterrupt

    def export_hit_by_signal(result, tmp, *args, **kwargs):
        (tmp / "result.npz").write_bytes(b"half")
        try:
            raise interruption
        finally:
            raise ValueError("Can't close the ZIP file while there is an open writing "
                             "handle on it.")

    monkeypatch.setattr(fio, "export_result", export_hit_by_signal)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", "--no-figures", "--out", "out"]) == code
    err = capsys.readouterr().err
    assert word in err and "numerical failure" not in err
    assert list(tmp_path.iterdir()) == []


def test_sigterm_swallowed_by_a_library_is_still_reported_as_terminated(
        tmp_path, monkeypatch, capsys):
    import femhotspot.io as fio

    def export_whose_library_rewraps(result, tmp, *args, **kwargs):
        (tmp / "result.npz").write_bytes(b"half")
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)           # the handler raises before this ends
        except BaseException:
            raise RuntimeError("writer failed") from None

    monkeypatch.setattr(fio, "export_result", export_whose_library_rewraps)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", "--no-figures", "--out", "out"]) == 143
    assert "terminated" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []

    def export_that_fails(result, tmp, *args, **kwargs):
        raise RuntimeError("writer failed")

    monkeypatch.setattr(fio, "export_result", export_that_fails)   # no signal this time
    assert main(["run", "--quiet", "--no-figures", "--out", "out"]) == 3
    assert "numerical failure: RuntimeError: writer failed" in capsys.readouterr().err


def test_next_run_cleans_what_a_killed_run_left(tmp_path):
    from femhotspot.io import OutputFolder

    # a leftover of a SIGKILLed run: its pid no longer exists
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".out.{dead.pid}.abc.partial"
    stale.mkdir()
    (stale / "result.npz").write_bytes(b"half")
    live = tmp_path / f".out.{os.getpid()}.xyz.partial"     # a live writer: kept
    live.mkdir()
    with OutputFolder(tmp_path / "out") as tmp:
        (tmp / "f").write_text("x")
    assert not stale.exists() and live.exists()
    assert (tmp_path / "out" / "f").read_text() == "x"
    live.rmdir()


def test_kill_mid_commit_keeps_old_or_new(tmp_path):
    from femhotspot.io import OutputFolder

    out = tmp_path / "out"
    with OutputFolder(out) as tmp:
        (tmp / "v").write_text("old")

    class Boom(Exception):
        pass

    with pytest.raises(Boom), OutputFolder(out, force=True) as tmp:
        (tmp / "v").write_text("new")
        raise Boom
    assert (out / "v").read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
    assert Path(out).is_dir()


def test_every_solve_has_a_wall_time_budget():
    with pytest.raises(fh.IntegrationError, match="bulk.max_seconds"):
        fh.solve_wave(D=748.2, bulk=fh.BulkNumerics(max_seconds=1e-9))
    with pytest.raises(fh.NumericalError, match="hotspot.max_seconds"):
        fh.solve_wave(D=748.2, grain="fem", nr=30,
                      hotspot=fh.HotspotNumerics(max_seconds=1e-9))


def test_sigterm_swallowed_where_python_ignores_exceptions_is_still_reported(
        tmp_path, monkeypatch, capsys):
    """SG01: a SIGTERM whose exception lands in a GC callback is printed as 'Exception
    ignored' and lost; the run then completes.  The command says it was terminated,
    and that its output is complete."""
    import femhotspot.io as fio

    real = fio.export_result

    def export_then_signal_swallowed(*args, **kwargs):
        out = real(*args, **kwargs)
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
        except BaseException:
            pass                     # as the interpreter does in a weakref callback
        return out

    monkeypatch.setattr(fio, "export_result", export_then_signal_swallowed)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--quiet", "--no-figures", "--out", "out"]) == 143
    err = capsys.readouterr().err
    assert "terminated" in err and "written whole" in err
    assert (tmp_path / "out" / "summary.json").exists()


def _cli_without_numba(tmp_path, *args, env_extra=None):
    """Run the CLI with an importable-but-broken numba (a stand-in package that raises
    ImportError), as on a machine where numba did not install."""
    fake = tmp_path / "fake"
    (fake / "numba").mkdir(parents=True, exist_ok=True)
    (fake / "numba" / "__init__.py").write_text("raise ImportError('simulated: no numba')\n")
    env = {**os.environ, **(env_extra or {})}
    env["PYTHONPATH"] = os.pathsep.join([str(fake), env.get("PYTHONPATH", "")])
    return subprocess.run([sys.executable, "-m", "femhotspot.cli", *args], cwd=tmp_path,
                          env=env, capture_output=True, text=True, timeout=120)


def test_missing_numba_is_said_in_one_line(tmp_path):
    r = _cli_without_numba(tmp_path, "endstate", "--up", "300")
    assert r.returncode == 0, r.stderr
    notes = [ln for ln in r.stderr.splitlines() if "numba" in ln]
    assert len(notes) == 1 and "simulated: no numba" in notes[0]
    assert "numpy path" in notes[0] and "pip install numba" in notes[0]
    # switched off on purpose, or --quiet: no note
    off = _cli_without_numba(tmp_path, "endstate", "--up", "300",
                             env_extra={"FEMHOTSPOT_NUMBA": "0"})
    quiet = _cli_without_numba(tmp_path, "run", "--up", "300", "--quiet", "--no-figures",
                               "--out", str(tmp_path / "out"))
    assert quiet.returncode == 0, quiet.stderr
    assert "numba" not in off.stderr and "numba" not in quiet.stderr
