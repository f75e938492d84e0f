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


def _registered() -> None:
    _gusts.register_gust_signals()  # once: later calls only look it up


def parse_signal(spec: str, *, name: str = "input") -> Signal:
    """:func:`gustwing.signals.parse_signal`, with the gust and turbulence kinds."""
    _registered()
    return _signals.parse_signal(spec, name=name)


def as_signal(obj: Signal | float | str, name: str = "input") -> Signal:
    """:func:`gustwing.signals.as_signal`, with the gust and turbulence kinds."""
    _registered()
    return _signals.as_signal(obj, name=name)


parse_signal.__doc__ = (parse_signal.__doc__ or "") + "\n" + (_signals.parse_signal.__doc__ or "")
as_signal.__doc__ = (as_signal.__doc__ or "") + "\n" + (_signals.as_signal.__doc__ or "")
