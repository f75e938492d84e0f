"""Designed controllers against known answers and independent computations.

* LQG on a scalar plant against its Riccati equations solved by hand.
* LQG is the H2-optimal controller (the separation principle): its closed loop's
  H2 norm equals h2syn's, to the Riccati solvers' rounding (1e-8).
* The H2 norm three ways (Gramian, frequency integral, impulse energy) agree:
  1e-7 between the first two (quad's tolerance), 1e-4 for the impulse's
  trapezoidal rule on its geometric grid.
* H-infinity: the achieved norm (a frequency sweep refined) is at most the gamma
  hinfsyn reports and equals Slycot's AB13DD (python-control's linfnorm) to 1e-6.
* The closed loop equals python-control's LFT of the same systems, in frequency
  response and in simulation.
* No stabilising controller beats the H2-optimal one: the H-infinity design's
  norm is at least h2syn's. The tuned local law (static: white measurement
  noise passes through it, so its norm from ``[w; v]`` is infinite) minimises
  the norm from the disturbances alone: both neighbours of its gain cost more.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from gustwing.bondgraph import StateSpace
from gustwing.control import (
    closed_loop,
    h2,
    h2_norm,
    h2_norm_frequency,
    h2_norm_impulse,
    hinf,
    local,
    lqg,
    plant,
)
from gustwing.errors import InputError
from gustwing.models import builtin, default_parameters


def _scalar(a: float) -> StateSpace:
    return StateSpace(
        np.array([[a]]),
        np.array([[1.0, 1.0]]),
        np.array([[1.0]]),
        np.zeros((1, 2)),
        ("x",),
        ("w", "u"),
        ("x",),
        name="scalar",
    )


@pytest.mark.parametrize("a", [-1.0, 0.5])
def test_lqg_of_a_scalar_plant_is_the_riccati_solution(a: float) -> None:
    rho, sigma = 0.5, 0.2
    p = plant(
        _scalar(a),
        disturbances=["w"],
        controls=["u"],
        measurements=["x"],
        performance=["x"],
        effort=rho,
        noise=sigma,
    )
    d = lqg(p)
    k = a + math.sqrt(a * a + 1 / rho**2)  # 2aP - P^2/rho^2 + 1 = 0, K = P/rho^2
    gain = a + math.sqrt(a * a + 1 / sigma**2)  # the filter's, with W = 1, V = sigma^2
    kc = d.controller
    assert kc.A[0, 0] == pytest.approx(a - k - gain, rel=1e-10)
    assert kc.B[0, 0] == pytest.approx(gain, rel=1e-10)
    assert kc.C[0, 0] == pytest.approx(-k, rel=1e-10)
    assert np.all(d.poles.real < 0)


@pytest.fixture(scope="module")
def feather_plant():
    """The paper's feather, its own local loop opened (K_ctl = 0): gust in, coil
    current the control, the PZT voltage measured, the flap angle the performance."""
    ss = builtin("feather", default_parameters().updated({"K_ctl": 0.0})).build().statespace()
    return plant(
        ss,
        disturbances=["gust"],
        controls=["i_cmd"],
        measurements=["V_pzt"],
        performance=["theta", "F_flap"],
        effort=1.0,
        noise=1e-2,
    )


@pytest.fixture(scope="module")
def designs(feather_plant):
    return {fn.__name__: fn(feather_plant) for fn in (lqg, h2, hinf, local)}


def test_lqg_is_the_h2_optimal_controller(designs) -> None:
    assert designs["lqg"].h2_norm == pytest.approx(designs["h2"].h2_norm, rel=1e-8)


@pytest.mark.parametrize("kind", ["lqg", "h2", "hinf", "local"])
def test_h2_norm_three_ways(designs, feather_plant, kind: str) -> None:
    cl = designs[kind].closed_loop
    if kind == "local":  # a static law: the norm from the disturbance alone is finite
        assert h2_norm(cl) == math.inf
        nw = feather_plant.n_w
        cl = StateSpace(
            cl.A, cl.B[:, :nw], cl.C, cl.D[:, :nw], cl.states, cl.inputs[:nw], cl.outputs
        )
        # two Bartels-Stewart solves (SciPy's, and LAPACK's DTRSYL on a sorted Schur
        # form): rounding on the feather's stiff poles, 1e-9 measured
        assert h2_norm(cl) == pytest.approx(designs[kind].h2_disturbance, rel=1e-8)
    g = h2_norm(cl)
    assert 0 < g < math.inf
    # quad's integral of a peaky integrand over 8 decades: 1.9e-8 measured (local law)
    assert h2_norm_frequency(cl) == pytest.approx(g, rel=1e-7)
    assert h2_norm_impulse(cl) == pytest.approx(g, rel=1e-4)


def test_hinf_achieves_its_gamma(designs) -> None:
    d = designs["hinf"]
    assert d.gamma is not None and d.hinf_norm <= d.gamma * (1 + 1e-9)
    sys = ct.ss(d.closed_loop.A, d.closed_loop.B, d.closed_loop.C, d.closed_loop.D)
    slycot_norm = float(ct.linfnorm(sys)[0])
    assert d.hinf_norm == pytest.approx(slycot_norm, rel=1e-6)
    # and the H-infinity design has the smallest peak of the four
    assert d.hinf_norm <= min(x.hinf_norm for x in designs.values()) * (1 + 1e-6)


def test_no_controller_beats_the_h2_optimum(designs) -> None:
    best = designs["h2"].h2_norm
    assert designs["hinf"].h2_norm >= best * (1 - 1e-9)


def test_the_tuned_local_gain_is_a_minimum(feather_plant, designs) -> None:
    d = designs["local"]
    assert d.gain is not None and d.gain != 0.0
    for f in (0.98, 1.02):
        other = local(feather_plant, gain=f * d.gain)
        assert other.h2_disturbance > d.h2_disturbance


def test_local_law_through_a_filter(feather_plant) -> None:
    d = local(feather_plant, gain=0.05, tau=1e-3)
    k = d.controller
    assert k.A.shape == (1, 1) and k.A[0, 0] == pytest.approx(-1e3)
    # its DC gain is the static law's, its norm from [w; v] finite (the filter)
    assert (k.D - k.C @ np.linalg.solve(k.A, k.B))[0, 0] == pytest.approx(0.05)
    assert math.isfinite(d.h2_norm)


def test_the_closed_loop_is_python_control_s_lft(feather_plant, designs) -> None:
    p = feather_plant
    for kind in ("lqg", "local"):
        k = designs[kind].controller
        ours = designs[kind].closed_loop
        P = ct.ss(p.P.A, p.P.B, p.P.C, p.P.D)  # noqa: N806
        K = ct.ss(k.A, k.B, k.C, k.D) if k.A.size else ct.ss([], [], [], k.D)  # noqa: N806
        theirs = P.lft(K, p.n_u, p.n_y)
        for w in (0.1, 3.0, 100.0, 1e4):
            g1 = ours.C @ np.linalg.solve(1j * w * np.eye(ours.A.shape[0]) - ours.A, ours.B)
            g2 = np.asarray(theirs(1j * w)).reshape(g1.shape)
            assert np.allclose(g1 + ours.D, g2, rtol=1e-8, atol=1e-12 * np.abs(g2).max()), kind
        # in simulation too: a unit step of the gust through both
        from gustwing.simulate import simulate

        t = np.linspace(0.0, 2.0, 401)
        r = simulate(
            ours,
            {n: ("step:1" if n == "w:gust" else 0.0) for n in ours.inputs},
            t_end=2.0,
            dt=0.005,
        )
        u = np.zeros((len(ours.inputs), t.size))
        u[0] = 1.0
        ref = ct.forced_response(theirs, t, u).outputs
        scale = np.abs(ref).max()
        assert np.max(np.abs(r.y.T - ref)) < 1e-6 * scale, kind


def test_closed_loop_refuses_a_controller_of_the_wrong_shape(feather_plant) -> None:
    bad = StateSpace(
        np.zeros((0, 0)),
        np.zeros((0, 2)),
        np.zeros((1, 0)),
        np.zeros((1, 2)),
        (),
        ("a", "b"),
        ("c",),
    )
    with pytest.raises(InputError, match="expected 1 inputs"):
        closed_loop(feather_plant, bad)


def test_plant_names_what_it_cannot_find() -> None:
    ss = _scalar(-1.0)
    with pytest.raises(InputError, match="no input 'gust'"):
        plant(ss, disturbances=["gust"], controls=["u"], measurements=["x"], performance=["x"])
    with pytest.raises(InputError, match="effort must be > 0"):
        plant(
            ss, disturbances=["w"], controls=["u"], measurements=["x"], performance=["x"], effort=0
        )


def test_design_command_writes_a_closed_loop_anyone_can_rebuild(tmp_path, capsys) -> None:
    from gustwing.cli import main

    argv = ["design", "feather", "--set", "K_ctl=0", "--controller", "lqg"]
    argv += ["--disturbance", "gust", "--control", "i_cmd", "--measure", "V_pzt"]
    argv += ["--output", "theta", "--noise", "0.01", "--out", str(tmp_path)]
    assert main(argv) == 0
    assert "lqg: 8 controller states" in capsys.readouterr().out
    rec = __import__("json").loads((tmp_path / "design.json").read_text())
    assert rec["kind"] == "lqg" and rec["disturbances"] == ["w:gust", "v:V_pzt"]

    def sys(d):
        n, m, q = len(d["states"]), len(d["inputs"]), len(d["outputs"])
        mats = [
            np.array(d[k], dtype=float).reshape(r, c)
            for k, r, c in (("A", n, n), ("B", n, m), ("C", q, n), ("D", q, m))
        ]
        return ct.ss(*mats)

    P, K = sys(rec["plant"]), sys(rec["controller"])  # noqa: N806
    # the connections: the plant's last outputs feed the controller, which drives its
    # last inputs (python-control's lft takes them in that order)
    meas, ctl = rec["connections"]["measurements"], rec["connections"]["controls"]
    assert [m[0] for m in meas] == rec["plant"]["outputs"][-len(meas) :]
    assert [c[1] for c in ctl] == rec["plant"]["inputs"][-len(ctl) :]
    rebuilt = P.lft(K, len(ctl), len(meas))
    cl = sys(rec["closed_loop"])
    for w in (0.3, 30.0, 3e3):
        assert np.allclose(np.asarray(rebuilt(1j * w)), np.asarray(cl(1j * w)), rtol=1e-8)


@pytest.mark.slow
def test_design_on_the_wing_with_gms_needs_a_truncation(tmp_path, capsys) -> None:
    from gustwing.cli import main

    argv = ["design", "wing-gms", "--controller", "h2", "--disturbance", "gust"]
    for i in range(1, 17):
        argv += ["--control", f"feather{i}.i_cmd", "--measure", f"feather{i}.V_pzt"]
    argv += ["--output", "z", "--noise", "0.01", "--out", str(tmp_path)]
    assert main(argv) == 2  # the stiff 134-state plant defeats the Riccati solvers
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "balanced truncation" in err
    assert main([*argv, "--order", "20"]) == 0
    rec = __import__("json").loads((tmp_path / "design.json").read_text())
    a = np.array(rec["closed_loop"]["A"])
    assert a.shape == (134 + 20, 134 + 20) and np.max(np.linalg.eigvals(a).real) < 0
    assert 0 < rec["h2_norm"] < float("inf") and rec["order"] == 20
