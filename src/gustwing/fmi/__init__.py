"""FMI export: a gustwing model as an FMU that other tools run (issue 14).

:func:`export_fmu` writes an FMI 2.0 FMU, Model Exchange or Co-Simulation (an
adaptive Dormand-Prince integrator inside): the model's compiled functions as C
(CasADi's code generator), the FMI interface around them, compiled for this
platform, with the C sources inside.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

if TYPE_CHECKING:
    from ._export import export_fmu, platform_folder

__getattr__, __dir__ = lazy_exports(
    __name__, {"export_fmu": "._export", "platform_folder": "._export"}
)

__all__ = ["export_fmu", "platform_folder"]
