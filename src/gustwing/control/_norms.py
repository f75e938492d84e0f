"""System norms of a stable LTI system, each computed more than one way.

* H2 by the controllability Gramian (a Lyapunov equation, SciPy),
  ``||G||_2^2 = tr(C W C^T)``, ``A W + W A^T + B B^T = 0``;
* H2 by the frequency integral ``(1/pi) int_0^inf ||G(j w)||_F^2 dw``;
* H2 by the energy of the impulse response ``int_0^inf ||C e^{A t} B||_F^2 dt``;
* H-infinity by the peak singular value over frequency (a log grid refined
  around its maximum by a bounded scalar search).

A system with a direct feedthrough ``D != 0`` has an infinite H2 norm.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

__all__ = ["h2_norm", "h2_norm_frequency", "h2_norm_if_stable", "h2_norm_impulse", "hinf_norm"]


def _abcd(sys) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A, B, C, D of a gustwing or python-control state space, as float arrays."""
    return tuple(np.atleast_2d(np.asarray(getattr(sys, k), dtype=float)) for k in "ABCD")  # type: ignore[return-value]


def _stable(a: np.ndarray, what: str) -> None:
    if a.size and np.max(np.linalg.eigvals(a).real) >= 0:
        raise InputError(f"{what}: the system is not stable (an eigenvalue with Re >= 0)")


def h2_norm(sys) -> float:
    """H2 norm by the controllability Gramian (Lyapunov equation)."""
    from scipy.linalg import solve_continuous_lyapunov

    a, b, c, d = _abcd(sys)
    _stable(a, "h2_norm")
    if np.any(d):
        return float("inf")
    w = solve_continuous_lyapunov(a, -b @ b.T)
    return float(np.sqrt(max(np.trace(c @ w @ c.T), 0.0)))


def h2_norm_if_stable(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """The H2 norm of ``(a, b, c, 0)``, or ``inf`` if ``a`` is not stable: one real
    Schur form serves both (its sorted count of right-half-plane eigenvalues, and
    Bartels and Stewart's triangular Sylvester solve, LAPACK's DTRSYL), half the
    cost of an eigenvalue check followed by a Lyapunov solve (the tuned local law
    takes dozens of trials on the 355-state uav)."""
    from scipy.linalg import schur
    from scipy.linalg.lapack import dtrsyl

    t, z, unstable = schur(a, output="real", sort="rhp")
    if unstable:
        return float("inf")
    q = z.T @ b
    y, scale, info = dtrsyl(t, t, -(q @ q.T), trana="N", tranb="T", isgn=1)
    if info < 0:
        raise ValueError(f"dtrsyl: argument {-info} is invalid")
    cz = c @ z
    return float(np.sqrt(max(np.trace(cz @ (y / scale) @ cz.T), 0.0)))


def _gain2(a, b, c, d, w: float) -> float:
    """||G(j w)||_F^2."""
    n = a.shape[0]
    g = c @ np.linalg.solve(1j * w * np.eye(n) - a, b) + d
    return float(np.sum(np.abs(g) ** 2))


def h2_norm_frequency(sys) -> float:
    """H2 norm by the frequency integral, on a logarithmic substitution ``w = e^s``."""
    import warnings

    from scipy.integrate import IntegrationWarning, quad

    a, b, c, d = _abcd(sys)
    _stable(a, "h2_norm_frequency")
    if np.any(d):
        return float("inf")
    lam = np.abs(np.linalg.eigvals(a))
    lo, hi = np.log(max(lam.min(), 1e-12)) - 12.0, np.log(lam.max()) + 12.0
    # one piece per decade of the poles, so that quad sees each resonance
    edges = np.unique(np.concatenate([[lo, hi], np.log(lam[lam > 0])]))
    with warnings.catch_warnings():  # quad's notes on peaky integrands: the tests hold
        # the result to the Gramian's to 1e-8
        warnings.simplefilter("ignore", IntegrationWarning)
        total = sum(
            quad(lambda s: _gain2(a, b, c, d, np.exp(s)) * np.exp(s), e0, e1, limit=200)[0]
            for e0, e1 in zip(edges[:-1], edges[1:], strict=True)
        )
    # the tail below e^lo: |G(0)|^2 w
    total += _gain2(a, b, c, d, 0.0) * np.exp(lo)
    return float(np.sqrt(total / np.pi))


def h2_norm_impulse(sys, *, n: int = 4000) -> float:
    """H2 norm by the impulse response's energy: the response ``C e^{A t} B`` on a
    geometric time grid of ``n`` points from a hundredth of the fastest time constant
    to 40 of the slowest (exact matrix exponentials per step), its square integrated
    by the trapezoidal rule (in ``log t`` the grid is uniform, which suits responses
    that decay on many time scales)."""
    from scipy.linalg import expm

    a, b, c, d = _abcd(sys)
    _stable(a, "h2_norm_impulse")
    if np.any(d):
        return float("inf")
    lam = np.linalg.eigvals(a).real
    t = np.concatenate([[0.0], np.geomspace(0.01 / np.max(-lam), 40.0 / np.min(-lam), n)])
    x = b.copy()
    e = np.empty(t.size)
    e[0] = float(np.sum((c @ x) ** 2))
    for k in range(1, t.size):
        x = expm(a * (t[k] - t[k - 1])) @ x
        e[k] = float(np.sum((c @ x) ** 2))
    return float(np.sqrt(np.trapezoid(e, t)))


def hinf_norm(sys, *, points: int = 2000) -> tuple[float, float]:
    """Peak singular value over frequency and where it is: ``(norm, w_peak [rad/s])``."""
    from scipy.optimize import minimize_scalar

    a, b, c, d = _abcd(sys)
    _stable(a, "hinf_norm")
    n = a.shape[0]

    def sigma(logw: float) -> float:
        w = np.exp(logw)
        g = c @ np.linalg.solve(1j * w * np.eye(n) - a, b) + d
        return float(np.linalg.svd(g, compute_uv=False)[0])

    lam = np.abs(np.linalg.eigvals(a)) if n else np.array([1.0])
    grid = np.linspace(np.log(max(lam.min(), 1e-9)) - 5, np.log(max(lam.max(), 1e-9)) + 5, points)
    vals = np.array([sigma(s) for s in grid])
    k = int(np.argmax(vals))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, points - 1)]
    best = minimize_scalar(lambda s: -sigma(s), bounds=(lo, hi), method="bounded")
    # candidates: the refined peak, the grid's, and the gain at DC (a peak at w = 0,
    # which no point of a logarithmic grid reaches)
    dc = float(np.linalg.svd(d - c @ np.linalg.solve(a, b), compute_uv=False)[0]) if n else 0.0
    peak, w_at = max((-best.fun, np.exp(best.x)), (vals[k], np.exp(grid[k])), (dc, 0.0))
    return float(peak), float(w_at)
