"""Sweeps and Monte Carlo runs of the built-in models on a Dask cluster.

A sweep specification (``SPEC.toml``, see ``docs/sweeps.md``) names a model, a
grid or random sample of parameters, input signals (with ``{seed}`` for random
gust realisations), a time grid and the statistics to keep. :func:`run_sweep`
runs its cases on an embedded :class:`distributed.LocalCluster` or on a
scheduler's workers, writes each finished case as a Parquet part file, skips
the done ones on a re-run, and ends with ``results.parquet`` and
``summary.json``.

>>> from gustwing.sweep import load_spec, run_sweep
>>> spec = load_spec("spec.toml")  # doctest: +SKIP
>>> result = run_sweep(spec, "runs/mc")  # doctest: +SKIP
>>> result.summary["outputs"]["z"]["peak"]  # doctest: +SKIP
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

if TYPE_CHECKING:
    from ._run import SweepError, SweepResult, read_results, run_case, run_sweep, schema, statistics
    from ._spec import DISTRIBUTIONS, Case, Recipe, SweepSpec, case_id, load_spec, parse_spec

# Dask, pyarrow and the engine load on first use: `import gustwing.sweep` stays cheap
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "SweepError": "._run",
        "SweepResult": "._run",
        "read_results": "._run",
        "run_case": "._run",
        "run_sweep": "._run",
        "schema": "._run",
        "statistics": "._run",
        "DISTRIBUTIONS": "._spec",
        "Case": "._spec",
        "Recipe": "._spec",
        "SweepSpec": "._spec",
        "case_id": "._spec",
        "load_spec": "._spec",
        "parse_spec": "._spec",
    },
)

__all__ = [
    "DISTRIBUTIONS",
    "Case",
    "Recipe",
    "SweepError",
    "SweepResult",
    "SweepSpec",
    "case_id",
    "load_spec",
    "parse_spec",
    "read_results",
    "run_case",
    "run_sweep",
    "schema",
    "statistics",
]
