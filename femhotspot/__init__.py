"""femhotspot: multi-scale shock heating of granular HMX.

Steady compaction waves in a granular energetic solid and the hot spots that form
at its grain contacts (after V. Jogi, MSc thesis, LSU 2003).
"""

from .endstate import (
                       EndState,
                       end_state,
                       end_state_roots,
                       hugoniot,
                       minimum_wave_speed,
                       piston_speed,
                       shock_jump,
                       wave_speed,
)
from .errors import (
                       EnergyLedgerWarning,
                       FemhotspotError,
                       InputError,
                       IntegrationError,
                       NumericalError,
)
from .params import (
                       HMX,
                       BulkNumerics,
                       Compaction,
                       GrainProperties,
                       HotspotNumerics,
                       Material,
                       RunConfig,
                       SolidEOS,
                       WaveSettings,
                       load_config,
                       load_material,
                       save_config,
                       save_material,
)
from .result import WaveResult
from .solve import solve, solve_wave

__version__ = "0.1.0"

__all__ = [
    "HMX", "Material", "SolidEOS", "Compaction", "GrainProperties", "WaveSettings",
    "BulkNumerics", "HotspotNumerics", "RunConfig", "load_material", "save_material",
    "load_config", "save_config", "EndState", "end_state", "end_state_roots",
    "minimum_wave_speed", "piston_speed", "wave_speed", "shock_jump", "hugoniot",
    "FemhotspotError", "InputError", "NumericalError", "IntegrationError",
    "EnergyLedgerWarning", "WaveResult", "solve_wave", "solve", "__version__",
]
