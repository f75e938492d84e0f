"""The mutable bond-graph builder, with composition of sub-models.

The builder is the only mutable object of the engine: :meth:`BondGraph.build`
checks everything, assigns causality and returns a frozen :class:`Model`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

from ..errors import ModelError
from ._elements import (
    KIND_NAMES,
    KINDS,
    LAW_VARIABLE,
    ONE_PORTS,
    SOURCES,
    TWO_PORTS,
    Bond,
    Element,
)
from ._expr import Expr, parse_expr

__all__ = ["BondGraph", "Parameter"]

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")

# Keys each kind accepts (besides kind and description).
_KEYS = {
    "Se": {"value", "input"},
    "Sf": {"value", "input"},
    "MSe": {"expr", "value", "input"},
    "MSf": {"expr", "value", "input"},
    "I": {"value", "law"},
    "C": {"value", "law"},
    "R": {"value", "law"},
    "TF": {"ratio"},
    "GY": {"ratio"},
    "MTF": {"ratio"},
    "MGY": {"ratio"},
    "0": set(),
    "1": set(),
    "De": set(),
    "Df": set(),
}
_MEANING = {
    "I": "inertance (p = I*f), > 0",
    "C": "compliance (q = C*e), > 0",
    "R": "resistance (e = R*f), >= 0",
}


@dataclass(frozen=True)
class Parameter:
    """A named number in SI units, with where its value comes from.

    Attributes
    ----------
    name : str
    value : float
    unit : str
        SI unit, e.g. ``"kg"``, ``"N/m"`` (``""`` when dimensionless or unstated).
    source : str
        Where the value comes from: ``"table2"``, ``"assumed"``, ``"calibrated"``, ...
    description : str
    """

    name: str
    value: float
    unit: str = ""
    source: str = ""
    description: str = ""


def _check_name(name: object, what: str, where: str) -> str:
    if not isinstance(name, str) or not _NAME.match(name):
        raise ModelError(  # ``where`` as the source: read_model does not add the file again
            f"{what} name must be letters, digits and underscores "
            f"(not starting with a digit), found {name!r}",
            where,
        )
    return name


class BondGraph:
    """A bond graph under construction.

    Parameters
    ----------
    name : str
        Model name, used in messages and outputs.
    source : str, optional
        The file the model came from; prefixed to every error message.

    Examples
    --------
    >>> bg = BondGraph("msd")
    >>> bg.add("F", "Se", input="F"); bg.add("J", "1")
    >>> bg.add("M", "I", value=2.0); bg.add("K", "C", value=0.25); bg.add("B", "R", value=0.5)
    >>> for e in "FMKB": bg.connect(*(("F", "J") if e == "F" else ("J", e)))
    >>> ss = bg.build().statespace()
    """

    def __init__(self, name: str = "model", *, source: str | None = None) -> None:
        self.name = name
        self.source = source
        self.parameters: dict[str, Parameter] = {}
        self.elements: dict[str, Element] = {}
        self.bonds: list[tuple[str, str]] = []
        self.outputs: dict[str, str] = {}
        self.inputs: list[str] = []  # inputs used only in expressions
        self.ports: dict[str, str] = {}
        self._component_ports: dict[str, str] = {}

    def _err(self, msg: str) -> ModelError:
        return ModelError(msg, self.source)

    # -- building ---------------------------------------------------------------
    def parameter(
        self, name: str, value: float, *, unit: str = "", source: str = "", description: str = ""
    ) -> str:
        """Add a named parameter (SI units); returns its name."""
        _check_name(name, "parameter", self.source or self.name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self._err(f"parameter '{name}': expected a number, found {value!r}")
        if not math.isfinite(value):
            raise self._err(f"parameter '{name}': expected a finite number, found {value!r}")
        if name in self.parameters:
            raise self._err(f"parameter '{name}' is defined twice")
        self.parameters[name] = Parameter(name, float(value), unit, source, description)
        return name

    def add(
        self,
        name: str,
        kind: str,
        *,
        value: float | str | None = None,
        law: str | None = None,
        input: str | None = None,  # noqa: A002 - the model file's key
        expr: str | None = None,
        ratio: float | str | None = None,
        description: str = "",
    ) -> str:
        """Add an element; returns its name.

        Parameters
        ----------
        name : str
            Unique element name.
        kind : str
            One of ``Se Sf MSe MSf I C R TF MTF GY MGY 0 1 De Df``.
        value, law, input, expr, ratio : optional
            See :class:`~gustwing.bondgraph.Element`; which apply depends on ``kind``.
        """
        where = f"element '{name}'"
        _check_name(name, "element", self.source or self.name)
        if name in self.elements:
            raise self._err(f"{where} is defined twice")
        if kind not in KIND_NAMES:
            raise self._err(f"{where}: unknown kind {kind!r}; expected one of: {' '.join(KINDS)}")
        given = {
            k
            for k, v in {
                "value": value,
                "law": law,
                "input": input,
                "expr": expr,
                "ratio": ratio,
            }.items()
            if v is not None
        }
        extra = given - _KEYS[kind]
        if extra:
            allowed = ", ".join(sorted(_KEYS[kind])) or "no other keys"
            raise self._err(
                f"{where}: key '{sorted(extra)[0]}' does not apply to a "
                f"{KIND_NAMES[kind]} ({kind}); expected: {allowed}"
            )
        if kind in SOURCES and len(given) != 1:
            want = "value, input or expr" if kind.startswith("M") else "value or input"
            raise self._err(
                f"{where}: a {KIND_NAMES[kind]} needs exactly one of {want}, "
                f"found {', '.join(sorted(given)) or 'none'}"
            )
        if kind in ("I", "C", "R") and len(given) != 1:
            raise self._err(
                f"{where}: a {KIND_NAMES[kind]} needs exactly one of value "
                f"({_MEANING[kind]}) or law, found {', '.join(sorted(given)) or 'none'}"
            )
        if kind in TWO_PORTS and ratio is None:
            raise self._err(f"{where}: a {KIND_NAMES[kind]} needs a ratio")
        if input is not None:
            _check_name(input, "input", f"{self.source or self.name}: {where}")

        def pe(text: float | str | None, key: str) -> Expr | None:
            if text is None:
                return None
            try:
                return parse_expr(text, where=f"{where} {key}")
            except ModelError as exc:  # the file as the source: read_model adds it only once
                raise exc.with_source(self.source) if self.source else exc from None

        self.elements[name] = Element(
            name=name,
            kind=kind,
            value=pe(value, "value"),
            law=pe(law, "law"),
            input=input,
            expr=pe(expr, "expr"),
            ratio=pe(ratio, "ratio"),
            description=description,
        )
        return name

    def _resolve(self, name: str) -> str:
        return self._component_ports.get(name, self.ports.get(name, name))

    def connect(self, tail: str, head: str) -> int:
        """Add a bond, power flowing from ``tail`` to ``head``; returns its index."""
        self.bonds.append((self._resolve(tail), self._resolve(head)))
        return len(self.bonds) - 1

    def output(self, name: str, ref: str) -> None:
        """Name an output: ``"K.q"``, ``"M.p"``, ``"M.f"``, ``"J.e"``, ``"T.e2"`` ..."""
        _check_name(name, "output", self.source or self.name)
        if not isinstance(ref, str):
            raise self._err(f"output '{name}': expected a string such as 'K.q', found {ref!r}")
        self.outputs[name] = ref

    def input(self, name: str) -> None:
        """Declare an input used only inside expressions (not by a source)."""
        _check_name(name, "input", self.source or self.name)
        if name not in self.inputs:
            self.inputs.append(name)

    def port(self, name: str, element: str) -> None:
        """Expose ``element`` (usually a junction) as port ``name`` of this model."""
        _check_name(name, "port", self.source or self.name)
        self.ports[name] = element

    def add_component(
        self, name: str, component: BondGraph, parameters: Mapping[str, float] | None = None
    ) -> None:
        """Insert a copy of ``component`` with every name prefixed by ``name.``.

        Bonds of this graph reach it through its ports (``"name.PORT"``) or by
        element (``"name.ELEMENT"``). ``parameters`` overrides the component's
        parameter values.
        """
        _check_name(name, "component", self.source or self.name)
        pre = name + "."
        overrides = dict(parameters or {})
        unknown = set(overrides) - set(component.parameters)
        if unknown:
            raise self._err(
                f"component '{name}': unknown parameter '{sorted(unknown)[0]}'; expected one of: "
                + (", ".join(component.parameters) or "(none)")
            )
        for p in component.parameters.values():
            val = overrides.get(p.name, p.value)
            src = "override" if p.name in overrides else p.source
            self.parameter(pre + p.name, val, unit=p.unit, source=src, description=p.description)
        inputs = set(component.inputs) | {x.input for x in component.elements.values() if x.input}
        local = set(component.parameters) | inputs | set(component.outputs)

        def rename(n: str) -> str:
            if n in local or n.rpartition(".")[0] in component.elements:
                return pre + n
            return n

        for x in component.elements.values():
            if pre + x.name in self.elements:
                raise self._err(f"component '{name}': element '{pre + x.name}' already exists")
            self.elements[pre + x.name] = Element(
                name=pre + x.name,
                kind=x.kind,
                value=x.value.rename(rename) if x.value else None,
                law=x.law.rename(_keep(LAW_VARIABLE[x.kind], rename)) if x.law else None,
                input=pre + x.input if x.input else None,
                expr=x.expr.rename(rename) if x.expr else None,
                ratio=x.ratio.rename(rename) if x.ratio else None,
                description=x.description,
            )
        for t, h in component.bonds:
            self.bonds.append((pre + t, pre + h))
        for o, ref in component.outputs.items():
            self.outputs[pre + o] = parse_expr(ref, where=f"output '{o}'").rename(rename).source
        for i in component.inputs:
            self.input(pre + i)
        for port, el in component.ports.items():
            self._component_ports[pre + port] = pre + el
        for port, el in component._component_ports.items():
            self._component_ports[pre + port] = pre + el

    # -- notebook display ---------------------------------------------------------
    def _repr_svg_(self) -> str | None:
        """Notebook display: the bond graph, with causal strokes once it builds
        (without them while it does not: a graph still being assembled)."""
        import tempfile
        from pathlib import Path

        from ..errors import GustwingError
        from ._draw import save_bond_graph

        try:
            return self.build()._repr_svg_()
        except GustwingError:
            pass
        try:
            with tempfile.TemporaryDirectory() as d:
                path = Path(d) / "graph.svg"
                save_bond_graph(
                    path,
                    [(e.name, e.kind) for e in self.elements.values()],
                    list(self.bonds),
                    title=f"{self.name} (not built: no causality yet)",
                )
                return path.read_text(encoding="utf-8")
        except GustwingError:
            return None  # nothing drawable yet: the notebook shows the repr

    # -- checking ---------------------------------------------------------------
    def build(self):
        """Check the graph, assign causality, and return the frozen :class:`Model`.

        Raises
        ------
        ModelError
            For any malformed element, bond, value, name or output, naming it.
        CausalityError
            For a causal conflict.
        """
        from ._model import make_model

        try:
            return make_model(self)
        except ModelError as exc:
            raise exc.with_source(self.source) if self.source else exc from None


def _keep(local: str, rename):
    """Rename every name but the law's own variable ``local``."""
    return lambda n: n if n == local else rename(n)


def element_values(bg: BondGraph) -> dict[str, float]:
    """Check every element value against its parameters; return parameter values."""
    params = {p.name: p.value for p in bg.parameters.values()}
    for x in bg.elements.values():
        where = f"element '{x.name}'"
        for key in ("value", "ratio"):
            ex: Expr | None = getattr(x, key)
            if ex is None:
                continue
            if x.kind in ("MTF", "MGY") and key == "ratio":
                continue  # may depend on states and inputs; checked in the structure
            missing = sorted(n for n in ex.names if n not in params)
            if missing:
                raise ModelError(
                    f"{where} {key}: unknown parameter '{missing[0]}'; expected a number or one "
                    "of the parameters: " + (", ".join(params) or "(none defined)")
                )
            val = ex.evaluate(params)
            if not math.isfinite(val):
                raise ModelError(f"{where} {key}: expected a finite number, found {val!r}")
            if key == "ratio" and val == 0.0:
                raise ModelError(f"{where} ratio: expected a non-zero number, found 0")
            if x.kind in ("I", "C") and val <= 0.0:
                raise ModelError(f"{where} value: expected a {_MEANING[x.kind]}, found {val:g}")
            if x.kind == "R" and val < 0.0:
                raise ModelError(f"{where} value: expected a {_MEANING['R']}, found {val:g}")
        if x.law is not None:
            var = LAW_VARIABLE[x.kind]
            bad = sorted(n for n in x.law.names if n != var and n not in params)
            if bad:
                raise ModelError(
                    f"{where} law: unknown name '{bad[0]}'; a {x.kind_name} law is a function of "
                    f"'{var}' and parameters"
                )
    return params


def check_bonds(bg: BondGraph) -> tuple[list[Bond], dict[str, list[int]]]:
    """Check every bond's ends and every element's bond count; ports in order."""
    bonds = []
    ports: dict[str, list[int]] = {n: [] for n in bg.elements}
    for i, (t, h) in enumerate(bg.bonds):
        for end in (t, h):
            if end not in bg.elements:
                raise ModelError(
                    f"bond {i} ({t} -> {h}): element '{end}' does not exist"
                    + (
                        f"; known elements: {', '.join(list(bg.elements)[:12])}"
                        + (" ..." if len(bg.elements) > 12 else "")
                        if bg.elements
                        else ""
                    )
                )
        if t == h:
            raise ModelError(f"bond {i} ({t} -> {h}): a bond must join two different elements")
        bonds.append(Bond(i, t, h))
        ports[t].append(i)
        ports[h].append(i)
    for name, x in bg.elements.items():
        bl = ports[name]
        if not bl:
            raise ModelError(f"element '{name}' ({x.kind}) has no bond")
        if x.kind in ONE_PORTS and len(bl) != 1:
            raise ModelError(
                f"element '{name}': a {x.kind_name} ({x.kind}) takes exactly one bond, "
                f"found {len(bl)} ({', '.join(bonds[b].label() for b in bl)})"
            )
        if x.kind in TWO_PORTS:
            ins = [b for b in bl if bonds[b].head == name]
            outs = [b for b in bl if bonds[b].tail == name]
            if len(ins) != 1 or len(outs) != 1:
                raise ModelError(
                    f"element '{name}': a {x.kind_name} ({x.kind}) takes one bond pointing in "
                    f"(port 1) and one pointing out (port 2), found {len(ins)} in and "
                    f"{len(outs)} out"
                )
            ports[name] = [ins[0], outs[0]]
    return bonds, ports
