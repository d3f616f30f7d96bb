"""Old module paths stay importable: ``femhotspot.bulk`` is ``femhotspot.steady.bulk``.

The modules moved into :mod:`femhotspot.material`, :mod:`femhotspot.steady`,
:mod:`femhotspot.studies` and :mod:`femhotspot.grain` (the layout by solver).  Code that
imported them by their old paths (``from femhotspot.bulk import integrate_bulk``,
``import femhotspot.sweep``, pickles of results) keeps working: a meta-path finder
answers each old name with the module itself (one module object under two names, so
private names and monkeypatching behave as before), not with a copy.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
from types import ModuleType

#: old name -> new name, both under ``femhotspot.``
MOVED: dict[str, str] = {
    "params": "material.params", "compaction": "material.compaction",
    "localization": "material.localization", "kinetics": "material.kinetics",
    "scaling": "material.scaling",
    "rayleigh": "steady.rayleigh", "endstate": "steady.endstate",
    "hugoniot": "steady.hugoniot", "bulk": "steady.bulk",
    "_bulk_kernel": "steady._bulk_kernel", "coupling": "steady.coupling",
    "result": "steady.result", "solve": "steady.solve",
    "sweep": "studies.sweep", "threshold": "studies.threshold",
    "compare": "studies.compare", "quasistatic": "studies.quasistatic",
    "ignition": "grain.ignition",
}


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds ``femhotspot.<old>`` and loads it as ``femhotspot.<new>``."""

    def find_spec(self, fullname, path=None, target=None):
        pkg, _, name = fullname.partition(".")
        if pkg != "femhotspot" or name not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec) -> ModuleType:
        name = spec.name.partition(".")[2]
        module = importlib.import_module("femhotspot." + MOVED[name])
        pkg = sys.modules["femhotspot"]
        # the import system will bind femhotspot.<name> to the module after this; keep a
        # public function of that name (none today beyond those install() handles)
        if callable(getattr(pkg, name, None)) and not isinstance(getattr(pkg, name),
                                                                   ModuleType):
            raise ImportError(f"femhotspot.{name} is a function of the API; import the "
                              f"module as femhotspot.{MOVED[name]}")
        return module

    def exec_module(self, module: ModuleType) -> None:
        """Nothing: the module ran under its new name."""


def install() -> None:
    """Register the old names of the modules already loaded, and put the finder on
    ``sys.meta_path`` once (for the others, loaded on first use).

    A loaded module is registered directly, so that importing it by its old name later
    does not rebind the package's attribute of that name: ``femhotspot.solve`` and
    ``femhotspot.hugoniot`` are functions of the public API, as they were before the
    move (the import system sets the parent's attribute when it *loads* a submodule).
    """
    pkg = sys.modules["femhotspot"]
    for old, new in MOVED.items():
        mod = sys.modules.get("femhotspot." + new)
        if mod is not None:
            sys.modules.setdefault("femhotspot." + old, mod)
            if not hasattr(pkg, old):
                setattr(pkg, old, mod)
    if not any(isinstance(f, _Alias) for f in sys.meta_path):
        # first: the moved names must not be found as stale files of an older install
        sys.meta_path.insert(0, _Alias())
