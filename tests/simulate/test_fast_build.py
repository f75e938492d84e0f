"""FastLTI's build cache, input compression, lazy states engine and threaded outputs.

Each is an optimisation that must not change a result: the checks compare with
lsim (to the 1e-8 of tests/simulate/test_fast.py) or, where the same arithmetic
runs another way, with the plain path exactly.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from scipy.signal import lsim

from gustwing.bondgraph._statespace import StateSpace
from gustwing.simulate import _fast
from gustwing.simulate._fast import FastLTI, simulate_fast

RTOL = 1e-8


def model(A, B, C, D, name: str = "test", prefix: str = "u") -> StateSpace:
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    return StateSpace(
        A,
        B,
        C,
        D,
        [f"x{i}" for i in range(n)],
        [f"{prefix}{i}" for i in range(m)],
        [f"y{i}" for i in range(p)],
        name=name,
    )


def stable(rng: np.random.Generator, n: int, m: int, p: int, shared: int | None = None):
    """A random stable model; with ``shared``, its ``m`` inputs reach the states through
    only ``shared`` directions (several inputs into one equation, as forces on a mass)."""
    A = rng.normal(size=(n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.2) * np.eye(n)
    if shared is None:
        B = rng.normal(size=(n, m))
    else:
        B = rng.normal(size=(n, shared)) @ rng.normal(size=(shared, m))
    return A, B, rng.normal(size=(p, n)), np.zeros((p, m))


def assert_close(got: np.ndarray, ref: np.ndarray, rtol: float = RTOL) -> None:
    assert got.shape == ref.shape
    assert np.max(np.abs(got - ref)) <= rtol * np.max(np.abs(ref))


@pytest.fixture(autouse=True)
def empty_cache():
    _fast._CACHE.clear()
    yield
    _fast._CACHE.clear()


def test_a_second_build_of_the_same_matrices_is_the_cached_one():
    rng = np.random.default_rng(1)
    A, B, C, D = stable(rng, 12, 3, 2)
    a = FastLTI.build(model(A, B, C, D), 1e-3, "foh")
    b = FastLTI.build(model(A.copy(), B.copy(), C.copy(), D.copy(), name="other"), 1e-3, "foh")
    assert b._parts is a._parts
    assert b.ss.name == "other"  # the names are the new model's
    for changed in (
        FastLTI.build(model(A, B, C, D), 2e-3, "foh"),
        FastLTI.build(model(A, B, C, D), 1e-3, "zoh"),
        FastLTI.build(model(A, B, C, D), 1e-3, "foh", "dense"),
        FastLTI.build(model(A * (1 + 1e-15), B, C, D), 1e-3, "foh"),
    ):
        assert changed._parts is not a._parts


def test_cache_keeps_its_size():
    rng = np.random.default_rng(2)
    for _ in range(_fast._CACHE_SIZE + 3):
        FastLTI.build(model(*stable(rng, 4, 1, 1)), 1e-3)
    assert len(_fast._CACHE) == _fast._CACHE_SIZE


@pytest.mark.parametrize("hold", ["zoh", "foh"])
@pytest.mark.parametrize(("n", "method"), [(10, "modal"), (80, "modal"), (10, "dense")])
def test_inputs_sharing_directions_are_compressed_and_exact(hold, n, method):
    rng = np.random.default_rng(n)
    A, B, C, D = stable(rng, n, 24, 3, shared=3)
    ss = model(A, B, C, D)
    fast = FastLTI.build(ss, 1e-2, hold, method)
    assert fast._parts["inputs"].R is not None and fast._parts["inputs"].R.shape == (3, 24)
    t = np.arange(800) * 1e-2
    u = rng.normal(size=(t.size, 24))
    x0 = rng.normal(size=n)
    _, y_ref, x_ref = lsim((A, B, C, D), u, t, x0, interp=hold == "foh")
    x, y = fast.simulate(u, x0, states=True)
    assert_close(y, y_ref)
    assert_close(x, x_ref)


def test_inputs_with_independent_directions_are_not_compressed():
    rng = np.random.default_rng(3)
    fast = FastLTI.build(model(*stable(rng, 10, 4, 3)), 1e-2)
    assert fast._parts["inputs"].R is None


def test_the_states_engine_is_built_only_when_asked_for():
    rng = np.random.default_rng(4)
    ss = model(*stable(rng, 10, 2, 2))
    fast = FastLTI.build(ss, 1e-2, "foh")
    assert fast._parts["states"]._engine is None
    u = rng.normal(size=(300, 2))
    fast.simulate(u)
    assert fast._parts["states"]._engine is None
    x, _ = fast.simulate(u, states=True)
    assert x is not None and fast._parts["states"]._engine is not None


@pytest.mark.parametrize("states", [False, True])
def test_outputs_on_other_threads_equal_one_thread_exactly(monkeypatch, states):
    # one long record: its states are stepped on this thread, the outputs of each chunk
    # on a pool; the same arithmetic, so the same numbers
    rng = np.random.default_rng(5)
    ss = model(*stable(rng, 90, 5, 7))
    t = np.arange(300_000) * 1e-3
    u = rng.normal(size=(t.size, 5))
    monkeypatch.setattr(_fast, "_idle_cores", lambda: 0)
    x1, y1 = simulate_fast(ss, u, t, hold="foh", states=states)
    monkeypatch.setattr(_fast, "_idle_cores", lambda: 3)
    pools: list[int] = []

    class Counted(ThreadPoolExecutor):
        def __init__(self, workers: int) -> None:
            pools.append(workers)
            super().__init__(workers)

    monkeypatch.setattr(_fast, "ThreadPoolExecutor", Counted)
    x3, y3 = simulate_fast(ss, u, t, hold="foh", states=states)
    assert pools == [2]  # the outputs did go to a pool
    assert np.array_equal(y1, y3)
    if states:
        assert np.array_equal(x1, x3)
