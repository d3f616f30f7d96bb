"""A newcomer's first run: the minute numba spends compiling is announced, once, on a
terminal's stderr (never on stdout, which may be JSON, nor on a captured stderr), and
not when the kernels come from numba's disk cache."""

import json
import os
import pty
import select
import subprocess
import sys

import pytest

from femhotspot._jit import COMPILE_NOTE, HAVE_NUMBA, compile_notice

needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="needs numba")


def _function(module: str):
    def f(x):
        return x + 1.0

    f.__module__ = module
    return f


@needs_numba
def test_the_first_compiled_kernel_of_the_package_is_announced_once():
    import numba

    calls = []
    with compile_notice(lambda: calls.append(1)):
        numba.njit(_function("elsewhere.kernels"))(1.0)
        assert calls == []                  # another package's kernel does not count
        numba.njit(_function("femhotspot.grain.new_kernel"))(1.0)
        numba.njit(_function("femhotspot.steady.other"))(1.0)
    assert calls == [1]
    numba.njit(_function("femhotspot.after"))(1.0)   # outside the block: no listener
    assert calls == [1]


def _on_a_terminal(cmd, env):
    """Run ``cmd`` with its stderr on a pseudo-terminal: (returncode, stdout, stderr)."""
    master, slave = pty.openpty()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=slave, env=env)
    os.close(slave)
    err = b""
    while True:
        ready, _, _ = select.select([master], [], [], 300)
        if not ready:
            p.kill()
            raise AssertionError("no output from the command in 300 s")
        try:
            chunk = os.read(master, 4096)
        except OSError:                    # EIO: the child closed its end
            chunk = b""
        if not chunk:
            break
        err += chunk
    out = p.stdout.read().decode()
    p.wait(timeout=60)
    os.close(master)
    return p.returncode, out, err.decode().replace("\r\n", "\n")


@needs_numba
def test_the_command_line_says_when_it_compiles_and_not_when_it_is_cached(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    cmd = [sys.executable, "-m", "femhotspot.cli", "endstate", "--up", "300", "--json"]
    rc, out, err = _on_a_terminal(cmd, env)
    assert rc == 0, err
    assert err.count(COMPILE_NOTE) == 1
    cold = json.loads(out)
    assert cold["up"] == pytest.approx(300.0)          # stdout stays JSON
    rc, out, err = _on_a_terminal(cmd, env)
    assert rc == 0, err
    assert COMPILE_NOTE not in err
    assert json.loads(out) == cold
    # a captured stderr (a log, a script) gets nothing new, compiling or not
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "another-cache")
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0 and r.stderr == ""
    assert json.loads(r.stdout) == cold
