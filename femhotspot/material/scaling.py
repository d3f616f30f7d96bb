"""Nondimensional scales of one steady wave (thesis Section 4.1).

Velocity D, pressure rhos0 D^2, specific energy D^2, length L = muc / (rhos0 D),
temperature T* = Cv (T - Ts0) / D^2, density rhos* = rhos / rhos0.  The library is
SI everywhere; these scales are used only inside the integrators and converted at
their edges.  The solid enters only through its nondimensional cold curve
(:meth:`femhotspot.eos.SolidEOSBase.cold_nd`) and the constants g0 and a3, so every
equation of state behind that interface runs through the same wave solvers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError
from .params import Material

__all__ = ["WaveScales", "relaxation_time", "plastic_omega", "omega_from"]


@dataclass(frozen=True)
class WaveScales:
    """Scales and nondimensional constants of a wave of speed D.

    Attributes
    ----------
    D : float
        Wave speed [m/s].
    phi0 : float
        Initial solid volume fraction [-].
    rhos0, Ts0, Cv : float
        Ambient solid density [kg/m3], temperature [K], specific heat [J/(kg K)].
    length : float
        L = muc / (rhos0 D) [m].
    pressure : float
        rhos0 D^2 [Pa].
    energy : float
        D^2 [J/kg].
    g0 : float
        gov / rhos0, the ambient Grueneisen coefficient [-].
    a3 : float
        g0 Cv Ts0 / D^2 [-] (the Hayes t3 / D^2).
    sig, kap, fp, cf : float
        sigma0 / (rhos0 D^2) and the compaction constants [-].
    cold : callable
        x -> (Pc*, dPc*/dx, ec*), the solid's nondimensional ambient isotherm.
    mass, mom, h0 : float
        The wave's conservation constants (see :mod:`femhotspot.steady.rayleigh`):
        mass flux -rho v / (rhos0 D), momentum flux (P + rho v^2) / (rhos0 D^2) and
        total enthalpy (e + P/rho + v^2/2) / D^2 of the state ahead [-].  From the
        ambient bed (v = -D, P = 0, e = 0) they are phi0, phi0 and 1/2; a wave that
        runs into another state (the plastic wave of a two-wave structure, into the
        yield state) has its own.
    """

    D: float
    phi0: float
    rhos0: float
    Ts0: float
    Cv: float
    length: float
    pressure: float
    energy: float
    g0: float
    a3: float
    sig: float
    kap: float
    fp: float
    cf: float
    cold: Callable = field(repr=False, compare=False)
    mass: float = float("nan")
    mom: float = float("nan")
    h0: float = 0.5

    @classmethod
    def of(cls, D: float, phi0: float, material: Material,
           upstream: Any = None) -> WaveScales:
        """Scales for wave speed ``D`` [m/s] into a bed of fraction ``phi0``.

        ``upstream``: the state the wave runs into, anything with ``phi``, ``rhos``
        [kg/m3], ``P`` [Pa], ``u`` [m/s] and ``e`` [J/kg] (a
        :class:`femhotspot.steady.endstate.WaveState`); default the ambient bed.
        """
        s, c = material.solid, material.compaction
        e = D * D
        g0 = s.gov / s.rhos0
        if upstream is None:
            mass, mom, h0 = float(phi0), float(phi0), 0.5
        else:
            rho = upstream.phi * upstream.rhos
            v = upstream.u - D
            mass = -rho * v / (s.rhos0 * D)
            mom = (upstream.P + rho * v * v) / (s.rhos0 * e)
            h0 = (upstream.e + upstream.P / rho + 0.5 * v * v) / e
        return cls(
            D=float(D), phi0=float(phi0), rhos0=s.rhos0, Ts0=s.Ts0, Cv=s.Cv,
            length=c.muc / (s.rhos0 * D), pressure=s.rhos0 * e, energy=e,
            g0=g0, a3=g0 * s.Cv * s.Ts0 / e, sig=c.sigma0 / (s.rhos0 * e),
            kap=c.kap, fp=c.fp, cf=c.cf, cold=s.cold_nd(D), mass=float(mass),
            mom=float(mom), h0=float(h0))

    def line(self, phi):
        """(c, b) = (mom / phi, (mass / phi)^2) of the energy line at ``phi``: the
        Rayleigh line is Ps* = c - b / rhos* and v* = -sqrt(b) / rhos*."""
        c = self.mom / phi
        m = self.mass / phi
        return c, m * m

    def temperature(self, Tstar):
        """Dimensional temperature [K] from T* = Cv (T - Ts0) / D^2."""
        return self.Ts0 + Tstar * self.energy / self.Cv


def relaxation_time(omega: float, D: float, material: Material) -> float:
    """mut = muc / (rhos0 D^2 Omega) [s]: the no-load relaxation time of Omega at D [m/s]."""
    c = material.compaction
    return c.muc / (material.solid.rhos0 * D * D * omega)


def plastic_omega(mut: float, D: float, material: Material) -> float:
    """Omega = muc / (rhos0 D^2 mut) [-] of a wave of speed D [m/s] with relaxation time
    mut [s] (the inverse of :func:`relaxation_time`)."""
    return material.compaction.muc / (material.solid.rhos0 * D * D * mut)


def omega_from(omega: float | None, omega_speed: float | None, mut: float | None,
               D: float | None, material: Material, what: str = "the wave") -> float:
    """The Omega of a wave of speed D [m/s], from ``omega`` [-] (referred to
    ``omega_speed`` [m/s], default D itself) or from ``mut`` [s].

    Raises InputError for contradictory input (``mut`` together with ``omega`` or
    ``omega_speed``) and when neither determines it (``D`` None: a two-wave structure,
    whose two speeds leave "the" wave speed of Omega undefined).
    """
    if mut is not None:
        if omega is not None or omega_speed is not None:
            raise InputError("give the relaxation time as mut [s] or as omega [-] (with "
                             "omega_speed [m/s]), not both: they contradict each other "
                             "unless mut = muc / (rhos0 omega_speed^2 omega)")
        return plastic_omega(mut, D, material)
    om = 1e4 if omega is None else omega
    if omega_speed is None:
        if D is None:
            raise InputError(
                f"{what} is a two-wave structure (a precursor at D_min and a slower "
                "plastic wave): Omega = muc / (rhos0 D^2 mut) needs the wave speed it "
                "refers to; give omega_speed [m/s] (e.g. the single-wave limit's D_min) "
                "or mut [s] (wave.omega_speed / wave.mut in a configuration file, "
                "--omega-speed / --mut on the command line)")
        return float(om)
    return plastic_omega(relaxation_time(om, omega_speed, material), D, material)
