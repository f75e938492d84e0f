"""Causal equations of a bond graph: what each element computes, from what.

Every bond has two variables, its effort ``e`` (index ``2*b``) and flow ``f``
(index ``2*b + 1``). With causality assigned, each is computed by exactly one
element as a sum of linear terms and (for nonlinear models) nonlinear terms of

* ``("z", i)``: another bond variable,
* ``("x", k)``: a state (p of an I, q of a C in integral causality),
* ``("u", j)``: an input,
* ``("v", d)``: the rate of a storage element in derivative causality,
* ``("k", c)``: the fixed value of constant-source pseudo-input ``c``.

Linear coefficients keep the parameter expression they came from, so the same
structure serves the numeric (sparse) and the symbolic (SymPy) derivations.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass

from ..errors import CausalityError, ModelError
from ._causality import Causality
from ._elements import LAW_VARIABLE, Bond, Element
from ._expr import Expr, NonlinearError

__all__ = ["Var", "Coef", "NLTerm", "Definition", "Structure", "build_structure"]

Var = tuple[str, int]


@dataclass(frozen=True)
class Coef:
    """A linear coefficient ``sign * expr**power`` with its numeric value."""

    value: float
    sign: float = 1.0
    expr: Expr | None = None
    power: int = 1


ONE = Coef(1.0)
MINUS = Coef(-1.0, -1.0)


@dataclass(frozen=True)
class NLTerm:
    """``sign * g**power * times``, with ``g`` the expression evaluated on ``env``.

    ``env`` maps each non-parameter name of ``g`` to a list of linear terms.
    """

    expr: Expr
    env: Mapping[str, tuple[tuple[Coef, Var], ...]]
    power: int = 1
    times: Var | None = None
    sign: float = 1.0


class Definition:
    """How one variable is computed: linear terms plus nonlinear terms."""

    __slots__ = ("lin", "nl", "by", "sym")

    def __init__(
        self,
        lin: list | None = None,
        nl: list | None = None,
        by: str = "",
        sym: NLTerm | None = None,
    ) -> None:
        self.lin: list[tuple[Coef, Var]] = lin if lin is not None else []
        self.nl: list[NLTerm] = nl if nl is not None else []
        self.by = by  # the element that computes it
        self.sym = sym  # the modulating expression as written, for SymPy


@dataclass
class Structure:
    """All causal equations of a model."""

    n_bonds: int
    defs: list[Definition]  # per bond variable, length 2*n_bonds
    states: list[str]
    state_elem: list[str]
    rates: list[list[tuple[Coef, Var]]]  # dx_k/dt as linear terms of z
    deriv_elem: list[str]  # storage in derivative causality, by v index
    deriv_state: list[str]
    deriv_constraint: list[list[tuple[Coef, Var]]]  # x_d as linear terms of z
    inputs: list[str]
    constants: list[tuple[str, float]]  # pseudo-inputs of constant sources (name, value)
    outputs: list[str]
    out_defs: list[Definition]
    params: Mapping[str, float]
    nonlinear: list[str]  # elements that make the model nonlinear


def _power(val: float, power: int, x: Element, attr: str) -> float:
    """``val**power`` for a coefficient of element ``x``; an error naming it if that fails.

    Python's float power raises (OverflowError, ZeroDivisionError) where NumPy
    would return inf: a subnormal value (1e-320) has no finite reciprocal, and a
    resistance of 0 in conductance causality (f = e/R) divides by zero.
    """
    try:
        out = val**power
    except (OverflowError, ZeroDivisionError):
        out = math.inf
    if math.isfinite(out):
        return out
    what = {1: x.name, -1: f"1/{x.name}"}.get(power, f"{x.name}**{power}")
    where = f"element '{x.name}' {attr} {val!r}"
    if val == 0.0 and x.kind == "R":
        raise ModelError(
            f"{where}: causality makes this resistance compute its flow from its effort "
            f"(f = e/R), which divides by zero; give R > 0, or a graph where it receives its flow"
        )
    if val == 0.0:
        raise ModelError(f"{where}: the coefficient {what} divides by zero")
    raise ModelError(
        f"{where}: the coefficient {what} overflows (beyond {sys.float_info.max:.3g}); "
        "scale the model's units so that its values stay within about 1e-300 .. 1e300"
    )


def _output(name: str, text: str, params, ref, nonlinear: list[str]) -> Definition:
    """An output: a name (``K.q``) or an expression of names (``0.1*R.q + 0.07*M1.q``)."""
    from ._expr import parse_expr

    where = f"output '{name}'"
    ex = parse_expr(text, where=where)
    env = {n: tuple(ref(n, where)) for n in ex.names if n not in params}
    try:
        c0, lin = ex.linear_form(params, where)
    except NonlinearError:
        nonlinear.append(f"output {name}")
        return Definition(nl=[NLTerm(ex, env)], by=name, sym=NLTerm(ex, env))
    if c0 != 0.0:
        raise ModelError(
            f"{where}: '{text}' has a constant offset ({c0:g}); an output must be "
            "a linear combination of states, inputs and bond variables (or nonlinear)"
        )
    terms: list[tuple[Coef, Var]] = []
    for n, c in lin.items():
        terms.extend((Coef(c * k.value, c * k.sign, k.expr, k.power), v) for k, v in env[n])
    sym = None if len(ex.names) == 1 and text.strip() in ex.names else NLTerm(ex, env)
    return Definition(lin=terms, by=name, sym=sym)


def build_structure(
    elements: Mapping[str, Element],
    bonds: list[Bond],
    ports: Mapping[str, list[int]],
    causality: Causality,
    params: Mapping[str, float],
    inputs: list[str],
    outputs: Mapping[str, str],
    source: str,
) -> Structure:
    """Turn a causal bond graph into its causal equations."""
    nb = len(bonds)
    defs = [Definition() for _ in range(2 * nb)]
    states: list[str] = []
    state_elem: list[str] = []
    rates: list[list[tuple[Coef, Var]]] = []
    deriv_elem: list[str] = []
    deriv_state: list[str] = []
    deriv_constraint: list[list[tuple[Coef, Var]]] = []
    constants: list[tuple[str, float]] = []
    nonlinear: list[str] = []
    inputs = list(inputs)
    input_index = {n: i for i, n in enumerate(inputs)}
    state_of: dict[str, int] = {}
    dep_of: dict[str, int] = {}

    def e(b: int) -> Var:
        return ("z", 2 * b)

    def f(b: int) -> Var:
        return ("z", 2 * b + 1)

    def recv(name: str, b: int) -> bool:
        return causality.receives_effort(bonds[b], name)

    def sign(name: str, b: int) -> float:
        return 1.0 if bonds[b].head == name else -1.0

    def coef(x: Element, attr: str, power: int = 1, s: float = 1.0) -> Coef:
        ex: Expr = getattr(x, attr)
        val = ex.evaluate(params)
        return Coef(s * _power(val, power, x, attr), s, ex, power)

    # States first, so that references to them resolve.
    for name, x in elements.items():
        if x.kind in ("I", "C"):
            b = ports[name][0]
            st = f"{name}.{'p' if x.kind == 'I' else 'q'}"
            if name in causality.derivative:
                dep_of[name] = len(deriv_elem)
                deriv_elem.append(name)
                deriv_state.append(st)
            else:
                state_of[name] = len(states)
                states.append(st)
                state_elem.append(name)

    def ref(name: str, where: str) -> list[tuple[Coef, Var]]:
        """Linear terms of a named quantity (input, output, ELEMENT.e/f/p/q)."""
        if name in input_index:
            return [(ONE, ("u", input_index[name]))]
        if name in outputs:
            return output_terms(name, where)
        elem, _, var = name.rpartition(".")
        x = elements.get(elem)
        if x is None or not var:
            raise ModelError(
                f"{where}: unknown name '{name}'; expected a parameter, an input, an output, "
                "or ELEMENT.e / ELEMENT.f / ELEMENT.p / ELEMENT.q of an existing element"
            )
        bl = ports[elem]
        if var in ("p", "q"):
            want = "I" if var == "p" else "C"
            if x.kind != want:
                raise ModelError(
                    f"{where}: '{name}': .{var} needs an {want} element, "
                    f"but '{elem}' is a {x.kind_name}"
                )
            if elem in state_of:
                return [(ONE, ("x", state_of[elem]))]
            b = bl[0]
            k = coef(x, "value", 1, sign(elem, b)) if x.value is not None else None
            if k is None:
                raise CausalityError(
                    f"{where}: '{name}' is a dependent state of a nonlinear "
                    "element in derivative causality"
                )
            return [(k, f(b) if x.kind == "I" else e(b))]
        if x.kind in ("0", "1"):
            if (var, x.kind) not in (("e", "0"), ("f", "1")):
                raise ModelError(
                    f"{where}: '{name}': a {x.kind_name} has one common "
                    f"{'effort' if x.kind == '0' else 'flow'}; use '{elem}."
                    f"{'e' if x.kind == '0' else 'f'}', or name one of its bonds' elements"
                )
            return [(ONE, e(bl[0]) if var == "e" else f(bl[0]))]
        if x.kind in ("TF", "MTF", "GY", "MGY"):
            if var not in ("e1", "f1", "e2", "f2"):
                raise ModelError(f"{where}: '{name}': a {x.kind_name} has e1, f1, e2, f2")
            b = bl[int(var[1]) - 1]
            return [(ONE, e(b) if var[0] == "e" else f(b))]
        if var not in ("e", "f"):
            raise ModelError(f"{where}: '{name}': expected .e or .f of a {x.kind_name}")
        b = bl[0]
        return [(ONE, e(b) if var == "e" else f(b))]

    def output_terms(name: str, where: str) -> list[tuple[Coef, Var]]:
        """Linear terms of an output used inside another expression."""
        from ._expr import parse_expr

        ex = parse_expr(outputs[name], where=f"output '{name}'")
        if ex.source in ex.names:  # a plain reference
            return ref(ex.source, where)
        try:
            c0, lin = ex.linear_form(params, f"output '{name}'")
        except NonlinearError:
            raise ModelError(
                f"{where}: output '{name}' ({outputs[name]}) is nonlinear; only a "
                "linear output can be used inside another expression"
            ) from None
        if c0 != 0.0:
            raise ModelError(f"{where}: output '{name}' has a constant offset")
        terms: list[tuple[Coef, Var]] = []
        for n, c in lin.items():
            terms.extend(
                (Coef(c * k.value, c * k.sign, k.expr, k.power), v) for k, v in ref(n, where)
            )
        return terms

    def modulation(x: Element, ex: Expr, what: str) -> tuple[list, list[NLTerm]]:
        """Linear terms (and NLTerms) of a modulating expression."""
        where = f"element '{x.name}' {what}"
        env = {n: tuple(ref(n, where)) for n in ex.names if n not in params}
        try:
            c0, lin = ex.linear_form(params, where)
        except NonlinearError:
            nonlinear.append(x.name)
            return [], [NLTerm(ex, env)]
        terms: list[tuple[Coef, Var]] = []
        for n, c in lin.items():
            terms.extend((Coef(c * k.value, c * k.sign, k.expr, k.power), v) for k, v in env[n])
        if c0 != 0.0:
            terms.append((ONE, ("k", len(constants))))
            constants.append((x.name, c0))
        return terms, []

    for name, x in elements.items():
        k = x.kind
        bl = ports[name]
        if k in ("Se", "Sf", "MSe", "MSf", "De", "Df"):
            b = bl[0]
            target = e(b) if k in ("Se", "MSe", "Df") else f(b)
            d = defs[target[1]]
            d.by = name
            if k in ("De", "Df"):
                continue  # a sensor imposes zero flow (De) or zero effort (Df)
            if x.input is not None:
                d.lin.append((ONE, ("u", input_index[x.input])))
            elif x.expr is not None:
                d.lin, d.nl = modulation(x, x.expr, "expr")
                env = {n: tuple(ref(n, name)) for n in x.expr.names if n not in params}
                d.sym = NLTerm(x.expr, env)
            else:
                val = x.value.evaluate(params)
                if val != 0.0:  # a zero source (a wall, an open circuit) adds no input
                    d.lin.append((ONE, ("k", len(constants))))
                    constants.append((name, val))
        elif k in ("I", "C"):
            b = bl[0]
            s = sign(name, b)
            # I: f = p/I, dp/dt = e. C: e = q/C, dq/dt = f (element flow = s * bond flow).
            out_v, rate_v = (f(b), e(b)) if k == "I" else (e(b), f(b))
            s_out = s if k == "I" else 1.0
            s_rate = 1.0 if k == "I" else s
            if name in state_of:
                i = state_of[name]
                d = defs[out_v[1]]
                d.by = name
                if x.law is not None:
                    nonlinear.append(name)
                    d.nl.append(NLTerm(x.law, {LAW_VARIABLE[k]: ((ONE, ("x", i)),)}, sign=s_out))
                else:
                    d.lin.append((coef(x, "value", -1, s_out), ("x", i)))
                rates.append([(Coef(s_rate, s_rate), rate_v)])
            else:
                di = dep_of[name]
                if x.law is not None:
                    nonlinear.append(name)
                d = defs[rate_v[1]]
                d.by = name
                d.lin.append((Coef(s_rate, s_rate), ("v", di)))
                kk = coef(x, "value", 1, s_out) if x.value is not None else Coef(float("nan"))
                deriv_constraint.append([(kk, out_v)])
        elif k == "R":
            b = bl[0]
            s = sign(name, b)
            if not recv(name, b):  # resistance causality: e = R * (s f)
                d = defs[2 * b]
                d.by = name
                if x.law is not None:
                    nonlinear.append(name)
                    d.nl.append(NLTerm(x.law, {"f": ((Coef(s, s), f(b)),)}))
                else:
                    d.lin.append((coef(x, "value", 1, s), f(b)))
            else:  # conductance causality: s f = e / R
                if x.law is not None:
                    raise CausalityError(
                        f"{x.label()}: its law gives e as a function of f, but causality "
                        "makes it compute f from e (conductance form); give a linear value, "
                        "or change the graph so that it receives its flow"
                    )
                d = defs[2 * b + 1]
                d.by = name
                d.lin.append((coef(x, "value", -1, s), e(b)))
        elif k in ("TF", "MTF", "GY", "MGY"):
            b1, b2 = bl
            gy = k in ("GY", "MGY")
            ratio = x.ratio
            where = f"element '{name}' ratio"
            const = ratio.is_constant(params)
            if not const:
                nonlinear.append(name)
                env = {n: tuple(ref(n, where)) for n in ratio.names if n not in params}
            r1 = recv(name, b1)

            e1, f1, e2, f2 = e(b1), f(b1), e(b2), f(b2)
            if not gy:
                # receives e1 and f2: e2 = e1/r, f1 = f2/r; else e1 = r e2, f2 = r f1
                eqs = [(e2, e1, -1), (f1, f2, -1)] if r1 else [(e1, e2, 1), (f2, f1, 1)]
            else:
                # sets both efforts: e1 = r f2, e2 = r f1; else f2 = e1/r, f1 = e2/r
                eqs = [(e1, f2, 1), (e2, f1, 1)] if not r1 else [(f2, e1, -1), (f1, e2, -1)]
            for target, src, power in eqs:
                d = defs[target[1]]
                d.by = name
                if const:
                    d.lin.append((coef(x, "ratio", power), src))
                else:
                    d.nl.append(NLTerm(ratio, env, power=power, times=src))
        elif k in ("0", "1"):
            # 0: one bond brings the effort; all share it; its flow closes the sum.
            # 1: one bond brings the flow; all share it; its effort closes the sum.
            zero = k == "0"
            strong = [b for b in bl if recv(name, b) is zero]
            ks = strong[0]
            shared = (lambda b: e(b)) if zero else (lambda b: f(b))
            summed = (lambda b: f(b)) if zero else (lambda b: e(b))
            sk = sign(name, ks)
            for b in bl:
                if b == ks:
                    continue
                d = defs[shared(b)[1]]
                d.by = name
                d.lin.append((ONE, shared(ks)))
            d = defs[summed(ks)[1]]
            d.by = name
            for b in bl:
                if b != ks:
                    c = -sk * sign(name, b)
                    d.lin.append((Coef(c, c), summed(b)))
    out_names = list(outputs)
    out_defs = []
    for oname in out_names:
        out_defs.append(_output(oname, outputs[oname], params, ref, nonlinear))
    return Structure(
        n_bonds=nb,
        defs=defs,
        states=states,
        state_elem=state_elem,
        rates=rates,
        deriv_elem=deriv_elem,
        deriv_state=deriv_state,
        deriv_constraint=deriv_constraint,
        inputs=inputs,
        constants=constants,
        outputs=out_names,
        out_defs=out_defs,
        params=params,
        nonlinear=list(dict.fromkeys(nonlinear)),
    )
