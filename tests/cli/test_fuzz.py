"""Fuzzing the command line: no mutated input ends in anything but exit 0 or one error line.

Each test draws mutated model files, parameter files, gust and signal specs,
sweep specifications or argument lists (``_fuzz_cases.py``), runs them through
:func:`gustwing.cli.main` in-process in a temporary folder, and asserts that
each ends with exit 0, or exit 2 and exactly one stderr line starting with
``error:``, within ``CASE_TIME_LIMIT`` (10 s) per case; never another
exception, never a traceback. The suite's profile is derandomised
(``conftest.py``): the same few hundred cases on every run and machine. The
long campaign (thousands of cases, a seed of your choice) is
``python tests/cli/fuzz_campaign.py --cases 5000 --seed 0`` (``make fuzz``).
"""

from __future__ import annotations

import sys
from pathlib import Path

from hypothesis import HealthCheck, given, settings

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _fuzz_cases import CASE_TIME_LIMIT, Case, run_case, strategy  # noqa: E402

# Examples per kind in the suite: about 300 in all, well under a minute on 2 cores.
EXAMPLES = {"model": 100, "params": 35, "gust": 40, "signal": 40, "sweep": 30, "argv": 55}


def fuzz(kind: str):
    """Settings of the test of one kind: its share of examples, no health checks on speed."""
    return settings(
        max_examples=EXAMPLES[kind],
        suppress_health_check=[
            HealthCheck.too_slow,
            HealthCheck.data_too_large,
            HealthCheck.filter_too_much,
        ],
    )


def check(case: Case) -> None:
    out = run_case(case)
    assert out.escape is None, (
        f"{out.escape}\n{case.reproducer()}\n--- stderr ---\n{out.stderr[-3000:]}"
    )
    assert out.elapsed <= CASE_TIME_LIMIT


@fuzz("model")
@given(strategy("model"))
def test_mutated_model_files(case: Case) -> None:
    check(case)


@fuzz("params")
@given(strategy("params"))
def test_mutated_parameter_files_and_sets(case: Case) -> None:
    check(case)


@fuzz("gust")
@given(strategy("gust"))
def test_mutated_gust_specs(case: Case) -> None:
    check(case)


@fuzz("signal")
@given(strategy("signal"))
def test_mutated_signal_specs(case: Case) -> None:
    check(case)


@fuzz("sweep")
@given(strategy("sweep"))
def test_mutated_sweep_specs(case: Case) -> None:
    check(case)


@fuzz("argv")
@given(strategy("argv"))
def test_mutated_argument_lists(case: Case) -> None:
    check(case)


def test_the_judge_tells_escapes_apart() -> None:
    from _fuzz_cases import judge

    assert judge(0, "") is None
    assert judge(2, "error: m.toml: element 'K' value: ...\n") is None
    assert judge(2, "warning\nerror: x\n") is not None
    assert judge(2, "") is not None
    assert judge(1, "") is not None
    assert judge(0, "Traceback (most recent call last):\n  ...") is not None


def test_an_exception_or_a_hang_is_an_escape_not_a_crash(monkeypatch) -> None:
    import time

    import gustwing.cli

    monkeypatch.setattr(gustwing.cli, "main", lambda argv: 1 // 0)
    out = run_case(Case("argv", ("models",)))
    assert out.escape is not None and "ZeroDivisionError" in out.escape
    monkeypatch.setattr(gustwing.cli, "main", lambda argv: time.sleep(5))
    out = run_case(Case("argv", ("models",), time_limit=0.2))
    assert out.escape is not None and "time limit" in out.escape and out.elapsed < 2
