"""Safe arithmetic expressions for element laws and modulations.

An expression is parsed once with :mod:`ast` and then used three ways: as a
linear form (coefficients, when it is linear), as compiled Python for the
numeric right-hand side, and as SymPy for printed equations. Only arithmetic,
names (dotted names such as ``K.q`` included) and a fixed set of functions are
allowed, so a model file cannot run code.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..errors import ModelError

__all__ = ["Expr", "parse_expr", "NonlinearError", "FUNCTIONS"]

#: Functions allowed in expressions: name -> (numpy callable, sympy name).
FUNCTIONS: dict[str, tuple[Callable, str]] = {
    "sin": (np.sin, "sin"),
    "cos": (np.cos, "cos"),
    "tan": (np.tan, "tan"),
    "exp": (np.exp, "exp"),
    "log": (np.log, "log"),
    "sqrt": (np.sqrt, "sqrt"),
    "abs": (np.abs, "Abs"),
    "tanh": (np.tanh, "tanh"),
    "sinh": (np.sinh, "sinh"),
    "cosh": (np.cosh, "cosh"),
    "atan": (np.arctan, "atan"),
    "atan2": (np.arctan2, "atan2"),
    "sign": (np.sign, "sign"),
    "min": (np.minimum, "Min"),
    "max": (np.maximum, "Max"),
}
CONSTANTS = {"pi": math.pi}
_ARITY = {"atan2": 2, "min": 2, "max": 2}  # the others take one argument


class NonlinearError(Exception):
    """Internal signal: the expression is not linear in its variables."""


def _dotted(node: ast.AST) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _dotted(node.value)
        return None if base is None else f"{base}.{node.attr}"
    return None


_BINOPS = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)


def _check(node: ast.AST, source: str, where: str, names: set[str]) -> None:
    """Reject anything that is not plain arithmetic; collect referenced names."""
    if isinstance(node, ast.Expression):
        _check(node.body, source, where, names)
    elif isinstance(node, ast.Constant):
        if not isinstance(node.value, (int, float)) or isinstance(node.value, bool):
            raise ModelError(
                f"{where}: expression '{source}': only numbers allowed, found {node.value!r}"
            )
    elif isinstance(node, (ast.Name, ast.Attribute)):
        name = _dotted(node)
        if name is None:
            raise ModelError(f"{where}: expression '{source}': malformed name")
        if name not in CONSTANTS:
            names.add(name)
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
        _check(node.operand, source, where, names)
    elif isinstance(node, ast.BinOp) and isinstance(node.op, _BINOPS):
        _check(node.left, source, where, names)
        _check(node.right, source, where, names)
    elif isinstance(node, ast.Call):
        fname = node.func.id if isinstance(node.func, ast.Name) else None
        if fname not in FUNCTIONS or node.keywords:
            raise ModelError(
                f"{where}: expression '{source}': unknown function {ast.unparse(node.func)!r}; "
                f"expected one of: {', '.join(sorted(FUNCTIONS))}"
            )
        arity = _ARITY.get(fname, 1)
        if len(node.args) != arity:
            # NumPy would take a second argument as its output array (a TypeError)
            raise ModelError(
                f"{where}: expression '{source}': function '{fname}' takes {arity} "
                f"argument{'s' if arity > 1 else ''}, found {len(node.args)}"
            )
        for arg in node.args:
            _check(arg, source, where, names)
    else:
        raise ModelError(
            f"{where}: expression '{source}': '{ast.unparse(node)}' is not allowed "
            "(only numbers, names, + - * / ** and functions)"
        )


@dataclass(frozen=True)
class Expr:
    """A parsed arithmetic expression.

    Attributes
    ----------
    source : str
        The text as written.
    names : frozenset of str
        The variable and parameter names it references (dotted names kept whole).
    """

    source: str
    names: frozenset[str]
    parsed: ast.Expression | None = field(default=None, compare=False, repr=False)

    @property
    def tree(self) -> ast.Expression:
        """The syntax tree (parsed on first use: renamed copies often never need it)."""
        if self.parsed is None:
            object.__setattr__(self, "parsed", _parse(self.source))
        return self.parsed  # type: ignore[return-value]

    # -- transformations --------------------------------------------------------
    def rename(self, mapping: Mapping[str, str] | Callable[[str], str]) -> Expr:
        """The same expression with referenced names replaced."""
        fn = mapping if callable(mapping) else (lambda n: mapping.get(n, n))
        # Splice the new names into the text at the old names' positions (found once
        # per source); a component copied a thousand times costs string joins, not
        # tree walks. The result parses to the same, already checked, structure.
        raw = self.source.encode("utf-8")
        out, last = [], 0
        for start, end, name in _name_spans(self.source, self.tree):
            out += [raw[last:start], fn(name).encode("utf-8")]
            last = end
        out.append(raw[last:])
        src = b"".join(out).decode("utf-8")
        return Expr(src, frozenset(fn(n) for n in self.names))

    def is_constant(self, constants: Mapping[str, float]) -> bool:
        """True if every referenced name is in ``constants``."""
        return all(n in constants for n in self.names)

    def evaluate(self, env: Mapping[str, float]) -> float:
        """Numeric value with every name taken from ``env``."""
        if len(self.names) == 1 and self.source in self.names:
            # a plain (parameter) name, as most element values are: no tree to walk
            try:
                return float(env[self.source])
            except KeyError:
                raise ModelError(
                    f"expression '{self.source}': unknown name '{self.source}'"
                ) from None
        return float(_Evaluator(env, self.source).visit(self.tree.body))

    def linear_form(
        self, constants: Mapping[str, float], where: str = ""
    ) -> tuple[float, dict[str, float]]:
        """``(c0, {name: coefficient})`` if linear in the non-constant names.

        Raises
        ------
        NonlinearError
            If the expression is not affine in the names missing from ``constants``.
        ModelError
            A division by a constant 0, or a constant part that overflows
            (``V**2`` with ``V = 1e308``); the message starts with ``where``.
        """
        lin = _Linear(constants, f"{where}: " if where else "", self.source)
        c0, coeffs = lin.visit(self.tree.body)
        if not (math.isfinite(c0) and all(map(math.isfinite, coeffs.values()))):
            raise lin._fail(self.tree.body, "overflows")  # 1e200*1e200, a sum of such
        return c0, {k: v for k, v in coeffs.items() if v != 0.0}

    def python(self, rename: Callable[[str], str]) -> str:
        """Python source using ``_f_<fn>`` for functions and ``rename`` for names."""
        tree = _Renamer(rename, code=True).visit(ast.parse(self.source, mode="eval"))
        return ast.unparse(tree)

    def sympy(self, symbols: Mapping[str, object]):
        """The expression in SymPy with ``symbols[name]`` for each name."""
        import sympy

        return _Sympy(symbols, sympy).visit(self.tree.body)

    def __str__(self) -> str:
        return self.source


@lru_cache(maxsize=4096)
def _parse(text: str) -> ast.Expression:
    """``ast.parse`` once per text: copied components repeat their texts (the trees are
    only read: visitors that rewrite, as in :meth:`Expr.python`, parse a fresh copy)."""
    return ast.parse(text, mode="eval")


_SPANS: dict[str, tuple[tuple[int, int, str], ...]] = {}


def _name_spans(source: str, tree: ast.Expression) -> tuple[tuple[int, int, str], ...]:
    """Byte spans ``(start, end, dotted name)`` of the variable names in ``source``."""
    spans = _SPANS.get(source)
    if spans is not None:
        return spans
    found: list[tuple[int, int, str]] = []

    def walk(node: ast.AST) -> None:
        if isinstance(node, (ast.Name, ast.Attribute)):
            name = _dotted(node)
            if name is not None and name not in CONSTANTS:
                found.append((node.col_offset, node.end_col_offset, name))
            return
        if isinstance(node, ast.Call):  # the function's name is not a variable
            for arg in node.args:
                walk(arg)
            return
        for child in ast.iter_child_nodes(node):
            walk(child)

    walk(tree.body)
    spans = tuple(sorted(found))
    if len(_SPANS) < 100_000:
        _SPANS[source] = spans
    return spans


def parse_expr(source: str | int | float, *, where: str) -> Expr:
    """Parse ``source`` into an :class:`Expr`; errors name ``where``."""
    if isinstance(source, bool) or not isinstance(source, (str, int, float)):
        raise ModelError(f"{where}: expected a number or an expression string, found {source!r}")
    text = repr(float(source)) if not isinstance(source, str) else source.strip()
    if not text:
        raise ModelError(f"{where}: expected an expression, found an empty string")
    names: set[str] = set()
    try:
        tree = _parse(text)
        depth = _depth(tree)
    except SyntaxError as exc:
        raise ModelError(f"{where}: expression '{text}' does not parse ({exc.msg})") from None
    except RecursionError:  # the parser itself gave up
        depth = MAX_DEPTH + 1
    if depth > MAX_DEPTH:  # every visitor (checks, SymPy, code) recurses as deep
        raise ModelError(
            f"{where}: expression of {len(text)} characters is nested more than {MAX_DEPTH} "
            "levels deep (a flat sum of hundreds of terms); parenthesise it as a balanced "
            "tree, or split it"
        )
    _check(tree, text, where, names)
    return Expr(text, frozenset(names), tree)


#: Deepest syntax tree an expression may have: the recursive visitors take two
#: frames a level, well within Python's recursion limit (1000).
MAX_DEPTH = 200


def _depth(tree: ast.AST) -> int:
    """Depth of ``tree``, without recursion (the tree may be deeper than the stack)."""
    deepest, todo = 0, [(tree, 1)]
    while todo:
        node, d = todo.pop()
        deepest = max(deepest, d)
        todo.extend((child, d + 1) for child in ast.iter_child_nodes(node))
    return deepest


class _Renamer(ast.NodeTransformer):
    def __init__(self, fn: Callable[[str], str], code: bool = False) -> None:
        self.fn = fn
        self.code = code

    def _name(self, node: ast.AST) -> ast.AST:
        name = _dotted(node)
        if name in CONSTANTS:
            return ast.Constant(CONSTANTS[name]) if self.code else node
        new = self.fn(name)
        if self.code:  # generated code: any expression text
            return ast.parse(new, mode="eval").body
        # A (dotted) name: build the node directly, no parser call.
        parts = new.split(".")
        out: ast.expr = ast.Name(id=parts[0], ctx=ast.Load())
        for attr in parts[1:]:
            out = ast.Attribute(value=out, attr=attr, ctx=ast.Load())
        return out

    def visit_Name(self, node: ast.Name) -> ast.AST:
        return self._name(node)

    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        return self._name(node)

    def visit_Call(self, node: ast.Call) -> ast.AST:
        node.args = [self.visit(a) for a in node.args]
        if self.code:
            node.func = ast.Name(id=f"_f_{node.func.id}", ctx=ast.Load())
        return node


class _Evaluator(ast.NodeVisitor):
    def __init__(self, env: Mapping[str, float], source: str) -> None:
        self.env = env
        self.source = source

    def visit_Constant(self, node: ast.Constant) -> float:
        return float(node.value)

    def _name(self, node: ast.AST) -> float:
        name = _dotted(node)
        if name in CONSTANTS:
            return CONSTANTS[name]
        try:
            return float(self.env[name])
        except KeyError:
            raise ModelError(f"expression '{self.source}': unknown name '{name}'") from None

    visit_Name = _name
    visit_Attribute = _name

    def visit_UnaryOp(self, node: ast.UnaryOp) -> float:
        v = self.visit(node.operand)
        return -v if isinstance(node.op, ast.USub) else v

    def visit_BinOp(self, node: ast.BinOp) -> float:
        a, b = self.visit(node.left), self.visit(node.right)
        op = node.op
        with np.errstate(all="ignore"):
            if isinstance(op, ast.Add):
                return a + b
            if isinstance(op, ast.Sub):
                return a - b
            if isinstance(op, ast.Mult):
                return a * b
            if isinstance(op, ast.Div):
                return a / b if b != 0 else math.copysign(math.inf, a) if a else math.nan
            return float(np.power(a, b))

    def visit_Call(self, node: ast.Call) -> float:
        fn = FUNCTIONS[node.func.id][0]
        with np.errstate(all="ignore"):
            return float(fn(*[self.visit(a) for a in node.args]))


class _Linear(ast.NodeVisitor):
    """Evaluate over affine forms (c0, {name: c}); raise NonlinearError otherwise."""

    def __init__(self, constants: Mapping[str, float], where: str = "", source: str = "") -> None:
        self.k = constants
        self.where = where
        self.source = source

    def _fail(self, node: ast.AST, what: str) -> ModelError:
        return ModelError(
            f"{self.where}expression '{self.source}': '{ast.unparse(node)}' {what} "
            "with the model's parameters"
        )

    def visit_Constant(self, node: ast.Constant):
        return float(node.value), {}

    def _name(self, node: ast.AST):
        name = _dotted(node)
        if name in CONSTANTS:
            return CONSTANTS[name], {}
        if name in self.k:
            return float(self.k[name]), {}
        return 0.0, {name: 1.0}

    visit_Name = _name
    visit_Attribute = _name

    def visit_UnaryOp(self, node: ast.UnaryOp):
        c, d = self.visit(node.operand)
        if isinstance(node.op, ast.USub):
            return -c, {k: -v for k, v in d.items()}
        return c, d

    def visit_BinOp(self, node: ast.BinOp):
        (a0, a), (b0, b) = self.visit(node.left), self.visit(node.right)
        op = node.op
        if isinstance(op, (ast.Add, ast.Sub)):
            s = 1.0 if isinstance(op, ast.Add) else -1.0
            out = dict(a)
            for k, v in b.items():
                out[k] = out.get(k, 0.0) + s * v
            return a0 + s * b0, out
        if isinstance(op, ast.Mult):
            if a and b:
                raise NonlinearError
            if not a:
                return a0 * b0, {k: a0 * v for k, v in b.items()}
            return a0 * b0, {k: b0 * v for k, v in a.items()}
        if isinstance(op, ast.Div):
            if b:
                raise NonlinearError
            if b0 == 0.0:  # a constant divisor of 0: inf or NaN whatever the states
                raise self._fail(node, f"divides by '{ast.unparse(node.right)}' = 0")
            out = a0 / b0, {k: v / b0 for k, v in a.items()}  # Python floats: inf, no raise
            if not (math.isfinite(out[0]) and all(map(math.isfinite, out[1].values()))):
                raise self._fail(node, "overflows")
            return out
        # Power: constant ** constant, or x ** 1.
        if b:
            raise NonlinearError
        if not a:
            with np.errstate(all="ignore"):
                out = float(np.power(a0, b0))
            if not math.isfinite(out):  # 1e308**2, (-1)**0.5, 0**-1
                raise self._fail(node, f"is {out} (overflow or outside its domain)")
            return out, {}
        if b0 == 1.0:
            return a0, a
        if b0 == 0.0:
            return 1.0, {}
        raise NonlinearError

    def visit_Call(self, node: ast.Call):
        args = [self.visit(a) for a in node.args]
        if any(d for _, d in args):
            raise NonlinearError
        with np.errstate(all="ignore"):
            out = float(FUNCTIONS[node.func.id][0](*[c for c, _ in args]))
        if not math.isfinite(out):  # exp(1000), log(0), sqrt(-1)
            raise self._fail(node, f"is {out} (overflow or outside its domain)")
        return out, {}


class _Sympy(ast.NodeVisitor):
    def __init__(self, symbols: Mapping[str, object], sympy) -> None:
        self.s = symbols
        self.sp = sympy

    def visit_Constant(self, node: ast.Constant):
        v = node.value
        return self.sp.Integer(v) if isinstance(v, int) else self.sp.Float(v)

    def _name(self, node: ast.AST):
        name = _dotted(node)
        if name == "pi":
            return self.sp.pi
        return self.s[name]

    visit_Name = _name
    visit_Attribute = _name

    def visit_UnaryOp(self, node: ast.UnaryOp):
        v = self.visit(node.operand)
        return -v if isinstance(node.op, ast.USub) else v

    def visit_BinOp(self, node: ast.BinOp):
        a, b = self.visit(node.left), self.visit(node.right)
        op = node.op
        if isinstance(op, ast.Add):
            return a + b
        if isinstance(op, ast.Sub):
            return a - b
        if isinstance(op, ast.Mult):
            return a * b
        if isinstance(op, ast.Div):
            return a / b
        return a**b

    def visit_Call(self, node: ast.Call):
        fn = getattr(self.sp, FUNCTIONS[node.func.id][1])
        return fn(*[self.visit(a) for a in node.args])
