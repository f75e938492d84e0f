"""The pole and zero tables (:mod:`gustwing._roots`, below every layer: a state
space shows its poles with them too), under the analysis layer's name."""

from .._roots import (
    AXIS_RTOL,
    GROUP_RTOL,
    REAL_RTOL,
    SHOWN,
    RootRow,
    RootTable,
    root_table,
    same_root,
    snap_real,
    write_csv,
)

__all__ = [
    "AXIS_RTOL",
    "GROUP_RTOL",
    "REAL_RTOL",
    "SHOWN",
    "RootRow",
    "RootTable",
    "root_table",
    "same_root",
    "snap_real",
    "write_csv",
]
