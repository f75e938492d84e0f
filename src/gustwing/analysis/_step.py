"""Unit-step response of one channel and its time-domain figures of merit.

Unlike ``control.step_info`` (which raises or misreports on responses that have
not settled in its automatic window), nothing here raises on a valid model: the
window is chosen from the slowest pole and extended until the response settles,
and figures that do not exist (unstable, marginally stable, not settled) are
``nan`` with ``settled=False`` and a note saying why.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq, minimize_scalar

from ..bondgraph._statespace import StateSpace
from ..errors import InputError
from ._lti import _Channel, _channel, _dc_gain, _stability_tol

__all__ = ["step_response", "StepResponse", "step_info", "StepInfo"]

_NAN = math.nan
_EPS = float(np.finfo(float).eps)
_Exact = Callable[[float], float] | None  # exact response y(t), to refine crossings
_TAIL = 0.25  # "settled": inside the band for at least the last quarter of the record
_MAX_SAMPLES = 2_000_000  # ~16 MB per array
_RETRIES = 8  # window doublings (x256) before giving up


@dataclass(frozen=True)
class StepInfo:
    """Figures of merit of a step response.

    Attributes
    ----------
    rise_time : float
        Time [s] from the first crossing of 10 % to the first crossing of 90 % of
        the steady state (``nan`` if undefined).
    settling_time : float
        First time [s] after which the response stays within the 2 % band around
        the steady state (``nan`` if it has not settled).
    overshoot : float
        Peak excess over the steady state in % of the steady state (0 when none).
    peak, peak_time : float
        Extreme value [output unit] in the direction of the steady state, and when [s].
    steady_state : float
        Final value [output unit]: the DC gain for a stable system.
    settled : bool
        Whether the figures describe a response that has settled.
    note : str
        Why figures are undefined, or other remarks (``""`` when none).
    """

    rise_time: float
    settling_time: float
    overshoot: float
    peak: float
    peak_time: float
    steady_state: float
    settled: bool
    note: str = ""


@dataclass(frozen=True, eq=False)
class StepResponse:
    """Response ``y(t)`` [output unit] to a unit step [input unit] at ``t = 0``.

    Attributes
    ----------
    t : numpy.ndarray
        Times [s], increasing from 0; uniform in pieces (finer while fast or
        oscillating modes are alive), exact at every sample.
    y : numpy.ndarray
        Output at those times, from zero initial state.
    info : StepInfo
        Its figures of merit.
    """

    t: np.ndarray
    y: np.ndarray
    info: StepInfo

    def __post_init__(self) -> None:
        for key in ("t", "y"):
            arr = np.array(getattr(self, key), dtype=float).ravel()
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)

    def plot(self, ax: Any = None) -> Any:
        """The response against time, its steady state and settling time marked;
        on ``ax`` or a new figure (not pyplot's: nothing is shown)."""
        if ax is None:
            from .._display import new_axes

            _, ax = new_axes()
        ax.plot(self.t, self.y)
        if np.isfinite(self.info.steady_state):
            ax.axhline(self.info.steady_state, color="0.5", lw=0.8, ls="--")
        if np.isfinite(self.info.settling_time):
            ax.axvline(self.info.settling_time, color="C3", lw=0.8, ls=":")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("unit-step response")
        ax.grid(True, alpha=0.3)
        return ax

    def _repr_html_(self) -> str:
        from .._display import figure_html, html_block, html_table

        i = self.info
        rows = [
            ["steady state", f"{i.steady_state:.6g}"],
            ["rise time (10-90 %)", f"{i.rise_time:.6g} s"],
            ["settling time (2 %)", f"{i.settling_time:.6g} s"],
            ["overshoot", f"{i.overshoot:.4g} %"],
            ["peak", f"{i.peak:.6g} at {i.peak_time:.6g} s"],
        ]
        return html_block(
            "step response" + ("" if i.settled else " (not settled)"),
            html_table(["", ""], rows),
            figure_html(self.plot().figure),
        )


def _undefined(note: str, steady_state: float = _NAN) -> StepInfo:
    return StepInfo(_NAN, _NAN, _NAN, _NAN, _NAN, steady_state, False, note)


def _crossing(t: np.ndarray, e: np.ndarray, i: int, g: _Exact = None) -> float:
    """Time where ``e`` (sampled ``g``) crosses zero between samples ``i-1`` and ``i``.

    Root of ``g`` when it is given (the exact response), else linear interpolation.
    """
    if i == 0 or e[i] == e[i - 1]:
        return float(t[i])
    if g is not None and g(t[i - 1]) * g(t[i]) < 0:
        return float(brentq(g, t[i - 1], t[i], xtol=1e-300, rtol=4 * _EPS))
    return float(t[i - 1] + (t[i] - t[i - 1]) * e[i - 1] / (e[i - 1] - e[i]))


def _minus(g: _Exact, level: float) -> _Exact:
    """``g - level`` (``None`` stays ``None``)."""
    return None if g is None else (lambda s: g(s) - level)


def _local_max(t: np.ndarray, z: np.ndarray, i: int, g: _Exact = None) -> tuple[float, float]:
    """(time, value) of the maximum of ``z`` near sample ``i``: of ``g`` on the two
    neighbouring intervals when given, else of a parabola through three samples."""
    if not 0 < i < z.size - 1:
        return float(t[i]), float(z[i])
    if g is not None:
        a, b = float(t[i - 1]), float(t[i + 1])
        r = minimize_scalar(
            lambda s: -g(s),
            bounds=(a, b),
            method="bounded",
            options={"xatol": 1e-12 * max(abs(b), 1e-300)},
        )
        return (float(r.x), -float(r.fun)) if -r.fun >= z[i] else (float(t[i]), float(z[i]))
    tt, zz = t[i - 1 : i + 2] - t[i], z[i - 1 : i + 2]
    a2, b1, c0 = np.polyfit(tt, zz, 2)
    if a2 < 0 and tt[0] <= -b1 / (2 * a2) <= tt[2]:
        return float(t[i] - b1 / (2 * a2)), float(c0 - b1 * b1 / (4 * a2))
    return float(t[i]), float(z[i])


def step_info(
    t: np.ndarray,
    y: np.ndarray,
    *,
    settling: float = 0.02,
    rise: tuple[float, float] = (0.1, 0.9),
    steady_state: float | None = None,
) -> StepInfo:
    """Figures of merit of a sampled step response; never raises on valid arrays.

    Parameters
    ----------
    t : array_like
        Times [s], strictly increasing.
    y : array_like
        Response [output unit] at those times.
    settling : float, optional
        Half-width of the settling band as a fraction of ``|steady_state|``.
    rise : (float, float), optional
        Rise-time limits as fractions of the steady state.
    steady_state : float, optional
        The known final value (e.g. the DC gain); by default the last sample.

    Returns
    -------
    StepInfo
        Crossing times are interpolated linearly, the peak by a parabola. With a
        negative steady state the figures are taken with the sign flipped
        (overshoot means below it). With a zero steady state the rise time and
        overshoot are ``nan`` and the band is ``settling`` times the peak ``|y|``.
        ``settled`` is True only if the response has been inside the band for at
        least the last quarter of the record; otherwise ``settling_time`` is ``nan``.
    """
    t, y = np.asarray(t, dtype=float).ravel(), np.asarray(y, dtype=float).ravel()
    if t.size != y.size or t.size < 2:
        raise InputError("step info: t and y must have the same length, at least 2")
    if not np.isfinite(t).all() or (np.diff(t) <= 0).any():
        raise InputError("step info: t must be finite and strictly increasing")
    if not 0 < settling < 1 or not 0 <= rise[0] < rise[1] <= 1:
        raise InputError("step info: need 0 < settling < 1 and 0 <= rise[0] < rise[1] <= 1")
    return _figures(t, y, steady_state, settling, rise, None)


def _figures(
    t: np.ndarray,
    y: np.ndarray,
    steady_state: float | None,
    settling: float,
    rise: tuple[float, float],
    f: _Exact,
) -> StepInfo:
    """:func:`step_info` on checked arrays; ``f(t)``, if given, is the exact response."""
    if not np.isfinite(y).all():
        return _undefined("the response is not finite (it grows without bound)")
    yss = float(y[-1]) if steady_state is None else float(steady_state)
    if not math.isfinite(yss):
        return _undefined("the steady state is undefined")
    notes = []
    ymax = float(np.max(np.abs(y)))
    # A DC gain computed through A^-1 loses about log10(cond A) digits; stiff
    # models (cond ~ 1e8) give "zero" as ~1e-14 of the peak, hence 1e-9.
    if abs(yss) <= 1e-9 * ymax or ymax == 0.0:
        # No 10-90 % or overshoot relative to zero; settle relative to the peak instead.
        peak_time, peak = _local_max(
            t, np.abs(y), int(np.argmax(np.abs(y))), None if f is None else lambda s: abs(f(s))
        )
        peak *= float(np.sign(y[int(np.argmax(np.abs(y)))]))
        band, yss = settling * abs(peak), 0.0
        rise_time = overshoot = _NAN
        notes.append(
            f"steady state is zero: rise time and overshoot are undefined; settling "
            f"uses a band of {100 * settling:.3g} % of the peak |y|"
        )
    else:
        z = y / yss  # normalised: rises from ~0 to 1 whatever the sign of yss
        fz = None if f is None else lambda s: f(s) / yss
        band = settling * abs(yss)
        lo, hi = np.flatnonzero(z >= rise[0]), np.flatnonzero(z >= rise[1])
        if hi.size:
            rise_time = _crossing(t, z - rise[1], int(hi[0]), _minus(fz, rise[1])) - _crossing(
                t, z - rise[0], int(lo[0]), _minus(fz, rise[0])
            )
        else:
            rise_time = _NAN
            notes.append(f"never reaches {100 * rise[1]:.3g} % of the steady state")
        peak_time, zp = _local_max(t, z, int(np.argmax(z)), fz)
        peak, overshoot = zp * yss, max(0.0, zp - 1.0) * 100.0
        z0 = float(z[: int(lo[0]) + 1].min()) if lo.size else float(z.min())
        if z0 < -1e-3:  # moves the wrong way before rising: odd number of zeros in s > 0
            notes.append(f"initial undershoot of {-100 * z0:.3g} % (non-minimum phase)")
    e = np.abs(y - yss) - band
    ge = None if f is None else (lambda s: abs(f(s) - yss) - band)
    out = np.flatnonzero(e > 0)
    k = int(out[-1]) if out.size else -1
    settling_time = _NAN if k == t.size - 1 else _crossing(t, e, k + 1, ge)
    if ge is not None and k < t.size - 1:
        # A peak between samples may leave the band after the last sample that does.
        j = np.flatnonzero((e[1:-1] >= e[:-2]) & (e[1:-1] >= e[2:]) & (e[1:-1] > -0.05 * band))
        for i in (j[j + 1 > k] + 1)[::-1][:200]:
            tp, ep = _local_max(t, e, int(i), ge)
            if ep > 0:
                settling_time = float(brentq(ge, tp, t[i + 1], xtol=1e-300, rtol=4 * _EPS))
                break
    settled = settling_time <= t[0] + (1 - _TAIL) * (t[-1] - t[0])  # False for nan
    if not settled:
        if math.isfinite(settling_time):
            notes.append(
                f"entered the {100 * settling:.3g} % band only at t = "
                f"{settling_time:.6g} s, too late in the record to be sure it stays"
            )
        else:
            notes.append(
                f"not inside the {100 * settling:.3g} % band at the end of the record "
                f"(t = {t[-1]:.6g} s)"
            )
        settling_time = _NAN
    return StepInfo(
        rise_time, settling_time, overshoot, peak, peak_time, yss, bool(settled), "; ".join(notes)
    )


def _classify(p: np.ndarray, tol: float) -> tuple[str, str]:
    """('stable' | 'unstable' | 'marginal' | 'static', why) from the channel poles."""
    if p.size == 0:
        return "static", "no dynamics in this channel (static gain)"
    bad = p[p.real > tol]
    if bad.size:
        ps = ", ".join(f"{v.real:.6g}{v.imag:+.6g}j" if v.imag else f"{v.real:.6g}" for v in bad)
        return "unstable", (
            f"unstable: pole(s) with positive real part at {ps}; the response "
            "grows without bound and has no steady state"
        )
    axis = p[np.abs(p.real) <= tol]
    if axis.size:
        parts = []
        if (np.abs(axis.imag) <= tol).any():
            parts.append("a pole at s = 0 (integrator): the response drifts")
        w = sorted({float(f"{abs(v.imag):.12g}") for v in axis if abs(v.imag) > tol})
        if w:
            parts.append(
                "poles on the imaginary axis at +-j"
                + ", +-j".join(f"{x:.6g}" for x in w)
                + " [rad/s]: the response oscillates forever"
            )
        return "marginal", (
            "marginally stable: " + " and ".join(parts) + "; there is no steady state"
        )
    return "stable", ""


def _auto_t_end(p: np.ndarray, kind: str, tol: float) -> float:
    """Window [s]: 10 time constants of the slowest mode, 1.5 periods of oscillations."""
    if kind == "unstable":
        return 5.0 / float(p.real.max())  # growth by e^5 shows the instability
    live = p[p.real < -tol]
    t_end = 10.0 / float(-live.real.max()) if live.size else 0.0
    for v in live:
        if v.imag != 0 and -v.real < 0.9 * abs(v):
            t_end = max(t_end, 1.5 * 2 * math.pi / abs(v.imag))
    for v in p[np.abs(p.real) <= tol]:
        if abs(v.imag) > tol:
            t_end = max(t_end, 5 * 2 * math.pi / abs(v.imag))
    if t_end == 0.0:  # only integrators (or no poles): use any other scale, else 10 s
        scales = np.abs(p[np.abs(p) > tol])
        t_end = 10.0 / float(scales.min()) if scales.size else 10.0
    return t_end


def _segments(p: np.ndarray, t_end: float, n: int) -> list[tuple[float, int]]:
    """Pieces (step [s], count) of the time grid over ``[0, t_end]``.

    The base step is ``t_end / n``; while a mode is alive (for 12 of its time
    constants) the step is also at most 1/20 of its time constant and 1/50 of its
    period, so fast and oscillating modes are resolved without sampling the whole
    window finely.
    """
    base = t_end / n
    modes = []  # (alive until [s], step it needs [s]) of the modes that need less than base
    for v in p:
        sig, w = -float(v.real), abs(float(v.imag))
        h = min(1 / (20 * abs(sig)) if sig else math.inf, 2 * math.pi / (50 * w) if w else math.inf)
        if h < base:
            modes.append((12 / sig if sig > 0 else math.inf, h))
    edges = sorted({0.0, t_end, *(a for a, _ in modes if a < t_end)})
    segs: list[list[float]] = []  # [span, step]
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        h = min([base] + [hm for alive, hm in modes if alive > a])
        if segs and segs[-1][1] == h:
            segs[-1][0] += b - a
        else:
            segs.append([b - a, h])
    counts = [max(1, math.ceil(span / h)) for span, h in segs]
    scale = max(1.0, sum(counts) / _MAX_SAMPLES)
    counts = [max(1, math.floor(c / scale)) for c in counts]
    return [(span / c, c) for (span, _), c in zip(segs, counts, strict=True)]


def _simulate(ch: _Channel, segs: list[tuple[float, int]]) -> tuple[np.ndarray, np.ndarray]:
    """Exact (zero-order-hold) unit-step response sampled on the segment grid."""
    A, b, c, d = ch.A, ch.b, ch.c, ch.d
    k = A.shape[0]
    t_parts, y_parts = [np.zeros(1)], [np.full(1, d)]
    x, t0 = np.zeros(k), 0.0
    for h, count in segs:
        t_parts.append(t0 + h * np.arange(1, count + 1))
        t0 += h * count
        if k == 0:
            y_parts.append(np.full(count, d))
            continue
        M = np.zeros((k + 1, k + 1))
        M[:k, :k], M[:k, k] = A * h, b * h
        E = sla.expm(M)  # [[Phi, Gamma], [0, 1]]: exact for a constant input over h
        Phi, Gam = E[:k, :k], E[:k, k]
        # Blocks of m steps: y[j] = (c Phi^j) x + c Gamma_j + d, Gamma_j = sum_{i<j} Phi^i Gam.
        m = min(count, 256)
        Cs = np.empty((m + 1, k))
        Cs[0] = c
        for j in range(m):
            Cs[j + 1] = Cs[j] @ Phi
        gs = np.cumsum(Cs[:m] @ Gam)
        P, G = np.linalg.matrix_power(Phi, m), np.zeros(k)
        for _ in range(m):
            G = Phi @ G + Gam
        ys = np.empty(count)
        done = 0
        while done < count:
            q = min(m, count - done)
            ys[done : done + q] = Cs[1 : q + 1] @ x + gs[:q] + d
            if q == m:
                x = P @ x + G
            else:
                for _ in range(q):
                    x = Phi @ x + Gam
            done += q
        y_parts.append(ys)
    return np.concatenate(t_parts), np.concatenate(y_parts)


def _exact(ch: _Channel) -> Callable[[float], float]:
    """Exact step response ``y(t)`` from zero state (one matrix exponential per call)."""
    k = ch.A.shape[0]
    M = np.zeros((k + 1, k + 1))
    M[:k, :k], M[:k, k] = ch.A, ch.b
    return lambda t: float(ch.c @ sla.expm(M * t)[:k, k]) + ch.d


def step_response(
    ss: StateSpace, input: str, output: str, t_end: float | None = None, n: int = 2000
) -> StepResponse:
    """Response of ``output`` to a unit step of ``input`` from zero initial state.

    Parameters
    ----------
    ss : StateSpace
        The model.
    input, output : str
        Names of the input and output (raises ``ModelError`` listing the valid names).
    t_end : float, optional
        Length of the record [s]. By default 10 time constants of the slowest
        decaying mode of the channel (and at least 1.5 periods of its oscillations),
        doubled until the response settles (up to 256 times longer).
    n : int, optional
        Number of samples of the base uniform grid; more are used while fast or
        oscillating modes are alive (at most 2 000 000 in all).

    Returns
    -------
    StepResponse
        ``t``, ``y`` and the :class:`StepInfo` (steady state = DC gain). For an
        unstable or marginally stable channel the figures are ``nan`` with
        ``settled=False`` and a note; this function does not raise for those.

    Notes
    -----
    The minimal realisation of the channel is simulated, discretised exactly
    (matrix exponential), so every sample is exact up to rounding.
    """
    if t_end is not None and not (math.isfinite(t_end) and t_end > 0):
        raise InputError(f"step response: t_end must be positive and finite, found {t_end!r}")
    if int(n) != n or n < 10:
        raise InputError(f"step response: n must be an integer >= 10, found {n!r}")
    ch = _channel(ss, input, output)
    p = ch.poles
    tol = _stability_tol(ch.A)
    kind, why = _classify(p, tol)
    auto = t_end is None
    T = _auto_t_end(p, kind, tol) if auto else float(t_end)
    if kind in ("unstable", "marginal"):
        t, y = _simulate(ch, _segments(p, T, int(n)))
        return StepResponse(t, y, _undefined(why))
    yss, f = _dc_gain(ch)[0], _exact(ch)
    for _ in range(_RETRIES + 1 if auto and math.isfinite(yss) else 1):
        t, y = _simulate(ch, _segments(p, T, int(n)))
        info = _figures(t, y, yss, 0.02, (0.1, 0.9), f)
        if info.settled:
            break
        T *= 2.0
    notes = [s for s in (why, info.note) if s]
    if not info.settled:
        notes.append(
            f"not settled even in the automatic window of {t[-1]:.6g} s"
            if auto
            else "pass a longer t_end (or none, for the automatic window)"
        )
    note = "; ".join(notes)
    return StepResponse(t, y, info if note == info.note else replace(info, note=note))
