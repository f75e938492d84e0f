"""Flight: the UAV's assembly, its trim and its modes.

Built on the engine, the paper's models, the aerodynamics and the simulation;
the sweeps, the report and the command line build on it.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

if TYPE_CHECKING:
    from ._modes import Mode, Modes, modes
    from ._trim import Trim, TrimError, trim
    from ._uav import UAV_OUTPUTS, UAV_PARAMETERS, uav, uav_counts

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "Mode": "._modes",
        "Modes": "._modes",
        "modes": "._modes",
        "Trim": "._trim",
        "TrimError": "._trim",
        "trim": "._trim",
        "UAV_OUTPUTS": "._uav",
        "UAV_PARAMETERS": "._uav",
        "uav": "._uav",
        "uav_counts": "._uav",
    },
)

__all__ = [
    "Mode",
    "Modes",
    "Trim",
    "TrimError",
    "UAV_OUTPUTS",
    "UAV_PARAMETERS",
    "modes",
    "trim",
    "uav",
    "uav_counts",
]
