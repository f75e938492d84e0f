"""Symbolic state equations with SymPy (on demand; never on the numeric path)."""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from ..errors import CausalityError
from ._nonlinear import component_order, is_loop
from ._structure import Coef, Definition, NLTerm, Structure

__all__ = ["Equations", "derive_symbolic"]


def _latex_name(name: str) -> str:
    elem, _, var = name.rpartition(".")
    if elem and var in ("p", "q", "e", "f"):
        return f"{var}_{{\\mathrm{{{elem}}}}}"
    return f"\\mathrm{{{name}}}"


@dataclass(frozen=True)
class Equations:
    """State equations ``d(state)/dt = rhs`` and outputs, as SymPy expressions.

    Attributes
    ----------
    states, inputs, outputs : tuple of str
    rhs : tuple of sympy.Expr
        Time derivative of each state.
    output_exprs : tuple of sympy.Expr
    dependent : tuple of (str, sympy.Expr)
        States of storage in derivative causality, as functions of the others.
    symbols : dict
        Name -> SymPy symbol for states, inputs and parameters.
    """

    name: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    rhs: tuple
    output_exprs: tuple
    dependent: tuple
    symbols: dict

    def to_text(self) -> str:
        """Equations in the paper's form, ``dp/dt = ...``, one per line."""
        lines = [f"state equations of '{self.name}' ({len(self.states)} states):"]
        for s, r in zip(self.states, self.rhs, strict=True):
            lines.append(f"  d{s}/dt = {sympy.sstr(r)}")
        for s, r in self.dependent:
            lines.append(f"  {s} = {sympy.sstr(r)}    (dependent: derivative causality)")
        if self.outputs:
            lines.append("outputs:")
            for o, r in zip(self.outputs, self.output_exprs, strict=True):
                lines.append(f"  {o} = {sympy.sstr(r)}")
        return "\n".join(lines)

    def to_latex(self) -> str:
        """Equations as a LaTeX ``align`` environment."""
        names = {sym: _latex_name(n) for n, sym in self.symbols.items()}
        rows = []
        for s, r in zip(self.states, self.rhs, strict=True):
            lhs = _latex_name(s)
            rows.append(f"\\dot{{{lhs}}} &= {sympy.latex(r, symbol_names=names)}")
        for s, r in self.dependent:
            rows.append(f"{_latex_name(s)} &= {sympy.latex(r, symbol_names=names)}")
        for o, r in zip(self.outputs, self.output_exprs, strict=True):
            rows.append(f"{_latex_name(o)} &= {sympy.latex(r, symbol_names=names)}")
        return "\\begin{align}\n" + " \\\\\n".join(rows) + "\n\\end{align}"

    def jacobian(self):
        """``(A, B)`` as SymPy matrices: d rhs / d states, d rhs / d inputs."""
        xs = [self.symbols[s] for s in self.states]
        us = [self.symbols[u] for u in self.inputs]
        F = sympy.Matrix(self.rhs)
        return F.jacobian(xs) if xs else sympy.zeros(0, 0), F.jacobian(us) if us else None


def derive_symbolic(st: Structure, name: str) -> Equations:
    """Symbolic state equations of a causal structure."""
    syms: dict[str, sympy.Symbol] = {}
    for s in st.states:
        syms[s] = sympy.Symbol(s)
    for u in st.inputs:
        syms[u] = sympy.Symbol(u)
    for p in st.params:
        syms[p] = sympy.Symbol(p)
    kval = [sympy.Float(v) for _, v in st.constants]
    v = [sympy.Symbol(f"_rate{i}") for i in range(len(st.deriv_elem))]
    z: list = [None] * len(st.defs)

    def coef(c: Coef):
        if c.expr is None:
            return sympy.nsimplify(c.value) if float(c.value).is_integer() else sympy.Float(c.value)
        return (
            sympy.Integer(int(c.sign)) * c.expr.sympy(syms) ** c.power
            if c.sign in (1.0, -1.0)
            else sympy.Float(c.sign) * c.expr.sympy(syms) ** c.power
        )

    def var(vv):
        kind, j = vv
        if kind == "z":
            return z[j]
        if kind == "x":
            return syms[st.states[j]]
        if kind == "u":
            return syms[st.inputs[j]]
        if kind == "k":
            return kval[j]
        return v[j]

    def lin(terms):
        return sympy.Add(*[coef(c) * var(vv) for c, vv in terms])

    def nl(t: NLTerm):
        env = dict(syms)
        env.update({n: lin(terms) for n, terms in t.env.items()})
        g = t.expr.sympy(env)
        out = (
            sympy.Float(t.sign) * g**t.power
            if t.sign not in (1.0, -1.0)
            else int(t.sign) * g**t.power
        )
        return out * (var(t.times) if t.times is not None else 1)

    def define(d: Definition):
        if d.sym is not None:
            return nl(d.sym)
        return lin(d.lin) + sympy.Add(*[nl(t) for t in d.nl])

    for group in component_order(st, symbolic=True):
        if not is_loop(group, st, symbolic=True):
            z[group[0]] = define(st.defs[group[0]])
            continue
        unknowns = [sympy.Symbol(f"_z{i}") for i in group]
        for i, s in zip(group, unknowns, strict=True):
            z[i] = s
        eqs = [sympy.Eq(s, define(st.defs[i])) for i, s in zip(group, unknowns, strict=True)]
        sol = sympy.solve(eqs, unknowns, dict=True)
        if len(sol) != 1:
            names = ", ".join(f"'{st.defs[i].by}'" for i in group)
            raise CausalityError(f"algebraic loop through {names} has no unique solution")
        for i, s in zip(group, unknowns, strict=True):
            z[i] = sol[0][s]
    rates = [lin(r) for r in st.rates]
    outs = [define(d) for d in st.out_defs]
    dependent = []
    if v:
        xs = [syms[s] for s in st.states]
        cons = [lin(c) for c in st.deriv_constraint]
        eqs = [
            sympy.Eq(v[d], sum(sympy.diff(cons[d], x) * r for x, r in zip(xs, rates, strict=True)))
            for d in range(len(v))
        ]
        sol = sympy.solve(eqs, v, dict=True)
        if len(sol) != 1:
            raise CausalityError("derivative causality has no unique symbolic solution")
        rates = [r.subs(sol[0]) for r in rates]
        outs = [o.subs(sol[0]) for o in outs]
        dependent = [(s, sympy.simplify(c)) for s, c in zip(st.deriv_state, cons, strict=True)]
    return Equations(
        name=name,
        states=tuple(st.states),
        inputs=tuple(st.inputs),
        outputs=tuple(st.outputs),
        rhs=tuple(sympy.expand(r) for r in rates),
        output_exprs=tuple(sympy.expand(o) for o in outs),
        dependent=tuple(dependent),
        symbols=syms,
    )
