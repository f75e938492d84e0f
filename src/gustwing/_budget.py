"""A budget for what one request would allocate as time series.

Before a command fills arrays of samples it estimates their size (samples x
columns x 8 bytes, times the batch) and refuses a request over the budget with
an :class:`~gustwing.errors.InputError` that gives the estimate, the budget and
how to change it, instead of a ``MemoryError`` (or the machine swapping) half
way through.

The budget is, in order of precedence: :func:`memory_budget`'s override (set
by ``gustwing --max-memory SIZE``), the environment variable
``GUSTWING_MAX_MEMORY`` (``SIZE``: bytes, or a number with ``K``, ``M``,
``G``, ``T``, optionally followed by ``B`` or ``iB``, all powers of 1024), or
half of this machine's physical memory.
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Iterator

from .errors import InputError

__all__ = ["ENV_VAR", "DEFAULT_FRACTION", "parse_size", "memory_budget", "check_allocation"]

ENV_VAR = "GUSTWING_MAX_MEMORY"
#: Share of the physical memory a request may fill by default: the rest stays
#: for the interpreter, the libraries, working copies and other processes.
DEFAULT_FRACTION = 0.5
_FALLBACK_MEMORY = 8 * 1024**3  # B; where the OS does not report its memory
_UNITS = {"": 1, "K": 1024, "M": 1024**2, "G": 1024**3, "T": 1024**4}
_override: int | None = None


def parse_size(text: str, what: str = "memory size") -> int:
    """Bytes in ``text``: ``"2G"``, ``"512MiB"``, ``"1.5GB"``, ``"1000000"``.

    Raises
    ------
    InputError
        ``text`` is not a positive size.
    """
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([KMGT]?)(i?B)?\s*", str(text))
    if m is None or (m.group(3) and not m.group(2) and m.group(3) != "B"):
        raise InputError(
            f"{what}: expected a size such as 2G, 512M or 1000000 (bytes), found {text!r}"
        )
    value = float(m.group(1)) * _UNITS[m.group(2)]
    if not value >= 1.0 or value == float("inf"):
        raise InputError(f"{what}: expected a size of at least 1 byte, found {text!r}")
    return int(value)


def physical_memory() -> int:
    """This machine's physical memory (B), or 8 GiB where it cannot be read."""
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):  # not POSIX (Windows)
        return _FALLBACK_MEMORY


def memory_budget() -> tuple[int, str]:
    """The budget (B) and where it comes from, for the error message."""
    if _override is not None:
        return _override, "set by --max-memory"
    env = os.environ.get(ENV_VAR)
    if env:
        return parse_size(env, f"environment variable {ENV_VAR}"), f"{ENV_VAR}={env}"
    total = physical_memory()
    return int(DEFAULT_FRACTION * total), f"half of this machine's {_human(total)}"


@contextlib.contextmanager
def budget_override(n_bytes: int | None) -> Iterator[None]:
    """Use ``n_bytes`` as the budget inside the ``with`` block (None: no change)."""
    global _override
    old = _override
    if n_bytes is not None:
        _override = int(n_bytes)
    try:
        yield
    finally:
        _override = old


def _human(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024 or unit == "TiB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    raise AssertionError("unreachable")


def _count(n: int) -> str:
    """A count as written, or in powers of ten past a trillion (no 300-digit lines)."""
    return str(n) if n < 10**12 else f"{float(n):.3g}"


def check_allocation(
    what: str, n_samples: int, n_columns: int, *, n_batch: int = 1, hint: str = ""
) -> int:
    """Refuse a request whose time series would exceed the memory budget.

    Parameters
    ----------
    what : str
        The request, for the message (``"simulate wing-gms"``).
    n_samples : int
        Time samples per record.
    n_columns : int
        Values per sample (states, outputs, inputs, working copies).
    n_batch : int, default 1
        Records of that size (a batch, a sweep).
    hint : str, optional
        How to shrink the request (``"use a larger dt"``).

    Returns
    -------
    int
        The estimate (B).

    Raises
    ------
    InputError
        The estimate exceeds :func:`memory_budget`.
    """
    # Python ints: the product of huge counts must not overflow
    need = int(n_samples) * max(int(n_columns), 1) * max(int(n_batch), 1) * 8
    budget, origin = memory_budget()
    if need > budget:
        shape = f"{_count(n_samples)} samples x {_count(n_columns)} columns"
        if n_batch > 1:
            shape = f"{_count(n_batch)} records x {shape}"
        raise InputError(
            f"{what}: {shape} x 8 bytes = {_human(need)}, over the memory budget of "
            f"{_human(budget)} ({origin}); {hint + ', or ' if hint else ''}raise the budget "
            f"with gustwing --max-memory SIZE or the environment variable {ENV_VAR} (e.g. 32G)"
        )
    return need
