"""Lazy re-exports for the package ``__init__``s.

``import gustwing`` and ``import gustwing.simulate`` must stay cheap: a command
line that only prints its version or lists the built-in models should not pay
for SciPy, SymPy, Matplotlib or Dask. Each package names its public objects and
the submodule that defines them; a name's submodule is imported on first access
(PEP 562 module ``__getattr__``), then the object is stored in the package so
that later look-ups are plain attribute reads. ``__all__``, ``dir()``, ``from
PACKAGE import NAME`` and ``from PACKAGE import *`` behave as with eager imports.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, names: Mapping[str, str]
) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    names : mapping of str to str
        Public name -> the (relative) submodule that defines it, e.g. ``"._graph"``.
    """
    table = dict(names)

    def __getattr__(name: str) -> object:
        try:
            where = table[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(where, package), name)
        setattr(sys.modules[package], name, value)  # the next access skips this function
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(table))

    return __getattr__, __dir__
