"""The gas in a bed's pores and its burn, as a run names them: :class:`GasPhase`,
:class:`SurfaceBurn`, the named gases (:data:`GASES`) and :func:`gas_phase`, which makes
a GasPhase of a configuration's keys.  The piston solver's gas phase, its equations and
its formulas are in :mod:`femhotspot.transient.gas`, which re-exports these names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..eos.products import HMX_JWL, FluidEOS, StiffenedGas
from ..errors import InputError

__all__ = ["GasPhase", "SurfaceBurn", "AIR", "GASES", "gas_phase"]

#: Air as an ideal diatomic gas, gamma = 1.4 (energies from 0 K).
AIR = StiffenedGas(gamma=1.4, name="air", source="an ideal diatomic gas, gamma = 1.4")


#: The pore gases a configuration names (``piston.gas``).
GASES = {"air": AIR, "hmx-jwl": HMX_JWL}


def gas_phase(name: str | None, density: float | None = None,
              pressure: float | None = None, burn_rate: float | None = None,
              burn_pressure: float | None = None, burn_n: float | None = None
              ) -> GasPhase | None:
    """The :class:`GasPhase` of a configuration's keys (``piston.gas``, ``gas_density``,
    ``gas_pressure``, ``burn_rate``, ``burn_pressure``, ``burn_n``; unset: a vacuum and
    no surface burn), or None when ``name`` is None (no gas phase)."""
    if name is None:
        for key, value in (("gas_density", density), ("gas_pressure", pressure),
                           ("burn_rate", burn_rate), ("burn_pressure", burn_pressure),
                           ("burn_n", burn_n)):
            if value is not None:
                raise InputError(f"piston.{key} = {value!r} is set without a gas phase: set "
                                 f"piston.gas ({', '.join(GASES)}) too, or leave it out")
        return None
    if name not in GASES:
        raise InputError(f"piston.gas = {name!r}: use one of {', '.join(GASES)} (the pores' "
                         "gas; unset: no gas phase)")
    burn = None
    if burn_rate is not None:
        burn = SurfaceBurn(rate=burn_rate,
                           pressure=1e9 if burn_pressure is None else burn_pressure,
                           n=1.0 if burn_n is None else burn_n)
    elif burn_pressure is not None or burn_n is not None:
        raise InputError("piston.burn_pressure and piston.burn_n shape the surface burn "
                         "of piston.burn_rate [m/s]; set burn_rate too, or leave them out")
    return GasPhase(GASES[name], density=0.0 if density is None else density,
                    pressure=0.0 if pressure is None else pressure, burn=burn)


@dataclass(frozen=True)
class SurfaceBurn:
    """The regression of an ignited parcel's grain surfaces, r = rate (Pg / pressure)^n.

    No sourced value for HMX's deflagration rate at the pressures of a compaction wave
    is shipped: give one (a measured strand-burner law, or your calibration).

    Parameters
    ----------
    rate : float
        The regression rate at ``pressure`` [m/s] (> 0).
    pressure : float
        Its reference pressure [Pa] (> 0).
    n : float
        The pressure exponent [-] (0 <= n <= 2; 0: a rate independent of pressure).
    """

    rate: float
    pressure: float = 1e9
    n: float = 1.0

    def __post_init__(self) -> None:
        for name, lo, hi, unit in (("rate", 0.0, math.inf, "m/s"),
                                   ("pressure", 0.0, math.inf, "Pa"),
                                   ("n", -1.0, 2.0, "-")):
            x = getattr(self, name)
            ok = isinstance(x, (int, float)) and math.isfinite(x) and lo < x <= hi
            if name == "n":
                ok = ok and x >= 0.0
            if not ok:
                rng = "in [0, 2]" if name == "n" else "> 0"
                raise InputError(f"SurfaceBurn.{name} = {x!r} [{unit}] must be a finite "
                                 f"number {rng}")

    def regression(self, Pg):
        """r(Pg) [m/s]."""
        return self.rate * (np.maximum(Pg, 0.0) / self.pressure) ** self.n


@dataclass(frozen=True)
class GasPhase:
    """The gas in the pores of a piston run (:func:`femhotspot.solve_piston`, ``gas=``).

    Parameters
    ----------
    eos : FluidEOS
        The gas's equation of state (:mod:`femhotspot.eos.products`): ``AIR`` (ideal,
        gamma 1.4), a ``StiffenedGas`` of a published deck, or the products
        ``HMX_JWL`` (default: the gas the burn will set free).
    density : float
        The initial gas density in the pores [kg/m3]; 0 (default): a vacuum, the
        gas-free bed of the single-phase solver.
    pressure : float
        The initial gas pressure [Pa] (with ``density`` > 0).  The solid starts at the
        same pressure, compressed along its ambient isotherm, so that the bed is at
        rest in equilibrium (Ps = Pg, beta = 0).
    burn : SurfaceBurn, optional
        The surface regression of ignited parcels (module docstring); None: only the
        hot spots' reacted mass enters the gas (with reacting grains).
    """

    eos: FluidEOS = HMX_JWL
    density: float = 0.0
    pressure: float = 0.0
    burn: SurfaceBurn | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.eos, FluidEOS):
            raise InputError(f"GasPhase.eos = {self.eos!r} must be a FluidEOS "
                             "(femhotspot.eos.products: AIR, StiffenedGas(...), HMX_JWL)")
        for name in ("density", "pressure"):
            x = getattr(self, name)
            if not (isinstance(x, (int, float)) and math.isfinite(x) and x >= 0.0):
                unit = "kg/m3" if name == "density" else "Pa"
                raise InputError(f"GasPhase.{name} = {x!r} must be a finite number >= 0 "
                                 f"[{unit}] (0 with density = 0: a vacuum)")
        if self.density == 0.0 and self.pressure != 0.0:
            raise InputError(f"GasPhase.pressure = {self.pressure:g} Pa in a vacuum "
                             "(density = 0): give the gas's density too, e.g. "
                             "GasPhase(AIR, density=1.177, pressure=101325)")
        if self.burn is not None and not isinstance(self.burn, SurfaceBurn):
            raise InputError(f"GasPhase.burn = {self.burn!r} must be a SurfaceBurn or None")
        if self.density > 0.0:
            eg = float(self.eos.energy(self.density, self.pressure))
            c = float(self.eos.sound_speed(self.density, eg))
            if not (math.isfinite(eg) and math.isfinite(c)):
                raise InputError(f"GasPhase: the gas {self.eos.name!r} has no stable state "
                                 f"at density {self.density:g} kg/m3 and pressure "
                                 f"{self.pressure:g} Pa; give a state it describes")

    @property
    def vacuum(self) -> bool:
        """No gas in the pores at the start."""
        return self.density == 0.0
