"""A sweep whose cluster goes away (issue 21): one error line that says so and how to
resume, the cases written until then kept whole, a rerun that computes only the rest.

A real ``dask scheduler`` and ``dask worker`` processes on loopback (ephemeral
ports), killed mid-sweep; ``gustwing sweep`` itself runs as a subprocess, so its
stderr is exactly what a user sees.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import pytest

pytest.importorskip("distributed")
pq = pytest.importorskip("pyarrow.parquet")

from gustwing.sweep import load_spec  # noqa: E402

SRC = Path(__file__).resolve().parents[2] / "src"

#: 160 feather cases of about 25 ms each (a linear model: no compilation), in
#: batches of 16 on 2 workers: ten batches, so a kill after the first part files
#: leaves most of them to do (the test checks that it did).
SPEC = """
model = "feather"
t_end = 0.2
dt = 0.001

[parameters]
K_ctl = [0.1, 0.12, 0.14, 0.16]

[inputs]
gust = "step:amp={seed},t0=0.01"
"*" = 0
seeds = { count = 40, start = 1 }

[outputs]
names = ["F_flap", "theta"]
"""

#: Bound on every wait for a process (s): a hung cluster fails the test, never hangs it.
WAIT = 60.0

ENV = {
    **os.environ,
    "PYTHONPATH": os.pathsep.join(p for p in (str(SRC), os.environ.get("PYTHONPATH")) if p),
}


@dataclass(frozen=True)
class Cluster:
    """A scheduler and its workers, each its own process."""

    address: str
    scheduler: subprocess.Popen
    workers: tuple[subprocess.Popen, ...]


def _kill(procs) -> None:
    for p in procs:
        if p.poll() is None:
            p.kill()
    for p in procs:
        p.wait(timeout=WAIT)


def _address(file: Path) -> str | None:
    """The address in a scheduler file, None until it is written whole."""
    try:
        return json.loads(file.read_text())["address"]
    except (OSError, ValueError, KeyError):
        return None


@contextmanager
def cluster(folder: Path, n_workers: int = 2) -> Iterator[Cluster]:
    """``dask scheduler`` on 127.0.0.1 (a port the system picks) and ``n_workers``
    ``dask worker`` processes (no nanny: a killed worker stays dead), killed at the end."""
    from distributed import Client

    folder.mkdir(parents=True, exist_ok=True)
    file = folder / "scheduler.json"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": ENV, "cwd": folder}
    py = [sys.executable, "-m"]  # `dask scheduler` and `dask worker` of this environment
    procs = [
        subprocess.Popen(
            [*py, "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0"]
            + ["--no-dashboard", "--scheduler-file", str(file)],
            **quiet,
        )
    ]
    try:
        deadline = time.monotonic() + WAIT
        while (address := _address(file)) is None:
            assert procs[0].poll() is None, "the scheduler did not start"
            assert time.monotonic() < deadline, "the scheduler did not write its address"
            time.sleep(0.05)
        assert address.startswith("tcp://127.0.0.1:")
        for _ in range(n_workers):
            procs.append(
                subprocess.Popen(
                    [*py, "distributed.cli.dask_worker", address, "--nthreads", "1"]
                    + ["--no-nanny", "--no-dashboard", "--host", "127.0.0.1"],
                    **quiet,
                )
            )
        with Client(address, timeout=WAIT) as c:
            c.wait_for_workers(n_workers, timeout=WAIT)
        yield Cluster(address, procs[0], tuple(procs[1:]))
    finally:
        _kill(procs)


def parts(out: Path) -> dict[str, os.stat_result]:
    folder = out / "cases"
    return {p.name: p.stat() for p in folder.glob("part-*.parquet")} if folder.is_dir() else {}


def sweep(spec: Path, out: Path, address: str, python: list[str] | None = None):
    """``gustwing sweep SPEC --out DIR --scheduler ADDRESS --quiet``, as a user runs it
    (``python``: what runs in place of ``python -m gustwing``)."""
    cmd = [sys.executable, "-m", "gustwing"] if python is None else python
    argv = [*cmd, "sweep", str(spec), "--out", str(out)]
    return subprocess.Popen(
        [*argv, "--scheduler", address, "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
    )


def kill_when_written(
    out: Path, proc: subprocess.Popen, victims, at_least: int, sig: int = signal.SIGKILL
) -> None:
    """Send ``sig`` to ``victims`` as soon as ``at_least`` part files are in ``out``."""
    deadline = time.monotonic() + WAIT
    while len(parts(out)) < at_least:
        assert proc.poll() is None, "the sweep ended before its cluster could be killed"
        assert time.monotonic() < deadline, "no part file appeared"
        time.sleep(0.01)
    for v in victims:
        v.send_signal(sig)


def on_disk(out: Path) -> int:
    """The part files in ``out``, each checked whole (one row, every column)."""
    found = parts(out)
    for name in found:
        table = pq.read_table(out / "cases" / name)
        assert table.num_rows == 1 and table.column("F_flap:peak")[0].is_valid
    assert not list((out / "cases").glob(".*.tmp"))  # no half-written file left
    return len(found)


@pytest.mark.parametrize(
    "sig",
    [
        # `kill PID`: the scheduler closes its connections, the client cancels its
        # futures (before: a CancelledError traceback and "case ... failed: None");
        # with the rerun on a second cluster: 15 to 30 s
        pytest.param(signal.SIGTERM, id="SIGTERM", marks=pytest.mark.slow),
        # its machine dies: the result being fetched through it fails (before:
        # "error: : in <TCP (closed) ConnectionPool.gather ...>: Stream is closed")
        pytest.param(signal.SIGKILL, id="SIGKILL"),
    ],
)
def test_a_killed_scheduler_is_one_error_line_and_a_rerun_resumes(tmp_path, sig):
    spec = tmp_path / "spec.toml"
    spec.write_text(textwrap.dedent(SPEC), encoding="utf-8")
    total = len(load_spec(spec))
    out = tmp_path / "run"
    with cluster(tmp_path / "first") as c:
        proc = sweep(spec, out, c.address)
        try:
            kill_when_written(out, proc, [c.scheduler], at_least=1, sig=sig)
            stdout, stderr = proc.communicate(timeout=WAIT)
        finally:
            _kill([proc])
    assert proc.returncode == 2, stderr
    assert stdout == ""
    lines = stderr.splitlines()
    assert len(lines) == 1 and stderr.endswith("\n"), stderr  # no traceback, no log
    m = re.fullmatch(
        rf"error: lost the Dask scheduler at {re.escape(c.address)}; (\d+) of {total} cases "
        rf"are done in {re.escape(str(out))}: run the same command again to compute the "
        r"other (\d+)",
        lines[0],
    )
    assert m, lines[0]
    n = on_disk(out)
    assert int(m[1]) == n and int(m[2]) == total - n
    assert 0 < n < total
    kept = parts(out)
    if sig != signal.SIGTERM:
        return  # the rerun is the same after either

    # the same command on a new cluster computes the other cases only
    with cluster(tmp_path / "second") as c2:
        proc = sweep(spec, out, c2.address)
        try:
            stdout, stderr = proc.communicate(timeout=WAIT)
        finally:
            _kill([proc])
    assert proc.returncode == 0, stderr
    assert stderr == ""
    assert f"{total} of {total} cases ({total - n} computed, {n} done before)" in stdout
    after = parts(out)
    assert len(after) == total == on_disk(out)
    for name, st in kept.items():  # the kept files were not written again
        assert (after[name].st_mtime_ns, after[name].st_ino) == (st.st_mtime_ns, st.st_ino)
    assert pq.read_table(out / "results.parquet").num_rows == total


def test_an_unreachable_scheduler_is_one_error_line(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(textwrap.dedent(SPEC), encoding="utf-8")
    total = len(load_spec(spec))
    with socket.socket() as s:  # a loopback port nothing listens on (just freed)
        s.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    out = tmp_path / "run"
    proc = sweep(spec, out, address)
    try:
        stdout, stderr = proc.communicate(timeout=WAIT)
    finally:
        _kill([proc])
    assert proc.returncode == 2 and stdout == ""
    lines = stderr.splitlines()
    assert len(lines) == 1 and stderr.endswith("\n"), stderr
    assert lines[0].startswith(f"error: --scheduler: cannot connect to {address} (")
    assert f"0 of {total} cases are done in {out}" in lines[0]
    assert lines[0].endswith(f"run the same command again to compute the other {total}")
    assert parts(out) == {}


def test_losing_every_worker_stops_after_the_grace_time(tmp_path):
    """All workers gone, the scheduler alive: the sweep waits NO_WORKERS_TIMEOUT for one
    to come back (shortened here), then stops with one line; nothing hangs."""
    grace = 2.0
    spec = tmp_path / "spec.toml"
    spec.write_text(textwrap.dedent(SPEC), encoding="utf-8")
    total = len(load_spec(spec))
    out = tmp_path / "run"
    # the command line, with the module's grace time shortened before it runs
    code = (
        "import sys; from gustwing.sweep import _run; "
        f"_run.NO_WORKERS_TIMEOUT = {grace!r}; "
        "from gustwing.cli._main import main; sys.exit(main(sys.argv[1:]))"
    )
    with cluster(tmp_path / "cluster") as c:
        proc = sweep(spec, out, c.address, python=[sys.executable, "-c", code])
        try:
            kill_when_written(out, proc, c.workers, at_least=1)
            t0 = time.monotonic()
            stdout, stderr = proc.communicate(timeout=WAIT)
            waited = time.monotonic() - t0
        finally:
            _kill([proc])
    assert proc.returncode == 2 and stdout == ""
    lines = stderr.splitlines()
    assert len(lines) == 1 and stderr.endswith("\n"), stderr
    m = re.fullmatch(
        rf"error: the Dask scheduler at {re.escape(c.address)} has had no workers for "
        rf"{grace:g} s; (\d+) of {total} cases are done in {re.escape(str(out))}: start "
        rf"workers \(dask worker {re.escape(c.address)}\) and run the same command again "
        r"to compute the other (\d+)",
        lines[0],
    )
    assert m, lines[0]
    n = on_disk(out)
    assert int(m[1]) == n and int(m[2]) == total - n and 0 < n < total
    # it waited the grace time, and not much more (it looks once a second; 10 s of slack)
    assert grace < waited < grace + 10.0


def test_the_error_starts_a_line_of_its_own_on_a_terminal():
    """On a terminal the progress line is rewritten in place, without a newline:
    a sweep that stops ends it, so that the error line is one line."""
    import io

    from gustwing.sweep._progress import _Progress

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    term = Terminal()
    bar = _Progress(10, 0, term)
    bar.update(force=True)
    assert not term.getvalue().endswith("\n")
    bar.abort()
    assert term.getvalue().startswith("\rsweep  1/10 cases") and term.getvalue().endswith("\n")
    bar.abort()  # once only
    assert term.getvalue().count("\n") == 1
    log = io.StringIO()  # elsewhere the lines are whole already: nothing is added
    bar = _Progress(10, 0, log)
    bar.update(force=True)
    before = log.getvalue()
    bar.abort()
    assert log.getvalue() == before
