"""Controllers for the GMS: LQG, H2, H-infinity and the local law (issue 13).

On any linear(ised) gustwing model, by input and output names: :func:`plant`
forms the generalised plant, the designs return a :class:`Design` with the
controller, the closed loop, its norms (each computed more than one way,
:mod:`gustwing.control._norms`) and its margins per loop; :func:`controlled`
closes a design around the model itself, with the actuators' limits, for
:func:`gustwing.simulate.simulate`.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

if TYPE_CHECKING:
    from ._design import Design, closed_loop, design_record, h2, hinf, local, lqg
    from ._loop import (
        ActuatorLimits,
        Controlled,
        SaturationStats,
        actuator_limits,
        controlled,
        load_design,
        saturation_statistics,
        statespace_from_dict,
    )
    from ._margins import LoopMargins, loop_margins
    from ._norms import h2_norm, h2_norm_frequency, h2_norm_impulse, hinf_norm
    from ._plant import Plant, plant, turbulence_filter

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "Design": "._design",
        "closed_loop": "._design",
        "design_record": "._design",
        "h2": "._design",
        "hinf": "._design",
        "local": "._design",
        "lqg": "._design",
        "h2_norm": "._norms",
        "h2_norm_frequency": "._norms",
        "h2_norm_impulse": "._norms",
        "hinf_norm": "._norms",
        "Plant": "._plant",
        "plant": "._plant",
        "turbulence_filter": "._plant",
        "ActuatorLimits": "._loop",
        "Controlled": "._loop",
        "SaturationStats": "._loop",
        "actuator_limits": "._loop",
        "controlled": "._loop",
        "load_design": "._loop",
        "saturation_statistics": "._loop",
        "statespace_from_dict": "._loop",
        "LoopMargins": "._margins",
        "loop_margins": "._margins",
    },
)

__all__ = [
    "ActuatorLimits",
    "Controlled",
    "Design",
    "LoopMargins",
    "Plant",
    "SaturationStats",
    "actuator_limits",
    "controlled",
    "load_design",
    "loop_margins",
    "saturation_statistics",
    "statespace_from_dict",
    "turbulence_filter",
    "closed_loop",
    "design_record",
    "h2",
    "h2_norm",
    "h2_norm_frequency",
    "h2_norm_impulse",
    "hinf",
    "hinf_norm",
    "local",
    "lqg",
    "plant",
]
