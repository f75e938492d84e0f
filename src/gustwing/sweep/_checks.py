"""Checks of sweep specification values, and the wording of their errors."""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping
from typing import Any

from ..errors import InputError


def _what(value: Any) -> str:
    """``value`` as an error message shows what was found."""
    if isinstance(value, Mapping):
        return f"a table {dict(value)!r}"
    if isinstance(value, list):
        return f"a list {value!r}"
    return f"{type(value).__name__} {value!r}"


def _number(value: Any) -> bool:
    if not isinstance(value, int | float) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:  # a TOML integer beyond the largest float
        return False


def _fail(key: str, message: str) -> InputError:
    return InputError(f"{key}: {message}")


def _near(name: str, known: Iterable[str]) -> str:
    """``"did you mean 'K_ctl'? "`` for a near miss, else ``""``."""
    close = difflib.get_close_matches(name, list(known), n=1)
    return f"did you mean '{close[0]}'? " if close else ""


def _table(data: Mapping, key: str) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise _fail(key, f"expected a table [{key}], found {_what(value)}")
    return dict(value)


def _positive(data: Mapping, key: str, unit: str = "s") -> float:
    what = "a time in s" if unit == "s" else f"a number ({unit})"
    if key not in data:
        raise _fail(key, f"missing; expected {what}, > 0")
    v = data[key]
    if not _number(v) or v <= 0:
        raise _fail(key, f"expected {what} (finite), > 0, found {_what(v)}")
    return float(v)
