"""The gas in the bed's pores: one velocity, two pressures (the piston solver's gas phase).

A reduced, single-velocity, two-pressure model of a granular bed with gas in its pores,
after Kapila, Menikoff, Bdzil, Son and Stewart, *Two-phase modeling of
deflagration-to-detonation transition in granular materials: reduced equations*, Phys.
Fluids 13 (2001) 3002, derived from Baer and Nunziato, Int. J. Multiphase Flow 12 (1986)
861 in the limit of strong drag (docs/gas_phase.md states it in full).  Per unit mass of
the mixture, with v the mixture's specific volume, phi the solid's volume fraction and Y
the gas's mass fraction:

* the solid's density is rhos = (1 - Y) / (phi v), the gas's rhog = Y / ((1 - phi) v);
* the mixture's pressure is P = phi Ps + (1 - phi) Pg, and it alone drives the
  mixture's momentum (one velocity);
* the compaction rate is Dphi/Dt = phi (1 - phi) (Ps - Pg - beta) / muc (the gas
  pressure pushes the grains apart);
* the energies: a change dv of the mixture's volume at fixed phi does the work
  -phi Ps dv on the solid and -(1 - phi) Pg dv on the gas; the artificial viscosity's
  work -q dv is shared by mass (each phase heated alike per unit mass, so that a
  vacuum's heating is nought and a gas alone takes all); a compaction dphi at fixed v
  compresses the gas by v dphi and the gas takes the work Pg v dphi from the solid
  (the interface pressure is the gas's, Baer and Nunziato's choice), so the mixture's
  energy (1 - Y) e + Y eg changes only by the work of its boundaries.

The compaction's work on the gas follows the gas's isentrope, in closed form for the
shipped fluids (:meth:`femhotspot.eos.products.FluidEOS.isentrope`; the trapezoidal
rule in Pg, closed form for any Mie-Grueneisen fluid, for one of one's own): the
exchange is exact to round-off (the solid loses what the gas gains), and the gas stays
on its isentrope however far one step compresses or expands it.

A vacuum (``GasPhase(density=0)``, Y = 0) reduces every formula here to the gas-free
bed's exactly, operation for operation: Pg = 0, rhos = 1 / (phi v), no exchange, and the
gas-free scheme's numbers come out bit for bit (tests/test_gas.py).  What this model
leaves out: the gas's own velocity through the bed (permeation, convective burning, drag:
the full Baer-Nunziato model) and heat exchange between the gas and the grains.

The burn (:class:`SurfaceBurn`) moves mass from the solid to the gas: b, the burnt
fraction of a cell's initial solid, grows by the hot spots' reacted mass (the sphere's
mass-averaged reacted fraction) and, once the cell has ignited, by the regression of
its grains' surfaces at r = rate (Pg / pressure)^n: (1 - b)^(1/3) = R / R0 falls by
r dt / R0 per step, with r at the gas pressure of the step's midpoint (the explicit
midpoint rule, second order; exact for n = 0), and a step burns at most
``Bed.BURN_STEP`` = 1 % of a cell's solid.  In the piston solver the surface burn acts
inside the step, half before and half after each relaxation
(:class:`.NumpyStepper`'s ``burn``), so that the split step stays second order; the
hot spots' reacted mass enters after the step, as the grains are advanced.
Y = Y0 + (1 - Y0) b.  The burnt mass takes its specific energy e with it (the mixture's
energy is unchanged: the products' equation of state, whose energies are measured from
the reactant, sets the heat of reaction free), the solid keeps its density (phi falls
with its mass) and its elastic fraction phie = phi - phit (so that its thermal energy is
unchanged; phit falls with phi).  A cell whose solid is gone (b = 1; the last 0.1 %
burns at once, ``Bed.BURN_OUT``: a sliver of solid would take the gas's work per unit
of its own mass, magnified Y / (1 - Y) times) is gas alone: Y = 1, phi = phit = 0; it
keeps the solid's last density and temperature as its reported ``rhos`` and
``T_bulk``.  A burning cell's hot spot has given way to the surface burn: its sphere
takes its heating uniformly from then on (its ledger keeps the total).
"""

from __future__ import annotations

import numpy as np

from .._jit import jitable
from ..eos.products import FluidEOS
from ..errors import InputError, NumericalError
from ..material.pores import AIR, GASES, GasPhase, SurfaceBurn, gas_phase

__all__ = ["GasPhase", "SurfaceBurn", "AIR", "GASES", "gas_phase", "pore_start",
           "gas_pressure", "gas_sound_speed", "compaction_work", "compaction_slope",
           "surface_burn"]


def pore_start(gas: GasPhase, solid, phi0: float) -> tuple[float, float, float, float]:
    """The bed at rest with this gas in its pores: (rho, Y, e, eg).

    The mixture's density rho [kg/m3], the gas's mass fraction Y [-], the solid's
    energy e [J/kg] (0 in a vacuum; else its ambient isotherm's energy at Ps = the gas
    pressure) and the gas's energy eg [J/kg].
    """
    if gas.vacuum:
        return phi0 * solid.rhos0, 0.0, 0.0, 0.0
    from scipy.optimize import brentq

    # the solid at the gas's pressure on its ambient isotherm (Ps = Pg at rest)
    P0 = gas.pressure
    rhos = solid.rhos0
    if P0 > 0.0:
        hi = solid.rhos0 * 1.001
        for _ in range(60):
            if float(solid.pressure(hi, solid.Ts0)) > P0:
                break
            hi = solid.rhos0 + 2.0 * (hi - solid.rhos0)
        else:
            raise InputError(f"GasPhase.pressure = {P0:g} Pa: the solid cannot be "
                             "compressed to it at its ambient temperature")
        rhos = brentq(lambda r: float(solid.pressure(r, solid.Ts0)) - P0, solid.rhos0, hi,
                      xtol=1e-13 * solid.rhos0, rtol=1e-15)
    e = float(solid.energy(rhos, solid.Ts0))
    rho = phi0 * rhos + (1.0 - phi0) * gas.density
    Y = (1.0 - phi0) * gas.density / rho
    return rho, Y, e, float(gas.eos.energy(gas.density, P0))


def gas_pressure(eos: FluidEOS, Y, v, phi, eg):
    """The pore gas's pressure Pg [Pa] (0 where Y = 0, a vacuum) and its density [kg/m3].

    ``Y`` the gas mass fraction [-], ``v`` the mixture's specific volume [m3/kg],
    ``phi`` the solid's volume fraction [-], ``eg`` the gas's energy [J/kg].
    """
    has = Y > 0.0
    rho = np.where(has, Y / ((1.0 - phi) * v), 1.0)
    return np.where(has, eos.pressure(rho, eg), 0.0), rho


def gas_sound_speed(eos: FluidEOS, Y, v, phi, eg):
    """The pore gas's sound speed [m/s] (0 where Y = 0)."""
    has = Y > 0.0
    rho = np.where(has, Y / ((1.0 - phi) * v), 1.0)
    c = np.where(has, eos.sound_speed(rho, np.where(has, eg, 1.0)), 0.0)
    if not np.all(np.isfinite(c)):
        bad = int(np.flatnonzero(~np.isfinite(c))[0])
        raise NumericalError(f"the pore gas is outside its equation of state in cell {bad} "
                             f"(density {float(rho.flat[bad]):.6g} kg/m3, energy "
                             f"{float(np.asarray(eg).flat[bad]):.6g} J/kg)")
    return c


def mixture_sound_speed(cs, cg, Y):
    """The frozen sound speed of the mixture [m/s]: c^2 = (1 - Y) cs^2 + Y cg^2 (one
    velocity, two pressures: Kapila et al. 2001), the solid's own where Y = 0."""
    return np.where(Y > 0.0, np.sqrt((1.0 - Y) * cs * cs + Y * cg * cg), cs)


def compaction_work(eos: FluidEOS, Y, v, phi_n, phi, eg_n, Pg_n):
    """The gas's state after the solid fraction moved from phi_n to phi at fixed v.

    The gas is compressed by v (phi - phi_n) per unit mixture mass along its isentrope
    (:meth:`~femhotspot.eos.products.FluidEOS.isentrope`, closed form for the shipped
    fluids; the trapezoidal rule in Pg, closed form for any Mie-Grueneisen fluid, for
    one without), and takes the work from the solid.  Returns (eg, Pg, deg/dphi): the
    gas's energy [J/kg] and pressure [Pa] at phi and the energy's slope Pg v / Y
    [J/kg].  Where Y = 0 the gas is a vacuum: eg_n, 0, 0.
    """
    has = Y > 0.0
    Ys = np.where(has, Y, 1.0)
    rho = np.where(has, Y / ((1.0 - phi) * v), 1.0)
    rho_n = np.where(has, Y / ((1.0 - phi_n) * v), 1.0)
    try:
        eg = eos.isentrope(rho_n, np.where(has, eg_n, 0.0), rho)
        Pg = eos.pressure(rho, eg)
    except NotImplementedError:
        pr, dpr, er, der = eos.reference(rho)
        G = eos.G
        dvg = -(phi - phi_n) * v / Ys      # the gas's specific volume change [m3/kg]
        eg = (eg_n - 0.5 * (Pg_n + pr - G * rho * er) * dvg) / (1.0 + 0.5 * G * rho * dvg)
        Pg = pr + G * rho * (eg - er)
    deg = Pg * v / Ys
    return (np.where(has, eg, eg_n), np.where(has, Pg, 0.0), np.where(has, deg, 0.0))


@jitable
def compaction_slope(dpr, er, der, G, rho, phi, eg, deg):
    """d Pg / d phi [Pa] at fixed v of a gas of density rho [kg/m3] and energy eg
    [J/kg] in pores of solid fraction phi, its energy's slope ``deg`` = d eg / d phi
    [J/kg]; (dpr, er, der) its reference curve's (:meth:`FluidEOS.reference`)."""
    drho = rho / (1.0 - phi)
    dP_drho = dpr + G * (eg - er) - G * rho * der
    return dP_drho * drho + G * rho * deg


def gas_pressure_slope(eos: FluidEOS, Y, v, phi, eg, deg):
    """d Pg / d phi [Pa] at fixed v along the compaction (``deg`` = d eg / d phi)."""
    has = Y > 0.0
    rho = np.where(has, Y / ((1.0 - phi) * v), 1.0)
    pr, dpr, er, der = eos.reference(rho)
    return np.where(has, compaction_slope(dpr, er, der, eos.G, rho, phi, eg, deg), 0.0)


def surface_burn(b, r, dt, R0):
    """The burnt fraction after a step dt [s] of surface regression at r [m/s] of grains
    of initial radius R0 [m]: (1 - b)^(1/3) falls by r dt / R0, b reaching 1 exactly
    when the grains are gone (module docstring)."""
    rad = np.cbrt(1.0 - b) - r * dt / R0
    return np.where(rad > 0.0, 1.0 - rad * rad * rad, 1.0)
