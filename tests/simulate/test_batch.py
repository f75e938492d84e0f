"""simulate_batch: a batch in one call equals the cases simulated one by one."""

from __future__ import annotations

import numpy as np
import pytest

from gustwing import InputError
from gustwing.examples import mass_spring_damper
from gustwing.models import builtin
from gustwing.simulate import Step, simulate, simulate_batch


@pytest.fixture(scope="module")
def wing():
    return builtin("wing", aero="unsteady", stall=True).build()


@pytest.mark.parametrize("workers", [1, 2])
def test_batch_equals_one_by_one(wing, workers):
    amps = [5.0, 15.0, 25.0, 40.0]  # 40 m/s reaches the stall cap: the nonlinear regime
    cases = [{"inputs": {"gust": Step(a, t0=0.1)}} for a in amps]
    got = simulate_batch(wing, cases, t_end=2.0, dt=0.01, workers=workers)
    assert len(got) == len(amps)
    for a, r in zip(amps, got, strict=True):
        ref = simulate(wing, {"gust": Step(a, t0=0.1)}, t_end=2.0, dt=0.01)
        assert r.method == ref.method == "cvodes"
        # the same deterministic computation, in another process: bit for bit
        np.testing.assert_array_equal(r.y, ref.y)
    # the cases really differ (the batch did not repeat one of them)
    assert not np.allclose(got[0].y, got[-1].y)


def test_initial_states_and_parameters_per_case():
    bg = mass_spring_damper(2.0, 4.0, 0.5)
    cases = [
        {"inputs": {"F": 0.0}, "x0": {"K.q": 1.0}},
        {"inputs": {"F": 0.0}, "x0": {"K.q": 1.0}, "parameters": {"m": 8.0}},
    ]
    a, b = simulate_batch(bg, cases, t_end=10.0, dt=0.01, workers=2)
    # free oscillation of m x'' + b x' + k x = 0 from x(0) = 1, each with its own mass
    for r, m in ((a, 2.0), (b, 8.0)):
        ref = simulate(
            mass_spring_damper(m, 4.0, 0.5).build(),
            {"F": 0.0},
            t_end=10.0,
            dt=0.01,
            x0={"K.q": 1.0},
        )
        np.testing.assert_allclose(r["x"], ref["x"], rtol=0, atol=1e-12)
    assert not np.allclose(a["x"], b["x"])


def test_bad_batches():
    model = mass_spring_damper(2.0, 4.0, 0.5).build()
    kw = {"t_end": 1.0, "dt": 0.1}
    with pytest.raises(InputError, match="case 0 must be a mapping"):
        simulate_batch(model, [1.0], **kw)
    with pytest.raises(InputError, match="unknown key"):
        simulate_batch(model, [{"input": {}}], **kw)
    with pytest.raises(InputError, match="need the model's BondGraph"):
        simulate_batch(model, [{"inputs": {"F": 0.0}, "parameters": {"m": 1.0}}], **kw)
    bg = mass_spring_damper(2.0, 4.0, 0.5)
    with pytest.raises(InputError, match="unknown parameter 'mass'"):
        simulate_batch(bg, [{"inputs": {"F": 0.0}, "parameters": {"mass": 1.0}}], **kw)
    with pytest.raises(InputError, match="workers"):
        simulate_batch(model, [{"inputs": {"F": 0.0}}], workers=0, **kw)
    assert simulate_batch(model, [], **kw) == []
