"""Calibration of the parameters the paper leaves out, against as few numbers as they need.

Fitted (``role: calibrated``), five parameters on five published numbers:

* ``w_activation`` (the feathers' activation threshold) from the forces at 35 and
  25 m/s: the model is linear above the threshold, so each peak is a gain times
  (gust - threshold), and the ratio of the two forces fixes the threshold;
* ``K_ctl`` (the local controller's gain) from the force at 25 m/s;
* ``flap_arm`` (flap displacement -> angle) from the angle at 25 m/s;
* ``c_aero_wing`` (the wing's gust-to-force factor) from the force without GMS:
  in steady state the wing is at rest, so the force is ``c_aero_wing * gust``;
* ``k_root`` (the flapping drive's root stiffness) from the displacement without GMS.

Everything else is predicted. A flap's gust-to-force factor is not free: each
of the 16 feathers carries 1/16 of the patch's area share of the wing's factor,
so the wing with GMS carries the same gust load as the wing without it until
the feathers open.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from scipy.optimize import brentq

from ..errors import GustwingError
from ..models import ParameterSet, default_parameters, wing
from ._paper import published
from ._scenarios import feather_response, feather_statespace
from ._threads import one_blas_thread

__all__ = ["Calibration", "calibrate", "CALIBRATED_IDS"]

#: Published numbers the calibration fits.
CALIBRATED_IDS = (
    "fig12.force.feather1",
    "fig12.force.feather4",
    "fig14.angle.feather4",
    "table1.force.without_gms",
    "table1.displacement.without_gms",
)
_GUST = 25.0


@dataclass(frozen=True)
class Calibration:
    """Fitted parameter values and the published numbers they were fitted to.

    Attributes
    ----------
    values : mapping of str to float
        Parameter name -> fitted value (SI).
    fitted_to : mapping of str to tuple of str
        Parameter name -> ids of the published numbers it was fitted to.
    params : ParameterSet
        The full parameter set with the fitted values (``source = "calibrated"``).
    """

    values: MappingProxyType
    fitted_to: MappingProxyType
    params: ParameterSet = field(repr=False)

    def to_toml(self) -> str:
        """A parameters file (``--params``) with the fitted values."""
        lines = [
            "# Written by `gustwing calibrate`: the parameters the paper leaves out,",
            "# fitted to the published numbers named in each description.",
        ]
        for name, v in self.values.items():
            p = self.params.get(name)
            lines.append(
                f'{name} = {{ value = {v!r}, unit = "{p.unit}", source = "calibrated", '
                f'description = "fitted to {", ".join(self.fitted_to[name])}" }}'
            )
        return "\n".join(lines) + "\n"


def _wing_steady(ps: ParameterSet, gust: float) -> tuple[float, float]:
    ss = wing(params=ps).build().statespace().subsystem(["gust"], ["z", "F"])
    y = -ss.C @ np.linalg.solve(ss.A, ss.B[:, 0] * gust) + ss.D[:, 0] * gust
    return float(y[0]), float(y[1])


#: Geometric steps (x1.5 from 1e-3 A/V) to bracket the controller gain: up to 1e4 A/V.
_MAX_BRACKET_STEPS = 40


def _root(f, bracket: tuple[float, float], *, xtol: float, rtol: float, what: str) -> float:
    """Brent's root of ``f`` in ``bracket``, or a GustwingError saying what was sought.

    The start values (``--set``, ``--params``) may move the target out of the
    bracket (brentq: ValueError) or make ``f`` NaN; say which fit and what was reached.
    """
    lo, hi = bracket
    f_lo, f_hi = f(lo), f(hi)
    if not (np.isfinite(f_lo) and np.isfinite(f_hi)) or f_lo * f_hi > 0:
        raise GustwingError(
            f"calibrate: cannot fit {what}: between {lo:.3g} and {hi:.3g} the miss goes from "
            f"{f_lo:.3g} to {f_hi:.3g} and never crosses zero; check the starting parameters "
            "(--set, --params)"
        )
    try:
        x, info = brentq(f, lo, hi, xtol=xtol, rtol=rtol, full_output=True, disp=False)
    except (ValueError, ArithmeticError) as exc:  # f turned NaN or overflowed inside
        raise GustwingError(f"calibrate: cannot fit {what}: {exc}") from None
    if not info.converged:
        raise GustwingError(
            f"calibrate: fitting {what} did not converge: Brent's method stopped after "
            f"{info.iterations} iterations at {x:.6g} ({info.flag})"
        )
    return float(x)


@one_blas_thread
def calibrate(params: ParameterSet | None = None) -> Calibration:
    """Fit the five unspecified parameters (see the module docstring).

    Raises
    ------
    GustwingError
        If a target cannot be reached (for example the controller gain that the
        force needs would make the feather unstable).
    """
    ps = params or default_parameters()
    # Wing: steady force c * w; displacement by the root stiffness.
    c_w = published("table1.force.without_gms").paper / _GUST
    ps = ps.updated({"c_aero_wing": c_w}, source="calibrated")
    z_target = published("table1.displacement.without_gms").paper
    k_root = _root(
        lambda k: _wing_steady(ps.updated({"k_root": k}), _GUST)[0] - z_target,
        (1e-3, 1e4),
        xtol=1e-14,
        rtol=1e-12,
        what=f"the root stiffness k_root [N m/rad] of the wing (displacement {z_target} m "
        f"at {_GUST} m/s)",
    )
    ps = ps.updated({"k_root": k_root}, source="calibrated")
    f35, f25 = published("fig12.force.feather1").paper, published("fig12.force.feather4").paper
    theta25 = published("fig14.angle.feather4").paper
    # Threshold: F = g (w - w0) at 35 and 25 m/s.
    w0 = (f35 * 25.0 - f25 * 35.0) / (f35 - f25)
    ps = ps.updated({"w_activation": w0}, source="calibrated")

    def peak_force(k: float) -> float:
        p = ps.updated({"K_ctl": k})
        ss = feather_statespace(p, "feather4")
        if np.linalg.eigvals(ss.A).real.max() >= 0:
            return np.inf
        return feather_response(p, "feather4", _GUST, ss).peak("F_flap")

    # The peak force grows with the gain until the positive feedback through the
    # PZT makes the feather unstable: step up geometrically, then bracket.
    lo, hi, pf = 0.0, 1e-3, 0.0
    for step in range(_MAX_BRACKET_STEPS + 1):
        if step == _MAX_BRACKET_STEPS:  # the gain does not move the force (K_amp = 0, ...)
            raise GustwingError(
                f"calibrate: cannot fit the controller gain K_ctl of feather4: the peak force "
                f"at 25 m/s stays at {pf:.3g} N up to K_ctl = {lo:.3g} A/V ({step} steps), "
                f"short of the published {f25} N; check the starting parameters"
            )
        pf = peak_force(hi)
        if not np.isfinite(pf):
            raise GustwingError(
                f"calibrate: the force of {f25} N at 25 m/s needs a controller gain beyond the "
                f"feather's stability limit (K_ctl < {hi:.3g} A/V reaches only "
                f"{peak_force(lo) if lo else 0.0:.3g} N)"
            )
        if pf >= f25:
            break
        lo, hi = hi, hi * 1.5
    k_ctl = _root(
        lambda k: peak_force(k) - f25,
        (lo, hi),
        xtol=1e-12,
        rtol=1e-10,
        what=f"the controller gain K_ctl [A/V] of feather4 (peak force {f25} N at 25 m/s)",
    )
    ps = ps.updated({"K_ctl": k_ctl}, source="calibrated")
    # Arm: the angle is displacement / arm, so it scales as 1/arm.
    theta = feather_response(ps, "feather4", _GUST).peak("theta")
    arm = ps["flap_arm"] * theta / theta25
    ps = ps.updated({"flap_arm": arm}, source="calibrated")
    values = {
        "w_activation": w0,
        "K_ctl": k_ctl,
        "flap_arm": arm,
        "c_aero_wing": c_w,
        "k_root": k_root,
    }
    fitted = {
        "w_activation": ("fig12.force.feather1", "fig12.force.feather4"),
        "K_ctl": ("fig12.force.feather4",),
        "flap_arm": ("fig14.angle.feather4",),
        "c_aero_wing": ("table1.force.without_gms",),
        "k_root": ("table1.displacement.without_gms",),
    }
    return Calibration(MappingProxyType(values), MappingProxyType(fitted), ps)
