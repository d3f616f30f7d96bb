"""README stays true: its tour runs, its commands are the ones CI and users run."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _block_after(marker):
    m = re.search(re.escape(marker) + r"\s*```bash\n(.*?)\n```", README, re.S)
    assert m, marker
    return m.group(1).strip()


def test_newcomer_commands():
    main_cmd = _block_after("<!-- main-command -->")
    test_cmd = _block_after("<!-- test-command -->")
    assert main_cmd.endswith("femhotspot run") and "pip install -e ." in main_cmd
    assert test_cmd.endswith("python -m pytest") and "pip install -e '.[test]'" in test_cmd
    ci = (ROOT / ".ci" / "run").read_text()
    assert "<!-- test-command -->" in ci        # CI runs exactly that line


def test_python_tour_runs(tmp_path, monkeypatch):
    code = re.search(r"```python\n(.*?)\n```", README, re.S).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "wave.npz").exists() and (tmp_path / "soft.toml").exists()
