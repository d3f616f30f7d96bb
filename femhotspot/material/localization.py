"""Grain and contact geometry along the wave, and the bulk heating rates (thesis 3.3).

    n      = n0 D / (D - u)              grain number density (n v = const), n0 = 3 phi0/(4 pi R0^3)
    nc     = gamma n / 2                 localization spheres (one per contact pair)
    R      = R0 (rhos0 / rhos)^(1/3)     grain radius (equivalently R0 (phi/(n* phi0))^(1/3))
    r0     = R (gamma/2)^(-1/3)          localization-sphere radius: nc (4/3) pi r0^3 = phi
    rc(0)  = pi (R/2) Pc / (2 E*),  Pc = pc_factor Y, E* = E / (2 (1 - nu^2))
    drc/dt = rho (de/dt)_compaction / (4 pi nc rc^2 PY),  PY = flow_factor Y,  rc <= r0

The rc ODE is separable: rho / nc = rhos (4/3) pi r0^3 is the (constant) solid mass of
one sphere, so d(rc^3) = (rhos r0^3 / PY) dE_c and

    rc^3 = rc(0)^3 + rhos r0^3 E_c / PY

with E_c the compaction dissipation per unit mass deposited since the head.  We use
this exact integral of the ODE (a test integrates the ODE itself and compares), then
cap rc at r0.  The Hertz onset radius keeps the factor pi of the listing (Section 9
of MODEL.md): rc(0) = 0.0372 R for HMX.

The plastic-strain measure is (rc / r0)^3 and the hot-spot volume (4/3) pi rc^3.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .params import GrainProperties, Material

__all__ = ["hertz_radius", "flow_stress", "geometry", "volumetric_rates"]


def hertz_radius(R: ArrayLike, grain: GrainProperties) -> np.ndarray:
    """Contact radius at the onset of plasticity, pi (R/2) Pc / (2 E*) [m].

    Parameters
    ----------
    R : array_like
        Grain radius [m].
    grain : GrainProperties
    """
    estar = grain.E / (2.0 * (1.0 - grain.nu ** 2))
    return np.pi * (np.asarray(R, float) / 2.0) * grain.pc_factor * grain.Y / (2.0 * estar)


def flow_stress(grain: GrainProperties) -> float:
    """Plastic flow stress PY = flow_factor Y [Pa]."""
    return grain.flow_factor * grain.Y


def geometry(phi0: float, D: float, rhos: ArrayLike, u: ArrayLike, E_c: ArrayLike,
             material: Material, rc0: float | None = None,
             phi: ArrayLike | None = None) -> dict[str, np.ndarray]:
    """Localization geometry along the wave.

    Parameters
    ----------
    phi0 : float
        Initial solid volume fraction [-].
    D : float
        Wave speed [m/s].
    rhos : array_like
        Solid density along the wave [kg/m3]; element 0 is the head.
    u : array_like
        Lab-frame particle velocity [m/s].
    E_c : array_like
        Compaction dissipation per unit mass since the head [J/kg].
    material : Material
    rc0 : float, optional
        Initial contact radius [m]; default the Hertz radius of the grain at element 0
        (pass it when element 0 is not the head).
    phi : array_like, optional
        Solid volume fraction along the wave [-]: n then follows from mass
        conservation, n = n0 phi rhos / (phi0 rhos0), which is n0 D / (D - u) for a
        wave from the ambient bed and holds through both waves of a two-wave structure
        (whose plastic wave has another D); without it n = n0 D / (D - u).

    Returns
    -------
    dict
        ``n``, ``nc`` [1/m3], ``R``, ``r0``, ``rc``, ``rc_uncapped`` [m],
        ``plastic_strain`` [-], ``hotspot_volume`` [m3].
    """
    g, s = material.grain, material.solid
    rhos = np.asarray(rhos, float)
    n0 = 3.0 * phi0 / (4.0 * np.pi * g.R0 ** 3)
    if phi is None:
        n = n0 * D / (D - np.asarray(u, float))
    else:
        n = n0 * np.asarray(phi, float) * rhos / (phi0 * s.rhos0)
    R = g.R0 * (s.rhos0 / rhos) ** (1.0 / 3.0)
    r0 = R * (0.5 * g.gamma) ** (-1.0 / 3.0)
    if rc0 is None:
        rc0 = float(hertz_radius(R[0], g))
    rc3 = rc0 ** 3 + rhos * r0 ** 3 * np.asarray(E_c, float) / flow_stress(g)
    rcu = np.cbrt(rc3)
    rc = np.minimum(rcu, r0)
    return {"n": n, "nc": 0.5 * g.gamma * n, "R": R, "r0": r0, "rc": rc, "rc_uncapped": rcu,
            "plastic_strain": (rc / r0) ** 3, "hotspot_volume": 4.0 / 3.0 * np.pi * rc ** 3}


def volumetric_rates(phi: ArrayLike, rhos: ArrayLike, per_mass: ArrayLike) -> np.ndarray:
    """Heating rate per unit volume of the bed, rho de/dt [W/m3], from de/dt [W/kg]."""
    return np.asarray(phi, float) * np.asarray(rhos, float) * np.asarray(per_mass, float)
