"""gustwing: bond-graph modelling and simulation of a bio-inspired gust mitigation system."""

from ._lazy import lazy_exports
from ._version import __version__
from .errors import CausalityError, GustwingError, InputError, ModelError

TYPE_CHECKING = False  # as typing.TYPE_CHECKING; importing typing costs 25-50 ms here
if TYPE_CHECKING:
    from .bondgraph import BondGraph, Model, StateSpace, load_model

# the engine (NumPy, SciPy) loads on first use, so that `gustwing --version` starts fast
__getattr__, __dir__ = lazy_exports(
    __name__, dict.fromkeys(("BondGraph", "Model", "StateSpace", "load_model"), ".bondgraph")
)

__all__ = [
    "BondGraph",
    "CausalityError",
    "GustwingError",
    "InputError",
    "Model",
    "ModelError",
    "StateSpace",
    "__version__",
    "load_model",
]
