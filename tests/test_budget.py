"""The memory budget: a request too large to allocate is refused up front."""

from __future__ import annotations

import numpy as np
import pytest

from gustwing import InputError
from gustwing._budget import (
    ENV_VAR,
    budget_override,
    check_allocation,
    memory_budget,
    parse_size,
    physical_memory,
)
from gustwing.cli import main


@pytest.mark.parametrize(
    ("text", "n"),
    [
        ("1000", 1000),
        ("2K", 2048),
        ("512M", 512 * 1024**2),
        ("512MiB", 512 * 1024**2),
        ("1.5G", int(1.5 * 1024**3)),
        ("2GB", 2 * 1024**3),
        ("1T", 1024**4),
        ("1e6", 10**6),
    ],
)
def test_parse_size(text: str, n: int) -> None:
    assert parse_size(text) == n


@pytest.mark.parametrize("text", ["", "abc", "-1G", "0", "0.5", "1X", "iB", "G", "inf", "1e400"])
def test_parse_size_refuses(text: str) -> None:
    with pytest.raises(InputError, match="memory size"):
        parse_size(text)


def test_default_is_half_the_physical_memory(monkeypatch) -> None:
    monkeypatch.delenv(ENV_VAR, raising=False)
    budget, origin = memory_budget()
    assert budget == physical_memory() // 2 or budget == int(0.5 * physical_memory())
    assert "half" in origin


def test_environment_and_override_precedence(monkeypatch) -> None:
    monkeypatch.setenv(ENV_VAR, "3M")
    assert memory_budget()[0] == 3 * 1024**2
    with budget_override(1024):
        assert memory_budget() == (1024, "set by --max-memory")
    assert memory_budget()[0] == 3 * 1024**2


def test_check_allocation_counts_samples_columns_batches() -> None:
    with budget_override(8 * 1000 * 10 * 3):
        assert check_allocation("x", 1000, 10, n_batch=3) == 240_000
        with pytest.raises(InputError) as err:
            check_allocation("case", 1001, 10, n_batch=3, hint="use fewer")
    msg = str(err.value)
    # the estimate, the budget, and how to change it
    assert "3 records x 1001 samples x 10 columns x 8 bytes" in msg
    assert "= 235 KiB, over the memory budget of 234 KiB" in msg and "use fewer" in msg
    assert "--max-memory" in msg and ENV_VAR in msg


def test_huge_counts_do_not_overflow() -> None:
    with pytest.raises(InputError, match="TiB"):
        check_allocation("x", 10**13, 10**6)


def test_simulate_refuses_before_allocating(msd) -> None:
    from gustwing.simulate import simulate

    model = msd.build()
    with (
        budget_override(10_000),
        pytest.raises(InputError, match="simulate mass-spring-damper: 2001 samples"),
    ):
        simulate(model, {"F": 1.0}, t_end=20.0, dt=0.01)
    # the same request within the budget runs
    assert simulate(model, {"F": 1.0}, t_end=20.0, dt=0.01).t.size == 2001


def test_turbulence_record_refuses() -> None:
    from gustwing.gusts import Turbulence

    turb = Turbulence(V=10.0, sigma=1.0, L=50.0, seed=1)
    with pytest.raises(InputError, match="turbulence record of 1e\\+07 s"):
        turb.record(1e7, 1e-6)


def test_fast_batch_refuses(msd) -> None:
    from gustwing.simulate import FastLTI

    fast = FastLTI.build(msd.build().statespace(), 0.01)
    u = np.zeros((4, 1000, 1))
    with budget_override(1000), pytest.raises(InputError, match="4 records x 1000 samples"):
        fast.simulate(u)


def test_cli_gust_of_72_tib_is_one_error_line(tmp_path, capsys) -> None:
    out = tmp_path / "g.csv"
    argv = ["gust", "dryden:component=w,h=50,severity=moderate,V=10"]
    argv += ["--t-end", "1e7", "--dt", "1e-6", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "memory budget" in err[0]
    assert not out.exists()  # nothing half-written


def test_cli_max_memory_option(tmp_path, capsys) -> None:
    out = tmp_path / "g.csv"
    args = ["gust", "one-minus-cosine:H=9,V=8", "--t-end", "10", "--dt", "0.001"]
    assert main(["--max-memory", "100K", *args, "--out", str(out)]) == 2
    assert "(set by --max-memory)" in capsys.readouterr().err
    assert main(["--max-memory", "1G", *args, "--out", str(out)]) == 0
    assert out.read_text().splitlines()[:2] == ["t,w", "0,0"]
    assert main(["--max-memory", "lots", "models"]) == 2
    assert capsys.readouterr().err.startswith("error: --max-memory: expected a size")
