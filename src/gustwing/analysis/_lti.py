"""Poles, zeros, DC gain and frequency response of one input-output channel.

Every function takes a :class:`~gustwing.bondgraph._statespace.StateSpace` and
the *names* of one input and one output. The channel is first reduced to a
minimal realisation (controllable and observable part, found with orthogonal
Krylov bases), so modes that this input cannot excite or this output cannot see
do not show up as zeros, do not make the DC gain infinite and do not stop a step
response from settling. :func:`poles` is the exception: it returns all the
eigenvalues of ``A`` (the internal dynamics of the whole model).
"""

from __future__ import annotations

import math
import os
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, overload

import numpy as np
import scipy.linalg as sla

from ..bondgraph._statespace import StateSpace
from ..errors import InputError, ModelError

__all__ = ["poles", "zeros", "dc_gain", "frequency_response", "FrequencyResponse"]

_EPS = float(np.finfo(float).eps)
# A Krylov residual below this (relative to ||A||) ends the controllable/observable subspace.
# ~sqrt(eps): after a genuinely small residual h, rounding reappears amplified to ~eps/h, so a
# tighter value mistakes noise for new directions; a mode coupled more weakly than 1e-8
# contributes that little to the response. Bond-graph chains over 6 decades stay above 1e-6.
_KRYLOV_RTOL = 1e-8
# c b counts as zero below this (relative to |c||b|): no powers of A, rounding ~1e-15.
_CB_RTOL = 1e-11
# Above this many states, margins come from the computed response, not the polynomials.
_MARGIN_POLY_MAX = 30
# A feed-through this small against |c||b|/||A|| only adds zeros beyond ~1e13 ||A||: drop it.
_D_RTOL = 1e-13


def _sorted(values: np.ndarray) -> np.ndarray:
    """Complex values sorted by real part, then imaginary part."""
    v = np.asarray(values, dtype=complex).ravel()
    return v[np.lexsort((v.imag, v.real))]


def _stability_tol(A: np.ndarray) -> float:
    """Real-part tolerance [1/s] within which a pole counts as on the imaginary axis."""
    # Eigenvalues of a matrix carry errors of ~eps*||A||; allow 1e4 times that.
    return 1e4 * _EPS * float(np.linalg.norm(A)) if A.size else 0.0


@dataclass(frozen=True, eq=False)
class _Channel:
    """Minimal realisation ``(A, b, c, d)`` of one SISO channel, its poles and zeros."""

    A: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: float
    poles: np.ndarray
    zeros: np.ndarray

    def __call__(self, s: complex) -> complex:
        """Transfer function value ``G(s)`` (``inf`` at a pole)."""
        try:
            x = np.linalg.solve(s * np.eye(self.A.shape[0]) - self.A, self.b.astype(complex))
        except np.linalg.LinAlgError:
            return complex(math.inf)
        return complex(self.c @ x + self.d)


def _krylov(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the Krylov space of ``(A, v)`` (Arnoldi, reorthogonalised)."""
    n = A.shape[0]
    nv = float(np.linalg.norm(v))
    if n == 0 or nv == 0.0:
        return np.zeros((n, 0))
    tol = _KRYLOV_RTOL * float(np.linalg.norm(A))
    V = np.zeros((n, n))
    V[:, 0] = v / nv
    k = 1
    while k < n:
        w = A @ V[:, k - 1]
        for _ in range(2):  # twice is enough for orthogonality to working precision
            w -= V[:, :k] @ (V[:, :k].T @ w)
        h = float(np.linalg.norm(w))
        if h <= tol:
            break
        V[:, k] = w / h
        k += 1
    return V[:, :k]


#: Largest magnitude of a state-space entry the analysis accepts: squares (norms,
#: Krylov products, balancing) must stay within the largest double, 1.8e308.
_MAX_ENTRY = 1e150


def _check_range(ss: StateSpace, A, b, c, d: float, input: str, output: str) -> None:
    """Refuse entries so large that the analysis's own arithmetic would overflow."""
    for label, M, rows, cols in (
        ("A", A, ss.states, ss.states),
        ("B", b[:, None], ss.states, (input,)),
        ("C", c[None, :], (output,), ss.states),
        ("D", np.array([[d]]), (output,), (input,)),
    ):
        if M.size and np.abs(M).max() > _MAX_ENTRY:
            i, j = np.unravel_index(int(np.argmax(np.abs(M))), M.shape)
            raise ModelError(
                f"{ss.name}: {label}[{rows[i]}, {cols[j]}] = {M[i, j]:.3g} is too large to "
                f"analyse (|entries| up to {_MAX_ENTRY:.0e}: poles, zeros and the step response "
                "square them); check the values of those elements or scale the model's units"
            )


def _channel(ss: StateSpace, input: str, output: str) -> _Channel:
    """Validate the names and return the minimal realisation of that channel."""
    i, o = ss.input_index(input), ss.output_index(output)
    A, b, c, d = ss.A, ss.B[:, i], ss.C[o, :], float(ss.D[o, i])
    if not (
        np.isfinite(A).all() and np.isfinite(b).all() and np.isfinite(c).all() and math.isfinite(d)
    ):
        raise ModelError(f"{ss.name}: the state-space matrices contain nan or inf")
    _check_range(ss, A, b, c, d, input, output)
    none = np.zeros(0, complex)
    if A.shape[0] == 0:
        return _Channel(np.zeros((0, 0)), np.zeros(0), np.zeros(0), d, none, none)
    # Balancing (a diagonal similarity) evens out the state scaling before rank decisions.
    with warnings.catch_warnings():
        # SciPy casts its (unused, permute=False) permutation through int and warns
        # when the scaling exponents are large (entries near 1e-100); the scaling is right
        warnings.simplefilter("ignore", RuntimeWarning)
        Ab, (s, _) = sla.matrix_balance(A, permute=False, separate=True)
    b, c = b / s, c * s
    V = _krylov(Ab, b)  # controllable subspace (A-invariant)
    Ac, bc, cc = V.T @ Ab @ V, V.T @ b, c @ V
    W = _krylov(Ac.T, cc)  # observable part of it (Ac^T-invariant)
    Am = W.T @ Ac @ W
    if Am.shape[0] == 0:  # G is constant: no poles, no zeros (or G = 0 everywhere)
        return _Channel(Am, np.zeros(0), np.zeros(0), d, none, none)
    hidden = [none]  # eigenvalues of the diagonal blocks left out
    for X, Q in ((Ab, V), (Ac, W)):
        if Q.shape[1] < Q.shape[0]:
            U = sla.null_space(Q.T)
            hidden.append(np.linalg.eigvals(U.T @ X @ U))
    # det [[sI - A, -b], [c, d]] = det(sI - A) G(s): its roots are the zeros of G and the hidden
    # modes, exactly. They are found on the original (balanced) matrices, whose structural zeros
    # (an input driving one state, say) survive exactly, unlike in the reduced Krylov basis.
    z = list(_invariant_zeros(Ab, b, c, d))
    for lam in np.concatenate(hidden):
        if z:
            z.pop(int(np.argmin(np.abs(np.array(z) - lam))))
    # Clustered eigenvalues can make Krylov keep a hidden mode; it then cancels a zero exactly.
    p = list(np.linalg.eigvals(Am))
    scale = 1e-6 * float(np.linalg.norm(Am))
    for zi in list(z):
        j = int(np.argmin(np.abs(np.array(p) - zi))) if p else -1
        if j >= 0 and abs(p[j] - zi) <= 1e-10 * max(abs(zi), scale):
            p.pop(j)
            z.remove(zi)
    return _Channel(
        Am, W.T @ bc, cc @ W, d, _sorted(np.array(p, complex)), _sorted(np.array(z, complex))
    )


def _invariant_zeros(A: np.ndarray, b: np.ndarray, c: np.ndarray, d: float) -> np.ndarray:
    """Invariant zeros of ``(A, b, c, d)``, without spurious zeros at infinity."""
    # G(s) = G'(s/alpha) with A' = A/alpha, b' = b/alpha: zeros scale by alpha. Then |b| = |c| = 1.
    alpha = float(np.linalg.norm(A)) or 1.0
    A, b = A / alpha, b / alpha
    beta, gamma = float(np.linalg.norm(b)), float(np.linalg.norm(c))
    b, c, d = b / beta, c / gamma, d / (beta * gamma)
    if abs(d) > _D_RTOL:
        return _sorted(np.linalg.eigvals(A - np.outer(b, c) / d) * alpha)
    # Strictly proper (Emami-Naeini & Van Dooren, SISO): while c b = 0, rotate b onto the last
    # state, which then acts as the input of the other states, and drop it; the zeros do not
    # change. Once c b != 0 they are the eigenvalues of the zero dynamics (I - b c/(c b)) A on
    # ker c. Unlike Markov parameters c A^j b this never forms powers of A, and unlike QZ on the
    # system pencil it leaves no infinite eigenvalues for rounding to turn into finite "zeros".
    while A.shape[0] > 0:
        nb, nc = float(np.linalg.norm(b)), float(np.linalg.norm(c))
        if nb == 0.0 or nc == 0.0:
            break
        m = float(c @ b)
        if abs(m) > _CB_RTOL * nb * nc:
            V = sla.null_space(c[None, :])
            return _sorted(np.linalg.eigvals(V.T @ (A - np.outer(b, c @ A) / m) @ V) * alpha)
        v = b / nb
        v[-1] += math.copysign(1.0, v[-1])  # Householder vector taking b to -+|b| e_last
        H = np.eye(A.shape[0]) - 2.0 * np.outer(v, v) / float(v @ v)
        A, c = H @ A @ H, c @ H
        A, b, c = A[:-1, :-1], A[:-1, -1], c[:-1]
    return np.zeros(0, complex)


def poles(ss: StateSpace) -> np.ndarray:
    """Poles of the model: the eigenvalues of ``A`` [1/s], sorted by real part.

    Parameters
    ----------
    ss : StateSpace
        The model.

    Returns
    -------
    numpy.ndarray of complex
        All ``n_states`` eigenvalues, ascending real part (ties: ascending imaginary part).
    """
    return _sorted(np.linalg.eigvals(ss.A)) if ss.A.size else np.zeros(0, complex)


def zeros(ss: StateSpace, input: str, output: str) -> np.ndarray:
    """Transmission zeros [1/s] of the channel from ``input`` to ``output``.

    These are the zeros of the transfer function after pole-zero cancellation:
    modes not controllable from ``input`` or not observable from ``output`` are
    not reported (they would be decoupling zeros), nor are zeros that coincide
    with a pole to 1e-10 relative (modes coupled below rounding, as deep in a
    long chain of stiff and soft elements).

    Parameters
    ----------
    ss : StateSpace
        The model.
    input, output : str
        Names of the input and output (raises ``ModelError`` listing the valid names).

    Returns
    -------
    numpy.ndarray of complex
        The finite zeros, sorted by real part; empty when there are none (also for a
        channel that is identically zero).
    """
    return _channel(ss, input, output).zeros


def _dc_gain(ch: _Channel) -> tuple[float, str]:
    """DC gain of a channel and a note on why it is infinite or not a steady state."""
    k = ch.A.shape[0]
    if k == 0:
        return ch.d, ""
    p = ch.poles
    tol = _stability_tol(ch.A)
    if not (np.abs(p) <= tol).any():
        try:
            g = ch.d - float(ch.c @ np.linalg.solve(ch.A, ch.b))
        except np.linalg.LinAlgError:  # only if a cancelled mode at 0 was kept (see _channel)
            return math.nan, "A is numerically singular in this channel"
        if (p.real > tol).any():
            return g, "the channel is unstable: G(0) is not reached as a steady state"
        if (np.abs(p.real) <= tol).any():
            return g, "poles on the imaginary axis: G(0) is not reached as a steady state"
        return g, ""
    # Pole at s = 0 in the minimal realisation: no cancelling zero, so |G(s)| -> inf as s -> 0.
    # Its sign is that of G(s) for small real s > 0, well below every other pole and zero.
    scales = [abs(v) for v in np.concatenate([p, ch.zeros]) if abs(v) > tol]
    g_eps = ch(1e-6 * min(scales, default=1.0))
    note = "pole at s = 0 (integrator) in this channel: the gain is unbounded as s -> 0"
    if not np.isfinite(g_eps) or g_eps.real == 0.0:
        return math.nan, note + " and its sign could not be determined"
    return math.copysign(math.inf, g_eps.real), note


@overload
def dc_gain(
    ss: StateSpace, input: str, output: str, *, with_note: Literal[False] = ...
) -> float: ...


@overload
def dc_gain(
    ss: StateSpace, input: str, output: str, *, with_note: Literal[True]
) -> tuple[float, str]: ...


def dc_gain(
    ss: StateSpace, input: str, output: str, *, with_note: bool = False
) -> float | tuple[float, str]:
    """Static gain ``G(0) = -C A^{-1} B + D`` of the channel [output unit per input unit].

    Computed on the minimal realisation, so a singular ``A`` whose zero mode this
    channel does not see still gives a finite gain. Never raises for a singular ``A``.

    Parameters
    ----------
    ss : StateSpace
        The model.
    input, output : str
        Names of the input and output.
    with_note : bool, optional
        Also return a note (``""`` when there is nothing to say).

    Returns
    -------
    float or (float, str)
        The gain. ``+inf`` or ``-inf`` when the channel has a pole at ``s = 0``
        (an integrator; the sign is that of ``G(s)`` for small real ``s > 0``),
        ``nan`` when even that sign is undefined. For an unstable channel the
        finite ``G(0)`` is returned with a note that it is not a steady state.
    """
    g, note = _dc_gain(_channel(ss, input, output))
    return (g, note) if with_note else g


@dataclass(frozen=True, eq=False)
class FrequencyResponse:
    """Bode data of one channel.

    Attributes
    ----------
    omega : numpy.ndarray
        Angular frequencies [rad/s], increasing.
    magnitude : numpy.ndarray
        ``|G(j omega)|`` [output unit per input unit].
    phase : numpy.ndarray
        ``arg G(j omega)`` [deg], unwrapped from the lowest frequency.
    input, output : str
        Names of the channel.
    gain_margin : float
        Gain margin [absolute ratio] of ``G`` as a loop gain; ``nan`` when the phase
        never crosses -180 deg (python-control reports ``inf`` there). From the
        transfer function up to 30 states, beyond that interpolated on ``omega``.
    phase_margin : float
        Phase margin [deg]; ``nan`` when ``|G|`` never crosses 1.
    phase_crossover, gain_crossover : float
        Frequencies [rad/s] of those margins (``nan`` when undefined).
    """

    omega: np.ndarray
    magnitude: np.ndarray
    phase: np.ndarray
    input: str = ""
    output: str = ""
    gain_margin: float = math.nan
    phase_margin: float = math.nan
    phase_crossover: float = math.nan
    gain_crossover: float = math.nan

    def __post_init__(self) -> None:
        for key in ("omega", "magnitude", "phase"):
            arr = np.array(getattr(self, key), dtype=float).ravel()
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
        if not self.omega.shape == self.magnitude.shape == self.phase.shape:
            raise InputError("frequency response: omega, magnitude and phase differ in length")

    @property
    def magnitude_db(self) -> np.ndarray:
        """``20 log10 |G|`` [dB] (``-inf`` where ``|G| = 0``)."""
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(self.magnitude)

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write columns omega_rad_s, magnitude, magnitude_db, phase_deg atomically.

        The data go to a temporary file in the same folder that then replaces
        ``path``, so a reader never sees a half-written file. Returns the path.
        """
        path = Path(path)
        data = np.column_stack([self.omega, self.magnitude, self.magnitude_db, self.phase])
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "w", newline="") as f:
                np.savetxt(
                    f,
                    data,
                    fmt="%.17g",
                    delimiter=",",
                    comments="",
                    header="omega_rad_s,magnitude,magnitude_db,phase_deg",
                )
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return path

    def plot(self, axes: Any = None) -> tuple[Any, Any]:
        """Bode plot: magnitude [dB] and phase [deg] against omega [rad/s] (log axis).

        Parameters
        ----------
        axes : pair of matplotlib Axes, optional
            Where to draw; by default a new :class:`matplotlib.figure.Figure` (not
            registered with pyplot, so nothing is shown) with two stacked axes.

        Returns
        -------
        (Axes, Axes)
            The magnitude and phase axes.
        """
        if axes is None:
            from matplotlib.figure import Figure

            fig = Figure(figsize=(6.4, 5.6), layout="constrained")
            ax_mag, ax_ph = fig.subplots(2, 1, sharex=True)
        else:
            try:
                ax_mag, ax_ph = axes
            except (TypeError, ValueError):
                raise InputError("plot: axes must be a pair (magnitude, phase)") from None
        ax_mag.semilogx(self.omega, self.magnitude_db)
        ax_ph.semilogx(self.omega, self.phase)
        ax_mag.set_ylabel("magnitude [dB]")
        ax_ph.set_ylabel("phase [deg]")
        ax_ph.set_xlabel("omega [rad/s]")
        if self.input or self.output:
            ax_mag.set_title(f"{self.input} -> {self.output}")
        for ax in (ax_mag, ax_ph):
            ax.grid(True, which="both", alpha=0.3)
        return ax_mag, ax_ph

    def _repr_html_(self) -> str:
        from .._display import figure_html, html_block, html_table

        rows = [
            ["gain margin", f"{self.gain_margin:.4g} at {self.phase_crossover:.4g} rad/s"],
            ["phase margin", f"{self.phase_margin:.4g} deg at {self.gain_crossover:.4g} rad/s"],
        ]
        return html_block(
            f"frequency response {self.input} -> {self.output}: {self.omega.size} "
            f"frequencies, {self.omega[0]:.3g} to {self.omega[-1]:.3g} rad/s",
            html_table(["", ""], rows),
            figure_html(self.plot()[0].figure),
        )


def _auto_omega(p: np.ndarray, z: np.ndarray, tol: float) -> np.ndarray:
    """Log grid two decades beyond the poles and zeros, dense at lightly damped ones."""
    pz = np.concatenate([p, z])
    mags = np.abs(pz)
    mags = mags[mags > tol]  # a pole or zero at s = 0 (to rounding) sets no frequency
    lo, hi = (float(mags.min()) / 100, float(mags.max()) * 100) if mags.size else (1e-2, 1e2)
    decades = math.log10(hi / lo)
    w = [np.logspace(math.log10(lo), math.log10(hi), int(min(max(200, 100 * decades), 5000)))]
    for v in pz:
        wn = abs(v)
        if v.imag != 0 and abs(v.real) < 0.2 * wn:
            # A resonance is ~2 zeta wn wide: sample it finely or its peak is missed.
            hw = max(abs(v.real), 1e-6 * wn)
            w.append(wn + hw * np.linspace(-8, 8, 65))
            w.append(np.array([wn * math.sqrt(1 - 2 * (v.real / wn) ** 2)]))  # |G| peak
    omega = np.unique(np.concatenate(w))
    omega = omega[omega > 0]
    for v in p:  # never evaluate exactly on an undamped pole
        if abs(v.real) <= 1e-12 * abs(v) and v.imag != 0:
            omega = omega[np.abs(omega - abs(v.imag)) > 1e-9 * abs(v.imag)]
    return omega


def _evaluate(ch: _Channel, omega: np.ndarray) -> np.ndarray:
    """``G(j omega)`` for all omega (``inf`` exactly at a pole on the axis)."""
    k = ch.A.shape[0]
    if k == 0:
        return np.full(omega.shape, complex(ch.d))
    H, Q = sla.hessenberg(ch.A, calc_q=True)
    bq, cq = Q.T @ ch.b, ch.c @ Q
    out = np.empty(omega.shape, complex)
    chunk = max(1, 2_000_000 // (k * k))  # bound the stacked matrices to ~32 MB
    for s in range(0, omega.size, chunk):
        w = omega[s : s + chunk]
        M = 1j * w[:, None, None] * np.eye(k) - H
        try:
            x = np.linalg.solve(M, np.broadcast_to(bq, (w.size, k))[..., None])[..., 0]
            out[s : s + chunk] = x @ cq + ch.d
        except np.linalg.LinAlgError:
            out[s : s + chunk] = [ch(1j * wi) for wi in w]
    return out


def _margins(
    ch: _Channel, omega: np.ndarray, mag: np.ndarray, phase: np.ndarray
) -> tuple[float, float, float, float]:
    """(gm, pm, w_phase_crossover, w_gain_crossover) via control.margin, nan if undefined."""
    if ch.A.shape[0] == 0:
        return (math.nan,) * 4
    import control

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # margin warns for unstable loops; we only report
            if ch.A.shape[0] <= _MARGIN_POLY_MAX:  # exact, from the transfer function
                vals = control.margin(control.ss(ch.A, ch.b[:, None], ch.c[None, :], [[ch.d]]))
            else:  # its polynomial coefficients would lose the roots: interpolate our response
                vals = control.margin((mag, phase, omega))
    except Exception:  # margins are a by-product: never fail the response over them
        return (math.nan,) * 4
    gm, pm, wpc, wgc = (float(np.real(v)) if np.isfinite(v) else math.nan for v in vals)
    return gm, pm, wpc, wgc


def frequency_response(
    ss: StateSpace, input: str, output: str, omega: Any = None
) -> FrequencyResponse:
    """Frequency response ``G(j omega)`` of the channel from ``input`` to ``output``.

    Parameters
    ----------
    ss : StateSpace
        The model.
    input, output : str
        Names of the input and output.
    omega : array_like, optional
        Angular frequencies [rad/s], positive and increasing. By default a log grid
        from 1/100 of the smallest to 100 times the largest nonzero pole or zero
        magnitude of the channel (0.01 to 100 rad/s when there is none), refined
        around lightly damped poles and zeros.

    Returns
    -------
    FrequencyResponse
        Magnitude, unwrapped phase and the gain and phase margins.
    """
    ch = _channel(ss, input, output)
    if omega is None:
        w = _auto_omega(ch.poles, ch.zeros, _stability_tol(ch.A))
    else:
        w = np.asarray(omega, dtype=float).ravel()
        if w.size == 0 or not np.isfinite(w).all() or (w <= 0).any() or (np.diff(w) <= 0).any():
            raise InputError("frequency response: omega must be positive, finite and increasing")
    g = _evaluate(ch, w)
    phase = np.degrees(np.unwrap(np.angle(g)))
    gm, pm, wpc, wgc = _margins(ch, w, np.abs(g), phase)
    return FrequencyResponse(w, np.abs(g), phase, input, output, gm, pm, wpc, wgc)
