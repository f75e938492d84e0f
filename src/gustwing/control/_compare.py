"""What a design changes: the performance outputs' RMS open and closed loop, and a figure.

The RMS is the stationary one of the linear(ised) loop driven by the
disturbances' unit white noise (through the plant's forming filter, if it has
one: then it is the RMS in that turbulence): ``sqrt(C_i W C_i^T)`` with ``W``
the controllability Gramian of the disturbance inputs alone, divided by the
output's weight (so in its own unit). Open loop is the plant with no
controller (``u = 0``).
"""

from __future__ import annotations

import numpy as np

from ..bondgraph import StateSpace
from ._design import Design, closed_loop, static_law
from ._plant import Plant

__all__ = ["comparison_rows", "design_figure", "scaled_rms", "stationary_rms"]


def stationary_rms(cl: StateSpace, n_w: int) -> np.ndarray:
    """RMS of every output of ``cl`` driven by unit white noise on its first ``n_w``
    inputs (``inf`` where one of them feeds an output directly, and everywhere if
    ``cl`` is not stable: an unstable loop has no stationary state)."""
    from scipy.linalg import solve_continuous_lyapunov

    if cl.A.size and np.max(np.linalg.eigvals(cl.A).real) >= 0:
        return np.full(cl.C.shape[0], np.inf)
    b = cl.B[:, :n_w]
    w = solve_continuous_lyapunov(cl.A, -b @ b.T)
    rms = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", cl.C, w, cl.C), 0.0))
    rms[np.any(cl.D[:, :n_w] != 0, axis=1)] = np.inf
    return rms


def scaled_rms(p: Plant, cl: StateSpace) -> np.ndarray:
    """The stationary RMS of each of ``p``'s performance outputs and controls in its own
    unit (the weight and the effort divided out) in the closed loop ``cl`` of ``p``."""
    scale = np.abs(np.concatenate([np.asarray(p.weights), np.full(p.n_u, p.effort)]))
    return stationary_rms(cl, p.n_w) / scale


def _open(p: Plant) -> StateSpace:
    return closed_loop(p, static_law(p, np.zeros((p.n_u, p.n_y)), "none"))


def comparison_rows(p: Plant, d: Design) -> list[list]:
    """``[["output", "rms_open", "rms_closed", "change_percent"], ...]``: each
    performance output (its own unit) and each control (its RMS closed loop)."""
    n_perf = len(p.weights)
    open_rms, closed_rms = scaled_rms(p, _open(p)), scaled_rms(p, d.closed_loop)
    rows: list[list] = [["output", "rms_open", "rms_closed", "change_percent"]]
    for i, name in enumerate(p.P.outputs[: p.n_z]):
        a, b = float(open_rms[i]), float(closed_rms[i])
        ch = 100.0 * (b - a) / a if 0 < a < np.inf and i < n_perf else float("nan")
        rows.append([name.removeprefix("z:"), a, b, ch])
    return rows


def design_figure(p: Plant, d: Design, omega: np.ndarray | None = None):
    """Largest singular value from the disturbances to the performance outputs,
    open and closed loop, and the poles of both."""
    from matplotlib.figure import Figure

    from ._margins import _response

    w = np.logspace(-2, 4, 300) if omega is None else omega
    n_perf = len(p.weights)
    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    for label, cl in (("open loop", _open(p)), (f"{d.kind}", d.closed_loop)):
        g = _response(cl.A, cl.B[:, : p.n_w], cl.C[:n_perf], cl.D[:n_perf, : p.n_w], w)
        sv = np.linalg.svd(g, compute_uv=False)[:, 0]
        ax1.loglog(w, sv, label=label)
        ev = np.linalg.eigvals(cl.A)
        ax2.plot(
            ev.real, ev.imag, "x" if label != "open loop" else "o", ms=4, label=label, mfc="none"
        )
    ax1.set_xlabel("frequency [rad/s]")
    ax1.set_ylabel("largest singular value, disturbance to performance")
    ax1.legend()
    ax1.grid(True, which="both", alpha=0.3)
    ax2.set_xscale("symlog", linthresh=1.0)
    ax2.set_xlabel("real part [1/s]")
    ax2.set_ylabel("imaginary part [rad/s]")
    ax2.set_title("poles")
    ax2.legend()
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
