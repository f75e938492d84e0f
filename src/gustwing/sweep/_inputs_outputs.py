"""The ``[inputs]`` and ``[outputs]`` tables of a sweep specification."""

from __future__ import annotations

import fnmatch
from collections.abc import Mapping
from typing import Any

from ._cases import _MAX_CASES
from ._checks import _fail, _near, _number, _table, _what
from ._recipe import SEED

_OUTPUT_KEYS = ("names", "peak", "rms", "exceed", "history")


def _key_of(data: Mapping, name: str) -> str:
    """The key of ``[inputs]`` that gave model input ``name`` its spec."""
    ins = data.get("inputs", {})
    if name in ins:
        return name
    for k in ins:
        if k != "seeds" and fnmatch.fnmatchcase(name, k):
            return f'"{k}"' if any(c in k for c in "*?[.") else k
    return name


#: The spec of an input that a trimmed model holds at its trim value.
TRIM = "trim"


def _inputs(data: Mapping, names: tuple[str, ...], trimmed: bool = False, trim_inputs: tuple = ()):
    """Each model input's spec (exact names first, then patterns in file order), and the seeds.

    ``trimmed``: the model starts from its trim (the ``uav``), and an input given no
    spec is held at its trim value (the spec :data:`TRIM`); a pattern does not reach
    ``trim_inputs`` (what the trim solves for, ``delta_e``: only its own name sets it).
    """
    table = _table(data, "inputs")
    seeds = None
    if "seeds" in table:
        seeds = _seeds(table.pop("seeds"))
    for k, v in table.items():
        key = f"inputs.{k}"
        if isinstance(v, str):
            rest = v.replace(SEED, "")
            if "{" in rest or "}" in rest:
                raise _fail(key, f"the only placeholder a spec may hold is {{seed}}, found {v!r}")
        elif not _number(v):
            raise _fail(key, f"expected a signal spec string or a number, found {_what(v)}")
        if v == TRIM and not trimmed:
            raise _fail(key, "'trim' holds an input at its trim value; this model has no trim")
        pattern = any(c in k for c in "*?[")
        if not pattern and k not in names:
            raise _fail(
                key,
                f"not an input of the model; {_near(k, names)}its inputs are: "
                + (", ".join(names) or "(none)")
                + ' (patterns such as "feather*.gust" or "*" match several)',
            )
        if pattern and not fnmatch.filter(names, k):
            raise _fail(
                key,
                "the pattern matches no input of the model; its inputs are: " + ", ".join(names),
            )
    out = []
    for n in names:
        if n in table:
            out.append((n, table[n]))
            continue
        for k, v in table.items():
            if n in trim_inputs:
                break  # held at the trim unless named
            if fnmatch.fnmatchcase(n, k):
                out.append((n, v))
                break
    missing = [n for n in names if n not in dict(out)]
    if trimmed:
        out += [(n, TRIM) for n in missing]
        missing = []
    if missing:
        raise _fail(
            "inputs",
            f"no signal for input(s) {', '.join(missing)}; every input needs one "
            '(a number, a spec such as "step:1", or "*" = 0 for all the others)',
        )
    order = {n: i for i, n in enumerate(names)}
    out.sort(key=lambda nv: order[nv[0]])
    out_t = tuple((n, v if isinstance(v, str) else float(v)) for n, v in out)
    return out_t, seeds


def _seeds(value: Any) -> tuple[int, ...]:
    key = "inputs.seeds"
    if not isinstance(value, Mapping):
        raise _fail(key, f"expected a table {{ count = N, start = S }}, found {_what(value)}")
    for k in value:
        if k not in ("count", "start"):
            raise _fail(f"{key}.{k}", "unknown key; expected count, start")
    if "count" not in value:
        raise _fail(f"{key}.count", "missing; expected the number of seeds, >= 1")
    count, start = value["count"], value.get("start", 0)
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise _fail(f"{key}.count", f"expected a whole number >= 1, found {_what(count)}")
    if isinstance(start, bool) or not isinstance(start, int) or start < 0:
        raise _fail(f"{key}.start", f"expected a whole number >= 0, found {_what(start)}")
    if count > _MAX_CASES:
        raise _fail(f"{key}.count", f"at most {_MAX_CASES}, found {count}")
    return tuple(range(start, start + count))


def _outputs(data: Mapping, names: tuple[str, ...]) -> dict[str, Any]:
    if "outputs" not in data:
        raise _fail("outputs", "missing; expected a table [outputs] with names = [...]")
    table = _table(data, "outputs")
    for k in table:
        if k not in _OUTPUT_KEYS:
            raise _fail(f"outputs.{k}", "unknown key; expected one of: " + ", ".join(_OUTPUT_KEYS))
    if "names" not in table:
        raise _fail(
            "outputs.names", "missing; expected a list of the model's outputs: " + ", ".join(names)
        )
    given = table["names"]
    if not isinstance(given, list) or not given or not all(isinstance(n, str) for n in given):
        raise _fail(
            "outputs.names", f"expected a non-empty list of output names, found {_what(given)}"
        )
    kept: list[str] = []
    for i, n in enumerate(given):
        match = fnmatch.filter(names, n) if any(c in n for c in "*?[") else [n] * (n in names)
        if not match:
            raise _fail(
                f"outputs.names[{i}]",
                f"no output '{n}'; {_near(n, names)}the model's outputs are: " + ", ".join(names),
            )
        kept += [m for m in match if m not in kept]
    flags = {}
    for k, default in (("peak", True), ("rms", True), ("history", False)):
        v = table.get(k, default)
        if not isinstance(v, bool):
            raise _fail(f"outputs.{k}", f"expected true or false, found {_what(v)}")
        flags[k] = v
    exceed = table.get("exceed", [])
    if isinstance(exceed, list):
        levels = _levels("outputs.exceed", exceed)
        per = {o: levels for o in kept} if levels else {}
    elif isinstance(exceed, Mapping):
        per = {}
        for o, lv in exceed.items():
            if o not in kept:
                raise _fail(
                    f"outputs.exceed.{o}", "not one of the kept outputs: " + ", ".join(kept)
                )
            if not isinstance(lv, list):
                raise _fail(f"outputs.exceed.{o}", f"expected a list of levels, found {_what(lv)}")
            per[o] = _levels(f"outputs.exceed.{o}", lv)
    else:
        raise _fail(
            "outputs.exceed",
            f"expected a list of levels or a table output = [levels], found {_what(exceed)}",
        )
    if not (flags["peak"] or flags["rms"] or flags["history"] or any(per.values())):
        raise _fail("outputs", "keeps nothing: peak, rms and history are false and exceed is empty")
    return {
        "names": tuple(kept),
        "exceed": tuple((o, per[o]) for o in kept if per.get(o)),
        **flags,
    }


def _levels(key: str, value: list) -> tuple[float, ...]:
    out: list[float] = []
    for i, v in enumerate(value):
        if not _number(v) or v < 0:
            raise _fail(f"{key}[{i}]", f"expected a finite level >= 0, found {_what(v)}")
        if float(v) in out:
            raise _fail(f"{key}[{i}]", f"level {v!r} is in the list twice")
        out.append(float(v))
    return tuple(out)
