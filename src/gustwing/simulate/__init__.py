"""Simulation of gustwing models: input signals, exact LTI and ODE simulation.

>>> from gustwing.simulate import simulate, Step
>>> result = simulate(model, {"F": Step(1.0, t0=0.1)}, t_end=2.0, dt=1e-3)  # doctest: +SKIP
>>> result["M.v"]  # doctest: +SKIP
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

if TYPE_CHECKING:
    from ..signals import Constant, Pulse, Ramp, Signal, Sine, Step, TimeSeries
    from ._batch import simulate_batch
    from ._fast import FastLTI, simulate_fast
    from ._lti import simulate_lti
    from ._result import SimulationResult
    from ._signals import as_signal, parse_signal
    from ._simulate import simulate
    from ._sparse import simulate_sparse

# SciPy's integrators and linear algebra load on first use: `import gustwing.simulate` stays cheap
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "FastLTI": "._fast",
        "simulate_fast": "._fast",
        "simulate_lti": "._lti",
        "SimulationResult": "._result",
        "Constant": "..signals",
        "Pulse": "..signals",
        "Ramp": "..signals",
        "Signal": "..signals",
        "Sine": "..signals",
        "Step": "..signals",
        "TimeSeries": "..signals",
        "as_signal": "._signals",
        "parse_signal": "._signals",
        "simulate": "._simulate",
        "simulate_batch": "._batch",
        "simulate_sparse": "._sparse",
    },
)

__all__ = [
    "simulate",
    "simulate_batch",
    "SimulationResult",
    "Signal",
    "Constant",
    "Step",
    "Pulse",
    "Ramp",
    "Sine",
    "TimeSeries",
    "parse_signal",
    "as_signal",
    "simulate_lti",
    "FastLTI",
    "simulate_fast",
    "simulate_sparse",
]
