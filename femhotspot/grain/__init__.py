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
           "load_mesh", "build"]


def build(model: str, nr: int, element: str = "P1", mesh: str = "uniform",
          grading: float = 2.0, variant: str = "corrected") -> RadialModel:
    """Radial discretization of the unit sphere 0 <= r/r0 <= 1 by name."""
    from ..errors import InputError

    if model == "fem":
        return FiniteElement(make_mesh(mesh, nr, grading), element)
    if model == "fd":
        if mesh != "uniform":
            raise InputError(f"hotspot.mesh = {mesh!r}: the finite-difference model (the "
                             "thesis' method of lines) runs on a uniform grid only; use "
                             "mesh = 'uniform' or model = 'fem'")
        return FiniteDifference(nr, listing=variant == "listing")
    raise InputError(f"hotspot.model = {model!r} is not a grain model; use 'fem' or 'fd'")
