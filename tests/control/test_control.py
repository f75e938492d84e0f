"""Designed controllers against known answers and independent computations.

* LQG on a scalar plant against its Riccati equations solved by hand.
* LQG is the H2-optimal controller (the separation principle): its closed loop's
  H2 norm equals h2syn's, to the Riccati solvers' rounding (1e-8).
* The H2 norm three ways (Gramian, frequency integral, impulse energy) agree:
  1e-7 between the first two (quad's tolerance), 1e-4 for the impulse's
  trapezoidal rule on its geometric grid.
* H-infinity: the achieved norm (a frequency sweep refined) is at most the gamma
  the design reports and equals Slycot's AB13DD (python-control's linfnorm) to
  1e-6; on random plants too, the closed loop rebuilt by python-control's LFT;
  where SB10AD's optimum is wrong (made so here) the design still achieves its
  gamma, at 1.1 times the optimum found by bisection (where no gamma is
  achieved: tests/cli/test_design_cli.py).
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
    hinf_norm,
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


def test_hinf_achieves_its_gamma(designs, feather_plant) -> None:
    d = designs["hinf"]
    assert d.gamma is not None and d.hinf_norm <= d.gamma * (1 + 1e-9)
    sys = ct.ss(d.closed_loop.A, d.closed_loop.B, d.closed_loop.C, d.closed_loop.D)
    slycot_norm = float(ct.linfnorm(sys)[0])
    assert d.hinf_norm == pytest.approx(slycot_norm, rel=1e-6)
    # the sweep, independent of AB13DD: 0.1865 against gamma 0.1940
    assert hinf_norm(d.closed_loop)[0] == pytest.approx(slycot_norm, rel=1e-6)
    # and the H-infinity design has the smallest peak of the four
    assert d.hinf_norm <= min(x.hinf_norm for x in designs.values()) * (1 + 1e-6)
    # SB10AD's optimum holds on the feather: the design sits at 1.1 times it, on the
    # full plant (no truncation), where the synthesis norm is the closed loop's
    assert d.gamma == pytest.approx(1.1 * d.gamma_opt, rel=1e-12)
    assert d.synthesis_plant is None and d.hinf_synthesis == pytest.approx(d.hinf_norm, rel=1e-6)
    _assert_achieves_its_gamma(feather_plant, d)


def _assert_achieves_its_gamma(p, d) -> None:
    """The design's closed loop on the plant it was synthesised on (its truncation,
    else the plant), rebuilt by python-control's LFT, is stable and its AB13DD norm
    at most ``gamma``, and is the ``hinf_synthesis`` it reports. 1e-6: the design's
    own acceptance tolerance (AB13DD's 1e-10 and the rounding of two LFTs formed
    differently, 1e-12 measured)"""
    s = d.synthesis_plant if d.synthesis_plant is not None else p.P
    k = d.controller
    cl = ct.ss(s.A, s.B, s.C, s.D).lft(ct.ss(k.A, k.B, k.C, k.D), p.n_u, p.n_y)
    assert np.max(np.linalg.eigvals(cl.A).real) < 0
    peak = float(ct.linfnorm(cl)[0])
    assert peak <= d.gamma * (1 + 1e-6), (peak, d.gamma)
    assert peak == pytest.approx(d.hinf_synthesis, rel=1e-6)
    assert d.gamma_opt <= d.gamma


def _random_plant(seed: int):
    """A random plant of 2 to 4 states, most of them unstable: two disturbances,
    one control, two measurements, one output and one measurement weighed."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 5))
    ss = StateSpace(
        rng.normal(size=(n, n)) - rng.uniform(-0.5, 1.5) * np.eye(n),
        rng.normal(size=(n, 3)),
        rng.normal(size=(3, n)),
        np.zeros((3, 3)),
        tuple(f"x{i}" for i in range(n)),
        ("w1", "w2", "u"),
        ("z", "y1", "y2"),
        name=f"random{seed}",
    )
    return plant(
        ss,
        disturbances=["w1", "w2"],
        controls=["u"],
        measurements=["y1", "y2"],
        performance=["z", "y1"],
        effort=float(rng.uniform(0.05, 1.0)),
        noise=float(rng.uniform(0.01, 0.5)),
    )


@pytest.mark.parametrize("seed", range(4))
def test_every_reported_gamma_is_achieved_on_random_plants(seed: int) -> None:
    # the norm at 1.1 times the optimum sits 0.3 % to 8 % below gamma on these
    # (seeds 0 to 39 measured), so the 1e-6 tolerance leaves a controller that
    # misses its gamma no room
    p = _random_plant(seed)
    _assert_achieves_its_gamma(p, hinf(p))


def test_a_wrong_optimum_is_replaced_by_the_smallest_achieved_gamma(
    monkeypatch, feather_plant, designs
) -> None:
    """SB10AD reporting a gamma no controller achieves (as on the uav, where it judges
    a gamma by the closed loop's stability alone): the design's gamma is achieved all
    the same, 1.1 times the smallest achieved gamma a bisection finds, which is
    SB10AD's true optimum to the bisection's resolution."""
    import slycot

    from gustwing.control._design import GAMMA_RTOL

    monkeypatch.setattr(slycot, "sb10ad", lambda *a, **k: (0.3 * designs["hinf"].gamma_opt,))
    d = hinf(feather_plant)
    _assert_achieves_its_gamma(feather_plant, d)
    assert d.gamma == pytest.approx(1.1 * d.gamma_opt, rel=1e-12)
    # the bisection brackets the smallest achieved gamma to GAMMA_RTOL from above;
    # SB10AD's own is accurate to sqrt(eps) (1.0029 measured: the central controller
    # fails a hair above the optimum, where it is ill-conditioned)
    ratio = d.gamma_opt / designs["hinf"].gamma_opt
    assert 1 - 1e-6 <= ratio <= 1 + GAMMA_RTOL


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
