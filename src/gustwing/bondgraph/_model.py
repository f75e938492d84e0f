"""The frozen, causal model: state space, equations, simulation functions."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ModelError
from ._causality import Causality, assign_causality
from ._elements import Bond
from ._linear import LinearSystem, derive_linear
from ._nonlinear import compile_structure, linearize_structure
from ._statespace import StateSpace
from ._structure import Structure, build_structure

if TYPE_CHECKING:
    from ._compiled import CompiledModel
    from ._graph import BondGraph
    from ._symbolic import Equations

__all__ = ["Model", "make_model"]


@dataclass(frozen=True)
class Model:
    """A checked bond graph with causality assigned.

    Build one with :meth:`BondGraph.build` or :func:`gustwing.bondgraph.load_model`.

    Attributes
    ----------
    name : str
    elements : mapping of str to Element
    bonds : tuple of Bond
    parameters : mapping of str to Parameter
    causality : Causality
    outputs : mapping of str to str
        Output name -> what it measures (``"K.q"``).
    source : str or None
        File the model came from.
    """

    name: str
    elements: MappingProxyType
    bonds: tuple[Bond, ...]
    parameters: MappingProxyType
    causality: Causality
    outputs: MappingProxyType
    source: str | None
    ports: MappingProxyType = field(repr=False)
    _structure: Structure = field(repr=False, compare=False)

    # -- names -----------------------------------------------------------------
    @property
    def states(self) -> tuple[str, ...]:
        """Independent states: ``X.p`` of each I and ``X.q`` of each C in integral causality."""
        return tuple(self._structure.states)

    @property
    def inputs(self) -> tuple[str, ...]:
        """Inputs the user drives (sources with ``input=`` and declared inputs)."""
        return tuple(self._structure.inputs)

    @property
    def output_names(self) -> tuple[str, ...]:
        """Output names, in order."""
        return tuple(self._structure.outputs)

    @property
    def fixed_inputs(self) -> MappingProxyType:
        """Constant sources (and constant offsets): pseudo-input name -> value.

        They appear in :meth:`statespace` as extra inputs after :attr:`inputs`.
        """
        return MappingProxyType(dict(self._structure.constants))

    @property
    def dependent_states(self) -> tuple[str, ...]:
        """States of storage in derivative causality (not part of the state vector)."""
        return tuple(self._structure.deriv_state)

    @property
    def is_linear(self) -> bool:
        """True when every law, modulation and ratio is linear."""
        return not self._structure.nonlinear

    @property
    def nonlinear_elements(self) -> tuple[str, ...]:
        """Elements with nonlinear laws, modulations or ratios."""
        return tuple(self._structure.nonlinear)

    def element_ports(self, name: str) -> list[Bond]:
        """Bonds of element ``name`` (two-ports: port 1, port 2)."""
        return [b for b in self.bonds if name in (b.tail, b.head)]

    # -- linear ----------------------------------------------------------------
    def _require_linear(self, what: str) -> None:
        if not self.is_linear:
            raise ModelError(
                f"model '{self.name}': {what} needs a linear model, but these elements are "
                f"nonlinear: {', '.join(self.nonlinear_elements)} (use linearize())"
            )

    @cached_property
    def _linear(self) -> LinearSystem:
        self._require_linear("the state space")
        return derive_linear(self._structure)

    def _package(self, lin: LinearSystem, st: Structure, name: str) -> StateSpace:
        dep = {}
        Hd = lin.dependent.tocsr()
        for i, s in enumerate(st.deriv_state):
            row = Hd.getrow(i)
            dep[s] = {st.states[j]: float(v) for j, v in zip(row.indices, row.data, strict=True)}
        inputs = list(st.inputs) + [c for c, _ in st.constants]
        return StateSpace(
            lin.A.toarray(),
            lin.B.toarray(),
            lin.C.toarray(),
            lin.D.toarray(),
            tuple(st.states),
            tuple(inputs),
            tuple(st.outputs),
            dep,
            name,
        )

    def statespace(self) -> StateSpace:
        """The numeric state space (linear models only).

        Constant sources appear as extra inputs named after the element, fixed
        at :attr:`fixed_inputs`. Derived by sparse elimination; no SymPy.
        """
        return self._package(self._linear, self._structure, self.name)

    def sparse_statespace(self) -> LinearSystem:
        """The same as :meth:`statespace` with SciPy sparse matrices (large models)."""
        return self._linear

    @property
    def algebraic_loops(self) -> tuple[tuple[str, ...], ...]:
        """Elements of each algebraic loop that the linear derivation solved."""
        return tuple(lp.elements for lp in self._linear.loops)

    def linearize(self, x0=None, u0=None, *, method: str = "compiled") -> StateSpace:
        """Tangent linear model at the operating point ``(x0, u0)``.

        Parameters
        ----------
        x0 : mapping of state name to value, or array, optional
            Operating point of the states (default: all zero).
        u0 : mapping of input name to value, or array, optional
            Operating point of the inputs (default: all zero).
        method : {"compiled", "sympy"}
            ``"compiled"``: the exact sparse Jacobians of :meth:`compiled`
            (algorithmic differentiation, no SymPy). ``"sympy"``: the reference,
            every nonlinear term replaced by its SymPy tangent and the result
            derived as a linear model.

        Returns
        -------
        StateSpace
            In deviation variables, with the same state, input and output names
            (constant sources drop out: their deviation is zero), and the
            dependent states of storage in derivative causality.
        """
        x = self._vector(x0, self.states, "state")
        u = self._vector(u0, self.inputs, "input")
        name = f"{self.name} (linearised)"
        if method == "sympy":
            st = linearize_structure(self._structure, x, u)
            return self._package(derive_linear(st), st, name)
        if method != "compiled":
            raise ModelError(
                f"model '{self.name}': linearize method must be 'compiled' or 'sympy', "
                f"found {method!r}"
            )
        cm = self.compiled()
        st = self._structure
        dep = {
            s: {st.states[j]: float(v) for j, v in enumerate(cm.dependent[i]) if v != 0.0}
            for i, s in enumerate(st.deriv_state)
        }
        return StateSpace(
            cm.jac_x(0.0, x, u).toarray(),
            cm.jac_u(0.0, x, u).toarray(),
            cm.out_jac_x(0.0, x, u).toarray(),
            cm.out_jac_u(0.0, x, u).toarray(),
            tuple(st.states),
            tuple(st.inputs),
            tuple(st.outputs),
            dep,
            name,
        )

    def compiled(self) -> CompiledModel:
        """The compiled form: CasADi functions with exact sparse Jacobians (cached).

        Built once per model structure (a model that differs only in parameter
        values reuses the compiled functions) and bound to this model's values;
        see :mod:`gustwing.bondgraph._compiled`.
        """
        return self._casadi

    @cached_property
    def _casadi(self) -> CompiledModel:
        from ._compiled import compile_structure_casadi

        return compile_structure_casadi(self._structure, self.name)

    def _vector(self, values, names: tuple[str, ...], what: str) -> np.ndarray:
        if values is None:
            return np.zeros(len(names))
        if isinstance(values, dict):
            unknown = set(values) - set(names)
            if unknown:
                raise ModelError(
                    f"model '{self.name}': unknown {what} '{sorted(unknown)[0]}'; "
                    f"expected one of: {', '.join(names)}"
                )
            return np.array([float(values.get(n, 0.0)) for n in names])
        arr = np.asarray(values, dtype=float).ravel()
        if arr.size != len(names):
            raise ModelError(
                f"model '{self.name}': expected {len(names)} {what} values, found {arr.size}"
            )
        return arr

    # -- symbolic ----------------------------------------------------------------
    def equations(self) -> Equations:
        """Symbolic state equations (SymPy), in the paper's form ``dp/dt = ...``."""
        from ._symbolic import derive_symbolic

        return derive_symbolic(self._structure, self.name)

    # -- numeric functions (the protocol of gustwing.simulate) ------------------
    @cached_property
    def _compiled(self):
        return compile_structure(self._structure)

    @cached_property
    def _kvec(self) -> np.ndarray:
        return np.array([v for _, v in self._structure.constants], dtype=float)

    @cached_property
    def jacobian_estimate(self) -> np.ndarray | None:
        """``d rhs / dx`` at rest (states and inputs zero), for implicit solvers; None if linear."""
        if self.is_linear:
            return None
        return self.linearize().A

    def rhs(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``dx/dt`` at time ``t`` [s] for states ``x`` and inputs ``u``."""
        if self.is_linear:
            ss = self._ss_dense
            return ss[0] @ x + ss[1] @ np.concatenate([u, self._kvec])
        return self._compiled[0](t, x, u)

    def output(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Outputs at time ``t`` [s]."""
        if self.is_linear:
            ss = self._ss_dense
            return ss[2] @ x + ss[3] @ np.concatenate([u, self._kvec])
        return self._compiled[1](t, x, u)

    def bond_values(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Effort and flow of every bond, ``(e, f)``, in bond order.

        Needs every storage element in integral causality (no dependent states).
        """
        z = self._compiled[2](t, x, u)
        return z[0::2], z[1::2]

    @cached_property
    def _ss_dense(self):
        ss = self.statespace()
        return ss.A, ss.B, ss.C, ss.D

    def draw(self, path) -> None:
        """Write the bond graph with half-arrows and causal strokes to SVG or PNG."""
        from ._draw import save_bond_graph

        save_bond_graph(
            path,
            [(x.name, x.kind) for x in self.elements.values()],
            [(b.tail, b.head) for b in self.bonds],
            list(self.causality.strokes),
            title=self.name,
            signals=self.signals(),
        )

    def _repr_svg_(self) -> str:
        """Notebook display: the bond graph with half-arrows and causal strokes."""
        import tempfile
        from pathlib import Path

        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "model.svg"
            self.draw(path)
            return path.read_text(encoding="utf-8")

    def signals(self) -> list[tuple[str, str]]:
        """Signal links ``(measured element, modulated element)``: what each modulated
        source, MTF or MGY reads (through outputs too), for drawings."""
        out: list[tuple[str, str]] = []
        seen: set[str] = set()

        def sources(name: str) -> set[str]:
            if name in self.outputs and name not in seen:
                seen.add(name)
                from ._expr import parse_expr

                ex = parse_expr(self.outputs[name], where=f"output '{name}'")
                return set().union(*(sources(n) for n in ex.names)) if ex.names else set()
            elem = name.rpartition(".")[0]
            return {elem} if elem in self.elements else set()

        for x in self.elements.values():
            ex = (
                x.expr
                if x.kind in ("MSe", "MSf")
                else x.ratio
                if x.kind in ("MTF", "MGY")
                else None
            )
            if ex is None:
                continue
            seen.clear()
            for n in ex.names:
                out.extend((s, x.name) for s in sorted(sources(n)) if s != x.name)
        return list(dict.fromkeys(out))

    def __str__(self) -> str:
        kinds: dict[str, int] = {}
        for x in self.elements.values():
            kinds[x.kind] = kinds.get(x.kind, 0) + 1
        return (
            f"model '{self.name}': {len(self.elements)} elements "
            f"({', '.join(f'{n} {k}' for k, n in kinds.items())}), {len(self.bonds)} bonds, "
            f"{len(self.states)} states, {'linear' if self.is_linear else 'nonlinear'}"
        )


def make_model(bg: BondGraph) -> Model:
    """Check ``bg`` and derive its causal structure (see :meth:`BondGraph.build`)."""
    from ._graph import check_bonds, element_values

    if not bg.elements:
        raise ModelError(f"model '{bg.name}' has no elements")
    params = element_values(bg)
    bonds, ports = check_bonds(bg)
    inputs = list(
        dict.fromkeys([*bg.inputs, *(x.input for x in bg.elements.values() if x.input is not None)])
    )
    input_set = set(inputs)
    for i in inputs:
        if i in params:
            raise ModelError(f"input '{i}' has the same name as a parameter")
    for o in bg.outputs:
        if o in params or o in input_set:
            raise ModelError(f"output '{o}' has the same name as a parameter or an input")
    causality = assign_causality(bg.elements, bonds, ports)
    st = build_structure(
        bg.elements, bonds, ports, causality, params, inputs, bg.outputs, bg.source or bg.name
    )
    return Model(
        name=bg.name,
        elements=MappingProxyType(dict(bg.elements)),
        bonds=tuple(bonds),
        parameters=MappingProxyType(dict(bg.parameters)),
        causality=causality,
        outputs=MappingProxyType(dict(bg.outputs)),
        source=bg.source,
        ports=MappingProxyType(dict(bg.ports)),
        _structure=st,
    )
