"""Poles and zeros as a table people can read: real where they are real, repeated
ones counted once, the slowest first, with what matters named in a headline.

* An eigenvalue whose imaginary part is below ``REAL_RTOL`` of its size (or
  ``ATOL`` absolutely) is real: what rounding leaves of a real pole
  (``-3160.04 +- 1.4e-12j``).
* Values within ``GROUP_RTOL`` of each other (relative to their size) are one
  row with their multiplicity: the 16 identical feathers of a wing give each of
  their poles 16 times, split by rounding into values a few 1e-9 apart (the
  uav's feathers, along the span, differ by up to a few 1e-6); ``gustwing
  modes`` groups by the same rule.
* Rows run by real part, the one nearest the imaginary axis (the slowest, or an
  unstable one) first; a complex pair is one row ``re ± im j``.
* Each row has the natural frequency ``wn = |s|`` [rad/s], the damping ratio
  ``zeta = -re/wn``, and the time constant ``-1/re`` [s] of a real root or the
  period ``2 pi/im`` [s] of a pair.
* The headline names the slowest pole, the least damped pair and any pole on or
  right of the imaginary axis (within ``AXIS_RTOL`` of the largest size: the
  integrators of a free body); for zeros, one at the origin (a sensor's
  derivative action: the PZT's) and any in the right half plane (a
  non-minimum-phase channel).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["RootRow", "RootTable", "root_table", "same_root", "snap_real", "write_csv"]

REAL_RTOL = 1e-6  # above sqrt(eps): a defective repeated real root splits by that much
GROUP_RTOL = 1e-5
AXIS_RTOL = 1e-10
ATOL = 1e-12
#: Rows shown on a terminal before the rest is summarised (poles, zeros): the
#: slowest ones, which are what a reader looks for
SHOWN = {"poles": 12, "zeros": 6}


@dataclass(frozen=True)
class RootRow:
    """One distinct root (a pair counts once), and how often it occurs."""

    real: float
    imag: float  # >= 0: a pair is re +- imag j
    multiplicity: int

    @property
    def wn(self) -> float:
        """Natural frequency [rad/s]."""
        return math.hypot(self.real, self.imag)

    @property
    def zeta(self) -> float:
        """Damping ratio (nan at the origin)."""
        return -self.real / self.wn if self.wn else math.nan

    @property
    def time(self) -> float:
        """Time constant ``-1/re`` of a real root, period ``2 pi/im`` of a pair [s]."""
        if self.imag:
            return 2.0 * math.pi / self.imag
        return -1.0 / self.real if self.real else math.inf

    def value(self) -> str:
        if self.imag:
            return f"{self.real:.6g} ± {self.imag:.6g}j"
        return f"{self.real:.6g}"

    def time_text(self, kind: str = "poles") -> str:
        """``time constant`` (decay), ``grows e-fold in`` (unstable), the period of a
        pair; ``integrator`` / ``at the origin`` for a root at zero."""
        if not self.imag and self.real == 0:
            return "integrator" if kind == "poles" else "at the origin"
        if self.real > 0:
            decay = f"grows e-fold in {1.0 / self.real:.4g} s"
        elif self.real < 0:
            decay = f"time constant {-1.0 / self.real:.4g} s"
        else:
            decay = "undamped"
        return decay + (f", period {self.time:.4g} s" if self.imag else "")

    def text(self, kind: str = "poles") -> str:
        times = self.time_text(kind)
        mult = f"  ×{self.multiplicity}" if self.multiplicity > 1 else ""
        return f"{self.value():<28}{mult:<6} wn {self.wn:<10.4g} zeta {self.zeta:<8.3g} {times}"

    def to_dict(self) -> dict:
        def num(x):
            return None if math.isnan(x) else ("inf" if math.isinf(x) else float(x))

        return {
            "real": float(self.real),
            "imag": float(self.imag),
            "multiplicity": self.multiplicity,
            "wn": num(self.wn),
            "zeta": num(self.zeta),
            ("period" if self.imag else "time_constant"): num(self.time),
        }


@dataclass(frozen=True)
class RootTable:
    """Grouped roots and their headline (see the module)."""

    kind: str  # "poles" or "zeros"
    rows: tuple[RootRow, ...]
    count: int  # every root, with multiplicity and both members of a pair
    scale: float  # the largest |root| (for the axis tolerance)

    axis_tol: float = math.nan  # a root within this of the axis is on it (nan: AXIS_RTOL)

    def _axis(self) -> float:
        if math.isfinite(self.axis_tol):
            return self.axis_tol
        return AXIS_RTOL * max(self.scale, 1.0)

    def headline(self) -> list[str]:
        """What matters: the slowest pole, the least damped pair, the unstable ones; for
        zeros, one at the origin and any in the right half plane."""
        if not self.rows:
            return [f"{self.kind}: none"]
        tol = self._axis()
        out = []
        if self.kind == "poles":
            stable = [r for r in self.rows if r.real < -tol]
            bad = [r for r in self.rows if r.real >= -tol]
            if stable:
                out.append(f"slowest pole: {stable[0].value()} ({stable[0].time_text()})")
            pairs = [r for r in stable if r.imag]
            if pairs:
                p = min(pairs, key=lambda r: r.zeta)
                out.append(
                    f"least damped pair: {p.value()} (zeta {p.zeta:.3g}, wn {p.wn:.4g} rad/s)"
                )
            if bad:
                out.append(
                    "on or right of the imaginary axis: "
                    + ", ".join(
                        r.value() + (f" ×{r.multiplicity}" if r.multiplicity > 1 else "")
                        for r in bad
                    )
                )
            else:
                out.append("every pole in the left half plane: stable")
        else:
            origin = [r for r in self.rows if abs(r.real) <= tol and abs(r.imag) <= tol]
            rhp = [r for r in self.rows if r.real > tol]
            if origin:
                m = sum(r.multiplicity for r in origin)
                out.append(f"a zero at the origin (×{m}): the channel differentiates (no DC gain)")
            if rhp:
                out.append(
                    "right-half-plane zeros (non-minimum phase): "
                    + ", ".join(r.value() for r in rhp)
                )
            if not origin and not rhp:
                out.append("no zero at the origin or in the right half plane")
        return out

    def to_text(self, shown: int | None = None) -> str:
        """The headline and the table; past ``shown`` rows (default :data:`SHOWN`) a
        summary line."""
        shown = SHOWN.get(self.kind, 12) if shown is None else shown
        lines = [f"{self.kind} ({self.count}, {len(self.rows)} distinct):"]
        lines += [f"  {h}" for h in self.headline()]
        for r in self.rows[:shown]:
            lines.append(f"    {r.text(self.kind)}")
        rest = self.rows[shown:]
        if rest:
            n = sum(r.multiplicity * (2 if r.imag else 1) for r in rest)
            lines.append(
                f"    ... {len(rest)} more distinct ({n} {self.kind}, the fastest down to "
                f"{rest[-1].value()}; --json or --poles FILE.csv: all)"
            )
        return "\n".join(lines)

    def to_dict(self) -> dict:
        return {
            "count": self.count,
            "headline": self.headline(),
            "rows": [r.to_dict() for r in self.rows],
        }

    def csv_rows(self) -> list[list]:
        return [
            [self.kind[:-1], r.real, r.imag, r.multiplicity, r.wn, r.zeta, r.time]
            for r in self.rows
        ]


def snap_real(values) -> np.ndarray:
    """The roots with an imaginary part below ``REAL_RTOL`` of their size (or
    ``ATOL``) made real: what rounding leaves of a real root."""
    v = np.asarray(values, dtype=complex).ravel()
    small = np.abs(v.imag) <= np.maximum(REAL_RTOL * np.abs(v), ATOL)
    return np.where(small, v.real + 0j, v)


def same_root(a: complex, b: complex) -> bool:
    """Whether two roots are one repeated root: within ``GROUP_RTOL`` of their size."""
    return abs(a - b) <= GROUP_RTOL * max(abs(a), abs(b), ATOL)


def root_table(
    values, kind: str = "poles", *, axis_tol: float | None = None, scale: float | None = None
) -> RootTable:
    """Group the roots ``values`` (complex, conjugates included) into a table.

    ``axis_tol``: a root this close to the imaginary axis is on it, and this close
    to the origin at it (default ``AXIS_RTOL`` of ``scale``, the largest root's
    size unless given: a model's zeros are best judged on its poles' scale, as a
    zero at 1e9 would otherwise pull a real one at -0.01 to the origin).
    """
    v = snap_real(values)
    size = float(np.max(np.abs(v))) if v.size else 0.0
    scale = size if scale is None else float(scale)
    tol = AXIS_RTOL * max(scale, 1.0) if axis_tol is None else float(axis_tol)
    if v.size == 0:
        return RootTable(kind, (), 0, scale, tol)
    # a root this close to the origin is at it (a PZT's derivative zero)
    v = np.where(np.abs(v) <= tol, 0j, v)
    rows: list[list] = []  # [root in the upper half plane, count]
    for z in sorted((z for z in v if z.imag >= 0), key=lambda z: (-z.real, z.imag)):
        for row in rows:
            if same_root(row[0], z):
                row[1] += 1
                break
        else:
            rows.append([z, 1])
    out = tuple(RootRow(float(z.real), float(z.imag), int(c)) for z, c in rows)
    out = tuple(sorted(out, key=lambda x: (-x.real, x.imag)))
    return RootTable(kind, out, int(v.size), scale, tol)


def write_csv(path: str | Path, *tables: RootTable) -> Path:
    """Every row of the tables, one CSV: kind, real, imag, multiplicity, wn [rad/s],
    zeta, time [s] (time constant of a real root, period of a pair)."""
    from ._io import atomic_path

    p = Path(path)
    with atomic_path(p) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["kind", "real", "imag", "multiplicity", "wn", "zeta", "time_s"])
        for t in tables:
            w.writerows(t.csv_rows())
    return p
