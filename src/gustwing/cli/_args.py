"""Parsing of repeated ``NAME=VALUE`` arguments, shared by the commands."""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..errors import InputError

__all__ = ["_pairs", "_floats"]


def _pairs(items: Sequence[str] | None, what: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name or not value:
            raise InputError(f"{what} '{item}': expected NAME=VALUE")
        out[name.strip()] = value.strip()
    return out


def _floats(items: Sequence[str] | None, what: str) -> dict[str, float]:
    out = {}
    for name, value in _pairs(items, what).items():
        try:
            v = float(value)
        except ValueError:
            raise InputError(
                f"{what} '{name}={value}': expected a number, found '{value}'"
            ) from None
        if not math.isfinite(v):
            raise InputError(f"{what} '{name}={value}': expected a finite number")
        out[name] = v
    return out
