"""Pinned-free Euler-Bernoulli beam: frequency equation, mode shapes, modal values.

Eq. (10) of the paper, ``tanh(bl) - tan(bl) = 0``, has the roots 3.926602,
7.068583, 10.210176, 13.351769, ... -> (4n + 1) pi / 4; the paper rounds them.
Eq. (11) as printed does not satisfy the pinned-free boundary conditions (it
vanishes at ``x = l`` but its shear force at ``x = 0`` is not zero); the mode
shape of a beam pinned at ``x = 0`` and free at ``x = l`` is

    Y_n(x) = sin(b_n x) + (sin(b_n l) / sinh(b_n l)) sinh(b_n x),

and the rigid-body mode is ``Y_0(x) = x`` (rotation about the pin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "pinned_free_roots",
    "mode_shape",
    "mode_shape_printed",
    "BeamModes",
    "beam_modes",
]


def pinned_free_roots(n: int) -> np.ndarray:
    """The first ``n`` positive roots of ``tanh(x) - tan(x) = 0`` (dimensionless ``b l``).

    Each root lies in ``(k pi, k pi + pi/2)`` (k = 1, 2, ...), where ``tan`` runs from
    0 to +inf and ``tanh`` < 1, so a bracketing solver (Brent) finds it to machine
    precision.
    """
    from scipy.optimize import brentq  # here: building the other models needs no SciPy

    if n < 0:
        raise ValueError(f"pinned_free_roots: n must be >= 0, found {n}")
    roots = []
    for k in range(1, n + 1):
        lo, hi = k * np.pi + 1e-9, k * np.pi + np.pi / 2 - 1e-9
        roots.append(brentq(lambda x: np.tanh(x) - np.tan(x), lo, hi, xtol=1e-14, rtol=1e-15))
    return np.array(roots)


def mode_shape(bl: float, length: float, x):
    """Pinned-free mode shape ``Y(x)`` for root ``bl`` (unnormalised, ``Y`` of order 1)."""
    b = bl / length
    x = np.asarray(x, dtype=float)
    return np.sin(b * x) + np.sin(bl) / np.sinh(bl) * np.sinh(b * x)


def mode_shape_printed(bl: float, length: float, x):
    """Eq. (11) exactly as printed (kept to show that it is not the pinned-free shape)."""
    b = bl / length
    x = np.asarray(x, dtype=float)
    return (np.sinh(bl) + np.sin(bl)) * (np.cosh(b * x) + np.cos(b * x)) - (
        np.cosh(bl) + np.cos(bl)
    ) * (np.sinh(b * x) + np.sin(b * x))


@dataclass(frozen=True)
class BeamModes:
    """Modal values of a uniform pinned-free beam.

    Attributes
    ----------
    bl : ndarray
        Roots ``b_n l`` of Eq. (10).
    omega : ndarray
        Natural frequencies [rad/s], ``(b_n l)^2 sqrt(EI / (rho A l^4))``.
    mass : ndarray
        Modal masses [kg], ``int rho A Y_n^2 dx`` (shapes scaled so ``Y_n(l) = 1``).
    stiffness : ndarray
        Modal stiffnesses [N/m], ``omega_n^2 * mass_n``.
    phi : ndarray
        Mode-shape values at the force point ``Y_n(x_force)``: the moduli of the
        modal transformers.
    J_root : float
        Rigid-mode inertia about the pin [kg m^2], ``rho A l^3 / 3``.
    lever : float
        Rigid-mode transformer: the force point's distance from the pin [m].
    """

    bl: np.ndarray
    omega: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    phi: np.ndarray
    J_root: float
    lever: float


def beam_modes(
    n_modes: int,
    EI: float,
    rhoA: float,
    length: float,  # noqa: N803
    x_force: float,
) -> BeamModes:
    """Modal values of ``n_modes`` elastic modes of a uniform pinned-free beam.

    Parameters
    ----------
    n_modes : int
    EI : float
        Flexural rigidity [N m^2].
    rhoA : float
        Mass per unit length [kg/m].
    length : float
        Span [m].
    x_force : float
        Position of the point force from the pin [m], ``0 <= x_force <= length``.
    """
    from scipy.integrate import quad  # here: building the other models needs no SciPy

    for name, v in (("EI", EI), ("rhoA", rhoA), ("length", length)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"beam_modes: {name} must be a positive number, found {v}")
    if not 0.0 <= x_force <= length:
        raise ValueError(f"beam_modes: x_force must lie in [0, {length}], found {x_force}")
    bl = pinned_free_roots(n_modes)
    omega = bl**2 * np.sqrt(EI / (rhoA * length**4))
    mass, phi = [], []
    for r in bl:
        tip = float(mode_shape(r, length, length))
        m = quad(
            lambda x, r=r, tip=tip: (mode_shape(r, length, x) / tip) ** 2,
            0.0,
            length,
            epsabs=1e-13,
            epsrel=1e-12,
            limit=200,
        )[0]
        mass.append(rhoA * m)
        phi.append(float(mode_shape(r, length, x_force)) / tip)
    mass = np.array(mass)
    return BeamModes(
        bl, omega, mass, omega**2 * mass, np.array(phi), rhoA * length**3 / 3.0, float(x_force)
    )
