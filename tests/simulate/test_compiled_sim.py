"""Compiled simulation (CVODES on the CasADi functions) against the interpretive reference.

The reference is ``solve_ivp`` (Radau) on the interpretive right-hand side,
with the same tight tolerances (``rtol = 1e-10``, ``atol = 1e-12``; ``1e-9``,
``1e-11`` where the reference restarts at every sample). Both keep
their local errors below ``rtol |x| + atol``; over runs of a few to tens of
time constants the global errors grow to a modest multiple of that, so where
both integrate the same input we allow ``1e-6`` of each column's largest
value (measured: 1e-9 to 1e-7).

The compiled path holds piecewise-constant inputs per piece (exactly, like the
reference) and interpolates the others linearly between samples at the grid
and the breakpoints (first-order hold). Where the input is not linear between
samples, that hold is checked two independent ways:

* against the reference driven by the same hold (a ``TimeSeries`` of the
  samples): the same input, so the integrator tolerance above;
* for a sine of frequency ``f``, the hold's fundamental is the sine scaled by
  ``sinc(f dt)**2`` (its harmonics near ``1/dt`` are filtered by the mass), so
  the reference driven by the scaled sine agrees to the integrator tolerance;
  against the exact signal, the difference is of the size of the hold's error
  ``dt**2 / 8 max|u''|`` relative to ``max|u|``, times the system's gain ratio
  (we allow 10 times the input's relative error).
"""

from __future__ import annotations

import numpy as np
import pytest

from gustwing.bondgraph import BondGraph, load_model
from gustwing.bondgraph._compiled import cache_info
from gustwing.errors import InputError, ModelError
from gustwing.examples import EXAMPLES_DIR, mass_spring_damper
from gustwing.gusts import OneMinusCosine
from gustwing.models import builtin, default_parameters
from gustwing.simulate import Pulse, Sine, Step, TimeSeries, simulate

TIGHT = {"rtol": 1e-10, "atol": 1e-12}
HELD = {"rtol": 1e-9, "atol": 1e-11}  # for references restarted at every sample (slow)


@pytest.fixture(scope="module")
def duffing():
    return load_model(EXAMPLES_DIR / "duffing.toml")


@pytest.fixture(scope="module")
def wing():
    return builtin("wing", aero="unsteady", stall=True).build()


def assert_close(a, b, rel: float):
    """Each column of ``a`` within ``rel`` of the largest |value| of that column of ``b``."""
    for key in ("x", "y"):
        A, B = getattr(a, key), getattr(b, key)
        scale = np.maximum(np.abs(B).max(axis=0), 1e-300)
        err = np.abs(A - B).max(axis=0) / scale
        assert err.max() <= rel, (key, float(err.max()))


@pytest.mark.parametrize(
    "signal",
    [Step(1.0), Step(1.0, t0=0.305), Pulse(2.0, t0=0.3, width=0.5), Pulse(-1.5, 0.123, 0.4)],
    ids=["step-at-0", "step-off-grid", "pulse-on-grid", "pulse-off-grid"],
)
def test_duffing_held_inputs_equal_the_reference(duffing, signal):
    """No breakpoint inside the run, or jumps on and between grid times."""
    a = simulate(duffing, {"F": signal}, t_end=4.0, dt=0.01, **TIGHT)
    b = simulate(duffing, {"F": signal}, t_end=4.0, dt=0.01, method="Radau", **TIGHT)
    assert a.method == "cvodes" and b.method == "Radau"
    np.testing.assert_array_equal(a.u, b.u)
    assert_close(a, b, 1e-6)


def test_duffing_sine_is_a_first_order_hold(duffing):
    dt, f, t_end = 0.02, 0.5, 4.0
    sine = Sine(2.0, f)
    a = simulate(duffing, {"F": sine}, t_end=t_end, dt=dt, **HELD)
    # the same input: the samples, linearly interpolated
    t = np.linspace(0.0, t_end, round(t_end / dt) + 1)
    held = simulate(
        duffing, {"F": TimeSeries(t, sine(t))}, t_end=t_end, dt=dt, method="Radau", **HELD
    )
    assert_close(a, held, 1e-6)
    # its fundamental: the sine times sinc(f dt)^2 (= 1 - (2 pi f dt)^2 / 12)
    scaled = Sine(2.0 * np.sinc(f * dt) ** 2, f)
    fund = simulate(duffing, {"F": scaled}, t_end=t_end, dt=dt, method="Radau", **HELD)
    assert_close(a, fund, 1e-6)
    # and the exact sine: within 10x the hold's relative error, dt^2/8 (2 pi f)^2
    exact = simulate(duffing, {"F": sine}, t_end=t_end, dt=dt, method="Radau", **HELD)
    assert_close(a, exact, 10 * dt**2 / 8 * (2 * np.pi * f) ** 2)


@pytest.mark.parametrize("t0", [0.0, 0.505], ids=["at-0", "off-grid"])
def test_wing_unsteady_stall_under_a_25_m_s_step(wing, t0):
    """The stall cap is active (the 25 m/s step is far beyond stall)."""
    a = simulate(wing, {"gust": Step(25.0, t0=t0)}, t_end=1.0, dt=0.01, **TIGHT)
    b = simulate(wing, {"gust": Step(25.0, t0=t0)}, t_end=1.0, dt=0.01, method="Radau", **TIGHT)
    assert_close(a, b, 1e-6)


def test_wing_unsteady_stall_under_a_1_cosine_gust(wing):
    dt, t_end = 0.02, 1.5
    gust = OneMinusCosine(H=9.0, V=16.0, t0=0.105)  # start, peak and end between grid times
    a = simulate(wing, {"gust": gust}, t_end=t_end, dt=dt, **HELD)
    # the same input: samples at the grid and the gust's breakpoints
    t = np.linspace(0.0, t_end, round(t_end / dt) + 1)
    s = np.union1d(t, gust.breakpoints)
    held = simulate(
        wing, {"gust": TimeSeries(s, gust(s))}, t_end=t_end, dt=dt, method="Radau", **HELD
    )
    assert_close(a, held, 1e-6)
    # the exact gust: u'' = U/2 (pi V / H)^2 at most
    exact = simulate(wing, {"gust": gust}, t_end=t_end, dt=dt, method="Radau", **HELD)
    rel = dt**2 / 8 * (np.pi * gust.V / gust.H) ** 2 / 2
    assert_close(a, exact, 10 * rel)

    # the hold is what differs from the exact gust: far more than from the held input
    def err(r, ref):
        return float(np.abs(np.asarray(r["F"]) - np.asarray(ref["F"])).max())

    assert err(a, exact) > 10 * err(a, held)


def test_auto_picks_cvodes_for_a_nonlinear_bond_graph_model(duffing):
    res = simulate(duffing, {"F": 1.0}, t_end=1.0, dt=0.1)
    assert res.method == "cvodes"


def test_cvodes_on_a_linear_model_equals_the_exact_discretisation():
    model = mass_spring_damper().build()
    a = simulate(model, {"F": Step(1.0, t0=0.25)}, t_end=20.0, dt=0.01, method="cvodes", **TIGHT)
    b = simulate(model, {"F": Step(1.0, t0=0.25)}, t_end=20.0, dt=0.01)
    assert b.method == "exact-zoh"
    assert_close(a, b, 1e-6)


def test_constant_sources_and_initial_states_are_honoured():
    bg = BondGraph("lifted")
    bg.add("G", "Se", value=-9.81)  # a constant source: a fixed input of the state space
    bg.add("J", "1")
    bg.add("M", "I", value=2.0)
    bg.add("K", "C", law="50*q + 500*q**3")
    bg.add("B", "R", value=0.7)
    for e in ("M", "K", "B"):
        bg.connect("J", e)
    bg.connect("G", "J")
    bg.output("x", "K.q")
    model = bg.build()
    x0 = {"M.p": 0.3, "K.q": -0.05}
    a = simulate(model, {}, t_end=5.0, dt=0.01, x0=x0, **TIGHT)
    b = simulate(model, {}, t_end=5.0, dt=0.01, x0=x0, method="Radau", **TIGHT)
    assert a.x[0].tolist() == [0.3, -0.05]
    assert_close(a, b, 1e-6)


def test_a_statespace_cannot_use_cvodes():
    ss = mass_spring_damper().build().statespace()
    with pytest.raises(InputError, match="method 'cvodes' needs a bond-graph model"):
        simulate(ss, {"F": 1.0, **{}}, t_end=1.0, dt=0.1, method="cvodes")


def test_a_solver_failure_names_model_method_and_time():
    bg = BondGraph("blowup")  # dq/dt = p, dp/dt = q^3: escapes to infinity near t = 1.3 s
    bg.add("J", "1")
    bg.add("M", "I", value=1.0)
    bg.add("K", "C", law="-q**3")
    bg.connect("J", "M")
    bg.connect("J", "K")
    model = bg.build()
    with pytest.raises(ModelError, match=r"blowup: solver cvodes failed at t = 1\.\d+ s"):
        simulate(model, {}, t_end=5.0, dt=0.01, x0={"K.q": 1.0, "M.p": 1.0})


def test_a_parameter_sweep_compiles_once(wing):
    simulate(wing, {"gust": Step(25.0)}, t_end=0.5, dt=0.01)  # compiled, integrators kept
    before = cache_info()
    out = []
    for k in (1.0, 2.0):
        ps = default_parameters().updated({"k_root": k})
        model = builtin("wing", ps, aero="unsteady", stall=True).build()
        out.append(simulate(model, {"gust": Step(25.0)}, t_end=0.5, dt=0.01))
    after = cache_info()
    assert after["misses"] == before["misses"]
    assert not np.allclose(out[0]["z"], out[1]["z"])  # and the parameter did change the run
