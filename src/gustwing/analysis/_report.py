"""One-call LTI analysis of a channel, as JSON-ready data or readable text."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..bondgraph._statespace import StateSpace
from ._lti import _channel, _dc_gain, _stability_tol, poles
from ._roots import RootTable, root_table
from ._step import StepInfo, step_response

__all__ = ["analyze", "AnalysisReport"]

_STEP_FIELDS = (
    ("steady_state", "steady state", ""),
    ("rise_time", "rise time (10-90 %)", "s"),
    ("settling_time", "settling time (2 %)", "s"),
    ("overshoot", "overshoot", "%"),
    ("peak", "peak", ""),
    ("peak_time", "peak time", "s"),
)


def _json_number(x: float) -> float | str | None:
    """A finite float as is, nan as ``None`` (JSON null), +-inf as ``"inf"`` / ``"-inf"``."""
    x = float(x)
    if math.isnan(x):
        return None
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def _num(x: float) -> str:
    """A number to 6 significant digits; nan as 'undefined'."""
    return "undefined" if math.isnan(x) else f"{x:.6g}"


@dataclass(frozen=True, eq=False)
class AnalysisReport:
    """LTI analysis of one input-output channel of a model.

    Attributes
    ----------
    input, output : str
        Names of the channel.
    n_states : int
        Number of states of the whole model.
    poles : numpy.ndarray of complex
        Eigenvalues of ``A`` [1/s] (all of them, see :func:`~gustwing.analysis.poles`).
    zeros : numpy.ndarray of complex
        Transmission zeros of the channel [1/s].
    dc_gain : float
        ``G(0)`` [output unit per input unit]; ``+-inf`` for an integrator, ``nan``
        when undefined.
    step : StepInfo
        Figures of the unit-step response.
    stable : bool
        Whether every pole of ``A`` has a negative real part (internal stability;
        an unstable mode this channel does not see still makes it False).
    dc_gain_note : str
        Why the DC gain is infinite or not a steady state (``""`` when nothing).
    """

    input: str
    output: str
    n_states: int
    poles: np.ndarray
    zeros: np.ndarray
    dc_gain: float
    step: StepInfo
    stable: bool
    dc_gain_note: str = ""
    axis_tol: float = math.nan  # the stability test's: a pole within it is on the axis

    def __post_init__(self) -> None:
        for key in ("poles", "zeros"):
            arr = np.array(getattr(self, key), dtype=complex).ravel()
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)

    @property
    def pole_table(self) -> RootTable:
        """The poles grouped: real where real, repeats counted, slowest first."""
        return root_table(self.poles, "poles", axis_tol=self._tol())

    @property
    def zero_table(self) -> RootTable:
        """The zeros grouped, with a note for one at the origin or in the RHP."""
        scale = float(np.max(np.abs(self.poles))) if self.poles.size else None
        return root_table(self.zeros, "zeros", axis_tol=self._tol(), scale=scale)

    def _tol(self) -> float | None:
        return self.axis_tol if math.isfinite(self.axis_tol) else None

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (``json.dumps(..., allow_nan=False)`` accepts it).

        Complex numbers are ``[re, im]`` pairs; ``nan`` becomes ``None`` (null) and
        ``+-inf`` the strings ``"inf"`` / ``"-inf"``. ``poles`` and ``zeros`` hold
        every root; ``pole_table`` and ``zero_table`` the grouped rows and their
        headlines.
        """
        step = {key: _json_number(getattr(self.step, key)) for key, _, _ in _STEP_FIELDS}
        step.update(settled=bool(self.step.settled), note=self.step.note)

        def pairs(values: np.ndarray) -> list[list[float | str | None]]:
            return [[_json_number(v.real), _json_number(v.imag)] for v in values]

        return {
            "input": self.input,
            "output": self.output,
            "n_states": int(self.n_states),
            "stable": bool(self.stable),
            "poles": pairs(self.poles),
            "zeros": pairs(self.zeros),
            "pole_table": self.pole_table.to_dict(),
            "zero_table": self.zero_table.to_dict(),
            "dc_gain": _json_number(self.dc_gain),
            "dc_gain_note": self.dc_gain_note,
            "step": step,
        }

    def plot(self, ax: Any = None) -> Any:
        """The pole-zero map (the paper's Fig. 16 for its channel), on ``ax`` or a new
        figure (not pyplot's: nothing is shown)."""
        from ._plots import plot_pole_zero

        return plot_pole_zero(self.poles, self.zeros, ax, f"{self.input} -> {self.output}")

    def _repr_html_(self) -> str:
        from .._display import figure_html, html_block, html_table, roots_html

        rows = [["states", self.n_states], ["stable", "yes" if self.stable else "no"]]
        rows.append(
            [
                "DC gain",
                _num(self.dc_gain) + (f" ({self.dc_gain_note})" if self.dc_gain_note else ""),
            ]
        )
        rows += [
            [label + (f" [{unit}]" if unit else ""), _num(getattr(self.step, key))]
            for key, label, unit in _STEP_FIELDS
        ]
        return html_block(
            f"analysis of {self.input} -> {self.output}",
            html_table(["", ""], rows),
            roots_html(self.pole_table),
            roots_html(self.zero_table),
            figure_html(self.plot().figure),
        )

    def to_text(self) -> str:
        """A readable multi-line summary, numbers to 6 significant digits."""
        lines = [
            f"channel: {self.input} -> {self.output}",
            f"states: {self.n_states}",
            self.pole_table.to_text(),
            self.zero_table.to_text(),
            f"DC gain: {_num(self.dc_gain)}"
            + (f"  ({self.dc_gain_note})" if self.dc_gain_note else ""),
            f"stable: {'yes' if self.stable else 'no'}"
            + (
                " (the unstable or marginal modes are not seen by this channel)"
                if not self.stable and self.step.settled
                else ""
            ),
            f"step response ({'settled' if self.step.settled else 'not settled'}):",
        ]
        for key, label, unit in _STEP_FIELDS:
            label = f"{label} [{unit}]" if unit else label
            lines.append(f"  {label:<26}{_num(getattr(self.step, key))}")
        if self.step.note:
            lines.append(f"  note: {self.step.note}")
        return "\n".join(lines)


def analyze(
    ss: StateSpace, input: str, output: str, *, t_end: float | None = None
) -> AnalysisReport:
    """Poles, zeros, DC gain and step-response figures of one channel.

    Parameters
    ----------
    ss : StateSpace
        The model.
    input, output : str
        Names of the input and output (raises ``ModelError`` listing the valid names).
    t_end : float, optional
        Step-response window [s]; automatic by default (see
        :func:`~gustwing.analysis.step_response`).

    Returns
    -------
    AnalysisReport
        Never raises for an unstable or marginally stable model: undefined figures
        are ``nan`` and the notes say why.
    """
    ch = _channel(ss, input, output)
    p = poles(ss)
    gain, note = _dc_gain(ch)
    stable = bool((p.real < -_stability_tol(ss.A)).all())
    step = step_response(ss, input, output, t_end=t_end).info
    return AnalysisReport(
        input, output, ss.n_states, p, ch.zeros, gain, step, stable, note, _stability_tol(ss.A)
    )
