"""Hayes equation of state of the pure solid (thesis Appendix 1), with Ps0 = 0.

All functions are vectorised: they take numpy arrays (or floats) and broadcast.

With x = rhos / rhos0, t3 = Cv Ts0 gov / rhos0 and t4 = akto / (rhos0 N (N - 1)):

    Ps(rhos, T) = Cv gov (T - Ts0) + (akto / N) (x^N - 1)
    es(rhos, T) = Cv (T - Ts0) - t3 (1 - 1/x) + t4 (x^(N-1) - (N-1)(1 - 1/x) - 1)

The pair is thermodynamically consistent: (des/dv)_T = T (dPs/dT)_v - Ps holds
exactly, the Grueneisen coefficient is gov / rhos, and the specific entropy
relative to the ambient state is s = Cv ln(T/Ts0) + Cv gov (1/rhos - 1/rhos0).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .params import SolidEOS

__all__ = [
    "t3",
    "t4",
    "pressure",
    "energy",
    "cold_energy",
    "temperature",
    "pressure_from_energy",
    "sound_speed",
    "ambient_sound_speed",
    "grueneisen",
    "entropy",
    "isentrope_temperature",
]


def t3(solid: SolidEOS) -> float:
    """Hayes constant t3 = Cv Ts0 gov / rhos0 [J/kg]."""
    return solid.Cv * solid.Ts0 * solid.gov / solid.rhos0


def t4(solid: SolidEOS) -> float:
    """Hayes constant t4 = akto / (rhos0 N (N - 1)) [J/kg]."""
    return solid.akto / (solid.rhos0 * solid.N * (solid.N - 1.0))


def cold_energy(rhos: ArrayLike, solid: SolidEOS) -> np.ndarray:
    """Specific energy on the ambient isotherm T = Ts0 [J/kg].

    Parameters
    ----------
    rhos : array_like
        Solid density [kg/m3].
    solid : SolidEOS
    """
    x = np.asarray(rhos, dtype=float) / solid.rhos0
    n = solid.N
    ix = 1.0 / x
    return -t3(solid) * (1.0 - ix) + t4(solid) * (x ** (n - 1.0) - (n - 1.0) * (1.0 - ix) - 1.0)


def pressure(rhos: ArrayLike, T: ArrayLike, solid: SolidEOS) -> np.ndarray:
    """Solid pressure Ps(rhos, T) [Pa].

    Parameters
    ----------
    rhos : array_like
        Solid density [kg/m3].
    T : array_like
        Temperature [K].
    solid : SolidEOS
    """
    x = np.asarray(rhos, dtype=float) / solid.rhos0
    return solid.Cv * solid.gov * (np.asarray(T, dtype=float) - solid.Ts0) + (
        solid.akto / solid.N) * (x ** solid.N - 1.0)


def energy(rhos: ArrayLike, T: ArrayLike, solid: SolidEOS) -> np.ndarray:
    """Specific internal energy es(rhos, T) relative to the ambient state [J/kg]."""
    return solid.Cv * (np.asarray(T, dtype=float) - solid.Ts0) + cold_energy(rhos, solid)


def temperature(rhos: ArrayLike, es: ArrayLike, solid: SolidEOS) -> np.ndarray:
    """Temperature T(rhos, es) [K], the inverse of :func:`energy` at fixed rhos.

    Parameters
    ----------
    rhos : array_like
        Solid density [kg/m3].
    es : array_like
        Specific internal energy [J/kg].
    solid : SolidEOS
    """
    return solid.Ts0 + (np.asarray(es, dtype=float) - cold_energy(rhos, solid)) / solid.Cv


def pressure_from_energy(rhos: ArrayLike, es: ArrayLike, solid: SolidEOS) -> np.ndarray:
    """Solid pressure as a function of density and specific energy [Pa]."""
    return pressure(rhos, temperature(rhos, es, solid), solid)


def grueneisen(rhos: ArrayLike, solid: SolidEOS) -> np.ndarray:
    """Grueneisen coefficient gov / rhos [-]."""
    return solid.gov / np.asarray(rhos, dtype=float)


def sound_speed(rhos: ArrayLike, T: ArrayLike, solid: SolidEOS) -> np.ndarray:
    """Isentropic sound speed sqrt((dPs/drhos)_s) [m/s].

    (dPs/drhos)_s = akto x^(N-1) / rhos0 + Cv gov^2 T / rhos^2, from
    (dPs/drhos)_T + (dPs/dT)_rhos (dT/drhos)_s with dT/T = gov drhos / rhos^2 at
    constant entropy.
    """
    r = np.asarray(rhos, dtype=float)
    x = r / solid.rhos0
    c2 = solid.akto * x ** (solid.N - 1.0) / solid.rhos0 + solid.Cv * solid.gov ** 2 * np.asarray(
        T, dtype=float) / r ** 2
    return np.sqrt(c2)


def ambient_sound_speed(solid: SolidEOS) -> float:
    """Ambient sound speed Csonic = sqrt((gov t3 + akto) / rhos0) [m/s] (2766.8 for HMX)."""
    return float(np.sqrt((solid.gov * t3(solid) + solid.akto) / solid.rhos0))


def entropy(rhos: ArrayLike, T: ArrayLike, solid: SolidEOS) -> np.ndarray:
    """Specific entropy relative to the ambient state [J/(kg K)]."""
    r = np.asarray(rhos, dtype=float)
    return solid.Cv * np.log(np.asarray(T, dtype=float) / solid.Ts0) + solid.Cv * solid.gov * (
        1.0 / r - 1.0 / solid.rhos0)


def isentrope_temperature(rhos: ArrayLike, solid: SolidEOS, s: float = 0.0) -> np.ndarray:
    """Temperature along the isentrope of entropy ``s`` [K].

    Parameters
    ----------
    rhos : array_like
        Solid density [kg/m3].
    solid : SolidEOS
    s : float
        Entropy relative to ambient [J/(kg K)]; 0 is the ambient isentrope.
    """
    r = np.asarray(rhos, dtype=float)
    return solid.Ts0 * np.exp(s / solid.Cv - solid.gov * (1.0 / r - 1.0 / solid.rhos0))
