"""Discrete gusts: time histories of the vertical gust velocity ``w(t)`` (m/s).

A discrete gust is a *spatial* profile ``U(s)`` frozen in the air; an aircraft
flying at airspeed ``V`` (m/s) has penetrated ``s = V (t - t0)`` metres of it at
time ``t`` (s). Each gust here is a frozen dataclass implementing the
:class:`~gustwing.simulate.Signal` protocol (called on an array of times, it
returns the gust velocity there) and has :meth:`delayed`: a point a distance
``x`` downstream of the reference point meets the same gust ``x / V`` seconds
later (``gust.delayed(x / V)``).

Sources
-------
* CS-25 Amdt 27, CS 25.341(a) "Discrete gust design criteria" (identical to
  FAR 25.341(a)): the one-minus-cosine gust, ``U_ref``, ``F_g``.
* MIL-F-8785C (1980), sec. 3.7.4 "Discrete gust model": the 1-cosine ramp.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..errors import InputError
from ._checks import finite, nonnegative, positive

__all__ = [
    "OneMinusCosine",
    "MilDiscrete",
    "SharpEdged",
    "reference_gust_velocity",
    "design_gust_velocity",
    "flight_profile_alleviation",
]

# CS 25.341(a)(5)(i): U_ref (m/s EAS) at altitudes (m), linear in between
_UREF_ALT = (0.0, 4572.0, 18288.0)
_UREF = (17.07, 13.41, 6.36)
# CS 25.341(a)(2): gust gradients H (m) to be investigated
H_MIN, H_MAX = 9.0, 107.0


def reference_gust_velocity(altitude: float = 0.0) -> float:
    """Reference gust velocity ``U_ref`` of CS 25.341(a)(5)(i), m/s EAS.

    ``U_ref`` is 17.07 m/s EAS at sea level, falls linearly to 13.41 m/s at
    4572 m (15 000 ft) and then linearly to 6.36 m/s at 18 288 m (60 000 ft).

    Parameters
    ----------
    altitude : float, default 0.0
        Pressure altitude (m), 0 to 18 288.

    Returns
    -------
    float
        ``U_ref`` (m/s, equivalent airspeed).

    Raises
    ------
    InputError
        ``altitude`` is not a finite number in 0..18 288 m.
    """
    where = "one-minus-cosine"
    h = finite(altitude, "altitude", where, "m")
    if not _UREF_ALT[0] <= h <= _UREF_ALT[-1]:
        raise InputError(
            f"{where}: altitude must be within 0..18288 m for U_ref of CS 25.341(a)(5), "
            f"found {h!r} m"
        )
    return float(np.interp(h, _UREF_ALT, _UREF))


def design_gust_velocity(H: float, altitude: float = 0.0, F_g: float = 1.0) -> float:
    """Design gust velocity ``U_ds = U_ref F_g (H / 107)^(1/6)``, CS 25.341(a)(4).

    Parameters
    ----------
    H : float
        Gust gradient (m): the distance parallel to the flight path for the gust
        to reach its peak, 9 to 107 m (CS 25.341(a)(2)).
    altitude : float, default 0.0
        Pressure altitude (m), 0 to 18 288, for ``U_ref``.
    F_g : float, default 1.0
        Flight profile alleviation factor, 0 < F_g <= 1 (see
        :func:`flight_profile_alleviation`).

    Returns
    -------
    float
        ``U_ds`` (m/s EAS; equal to true airspeed at sea level). Check: H = 9 m,
        F_g = 1 at sea level give 17.07 (9/107)^(1/6) = 11.30 m/s.

    Raises
    ------
    InputError
        ``H`` outside 9..107 m, ``altitude`` outside 0..18 288 m or ``F_g``
        outside (0, 1]; the message names the parameter.
    """
    where = "one-minus-cosine"
    H = finite(H, "H", where, "m")
    if not H_MIN <= H <= H_MAX:
        raise InputError(
            f"{where}: H must be within {H_MIN:g}..{H_MAX:g} m when U_ds is computed from "
            f"CS 25.341(a)(4), found {H!r} m; give U_ds to use another gust gradient"
        )
    return reference_gust_velocity(altitude) * _alleviation(F_g, where) * (H / H_MAX) ** (1 / 6)


def flight_profile_alleviation(
    Z_mo: float, MLW: float, MZFW: float, MTOW: float, altitude: float = 0.0
) -> float:
    """Flight profile alleviation factor ``F_g`` of CS 25.341(a)(6).

    At sea level ``F_g = 0.5 (F_gz + F_gm)`` with ``F_gz = 1 - Z_mo / 76200``
    (Z_mo in m) and ``F_gm = sqrt(R2 tan(pi R1 / 4))``, ``R1 = MLW / MTOW``,
    ``R2 = MZFW / MTOW``. CS 25.341(a)(6) then increases ``F_g`` linearly from
    this sea-level value to 1.0 at ``Z_mo``; with the default ``altitude = 0``
    the sea-level value is returned.

    Parameters
    ----------
    Z_mo : float
        Maximum operating altitude (m), 0 < Z_mo < 76 200.
    MLW, MZFW, MTOW : float
        Maximum landing, zero-fuel and take-off masses (any one mass unit, > 0;
        MLW and MZFW at most MTOW).
    altitude : float, default 0.0
        Altitude (m) at which F_g is wanted, 0..Z_mo (the linear increase).

    Returns
    -------
    float
        ``F_g`` (-), in (0, 1].

    Raises
    ------
    InputError
        A parameter is not finite, not positive, a mass exceeds MTOW,
        ``Z_mo >= 76200`` m or ``altitude`` is outside 0..Z_mo.
    """
    where = "flight profile alleviation"
    z = positive(Z_mo, "Z_mo", where, "m")
    if z >= 76200.0:
        raise InputError(f"{where}: Z_mo must be < 76200 m (F_gz > 0), found {z!r} m")
    mtow = positive(MTOW, "MTOW", where)
    r = {}
    for key, value in (("MLW", MLW), ("MZFW", MZFW)):
        m = positive(value, key, where)
        if m > mtow:
            raise InputError(f"{where}: {key} must be <= MTOW ({mtow!r}), found {m!r}")
        r[key] = m / mtow
    h = nonnegative(altitude, "altitude", where, "m")
    if h > z:
        raise InputError(f"{where}: altitude must be <= Z_mo ({z!r} m), found {h!r} m")
    f_gz = 1.0 - z / 76200.0
    f_gm = math.sqrt(r["MZFW"] * math.tan(math.pi * r["MLW"] / 4.0))
    f_g0 = 0.5 * (f_gz + f_gm)
    return f_g0 + (1.0 - f_g0) * h / z


def _alleviation(F_g: object, where: str) -> float:
    f = finite(F_g, "F_g", where)
    if not 0.0 < f <= 1.0:
        raise InputError(f"{where}: F_g must be in (0, 1], found {f!r}")
    return f


@dataclass(frozen=True)
class OneMinusCosine:
    """The CS/FAR 25.341(a) one-minus-cosine gust.

    ``U(s) = (U_ds / 2) (1 - cos(pi s / H))`` for ``0 <= s <= 2 H``, zero
    elsewhere, with ``s = V (t - t0)`` (CS 25.341(a)(3)). It peaks at ``U_ds``
    when ``s = H`` (``t = t0 + H / V``) and lasts ``2 H / V`` seconds.

    Parameters
    ----------
    H : float
        Gust gradient (m), > 0; 9..107 m when ``U_ds`` is computed.
    V : float
        Airspeed (m/s), > 0.
    U_ds : float, optional
        Design gust velocity (m/s; its sign is the gust direction). Default:
        :func:`design_gust_velocity` of ``H``, ``altitude`` and ``F_g``
        (CS 25.341(a)(4)). CS-25 gives it in EAS; at altitude the true gust
        velocity is ``U_ds / sqrt(rho / rho_0)``.
    altitude : float, default 0.0
        Altitude (m) for ``U_ref``, only used when ``U_ds`` is computed.
    F_g : float, default 1.0
        Flight profile alleviation factor in (0, 1], only used when ``U_ds``
        is computed.
    t0 : float, default 0.0
        Time (s) the gust front reaches the reference point.

    Raises
    ------
    InputError
        A parameter is not finite, ``H`` or ``V`` is not positive, or (with
        ``U_ds`` computed) ``H`` is outside 9..107 m.
    """

    H: float
    V: float
    U_ds: float | None = None
    altitude: float = 0.0
    F_g: float = 1.0
    t0: float = 0.0
    kind: ClassVar[str] = "one-minus-cosine"
    piecewise_constant: ClassVar[bool] = False

    def __post_init__(self) -> None:
        w = self.kind
        set_ = object.__setattr__
        set_(self, "H", positive(self.H, "H", w, "m"))
        set_(self, "V", positive(self.V, "V (airspeed)", w, "m/s"))
        set_(self, "altitude", finite(self.altitude, "altitude", w, "m"))
        set_(self, "F_g", _alleviation(self.F_g, w))
        set_(self, "t0", finite(self.t0, "t0", w, "s"))
        if self.U_ds is None:
            set_(self, "U_ds", design_gust_velocity(self.H, self.altitude, self.F_g))
        else:
            set_(self, "U_ds", finite(self.U_ds, "U_ds", w, "m/s"))

    @property
    def duration(self) -> float:
        """Time (s) to cross the gust, ``2 H / V``."""
        return 2.0 * self.H / self.V

    @property
    def peak_time(self) -> float:
        """Time (s) of the peak ``U_ds``, ``t0 + H / V``."""
        return self.t0 + self.H / self.V

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Start, peak and end ``(t0, t0 + H/V, t0 + 2H/V)`` (s).

        The slope is continuous, but the curvature jumps at the start and end;
        all three are given so that a solver cannot step over a short gust.
        """
        return (self.t0, self.peak_time, self.t0 + self.duration)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Gust velocity (m/s) at times ``t`` (s)."""
        # V (t - t0) may overflow to +-inf for a fast gust: outside the gust, 0 (no warning)
        with np.errstate(over="ignore", invalid="ignore"):
            s = self.V * (np.asarray(t, dtype=float) - self.t0)
            on = (s >= 0.0) & (s <= 2.0 * self.H)
            return np.where(on, 0.5 * self.U_ds * (1.0 - np.cos(np.pi * s / self.H)), 0.0)

    def delayed(self, tau: float) -> OneMinusCosine:
        """The same gust reaching the point ``tau`` seconds later (``t0 + tau``)."""
        return dataclasses.replace(self, t0=self.t0 + finite(tau, "tau", self.kind, "s"))


@dataclass(frozen=True)
class MilDiscrete:
    """The MIL-F-8785C discrete gust (sec. 3.7.4): a 1-cosine ramp that stays.

    ``w = 0`` for ``s < 0``; ``w = (V_m / 2) (1 - cos(pi s / d_m))`` for
    ``0 <= s <= d_m``; ``w = V_m`` for ``s > d_m``; ``s = V (t - t0)``.

    Parameters
    ----------
    d_m : float
        Gust length (m), > 0: distance over which the gust builds up.
    V_m : float
        Gust amplitude (m/s; its sign is the direction).
    V : float
        Airspeed (m/s), > 0.
    t0 : float, default 0.0
        Time (s) the gust front reaches the reference point.
    """

    d_m: float
    V_m: float
    V: float
    t0: float = 0.0
    kind: ClassVar[str] = "mil-discrete"
    piecewise_constant: ClassVar[bool] = False

    def __post_init__(self) -> None:
        w, set_ = self.kind, object.__setattr__
        set_(self, "d_m", positive(self.d_m, "d_m", w, "m"))
        set_(self, "V_m", finite(self.V_m, "V_m", w, "m/s"))
        set_(self, "V", positive(self.V, "V (airspeed)", w, "m/s"))
        set_(self, "t0", finite(self.t0, "t0", w, "s"))

    @property
    def rise_time(self) -> float:
        """Time (s) to reach ``V_m``, ``d_m / V``."""
        return self.d_m / self.V

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Start and end of the ramp ``(t0, t0 + d_m / V)`` (s)."""
        return (self.t0, self.t0 + self.rise_time)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Gust velocity (m/s) at times ``t`` (s)."""
        # V (t - t0) may overflow to +-inf: clipped to the ramp's ends, as it should be
        with np.errstate(over="ignore"):
            s = self.V * (np.asarray(t, dtype=float) - self.t0)
        ramp = 0.5 * self.V_m * (1.0 - np.cos(np.pi * np.clip(s, 0.0, self.d_m) / self.d_m))
        return np.where(s < 0.0, 0.0, ramp)

    def delayed(self, tau: float) -> MilDiscrete:
        """The same gust reaching the point ``tau`` seconds later (``t0 + tau``)."""
        return dataclasses.replace(self, t0=self.t0 + finite(tau, "tau", self.kind, "s"))


@dataclass(frozen=True)
class SharpEdged:
    """A sharp-edged gust: ``U`` from ``t0`` on, zero before (piecewise constant).

    The classical limit of a gust with zero gradient (the Küssner problem).

    Parameters
    ----------
    U : float
        Gust velocity (m/s; its sign is the direction).
    t0 : float, default 0.0
        Time (s) the gust edge reaches the reference point; the gust applies
        at ``t0`` itself.
    """

    U: float
    t0: float = 0.0
    kind: ClassVar[str] = "sharp-edged"
    piecewise_constant: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "U", finite(self.U, "U", self.kind, "m/s"))
        object.__setattr__(self, "t0", finite(self.t0, "t0", self.kind, "s"))

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The edge ``(t0,)`` (s)."""
        return (self.t0,)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Gust velocity (m/s) at times ``t`` (s)."""
        return np.where(np.asarray(t, dtype=float) >= self.t0, self.U, 0.0)

    def delayed(self, tau: float) -> SharpEdged:
        """The same gust reaching the point ``tau`` seconds later (``t0 + tau``)."""
        return dataclasses.replace(self, t0=self.t0 + finite(tau, "tau", self.kind, "s"))
