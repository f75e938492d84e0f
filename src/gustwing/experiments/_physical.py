"""Beyond the paper: Table 1's case and a CS-25 gust under physical aerodynamic loads.

The wing and the wing with GMS carry the unsteady lift (Küssner for the gust,
Wagner for the wing's motion) capped at stall, instead of the paper's source of
flow; the open feathers let their share of the gust through (bilinear, exact).
Simulated compiled, by CVODES with the exact sparse Jacobian (the models are
stiff: PZT circuits at 6e4 1/s); the 1-cosine gust and the latch force that
follows it reach the integrator as a first-order hold of their values at the
0.01 s output grid and at the gust's start and end (see
:mod:`gustwing.simulate._compiled`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..gusts import OneMinusCosine
from ..models import ParameterSet, builtin
from ..models._gms import flap_factor
from ..simulate import Signal, Step, simulate

__all__ = ["PhysicalRun", "physical_runs", "Latch", "CS25_H"]

CS25_H = 9.0  # gust gradient [m]: the shortest of CS 25.341, 9-107 m
T_END = 8.0
DT = 0.01


@dataclass(frozen=True)
class Latch:
    """Holding force of a closed feather under a time-varying gust: ``-c min(w(t), w0)``."""

    gust: Signal
    factor: float  # [N s/m]
    threshold: float  # [m/s]
    kind = "latch"

    @property
    def piecewise_constant(self) -> bool:
        return bool(self.gust.piecewise_constant)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return tuple(self.gust.breakpoints)

    def __call__(self, t):
        return -self.factor * np.minimum(
            np.asarray(self.gust(np.asarray(t, float))), self.threshold
        )


@dataclass(frozen=True, eq=False)
class PhysicalRun:
    """One run: the case, with or without GMS, and the wing's response."""

    case: str
    gms: bool
    t: np.ndarray
    z: np.ndarray  # [m]
    force: np.ndarray  # [N]

    @property
    def peak_z(self) -> float:
        return float(np.max(np.abs(self.z)))

    @property
    def peak_force(self) -> float:
        return float(np.max(np.abs(self.force)))


def _inputs(model, gust: Signal, ps: ParameterSet) -> dict:
    c_f = flap_factor(ps, "unsteady")
    out = {}
    for name in model.inputs:
        if name.endswith("F_latch"):
            out[name] = Latch(gust, c_f, ps["w_activation"])
        elif name.endswith("gust"):
            out[name] = gust
        else:
            out[name] = 0.0
    return out


def physical_runs(ps: ParameterSet) -> list[PhysicalRun]:
    """Table 1's 25 m/s step and a CS-25 1-cosine gust (H = 9 m), without and with GMS."""
    cases = {
        "step 25 m/s": Step(25.0),
        f"CS-25 1-cosine, H = {CS25_H:g} m": OneMinusCosine(H=CS25_H, V=ps["V_flight"]),
    }
    runs = []
    for case, gust in cases.items():
        for gms in (False, True):
            model = builtin("wing-gms" if gms else "wing", ps, aero="unsteady", stall=True).build()
            res = simulate(
                model,
                _inputs(model, gust, ps),
                t_end=T_END,
                dt=DT,
                method="cvodes",
                rtol=1e-6,
                atol=1e-9,
            )
            runs.append(PhysicalRun(case, gms, res.t, np.asarray(res["z"]), np.asarray(res["F"])))
    return runs
