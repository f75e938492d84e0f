"""Simulate a model driven by input signals: :func:`simulate`."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from itertools import pairwise
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from .._budget import check_allocation
from ..bondgraph._statespace import StateSpace
from ..errors import InputError, ModelError
from ..signals import Constant, Signal
from ._lti import simulate_lti
from ._result import SimulationResult
from ._signals import as_signal

__all__ = ["simulate"]

_ODE_METHODS = ("RK45", "DOP853", "Radau", "BDF", "LSODA")
_IMPLICIT = ("Radau", "BDF", "LSODA")
_METHODS = ("auto", "exact", *_ODE_METHODS, "cvodes", "etd")
_PROTOCOL = ("name", "states", "inputs", "outputs", "is_linear", "rhs", "output")
# a breakpoint this close to a grid time (relative to dt) is taken to be on it:
# t0 = 0.3 and the grid time 0.30000000000000004 mean the same instant
_SNAP = 1e-9


def _positive(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(f"simulate: {what} must be a finite number > 0, found {value!r}")
    out = float(value)
    if not (math.isfinite(out) and out > 0.0):
        raise InputError(f"simulate: {what} must be a finite number > 0, found {out!r}")
    return out


def _grid(t_end: Any, dt: Any, n_columns: int = 1, what: str = "simulate") -> np.ndarray:
    """The output times; refused if ``n_columns`` series on them exceed the memory budget."""
    t_end = _positive(t_end, "t_end (s)")
    dt = _positive(dt, "dt (s)")
    if dt > t_end:
        raise InputError(f"simulate: dt must be <= t_end ({t_end!r} s), found dt = {dt!r} s")
    steps = t_end / dt
    if not math.isfinite(steps):  # 1e308 / 1e-10: no int to round to
        raise InputError(
            f"simulate: t_end/dt = {t_end!r}/{dt!r} is too many steps to count; "
            "use a larger dt or a shorter t_end"
        )
    n = round(steps)
    if abs(n * dt - t_end) > 1e-9 * t_end:
        raise InputError(
            f"simulate: t_end must be a whole number of steps dt, found t_end/dt = "
            f"{t_end!r}/{dt!r} = {t_end / dt!r}"
        )
    check_allocation(what, n + 1, n_columns, hint="use a larger dt or a shorter t_end")
    # linspace ends exactly at t_end; its steps equal dt to rounding
    return np.linspace(0.0, t_end, n + 1)


def _method(method: Any) -> str:
    if isinstance(method, str):
        for m in _METHODS:
            if m.lower() == method.strip().lower():
                return m
    raise InputError(f"simulate: method must be one of {', '.join(_METHODS)}; found {method!r}")


def _describe(system: Any) -> tuple[str, tuple[str, ...], tuple[str, ...], tuple[str, ...], bool]:
    if isinstance(system, StateSpace):
        return system.name, system.states, system.inputs, system.outputs, True
    lacking = [a for a in _PROTOCOL if not hasattr(system, a)]
    if lacking:
        raise InputError(
            "simulate: system must be a StateSpace or a model with "
            f"{', '.join(_PROTOCOL)}; found {type(system).__name__} without {', '.join(lacking)}"
        )
    states, ins, outs = (
        tuple(str(n) for n in getattr(system, a)) for a in ("states", "inputs", "outputs")
    )
    return str(system.name), states, ins, outs, bool(system.is_linear)


def _input_signals(inputs: Any, names: tuple[str, ...], model: str) -> list[Signal]:
    if inputs is None:
        inputs = {}
    if not isinstance(inputs, Mapping):
        raise InputError(
            f"{model}: inputs must be a mapping of input name to signal, "
            f"found {type(inputs).__name__}"
        )
    valid = ", ".join(names) if names else "(none)"
    unknown = [str(k) for k in inputs if k not in names]
    if unknown:
        raise InputError(
            f"{model}: unknown input(s) {', '.join(unknown)}; the model's inputs are: {valid}"
        )
    # no silent zero default: a forgotten input is a mistake worth reporting
    missing = [n for n in names if n not in inputs]
    if missing:
        raise InputError(
            f"{model}: no signal given for input(s) {', '.join(missing)}; every input needs one "
            f"(a number, a Signal or a spec such as 'step:1'); the model's inputs are: {valid}"
        )
    return [as_signal(inputs[n], n) for n in names]


def _initial(x0: Any, states: tuple[str, ...], model: str) -> np.ndarray:
    n = len(states)
    if x0 is None:
        return np.zeros(n)
    valid = ", ".join(states) if states else "(none)"
    if isinstance(x0, Mapping):
        unknown = [str(k) for k in x0 if k not in states]
        if unknown:
            raise InputError(
                f"{model}: x0 names unknown state(s) {', '.join(unknown)}; the states are: {valid}"
            )
        out = np.zeros(n)
        for k, v in x0.items():
            out[states.index(k)] = _finite_x0(v, f"x0[{k!r}]", model)
        return out
    try:
        out = np.asarray(x0, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{model}: x0 must be a mapping or {n} numbers, found {x0!r}") from None
    if out.size != n:
        raise InputError(f"{model}: x0 must have {n} values (states {valid}), found {out.size}")
    if not np.all(np.isfinite(out)):
        raise InputError(f"{model}: x0 must be finite, found {out.tolist()!r}")
    return out


def _finite_x0(value: Any, what: str, model: str) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{model}: {what} must be a finite number, found {value!r}") from None
    if not math.isfinite(out):
        raise InputError(f"{model}: {what} must be a finite number, found {value!r}")
    return out


def _snap(times: Sequence[float], t: np.ndarray) -> np.ndarray:
    """Sorted unique ``times``, each one within ``_SNAP * dt`` of a grid time moved onto it."""
    b = np.unique(np.asarray(times, dtype=float))
    if b.size == 0:
        return b
    h = (t[-1] - t[0]) / (t.size - 1)
    k = np.clip(np.rint((b - t[0]) / h), 0, t.size - 1).astype(int)
    return np.unique(np.where(np.abs(b - t[k]) <= _SNAP * h, t[k], b))


def _values(sig: Signal, at: np.ndarray, name: str) -> np.ndarray:
    v = np.asarray(sig(at), dtype=float)
    if v.shape != at.shape or not np.all(np.isfinite(v)):
        raise InputError(
            f"input '{name}': signal {sig!r} must give one finite value per time, "
            f"found shape {v.shape} for {at.size} times"
            + ("" if v.shape != at.shape else " with NaN or inf")
        )
    return v


def _sample(sig: Signal, t: np.ndarray, name: str) -> np.ndarray:
    """``sig`` at the grid, taking the value from each time on at a switch."""
    if not sig.piecewise_constant:
        return _values(sig, t, name)
    # a piecewise-constant signal is sampled in the middle of the piece that
    # starts at each grid time: robust to rounding of switching times
    h = (t[-1] - t[0]) / (t.size - 1)
    bps = _snap(sig.breakpoints, t)
    nxt = np.append(t[1:], t[-1] + h)
    idx = np.searchsorted(bps, t, side="right")
    nb = bps[np.minimum(idx, bps.size - 1)] if bps.size else np.full(t.shape, np.inf)
    nb = np.where(idx < bps.size, nb, np.inf)
    return _values(sig, 0.5 * (t + np.minimum(nxt, nb)), name)


def _sample_all(sigs: list[Signal], names: tuple[str, ...], t: np.ndarray) -> np.ndarray:
    """All inputs at the grid, ``(n_t, n_inputs)``."""
    cols = [_sample(s, t, n) for s, n in zip(sigs, names, strict=True)]
    return np.column_stack(cols) if cols else np.zeros((t.size, 0))


def _piece_inputs(sigs: list[Signal], names: tuple[str, ...], a: float, b: float) -> np.ndarray:
    """Inputs at both ends of ``[a, b]``, a piece with no breakpoint inside."""
    ends, mid = np.array([a, b]), np.array([0.5 * (a + b)] * 2)
    cols = [
        _values(s, mid if s.piecewise_constant else ends, n)
        for s, n in zip(sigs, names, strict=True)
    ]
    return np.column_stack(cols) if cols else np.zeros((2, 0))


def _run_exact(
    ss: StateSpace, sigs: list[Signal], t: np.ndarray, x0: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    # piecewise-constant inputs are held (exact between switches), others
    # interpolated linearly (exact for ramps and time series); constants are
    # exact either way and follow the others so the label stays simple
    moving = {("zoh" if s.piecewise_constant else "foh") for s in sigs if s.kind != "constant"}
    const = "foh" if moving == {"foh"} else "zoh"
    holds = tuple(
        const if s.kind == "constant" else ("zoh" if s.piecewise_constant else "foh") for s in sigs
    )
    label = "exact-" + ("zoh+foh" if len(set(holds)) > 1 else (holds[0] if holds else "zoh"))
    u = _sample_all(sigs, ss.inputs, t)
    bps = _snap([b for s in sigs for b in s.breakpoints], t)
    # breakpoints strictly between grid times: those intervals are split there
    k = np.searchsorted(t, bps, side="right") - 1
    off = (bps > 0.0) & (bps < t[-1]) & (t[np.clip(k, 0, t.size - 1)] != bps)
    if not np.any(off):
        x, y = simulate_lti(ss, u, t, x0, holds)
        return x, y, u, label
    x = np.empty((t.size, ss.n_states))
    start, xs = 0, x0
    for kk in np.unique(k[off]):
        xc, _ = simulate_lti(ss, u[start : kk + 1], t[start : kk + 1], xs, holds)
        x[start : kk + 1] = xc
        xs = xc[-1]
        pts = [t[kk], *bps[off & (k == kk)], t[kk + 1]]
        for a, b in pairwise(pts):
            up = _piece_inputs(sigs, ss.inputs, a, b)
            xs = simulate_lti(ss, up, np.array([a, b]), xs, holds)[0][-1]
        start = kk + 1
    x[start:] = simulate_lti(ss, u[start:], t[start:], xs, holds)[0]
    return x, x @ ss.C.T + u @ ss.D.T, u, label


#: Evaluations of the state equations one simulation may make (at least; more for
#: long grids): a stiff model on an explicit method would otherwise never end.
_MAX_EVALS = 100_000


class _TooMuchWork(Exception):
    """Raised inside the solver's right-hand side when it has been called too often."""


def _run_ode(
    rhs: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
    sigs: list[Signal],
    names: tuple[str, ...],
    t: np.ndarray,
    x0: np.ndarray,
    method: str,
    rtol: float,
    atol: float,
    jac: np.ndarray | None,
    model: str,
) -> np.ndarray:
    from scipy.integrate import solve_ivp  # here: 1 s of imports the other paths never need

    n = x0.size
    x = np.empty((t.size, n))
    if n == 0:
        return x
    bps = _snap([b for s in sigs for b in s.breakpoints], t)
    edges = [0.0, *bps[(bps > 0.0) & (bps < t[-1])], float(t[-1])]
    # a callable, not the array: LSODA in SciPy 1.17 mis-handles a constant jac
    extra = {"jac": lambda _t, _x: jac} if jac is not None and method in _IMPLICIT else {}
    xs = x0
    work = [0, 0.0]  # evaluations of the state equations so far, and the time reached
    max_evals = max(_MAX_EVALS, 50 * t.size)
    for i, (a, b) in enumerate(pairwise(edges)):
        # integrate piece by piece between breakpoints: no solver step ever
        # straddles a jump, and a piecewise-constant input is one value per piece
        held = [
            float(_values(s, np.array([0.5 * (a + b)]), nm)[0]) if s.piecewise_constant else None
            for s, nm in zip(sigs, names, strict=True)
        ]

        def u_of(tt: float, held: list[float | None] = held) -> np.ndarray:
            vals = zip(held, sigs, strict=True)
            return np.array([v if v is not None else float(s(np.asarray(tt))) for v, s in vals])

        def f(tt: float, xx: np.ndarray, u_of: Callable = u_of) -> np.ndarray:
            work[0] += 1
            work[1] = tt
            if work[0] > max_evals:  # an explicit method on a stiff model: it would not end
                raise _TooMuchWork
            return rhs(tt, xx, u_of(tt))

        last = i == len(edges) - 2
        i0 = int(np.searchsorted(t, a, side="left"))
        i1 = t.size if last else int(np.searchsorted(t, b, side="left"))
        t_eval = t[i0:i1] if last else np.append(t[i0:i1], b)
        try:
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # checked below
                sol = solve_ivp(
                    f, (a, b), xs, method=method, t_eval=t_eval, rtol=rtol, atol=atol, **extra
                )
        except _TooMuchWork:
            hint = "" if method in _IMPLICIT else "use a stiff method (Radau, BDF, LSODA), or "
            raise ModelError(
                f"{model}: solver {method} gave up at t = {work[1]:.6g} s (of {t[-1]:g} s) "
                f"after {max_evals} evaluations of the state equations (its steps shrank to "
                f"nothing: the model is stiff, or its values overflow); {hint}check the "
                "model's values, inputs and x0"
            ) from None
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            # NaN or inf reached the solver's own linear algebra (Radau's LU, ...)
            raise ModelError(
                f"{model}: solver {method} failed at t = {work[1]:.6g} s (of {t[-1]:g} s): "
                f"the states overflowed ({type(exc).__name__}: {exc})"
            ) from None
        if not sol.success or sol.y.shape[1] != t_eval.size:
            raise ModelError(
                f"{model}: solver {method} failed on [{a:g}, {b:g}] s: {sol.message}; "
                "try a stiff method (Radau, BDF) or looser tolerances"
            )
        x[i0:i1] = sol.y[:, : i1 - i0].T
        xs = sol.y[:, -1]
    if not np.all(np.isfinite(x)):
        raise ModelError(f"{model}: the states became NaN or infinite during simulation")
    return x


def _simulate(
    system: Any,
    inputs: Mapping[str, Signal | float | str] | None,
    *,
    t_end: float,
    dt: float,
    x0: Mapping[str, float] | np.ndarray | Sequence[float] | None = None,
    method: str = "auto",
    rtol: float | None = None,
    atol: float | None = None,
) -> SimulationResult:
    """Simulate a model from ``t = 0`` to ``t_end`` on the grid ``0, dt, ..., t_end``.

    Parameters
    ----------
    system : StateSpace or model
        A :class:`~gustwing.bondgraph._statespace.StateSpace`, or an object with
        ``name``, ``states``, ``inputs``, ``outputs`` (tuples of str),
        ``is_linear`` (bool), ``statespace() -> StateSpace`` (used only if
        linear), ``rhs(t, x, u) -> dx/dt`` and ``output(t, x, u) -> y``.
    inputs : mapping of str to Signal, float or str
        A signal for every input of the model (see
        :func:`~gustwing.simulate.as_signal`), in SI units; None if it has none.
    t_end : float
        End time (s), > 0, a whole number of steps ``dt``.
    dt : float
        Output step (s), ``0 < dt <= t_end``.
    x0 : mapping of str to float, or array_like, optional
        Initial state: by name (states not named start at 0) or all values in
        the order of the model's states; zeros by default.
    method : str, default "auto"
        ``"exact"``: exact discretisation, for linear models; piecewise-constant
        inputs (constant, step, pulse) are held and the others interpolated
        linearly, and steps between grid times are split there, so the result
        is exact for all but sine inputs (second-order accurate in ``dt``).
        ``"cvodes"``: a bond-graph model compiled (:meth:`Model.compiled`) and
        integrated by CVODES (stiff BDF, exact sparse Jacobian), run piecewise
        between the inputs' breakpoints; piecewise-constant inputs are held
        per piece, the others sampled at the grid and the breakpoints and
        interpolated linearly in between (first-order hold); see
        :mod:`gustwing.simulate._compiled`.
        ``"etd"``: a compiled bond-graph model by the exponential integrator
        ETD2RK on its linearisation at ``x0`` (:mod:`gustwing.simulate._etd`):
        for stiff models that stay near an operating point (the flying uav
        from its trim), with error control, refreshes of the linearisation and
        a fallback to CVODES where it cannot hold its tolerance.
        ``"RK45"``, ``"DOP853"``, ``"Radau"``, ``"BDF"``, ``"LSODA"``:
        :func:`scipy.integrate.solve_ivp` on the interpretive right-hand side
        (the reference), run piecewise between the inputs' breakpoints, the
        inputs evaluated exactly. ``"auto"``: ``"exact"`` if the model is
        linear; for a bond-graph model (one with ``compiled()``) ``"etd"``
        where it applies (no tolerance given and at least
        :data:`ETD_MIN_STATES` states: the flying uav; it hands over to CVODES
        by itself where it cannot hold its tolerance), else ``"cvodes"``;
        ``"LSODA"`` for any other.
    rtol, atol : float, optional
        Relative and absolute tolerances of the integrator (ignored by
        "exact"); by default 1e-8 and 1e-10, and for "etd" its own measure's
        1e-3 and 1e-9 (:data:`gustwing.simulate._etd.DEFAULT_RTOL`).

    Returns
    -------
    SimulationResult

    Raises
    ------
    InputError
        Bad ``t_end``, ``dt``, ``method``, tolerances, ``x0`` or signals; a
        missing or unknown input; ``"exact"`` for a nonlinear model.
    ModelError
        The solver failed, or the model's functions return the wrong shape.
    """
    meth = _method(method)
    given = rtol is not None or atol is not None
    rtol = None if rtol is None else _positive(rtol, "rtol")
    atol = None if atol is None else _positive(atol, "atol")
    model, states, in_names, out_names, is_linear = _describe(system)
    # the result holds t, the states, the outputs and the inputs
    t = _grid(t_end, dt, 1 + len(states) + len(out_names) + len(in_names), f"simulate {model}")
    sigs = _input_signals(inputs, in_names, model)
    if meth == "exact" and not is_linear:
        raise InputError(
            f"{model}: method 'exact' needs a linear model, found a nonlinear one; "
            f"use one of {', '.join(_ODE_METHODS)} or 'auto'"
        )
    ss: StateSpace | None = None
    if isinstance(system, StateSpace):
        ss = system
    elif is_linear and meth in ("auto", "exact"):
        ss = system.statespace()
        if not isinstance(ss, StateSpace):
            raise ModelError(f"{model}: statespace() must return a StateSpace, found {ss!r}")
        # Constant sources of a bond graph are extra state-space inputs whose
        # value the model itself fixes (``fixed_inputs``); they are not defaults.
        fixed = dict(getattr(system, "fixed_inputs", {}) or {})
        if set(ss.inputs) != set(in_names) | set(fixed):
            raise ModelError(
                f"{model}: statespace() has inputs {ss.inputs}, the model has {in_names}"
            )
        by_name = dict(zip(in_names, sigs, strict=True))
        by_name.update({n: Constant(float(v)) for n, v in fixed.items()})
        sigs, states, out_names = [by_name[n] for n in ss.inputs], ss.states, ss.outputs
        in_names = ss.inputs
    x0v = _initial(x0, states, model)
    compiled = getattr(system, "compiled", None)
    if meth in ("cvodes", "etd") and (ss is not None or not callable(compiled)):
        raise InputError(
            f"{model}: method '{meth}' needs a bond-graph model (with compiled()), found "
            f"{type(system).__name__}; use 'exact' or one of {', '.join(_ODE_METHODS)}"
        )
    if meth == "auto" and not is_linear and callable(compiled):
        meth = "etd" if not given and len(states) >= ETD_MIN_STATES else "cvodes"
    if meth == "etd":
        from ._etd import DEFAULT_ATOL, DEFAULT_RTOL, simulate_etd

        tol = (rtol or DEFAULT_RTOL, atol or DEFAULT_ATOL)
        x, y, u, how = simulate_etd(compiled(), sigs, in_names, t, x0v, *tol, model)
        return SimulationResult(t, x, y, u, states, out_names, in_names, model, how)
    rtol, atol = rtol or 1e-8, atol or 1e-10
    if meth == "cvodes":
        from ._compiled import simulate_cvodes

        x, y, u = simulate_cvodes(compiled(), sigs, in_names, t, x0v, rtol, atol, model)
        return SimulationResult(t, x, y, u, states, out_names, in_names, model, "cvodes")

    if ss is not None and meth in ("auto", "exact"):
        x, y, u, label = _run_exact(ss, sigs, t, x0v)
        return SimulationResult(t, x, y, u, states, out_names, in_names, model, label)

    solver = "LSODA" if meth == "auto" else meth
    u = _sample_all(sigs, in_names, t)
    if ss is not None:
        A, B, C, D = ss.A, ss.B, ss.C, ss.D
        x = _run_ode(
            lambda _t, xx, uu: A @ xx + B @ uu, sigs, in_names, t, x0v, solver, rtol, atol, A, model
        )
        y = x @ C.T + u @ D.T
    else:
        with np.errstate(all="ignore"):  # only its shape is checked here
            _check_shape(system.rhs(0.0, x0v.copy(), u[0].copy()), len(states), "rhs", model)
        # An implicit method takes the model's constant Jacobian estimate where it
        # has one (the tangent at rest): far fewer right-hand-side calls.
        jac = getattr(system, "jacobian_estimate", None)
        x = _run_ode(system.rhs, sigs, in_names, t, x0v, solver, rtol, atol, jac, model)
        y = np.empty((t.size, len(out_names)))
        with np.errstate(all="ignore"):  # checked just below
            for k in range(t.size):
                y[k] = _check_shape(
                    system.output(float(t[k]), x[k], u[k]), len(out_names), "output", model
                )
    bad = ~np.isfinite(y).all(axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        j = int(np.argmax(~np.isfinite(y[k])))
        raise ModelError(
            f"{model}: output '{out_names[j]}' became NaN or infinite at t = {t[k]:g} s "
            f"(solver {solver}), from finite states"
        )
    return SimulationResult(t, x, y, u, states, out_names, in_names, model, solver)


#: Fewest states for which "auto" takes "etd" (the flying uav has 355; a smaller
#: model is as fast on CVODES, at its tighter default tolerance).
ETD_MIN_STATES = 200


def _check_shape(value: Any, n: int, what: str, model: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape not in ((n,), ()) or (arr.shape == () and n != 1):
        raise ModelError(
            f"{model}: {what}(t, x, u) must return {n} values, found shape {arr.shape}"
        )
    return arr.reshape(n)


#: Up to this many states the solvers' dense linear algebra (LU of Radau/BDF,
#: expm) runs on one BLAS thread: measured on this 2-core machine, an LU of a
#: 139 x 139 complex matrix took 0.5 ms on one thread and 34-40 ms with the
#: default threads while other processes were busy.
SINGLE_THREAD_STATES = 1000


@functools.wraps(_simulate)  # the same signature and docstring
def simulate(
    system: Any, inputs: Mapping[str, Signal | float | str] | None, **kwargs: Any
) -> SimulationResult:
    n = len(getattr(system, "states", ()))
    if n <= SINGLE_THREAD_STATES:
        with threadpool_limits(limits=1, user_api="blas"):
            return _simulate(system, inputs, **kwargs)
    return _simulate(system, inputs, **kwargs)
