"""The data flows one way: no module imports one above it (lazy imports included)."""

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "femhotspot"

#: Bottom to top.  A module may import its own layer or any layer below.
LAYERS = [
    ["errors", "_version", "_jit"],
    ["_fields", "files"],
    ["eos", "kinetics"],
    ["params"],
    ["checks", "compaction", "scaling", "config"],
    ["rayleigh", "localization", "grain"],
    ["endstate"],
    ["hugoniot", "bulk", "_bulk_kernel"],
    ["coupling", "transient", "ignition"],
    ["result"],
    ["solve", "compare", "quasistatic"],
    ["io", "plot"],
    ["sweep", "threshold"],
    ["cli", "__init__"],
]
LEVEL = {name: i for i, layer in enumerate(LAYERS) for name in layer}


def _top(module_path: Path) -> str:
    rel = module_path.relative_to(PKG)
    return rel.parts[0].removesuffix(".py")


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    pkg_parts = path.relative_to(PKG).parts[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level > 0:
            base = list(pkg_parts[: len(pkg_parts) - (node.level - 1)])
            target = base + (node.module.split(".") if node.module else [])
            if target:
                yield target[0], node.lineno
            else:      # "from . import x": a module, or a name of the package itself
                for alias in node.names:
                    yield (alias.name if alias.name in LEVEL else "__init__"), node.lineno


def test_no_upward_imports():
    bad = []
    for path in PKG.rglob("*.py"):
        me = _top(path)
        assert me in LEVEL, f"{me} has no layer in tests/test_layers.py"
        for target, line in _imports(path):
            if target == me:
                continue
            assert target in LEVEL, f"{path}:{line} imports unknown {target}"
            if LEVEL[target] > LEVEL[me]:
                bad.append(f"{path.relative_to(PKG)}:{line} {me} -> {target}")
    assert not bad, "upward imports:\n" + "\n".join(bad)
