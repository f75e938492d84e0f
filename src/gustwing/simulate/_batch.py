"""A batch of simulations of one model in one call: :func:`simulate_batch`.

Every case of a batch shares the model's structure, so its compiled functions
(:meth:`gustwing.bondgraph.Model.compiled`) are built once; the cases differ in
their inputs, initial states and parameter values. On a machine with several
cores the cases are shared among worker processes forked from this one: a
worker inherits the model already built and compiled, so it starts at once and
nothing but the case's index and its result crosses between processes. Where
``fork`` does not exist (Windows) or one worker is asked for, the cases run one
after another in this process.
"""

from __future__ import annotations

import copy
import dataclasses
import multiprocessing
import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from .._budget import check_allocation
from ..errors import InputError
from ._result import SimulationResult
from ._simulate import _describe, _grid, simulate

__all__ = ["simulate_batch"]

_CASE_KEYS = ("inputs", "x0", "parameters")
# what a forked worker reads: set by the parent just before it forks
_JOB: dict[str, Any] = {}


def _case(case: Any, k: int) -> dict[str, Any]:
    if not isinstance(case, Mapping):
        raise InputError(
            f"simulate_batch: case {k} must be a mapping with keys {', '.join(_CASE_KEYS)}, "
            f"found {type(case).__name__}"
        )
    unknown = [str(key) for key in case if key not in _CASE_KEYS]
    if unknown:
        raise InputError(
            f"simulate_batch: case {k} has unknown key(s) {', '.join(unknown)}; "
            f"expected {', '.join(_CASE_KEYS)}"
        )
    return dict(case)


def _systems(system: Any, cases: list[dict[str, Any]]) -> list[Any]:
    """The system of each case: one build per distinct parameter set."""
    from ..bondgraph import BondGraph

    if not any(c.get("parameters") for c in cases):
        built = system.build() if isinstance(system, BondGraph) else system
        return [built] * len(cases)
    if not isinstance(system, BondGraph):
        raise InputError(
            "simulate_batch: cases with 'parameters' need the model's BondGraph (the "
            f"builder, to build each parameter set), found {type(system).__name__}"
        )
    out, by_params = [], {}
    for k, c in enumerate(cases):
        params = c.get("parameters") or {}
        if not isinstance(params, Mapping):
            raise InputError(
                f"simulate_batch: case {k} 'parameters' must map names to numbers, "
                f"found {type(params).__name__}"
            )
        key = tuple(sorted((str(n), float(v)) for n, v in params.items()))
        if key not in by_params:
            bg = copy.deepcopy(system)
            for name, value in key:
                if name not in bg.parameters:
                    raise InputError(
                        f"simulate_batch: case {k}: unknown parameter '{name}'; the model's "
                        f"parameters are: {', '.join(bg.parameters) or '(none)'}"
                    )
                bg.parameters[name] = dataclasses.replace(
                    bg.parameters[name], value=value, source="batch"
                )
            # the structure is the same, so this reuses the compiled functions
            by_params[key] = bg.build()
        out.append(by_params[key])
    return out


def _run(k: int) -> SimulationResult:
    c = _JOB["cases"][k]
    return simulate(_JOB["systems"][k], c.get("inputs"), x0=c.get("x0"), **_JOB["options"])


def simulate_batch(
    system: Any,
    cases: Sequence[Mapping[str, Any]],
    *,
    t_end: float,
    dt: float,
    method: str = "auto",
    rtol: float | None = None,
    atol: float | None = None,
    workers: int | None = None,
) -> list[SimulationResult]:
    """Simulate the cases of one model, in parallel where the machine allows.

    Parameters
    ----------
    system : Model, StateSpace or BondGraph
        The model. A :class:`~gustwing.bondgraph.BondGraph` (the builder) is
        needed only if cases change parameters.
    cases : sequence of mapping
        One mapping per case with the keys ``inputs`` (as for
        :func:`~gustwing.simulate.simulate`), optionally ``x0`` and
        ``parameters`` (name -> value, SI units).
    t_end, dt : float
        End time and output step (s), the same for every case.
    method, rtol, atol
        As for :func:`~gustwing.simulate.simulate`.
    workers : int, optional
        Worker processes; default the machine's cores (at most one per case).

    Returns
    -------
    list of SimulationResult
        In the order of ``cases``.

    Raises
    ------
    InputError
        A malformed case, an unknown parameter, a bad ``workers``, or a batch
        whose results exceed the memory budget.
    ModelError
        A case's simulation failed (the first such case, in order).
    """
    if isinstance(cases, Mapping) or not isinstance(cases, Sequence):
        raise InputError(
            f"simulate_batch: cases must be a sequence of mappings, found {type(cases).__name__}"
        )
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise InputError(f"simulate_batch: workers must be a whole number >= 1, found {workers!r}")
    todo = [_case(c, k) for k, c in enumerate(cases)]
    if not todo:
        return []
    systems = _systems(system, todo)
    # every case's result (t, states, outputs, inputs) comes back to this process
    _, states, ins, outs, _ = _describe(systems[0])
    check_allocation(
        f"simulate_batch of {len(todo)} cases",
        _grid(t_end, dt).size,
        1 + len(states) + len(outs) + len(ins),
        n_batch=len(todo),
        hint="use fewer cases per call or a larger dt",
    )
    options = {"t_end": t_end, "dt": dt, "method": method, "rtol": rtol, "atol": atol}
    n = min(workers or os.cpu_count() or 1, len(todo))
    for s in {id(x): x for x in systems}.values():  # compile before forking: workers inherit it
        if not getattr(s, "is_linear", True) and hasattr(s, "compiled"):
            s.compiled()
    _JOB.update(cases=todo, systems=systems, options=options)
    try:
        # the first case here: it builds what every case reuses (the integrator of
        # this grid and these inputs' layout), which forked workers then inherit
        first = _run(0)
        if n == 1 or len(todo) == 1 or "fork" not in multiprocessing.get_all_start_methods():
            return [first, *(_run(k) for k in range(1, len(todo)))]
        ctx = multiprocessing.get_context("fork")
        rest = range(1, len(todo))
        with ProcessPoolExecutor(max_workers=n, mp_context=ctx) as pool:
            chunk = max(1, len(rest) // (4 * n))
            return [first, *pool.map(_run, rest, chunksize=chunk)]
    finally:
        _JOB.clear()
