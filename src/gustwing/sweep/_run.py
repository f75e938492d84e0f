"""Run a sweep on a Dask cluster: a batch of cases per task, one Parquet part file per case.

The client submits the cases still to do in batches (a bounded window of them at
a time),
and writes each result as soon as it arrives as ``cases/part-<case_id>.parquet``
(through a temporary name and a rename, so a part file is always whole). A
re-run of the same specification skips every case whose part file exists;
nothing finished is lost when a worker, the client or the machine dies. At the
end ``results.parquet`` (every case's row, in case order) and ``summary.json``
(statistics over the cases) are written from the part files.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from ..errors import InputError
from ._cases import Case
from ._folder import META as META
from ._folder import PARTS as PARTS
from ._folder import (
    RESULTS,
    SUMMARY,
    SweepError,
    _done,
    _finish,
    _prepare,
    _write_part,
    read_results,
)
from ._progress import _Progress
from ._recipe import SweepSpec
from ._spec import load_spec
from ._worker import run_case, run_cases, schema, statistics

__all__ = [
    "SweepError",
    "SweepResult",
    "run_sweep",
    "run_case",
    "read_results",
    "schema",
    "statistics",
]


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    out_dir : pathlib.Path
        The sweep folder.
    total : int
        Cases in the specification.
    computed : int
        Cases computed by this run.
    skipped : int
        Cases found done (their part file exists) and not run again.
    elapsed : float
        Wall time of this run (s).
    summary : dict
        The content of ``summary.json``.
    """

    out_dir: Path
    total: int
    computed: int
    skipped: int
    elapsed: float
    summary: dict

    def _repr_html_(self) -> str:
        from .._display import html_block, html_table

        rows = [
            ["cases", self.total],
            ["computed by this run", self.computed],
            ["found done", self.skipped],
            ["wall time", f"{self.elapsed:.3g} s"],
            ["folder", str(self.out_dir)],
        ]
        outs = self.summary.get("outputs", {}) if isinstance(self.summary, dict) else {}
        stats = []
        for name, d in outs.items():
            for stat in ("peak", "rms"):
                if isinstance(d, dict) and stat in d:
                    v = d[stat]
                    stats.append(
                        [name, stat]
                        + [
                            "" if v.get(k) is None else f"{float(v[k]):.6g}"
                            for k in ("mean", "std", "max")
                        ]
                    )
        return html_block(
            "sweep" + ("" if self.complete else " (incomplete)"),
            html_table(["", ""], rows),
            html_table(["output", "statistic", "mean", "std", "max"], stats) if stats else "",
        )

    @property
    def complete(self) -> bool:
        """True if every case of the specification is done."""
        return self.summary["count"] == self.total

    @property
    def results(self) -> Path:
        """``results.parquet``: one row per case done."""
        return self.out_dir / RESULTS

    @property
    def summary_path(self) -> Path:
        """``summary.json``."""
        return self.out_dir / SUMMARY


# -- the client ------------------------------------------------------------------------


def _client(scheduler: str | None, n_workers: int | None):
    """A Dask client: of an embedded LocalCluster, or connected to ``scheduler``."""
    try:
        import logging

        from distributed import Client, LocalCluster
    except ImportError as err:  # pragma: no cover - an install without the extra
        raise InputError(
            f"gustwing sweep needs dask.distributed and pyarrow ({err}); "
            "install them: pip install 'dask[distributed]' pyarrow"
        ) from None
    if scheduler is not None:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError) as err:
            raise InputError(f"--scheduler: cannot connect to {scheduler}: {err}") from None
    cluster = LocalCluster(
        n_workers=2 if n_workers is None else n_workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )
    try:
        return Client(cluster), cluster
    except BaseException:
        cluster.close()
        raise


def _check_cluster(scheduler: str | None, n_workers: int | None) -> None:
    """Refuse a bad address or worker count before anything is written."""
    if scheduler is not None:
        if n_workers is not None:
            raise InputError(
                "--workers applies to the embedded cluster only; the workers of "
                f"{scheduler} are the ones started there ('dask worker {scheduler}')"
            )
        if not isinstance(scheduler, str) or "://" not in scheduler:
            raise InputError(
                "--scheduler: expected an address such as tcp://127.0.0.1:8786, "
                f"found {scheduler!r}"
            )
    elif n_workers is not None and (
        isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1
    ):
        raise InputError(f"--workers: expected a whole number >= 1, found {n_workers!r}")


def _failure(case: Case, err: BaseException) -> SweepError:
    what = str(err) or type(err).__name__
    if type(err).__name__ == "KilledWorker":
        what = f"the workers running it died ({what})"
    elif isinstance(err, ImportError):
        what = f"{what}; install gustwing in the workers' Python environment"
    return SweepError(f"case {case.case_id} ({case.describe()}) failed: {what}")


def run_sweep(
    spec: SweepSpec | str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    scheduler: str | None = None,
    n_workers: int | None = None,
    progress: bool | TextIO = True,
    limit: int | None = None,
) -> SweepResult:
    """Run the cases of a sweep that are not done yet, on a Dask cluster.

    Parameters
    ----------
    spec : SweepSpec, str or path
        The specification, or its ``SPEC.toml`` file (see :func:`load_spec`).
    out_dir : str or path
        The sweep folder: new, empty, or one this specification ran in before
        (its done cases are skipped).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:port``); by default an
        embedded :class:`distributed.LocalCluster` of processes on this machine.
    n_workers : int, optional
        Worker processes of the embedded cluster (one thread each); default 2.
    progress : bool or text stream, default True
        A progress line on stderr (or on this stream); False for none.
    limit : int, optional
        Compute at most this many cases, then stop (the rest on a later run).

    Returns
    -------
    SweepResult

    Raises
    ------
    InputError
        A bad specification, folder, address or worker count.
    SweepError
        A case failed (the finished ones are kept: fix it and run again).
    """
    t0 = time.monotonic()
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int) or limit < 0):
        raise InputError(f"--limit: expected a whole number >= 0, found {limit!r}")
    _check_cluster(scheduler, n_workers)
    out = Path(out_dir)
    _prepare(spec, out)
    done = _done(out)
    todo = [c for c in spec.cases if c.case_id not in done]
    skipped = len(spec.cases) - len(todo)
    if limit is not None:
        todo = todo[:limit]
    stream = None if progress is False else (sys.stderr if progress is True else progress)
    bar = _Progress(len(spec.cases), skipped, stream)
    computed = 0
    if todo:
        computed = _compute(spec, out, todo, scheduler, n_workers, bar)
    bar.close()
    elapsed = time.monotonic() - t0
    summary = _finish(spec, out, elapsed)
    return SweepResult(out, len(spec.cases), computed, skipped, elapsed, summary)


#: Most cases in one task: large enough that a task's overhead (scheduling, the
#: model's build on a worker) is shared, small enough that progress is seen and
#: a failure loses little.
MAX_BATCH = 16


def _batch_size(n_todo: int, n_threads: int) -> int:
    """Cases per task: about four tasks per worker thread, at most ``MAX_BATCH``."""
    return max(1, min(MAX_BATCH, -(-n_todo // (4 * max(n_threads, 1)))))


def _compute(spec, out, todo: list[Case], scheduler, n_workers, bar: _Progress) -> int:
    from distributed import as_completed

    sch = schema(spec)
    recipe = spec.recipe
    prefix = f"gustwing-cases-{recipe.fingerprint[:8]}"
    client, cluster = _client(scheduler, n_workers)
    computed = 0
    try:
        bar.restart()  # the rate counts from here, not from the cluster's start
        nthreads = sum(client.nthreads().values())
        size = _batch_size(len(todo), nthreads)
        batches = [tuple(todo[i : i + size]) for i in range(0, len(todo), size)]

        def window() -> int:
            # tasks in flight: a few per worker thread; workers may join later
            return max(4, 2 * sum(client.nthreads().values()))

        pending = iter(batches)
        by_key: dict[str, tuple[Case, ...]] = {}

        def submit(group: Iterable[tuple[Case, ...]]) -> list:
            futs = []
            for b in group:
                key = f"{prefix}-{b[0].case_id}"
                by_key[key] = b
                futs.append(client.submit(run_cases, recipe, b, key=key, pure=False, retries=0))
            return futs

        limit, checked = window(), time.monotonic()
        first = submit([b for _, b in zip(range(limit), pending, strict=False)])
        in_flight = len(first)
        ac = as_completed(first)
        for fut in ac:
            in_flight -= 1
            batch = by_key.pop(fut.key)
            if fut.status != "finished":  # the task itself failed (a worker died)
                raise _failure(batch[0], fut.exception()) from None
            rows, failed = fut.result()
            fut.release()
            for row in rows:
                _write_part(out, row, sch)
                computed += 1
                bar.update()
            if failed is not None:
                raise _failure(*failed) from None
            if time.monotonic() - checked > 5.0:
                limit, checked = window(), time.monotonic()
            more = [b for _, b in zip(range(max(limit - in_flight, 0)), pending, strict=False)]
            if more:
                in_flight += len(more)
                ac.update(submit(more))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return computed
