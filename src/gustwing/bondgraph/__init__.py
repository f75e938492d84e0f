"""The generic bond-graph engine: elements, causality, equations.

It knows nothing of wings or feathers; the paper's systems are built on it in
:mod:`gustwing.models`.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

if TYPE_CHECKING:
    from ._causality import Causality
    from ._elements import KINDS, Bond, Element
    from ._export import to_toml
    from ._expr import Expr, parse_expr
    from ._graph import BondGraph, Parameter
    from ._model import Model
    from ._statespace import StateSpace
    from ._symbolic import Equations
    from ._toml import load_model, parse_model, read_model

# SciPy (state space) and SymPy (equations) load on first use: the package stays cheap
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "Causality": "._causality",
        "KINDS": "._elements",
        "Bond": "._elements",
        "Element": "._elements",
        "to_toml": "._export",
        "Expr": "._expr",
        "parse_expr": "._expr",
        "BondGraph": "._graph",
        "Parameter": "._graph",
        "Model": "._model",
        "StateSpace": "._statespace",
        "Equations": "._symbolic",
        "load_model": "._toml",
        "parse_model": "._toml",
        "read_model": "._toml",
    },
)

__all__ = [
    "KINDS",
    "Bond",
    "BondGraph",
    "Causality",
    "Element",
    "Equations",
    "Expr",
    "Model",
    "Parameter",
    "StateSpace",
    "load_model",
    "parse_model",
    "parse_expr",
    "read_model",
    "to_toml",
]
