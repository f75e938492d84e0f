"""The exponential integrators' matrix functions: ``e^{hA}``, ``h phi_1(hA)``, ``h phi_2(hA)``.

``phi_1(z) = (e^z - 1)/z`` and ``phi_2(z) = (e^z - 1 - z)/z^2`` (Hochbruck and
Ostermann, *Exponential integrators*, Acta Numerica 2010). In integral form, with
``P1 = h phi_1(hA) = int_0^h e^{sA} ds`` and ``Q = h P2 = h^2 phi_2(hA) = int_0^h
e^{(h-s)A} s ds``, doubling the step gives

    e^{2hA} = (e^{hA})^2,
    P1(2h)  = (I + e^{hA}) P1(h),
    Q(2h)   = (I + e^{hA}) Q(h) + h P1(h),

so all three follow, by scaling and squaring, from their Taylor series at a step
small enough that ``||hA|| <= 1/2`` (degree :data:`TAYLOR_DEGREE`: a truncation
of ``0.5^14/14! < 1e-15``), and every halving of the step on the way up is a
level an error-controlled integrator can use. For the 355-state uav at 0.01 s
(``||hA||_1`` about 2000: 12 doublings) this costs about 40 dense products of
355 x 355, 0.1-0.2 s on one core, against 1-2 s for SciPy's ``expm`` of the
3n x 3n augmented matrix that gives the same three blocks (5e-13 of the largest
entry on the uav, measured; ``tests/simulate/test_etd.py`` holds a stiff random
matrix to 1e-9).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["PhiLevel", "phi_levels"]

#: Degree of the Taylor series at the smallest step.
TAYLOR_DEGREE = 13
#: ``||hA||_1`` at the smallest step.
TAYLOR_NORM = 0.5


@dataclass(frozen=True)
class PhiLevel:
    """The matrix functions at one step ``h`` [s].

    Attributes
    ----------
    h : float
    E : numpy.ndarray
        ``e^{hA}``.
    P1 : numpy.ndarray
        ``h phi_1(hA)`` [s].
    P2 : numpy.ndarray
        ``h phi_2(hA)`` [s].
    """

    h: float
    E: np.ndarray
    P1: np.ndarray
    P2: np.ndarray


def phi_levels(A: np.ndarray, h: float, levels: int) -> list[PhiLevel]:  # noqa: N803
    """``[PhiLevel(h), PhiLevel(h/2), ..., PhiLevel(h/2**levels)]`` of the square ``A``.

    Parameters
    ----------
    A : numpy.ndarray
        ``(n, n)``, [1/s].
    h : float
        The largest step [s], > 0.
    levels : int
        How many halvings of it to return as well (>= 0).
    """
    A = np.asarray(A, dtype=float)  # noqa: N806
    n = A.shape[0]
    norm = float(np.abs(A).sum(axis=0).max()) * h if n else 0.0
    s = max(levels, math.ceil(math.log2(norm / TAYLOR_NORM)) if norm > TAYLOR_NORM else 0)
    h0 = h / 2.0**s
    Z = h0 * A  # noqa: N806
    eye = np.eye(n)
    # phi_k(Z) = sum_j Z^j / (j + k)!: the powers once, the three sums from them
    E, F1, F2 = eye.copy(), eye.copy(), eye / 2.0  # noqa: N806
    power = eye
    for j in range(1, TAYLOR_DEGREE + 1):
        power = power @ Z
        E += power / math.factorial(j)  # noqa: N806
        F1 += power / math.factorial(j + 1)  # noqa: N806
        F2 += power / math.factorial(j + 2)  # noqa: N806
    P1, Q = h0 * F1, h0 * h0 * F2  # noqa: N806
    out: list[PhiLevel] = []
    hh = h0
    for i in range(s + 1):
        if i >= s - levels:
            out.append(PhiLevel(hh, E, P1, Q / hh))
        if i == s:
            break
        IE = eye + E  # noqa: N806
        Q = IE @ Q + hh * P1  # noqa: N806
        P1 = IE @ P1  # noqa: N806
        E = E @ E  # noqa: N806
        hh *= 2.0
    return out[::-1]
