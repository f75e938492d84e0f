"""The signals a simulation takes: :mod:`gustwing.signals` and the gusts.

:func:`parse_signal` and :func:`as_signal` here know every kind of
:mod:`gustwing.signals` and the gusts and turbulence of :mod:`gustwing.gusts`
(importing that package registers them), so ``simulate(model, {"gust":
"dryden:h=50,severity=moderate,V=10"})`` works without importing it first.
Dependencies point one way: signals <- gusts <- simulate.
"""

from __future__ import annotations

from .. import gusts as _gusts
from ..signals import _signals
from ..signals._signals import Signal

__all__ = ["parse_signal", "as_signal"]


def _registered(spec: object) -> None:
    """Register the gusts if ``spec`` names a kind the signals do not know.

    Only then: the gusts bring SciPy's FFT and filters, which a step or a sine
    does not need (``gustwing simulate`` of a linear model starts without them).
    """
    if isinstance(spec, str) and ":" in spec:
        kind = spec.partition(":")[0].strip().lower()
        if kind not in _signals._ALL_KINDS:
            _gusts.register_gust_signals()  # once: later calls only look it up


def parse_signal(spec: str, *, name: str = "input") -> Signal:
    """:func:`gustwing.signals.parse_signal`, with the gust and turbulence kinds."""
    _registered(spec)
    return _signals.parse_signal(spec, name=name)


def as_signal(obj: Signal | float | str, name: str = "input") -> Signal:
    """:func:`gustwing.signals.as_signal`, with the gust and turbulence kinds."""
    _registered(obj)
    return _signals.as_signal(obj, name=name)


parse_signal.__doc__ = (parse_signal.__doc__ or "") + "\n" + (_signals.parse_signal.__doc__ or "")
as_signal.__doc__ = (as_signal.__doc__ or "") + "\n" + (_signals.as_signal.__doc__ or "")
