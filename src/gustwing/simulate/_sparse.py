"""Simulation of large sparse linear models (thousands of states).

Exact discretisation needs ``expm`` of a dense n x n matrix: O(n^3) time and
O(n^2) memory, out of reach at 8000 states. For large models we use the
trapezoidal rule (Tustin, Crank-Nicolson) on the sparse matrices:
``(I - h/2 A) x+ = (I + h/2 A) x + h/2 B (u + u+)``, A-stable (stiff modes are
damped, never amplified) and second-order accurate; ``I - h/2 A`` is factorised
once (SuperLU), so each step costs a sparse product and two triangular solves,
close to linear in the number of non-zeros.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from .._budget import check_allocation
from ..errors import InputError

__all__ = ["simulate_sparse"]


def simulate_sparse(
    A, B, C, D, u: np.ndarray, t: np.ndarray, x0: np.ndarray | None = None
) -> np.ndarray:
    """Outputs ``y`` (n_t x n_out) of a sparse LTI model by the trapezoidal rule.

    Parameters
    ----------
    A, B, C, D : sparse or dense matrices
    u : ndarray (n_t, n_in)
        Inputs at the times ``t`` (linear between samples).
    t : ndarray (n_t,)
        Uniform time grid [s].
    x0 : ndarray, optional
        Initial state (default zero).
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2 or not np.allclose(np.diff(t), t[1] - t[0], rtol=1e-9):
        raise InputError("simulate_sparse: t must be a uniform grid of at least 2 times")
    h = float(t[1] - t[0])
    A, B, C, D = (sp.csr_matrix(m) for m in (A, B, C, D))
    n = A.shape[0]
    u = np.asarray(u, dtype=float).reshape(t.size, -1)
    if u.shape[1] != B.shape[1]:
        raise InputError(f"simulate_sparse: u must have {B.shape[1]} columns, found {u.shape[1]}")
    eye = sp.identity(n, format="csc")
    lu = splu((eye - 0.5 * h * A).tocsc())
    Ap = (eye + 0.5 * h * A).tocsr()
    Bu = (B @ u.T).T * (0.5 * h)  # h/2 B u_k, all k at once
    # the states, then the outputs and their products
    check_allocation("simulate_sparse", t.size, n + 2 * C.shape[0], hint="use a larger step")
    x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).copy()
    X = np.empty((t.size, n))
    X[0] = x
    for k in range(t.size - 1):
        x = lu.solve(Ap @ x + Bu[k] + Bu[k + 1])
        X[k + 1] = x
    return (C @ X.T).T + (D @ u.T).T
