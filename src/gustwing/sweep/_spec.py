"""The sweep specification (``SPEC.toml``): what to vary, what to run, what to keep.

A sweep is a set of *cases*, each one simulation of a built-in model: the
Cartesian product of a parameter grid (and of random parameter samples) with a
range of input seeds (realisations of a random gust). Each case has a
``case_id``, a hash of its parameter values and seed, so a re-run of the same
specification finds the cases it has already done.

Everything about *how* a case is computed (model, options, fixed parameters,
input signals, time grid, outputs and statistics) is the :class:`Recipe`; it is
the same for every case, and a sweep folder only resumes a sweep with the same
recipe. *Which* cases there are may grow (more seeds, more grid values, more
samples) without redoing the ones already done.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ..errors import GustwingError, InputError
from ._cases import _OPTIONAL, DISTRIBUTIONS, Case, _cases, _normal_mass
from ._cases import case_id as case_id
from ._checks import _fail, _near, _number, _positive, _table, _what
from ._inputs_outputs import TRIM, _inputs, _key_of, _outputs
from ._recipe import SEED as SEED
from ._recipe import Recipe, SweepSpec, _substitute
from ._recipe import exceed_column as exceed_column

__all__ = ["Case", "Recipe", "SweepSpec", "load_spec", "parse_spec", "DISTRIBUTIONS"]

_TOP = (
    "model",
    "options",
    "parameter_files",
    "parameters",
    "samples",
    "seed",
    "inputs",
    "t_end",
    "dt",
    "method",
    "rtol",
    "atol",
    "schedule",
    "gating",
    "controller",
    "outputs",
)


def load_spec(
    path: str | os.PathLike,
    *,
    parameter_files: Iterable[str | os.PathLike] = (),
    set_values: Mapping[str, float] | None = None,
    options: Mapping[str, Any] | None = None,
) -> SweepSpec:
    """Read and check a sweep specification file.

    Parameters
    ----------
    path : str or path
        The ``SPEC.toml`` file; relative ``parameter_files`` in it are taken
        relative to its folder.
    parameter_files : iterable of paths, optional
        More parameter files, applied after the spec's own (``--params``).
    set_values : mapping of str to float, optional
        Fixed values applied last (``--set``); a swept parameter cannot be set.
    options : mapping, optional
        Model options that replace the spec's ``[options]`` (``--feathers`` ...);
        None values are ignored.

    Returns
    -------
    SweepSpec

    Raises
    ------
    InputError
        The file is missing or is not TOML, or any key is wrong; the message
        starts with the file name and names the key, what was expected and
        what was found.
    """
    src = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("sweep specification not found", src) from None
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read the sweep specification: {err}", src) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"TOML does not parse: {err}", src) from None
    spec = parse_spec(
        data,
        source=src,
        base_dir=Path(path).parent,
        parameter_files=parameter_files,
        set_values=set_values,
        options=options,
    )
    return SweepSpec(spec.source, spec.recipe, spec.swept, spec.cases, text)


def parse_spec(
    data: Mapping[str, Any],
    *,
    source: str = "sweep spec",
    base_dir: str | os.PathLike = ".",
    parameter_files: Iterable[str | os.PathLike] = (),
    set_values: Mapping[str, float] | None = None,
    options: Mapping[str, Any] | None = None,
) -> SweepSpec:
    """Check a sweep specification given as data (a parsed TOML document).

    See :func:`load_spec` for the parameters; ``source`` names the
    specification in error messages.
    """
    try:
        return _parse(data, source, Path(base_dir), parameter_files, set_values, options)
    except GustwingError as err:
        raise InputError(err.detail if err.source == source else str(err), source) from None


def _parse(data, source, base_dir, extra_files, set_values, option_overrides) -> SweepSpec:
    from ..models import BUILTINS, builtin, load_parameters

    if not isinstance(data, Mapping):
        raise InputError(f"expected a TOML table of keys, found {_what(data)}")
    unknown = [k for k in data if k not in _TOP]
    if unknown:
        raise _fail(
            unknown[0], f"unknown key; {_near(unknown[0], _TOP)}expected one of: " + ", ".join(_TOP)
        )

    # model and options
    if "model" not in data:
        raise _fail("model", "missing; expected a built-in model name: " + ", ".join(BUILTINS))
    model = data["model"]
    if not isinstance(model, str) or model not in BUILTINS:
        raise _fail(
            "model", f"expected a built-in model name ({', '.join(BUILTINS)}), found {_what(model)}"
        )
    opts = _table(data, "options")
    for k, v in (option_overrides or {}).items():
        if v is not None:
            opts[k] = v
    allowed = BUILTINS[model].options
    for k, v in opts.items():
        if k not in allowed:
            raise _fail(
                f"options.{k}",
                f"not an option of model '{model}'; expected "
                + (", ".join(allowed) if allowed else "no options"),
            )
        _check_option(k, v)

    # parameters: files, then fixed values; the grid and random ones per case
    files = data.get("parameter_files", [])
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        raise _fail("parameter_files", f"expected a list of file names, found {_what(files)}")
    paths = [Path(f) if Path(f).is_absolute() else base_dir / f for f in files]
    try:
        ps = load_parameters([*paths, *extra_files])
    except GustwingError as err:
        raise _fail("parameter_files", str(err)) from None
    params = _table(data, "parameters")
    fixed: dict[str, float] = {}
    grid: dict[str, list[float]] = {}
    random: dict[str, tuple[str, dict[str, float]]] = {}
    for name, value in params.items():
        key = f"parameters.{name}"
        if name not in ps:
            raise _fail(key, f"unknown parameter; {_near(name, ps)}known: " + ", ".join(sorted(ps)))
        if _number(value):
            fixed[name] = float(value)
        elif isinstance(value, list):
            grid[name] = _grid_values(key, value)
        elif isinstance(value, Mapping):
            random[name] = _distribution(key, value)
        else:
            raise _fail(
                key,
                "expected a number (fixed), a list of numbers (grid) or a table "
                f"{{ distribution = ..., ... }} (random), found {_what(value)}",
            )
    for name, value in (set_values or {}).items():
        if name in grid or name in random:
            raise _fail(f"parameters.{name}", "is swept by the spec and cannot also be set")
        fixed[name] = value
    try:
        ps = ps.updated(fixed, source="sweep spec")
    except GustwingError as err:
        raise _fail("parameters", err.detail) from None

    samples = data.get("samples")
    if random and samples is None:
        raise _fail(
            "samples",
            f"missing; random parameters ({', '.join(random)}) need the number of "
            "samples to draw, e.g. samples = 100",
        )
    if samples is not None:
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise _fail("samples", f"expected a whole number >= 1, found {_what(samples)}")
        if not random:
            raise _fail(
                "samples",
                "given, but no parameter is random; give one as "
                '{ distribution = "uniform", low = ..., high = ... }',
            )
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _fail("seed", f"expected a whole number >= 0, found {_what(seed)}")

    # the model, to check inputs and outputs by name
    try:
        built = builtin(model, ps, **opts).build()
    except GustwingError as err:
        key = "options" if opts and any(k in str(err) for k in opts) else "model"
        raise _fail(key, f"'{model}' does not build: {err}") from None

    controller, built = _controller(data, base_dir, built, ps)
    b = BUILTINS[model]
    inputs, seeds = _inputs(data, tuple(built.inputs), b.trimmed, b.trim_inputs)
    outs = _outputs(data, tuple(built.output_names))

    t_end = _positive(data, "t_end")
    dt = _positive(data, "dt")
    # the solver's tolerances (None: simulate's defaults for the method it takes)
    rtol = _positive(data, "rtol", "relative tolerance") if "rtol" in data else None
    atol = _positive(data, "atol", "absolute tolerance") if "atol" in data else None
    method = data.get("method", "auto")
    from ..simulate._simulate import _grid, _method

    try:
        # each case's result (t, states, outputs, inputs) must fit the memory budget
        cols = 1 + len(built.states) + len(built.output_names) + len(built.inputs)
        _grid(t_end, dt, cols, f"sweep: one case of {model}")
        method = _method(method)
    except GustwingError as err:
        key = "method" if "method" in str(err) else "t_end"
        raise _fail(key, err.detail.removeprefix("simulate: ")) from None
    if method == "exact" and not built.is_linear:
        raise _fail("method", f"'exact' needs a linear model; '{model}' is not")

    schedule, gating = _drive(data, built, ps, grid)
    recipe = Recipe(
        model=model,
        options=tuple(sorted(opts.items())),
        # a swept parameter's value comes with each case: not part of the recipe
        base=tuple((k, ps[k]) for k in ps if k not in grid and k not in random),
        inputs=inputs,
        t_end=t_end,
        dt=dt,
        method=method,
        outputs=outs["names"],
        rtol=rtol,
        atol=atol,
        schedule=schedule,
        gating=gating,
        controller=controller,
        peak=outs["peak"],
        rms=outs["rms"],
        exceed=outs["exceed"],
        history=outs["history"],
    )
    if recipe.seeded and seeds is None:
        raise _fail(
            "inputs.seeds",
            "missing; an input spec contains {seed}: give the seeds to draw, "
            "e.g. seeds = { count = 100, start = 0 }",
        )
    if seeds is not None and not recipe.seeded:
        raise _fail("inputs.seeds", "given, but no input spec contains {seed} to put them in")

    # check each signal once (with the first seed), naming the input
    from ..simulate import as_signal

    first = None if seeds is None else seeds[0]
    for name, s in inputs:
        if s == TRIM:
            continue  # held at the trim's value
        try:
            as_signal(_substitute(s, first), name)
        except GustwingError as err:
            raise _fail(f"inputs.{_key_of(data, name)}", str(err)) from None

    cases = _cases(grid, random, samples or 0, seed, seeds)
    return SweepSpec(source, recipe, (*grid, *random), cases)


def _check_option(k: str, v: Any) -> None:
    key = f"options.{k}"
    if k in ("n_feathers", "n_modes") and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
        raise _fail(key, f"expected a whole number >= 1, found {_what(v)}")
    if k == "modal" and v not in ("table2", "beam"):
        raise _fail(key, f"expected 'table2' or 'beam', found {_what(v)}")
    if k == "aero":
        from ..aero import AERO_MODELS

        if v not in AERO_MODELS:
            raise _fail(key, f"expected one of {', '.join(AERO_MODELS)}, found {_what(v)}")
    if k == "stall" and not isinstance(v, bool):
        raise _fail(key, f"expected true or false, found {_what(v)}")
    if not isinstance(v, bool | int | float | str):
        raise _fail(key, f"expected a number, a string or true/false, found {_what(v)}")


def _grid_values(key: str, value: list) -> list[float]:
    if not value:
        raise _fail(key, "expected a non-empty list of numbers, found an empty list")
    out = []
    for i, v in enumerate(value):
        if not _number(v):
            raise _fail(f"{key}[{i}]", f"expected a finite number, found {_what(v)}")
        if float(v) in out:
            raise _fail(f"{key}[{i}]", f"value {v!r} is in the list twice")
        out.append(float(v))
    return out


def _distribution(key: str, value: Mapping) -> tuple[str, dict[str, float]]:
    kind = value.get("distribution")
    if kind not in DISTRIBUTIONS:
        raise _fail(
            f"{key}.distribution",
            f"expected one of {', '.join(DISTRIBUTIONS)}, found {_what(kind)}",
        )
    needed = DISTRIBUTIONS[kind]
    allowed = needed + _OPTIONAL.get(kind, ())
    args: dict[str, float] = {}
    for k, v in value.items():
        if k == "distribution":
            continue
        if k not in allowed:
            raise _fail(
                f"{key}.{k}",
                f"unknown key for a {kind} distribution; expected " + ", ".join(allowed),
            )
        if not _number(v):
            raise _fail(f"{key}.{k}", f"expected a finite number, found {_what(v)}")
        args[k] = float(v)
    missing = [k for k in needed if k not in args]
    if missing:
        raise _fail(
            key, f"a {kind} distribution needs {', '.join(needed)}; missing " + ", ".join(missing)
        )
    if kind in ("uniform", "loguniform") and not args["low"] < args["high"]:
        raise _fail(
            key, f"expected low < high, found low = {args['low']!r}, high = {args['high']!r}"
        )
    if kind == "loguniform" and args["low"] <= 0:
        raise _fail(f"{key}.low", f"a loguniform distribution needs low > 0, found {args['low']!r}")
    if kind == "normal":
        if args["std"] <= 0:
            raise _fail(f"{key}.std", f"expected std > 0, found {args['std']!r}")
        lo, hi = args.get("low", -math.inf), args.get("high", math.inf)
        if not lo < hi:
            raise _fail(key, f"expected low < high, found low = {lo!r}, high = {hi!r}")
        # rejection sampling: the interval must hold a fair share of the mass
        if _normal_mass(args["mean"], args["std"], lo, hi) < 1e-3:
            raise _fail(
                key,
                f"[{lo!r}, {hi!r}] holds almost none of normal(mean = {args['mean']!r}, "
                f"std = {args['std']!r}); widen it",
            )
    return kind, args


def _controller(data: Mapping[str, Any], base_dir: Path, built, ps) -> tuple[str, Any]:
    """The ``controller`` key (a ``design.json`` from ``gustwing design``, relative to
    the spec's folder): the loop's part as JSON text, and the model with it closed."""
    if "controller" not in data:
        return "", built
    value = data["controller"]
    if not isinstance(value, str):
        raise _fail("controller", f"expected a design.json file name, found {_what(value)}")
    import json

    from ..control import actuator_limits, controlled, load_design
    from ..control._loop import check_parameters, loop_part

    path = Path(value) if Path(value).is_absolute() else base_dir / value
    try:
        rec = load_design(path)
        check_parameters(rec, built, value)
        joined = controlled(built, rec, limits=actuator_limits(ps))
    except GustwingError as err:
        raise _fail("controller", err.detail) from None
    return json.dumps(loop_part(rec), sort_keys=True), joined


def _drive(data: Mapping[str, Any], built, ps, grid: Mapping[str, Any]) -> tuple[str, str]:
    """The flapping uav's ``schedule`` and ``gating`` keys, checked."""
    schedule, gating = data.get("schedule", ""), data.get("gating", "gated")
    flapping = "flap.env_acc" in built.inputs
    for key, value in (("schedule", schedule), ("gating", gating)):
        if key in data and not flapping:
            raise _fail(key, "applies to the flapping uav (options: flapping = true)")
        if not isinstance(value, str):
            raise _fail(key, f"expected a string, found {type(value).__name__} {value!r}")
    from ..flight._flapping import check_gating, parse_schedule

    try:
        check_gating(gating)
    except GustwingError as err:
        raise _fail("gating", err.detail) from None
    if schedule:
        # with each ramp time a case can have (a swept flap_ramp's grid values too)
        ramps = {ps["flap_ramp"], *grid.get("flap_ramp", ())}
        try:
            for ramp in sorted(ramps):
                parse_schedule(schedule, ramp=ramp, gating=gating)
        except GustwingError as err:
            raise _fail("schedule", err.detail.removeprefix("--schedule: ")) from None
    return schedule, gating
