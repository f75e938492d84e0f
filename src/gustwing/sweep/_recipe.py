"""What a sweep specification holds once checked: the recipe and the cases."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Any

from ._cases import Case

SEED = "{seed}"


@dataclass(frozen=True)
class Recipe:
    """How every case of a sweep is computed (sent to the workers with each case).

    Attributes
    ----------
    model : str
        Built-in model name (see :data:`gustwing.models.BUILTINS`).
    options : tuple of (str, value)
        Options of the built-in (``n_feathers``, ``n_modes``, ``modal``).
    base : tuple of (str, float)
        Every parameter's value before a case's own values are applied: the
        defaults, then ``parameter_files``, then the fixed values of ``[parameters]``.
    inputs : tuple of (str, str or float)
        Each model input and its signal spec; ``{seed}`` stands for the case's seed.
    t_end, dt : float
        Simulated time and output step (s).
    method : str
        Simulation method (see :func:`gustwing.simulate.simulate`).
    outputs : tuple of str
        Outputs whose statistics are kept.
    peak, rms, history : bool
        Keep ``max |y|``, the RMS of ``y``, and the whole time history.
    exceed : tuple of (str, tuple of float)
        Per output, the levels whose exceedances are counted.
    schedule, gating : str
        The flapping uav's flap-glide schedule (empty: the full beat from t = 0) and
        the GMS's gating (see :func:`gustwing.flight.drive_start`).
    rtol, atol : float or None
        The solver's tolerances (those of :func:`gustwing.simulate.simulate` by default).
    controller : str
        A designed controller closed around the model in every case, as JSON (the
        loop's part of a ``design.json``: :func:`gustwing.control._loop.loop_part`),
        its coils limited by the case's ``i_max`` and ``F_max``; empty: none.
    """

    model: str
    options: tuple[tuple[str, Any], ...]
    base: tuple[tuple[str, float], ...]
    inputs: tuple[tuple[str, str | float], ...]
    t_end: float
    dt: float
    method: str
    outputs: tuple[str, ...]
    peak: bool
    rms: bool
    exceed: tuple[tuple[str, tuple[float, ...]], ...]
    history: bool
    schedule: str = ""
    gating: str = "gated"
    rtol: float | None = None
    atol: float | None = None
    controller: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The recipe as plain JSON-able data (what ``sweep.json`` records)."""
        return {
            "model": self.model,
            "options": dict(self.options),
            "parameters": dict(self.base),
            "inputs": dict(self.inputs),
            "t_end": self.t_end,
            "dt": self.dt,
            "method": self.method,
            "outputs": list(self.outputs),
            "peak": self.peak,
            "rms": self.rms,
            "exceed": {o: list(v) for o, v in self.exceed},
            "history": self.history,
            # always, null for the method's default: a uav folder from before etd was
            # the default (CVODES at 1e-8, no key) is not resumed with etd's cases
            "rtol": self.rtol,
            "atol": self.atol,
            # only when set: the fingerprints of earlier sweeps stay what they were
            **({"schedule": self.schedule} if self.schedule else {}),
            **({"gating": self.gating} if self.gating != "gated" else {}),
            **({"controller": json.loads(self.controller)} if self.controller else {}),
        }

    @property
    def fingerprint(self) -> str:
        """A short hash of :meth:`to_dict`: equal for equal recipes."""
        text = json.dumps(self.to_dict(), sort_keys=True, allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def seeded(self) -> bool:
        """True if some input's spec contains ``{seed}``."""
        return any(isinstance(s, str) and SEED in s for _, s in self.inputs)

    def columns(self) -> list[str]:
        """Names of the statistics columns of a row, in order."""
        exceed = dict(self.exceed)
        cols = []
        for o in self.outputs:
            if self.peak:
                cols.append(f"{o}:peak")
            if self.rms:
                cols.append(f"{o}:rms")
            cols += [exceed_column(o, lv) for lv in exceed.get(o, ())]
            if self.history:
                cols.append(f"{o}:history")
        return cols


def exceed_column(output: str, level: float) -> str:
    """Column name of the exceedance count of ``output`` above ``level``."""
    return f"{output}:exceed>{float(level)!r}"


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, checked sweep specification.

    Attributes
    ----------
    source : str
        The file it was read from (or a label), prefixed to error messages.
    recipe : Recipe
        How each case is computed.
    swept : tuple of str
        The swept parameters (columns of the results), in spec order.
    cases : tuple of Case
        Every case: grid x samples x seeds, in that nesting order.
    text : str or None
        The specification's TOML text, if it came from a file.
    """

    source: str
    recipe: Recipe
    swept: tuple[str, ...]
    cases: tuple[Case, ...]
    text: str | None = None

    def __len__(self) -> int:
        return len(self.cases)


def _substitute(spec: str | float, seed: int | None) -> str | float:
    """``spec`` with ``{seed}`` replaced by ``seed``."""
    if isinstance(spec, str) and seed is not None:
        return spec.replace(SEED, str(seed))
    return spec
