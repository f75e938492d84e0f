"""LTI analysis of one input-output channel of a :class:`StateSpace` model.

Poles, transmission zeros, DC gain, frequency response (Bode data and margins),
unit-step response with its figures of merit, and a one-call report. Inputs and
outputs are chosen by name; an unknown name raises ``ModelError`` listing the
valid ones. Unstable or marginally stable models never raise: undefined figures
are ``nan`` with a note.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

if TYPE_CHECKING:
    from ._lti import FrequencyResponse, dc_gain, frequency_response, poles, zeros
    from ._report import AnalysisReport, analyze
    from ._step import StepInfo, StepResponse, step_info, step_response

# SciPy and python-control load on first use: `import gustwing.analysis` stays cheap
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "FrequencyResponse": "._lti",
        "dc_gain": "._lti",
        "frequency_response": "._lti",
        "poles": "._lti",
        "zeros": "._lti",
        "AnalysisReport": "._report",
        "analyze": "._report",
        "StepInfo": "._step",
        "StepResponse": "._step",
        "step_info": "._step",
        "step_response": "._step",
    },
)

__all__ = [
    "poles",
    "zeros",
    "dc_gain",
    "frequency_response",
    "FrequencyResponse",
    "step_response",
    "StepResponse",
    "step_info",
    "StepInfo",
    "analyze",
    "AnalysisReport",
]
