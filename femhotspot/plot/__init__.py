"""Matplotlib figures of the thesis (imported lazily; no physics module imports this).

Every function takes results and a path, draws with the non-interactive Agg
backend, and writes the figure atomically (PNG, or PDF if the suffix says so).  One
module per kind of result: :mod:`.wave` (a steady wave run), :mod:`.sweep`,
:mod:`.piston` (a piston run's x-t diagrams) and :mod:`.studies` (threshold,
calibration, sensitivity, a size-distributed bed); what they share is in
:mod:`._common`.  Every figure's name is importable from here, as before the split.
"""

from ._common import T_LABEL, XI_LABEL, YIELD_LABEL, pyplot, save_figure
from .piston import IGNITED_COLOUR, piston_figures
from .studies import (
    bed_figure,
    calibration_figure,
    quasistatic_figure,
    sensitivity_figure,
    threshold_figure,
)
from .sweep import label_of, sweep_figures
from .wave import (
    FIGURE_ROWS,
    bulk_figure,
    convergence_figure,
    grain_field_figure,
    grain_panel,
    heating_figure,
    hugoniot_figure,
    ignition_figure,
    melting_figure,
    radii_figure,
    run_figures,
)

#: The names of before the split (examples and scripts import them).
_plt = pyplot
_label = label_of
_grain_panel = grain_panel

__all__ = ["save_figure", "hugoniot_figure", "convergence_figure", "bulk_figure",
           "heating_figure", "radii_figure", "grain_field_figure", "melting_figure",
           "run_figures", "sweep_figures", "quasistatic_figure", "calibration_figure",
           "sensitivity_figure", "bed_figure", "piston_figures", "threshold_figure",
           "ignition_figure", "pyplot", "XI_LABEL", "T_LABEL", "YIELD_LABEL",
           "IGNITED_COLOUR", "FIGURE_ROWS"]
