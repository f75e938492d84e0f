"""The compiled form (CasADi) against the interpretive reference, on every example and built-in.

Tolerances, and why:

* right-hand side and outputs: the compiled and interpretive forms evaluate the
  same terms in IEEE double precision, in the same causal order; they differ
  only by rounding (summation order, CasADi's symbolic solve of the algebraic
  loops against NumPy's inverse, and, for linear models, whose interpretive
  right-hand side is the sparse-eliminated ``A x + B u``, the elimination).
  Rounding is bounded by a small multiple of ``eps * S`` with ``S = |df/dx| |x|
  + |df/du| |u| + |f|`` the size of the terms summed; we allow
  ``1e-12 * S`` (about 4500 eps: loop and elimination condition numbers to ~1e3);
* Jacobians against central finite differences of the interpretive
  right-hand side with steps ``h_j = 1e-5 max(1, |x_j|)``: the rounding error
  of a difference is about ``eps S / h``, 2e-11 S (measured: 3e-11 S at worst),
  and the truncation error ``h^2 |f'''| / 6`` below 1e-10 S for these laws
  (cubic springs, tanh, products, and the piecewise-linear stall caps away from
  their corners, which the seeded random points are); we allow ``1e-9 S /
  max(1, |x_j|)`` + 1e-12 per entry (ten times the larger bound);
* linearisation against the SymPy reference: both are exact tangents, derived
  two ways (algorithmic differentiation; SymPy derivatives, then the sparse
  linear elimination), so they differ by rounding only (measured: 1.6e-13 of a
  row's largest entry); we allow 1e-11 of the largest entry of each row.

Measured for the right-hand side and outputs: at most 8e-14 S (the feather's
algebraic loop, solved symbolically here and by sparse elimination there).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from gustwing.bondgraph import BondGraph, load_model
from gustwing.bondgraph._compiled import cache_info
from gustwing.errors import CausalityError
from gustwing.examples import EXAMPLES_DIR, chain, mass_spring_damper, resistor_loop
from gustwing.models import builtin, default_parameters

BUILTIN_CASES = [
    ("feather", {}),
    ("feather-printed", {}),
    ("wing", {}),
    ("gms", {}),
    ("wing-gms", {}),
    ("wing", {"aero": "unsteady", "stall": True}),
    ("wing-gms", {"aero": "unsteady", "stall": True}),
    ("wing", {"aero": "quasi-steady"}),
    ("wing-gms", {"aero": "quasi-steady"}),
]
FILES = sorted(p.name for p in EXAMPLES_DIR.glob("*.toml"))
_MODELS: dict[str, object] = {}


def model_of(case: str):
    """A model by test id (cached: building wing-gms takes 0.1 s)."""
    if case not in _MODELS:
        kind, _, rest = case.partition(":")
        if kind == "file":
            _MODELS[case] = load_model(EXAMPLES_DIR / rest)
        elif kind == "py":
            _MODELS[case] = {
                "msd": lambda: mass_spring_damper(),
                "chain4": lambda: chain(4),
                "resistor-loop": lambda: resistor_loop(),
                "resistor-loop-nl": lambda: resistor_loop(c_law="2*q + q**3"),
            }[rest]().build()
        else:
            name, kw = BUILTIN_CASES[int(rest)]
            _MODELS[case] = builtin(name, **kw).build()
    return _MODELS[case]


CASES = (
    [f"file:{f}" for f in FILES]
    + [f"py:{n}" for n in ("msd", "chain4", "resistor-loop", "resistor-loop-nl")]
    + [f"builtin:{i}" for i in range(len(BUILTIN_CASES))]
)


def ids(case: str) -> str:
    kind, _, rest = case.partition(":")
    if kind != "builtin":
        return rest
    name, kw = BUILTIN_CASES[int(rest)]
    return name + "".join(f"-{v}" if v is not True else f"-{k}" for k, v in kw.items())


def points(model, n: int = 3, seed: int = 7):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.standard_normal(len(model.states)), rng.standard_normal(len(model.inputs))


def term_scale(cm, x, u, f, which: str = "rhs"):
    """``|dF/dx| |x| + |dF/du| |u| + |F|``: the size of the terms summed into ``F``."""
    jx, ju = (cm.jac_x, cm.jac_u) if which == "rhs" else (cm.out_jac_x, cm.out_jac_u)
    return abs(jx(0.0, x, u)) @ np.abs(x) + abs(ju(0.0, x, u)) @ np.abs(u) + np.abs(f)


@pytest.mark.parametrize("case", CASES, ids=ids)
def test_rhs_and_outputs_equal_the_interpretive_path(case):
    model = model_of(case)
    cm = model.compiled()
    assert (cm.states, cm.inputs, cm.outputs) == (
        model.states,
        model.inputs,
        model.output_names,
    )
    for x, u in points(model):
        f_ref, y_ref = model.rhs(0.0, x, u), model.output(0.0, x, u)
        f, y = cm.rhs(0.0, x, u), cm.output(0.0, x, u)
        assert f.shape == f_ref.shape and y.shape == y_ref.shape
        assert np.all(np.abs(f - f_ref) <= 1e-12 * term_scale(cm, x, u, f_ref)), case
        assert np.all(np.abs(y - y_ref) <= 1e-12 * term_scale(cm, x, u, y_ref, "out")), case


def fd_jacobians(fun, x, u):
    """Central differences of ``fun(x, u)`` in ``x`` and ``u``; steps 1e-5 max(1, |.|)."""

    def columns(g, v):
        out = []
        for j in range(v.size):
            h = 1e-5 * max(1.0, abs(v[j]))
            d = np.zeros(v.size)
            d[j] = h
            out.append((g(v + d) - g(v - d)) / (2 * h))
        return np.column_stack(out) if out else np.zeros((fun(x, u).size, 0))

    return columns(lambda xx: fun(xx, u), x), columns(lambda uu: fun(x, uu), u)


@pytest.mark.parametrize("case", CASES, ids=ids)
def test_jacobians_equal_finite_differences_of_the_interpretive_path(case):
    model = model_of(case)
    cm = model.compiled()
    for x, u in points(model, n=1, seed=3):
        for which, fun in (
            ("rhs", lambda xx, uu: model.rhs(0.0, xx, uu)),
            ("out", lambda xx, uu: model.output(0.0, xx, uu)),
        ):
            jx, ju = (cm.jac_x, cm.jac_u) if which == "rhs" else (cm.out_jac_x, cm.out_jac_u)
            Jx, Ju = jx(0.0, x, u), ju(0.0, x, u)
            for J in (Jx, Ju):
                assert isinstance(J, sp.csc_matrix)
                assert J.indices.dtype == np.int32 and J.indptr.dtype == np.int32
            Fx, Fu = fd_jacobians(fun, x, u)
            S = term_scale(cm, x, u, fun(x, u), which)[:, None]
            tol_x = 1e-9 * S / np.maximum(1.0, np.abs(x))[None, :] + 1e-12
            tol_u = 1e-9 * S / np.maximum(1.0, np.abs(u))[None, :] + 1e-12
            assert np.all(np.abs(Jx.toarray() - Fx) <= tol_x), (case, which, "x")
            assert np.all(np.abs(Ju.toarray() - Fu) <= tol_u), (case, which, "u")


def assert_same_statespace(a, b):
    assert (a.states, a.inputs, a.outputs) == (b.states, b.inputs, b.outputs)
    for key in "ABCD":
        M, R = getattr(a, key), getattr(b, key)
        scale = np.maximum(np.abs(R).max(axis=1, keepdims=True), 1e-300) if R.size else R
        assert np.all(np.abs(M - R) <= 1e-11 * scale + 1e-300), key
    assert a.dependent.keys() == b.dependent.keys()
    for s, row in a.dependent.items():
        assert row.keys() == b.dependent[s].keys()
        for k, v in row.items():
            assert v == pytest.approx(b.dependent[s][k], rel=1e-12)


LINEARIZE = [
    c
    for c in CASES
    if c not in ("builtin:6", "builtin:8")  # wing-gms nonlinear: SymPy 10 s each, see below
]


@pytest.mark.parametrize("case", LINEARIZE, ids=ids)
def test_linearize_from_the_compiled_jacobians_equals_the_sympy_reference(case):
    model = model_of(case)
    for x, u in [(np.zeros(len(model.states)), np.zeros(len(model.inputs))), *points(model, 1)]:
        a = model.linearize(x, u)
        b = model.linearize(x, u, method="sympy")
        assert a.name == b.name
        assert_same_statespace(a, b)


@pytest.mark.slow
@pytest.mark.parametrize("case", ["builtin:6", "builtin:8"], ids=ids)
def test_linearize_wing_gms_nonlinear_equals_the_sympy_reference(case):
    model = model_of(case)
    x, u = next(points(model, 1, seed=11))
    assert_same_statespace(model.linearize(x, u), model.linearize(x, u, method="sympy"))


def test_linearize_keeps_the_dependent_states():
    bg = BondGraph("pair")
    bg.add("F", "Se", input="F")
    bg.add("J", "1")
    bg.add("M1", "I", value=2.0)
    bg.add("M2", "I", value=3.0)
    bg.add("K", "C", law="4*q + 40*q**3")
    for e in ("M1", "M2", "K"):
        bg.connect("J", e)
    bg.connect("F", "J")
    model = bg.build()
    ss = model.linearize({"K.q": 0.2})
    assert dict(ss.dependent) == {"M2.p": {"M1.p": pytest.approx(1.5, rel=1e-15)}}
    assert_same_statespace(ss, model.linearize({"K.q": 0.2}, method="sympy"))


def rebuilt(name: str, kw: dict, **overrides):
    return builtin(name, default_parameters().updated(overrides), **kw).build()


def test_a_parameter_change_reuses_the_compiled_functions():
    """Parameters are run-time values: a sweep compiles once per structure.

    V_flight enters through folded coefficients (the lag rates 2 V b / c), the
    lift expression and its stall cap; m_skeleton the dependent-rate matrix of
    the derivative causality; k_root an element value."""
    kw = {"aero": "unsteady", "stall": True}
    base = model_of("builtin:6")  # wing-gms, unsteady, stall
    cm0 = base.compiled()
    before = cache_info()
    for over in ({"V_flight": 9.5}, {"m_skeleton": 0.2}, {"k_root": 2.0, "V_flight": 7.0}):
        model = rebuilt("wing-gms", kw, **over)
        cm = model.compiled()
        assert cm.functions is cm0.functions
        assert not np.array_equal(cm.r, cm0.r)
        for x, u in points(model, 2, seed=5):
            f_ref = model.rhs(0.0, x, u)
            assert np.all(np.abs(cm.rhs(0.0, x, u) - f_ref) <= 1e-12 * term_scale(cm, x, u, f_ref))
    after = cache_info()
    assert after["misses"] == before["misses"] and after["hits"] == before["hits"] + 3


def loop_with_parameters(R1: float, R3: float) -> BondGraph:
    """The resistor loop of :func:`resistor_loop` with parameters and a nonlinear capacitor."""
    bg = resistor_loop(R1="R1", R2=2.0, R3="2*R3 - R3", c_law="2*q + q**3")  # type: ignore[arg-type]
    bg.name = "resistor-loop-p"
    bg.parameter("R1", R1)
    bg.parameter("R3", R3)
    bg.output("i", "R3.f")
    return bg


def test_loop_inverses_follow_the_parameters_without_recompiling():
    """The loop inverse (I - T)^-1 is an expression of p, not a number baked in."""
    a = loop_with_parameters(1.0, 3.0).build()
    b = loop_with_parameters(4.0, 0.5).build()
    ca_, cb = a.compiled(), b.compiled()
    assert ca_.functions is cb.functions
    assert ca_.functions.loops  # the loop is compiled as such
    for model, cm in ((a, ca_), (b, cb)):
        for x, u in points(model):
            f_ref = model.rhs(0.0, x, u)
            assert np.all(np.abs(cm.rhs(0.0, x, u) - f_ref) <= 1e-12 * term_scale(cm, x, u, f_ref))


def test_refusals_are_those_of_the_interpretive_path():
    loop = resistor_loop(r1_law="f + f**3").build()
    with pytest.raises(CausalityError, match="algebraic loop through .*'R1'"):
        loop.compiled()
    bg = BondGraph("bad")
    bg.add("F", "Se", input="F")
    bg.add("J", "1")
    bg.add("M1", "I", law="p/2 + p**3")
    bg.add("M2", "I", value=3.0)
    for t, h in (("F", "J"), ("J", "M1"), ("J", "M2")):
        bg.connect(t, h)
    with pytest.raises(CausalityError, match="derivative causality: 'M2'"):
        bg.build().compiled()


def test_a_repeated_build_costs_nothing():
    model = model_of("builtin:6")
    fns = model.compiled().functions
    assert fns.build_time > 0.0
    before = cache_info()
    name, kw = BUILTIN_CASES[6]
    again = builtin(name, **kw).build()  # a second build of the same model: found in the cache
    assert again is not model and again.compiled().functions is fns
    assert cache_info()["hits"] == before["hits"] + 1
