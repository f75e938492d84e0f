"""Exact discrete-time simulation of linear time-invariant models.

Between two grid times the input is either held (zero-order hold, ZOH) or
interpolated linearly (first-order hold, FOH); either way the state equation
has a closed-form solution, obtained from the matrix exponential of an
augmented matrix exactly as :func:`scipy.signal.lsim` does. The result is then
exact (to rounding) for inputs that really are piecewise constant / piecewise
linear on the grid, whatever the step size.
"""

from __future__ import annotations

import hashlib
import math
from collections import OrderedDict
from collections.abc import Sequence

import numpy as np
from scipy.linalg import expm

from ..bondgraph._statespace import StateSpace
from ..errors import InputError, ModelError

__all__ = ["simulate_lti", "discretise"]

# above this many elements the block recurrence's table of powers of Ad is not
# worth its memory; below it the step loop is short anyway
_MAX_POWER_ELEMENTS = 4_000_000
_MIN_BLOCKED_STEPS = 256


def _holds(hold: str | Sequence[str], m: int) -> tuple[str, ...]:
    items = (hold,) * m if isinstance(hold, str) else tuple(hold)
    if len(items) != m:
        raise InputError(
            f"simulate_lti: hold must be 'zoh', 'foh' or one of them per input ({m}), "
            f"found {len(items)} values"
        )
    out = []
    for h in items:
        key = str(h).lower()
        if key not in ("zoh", "foh"):
            raise InputError(f"simulate_lti: hold must be 'zoh' or 'foh', found {h!r}")
        out.append(key)
    return tuple(out)


_CACHE: OrderedDict = OrderedDict()
_CACHE_SIZE = 16


def discretise(
    A: np.ndarray, B: np.ndarray, h: float, hold: str | Sequence[str] = "zoh"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation of ``dx/dt = A x + B u`` over a step ``h``.

    Parameters
    ----------
    A, B : numpy.ndarray
        State and input matrices, ``(n, n)`` and ``(n, m)``.
    h : float
        Step (s), > 0.
    hold : {"zoh", "foh"} or sequence of them
        How each input behaves over a step: held at its value at the start
        (``"zoh"``) or linear between the two ends (``"foh"``).

    Returns
    -------
    Ad, Bd0, Bd1 : numpy.ndarray
        ``x[k+1] = Ad x[k] + Bd0 u[k] + Bd1 u[k+1]``; ``Bd1`` has zero
        columns for the ZOH inputs.
    """
    n, m = B.shape
    holds = _holds(hold, m)
    # A sweep simulates the same model at the same step many times: keep the
    # last results, keyed by the matrices' contents (hashing them costs ~1 % of
    # the matrix exponential), the step and the holds.
    key = hashlib.blake2b(
        np.ascontiguousarray(A, float).tobytes()
        + np.ascontiguousarray(B, float).tobytes()
        + repr((A.shape, B.shape, float(h), holds)).encode(),
        digest_size=16,
    ).digest()
    hit = _CACHE.get(key)
    if hit is not None:
        _CACHE.move_to_end(key)
        return hit
    # expm([[A h, B h, 0], [0, 0, I], [0, 0, 0]]) holds, in its first block
    # row, Ad = e^{Ah}, G0 = int_0^h e^{As} ds B and G1 = int_0^h e^{As}(h-s)/h ds B
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A * h
    M[:n, n : n + m] = B * h
    M[n : n + m, n + m :] = np.eye(m)
    with np.errstate(over="ignore", invalid="ignore"):  # checked just below
        E = expm(M)
    if not np.isfinite(E).all():
        raise ModelError(
            f"the exact discretisation over dt = {h:g} s overflows (the matrix exponential of "
            "A*dt has NaN or inf entries)"
        )
    Ad = E[:n, :n]
    G0 = E[:n, n : n + m]
    G1 = E[:n, n + m :]
    foh = np.array([k == "foh" for k in holds], dtype=bool)
    Bd0 = np.where(foh, G0 - G1, G0)
    Bd1 = np.where(foh, G1, 0.0)
    for arr in (Ad, Bd0, Bd1):
        arr.setflags(write=False)  # shared through the cache
    _CACHE[key] = (Ad, Bd0, Bd1)
    if len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return Ad, Bd0, Bd1


def _recurrence(Ad: np.ndarray, w: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """States of ``x[k+1] = Ad x[k] + w[k]`` (row vectors), ``k = 0 .. len(w)-1``.

    A plain loop costs one Python iteration per step. Instead the steps are cut
    into blocks of ``L``: the forced response within every block is found for
    all blocks at once (``L`` iterations), the states at the block starts are
    chained (``n_steps / L`` iterations) and the free response within each
    block is added from a table of ``Ad**j``. About ``2 sqrt(n_steps)``
    iterations in all, with the same arithmetic as the loop up to rounding.
    """
    n_steps, n = w.shape
    x = np.empty((n_steps + 1, n))
    x[0] = x0
    AdT = Ad.T
    L = math.isqrt(n_steps) + 1
    L = min(L, _MAX_POWER_ELEMENTS // max(1, n * n))
    if n == 0 or n_steps < _MIN_BLOCKED_STEPS or L < 2:
        for k in range(n_steps):
            x[k + 1] = x[k] @ AdT + w[k]
        return x
    n_blocks = n_steps // L + 1
    wp = np.zeros((n_blocks * L, n))
    wp[:n_steps] = w
    wp = wp.reshape(n_blocks, L, n)
    # z[:, j] is the state reached j steps into each block from zero
    z = np.zeros((n_blocks, L + 1, n))
    for j in range(L):
        z[:, j + 1] = z[:, j] @ AdT + wp[:, j]
    # P[j] = (Ad**j).T, for the row-vector convention
    P = np.empty((L + 1, n, n))
    P[0] = np.eye(n)
    for j in range(L):
        P[j + 1] = P[j] @ AdT
    s = np.empty((n_blocks, n))
    s[0] = x0
    for b in range(n_blocks - 1):
        s[b + 1] = s[b] @ P[L] + z[b, L]
    # the free response s[b] @ P[j] of every block start, as one BLAS product
    # (einsum's own loop took ~1 s here for 134 states and 10^4 steps)
    full = np.tensordot(s, P[:L], axes=([1], [1])) + z[:, :L]
    x[:] = full.reshape(n_blocks * L, n)[: n_steps + 1]
    x[0] = x0
    return x


def simulate_lti(
    ss: StateSpace,
    u: np.ndarray | None,
    t: np.ndarray,
    x0: np.ndarray | Sequence[float] | None = None,
    hold: str | Sequence[str] = "zoh",
) -> tuple[np.ndarray, np.ndarray]:
    """Simulate a state-space model on a uniform grid by exact discretisation.

    Parameters
    ----------
    ss : StateSpace
        The model.
    u : numpy.ndarray or None
        Inputs sampled at ``t``, shape ``(n_t, n_inputs)`` (a 1-D array for a
        single input; None or an empty array for none), in SI units.
    t : numpy.ndarray
        Uniformly spaced, increasing times (s), shape ``(n_t,)``.
    x0 : array_like, optional
        State at ``t[0]``; zeros by default.
    hold : {"zoh", "foh"} or sequence of them, default "zoh"
        Zero-order hold (``u[k]`` applies on ``[t[k], t[k+1])``) or first-order
        hold (linear between samples), for all inputs or per input. Same as
        :func:`scipy.signal.lsim` with ``interp=False`` / ``True``.

    Returns
    -------
    x : numpy.ndarray
        States at ``t``, shape ``(n_t, n_states)``.
    y : numpy.ndarray
        Outputs ``C x + D u`` at ``t``, shape ``(n_t, n_outputs)``.

    Raises
    ------
    InputError
        Bad shapes, a non-uniform or non-increasing grid, non-finite values.
    """
    n, m = ss.B.shape
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise InputError(f"simulate_lti: t must be a non-empty 1-D array, found shape {t.shape}")
    n_t = t.size
    if u is None or np.size(u) == 0:
        if m:
            raise InputError(
                f"simulate_lti: u must be {n_t}x{m} for inputs {ss.inputs}, found none"
            )
        u = np.zeros((n_t, 0))
    u = np.asarray(u, dtype=float)
    if u.ndim == 1 and m == 1:
        u = u[:, None]
    if u.shape != (n_t, m):
        raise InputError(f"simulate_lti: u must be {n_t}x{m} (times x inputs), found {u.shape}")
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
    if x0.size != n:
        raise InputError(
            f"simulate_lti: x0 must have {n} values (states {ss.states}), found {x0.size}"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(u)) and np.all(np.isfinite(x0))):
        raise InputError("simulate_lti: t, u and x0 must be finite, found NaN or inf")
    holds = _holds(hold, m)
    x = np.empty((n_t, n))
    if n_t == 1:
        x[0] = x0
    else:
        steps = np.diff(t)
        h = (t[-1] - t[0]) / (n_t - 1)
        if h <= 0.0 or np.max(np.abs(steps - h)) > 1e-9 * h:
            raise InputError(
                "simulate_lti: t must be increasing and uniformly spaced, found steps from "
                f"{float(steps.min())!r} to {float(steps.max())!r} s"
            )
        try:
            Ad, Bd0, Bd1 = discretise(ss.A, ss.B, float(h), holds)
        except ModelError as err:  # name the model and the entry
            raise ModelError(f"{ss.name}: {err.detail}; {_largest(ss)}") from None
        # all forcing terms at once; only the state recurrence is sequential
        with np.errstate(over="ignore", invalid="ignore"):  # checked just below
            w = u[:-1] @ Bd0.T + u[1:] @ Bd1.T
            x = _recurrence(Ad, w, x0)
    with np.errstate(over="ignore", invalid="ignore"):
        y = x @ ss.C.T + u @ ss.D.T
    bad = ~(np.isfinite(x).all(axis=1) & np.isfinite(y).all(axis=1))
    if bad.any():
        k = int(np.argmax(bad))
        raise ModelError(
            f"{ss.name}: the exact simulation overflowed at t = {t[k]:g} s (of {t[-1]:g} s): "
            f"states or outputs beyond {np.finfo(float).max:.3g}, from inputs up to "
            f"{np.abs(u).max(initial=0.0):.3g} and x0 up to {np.abs(x0).max(initial=0.0):.3g}; "
            f"{_largest(ss)}"
        )
    return x, y


def _largest(ss: StateSpace) -> str:
    """The largest entry of A, named by its states, for an overflow message."""
    if ss.A.size == 0:
        return "the model has no states"
    i, j = np.unravel_index(int(np.argmax(np.abs(ss.A))), ss.A.shape)
    return (
        f"the largest entry of A is A[{ss.states[i]}, {ss.states[j]}] = {ss.A[i, j]:.3g} "
        "(check the values of those elements, or use a smaller dt)"
    )
