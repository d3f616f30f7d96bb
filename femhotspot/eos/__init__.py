"""Solid equations of state behind one interface (:class:`SolidEOSBase`), and the
fluids of the gas phase (:mod:`.products`: JWL products, stiffened gas, the CJ state;
:mod:`.riemann`: the exact Riemann problem).

:class:`HayesEOS` is the thesis' solid (Appendix 1), :class:`MieGruneisenEOS` a
Mie-Grueneisen solid on its linear Us-up Hugoniot, for other granular materials:
``HMX.replace(solid=MieGruneisenEOS(...))``.  The functions below are the same
operations in function form, ``pressure(rhos, T, solid) == solid.pressure(rhos, T)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .base import SolidEOSBase
from .hayes import HayesEOS, t3, t4
from .mie_gruneisen import MieGruneisenEOS
from .products import HMX_JWL, CJState, FluidEOS, JWLProducts, StiffenedGas, chapman_jouguet
from .riemann import RiemannSolution, riemann, riemann_sample

__all__ = [
    "SolidEOSBase", "HayesEOS", "MieGruneisenEOS", "EOS_KINDS", "t3", "t4",
    "pressure", "energy", "cold_energy", "temperature", "pressure_from_energy",
    "sound_speed", "ambient_sound_speed", "grueneisen", "entropy", "isentrope_temperature",
    "FluidEOS", "JWLProducts", "StiffenedGas", "HMX_JWL", "CJState", "chapman_jouguet",
    "RiemannSolution", "riemann", "riemann_sample",
]

#: The ``eos`` key of a TOML ``[solid]`` section -> its class.
EOS_KINDS: dict[str, type] = {"hayes": HayesEOS, "mie-gruneisen": MieGruneisenEOS}


def pressure(rhos: ArrayLike, T: ArrayLike, solid: SolidEOSBase) -> np.ndarray:
    """Solid pressure Ps(rhos [kg/m3], T [K]) [Pa]."""
    return solid.pressure(rhos, T)


def energy(rhos: ArrayLike, T: ArrayLike, solid: SolidEOSBase) -> np.ndarray:
    """Specific internal energy es(rhos [kg/m3], T [K]) [J/kg]."""
    return solid.energy(rhos, T)


def cold_energy(rhos: ArrayLike, solid: SolidEOSBase) -> np.ndarray:
    """Specific energy on the ambient isotherm [J/kg]."""
    return solid.cold_energy(rhos)


def temperature(rhos: ArrayLike, es: ArrayLike, solid: SolidEOSBase) -> np.ndarray:
    """Temperature T(rhos [kg/m3], es [J/kg]) [K]."""
    return solid.temperature(rhos, es)


def pressure_from_energy(rhos: ArrayLike, es: ArrayLike, solid: SolidEOSBase) -> np.ndarray:
    """Solid pressure Ps(rhos [kg/m3], es [J/kg]) [Pa]."""
    return solid.pressure_from_energy(rhos, es)


def sound_speed(rhos: ArrayLike, T: ArrayLike, solid: SolidEOSBase) -> np.ndarray:
    """Isentropic sound speed [m/s]."""
    return solid.sound_speed(rhos, T)


def ambient_sound_speed(solid: SolidEOSBase) -> float:
    """Ambient sound speed Csonic [m/s]."""
    return solid.ambient_sound_speed()


def grueneisen(rhos: ArrayLike, solid: SolidEOSBase) -> np.ndarray:
    """Grueneisen coefficient [-]."""
    return solid.grueneisen(rhos)


def entropy(rhos: ArrayLike, T: ArrayLike, solid: SolidEOSBase) -> np.ndarray:
    """Specific entropy relative to ambient [J/(kg K)]."""
    return solid.entropy(rhos, T)


def isentrope_temperature(rhos: ArrayLike, solid: SolidEOSBase, s: float = 0.0) -> np.ndarray:
    """Temperature along the isentrope of entropy s [J/(kg K)] [K]."""
    return solid.isentrope_temperature(rhos, s)
