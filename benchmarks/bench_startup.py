"""Benchmark: start-up time of the command line (issue 10, item 5).

Run with ``python benchmarks/bench_startup.py`` (about half a minute). Each
command runs as a fresh process (``subprocess.run``, output discarded), all
commands in turn, ``--repeat`` rounds (interleaved, so that a burst of load on a
shared machine hits every command alike); the figure is the median wall time
(``time.perf_counter`` around the process), with the fastest run beside it.

* ``python -c pass``: the interpreter alone, the floor of any command;
* ``python -c "import numpy"``: NumPy alone, the floor of any command that
  builds a model (the engine computes with NumPy);
* ``gustwing --version`` (``python -c "import gustwing.cli"`` where the flag
  does not exist), ``gustwing models`` (builds the five built-in models to
  count their states, inputs and outputs), ``gustwing statespace`` and
  ``gustwing simulate`` of the example mass-spring-damper.

Goal: ``gustwing --version`` and ``gustwing models`` under 0.3 s. The commands
run with the bytecode cache that an installed package has: where the
environment sets ``PYTHONDONTWRITEBYTECODE``, the cache goes to a temporary
``PYTHONPYCACHEPREFIX`` (written by one warm-up round, not timed);
``--no-bytecode-cache`` measures without it (every module compiled at every
start).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "src" / "gustwing" / "examples" / "mass_spring_damper.toml"
GOAL = 0.3  # s, for --version and models


def _gustwing() -> list[str]:
    """The console script of this interpreter's environment, else ``python -m gustwing``."""
    script = Path(sys.executable).with_name("gustwing")
    return [str(script)] if script.exists() else [sys.executable, "-m", "gustwing"]


def _commands(out_dir: Path) -> list[tuple[str, list[str], bool]]:
    """``(label, argv, has a goal)``."""
    gw = _gustwing()
    version = [*gw, "--version"]
    has_version = subprocess.run(version, capture_output=True).returncode == 0
    if not has_version:
        version = [sys.executable, "-c", "import gustwing.cli"]
    csv = out_dir / "msd.csv"
    return [
        ("python -c pass", [sys.executable, "-c", "pass"], False),
        ('python -c "import numpy"', [sys.executable, "-c", "import numpy"], False),
        (
            "gustwing --version" if has_version else 'python -c "import gustwing.cli"',
            version,
            True,
        ),
        ("gustwing models", [*gw, "models"], True),
        ("gustwing statespace mass_spring_damper.toml", [*gw, "statespace", str(EXAMPLE)], False),
        (
            "gustwing simulate mass_spring_damper.toml (20 s at 10 ms)",
            [
                *gw,
                "simulate",
                str(EXAMPLE),
                "--input",
                "F=step:1.0",
                "--t-end",
                "20",
                "--dt",
                "0.01",
                "--out",
                str(csv),
            ],
            False,
        ),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=9, help="rounds (the median is reported)")
    ap.add_argument(
        "--no-bytecode-cache", action="store_true", help="compile every module at every start"
    )
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ)
        note = "with the bytecode cache"
        if args.no_bytecode_cache:
            env["PYTHONDONTWRITEBYTECODE"] = "1"
            env.pop("PYTHONPYCACHEPREFIX", None)
            note = "without a bytecode cache (PYTHONDONTWRITEBYTECODE=1)"
        elif env.pop("PYTHONDONTWRITEBYTECODE", None):
            env["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pycache")
            note += " (in a temporary PYTHONPYCACHEPREFIX: this environment sets "
            note += "PYTHONDONTWRITEBYTECODE)"
        cmds = _commands(Path(tmp))
        times: dict[str, list[float]] = {label: [] for label, _, _ in cmds}
        for rnd in range(args.repeat + 1):
            for label, argv, _ in cmds:
                t0 = time.perf_counter()
                subprocess.run(argv, env=env, check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
                if rnd:  # round 0 warms the caches (bytecode, files)
                    times[label].append(time.perf_counter() - t0)

    base = statistics.median(times["python -c pass"])
    print(f"start-up: median of {args.repeat} runs (fastest in brackets), {note}")
    print(f"  goal: under {GOAL} s for the commands marked; 'python' = python -c pass")
    for label, _, goal in cmds:
        med, best = statistics.median(times[label]), min(times[label])
        line = f"  {label:<58s} {med:6.3f} s ({best:.3f})"
        if label != "python -c pass":
            line += f"  {med / base:5.1f}x python"
        if goal:
            verdict = "met" if med < GOAL else "MISSED"
            line += f"  {med / GOAL:4.2f} of the goal: {verdict}"
        print(line)


if __name__ == "__main__":
    main()
