"""Numeric right-hand side of a (nonlinear) model, and its linearisation.

The causal equations are ordered once (topologically) and compiled into plain
Python/NumPy code: one assignment per bond variable, no SymPy at run time.
Linearisation replaces every nonlinear term by its tangent at the operating
point (exact derivatives of each element law, from SymPy, once) and hands the
result to the same sparse linear derivation as a linear model.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..errors import CausalityError
from ._expr import FUNCTIONS
from ._structure import Coef, Definition, NLTerm, Structure, Var

__all__ = [
    "compile_structure",
    "linearize_structure",
    "component_order",
    "is_loop",
    "rates_enter_linearly",
    "refuse_nonlinear_loop",
]


def _deps(d: Definition, symbolic: bool = False) -> list[int]:
    out = [j for _, (k, j) in d.lin if k == "z"]
    # the expression as written reads names whose coefficient may be 0 numerically
    # (K_amp = 0 in K_amp*(...)): SymPy still needs them computed first
    for t in [*d.nl, d.sym] if symbolic and d.sym is not None else d.nl:
        for terms in t.env.values():
            out.extend(j for _, (k, j) in terms if k == "z")
        if t.times is not None and t.times[0] == "z":
            out.append(t.times[1])
    return out


def component_order(st: Structure, symbolic: bool = False) -> list[list[int]]:
    """Strongly connected groups of bond variables, each after what it depends on.

    A group of more than one variable (or one that depends on itself) is an
    algebraic loop. ``symbolic``: also what modulating expressions read as
    written (for SymPy), not only their numeric linear form.
    """
    # here, not at the top: building a model needs no SciPy
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    nz = len(st.defs)
    rows, cols = [], []
    for i, d in enumerate(st.defs):
        for j in _deps(d, symbolic):
            rows.append(i)
            cols.append(j)
    G = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(nz, nz))
    n, labels = connected_components(G, directed=True, connection="strong")
    # Condensation and Kahn's algorithm over it.
    C = sp.csr_matrix(
        (np.ones(len(rows)), (labels[np.asarray(rows, int)], labels[np.asarray(cols, int)])),
        shape=(n, n),
    )
    C.setdiag(0)
    C.eliminate_zeros()
    C.data[:] = 1.0
    indeg = np.diff(C.indptr).copy()
    CT = C.T.tocsr()
    members: list[list[int]] = [[] for _ in range(n)]
    for i, c in enumerate(labels):
        members[c].append(i)
    order: list[list[int]] = []
    frontier = list(np.flatnonzero(indeg == 0))
    while frontier:
        order.extend(members[c] for c in frontier)
        nxt = []
        for c in frontier:
            for i in CT.indices[CT.indptr[c] : CT.indptr[c + 1]]:
                indeg[i] -= 1
                if indeg[i] == 0:
                    nxt.append(i)
        frontier = nxt
    return order


def refuse_nonlinear_loop(group: list[int], st: Structure) -> None:
    """Raise the CausalityError of an algebraic loop ``group`` through a nonlinear element
    (it would need an iterative solve at every step); a linear loop passes."""
    if any(st.defs[i].nl for i in group):
        names = ", ".join(f"'{x}'" for x in dict.fromkeys(st.defs[i].by for i in group))
        raise CausalityError(
            f"algebraic loop through {names} contains a nonlinear element: a nonlinear "
            "model must be free of such loops (make the loop linear, or add a small storage "
            "element to break it)"
        )


def is_loop(group: list[int], st: Structure, symbolic: bool = False) -> bool:
    """True if ``group`` (from :func:`component_order`) is an algebraic loop."""
    return len(group) > 1 or group[0] in _deps(st.defs[group[0]], symbolic)


def _var(v: Var) -> str:
    kind, j = v
    return {"z": f"z{j}", "x": f"x[{j}]", "u": f"u[{j}]", "k": f"k[{j}]", "v": f"v[{j}]"}[kind]


def _lin_code(terms) -> str:
    if not terms:
        return "0.0"
    return " + ".join(f"({c.value!r})*{_var(v)}" for c, v in terms)


def _nl_code(t: NLTerm, params) -> str:
    def rename(name: str) -> str:
        if name in t.env:
            return f"({_lin_code(t.env[name])})"
        return repr(float(params[name]))

    g = f"({t.expr.python(rename)})"
    s = f"({t.sign!r})*{g}" if t.power == 1 else f"({t.sign!r})/{g}"
    if t.times is not None:
        s += f"*{_var(t.times)}"
    return s


def _def_code(d: Definition, params) -> str:
    parts = [_lin_code(d.lin)] if d.lin else []
    parts += [_nl_code(t, params) for t in d.nl]
    return " + ".join(parts) if parts else "0.0"


def _ordered_code(st: Structure) -> tuple[list[str], dict[str, np.ndarray]]:
    """One assignment per bond variable in causal order; linear algebraic loops solved.

    A loop whose equations are all linear is solved once, here, as ``z_S =
    (I - T_SS)^-1 (terms from outside)``; a loop through a nonlinear element is
    refused (it would need an iterative solve at every step).
    """
    lines: list[str] = []
    loops: dict[str, np.ndarray] = {}
    for g in component_order(st):
        if not is_loop(g, st):
            lines.append(f"    z{g[0]} = {_def_code(st.defs[g[0]], st.params)}")
            continue
        refuse_nonlinear_loop(g, st)
        pos = {i: k for k, i in enumerate(g)}
        T = np.zeros((len(g), len(g)))
        ext = []
        for k, i in enumerate(g):
            outside = []
            for c, v in st.defs[i].lin:
                if v[0] == "z" and v[1] in pos:
                    T[k, pos[v[1]]] += c.value
                else:
                    outside.append((c, v))
            ext.append(_lin_code(outside))
        M = np.eye(len(g)) - T
        if abs(np.linalg.det(M)) < 1e-12 * max(1.0, np.abs(M).max()) ** len(g):
            names = ", ".join(f"'{x}'" for x in dict.fromkeys(st.defs[i].by for i in g))
            raise CausalityError(f"algebraic loop with no unique solution through {names}")
        key = f"_loop{len(loops)}"
        loops[key] = np.linalg.inv(M)
        lines.append(f"    _s = {key} @ _np.array([{', '.join(ext)}], dtype=float)")
        lines.extend(f"    z{i} = _s[{k}]" for k, i in enumerate(g))
    return lines, loops


def compile_structure(st: Structure) -> tuple[Callable, Callable, Callable]:
    """Compile ``(rhs(t, x, u), output(t, x, u), bonds(t, x, u))``.

    ``u`` holds the inputs followed by nothing else: the constant pseudo-inputs
    are baked in. ``bonds`` returns the array of all bond variables
    ``[e0, f0, e1, f1, ...]``.
    """
    lines, loops = _ordered_code(st)
    body = "\n".join(lines)
    rate = ", ".join(_lin_code(r) for r in st.rates)
    outs = ", ".join(_def_code(d, st.params) for d in st.out_defs)
    allz = ", ".join(f"z{i}" for i in range(len(st.defs)))
    cons = ", ".join(_lin_code(c) for c in st.deriv_constraint)
    src = (
        f"def _rhs(t, x, u, k, v):\n{body}\n    return _np.array([{rate}], dtype=float)\n\n"
        f"def _out(t, x, u, k, v):\n{body}\n    return _np.array([{outs}], dtype=float)\n\n"
        f"def _bonds(t, x, u, k, v):\n{body}\n    return _np.array([{allz}], dtype=float)\n\n"
        f"def _cons(t, x, u, k, v):\n{body}\n    return _np.array([{cons}], dtype=float)\n"
    )
    ns: dict = {"_np": np, **loops}
    ns.update({f"_f_{n}": fn for n, (fn, _) in FUNCTIONS.items()})
    exec(compile(src, f"<gustwing {len(st.defs)} bond variables>", "exec"), ns)  # noqa: S102
    kvals = np.array([v for _, v in st.constants], dtype=float)
    rhs, out, bonds = ns["_rhs"], ns["_out"], ns["_bonds"]
    nv = len(st.deriv_elem)
    if not nv:
        v0 = np.zeros(0)
        return (
            lambda t, x, u: rhs(t, x, u, kvals, v0),
            lambda t, x, u: out(t, x, u, kvals, v0),
            lambda t, x, u: bonds(t, x, u, kvals, v0),
        )
    rate_of = _dependent_rates(st, rhs, ns["_cons"], kvals)
    return (
        lambda t, x, u: rhs(t, x, u, kvals, rate_of(t, x, u)),
        lambda t, x, u: out(t, x, u, kvals, rate_of(t, x, u)),
        lambda t, x, u: bonds(t, x, u, kvals, rate_of(t, x, u)),
    )


def rates_enter_linearly(E, E1, f0, g1, c1, Hx1) -> bool:
    """Whether the dependent rates enter the right-hand side linearly (the same ``E``
    at the origin and at the test point) and the dependent states are ``H x``.

    ``E`` and ``E1`` are differences of right-hand sides (``f(v = e_j) - f(0)``), so
    each carries the rounding of the rows it was taken from: a row of 1e8 N (a
    stiff feather at a random point) cannot agree to better than about 1e-8.
    """
    scale = max(1.0, float(np.abs(E).max()))
    rounding = 64 * np.finfo(float).eps * np.maximum(np.abs(f0), np.abs(g1))[:, None]
    return bool(
        np.all(np.abs(E1 - E) <= 1e-12 * scale + rounding + 1e-9 * np.abs(E))
        and np.allclose(c1, Hx1, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(c1).max()))
    )


def _dependent_rates(st: Structure, rhs, cons, kvals) -> Callable:
    """Rates ``v`` of storage in derivative causality, for a nonlinear model.

    Supported when, as in a linear model, the dependent states are a linear
    function of the others (``x_d = H x``, e.g. an inertia rigidly tied to
    linear ones) and their rates enter the others' linearly (``dx/dt = f0 +
    E v``): then ``v = H dx/dt`` gives ``v = (I - H E)^-1 H f0``. Both are
    checked numerically at a random point; otherwise the model is refused.
    """
    names = ", ".join(f"'{n}'" for n in st.deriv_elem)
    refuse = CausalityError(
        f"storage in derivative causality: {names}; in a nonlinear model this needs the "
        "dependent states to be linear in the others and their rates to enter linearly "
        "(join the dependent inertias or compliances into one, or add a compliance/inertance "
        "between them)"
    )
    nx, nu, nv = len(st.states), len(st.inputs), len(st.deriv_elem)
    zx, zu, zv = np.zeros(nx), np.zeros(nu), np.zeros(nv)
    eye_x, eye_v = np.eye(nx), np.eye(nv)
    H = np.column_stack([cons(0.0, eye_x[j], zu, kvals, zv) for j in range(nx)]).reshape(nv, nx)
    f0 = rhs(0.0, zx, zu, kvals, zv)
    E = np.column_stack([rhs(0.0, zx, zu, kvals, eye_v[j]) - f0 for j in range(nv)])
    rng = np.random.default_rng(0)  # a fixed point: the check is repeatable
    x1, u1 = rng.standard_normal(nx), rng.standard_normal(nu)
    g1 = rhs(0.0, x1, u1, kvals, zv)
    E1 = np.column_stack([rhs(0.0, x1, u1, kvals, eye_v[j]) - g1 for j in range(nv)])
    c1 = cons(0.0, x1, u1, kvals, zv)
    if not rates_enter_linearly(E, E1, f0, g1, c1, H @ x1):
        raise refuse
    try:
        solve = np.linalg.inv(eye_v - H @ E)
    except np.linalg.LinAlgError:
        raise refuse from None
    HM = solve @ H

    def rate_of(t, x, u):
        return HM @ rhs(t, x, u, kvals, zv)

    return rate_of


def _value(terms, z, x, u, kv) -> float:
    src = {"z": z, "x": x, "u": u, "k": kv}
    return float(sum(c.value * src[k][j] for c, (k, j) in terms))


def linearize_structure(st: Structure, x0: np.ndarray, u0: np.ndarray) -> Structure:
    """The tangent linear structure at ``(x0, u0)`` (deviation variables).

    Constant pseudo-inputs drop out (their deviation is zero).
    """
    import sympy

    *_, bonds = compile_structure(st)
    z0 = bonds(0.0, x0, u0)
    kv = np.array([v for _, v in st.constants], dtype=float)

    def strip(terms):
        return [(c, v) for c, v in terms if v[0] != "k"]

    def tangent(d: Definition) -> Definition:
        lin = strip(d.lin)
        for t in d.nl:
            names = sorted(t.env)
            syms = {n: sympy.Symbol(f"_v{i}") for i, n in enumerate(names)}
            syms.update({p: sympy.Float(v) for p, v in st.params.items() if p in t.expr.names})
            g = t.expr.sympy(syms)
            vals = {syms[n]: _value(t.env[n], z0, x0, u0, kv) for n in names}
            g0 = float(g.subs(vals))
            times0 = 1.0 if t.times is None else _value([(Coef(1.0), t.times)], z0, x0, u0, kv)
            if t.times is not None:
                lin.append((Coef(t.sign * g0**t.power), t.times))
            for n in names:
                dg = float(sympy.diff(g, syms[n]).subs(vals))
                k = t.sign * t.power * g0 ** (t.power - 1) * dg * times0
                if k != 0.0:
                    lin.extend((Coef(k * c.value), v) for c, v in strip(t.env[n]))
        return Definition(lin, [], d.by, None)

    new_defs = [tangent(d) for d in st.defs]
    return replace(
        st,
        defs=new_defs,
        rates=[strip(r) for r in st.rates],
        out_defs=[tangent(d) for d in st.out_defs],
        constants=[],
        nonlinear=[],
    )
