"""Parameter sets of the built-in models: Table 2 and the values it leaves out.

The defaults live in ``data/table2.toml`` with a unit and a source for every
value. Overrides come from files (``--params FILE.toml``) and from single
assignments (``--set NAME=VALUE``); an unknown name is an error that lists the
known ones, and an override records its origin in ``source``.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from functools import lru_cache
from importlib import resources
from pathlib import Path
from types import MappingProxyType

from ..bondgraph import BondGraph, Parameter
from ..errors import ModelError

__all__ = ["ParameterSet", "default_parameters", "load_parameters"]


@dataclass(frozen=True)
class ParameterSet:
    """Named parameters with units and sources (read-only).

    Attributes
    ----------
    values : mapping of str to Parameter
    """

    values: MappingProxyType

    def __getitem__(self, name: str) -> float:
        try:
            return self.values[name].value
        except KeyError:
            raise ModelError(
                f"unknown parameter '{name}'; known: {', '.join(sorted(self.values))}"
            ) from None

    def __contains__(self, name: str) -> bool:
        return name in self.values

    def __iter__(self):
        return iter(self.values)

    def get(self, name: str) -> Parameter:
        """The :class:`Parameter` (value, unit, source, description)."""
        self[name]
        return self.values[name]

    def require(self, names: Iterable[str], what: str) -> None:
        """Raise one error listing every name of ``names`` that is missing."""
        missing = [n for n in names if n not in self.values]
        if missing:
            raise ModelError(f"{what}: missing parameters: {', '.join(missing)}")

    def updated(self, values: Mapping[str, float], source: str = "override") -> ParameterSet:
        """A copy with ``values`` replaced (each name must exist)."""
        out = dict(self.values)
        for name, v in values.items():
            if name not in out:
                raise ModelError(f"unknown parameter '{name}'; known: {', '.join(sorted(out))}")
            if not _finite(v):
                raise ModelError(f"parameter '{name}': expected a finite number, found {_show(v)}")
            out[name] = replace(out[name], value=float(v), source=source)
        return ParameterSet(MappingProxyType(out))

    def declare(self, bg: BondGraph, names: Iterable[str]) -> None:
        """Add the named parameters, with unit and source, to a bond graph."""
        for n in names:
            p = self.get(n)
            bg.parameter(n, p.value, unit=p.unit, source=p.source, description=p.description)

    def to_toml(self) -> str:
        """The set as a parameters file (flat ``name = { value, unit, source, description }``)."""
        lines = []
        for n, p in self.values.items():
            desc = p.description.replace('"', "'")
            lines.append(
                f'{n} = {{ value = {p.value!r}, unit = "{p.unit}", '
                f'source = "{p.source}", description = "{desc}" }}'
            )
        return "\n".join(lines) + "\n"


def _finite(v: object) -> bool:
    """True for a number that is a finite float (TOML integers may exceed any double)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:  # an int beyond 1.8e308
        return False


def _show(v: object) -> str:
    text = repr(v)
    return text if len(text) <= 40 else f"{text[:20]}... ({len(text)} characters)"


def _entries(data: Mapping, source: str) -> dict[str, Parameter]:
    out: dict[str, Parameter] = {}

    def take(name: str, spec, default_source: str) -> None:
        if name in out:
            raise ModelError(f"parameter '{name}' is defined twice", source)
        if isinstance(spec, (int, float)) and not isinstance(spec, bool):
            if not _finite(spec):
                raise ModelError(
                    f"parameter '{name}': expected a finite number, found {_show(spec)}", source
                )
            out[name] = Parameter(name, float(spec), "", default_source)
            return
        if not isinstance(spec, Mapping) or "value" not in spec:
            raise ModelError(
                f"parameter '{name}': expected a number or a table with 'value', found {spec!r}",
                source,
            )
        v = spec["value"]
        if not _finite(v):
            raise ModelError(
                f"parameter '{name}': expected a finite number, found {_show(v)}", source
            )
        out[name] = Parameter(
            name,
            float(v),
            str(spec.get("unit", "")),
            str(spec.get("source", default_source)),
            str(spec.get("description", "")),
        )

    for key, spec in data.items():
        if isinstance(spec, Mapping) and "value" not in spec:  # a section
            for name, sub in spec.items():
                take(name, sub, "")
        else:
            take(key, spec, "")
    return out


@lru_cache(maxsize=1)  # read-only: one parse per process (`gustwing models` builds five)
def default_parameters() -> ParameterSet:
    """Table 2 and the assumed values, from the package data."""
    text = resources.files("gustwing.models").joinpath("data/table2.toml").read_text("utf-8")
    return ParameterSet(MappingProxyType(_entries(tomllib.loads(text), "table2.toml")))


def load_parameters(
    files: Iterable[str | os.PathLike] = (), sets: Mapping[str, float] | None = None
) -> ParameterSet:
    """Defaults, then each parameters file, then ``sets`` (``--set``), in that order."""
    ps = default_parameters()
    for f in files:
        path = Path(f)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ModelError("parameters file not found", str(f)) from None
        except tomllib.TOMLDecodeError as exc:
            raise ModelError(f"TOML does not parse: {exc}", str(f)) from None
        except (UnicodeDecodeError, ValueError) as exc:  # not UTF-8; a NUL in the path
            raise ModelError(f"cannot read the parameters file ({exc})", str(f)) from None
        entries = _entries(data, str(f))
        try:
            ps = ps.updated({k: p.value for k, p in entries.items()}, source=f"file {path.name}")
        except ModelError as exc:
            raise exc.with_source(str(f)) from None
        # A file may also say where a value comes from (e.g. "calibrated").
        vals = dict(ps.values)
        for k, p in entries.items():
            if p.source:
                vals[k] = replace(vals[k], source=p.source)
            if p.description:
                vals[k] = replace(vals[k], description=p.description)
        ps = ParameterSet(MappingProxyType(vals))
    if sets:
        ps = ps.updated(sets, source="--set")
    return ps
