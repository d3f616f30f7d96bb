"""Grain-scale heat conduction with isothermal melting in the localization sphere.

Two interchangeable radial discretizations share one interface
(:class:`~femhotspot.grain.base.RadialModel`): :mod:`.fem` (scikit-fem Lagrange P1/P2
elements with the spherical weight r^2) and :mod:`.fd` (the thesis' finite-difference
method of lines).  :mod:`.enthalpy` is the single place that maps enthalpy to
temperature and liquid fraction.
"""

from .base import RadialModel
from .enthalpy import Enthalpy
from .fd import FiniteDifference
from .fem import FiniteElement, load_mesh, make_mesh

__all__ = ["Enthalpy", "RadialModel", "FiniteElement", "FiniteDifference", "make_mesh",
           "load_mesh", "build", "grain_settings"]


def grain_settings(model: RadialModel) -> dict:
    """The ``hotspot`` settings that describe a radial model object.

    ``model`` is "fem" (with its element) for a :class:`FiniteElement`, "fd" (with
    ``variant = "listing"`` for the listing's copy) for a :class:`FiniteDifference`,
    and "custom" for any other :class:`RadialModel`; ``nr`` is its cell count.  The
    configuration records these; the object itself is what the solver marches (a
    rerun from the configuration file builds a model from them, so a custom model or
    mesh must be passed again).
    """
    if isinstance(model, FiniteElement):
        return {"model": "fem", "element": f"P{model.p}", "nr": int(model.ncells)}
    if isinstance(model, FiniteDifference):
        return {"model": "fd", "nr": int(model.ncells),
                "variant": "listing" if model.listing else "corrected"}
    if isinstance(model, RadialModel):
        return {"model": "custom", "nr": max(int(model.ncells), 2)}
    raise TypeError(f"not a radial model: {type(model).__name__}")


#: Assembled finite-element models by their arguments (scikit-fem's assembly is ~1.3 ms
#: of a ~17 ms coupled wave, and a sweep or a threshold search builds the same grid for
#: every run); :func:`build` hands out shallow copies.
_BUILT: dict[tuple, RadialModel] = {}


def build(model: str, nr: int, element: str = "P1", mesh: str = "uniform",
          grading: float = 2.0, variant: str = "corrected") -> RadialModel:
    """Radial discretization of the unit sphere 0 <= r/r0 <= 1 by name.

    A finite-element model is assembled once per (nr, element, mesh, grading) in a
    process; each call returns a shallow copy of it (its own counters; the assembled
    matrices, which no solver changes in place, shared)."""
    import copy

    from ..errors import InputError

    if model == "fem":
        key = (nr, element, mesh, float(grading))
        if key not in _BUILT:
            if len(_BUILT) >= 64:
                _BUILT.clear()
            _BUILT[key] = FiniteElement(make_mesh(mesh, nr, grading), element)
        return copy.copy(_BUILT[key])
    if model == "fd":
        if mesh != "uniform":
            raise InputError(f"hotspot.mesh = {mesh!r}: the finite-difference model (the "
                             "thesis' method of lines) runs on a uniform grid only; use "
                             "mesh = 'uniform' or model = 'fem'")
        return FiniteDifference(nr, listing=variant == "listing")
    if model == "custom":
        raise InputError("hotspot.model = 'custom' names a radial model object: pass the "
                         "object (solve_wave(grain=model), solve_piston(grain=model)), or "
                         "use 'fem' or 'fd'")
    raise InputError(f"hotspot.model = {model!r} is not a grain model; use 'fem' or 'fd'")
