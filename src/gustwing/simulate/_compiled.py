"""Simulation of a compiled bond-graph model by CVODES (CasADi), at compiled speed.

The integrator is SUNDIALS CVODES as shipped with CasADi: variable-order BDF
(stiff), with a Newton iteration on the exact Jacobian of the compiled right-hand
side (LAPACK's dense LU up to 1500 states, CasADi's sparse QR beyond). No Python
runs between the integrator's steps:

* The run is split at the jumps of the inputs (the breakpoints of the
  piecewise-constant ones: step and pulse edges), one integrator call per
  piece, each a fresh start from the state where the last one ended, as the
  interpretive path (``_run_ode``) restarts. At a breakpoint of any other
  input (a kink: the start, peak and end of a 1-cosine gust) the integrator
  stops, so that no step straddles it, and goes on with its history (the
  solution is smooth enough there); ``_run_ode`` restarts there too, which
  changes the result only within the tolerances. (CasADi's controls cannot
  carry the jumps: where they change it stops but does not restart, and a jump
  there defeats the error test at tight tolerances; an unused control that
  changes after each kink makes the stops.)
* A piecewise-constant input (constant, step, pulse, ...) is held at its value
  in the middle of each piece, as the interpretive path holds it.
* Any other input is sampled at the output grid and at the piece's ends and
  interpolated linearly in between (a first-order hold, the convention of the
  exact linear path), by a CasADi lookup table inside the integrator. Such a
  signal is taken to be continuous (its breakpoints are kinks). Where it is
  not linear between samples, the hold differs from it by at most
  ``dt**2 / 8 * max|u''|``, and on average over a step by ``dt**2 / 12 * u''``
  (for a sine of frequency ``f``, a gain error of ``(2 pi f dt)**2 / 12``).

The integrator of a piece depends only on the structure, the piece's output
times (relative to its start), the number of samples and the tolerances: it is
kept, so a repeated run or a sweep over amplitudes or parameters builds none.
"""

from __future__ import annotations

import contextlib
import io
import re
import warnings
from itertools import pairwise
from typing import Any

import casadi as ca
import numpy as np

from ..bondgraph._compiled import _columns
from ..errors import ModelError
from ..signals import Signal
from ._kept import Kept
from ._simulate import _snap, _values

__all__ = ["simulate_cvodes", "clear_integrators"]

_AT_T = re.compile(r"At t\s*=\s*([-+0-9.eEinfa]+)")
#: CVODES' limit of steps between two output times (its default, 500, is too low
#: for the stiff models here at coarse output steps)
MAX_STEPS = 100_000
#: Largest state count for which CVODES' Newton systems are solved by dense LU
#: (a 1500 x 1500 matrix is 18 MB; beyond it the sparse QR wins)
DENSE_STATES = 1500


_INTEGRATORS = Kept(64)


def clear_integrators() -> None:
    """Forget the kept integrators (as in a new process); for benchmarks and tests."""
    _INTEGRATORS.clear()


def _integrator(cm: Any, n_samples: int, tout: tuple[float, ...], rtol, atol) -> Any:
    """A CVODES integrator of ``cm`` over one piece, in the piece's own time ``tau``.

    Its parameters are ``[r; held inputs; piece start a; sample times; samples
    (time-major, one column per input)]``: the piece runs from ``tau = 0``
    (``t = a``) to the output times ``tout``; each input is its held value plus
    the linear interpolation of its samples (``n_samples = 0``: held values
    only; a held input has zero samples, a sampled one a zero held value).
    Integrators are kept by structure and piece layout, so a sweep over
    amplitudes (or a repeated run) builds none.
    """
    fns = cm.functions
    key = (fns.key, n_samples, tout, float(rtol), float(atol))
    return _INTEGRATORS.get(key, lambda: _build(fns, n_samples, tout, rtol, atol))


def _build(fns, n_samples: int, tout: tuple[float, ...], rtol, atol) -> Any:
    """The integrator of :func:`_integrator` (not kept)."""
    nx, nu = fns.sizes[:2]
    nr = fns.sizes[8]
    tau = ca.MX.sym("tau")
    X = ca.MX.sym("x", nx)
    R = ca.MX.sym("r", nr)
    held = ca.MX.sym("held", nu)
    a = ca.MX.sym("a")
    mark = ca.MX.sym("mark")  # a control that enters nothing: it changes after each kink
    u = held
    p = [R, held, a]
    if n_samples:
        G = ca.MX.sym("g", n_samples)
        C = ca.MX.sym("c", n_samples * nu)
        table = ca.interpolant("inputs", "linear", [n_samples], nu)
        p += [G, C]
        u = u + table(tau, G, C)
    dae = {"t": tau, "x": X, "p": ca.vertcat(*p), "u": mark, "ode": fns.ode(a + tau, X, u, R)}
    opts = {
        "reltol": float(rtol),
        "abstol": float(atol),
        "max_num_steps": MAX_STEPS,
        "linear_multistep_method": "bdf",
        # dense LU up to DENSE_STATES: the GMS's derivative causality couples every
        # feather to its wing, so a sparse factorisation fills in (the 355-state
        # uav: LAPACK's LU 15x faster than CasADi's sparse QR, 7x than CSparse's LU)
        "linear_solver": "lapacklu" if nx <= DENSE_STATES else "qr",
    }
    return ca.integrator("cvodes", "cvodes", dae, 0.0, list(tout), opts)


def simulate_cvodes(
    cm: Any,
    sigs: list[Signal],
    names: tuple[str, ...],
    t: np.ndarray,
    x0: np.ndarray,
    rtol: float,
    atol: float,
    model: str,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """States, outputs and inputs of ``cm`` on the grid ``t`` [s], by CVODES.

    Parameters
    ----------
    cm : CompiledModel
        From :meth:`gustwing.bondgraph.Model.compiled`.
    sigs : list of Signal
        One signal per input of ``cm``, in its order (SI units).
    names : tuple of str
        The inputs' names (for messages).
    t : numpy.ndarray
        The output grid (s), increasing (from 0, or from where an etd run
        handed over).
    x0 : numpy.ndarray
        Initial states (SI units).
    rtol, atol : float
        CVODES' relative and absolute tolerances.
    model : str
        The model's name, for messages.

    Returns
    -------
    x, y, u : numpy.ndarray
        ``(n_t, n_states)``, ``(n_t, n_outputs)``, ``(n_t, n_inputs)``; ``u``
        holds the inputs as applied from each grid time on (the right limit at
        a switch).

    Raises
    ------
    ModelError
        CVODES failed (the message names the model, the method and the time
        reached), or the states became NaN or infinite.
    """
    from ._simulate import _sample_all

    fns = cm.functions
    nx, nu, ny = fns.sizes[:3]
    u_grid = _sample_all(sigs, names, t)
    x = np.empty((t.size, nx))
    x[0] = x0
    if nx:
        x[1:] = _integrate(cm, sigs, names, t, x0, rtol, atol, model)
    if not np.all(np.isfinite(x)):
        raise ModelError(
            f"{model}: the states became NaN or infinite during simulation (method cvodes)"
        )
    # every grid time in one buffered loop (CasADi's map costs more to build)
    cols = [t[None, :], x.T, u_grid.T]
    y = _columns(fns.output, cols, cm.r)[0].T.reshape(t.size, ny)
    return x, y, u_grid


def _integrate(cm, sigs, names, t, x0, rtol, atol, model) -> np.ndarray:
    """The states at ``t[1:]``, integrated piece by piece between the jumps of the inputs."""
    t_start, t_end = float(t[0]), float(t[-1])  # t_start > 0: the rest of an etd run

    def inner(pc: bool) -> np.ndarray:
        b = _snap([b for s in sigs if s.piecewise_constant is pc for b in s.breakpoints], t)
        return b[(b > t_start) & (b < t_end)]

    jumps = inner(True)
    kinks = np.setdiff1d(inner(False), jumps)
    edges = [t_start, *jumps.tolist(), t_end]
    nu = len(sigs)
    sampled = [j for j, s in enumerate(sigs) if not s.piecewise_constant]
    x = np.empty((t.size - 1, x0.size))
    xs = np.asarray(x0, dtype=float)
    for a, b in pairwise(edges):
        # a fresh start at each jump; like _run_ode, a piecewise-constant input is
        # one value per piece (its value in the middle), the others are sampled
        i0 = int(np.searchsorted(t, a, side="right"))
        i1 = int(np.searchsorted(t, b, side="right"))
        times = t[i0:i1]  # grid times in (a, b]
        stops = kinks[(kinks > a) & (kinks < b)]
        ends = np.union1d(np.union1d(times, stops), [b])
        held = np.zeros(nu)
        for j, (s, nm) in enumerate(zip(sigs, names, strict=True)):
            if s.piecewise_constant:
                held[j] = _values(s, np.array([0.5 * (a + b)]), nm)[0]
        params = [cm.r, held, [a]]
        samples = np.concatenate([[a], ends])
        if sampled:
            table = np.zeros((samples.size, nu))
            for j in sampled:
                table[:, j] = _values(sigs[j], samples, names[j])
            params += [samples - a, table.ravel()]  # time-major: the layout CasADi reads
        # a control that changes after each kink makes CVODES stop there (CasADi
        # sets its stop time at every change of the controls): no step straddles
        # it, and the integration goes on with its history (u is continuous)
        marks = np.searchsorted(stops, ends, side="left").astype(float)[None, :]
        n_s = samples.size if sampled else 0
        F = _integrator(cm, n_s, tuple((ends - a).tolist()), rtol, atol)
        p = np.concatenate([np.ravel(v) for v in params])
        xf = _call(F, xs, p, marks if stops.size else marks[:, :1], a, b, t_end, model)
        x[i0 - 1 : i1 - 1] = xf[:, np.searchsorted(ends, times)].T
        xs = xf[:, -1]
    return x


def _call(F, x0, p, marks, a: float, b: float, t_end: float, model: str) -> np.ndarray:
    """One integrator call; a failure is a ModelError that says where it stopped."""
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            res = F(x0=x0, p=p, u=marks)
    except RuntimeError as exc:
        text = err.getvalue()
        found = _AT_T.findall(text)
        where = f"at t = {a + float(found[-1]):.6g} s" if found else f"in [{a:g}, {b:g}] s"
        reason = text.strip().splitlines()[-1] if text.strip() else str(exc).splitlines()[-1]
        raise ModelError(
            f"{model}: solver cvodes failed {where} (of {t_end:g} s): {reason}; try looser "
            "tolerances, or method Radau (the interpretive reference) to compare"
        ) from None
    if err.getvalue().strip():
        warnings.warn(f"{model}: cvodes: {err.getvalue().strip()}", RuntimeWarning, stacklevel=4)
    return np.asarray(res["xf"], dtype=float).reshape(x0.size, -1)
