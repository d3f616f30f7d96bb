"""The code base stays ruff clean (the linter is part of the test extra)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.skip("ruff is not installed (pip install -e '.[test]')")
    targets = [p for p in ("femhotspot", "tests", "examples", "benchmarks") if (ROOT / p).exists()]
    r = subprocess.run([ruff, "check", *targets], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


#: The rooms stay of one purpose: no module of the package over this many lines, no
#: function whose body (its docstring aside) is over this many.
MODULE_LINES, FUNCTION_LINES = 800, 100


def test_modules_and_functions_stay_a_readable_size():
    import ast

    long_modules, long_functions = [], []
    for path in sorted((ROOT / "femhotspot").rglob("*.py")):
        src = path.read_text()
        rel = path.relative_to(ROOT).as_posix()
        if src.count("\n") > MODULE_LINES:
            long_modules.append(f"{rel}: {src.count(chr(10))} lines")
        for node in ast.walk(ast.parse(src)):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            body = node.body
            if (isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):
                body = body[1:]
            if body and body[-1].end_lineno - body[0].lineno + 1 > FUNCTION_LINES:
                long_functions.append(f"{rel}: {node.name}, "
                                      f"{body[-1].end_lineno - body[0].lineno + 1} lines")
    assert not long_modules, f"modules over {MODULE_LINES} lines: {long_modules}"
    assert not long_functions, f"function bodies over {FUNCTION_LINES} lines: {long_functions}"


def test_the_suite_order_names_what_exists():
    """tests/conftest.py's FIRST (the costly units the two test processes take first)
    names test files and xdist groups that exist: a renamed one would silently fall
    back to the collection's order and the kernels' double compilation."""
    import re

    from conftest import FIRST

    tests = ROOT / "tests"
    groups = {m for f in tests.glob("test_*.py")
              for m in re.findall(r"xdist_group\(\"([^\"]+)\"\)", f.read_text())}
    for key in FIRST:
        if key.startswith("group:"):
            assert key[6:] in groups, key
        else:
            assert (ROOT / key).is_file(), key
