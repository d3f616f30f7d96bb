"""Every example script runs (at small size) and writes its figures."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted(p for p in (Path(__file__).resolve().parents[1] / "examples").glob("*.py")
                  if not p.name.startswith("_"))


def test_examples_exist():
    names = {p.stem for p in EXAMPLES}
    assert {"hugoniot_loci", "subsonic_wave_106ms", "supersonic_wave_1053ms",
            "melting_effect", "fe_versus_fd"} <= names


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs_small(script, tmp_path):
    r = subprocess.run([sys.executable, str(script), "--small", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    figs = list(tmp_path.glob("*.png"))
    assert figs and all(f.stat().st_size > 5000 for f in figs)
