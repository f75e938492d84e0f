"""Measured gust records: gust velocity samples read from a CSV file."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from ..errors import InputError
from ..signals import TimeSeries
from ._checks import finite, positive

__all__ = ["GustRecord"]


# eq=False: the fields are arrays, whose == is elementwise (and unhashable)
@dataclass(frozen=True, eq=False)
class GustRecord:
    """A sampled gust velocity, interpolated linearly, holding its end values outside.

    Parameters
    ----------
    t : array_like
        Sample times (s), finite and strictly increasing.
    w : array_like
        Gust velocity (m/s) at those times, finite.
    t0 : float, default 0.0
        Time shift (s): the signal is the record at ``t - t0``.
    source : str, optional
        Where the record came from (a file), for messages and ``repr``.

    Notes
    -----
    The kinks of the linear interpolation at the samples are not listed as
    :attr:`breakpoints` (a record is a sampled continuous signal; listing
    every sample would make a solver stop at each).
    """

    t: np.ndarray
    w: np.ndarray
    t0: float = 0.0
    source: str | None = field(default=None, compare=False)
    kind: ClassVar[str] = "gust-record"
    piecewise_constant: ClassVar[bool] = False

    def __post_init__(self) -> None:
        where = "gust record"
        t = np.array(self.t, dtype=float).reshape(-1)
        w = np.array(self.w, dtype=float).reshape(-1)
        if t.size == 0:
            raise InputError(f"{where}: t must hold at least one sample, found none", self.source)
        if w.size != t.size:
            raise InputError(
                f"{where}: w must have as many samples as t ({t.size}), found {w.size}",
                self.source,
            )
        for name, x in (("t", t), ("w", w)):
            bad = np.flatnonzero(~np.isfinite(x))
            if bad.size:
                i = int(bad[0])
                raise InputError(
                    f"{where}: {name} must be finite, found {name}[{i}] = {float(x[i])!r}",
                    self.source,
                )
        bad = np.flatnonzero(np.diff(t) <= 0.0)
        if bad.size:
            i = int(bad[0])
            raise InputError(
                f"{where}: t must be strictly increasing, found t[{i}] = {float(t[i])!r} "
                f"then t[{i + 1}] = {float(t[i + 1])!r}",
                self.source,
            )
        t.setflags(write=False)
        w.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "w", w)
        object.__setattr__(self, "t0", finite(self.t0, "t0", where, "s"))

    @classmethod
    def from_csv(cls, path: str | Path) -> GustRecord:
        """Read a record from a CSV file: a header, then rows of time (s), velocity (m/s).

        Parameters
        ----------
        path : str or pathlib.Path
            The file: one header row of two names (e.g. ``t,w``), then rows of
            two finite numbers with time strictly increasing. Blank lines are
            skipped.

        Returns
        -------
        GustRecord

        Raises
        ------
        InputError
            The file is missing or unreadable, the header is not two names, a
            row is not two finite numbers, or time does not increase; the
            message names the file and the line.
        """
        series = TimeSeries.from_csv(path)
        return cls(series.t, series.values, source=str(path))

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """None (see the notes): the empty tuple."""
        return ()

    @property
    def duration(self) -> float:
        """Time (s) from the first to the last sample."""
        return float(self.t[-1] - self.t[0])

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Gust velocity (m/s) at times ``t`` (s), interpolated linearly."""
        return np.interp(np.asarray(t, dtype=float) - self.t0, self.t, self.w)

    def resampled(self, dt: float) -> GustRecord:
        """The record on the uniform grid ``t[0], t[0] + dt, ...`` (linear interpolation)."""
        dt = positive(dt, "dt", "gust record", "s")
        n = int(np.floor(self.duration / dt + 1e-9))
        t = self.t[0] + dt * np.arange(n + 1)
        return dataclasses.replace(self, t=t, w=np.interp(t, self.t, self.w))

    def delayed(self, tau: float) -> GustRecord:
        """The same record ``tau`` seconds later (``t0 + tau``)."""
        return dataclasses.replace(self, t0=self.t0 + finite(tau, "tau", "gust record", "s"))
