"""femhotspot: multi-scale shock heating of granular HMX.

Steady compaction waves in a granular energetic solid and the hot spots that form
at its grain contacts (after V. Jogi, MSc thesis, LSU 2003).
"""

from ._compat import install as _install_compat
from ._version import __version__
from .config import (
    BulkNumerics,
    HotspotNumerics,
    PistonSettings,
    RunConfig,
    WaveSettings,
    load_config,
    load_material,
    save_config,
    save_material,
)
from .eos import HayesEOS, MieGruneisenEOS, SolidEOSBase
from .errors import (
    EnergyLedgerWarning,
    ExtrapolationWarning,
    FemhotspotError,
    InputError,
    IntegrationError,
    NumericalError,
    RefinementWarning,
    SweepLostError,
)
from .grain.ignition import CriticalHotspot, HotspotIgnition, critical_hotspot, hotspot_ignition
from .material.kinetics import KINETICS, Kinetics
from .material.params import HMX, MATERIALS, Compaction, GrainProperties, Material, SolidEOS
from .material.sizes import GrainSizes
from .steady.bed import BedResult
from .steady.endstate import (
    EndState,
    end_state,
    end_state_roots,
    minimum_wave_speed,
    piston_speed,
    single_wave_limit,
    two_wave_state,
    wave_speed,
    yield_state,
)
from .steady.hugoniot import hugoniot, shock_jump
from .steady.result import Diagnostics, WaveResult
from .steady.solve import solve, solve_wave
from .studies.calibrate import CalibrationResult, calibrate
from .studies.sensitivity import SensitivityResult, sensitivity
from .transient import PistonResult, solve_piston, solve_piston_config

__all__ = [
    "HMX", "MATERIALS", "Material", "SolidEOS", "HayesEOS", "MieGruneisenEOS",
    "SolidEOSBase", "Compaction", "GrainProperties", "WaveSettings",
    "BulkNumerics", "HotspotNumerics", "RunConfig", "load_material", "save_material",
    "load_config", "save_config", "EndState", "end_state", "end_state_roots",
    "minimum_wave_speed", "piston_speed", "wave_speed", "single_wave_limit", "two_wave_state",
    "yield_state", "shock_jump",
    "hugoniot", "FemhotspotError", "InputError", "NumericalError", "IntegrationError",
    "EnergyLedgerWarning", "RefinementWarning", "ExtrapolationWarning", "SweepLostError",
    "WaveResult", "Diagnostics", "solve_wave",
    "solve", "solve_piston", "solve_piston_config", "PistonSettings", "PistonResult",
    "Kinetics", "KINETICS", "hotspot_ignition",
    "HotspotIgnition", "critical_hotspot", "CriticalHotspot", "calibrate",
    "CalibrationResult", "sensitivity", "SensitivityResult", "GrainSizes", "BedResult",
    "__version__",
]

_install_compat()
