"""Run the reproduction on one BLAS thread.

Its models are small (at most 139 states): a multithreaded BLAS gains nothing on
them and, on a busy 2-core machine, loses much (measured here: ``eigvals`` of
the 134-state wing-GMS 0.58 s per call with two OpenBLAS threads against
0.015 s with one; the blocked recurrence of the exact simulation 1.4 s
against 0.27 s). :func:`gustwing.simulate.simulate` limits itself the same way;
the reproduction also calls the linear algebra directly.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

__all__ = ["one_blas_thread"]


def one_blas_thread(fn: F) -> F:
    """``fn`` with the BLAS limited to one thread while it runs."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1, user_api="blas"):
            return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
