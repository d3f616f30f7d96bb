"""The piston-driven transient solver: bulk compaction in the
Lagrangian coordinate; see :mod:`.lagrangian`."""

from .boundary import Boundary, Free, Impedance, Open, Traction, Velocity, Wall
from .lagrangian import (
                         PISTON_UNITS,
                         PistonResult,
                         relaxation_time,
                         solve_piston,
                         solve_piston_config,
)
from .piston import piston_history, ramp, stop_at

__all__ = ["PistonResult", "PISTON_UNITS", "solve_piston", "solve_piston_config",
           "relaxation_time", "piston_history", "ramp",
           "stop_at", "Boundary", "Wall", "Open", "Free", "Traction", "Velocity",
           "Impedance"]
