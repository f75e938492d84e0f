"""A designed controller closed around a gustwing model, with its actuators' limits.

:func:`controlled` joins a model (nonlinear or linear, a bond graph or a
state space) and a controller from :func:`~gustwing.control.design_record`
(or ``gustwing design``'s ``design.json``) into one system that
:func:`gustwing.simulate.simulate` runs like any model: its states are the
model's and the controller's, its inputs the model's less the ones the
controller drives, its outputs the model's and, per control channel, the
command and the applied (limited) value.

The design is linear about an operating point (the uav's trim), so the
controller reads ``y - y0`` and adds its output to ``u0``::

    y_c   = mean of each measurement's outputs - y0          controller input
    c     = Ck xk + Dk y_c                                   command (deviation)
    u     = clip(u0 + c, lo, hi)                             applied, per channel
    dxk/dt = Ak xk + Bk y_c + L (u - u0 - c)                 anti-windup

The limits are the actuator's: a voice coil's current ``i_max`` and its force
``F_max = Bl i`` give one current limit ``min(i_max, F_max / Bl)`` on the
command (the amplifier's current reference; :func:`actuator_limits`). The
anti-windup term is Åström and Rundqwist's observer form: ``L`` makes
``Ak - L Ck`` stable (an LQR gain of the dual pair, unit weights), so that
while the actuator is held at its limit the controller's state follows what
the actuator does instead of integrating the unmet part; unsaturated, ``u - u0
- c = 0`` and the controller is the designed one exactly. A static law (no
states) needs none.

The flap's travel is not a control limit: the time each flap spends beyond
``theta_travel`` is reported (:func:`saturation_statistics`), the stop itself
is not modelled.

The measurement outputs must not depend on the controls directly (``D22 =
0``, true of the PZT voltages, the load factor and the rates of gustwing's
models): a limited control would otherwise make an algebraic loop.

For a bond-graph model the joined system has a compiled form too (the model's
CasADi Functions with the controller and the clip around them), so
``simulate`` runs it by CVODES at compiled speed.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..bondgraph import StateSpace
from ..errors import InputError, ModelError

__all__ = [
    "ActuatorLimits",
    "Controlled",
    "SaturationStats",
    "actuator_limits",
    "check_parameters",
    "controlled",
    "loop_part",
    "outputs_at",
    "load_design",
    "saturation_statistics",
    "statespace_from_dict",
]


@dataclass(frozen=True)
class ActuatorLimits:
    """A voice coil's and its flap's limits.

    Attributes
    ----------
    i_max : float
        Current [A].
    F_max : float
        Force [N].
    Bl : float
        Force constant [N/A].
    theta_travel : float
        Flap travel [rad] (reported, not enforced).
    """

    i_max: float
    F_max: float
    Bl: float
    theta_travel: float

    @property
    def current(self) -> float:
        """The current limit both give [A]: ``min(i_max, F_max / Bl)``."""
        return min(self.i_max, self.F_max / self.Bl)


def actuator_limits(params=None) -> ActuatorLimits:
    """The limits from a parameter set (``i_max``, ``F_max``, ``Bl``, ``theta_travel``)."""
    from ..models import default_parameters

    ps = params or default_parameters()
    vals = {n: float(ps[n]) for n in ("i_max", "F_max", "Bl", "theta_travel")}
    for n, v in vals.items():
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"{n}: expected a number > 0, found {v!r}")
    return ActuatorLimits(**vals)


def load_design(path: str | Path) -> dict:
    """A ``design.json`` (from ``gustwing design``), checked for what :func:`controlled`
    needs."""
    p = Path(path)
    try:
        rec = json.loads(p.read_text())
    except FileNotFoundError:
        raise InputError(f"{p}: no such controller file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{p}: not a design.json ({type(exc).__name__}: {exc})") from None
    if not isinstance(rec, dict):
        raise InputError(f"{p}: expected a JSON object (design.json), found {type(rec).__name__}")
    for key in ("controller", "model", "kind"):
        if key not in rec:
            raise InputError(f"{p}: key '{key}' missing: not a design.json of gustwing design")
    try:
        rec["controller_ss"] = statespace_from_dict(rec["controller"])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{p}: key 'controller': not a state space ({exc})") from None
    return rec


def statespace_from_dict(d: dict) -> StateSpace:
    """A :class:`StateSpace` from its ``to_dict()`` (``statespace --json``) form; the
    names give the shapes (an empty matrix's JSON ``[]`` has none)."""
    n, m, q = len(d["states"]), len(d["inputs"]), len(d["outputs"])
    mats = [
        np.asarray(d[key], dtype=float).reshape(shape)
        for key, shape in (("A", (n, n)), ("B", (n, m)), ("C", (q, n)), ("D", (q, m)))
    ]
    return StateSpace(
        *mats,
        tuple(d["states"]),
        tuple(d["inputs"]),
        tuple(d["outputs"]),
        name=str(d.get("name", "")),
    )


class _LTI:
    """A state space with the simulate protocol's ``rhs`` and ``output``."""

    def __init__(self, ss: StateSpace) -> None:
        self.ss, self.name = ss, ss.name
        self.states, self.inputs, self.outputs = ss.states, ss.inputs, ss.outputs

    def rhs(self, t, x, u):
        return self.ss.A @ x + self.ss.B @ u

    def output(self, t, x, u):
        return self.ss.C @ x + self.ss.D @ u


def outputs_at(model, state: dict, inputs: dict) -> dict[str, float]:
    """A model's outputs at an operating point (states and inputs by name; an input
    not named is 0): what a design's ``operating_point`` needs."""
    x = np.array([float(state[n]) for n in model.states])
    u = np.array([float(inputs.get(n, 0.0)) for n in model.inputs])
    y = np.asarray(model.output(0.0, x, u), dtype=float)
    return dict(zip(model.output_names, map(float, y), strict=True))


def check_parameters(design: dict, model, where: str) -> None:
    """Refuse a model whose parameters differ from those the design was set up with
    (its ``parameters``: the ``--set`` values of ``gustwing design``, such as the
    feathers' own loop opened, ``K_ctl = 0``). Other parameters may differ: a
    controller is tried on another plant on purpose (a robustness sweep);
    :func:`differing_parameters` names them."""
    for name in differing_parameters(design, model, "parameters"):
        value, have = design["parameters"][name], model.parameters[name].value
        raise InputError(
            f"{where}: designed with {name} = {value:g}; this model has {name} = "
            f"{float(have):g} (give --set {name}={value:g})"
        )


def differing_parameters(design: dict, model, key: str = "model_parameters") -> list[str]:
    """The model's parameters whose values differ, by more than 1e-12 relative, from
    the design's ``key``: those of the model it was made on (``model_parameters``)
    or its ``--set`` values (``parameters``)."""
    have = getattr(model, "parameters", {}) or {}
    return [
        name
        for name, value in (design.get(key) or {}).items()
        if name in have
        and not math.isclose(float(have[name].value), float(value), rel_tol=1e-12, abs_tol=1e-300)
    ]


#: What closing the loop needs of a design record (the rest, the plant and the
#: closed loop, are for whoever checks the design)
LOOP_KEYS = (
    "kind",
    "controller",
    "model",
    "operating_point",
    "D22",
    "parameters",
    "model_parameters",
)


def loop_part(design: dict) -> dict:
    """The keys of ``design`` that :func:`controlled` reads (:data:`LOOP_KEYS`)."""
    return {k: design[k] for k in LOOP_KEYS if k in design}


def _anti_windup(k: StateSpace) -> np.ndarray:
    """``L`` with ``Ak - L Ck`` stable: the LQR gain of ``(Ak^T, Ck^T)``, unit weights."""
    import control

    n, m = k.A.shape[0], k.C.shape[0]
    if n == 0:
        return np.zeros((0, m))
    try:
        g, _, _ = control.lqr(k.A.T, k.C.T, np.eye(n), np.eye(m))
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        raise ModelError(f"anti-windup: no stabilising gain for the controller ({exc})") from None
    return np.asarray(g).T


@dataclass(frozen=True, eq=False)
class Controlled:
    """A model with a controller closed around it (see the module); built by
    :func:`controlled`. The protocol of :func:`gustwing.simulate.simulate`."""

    model: Any
    controller: StateSpace
    name: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    channels: tuple[str, ...]
    limits: np.ndarray = field(repr=False)  # (n_c, 2): lo, hi of the applied value
    u0: np.ndarray = field(repr=False)
    y0: np.ndarray = field(repr=False)
    S: np.ndarray = field(repr=False)  # model inputs from the applied controls
    My: np.ndarray = field(repr=False)  # measurements from the model outputs
    ext: np.ndarray = field(repr=False)  # model input index of each external input
    L: np.ndarray = field(repr=False)
    is_linear: bool = False
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def n_model(self) -> int:
        return len(self.model.states)

    def _parts(self, t, x, u):
        nm = self.n_model
        xm, xk = x[:nm], x[nm:]
        full = np.zeros(len(self.model.inputs))
        full[self.ext] = u
        y = np.asarray(self.model.output(t, xm, full), dtype=float)
        yc = self.My @ y - self.y0
        c = self.controller.C @ xk + self.controller.D @ yc
        applied = np.clip(self.u0 + c, self.limits[:, 0], self.limits[:, 1])
        full = full + self.S @ applied
        return xm, xk, full, yc, c, applied

    def rhs(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        xm, xk, full, yc, c, applied = self._parts(t, x, u)
        k = self.controller
        dk = k.A @ xk + k.B @ yc + self.L @ (applied - self.u0 - c)
        return np.concatenate([np.asarray(self.model.rhs(t, xm, full), dtype=float), dk])

    def output(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        xm, _, full, _, c, applied = self._parts(t, x, u)
        y = np.asarray(self.model.output(t, xm, full), dtype=float)
        return np.concatenate([y, self.u0 + c, applied])

    @property
    def fixed_inputs(self) -> dict:
        return dict(getattr(self.model, "fixed_inputs", {}) or {})

    @property
    def output_names(self) -> tuple[str, ...]:
        return self.outputs

    @property
    def parameters(self):
        """The model's parameters (where it has them: a bond graph)."""
        return getattr(self.model, "parameters", {})


@dataclass(frozen=True, eq=False)
class _CompiledControlled(Controlled):
    """A :class:`Controlled` bond-graph model: it has a compiled form, which
    ``simulate`` runs by CVODES."""

    def compiled(self):
        """The joined system's CasADi Functions around the model's."""
        got = self._cache.get("compiled")
        if got is None:
            got = _compile(self)
            self._cache["compiled"] = got
        return got


def controlled(
    model, design: dict, *, limits: ActuatorLimits | None = None, anti_windup: bool = True
) -> Controlled:
    """``model`` with the controller of ``design`` (a :func:`load_design` record or
    :func:`~gustwing.control.design_record`) closed around it, each channel that
    commands coil currents (``*.i_cmd`` inputs) limited to ``±limits.current``
    (None: unlimited; other channels are not limited), with the anti-windup term
    unless ``anti_windup=False`` (for comparison).

    Raises
    ------
    InputError
        A control or measurement of the design is not one of the model's, or a
        measurement depends on a control directly.
    """
    k = design.get("controller_ss") or statespace_from_dict(design["controller"])
    spec = design["model"]
    if isinstance(model, StateSpace):
        model = _LTI(model)
    name = str(getattr(model, "name", "model"))
    ins, outs = tuple(model.inputs), tuple(getattr(model, "output_names", model.outputs))
    cmap, ymap = spec["controls"], spec["measurements"]
    channels = tuple(k.outputs)
    if tuple(cmap) != channels or tuple(ymap) != tuple(k.inputs):
        raise InputError(
            f"{name}: the design's controller reads {list(k.inputs)} and drives "
            f"{list(channels)}, its connections name {list(ymap)} and {list(cmap)}"
        )
    S = np.zeros((len(ins), len(channels)))  # noqa: N806
    for j, c in enumerate(channels):
        for n in cmap[c]:
            if n not in ins:
                raise InputError(f"{name}: the controller drives '{n}', not an input of the model")
            S[ins.index(n), j] = 1.0
    My = np.zeros((len(k.inputs), len(outs)))  # noqa: N806
    for i, y in enumerate(k.inputs):
        for n in ymap[y]:
            if n not in outs:
                raise InputError(f"{name}: the controller reads '{n}', not an output of the model")
            My[i, outs.index(n)] = 1.0 / len(ymap[y])
    op = design.get("operating_point") or {}
    u0 = np.array([float(op.get("controls", {}).get(c, 0.0)) for c in channels])
    y0 = np.array([float(op.get("measurements", {}).get(y, 0.0)) for y in k.inputs])
    d22 = np.asarray(design.get("D22", [[0.0]]), dtype=float)
    if np.any(d22):
        raise InputError(
            f"{name}: a measurement depends on a control directly (D22 != 0): a limited "
            "control would make an algebraic loop"
        )
    # the coil's limit on the channels that command coil currents (i_cmd inputs); any
    # other channel has no actuator limit here
    lim = math.inf if limits is None else limits.current
    bounds = np.array(
        [
            [-lim, lim] if all(n.endswith("i_cmd") for n in cmap[c]) else [-math.inf, math.inf]
            for c in channels
        ]
    ).reshape(len(channels), 2)
    driven = set(np.flatnonzero(S.any(axis=1)).tolist())
    ext = np.array([i for i in range(len(ins)) if i not in driven], dtype=int)
    cls = _CompiledControlled if callable(getattr(model, "compiled", None)) else Controlled
    return cls(
        model,
        k,
        f"{name} + {design.get('kind', 'designed')} controller",
        tuple(model.states) + tuple(f"controller.{s}" for s in k.states),
        tuple(ins[i] for i in ext),
        outs
        + tuple(f"controller.{c}.command" for c in channels)
        + tuple(f"controller.{c}.applied" for c in channels),
        channels,
        bounds,
        u0,
        y0,
        S,
        My,
        ext,
        _anti_windup(k) if anti_windup else np.zeros((k.A.shape[0], len(channels))),
    )


def _compile(cl: Controlled):
    """A stand-in for a CompiledModel: the Functions ``ode`` and ``output`` of the
    joined system as CasADi MX graphs around the model's SX Functions, and its
    run-time vector (the model's). What :func:`~gustwing.simulate._compiled.simulate_cvodes`
    reads: ``functions.key``, ``.sizes``, ``.ode``, ``.output`` and ``r``."""
    import casadi as ca

    cm = cl.model.compiled()
    fns = cm.functions
    nx, nu, ny = fns.sizes[:3]
    nr = fns.sizes[8]
    k = cl.controller
    nk, ne = k.A.shape[0], cl.ext.size
    t = ca.MX.sym("t")
    x = ca.MX.sym("x", nx + nk)
    u = ca.MX.sym("u", ne)
    r = ca.MX.sym("r", nr)
    xm, xk = x[:nx], x[nx:]
    place = np.zeros((nu, ne))
    place[cl.ext, np.arange(ne)] = 1.0
    full0 = ca.mtimes(ca.DM(place), u)
    y = fns.output(t, xm, full0, r)
    yc = ca.mtimes(ca.DM(cl.My), y) - ca.DM(cl.y0)
    c = ca.mtimes(ca.DM(k.C), xk) + ca.mtimes(ca.DM(k.D), yc)
    applied = ca.fmin(ca.fmax(ca.DM(cl.u0) + c, ca.DM(cl.limits[:, 0])), ca.DM(cl.limits[:, 1]))
    full = full0 + ca.mtimes(ca.DM(cl.S), applied)
    dk = (
        ca.mtimes(ca.DM(k.A), xk)
        + ca.mtimes(ca.DM(k.B), yc)
        + ca.mtimes(ca.DM(cl.L), applied - ca.DM(cl.u0) - c)
    )
    ode = ca.Function("ode", [t, x, u, r], [ca.vertcat(fns.ode(t, xm, full, r), dk)])
    y_full = fns.output(t, xm, full, r)
    out = ca.Function("output", [t, x, u, r], [ca.vertcat(y_full, ca.DM(cl.u0) + c, applied)])
    h = hashlib.sha256(fns.key.encode())
    for a in (k.A, k.B, k.C, k.D, cl.L, cl.S, cl.My, cl.u0, cl.y0, cl.limits):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    sizes = (nx + nk, ne, ny + 2 * len(cl.channels), *fns.sizes[3:])
    functions = _Functions(h.hexdigest(), sizes, ode, out)
    return _Compiled(cl.name, cl.states, cl.inputs, cl.outputs, functions, cm.r)


@dataclass(frozen=True)
class _Functions:
    key: str
    sizes: tuple[int, ...]
    ode: Any
    output: Any


@dataclass(frozen=True)
class _Compiled:
    name: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    functions: _Functions
    r: np.ndarray


@dataclass(frozen=True)
class SaturationStats:
    """How often and how long each actuator was at its limit, and each flap past its
    travel, in one simulation.

    Attributes
    ----------
    channels : tuple of str
    fraction : tuple of float
        Share of the run each channel's command exceeded its limit.
    longest : tuple of float
        Longest single spell at the limit [s].
    spells : tuple of int
        How many times each channel reached its limit.
    rms_applied : tuple of float
        RMS of each applied control about its operating value [A].
    travel_fraction : float
        Share of the run the flap deflected furthest was beyond ``theta_travel``
        (nan: no flap angles among the outputs).
    """

    channels: tuple[str, ...]
    fraction: tuple[float, ...]
    longest: tuple[float, ...]
    spells: tuple[int, ...]
    rms_applied: tuple[float, ...]
    travel_fraction: float

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def saturation_statistics(result, cl: Controlled, limits: ActuatorLimits) -> SaturationStats:
    """What the actuators did in ``result`` (a simulation of ``cl``)."""
    t = np.asarray(result.t)
    dt = np.diff(t, append=t[-1])
    frac, longest, spells, rms = [], [], [], []
    for j, c in enumerate(cl.channels):
        cmd = result[f"controller.{c}.command"]
        app = result[f"controller.{c}.applied"]
        at = np.abs(cmd - app) > 1e-12 * max(1.0, limits.current)
        frac.append(float(np.sum(dt[at]) / t[-1]) if t[-1] > 0 else 0.0)
        edges = np.diff(np.concatenate([[0], at.astype(int), [0]]))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        longest.append(
            float(
                max(
                    (t[min(e, t.size - 1)] - t[s] for s, e in zip(starts, ends, strict=True)),
                    default=0.0,
                )
            )
        )
        spells.append(int(starts.size))
        rms.append(float(np.sqrt(np.mean((app - cl.u0[j]) ** 2))))
    thetas = [n for n in result.outputs if n == "theta" or n.endswith(".theta")]
    if thetas:
        worst = np.max(np.abs(np.column_stack([result[n] for n in thetas])), axis=1)
        travel = float(np.sum(dt[worst > limits.theta_travel]) / t[-1])
    else:
        travel = float("nan")
    return SaturationStats(
        cl.channels, tuple(frac), tuple(longest), tuple(spells), tuple(rms), travel
    )
