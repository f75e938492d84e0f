"""The flapping drive of the UAV: a prescribed wing beat, started and stopped smoothly.

The drive at each wing root prescribes the wing's rigid flap angle (both wings
alike, the symmetric beat) and SmartBird's active twist, linear along the span::

    Phi(t)      = phi_glide + flap_phi0 A(t) sin(psi)          flap angle (up)
    theta_tw(t) = flap_theta0 A(t) sin(psi + flap_psi) y / l   twist (nose up)

with the phase ``psi`` and the envelope ``A`` states of the graph::

    MSf (2 pi flap_f) -> 0 -> C:flap.phase (law 0)     psi = 2 pi f t, exactly
    MSf (flap.A_rate.q) -> 0 -> C:flap.A (law 0)       the envelope, 0 (glide) to 1
    MSf (input flap.env_acc) -> 0 -> C:flap.A_rate     its rate; the input is its
                                                       piecewise-constant acceleration

so that the flap's rate and acceleration are exact functions of the states and
of a piecewise-constant input: no derivative of a sampled signal is needed, and
a start or stop (a ramp of the envelope over ``flap_ramp`` seconds, its
acceleration +-4/ramp^2 in two halves: the envelope and its rate continuous)
is an event of the simulation, at the input's breakpoints.

In the bond graph, each strip's normal velocity gets the flap's share
``-y_k dPhi/dt`` from a flow source (whose effort is the force the drive
works against), the heave and pitch shares are modulated by ``cos(Phi)``, and
the wing's rigid inertia acts on the body as the effort ``S_1 d/dt(cos(Phi)
dPhi/dt)`` (``S_1 = m_wing l / 2``, its first moment about the hinge; from
Lagrange's equations with the flap prescribed). The drive's torque is then

    tau = I_w Phi'' - S_1 cos(Phi) dw/dt + sum_k y_k F_k      (I_w = m_wing l^2 / 3)

``F_k`` the force on strip ``k`` along its normal, down; its power
``tau dPhi/dt``. A prescribed motion cannot be limited and stay prescribed, so
the drive's torque limit ``tau_max`` is checked (by the trim and the command
line), not enforced.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..bondgraph import BondGraph
from ..errors import InputError
from ..models import ParameterSet, balanced_sum
from ._airframe import SIDES
from ._body import Q, U

__all__ = [
    "FLAP_PARAMETERS",
    "FlapKinematics",
    "add_flap_drive",
    "parse_flap",
    "Schedule",
    "parse_schedule",
    "drive_start",
    "check_gating",
    "GATING",
    "add_flapping",
    "strip_flap_motion",
    "add_wing_inertia",
    "add_flap_outputs",
]

#: The drive's parameters (the parameter table's ``[flapping]``).
FLAP_PARAMETERS = (
    "flap_f",
    "flap_phi0",
    "flap_theta0",
    "flap_psi",
    "flap_ramp",
    "tau_max",
    "k_latch",
    "c_latch",
    "f_mount",
    "zeta_mount",
)
#: How the GMS is gated: latched while flapping, always free, always latched.
GATING = ("gated", "always", "never")


@dataclass(frozen=True)
class FlapKinematics:
    """Expressions of the prescribed motion: the flap angle ``phi`` [rad] and its
    rate and acceleration, and the twist at the tip and its rate and acceleration."""

    phi: str
    phi_dot: str
    phi_ddot: str
    twist: str
    twist_dot: str
    twist_ddot: str


def add_flap_drive(bg: BondGraph) -> FlapKinematics:
    """Add the phase and envelope states and return the kinematics (see the module).

    The graph must declare :data:`FLAP_PARAMETERS` and ``phi_glide``.
    """
    bg.input("flap.env_acc")
    for name, rate, what in (
        ("flap.phase", "2*pi*flap_f", "phase of the wing beat, 2 pi f t [rad]"),
        ("flap.A", "flap.A_rate.q", "envelope of the beat (0 glide, 1 flapping) [1]"),
        ("flap.A_rate", "flap.env_acc", "rate of the envelope [1/s]"),
    ):
        bg.add(name, "C", law="0*q", description=what)
        bg.add(f"{name}_J", "0", description=f"{what}: its rate")
        bg.add(f"{name}_S", "MSf", expr=rate, description=f"rate of {name}")
        bg.connect(f"{name}_S", f"{name}_J")
        bg.connect(f"{name}_J", name)
    w = "(2*pi*flap_f)"
    A, Ad, Add = "flap.A.q", "flap.A_rate.q", "flap.env_acc"  # noqa: N806
    out = {}
    for key, amp, ph in (("phi", "flap_phi0", "flap.phase.q"), ("twist", "flap_theta0", None)):
        arg = ph or "(flap.phase.q + flap_psi)"
        s, c = f"sin({arg})", f"cos({arg})"
        out[key] = f"{amp}*{A}*{s}"
        out[f"{key}_dot"] = f"{amp}*({Ad}*{s} + {A}*{w}*{c})"
        out[f"{key}_ddot"] = f"{amp}*({Add}*{s} + 2*{Ad}*{w}*{c} - {A}*{w}**2*{s})"
    out["phi"] = f"(phi_glide + {out['phi']})"
    return FlapKinematics(**out)


_ANGLE = {"": 1.0, "rad": 1.0, "deg": math.pi / 180.0}
#: key -> (parameter, the units it takes: factor to SI)
_FLAP_KEYS = {
    "f": ("flap_f", {"": 1.0, "hz": 1.0}),
    "phi0": ("flap_phi0", _ANGLE),
    "theta0": ("flap_theta0", _ANGLE),
    "psi": ("flap_psi", _ANGLE),
    "ramp": ("flap_ramp", {"": 1.0, "s": 1.0}),
}


def parse_flap(spec: str) -> dict[str, float]:
    """``"f=2,phi0=25deg,theta0=8deg,psi=90deg"`` as parameter values (SI).

    Angles take ``deg`` or ``rad``; numbers without a unit are SI (rad, Hz, s).
    """
    out: dict[str, float] = {}
    for item in filter(None, (p.strip() for p in spec.split(","))):
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or key not in _FLAP_KEYS:
            raise InputError(
                f"--flap: expected KEY=VALUE with KEY one of {', '.join(_FLAP_KEYS)}, "
                f"found '{item}'"
            )
        name, units = _FLAP_KEYS[key]
        m = re.fullmatch(r"\s*([-+0-9.eE]+)\s*([a-zA-Z]*)\s*", raw)
        unit = m.group(2).lower() if m else ""
        if not m or unit not in units:
            shown = " or ".join(u if u != "hz" else "Hz" for u in units if u)
            raise InputError(
                f"--flap: {key} must be a number, optionally in {shown}, found '{raw}'"
            )
        try:
            value = float(m.group(1)) * units[unit]
        except ValueError:
            raise InputError(f"--flap: {key} must be a number, found '{raw}'") from None
        if not math.isfinite(value):
            raise InputError(f"--flap: {key} must be finite, found '{raw}'")
        out[name] = value
    if not out:
        raise InputError(
            "--flap: expected KEY=VALUE,... (f, phi0, theta0, psi, ramp), found nothing"
        )
    return out


@dataclass(frozen=True)
class Schedule:
    """A flap-glide schedule: phases ``("flap" | "glide", seconds)`` in order.

    Each flap phase starts and ends with a ramp of the envelope over ``ramp``
    seconds (inside the phase). ``gating``: the GMS latched while the wings
    flap (``"gated"``, from the start of the ramp up to the end of the ramp
    down), free always (``"always"``) or latched always (``"never"``).
    """

    phases: tuple[tuple[str, float], ...]
    ramp: float
    gating: str = "gated"

    def __post_init__(self) -> None:
        check_gating(self.gating)
        if not (math.isfinite(self.ramp) and self.ramp > 0):
            raise InputError(f"the ramp time must be > 0 s, found {self.ramp!r}")
        for kind, dur in self.phases:
            if kind == "flap" and dur < 2 * self.ramp:
                raise InputError(
                    f"--schedule: a flap phase of {dur:g} s is shorter than its two ramps "
                    f"(2 x flap_ramp = {2 * self.ramp:g} s)"
                )

    @property
    def duration(self) -> float:
        """Total time [s]."""
        return float(sum(d for _, d in self.phases))

    def edges(self) -> list[tuple[str, float, float]]:
        """``(kind, start, end)`` of each phase [s]."""
        out, t = [], 0.0
        for kind, d in self.phases:
            out.append((kind, t, t + d))
            t += d
        return out

    def envelope_acceleration(self):
        """The input ``flap.env_acc`` [1/s^2]: +-4/ramp^2 over each half ramp."""
        from ..signals import Piecewise

        a, r = 4.0 / self.ramp**2, self.ramp
        times, values = [0.0], [0.0]
        for kind, t0, t1 in self.edges():
            if kind != "flap":
                continue
            # the ramp up from the phase's start, the ramp down ending at its end (each
            # from its own end, and never before the last switch: rounding cannot
            # reorder a phase exactly two ramps long)
            for tt, v in (
                (t0, a),
                (t0 + r / 2, -a),
                (t0 + r, 0.0),
                (t1 - r, -a),
                (t1 - r / 2, a),
                (t1, 0.0),
            ):
                times.append(max(tt, times[-1]))
                values.append(v)
        return Piecewise(tuple(times), tuple(values))

    def latch(self):
        """The input ``gms.latch`` [1]: 1 where the feathers are held shut."""
        from ..signals import Piecewise

        if self.gating != "gated":
            v = 1.0 if self.gating == "never" else 0.0
            return Piecewise((0.0,), (v,))
        times, values = [0.0], [0.0]
        for kind, t0, _ in self.edges():
            times.append(t0)
            values.append(1.0 if kind == "flap" else 0.0)
        # after the schedule the wings rest: the feathers are free
        return Piecewise((*times, self.duration), (*values, 0.0))

    def flapping(self, t: np.ndarray) -> np.ndarray:
        """True where a flap phase is on, at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape, dtype=bool)
        for kind, t0, t1 in self.edges():
            if kind == "flap":
                out |= (t >= t0) & (t < t1)
        return out


def check_gating(gating: object) -> str:
    """``gating`` if it is one of :data:`GATING`, else an InputError naming them."""
    if gating not in GATING:
        raise InputError(f"gating must be one of {', '.join(GATING)}, found {gating!r}")
    return gating  # type: ignore[return-value]


def parse_schedule(spec: str, *, ramp: float, gating: str = "gated") -> Schedule:
    """``"flap:3,glide:2"``, or a repeated group ``"flap:3,glide:2*5"`` (seconds)."""
    text = spec.strip()
    repeat = 1
    if "*" in text:
        text, _, times = text.rpartition("*")
        try:
            repeat = int(times)
        except ValueError:
            raise InputError(
                f"--schedule: the repeat count after '*' must be a whole number, found '{times}'"
            ) from None
        if repeat < 1 or repeat > 10_000:
            raise InputError(f"--schedule: the repeat count must be 1 to 10000, found {repeat}")
    phases = []
    for item in filter(None, (p.strip() for p in text.split(","))):
        kind, sep, raw = item.partition(":")
        try:
            dur = float(raw)
        except ValueError:
            dur = float("nan")
        if not sep or kind not in ("flap", "glide") or not (math.isfinite(dur) and dur > 0):
            raise InputError(
                f"--schedule: expected flap:SECONDS or glide:SECONDS (> 0), found '{item}'"
            )
        phases.append((kind, dur))
    if not phases:
        raise InputError("--schedule: no phases given (expected e.g. flap:3,glide:2)")
    sch = Schedule(tuple(phases) * repeat, ramp, gating)
    sch.envelope_acceleration()  # its inputs build: nothing fails after the model is built
    sch.latch()
    return sch


def drive_start(
    params, schedule: str | None = None, gating: str = "gated"
) -> tuple[dict[str, float], dict[str, object], str]:
    """How a flapping flight starts: ``(states, inputs, words)``.

    With a ``schedule`` the beat starts from the glide (envelope 0) and follows
    it; without one the wings beat at full amplitude from ``t = 0``, the GMS
    latched unless ``gating`` is ``"always"``. ``params``: the model's
    parameters (values or :class:`~gustwing.bondgraph.Parameter`), for the
    ramp time and the frequency. ``inputs`` holds ``flap.env_acc`` and
    ``gms.latch`` (a model without feathers ignores the latter).
    """
    p = {k: getattr(v, "value", v) for k, v in params.items()}
    if schedule:
        sch = parse_schedule(schedule, ramp=p["flap_ramp"], gating=gating)
        states = {"flap.A.q": 0.0}
        inputs = {"flap.env_acc": sch.envelope_acceleration(), "gms.latch": sch.latch()}
        words = f", then {len(sch.phases)} phases of flap and glide over {sch.duration:g} s"
    else:
        check_gating(gating)
        states = {"flap.A.q": 1.0}
        inputs = {"flap.env_acc": 0.0, "gms.latch": 0.0 if gating == "always" else 1.0}
        words = f", the wings beating at {p['flap_f']:g} Hz from t = 0"
    return states, inputs, words + f" (GMS {gating})"


def add_flapping(bg: BondGraph, ps: ParameterSet) -> FlapKinematics:
    """The drive's states, and the wing's rigid inertia about its hinge."""
    m, l = ps["m_wing"], ps["semi_span"]  # noqa: E741
    for name, value, unit, text in (
        ("S1_wing", m * l / 2, "kg m", "first mass moment of one wing about its hinge, m l/2"),
        ("I_wing", m * l * l / 3, "kg m^2", "inertia of one wing about its hinge, m l^2/3"),
    ):
        bg.parameter(name, value, unit=unit, source="derived", description=text)
    return add_flap_drive(bg)


def strip_flap_motion(kin: FlapKinematics, r: float) -> dict[str, str]:
    """The drive's share of a strip's motion at span fraction ``r = y/l``."""
    y = f"{r!r}*semi_span"
    return {
        "pitch": f"{r!r}*{kin.twist}",
        "pitch_rate": f"{r!r}*{kin.twist_dot}",
        "pitch_accel": f"{r!r}*{kin.twist_ddot}",
        # the mid-chord's acceleration, down: the flap's -y phi'' and the twist's c/4 theta''
        "accel": f"(-{y}*{kin.phi_ddot} + chord/4*{r!r}*{kin.twist_ddot})",
    }


def add_wing_inertia(  # noqa: N803
    bg: BondGraph, P: str, kin: FlapKinematics, strips, *, held: bool, theta: str
) -> str:
    """The prescribed wing's inertial force on the body; returns the drive's torque.

    From Lagrange's equations with the flap prescribed: the body's heave sees
    ``S_1 d/dt(cos(phi) phi')``; the drive needs ``I_w phi'' - S_1 cos(phi) dw/dt``
    for the wing's rigid inertia, plus the strips' forces times their arms (the
    efforts of their flap sources)."""
    a_p = f"(cos({kin.phi})*{kin.phi_ddot} - sin({kin.phi})*({kin.phi_dot})**2)"
    bg.add(
        f"{P}.flap_inertia",
        "MSe",
        expr=f"S1_wing*{a_p}",
        description="the flapping wing's inertial force on the body's heave (down)",
    )
    bg.connect(f"{P}.flap_inertia", "body.w")
    if not held:
        # the rotating frame's -q p_z of the flapping wing's momentum (p_z = -S_1
        # cos(phi) phi', down) on the surge; its q u share is in the drive's torque
        bg.add(
            f"{P}.flap_frame",
            "MSe",
            expr=f"{Q}*S1_wing*cos({kin.phi})*{kin.phi_dot}",
            description="rotating-frame force of the flapping wing's momentum on the surge",
        )
        bg.connect(f"{P}.flap_frame", "body.u")
    arms = balanced_sum([f"{float(y)!r}*{P}.s{k}_flap.e" for k, y in enumerate(strips, 1)])
    # the body's absolute heave acceleration at the hinge, dw/dt - q u (held: 0): the
    # dw/dt the flap's inertial force acts on and the q u of the surge's flap_frame, so
    # that the drive's power and the graph's energy balance (the q' and q^2 terms of a
    # hinge on the CG's axis vanish); and the wing's own weight about the hinge, which
    # the model applies at the CG: a moment the root carries, whose power averages to
    # zero over a cycle
    body = "" if held else f" - S1_wing*cos({kin.phi})*(body.Mw.e/m_heave - {Q}*{U})"
    weight = f" + S1_wing*g*cos({theta})*cos({kin.phi})"
    return f"(I_wing*{kin.phi_ddot}{body}{weight} - ({arms}))"


def add_flap_outputs(bg: BondGraph, kin: FlapKinematics, roots: list[str]) -> None:
    bg.output("phi", kin.phi)
    bg.output("twist_tip", kin.twist)
    bg.output("flap_envelope", "flap.A.q")
    for side, root in zip(SIDES, roots, strict=True):
        bg.output(f"tau_drive_{side}", root)
    bg.output("P_drive", f"({roots[0]} + {roots[1]})*{kin.phi_dot}")
