"""The data flows one way: no module imports one above it (lazy imports included)."""

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "femhotspot"

#: Packages whose modules sit on different layers: a module of one is named
#: "package.module" here; every other package is one unit.
SPLIT = ("material", "steady", "studies")

#: Bottom to top.  A module may import its own layer or any layer below.  The folders:
#: material/ and eos/ (shared physics), grain/ (the radial grain models and the single
#: hot spot), steady/ and transient/ (the two solvers), studies/ (many runs), and the
#: faces (config, io, plot, cli) at the top level.
LAYERS = [
    ["errors", "_version", "_jit", "_deprecate", "material", "steady", "studies"],
    ["_fields", "files"],
    ["eos", "material.kinetics", "material.sizes", "material.pores"],
    ["material.params"],
    ["checks", "material.compaction", "material.scaling", "config"],
    ["steady.rayleigh", "material.localization", "grain"],
    ["steady.endstate", "steady._endstate_kernel"],
    ["steady.hugoniot", "steady.bulk", "steady._bulk_kernel", "steady._bdf_kernel"],
    ["steady.twowave"],
    ["steady.coupling", "transient"],
    ["steady.result"],
    ["steady.solve", "steady.bed", "studies.compare", "studies.quasistatic"],
    ["io", "plot"],
    ["studies.observations", "studies.workers", "studies.records", "studies.posterior"],
    ["studies.sweep", "studies.threshold", "studies.calibrate", "studies.sensitivity"],
    ["cli", "_compat", "__init__"],
]
LEVEL = {name: i for i, layer in enumerate(LAYERS) for name in layer}


def _unit(parts) -> str:
    """Layer unit of a module given by its parts under femhotspot/."""
    parts = list(parts)
    if parts and parts[-1] == "__init__":
        parts = parts[:-1] or ["__init__"]
    if parts[0] in SPLIT and len(parts) > 1:
        return f"{parts[0]}.{parts[1]}"
    return parts[0]


def _top(module_path: Path) -> str:
    rel = module_path.relative_to(PKG).with_suffix("")
    return _unit(rel.parts)


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    pkg_parts = path.relative_to(PKG).parts[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level > 0:
            base = list(pkg_parts[: len(pkg_parts) - (node.level - 1)])
            target = base + (node.module.split(".") if node.module else [])
            if target and not (target[0] in SPLIT and len(target) == 1):
                yield _unit(target), node.lineno
            else:      # "from . import x" / "from .steady import x": a module, or a name
                for alias in node.names:
                    name = _unit(target + [alias.name]) if target else alias.name
                    yield (name if name in LEVEL else "__init__"), node.lineno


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


def test_no_private_names_across_modules():
    """A module imports no other module's private names (private modules are fine:
    ``from . import _kernel``); what is shared is public in its module."""
    bad = []
    for path in PKG.rglob("*.py"):
        tree = ast.parse(path.read_text())
        pkg_dir = path.parent
        for node in ast.walk(tree):
            if not (isinstance(node, ast.ImportFrom) and node.level > 0):
                continue
            base = pkg_dir
            for _ in range(node.level - 1):
                base = base.parent
            target = base.joinpath(*(node.module.split(".") if node.module else []))
            for alias in node.names:
                if not alias.name.startswith("_") or alias.name == "__version__":
                    continue
                if (target / f"{alias.name}.py").exists() or (target / alias.name).is_dir():
                    continue        # a (private) module of that package
                bad.append(f"{path.relative_to(PKG)}:{node.lineno} imports {alias.name}")
    assert not bad, "private names imported across modules:\n" + "\n".join(bad)
