"""The UAV's modes at its trim: eigenvalues grouped and named.

Each eigenvalue is named by where its participation factors lie
(``|v_ki w_ik|`` with right and left eigenvectors ``v``, ``w``: a scale-free
share of each state in the mode). Body modes take the classical names: of the
oscillatory pairs carried by the rigid body, the slowest is the phugoid and the
next, carried by heave and pitch, the short period. Wing modes are named by
the wing mode (hinge, bend1, ...) and whether the two wings move together
(symmetric) or against each other (antisymmetric, decoupled from the body in
symmetric flight). Repeated eigenvalues (32 identical feathers) are listed once
with their multiplicity.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis._roots import GROUP_RTOL  # one rule for repeated roots: the pole tables'

__all__ = ["Mode", "Modes", "modes"]

_BODY = {"body.Mu.p": "surge", "body.Mw.p": "heave", "body.Jq.p": "pitch", "body.theta.q": "pitch"}
_POSITION = ("body.x.q", "body.z.q")


@dataclass(frozen=True)
class Mode:
    """One mode (a complex pair listed once, with its positive imaginary part).

    Attributes
    ----------
    name : str
    eigenvalue : complex
        [1/s].
    omega_n : float
        Natural frequency |lambda| [rad/s].
    zeta : float
        Damping ratio -Re(lambda)/|lambda| (1 for a real stable pole, -1 unstable).
    period : float or None
        2 pi / Im(lambda) [s] for an oscillatory mode, else None.
    time_constant : float or None
        -1/Re(lambda) [s] (None for a zero eigenvalue).
    multiplicity : int
        How many times it repeats (identical feathers).
    group : str
        ``"body"``, ``"wing"``, ``"feather"``, ``"aero"`` or ``"position"``.
    """

    name: str
    eigenvalue: complex
    omega_n: float
    zeta: float
    period: float | None
    time_constant: float | None
    multiplicity: int
    group: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the eigenvalue as ``[re, im]``."""
        return {
            "name": self.name,
            "eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag],
            "omega_n": self.omega_n,
            "zeta": self.zeta,
            "period": self.period,
            "time_constant": self.time_constant,
            "multiplicity": self.multiplicity,
            "group": self.group,
        }


@dataclass(frozen=True)
class Modes:
    """The named modes of a trimmed UAV, slowest first within each group."""

    modes: tuple[Mode, ...]
    n_states: int

    def __getitem__(self, name: str) -> Mode:
        for m in self.modes:
            if m.name == name:
                return m
        raise KeyError(f"no mode named {name!r}; the modes are: {', '.join(self.names)}")

    @property
    def names(self) -> tuple[str, ...]:
        """The mode names, in order."""
        return tuple(m.name for m in self.modes)

    def to_json(self) -> str:
        """``{"modes": [...], "n_states": N}``."""
        return json.dumps({"modes": [m.to_dict() for m in self.modes], "n_states": self.n_states})

    def to_text(self) -> str:
        """One line per mode: name, eigenvalue, frequency, damping, period."""
        lines = [*self.headline()]
        lines += [
            f"{'mode':<34} {'eigenvalue [1/s]':>26} {'omega_n':>10} {'zeta':>8} {'period':>9}  x",
        ]
        for m in self.modes:
            ev = m.eigenvalue
            e = f"{ev.real:.5g}" + (f" ± {abs(ev.imag):.5g}j" if ev.imag else "")
            per = f"{m.period:.4g} s" if m.period else "-"
            lines.append(
                f"{m.name:<34} {e:>26} {m.omega_n:>10.4g} {m.zeta:>8.4f} {per:>9}  {m.multiplicity}"
            )
        lines.append(f"({self.n_states} states; omega_n in rad/s)")
        return "\n".join(lines)

    def headline(self) -> list[str]:
        """The slowest mode, the least damped pair, any on or right of the axis (the
        pole tables' headline, of every eigenvalue)."""
        from ..analysis._roots import root_table

        every = [m.eigenvalue for m in self.modes for _ in range(m.multiplicity)]
        return root_table(every).headline()


def _group(state: str) -> str:
    if state in _BODY:
        return "body"
    if state in _POSITION:
        return "position"
    if ".feather" in state:
        return "feather"
    if state.startswith("wing_") and (".K_" in state or ".M_" in state):
        return "wing"
    return "aero"


def modes(model, trim=None, *, rtol: float = GROUP_RTOL) -> Modes:
    """Eigenvalues of ``model`` linearised at ``trim`` (default: its trim), named.

    Parameters
    ----------
    model : Model
        A built ``uav``.
    trim : Trim, optional
        From :func:`gustwing.flight.trim` (computed if not given).
    rtol : float
        Eigenvalues closer than this (relative) are one mode repeated.
    """
    from scipy.linalg import eig

    from ..analysis._roots import snap_real
    from ._trim import trim as find_trim

    tr = trim or find_trim(model)
    ss = model.linearize(dict(tr.state), dict(tr.inputs))
    lam, wl, vr = eig(ss.A, left=True, right=True)
    states = ss.states
    groups = np.array([_group(s) for s in states])
    part = np.abs(vr * wl.conj())  # participation factors, columns per eigenvalue
    part /= np.maximum(part.sum(axis=0, keepdims=True), 1e-300)
    idx = {s: i for i, s in enumerate(states)}
    entries = []
    # rounding leaves a real pole of a large model with an imaginary part of 1e-12:
    # the grouping of gustwing.analysis's pole tables
    lam = snap_real(lam)
    for k, ev in enumerate(lam):
        if ev.imag < 0:
            continue  # listed with its conjugate
        share = {g: float(part[groups == g, k].sum()) for g in set(groups)}
        g = max(share, key=share.get)
        entries.append((k, complex(ev), g, share))
    named: list[tuple[str, complex, str, int]] = []
    body = [e for e in entries if e[2] == "body"]
    osc = sorted((e for e in body if e[1].imag > 0), key=lambda e: abs(e[1]))
    names_for = {}
    if osc:
        names_for[osc[0][0]] = "phugoid"
        rest = sorted(
            osc[1:], key=lambda e: -(_body_share(part, idx, e[0], ("body.Mw.p", "body.Jq.p")))
        )
        if rest:
            names_for[rest[0][0]] = "short period"
    for k, ev, g, _share in entries:
        if k in names_for:
            name = names_for[k]
        elif g == "body":
            dom = max(_BODY, key=lambda s: part[idx[s], k] if s in idx else -1.0)
            name = f"{_BODY[dom]} {'oscillation' if ev.imag else 'subsidence'}"
        elif g == "wing":
            name = _wing_name(vr[:, k], part[:, k], states, idx)
        elif g == "feather":
            name = "feather"
        elif g == "position":
            name = "position (neutral)"
        else:
            name = "aerodynamic lag"
        named.append((name, ev, g, k))
    # repeated eigenvalues (identical feathers, the two wings' strips): one entry
    out: list[list[Any]] = []
    for name, ev, g, _k in sorted(named, key=lambda e: (e[0], e[1].real, e[1].imag)):
        for o in out:
            if o[0] == name and abs(o[1] - ev) <= rtol * max(abs(ev), abs(o[1]), 1e-9):
                o[2] += 1
                break
        else:
            out.append([name, ev, 1, g])
    order = {"body": 0, "wing": 1, "feather": 2, "aero": 3, "position": 4}
    out.sort(key=lambda o: (order[o[3]], abs(o[1])))
    result = []
    counts: dict[str, int] = {}
    for name, *_ in out:
        counts[name] = counts.get(name, 0) + 1
    seen: dict[str, int] = {}
    for name, ev, mult, g in out:
        if counts[name] > 1:
            seen[name] = seen.get(name, 0) + 1
            label = f"{name} {seen[name]}"
        else:
            label = name
        wn = abs(ev)
        zeta = -ev.real / wn if wn > 0 else 0.0
        result.append(
            Mode(
                label,
                ev,
                float(wn),
                float(zeta),
                2 * math.pi / ev.imag if ev.imag > 0 else None,
                -1.0 / ev.real if ev.real != 0 else None,
                mult,
                g,
            )
        )
    return Modes(tuple(result), len(states))


def _body_share(part, idx, k, names) -> float:
    return float(sum(part[idx[s], k] for s in names if s in idx))


def _wing_name(v, p, states, idx) -> str:
    """``wing bend1 symmetric``: the wing mode with the largest share, and how the
    two wings move in it."""
    best, share = None, -1.0
    for s, i in idx.items():
        if s.startswith("wing_left.K_") and p[i] + p[idx[s.replace("left", "right")]] > share:
            best, share = s, p[i] + p[idx[s.replace("left", "right")]]
    if best is None:
        return "wing"
    mode = best.rsplit(".", 1)[0].rpartition("K_")[2]
    left, right = v[idx[best]], v[idx[best.replace("left", "right")]]
    sym = "symmetric" if abs(left - right) < abs(left + right) else "antisymmetric"
    return f"wing {mode} {sym}"
