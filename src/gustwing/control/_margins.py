"""Stability margins of a designed loop, one control channel at a time.

Each control channel ``i`` is broken at the plant input with the other loops
closed: a signal ``e_i`` injected there returns as ``r_i = l_i(jw) e_i`` with

    l_i = M_ii + M_io (I - M_oo)^-1 M_oi,     M = K(jw) G_yu(jw)

(``u = K y``, ``o`` the other channels), and the loop transfer in the
negative-feedback convention is ``L_i = -l_i``. From ``L_i`` on a frequency
grid:

* gain margin: ``1/|L_i|`` where its phase crosses -180 deg (of all the
  crossings, the factor nearest 1, above or below; infinite if it never
  crosses), and the phase margin ``180 + angle L_i`` where ``|L_i|`` crosses 1
  (the smallest in size), the crossings interpolated linearly in ``log w``
  between grid points, as python-control's ``stability_margins`` defines them
  (a test compares the two);
* the balanced disk margin (skew 0): ``alpha = 1 / max_w |S_i - T_i| / 2``,
  ``S_i = 1/(1 + L_i)``, ``T_i = 1 - S_i``, with the gain margin it
  guarantees ``(2 + alpha)/(2 - alpha)`` and phase margin ``2 atan(alpha/2)``
  (Blight, Dailey and Gangsaas 1994; Seiler, Packard and Gahinet 2020): the
  gain and phase may change together by that much and the loop stays stable.

Frequency responses by python-control (Slycot's TB05AD, Hessenberg-based), so
a grid over a 355-state plant costs seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["FREQUENCIES", "LoopMargins", "classical_margins", "loop_margins", "loop_transfers"]

#: The default grid [rad/s]: zero (a phase crossover at DC: a loop with L(0) < 0),
#: then the flight modes (0.1 rad/s) to past the feathers' coils
FREQUENCIES = np.concatenate([[0.0], np.logspace(-2, 5, 700)])


@dataclass(frozen=True)
class LoopMargins:
    """One control channel's margins, the others closed.

    Attributes
    ----------
    control : str
    gain_margin : float
        Factor (``inf``: the phase never crosses -180 deg on the grid).
    phase_margin : float
        Degrees (``inf``: ``|L|`` never crosses 1).
    disk_margin : float
        ``alpha`` of the balanced disk (``inf``: no loop, ``L = 0``).
    disk_gain_margin : float
        Factor that ``alpha`` guarantees.
    disk_phase_margin : float
        Degrees that ``alpha`` guarantees.
    """

    control: str
    gain_margin: float
    phase_margin: float
    disk_margin: float
    disk_gain_margin: float
    disk_phase_margin: float

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def _response(a, b, c, d, omega: np.ndarray) -> np.ndarray:
    """``(n_w, n_out, n_in)`` frequency response of a state space (nan at w = 0 where
    ``a`` is singular: an integrator has no DC gain)."""
    import control

    if a.shape[0] == 0:
        return np.broadcast_to(d, (omega.size, *d.shape)).astype(complex)
    if omega.size and omega[0] == 0.0:
        try:
            dc = (d - c @ np.linalg.solve(a, b)).astype(complex)
        except np.linalg.LinAlgError:
            dc = np.full(d.shape, np.nan, dtype=complex)
        return np.concatenate([dc[None], _response(a, b, c, d, omega[1:])])
    sys = control.ss(a, b, c, d)
    fr = sys.frequency_response(omega, squeeze=False)
    resp = fr.frdata if hasattr(fr, "frdata") else fr.fresp  # (n_out, n_in, n_w)
    return np.moveaxis(np.asarray(resp), -1, 0)


def loop_transfers(p, k, omega: np.ndarray) -> np.ndarray:
    """``(n_u, n_w)``: each channel's ``L_i(jw)`` (see the module)."""
    b = p.blocks()
    g = _response(b["A"], b["B2"], b["C2"], b["D22"], omega)  # y from u
    kk = _response(k.A, k.B, k.C, k.D, omega)  # u from y
    m = kk @ g  # (n_w, n_u, n_u)
    n = p.n_u
    out = np.empty((n, omega.size), dtype=complex)
    for i in range(n):
        o = [j for j in range(n) if j != i]
        if not o:
            out[i] = -m[:, 0, 0]
            continue
        moo = m[:, o][:, :, o]
        moi = m[:, o, i][:, :, None]
        mio = m[:, i, o][:, None, :]
        back = np.linalg.solve(np.eye(n - 1)[None] - moo, moi)
        out[i] = -(m[:, i, i] + (mio @ back)[:, 0, 0])
    return out


def _disk(lw: np.ndarray) -> tuple[float, float, float]:
    peak = float(np.max(np.abs((1.0 - lw) / (2.0 * (1.0 + lw)))))
    alpha = math.inf if peak == 0.0 else 1.0 / peak
    if alpha >= 2.0:  # the disk holds every gain from 0 to infinity
        return alpha, math.inf, 2.0 * math.degrees(math.atan(alpha / 2.0))
    return alpha, (2.0 + alpha) / (2.0 - alpha), 2.0 * math.degrees(math.atan(alpha / 2.0))


def _crossings(f: np.ndarray, g: np.ndarray, logw: np.ndarray) -> np.ndarray:
    """Values of ``g`` where ``f`` changes sign, interpolated linearly in ``log w``."""
    k = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    s = f[k] / (f[k] - f[k + 1])
    return g[k] + s * (g[k + 1] - g[k]), logw[k] + s * (logw[k + 1] - logw[k])


def classical_margins(lw: np.ndarray, w: np.ndarray) -> tuple[float, float]:
    """``(gain margin, phase margin [deg])`` of a loop transfer on a frequency grid
    (which may start at ``w = 0``, where ``L`` is real)."""
    ok = np.isfinite(lw)
    lw, w = lw[ok], w[ok]
    dc = lw[0].real if w.size and w[0] == 0.0 else None
    if dc is not None:
        lw, w = lw[1:], w[1:]
    logw = np.log(w)
    # phase crossover: Im L = 0 with Re L < 0 (at DC too: L(0) is real)
    re, at = _crossings(lw.imag, lw.real, logw)
    gains = -re[re < 0]
    if dc is not None and dc < 0:
        gains = np.append(gains, -dc)
    gm = math.inf
    if gains.size:
        gm = float(1.0 / gains[np.argmin(np.abs(np.log(gains)))])
    # gain crossover: |L| = 1, the phase interpolated on the unwrapped angle
    mag = np.log(np.abs(lw))
    ph, _ = _crossings(mag, np.unwrap(np.angle(lw)), logw)
    pm = math.inf
    if ph.size:
        margins = (np.degrees(ph) + 180.0 + 180.0) % 360.0 - 180.0
        pm = float(margins[np.argmin(np.abs(margins))])
    return gm, pm


def loop_margins(p, k, omega: np.ndarray | None = None) -> tuple[LoopMargins, ...]:
    """Gain, phase and disk margins of each control channel of ``k`` on ``p``."""
    w = FREQUENCIES if omega is None else np.asarray(omega, dtype=float)
    out = []
    for name, lw in zip(p.controls, loop_transfers(p, k, w), strict=True):
        if not np.any(lw):
            out.append(LoopMargins(name, math.inf, math.inf, math.inf, math.inf, 180.0))
            continue
        out.append(LoopMargins(name, *classical_margins(lw, w), *_disk(lw)))
    return tuple(out)
