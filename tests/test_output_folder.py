"""Output folders that appear while a command runs are never replaced without --force
(TRIALS LD01, LD03, LD04, LD11): the commit looks again, under a lock, and keeps this
run's output beside the folder it found."""

import subprocess
import sys
import textwrap

import pytest

from femhotspot.cli import main
from femhotspot.errors import InputError
from femhotspot.files import OutputFolder


def test_a_folder_made_during_the_run_is_kept_and_the_output_set_aside(tmp_path):
    out = tmp_path / "res"
    with pytest.raises(InputError, match="appeared while this run was computing") as ei:
        with OutputFolder(out) as tmp:
            (tmp / "summary.json").write_text("{}")
            out.mkdir()                                   # the user, meanwhile
            (out / "notes.txt").write_text("my notes")
    assert (out / "notes.txt").read_text() == "my notes"
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    kept = [p for p in tmp_path.iterdir() if p.name.startswith("res-")]
    assert len(kept) == 1 and (kept[0] / "summary.json").read_text() == "{}"
    assert str(kept[0]) in str(ei.value)
    # nothing hidden left behind
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_an_empty_folder_made_during_the_run_is_not_replaced_either(tmp_path):
    out = tmp_path / "res"
    with pytest.raises(InputError, match="not replaced without --force"):
        with OutputFolder(out) as tmp:
            (tmp / "a").write_text("x")
            out.mkdir()
    assert list(out.iterdir()) == []


def test_force_replaces_what_appeared(tmp_path):
    out = tmp_path / "res"
    with OutputFolder(out, force=True) as tmp:
        (tmp / "a").write_text("new")
        out.mkdir()
        (out / "old.txt").write_text("old")
    assert sorted(p.name for p in out.iterdir()) == ["a"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]


def test_cli_refuses_at_commit_with_exit_2_and_keeps_the_users_file(tmp_path, monkeypatch,
                                                                    capsys):
    """LD11 through a command: the user's folder and notes survive, exit 2."""
    import femhotspot.plot as plot

    out = tmp_path / "h"
    real = plot.hugoniot_figure

    def figure_then_user_mkdir(*args, **kwargs):
        real(*args, **kwargs)
        out.mkdir()
        (out / "notes.txt").write_text("notes")

    monkeypatch.setattr(plot, "hugoniot_figure", figure_then_user_mkdir)
    assert main(["hugoniot", "--n", "20", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "appeared while this run was computing" in err and "--force" in err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    kept = [p for p in tmp_path.iterdir() if p.name.startswith("h-")]
    assert len(kept) == 1 and (kept[0] / "hugoniot.csv").stat().st_size > 0


def test_eight_writers_into_one_folder_one_wins_seven_are_told(tmp_path):
    """LD01/LD03/LD04: eight processes that all found the folder absent and commit at
    once: one folder, one success, seven refusals, and no output lost."""
    go = tmp_path / "go"
    code = textwrap.dedent(f"""
        import os, sys, time
        from femhotspot.files import OutputFolder
        from femhotspot.errors import InputError
        try:
            with OutputFolder({str(tmp_path / 'same')!r}) as tmp:
                (tmp / "who").write_text(str(os.getpid()))
                t0 = time.monotonic()
                while not os.path.exists({str(go)!r}):
                    if time.monotonic() - t0 > 60:
                        sys.exit(9)
                    time.sleep(0.005)
        except InputError as exc:
            print(exc)
            sys.exit(2)
    """)
    procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(8)]
    # every writer is past its start check (its temporary folder exists) before any commits
    import time

    t0 = time.monotonic()
    while len(list(tmp_path.glob(".same.*.partial"))) < 8:
        assert time.monotonic() - t0 < 60, "the writers did not start"
        time.sleep(0.01)
    go.write_text("")
    codes = [p.wait(timeout=60) for p in procs]
    assert sorted(codes) == [0] + [2] * 7
    winner = (tmp_path / "same" / "who").read_text()
    kept = sorted(p for p in tmp_path.iterdir() if p.name.startswith("same-"))
    assert len(kept) == 7
    assert len({(k / "who").read_text() for k in kept} | {winner}) == 8
    assert not list(tmp_path.glob(".same.*"))
