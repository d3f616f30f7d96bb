"""The piston-driven transient solver (issue 11, in progress): bulk compaction in the
Lagrangian coordinate; see :mod:`.lagrangian`."""

from .lagrangian import PistonResult, relaxation_time, solve_piston
from .piston import piston_history, ramp, stop_at

__all__ = ["PistonResult", "solve_piston", "relaxation_time", "piston_history", "ramp",
           "stop_at"]
