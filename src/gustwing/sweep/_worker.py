"""Cases of a sweep, on a worker: simulate each and reduce it to its row."""

from __future__ import annotations

import time
from functools import lru_cache
from typing import Any

import numpy as np

from ._cases import Case
from ._inputs_outputs import TRIM
from ._recipe import SEED, Recipe, SweepSpec, _substitute, exceed_column


@lru_cache(maxsize=16)
def _system(
    model: str, options: tuple, params: tuple, controller: str = ""
) -> tuple[Any, dict[str, float], Any]:
    """The system to simulate for one parameter set, its constant sources, and its
    trim (None unless the built-in starts from one): cached per worker process.
    With a ``controller`` (a design's JSON) the system is the model with it closed
    around, its coils limited by this parameter set's ``i_max`` and ``F_max``."""
    from ..models import BUILTINS, builtin
    from ..models._params import default_parameters

    # a parameter file only overrides defaults, so ``params`` names no others
    ps = default_parameters().updated(dict(params), source="sweep")
    built = builtin(model, ps, **dict(options)).build()
    if controller:
        import json

        from ..control import actuator_limits, controlled

        joined = controlled(built, json.loads(controller), limits=actuator_limits(ps))
        tr = None
        if BUILTINS[model].trimmed:
            from ..flight import trim

            tr = trim(built)
        return joined, {}, tr  # a Model binds its constant sources itself
    if built.is_linear:
        return built.statespace(), dict(built.fixed_inputs), None
    if BUILTINS[model].trimmed:
        from ..flight import trim

        return built, {}, trim(built)
    return built, {}, None


@lru_cache(maxsize=256)
def _fixed_signal(spec: str | float, name: str):
    """A signal whose spec has no ``{seed}``: the same in every case, so cached."""
    from ..simulate import as_signal

    return as_signal(spec, name)


def _signals(recipe: Recipe, seed: int | None) -> dict[str, Any]:
    """Each input's signal for one case; a spec shared by several inputs is built once.

    Seeded signals (a turbulence record can be megabytes) are not kept past the case.
    """
    from ..simulate import as_signal

    built: dict[str | float, Any] = {}
    out = {}
    for name, spec in recipe.inputs:
        if spec == TRIM:
            continue  # the trim's value, set by run_case
        if not (isinstance(spec, str) and SEED in spec):
            out[name] = _fixed_signal(spec, name)
            continue
        text = _substitute(spec, seed)
        if text not in built:
            built[text] = as_signal(text, name)
        out[name] = built[text]
    return out


def run_case(recipe: Recipe, case: Case) -> dict[str, Any]:
    """Simulate one case and return its row (the columns of :func:`schema`).

    Runs on a worker: the state space is cached there per parameter set.
    """
    from ..simulate import Constant, simulate

    start = time.perf_counter()
    params = dict(recipe.base)
    params.update(case.parameters)
    system, fixed, tr = _system(
        recipe.model, recipe.options, tuple(sorted(params.items())), recipe.controller
    )
    inputs = _signals(recipe, case.seed)
    inputs.update({n: Constant(float(v)) for n, v in fixed.items()})
    x0 = None
    if tr is not None:
        from ..gusts import delayed, penetration_delays

        # from the trim; each gust input meets the frozen gust at its own place
        x0 = dict(tr.state)
        held = {n for n, v in recipe.inputs if v == TRIM}
        inputs.update({n: Constant(tr.inputs[n]) for n in held if n in system.inputs})
        for n, tau in penetration_delays(system.inputs, system.parameters, tr.V).items():
            if tau and n not in held:
                inputs[n] = delayed(inputs[n], tau)
        if "flap.env_acc" in system.inputs:  # the flapping drive's start, unless given
            from ..flight._flapping import drive_start

            states, drive, _ = drive_start(system.parameters, recipe.schedule, recipe.gating)
            x0.update(states)
            inputs.update({n: v for n, v in drive.items() if n in held})
    res = simulate(
        system,
        inputs,
        t_end=recipe.t_end,
        dt=recipe.dt,
        method=recipe.method,
        x0=x0,
        rtol=recipe.rtol,
        atol=recipe.atol,
    )
    row: dict[str, Any] = {"case_id": case.case_id, "seed": case.seed}
    row.update(case.parameters)
    row.update(statistics(recipe, res))
    row["elapsed_s"] = time.perf_counter() - start
    return row


def run_cases(
    recipe: Recipe, cases: tuple[Case, ...]
) -> tuple[list[dict[str, Any]], tuple[Case, BaseException] | None]:
    """Run a batch of cases on one worker: their rows, and the first failure if any.

    One task per batch rather than per case: the worker builds (and compiles) the
    model once for all of them, and the scheduler's per-task overhead is paid once.
    The cases before a failure keep their rows, so nothing finished is lost.
    """
    rows = []
    for case in cases:
        try:
            rows.append(run_case(recipe, case))
        except Exception as err:  # reported by the client, naming the case
            return rows, (case, err)
    return rows, None


def statistics(recipe: Recipe, result) -> dict[str, Any]:
    """The statistics ``recipe`` keeps, of a :class:`~gustwing.simulate.SimulationResult`.

    ``peak``: max |y| over the time grid; ``rms``: sqrt(mean(y**2)) over the
    grid's samples; ``exceed>L``: how many times |y| rises above L (an
    excursion already above L at t = 0 counts); ``history``: y itself.
    """
    exceed = dict(recipe.exceed)
    out: dict[str, Any] = {}
    for o in recipe.outputs:
        y = np.asarray(result[o], dtype=float)
        a = np.abs(y)
        if recipe.peak:
            out[f"{o}:peak"] = float(a.max())
        if recipe.rms:
            out[f"{o}:rms"] = float(np.sqrt(np.mean(y * y)))
        for lv in exceed.get(o, ()):
            above = a > lv
            out[exceed_column(o, lv)] = int(above[0]) + int(
                np.count_nonzero(above[1:] & ~above[:-1])
            )
        if recipe.history:
            out[f"{o}:history"] = y.tolist()
    return out


def schema(spec: SweepSpec):
    """The Arrow schema of a row (every part file has exactly this one)."""
    import pyarrow as pa

    fields = [pa.field("case_id", pa.string(), nullable=False), pa.field("seed", pa.int64())]
    fields += [pa.field(p, pa.float64()) for p in spec.swept]
    for c in spec.recipe.columns():
        kind = c.rpartition(":")[2]
        if kind.startswith("exceed>"):
            fields.append(pa.field(c, pa.int64()))
        elif kind == "history":
            fields.append(pa.field(c, pa.list_(pa.float64())))
        else:
            fields.append(pa.field(c, pa.float64()))
    fields.append(pa.field("elapsed_s", pa.float64()))
    return pa.schema(fields)
