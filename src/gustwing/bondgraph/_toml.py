"""Model files (TOML): the user's interface to the engine.

A model file has top-level keys ``name``, ``bonds`` (a list of ``[tail, head]``
pairs; power flows from the first to the second) and optional ``inputs``,
then the tables ``[parameters]``, ``[elements]``, ``[outputs]``, ``[ports]`` and
``[components.NAME]`` (``model = "other.toml"``, optional ``parameters`` and
``copies = N`` for ``NAME1 .. NAMEN``).
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Mapping
from pathlib import Path

from ..errors import ModelError
from ._graph import BondGraph

__all__ = ["load_model", "read_model", "parse_model"]

_TOP = {
    "name",
    "bonds",
    "inputs",
    "parameters",
    "elements",
    "outputs",
    "ports",
    "components",
    "description",
}
_ELEMENT_KEYS = {"kind", "value", "law", "input", "expr", "ratio", "description"}


def _num(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _finite(v: int | float, what: str) -> float:
    """A TOML number as a finite float: TOML integers have no size limit, doubles do."""
    try:
        out = float(v)
    except OverflowError:  # float(10**400)
        raise ModelError(
            f"{what}: expected a finite number, found an integer of {len(str(abs(v)))} digits "
            "(beyond the largest float, 1.8e308)"
        ) from None
    if not math.isfinite(out):
        raise ModelError(f"{what}: expected a finite number, found {v}")
    return out


#: Copies of one component: more would take minutes to build and not fit in memory.
MAX_COPIES = 100_000


def parse_model(
    data: Mapping, source: str, base: Path | None = None, _stack: tuple[str, ...] = ()
) -> BondGraph:
    """Build a :class:`BondGraph` from the parsed TOML ``data`` of file ``source``."""

    def err(msg: str) -> ModelError:
        return ModelError(msg, source)

    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise err(f"unknown top-level key '{unknown[0]}'; expected: {', '.join(sorted(_TOP))}")
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise err(f"key 'name': expected a string, found {name!r}")
    bg = BondGraph(name, source=source)
    params = data.get("parameters", {})
    if not isinstance(params, Mapping):
        raise err("[parameters]: expected a table of name = number")
    for pname, spec in params.items():
        if _num(spec):
            bg.parameter(pname, _finite(spec, f"parameter '{pname}'"))
        elif isinstance(spec, Mapping):
            extra = sorted(set(spec) - {"value", "unit", "source", "description"})
            if extra:
                raise err(
                    f"parameter '{pname}': unknown key '{extra[0]}'; expected value, unit, "
                    "source, description"
                )
            if "value" not in spec or not _num(spec["value"]):
                raise err(
                    f"parameter '{pname}': expected a number 'value', found "
                    f"{spec.get('value', 'nothing')!r}"
                )
            bg.parameter(
                pname,
                _finite(spec["value"], f"parameter '{pname}'"),
                unit=str(spec.get("unit", "")),
                source=str(spec.get("source", "")),
                description=str(spec.get("description", "")),
            )
        else:
            raise err(
                f"parameter '{pname}': expected a number or a table with 'value', found {spec!r}"
            )
    inputs = data.get("inputs", [])
    if not isinstance(inputs, list) or not all(isinstance(i, str) for i in inputs):
        raise err(f"key 'inputs': expected a list of names, found {inputs!r}")
    for i in inputs:
        bg.input(i)
    elements = data.get("elements")
    if not isinstance(elements, Mapping) or not elements:
        raise err("[elements]: expected a table with at least one element")
    for ename, spec in elements.items():
        if not isinstance(spec, Mapping):
            raise err(
                f"element '{ename}': expected a table such as {{ kind = \"I\", value = 1.0 }}, "
                f"found {spec!r}"
            )
        extra = sorted(set(spec) - _ELEMENT_KEYS)
        if extra:
            raise err(
                f"element '{ename}': unknown key '{extra[0]}'; expected: "
                f"{', '.join(sorted(_ELEMENT_KEYS))}"
            )
        if "kind" not in spec:
            raise err(f"element '{ename}': missing key 'kind'")
        kind = spec["kind"]
        if isinstance(kind, int) and not isinstance(kind, bool):
            kind = str(kind)  # kind = 0 / kind = 1 written without quotes
        if not isinstance(kind, str):
            raise err(f"element '{ename}': kind must be a string, found {kind!r}")
        for key in ("value", "ratio"):
            v = spec.get(key)
            if v is not None and not (_num(v) or isinstance(v, str)):
                raise err(
                    f"element '{ename}' {key}: expected a number or a parameter name, found {v!r}"
                )
            if _num(v):
                _finite(v, f"element '{ename}' {key}")
        for key in ("law", "input", "expr", "description"):
            v = spec.get(key)
            if v is not None and not isinstance(v, str):
                raise err(f"element '{ename}' {key}: expected a string, found {v!r}")
        bg.add(
            ename,
            kind,
            value=spec.get("value"),
            law=spec.get("law"),
            input=spec.get("input"),
            expr=spec.get("expr"),
            ratio=spec.get("ratio"),
            description=spec.get("description", ""),
        )
    comps = data.get("components", {})
    if not isinstance(comps, Mapping):
        raise err("[components]: expected tables [components.NAME] with a 'model' key")
    for cname, spec in comps.items():
        if not isinstance(spec, Mapping) or "model" not in spec:
            raise err(f"component '{cname}': expected a table with key 'model' (a file path)")
        extra = sorted(set(spec) - {"model", "parameters", "copies"})
        if extra:
            raise err(
                f"component '{cname}': unknown key '{extra[0]}'; expected model, parameters, copies"
            )
        model = spec["model"]
        if not isinstance(model, str) or not model.strip() or "\x00" in model:
            raise err(
                f"component '{cname}' model: expected the path of a model file, found {model!r}"
            )
        path = Path(model)
        if not path.is_absolute() and base is not None:
            path = base / path
        if str(path.resolve()) in _stack:
            raise err(f"component '{cname}': model '{spec['model']}' includes itself")
        sub = read_model(path, _stack + (str(Path(source).resolve()),))
        over = spec.get("parameters", {})
        if not isinstance(over, Mapping) or not all(_num(v) for v in over.values()):
            raise err(f"component '{cname}' parameters: expected a table of name = number")
        over = {k: _finite(v, f"component '{cname}' parameter '{k}'") for k, v in over.items()}
        copies = spec.get("copies", None)
        if copies is None:
            bg.add_component(cname, sub, over)
        else:
            if not isinstance(copies, int) or isinstance(copies, bool) or copies < 1:
                raise err(
                    f"component '{cname}' copies: expected a positive integer, found {copies!r}"
                )
            if copies > MAX_COPIES:
                raise err(
                    f"component '{cname}' copies: expected at most {MAX_COPIES}, found {copies}"
                )
            for k in range(1, copies + 1):
                bg.add_component(f"{cname}{k}", sub, over)
    bonds = data.get("bonds")
    if not isinstance(bonds, list) or not bonds:
        raise err("key 'bonds': expected a list of [tail, head] pairs (before the first table)")
    for i, pair in enumerate(bonds):
        if (
            not isinstance(pair, list)
            or len(pair) != 2
            or not all(isinstance(p, str) for p in pair)
        ):
            raise err(f"bond {i}: expected [tail, head] (two element names), found {pair!r}")
        bg.connect(pair[0], pair[1])
    outputs = data.get("outputs", {})
    if not isinstance(outputs, Mapping):
        raise err('[outputs]: expected a table of name = "ELEMENT.e|f|p|q"')
    for oname, ref in outputs.items():
        bg.output(oname, ref)
    ports = data.get("ports", {})
    if not isinstance(ports, Mapping):
        raise err('[ports]: expected a table of port = "ELEMENT"')
    for pname, el in ports.items():
        if not isinstance(el, str) or el not in bg.elements:
            raise err(f"port '{pname}': expected the name of an element, found {el!r}")
        bg.port(pname, el)
    return bg


def read_model(path: str | os.PathLike, _stack: tuple[str, ...] = ()) -> BondGraph:
    """Read a model file into a :class:`BondGraph` (not yet built)."""
    p = Path(path)
    src = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ModelError("model file not found", src) from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:  # ValueError: a NUL in the path
        raise ModelError(f"cannot read model file ({exc.__class__.__name__}: {exc})", src) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"TOML does not parse: {exc}", src) from None
    try:
        return parse_model(data, src, p.parent, _stack)
    except ModelError as exc:
        raise exc.with_source(src) from None


def load_model(path: str | os.PathLike):
    """Read, check and build a model file; returns a :class:`Model`."""
    return read_model(path).build()
