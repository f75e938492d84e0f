"""A designed loop closed around a model, its limits, its margins, its channels.

* The paper's law closed from outside (``controlled``, the feather's own loop
  opened) is the feather with its own loop: the same equations, 1e-12 by the
  interpretive solver, 1e-6 by CVODES at rtol 1e-9 (its error, measured 3e-8).
* Unlimited, the joined nonlinear system is the linear closed loop (the LFT)
  of a linear model: 1e-6 of the response (the solvers' tolerances).
* A limited integral controller with a constant disturbance it cannot meet:
  with anti-windup its state settles where the observer form puts it
  (``x_k = w / k_i``, derived in the test), without it the state grows as
  the unmet error's integral; the clip holds the applied control at the limit.
* Margins: the classical ones against python-control's ``stability_margins``
  (1e-4: the crossings interpolated between grid points, 20 000 per 5 decades)
  and the disk margin against ``disk_margins`` on the same grid (1e-12); a
  one-channel loop's transfer is ``-K G``.
* Groups: a ``*`` control is the sum of the matching inputs' columns, a ``*``
  measurement their mean; a state nothing depends on is dropped.
* The turbulence filter's H2 norm is the turbulence's sigma (Dryden exact to
  1e-12; the von Karman rational approximation within 3 %).
"""

from __future__ import annotations

import json
import math

import control as ct
import numpy as np
import pytest

from gustwing.bondgraph import StateSpace
from gustwing.control import (
    ActuatorLimits,
    controlled,
    design_record,
    h2_norm,
    local,
    lqg,
    plant,
    saturation_statistics,
    turbulence_filter,
)
from gustwing.control._margins import _disk, classical_margins, loop_transfers
from gustwing.errors import InputError
from gustwing.models import builtin, default_parameters
from gustwing.simulate import simulate

GUST = {"gust": "step:25", "F_link": 0.0, "F_latch": 0.0}


@pytest.fixture(scope="module")
def open_feather():
    ps = default_parameters()
    m0 = builtin("feather", ps.updated({"K_ctl": 0.0})).build()
    p = plant(
        m0.statespace(),
        disturbances=["gust"],
        controls=["i_cmd"],
        measurements=["V_ctl"],
        performance=["theta"],
        noise=1e-2,
    )
    return ps, m0, p


@pytest.mark.parametrize("method, tol", [("Radau", 1e-12), ("cvodes", 1e-6)])
def test_the_paper_law_closed_outside_is_the_feather_s_own(open_feather, method, tol) -> None:
    ps, m0, p = open_feather
    rec = design_record(p, local(p, gain=float(ps["K_ctl"])))
    cl = controlled(m0, rec)
    assert "i_cmd" not in cl.inputs and cl.outputs[-1] == "controller.i_cmd.applied"
    own = builtin("feather", ps).build()
    kw = {"t_end": 0.5, "dt": 1e-3, "rtol": 1e-9, "atol": 1e-12}
    ref = simulate(own, {**GUST, "i_cmd": 0.0}, method="Radau", **kw)
    got = simulate(cl, GUST, method=method, **kw)
    for out in ("theta", "F_flap", "i_coil", "V_pzt"):
        assert np.max(np.abs(got[out] - ref[out])) <= tol * np.max(np.abs(ref[out])), out


def test_unlimited_the_joined_system_is_the_linear_closed_loop(open_feather) -> None:
    _, m0, p = open_feather
    d = lqg(p)
    cl = controlled(m0, design_record(p, d))
    t_end, dt = 0.3, 1e-3
    got = simulate(cl, {**GUST, "gust": "step:1"}, t_end=t_end, dt=dt, rtol=1e-10, atol=1e-13)
    lin = d.closed_loop  # w:gust, v:V_ctl -> z:theta, z:effort.i_cmd
    ref = simulate(lin, {"w:gust": "step:1", "v:V_ctl": 0.0}, t_end=t_end, dt=dt)
    for k, out in ((0, "theta"), (1, "controller.i_cmd.applied")):
        scale = 1.0 if k == 0 else p.effort
        want = ref.y[:, k] / scale
        assert np.max(np.abs(got[out] - want)) <= 1e-6 * np.max(np.abs(want)), out


def _integral_loop(anti_windup: bool, limit: float, ki: float = 2.0):
    """dx/dt = -x + u + w, y = x; the controller dxk/dt = y, u = -ki xk (u named as a
    coil's command: the limit applies to ``i_cmd`` channels)."""
    g = StateSpace(
        np.array([[-1.0]]),
        np.array([[1.0, 1.0]]),
        np.array([[1.0]]),
        np.zeros((1, 2)),
        ("x",),
        ("i_cmd", "w"),
        ("y",),
        name="first order",
    )
    k = StateSpace(
        np.zeros((1, 1)),
        np.ones((1, 1)),
        np.array([[-ki]]),
        np.zeros((1, 1)),
        ("xi",),
        ("y",),
        ("i_cmd",),
        name="integral",
    )
    rec = {
        "kind": "integral",
        "controller": k.to_dict(),
        "model": {"controls": {"i_cmd": ["i_cmd"]}, "measurements": {"y": ["y"]}},
    }
    lim = ActuatorLimits(limit, 1e9, 1.0, 1.0)
    return controlled(g, rec, limits=lim, anti_windup=anti_windup), lim


def test_anti_windup_keeps_a_saturated_integrator_bounded() -> None:
    ki, w, t_end = 2.0, 1.0, 20.0
    kw = {"t_end": t_end, "dt": 0.01, "rtol": 1e-10, "atol": 1e-12, "method": "LSODA"}
    with_aw, lim = _integral_loop(True, 0.5, ki)
    without, _ = _integral_loop(False, 0.5, ki)
    a = simulate(with_aw, {"w": w}, **kw)
    b = simulate(without, {"w": w}, **kw)
    # the applied control sits at -0.5 (the limit) in both; the plant then settles
    # at x = w - 0.5
    assert np.allclose(a["controller.i_cmd.applied"][-100:], -0.5, atol=1e-9)
    assert a["y"][-1] == pytest.approx(w - 0.5, rel=1e-6)
    # observer form: dxk/dt = y + L (u - c) with L = -1 (the dual LQR of (0, -ki),
    # unit weights: P = 1/ki, L = -ki P); at rest y = w - 0.5, u = -0.5, c = -ki xk:
    # 0 = (w - 0.5) - (-0.5 + ki xk)  =>  xk = w / ki
    assert a["controller.xi"][-1] == pytest.approx(w / ki, rel=1e-6)
    # without it, xk integrates the unmet 0.5 for ever
    assert b["controller.xi"][-1] == pytest.approx(0.5 * t_end, rel=0.05)
    st = saturation_statistics(a, with_aw, lim)
    assert st.spells == (1,) and st.fraction[0] > 0.95
    assert st.longest[0] == pytest.approx(st.fraction[0] * t_end, rel=0.02)


def test_a_limit_clips_what_the_coil_gets(open_feather) -> None:
    ps, m0, p = open_feather
    rec = design_record(p, local(p, gain=float(ps["K_ctl"])))
    lim = ActuatorLimits(0.02, 10.0, 2.0, 0.5)
    cl = controlled(m0, rec, limits=lim)
    r = simulate(cl, GUST, t_end=0.5, dt=1e-3, rtol=1e-8, atol=1e-11)
    assert np.max(np.abs(r["controller.i_cmd.applied"])) <= 0.02 + 1e-15
    assert np.max(np.abs(r["controller.i_cmd.command"])) > 0.05
    st = saturation_statistics(r, cl, lim)
    assert 0.5 < st.fraction[0] < 1.0 and st.travel_fraction > 0


def test_the_design_must_match_the_model(open_feather) -> None:
    _, m0, p = open_feather
    rec = design_record(p, local(p, gain=0.05))
    other = builtin("wing").build()
    with pytest.raises(InputError, match="not an input of the model"):
        controlled(other, rec)
    bad = json.loads(json.dumps(rec))
    bad["D22"] = [[1.0]]
    with pytest.raises(InputError, match="algebraic loop"):
        controlled(m0, bad)


@pytest.mark.parametrize(
    "loop",
    [ct.tf([4], [1, 3, 3, 1]), ct.tf([10], [1, 2, 0]) * ct.tf([1], [0.1, 1])],
)
def test_margins_against_python_control(loop) -> None:
    w = np.logspace(-2, 3, 20_000)
    lw = np.asarray(loop(1j * w))
    gm, pm = classical_margins(lw, w)
    gm_ref, pm_ref, *_ = ct.stability_margins(loop)
    assert gm == pytest.approx(gm_ref, rel=1e-4) and pm == pytest.approx(pm_ref, rel=1e-4)
    alpha, dgm, dpm = _disk(lw)
    a_ref, dgm_ref_db, dpm_ref = ct.disk_margins(loop, w)
    assert alpha == pytest.approx(a_ref, rel=1e-12)
    assert 20 * math.log10(dgm) == pytest.approx(dgm_ref_db, rel=1e-12)
    assert dpm == pytest.approx(dpm_ref, rel=1e-12)


def test_one_channel_loop_transfer_is_minus_k_g(open_feather) -> None:
    _, _, p = open_feather
    d = local(p, gain=0.05)
    w = np.array([0.5, 20.0, 900.0])
    b = p.blocks()
    g = np.array(
        [
            (b["C2"] @ np.linalg.solve(1j * x * np.eye(b["A"].shape[0]) - b["A"], b["B2"]))[0, 0]
            for x in w
        ]
    )
    assert np.allclose(loop_transfers(p, d.controller, w)[0], -0.05 * g, rtol=1e-10)
    assert len(d.margins) == 1 and d.margins[0].disk_margin > 0


def test_groups_and_dead_states() -> None:
    a = np.diag([-1.0, -2.0, 0.0])  # the third state: an integral nothing reads
    b = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 0.0]])
    c = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    ss = StateSpace(a, b, c, np.zeros((2, 3)), ("x1", "x2", "pos"), ("u1", "u2", "w"), ("y1", "y2"))
    p = plant(ss, disturbances=["w"], controls=["u*"], measurements=["y*"], performance=["y1"])
    assert p.dropped == ("pos",) and p.P.A.shape == (2, 2)
    blk = p.blocks()
    assert np.allclose(blk["B2"][:, 0], [1.0, 1.0])  # u1 + u2
    assert np.allclose(blk["C2"][0], [0.5, 0.5])  # the mean of y1, y2
    assert p.control_map == (("u1", "u2"),) and p.measurement_map == (("y1", "y2"),)
    with pytest.raises(InputError, match="no input matches 'v\\*'"):
        plant(ss, disturbances=["w"], controls=["v*"], measurements=["y1"], performance=["y1"])


def test_the_turbulence_filter_has_the_turbulence_s_sigma() -> None:
    f = turbulence_filter("dryden:component=w,h=50,severity=moderate,V=8")
    assert h2_norm(f) == pytest.approx(1.5433333333333334, rel=1e-12)
    f = turbulence_filter("von-karman:component=w,h=50,severity=moderate,V=8")
    assert h2_norm(f) == pytest.approx(1.5433333333333334, rel=0.03)
    with pytest.raises(InputError, match="turbulence"):
        turbulence_filter("step:1")


@pytest.mark.parametrize(
    "loop, gm_want",
    [(ct.tf([-4], [1, 3, 3, 1]), 0.25), (ct.tf([2], [1, -1]), 0.5)],
)
def test_a_phase_crossover_at_dc_and_margins_below_one(loop, gm_want) -> None:
    """L(0) < 0: the phase is -180 deg at w = 0, which no sign change shows; the
    margin is a gain *reduction* (below 1), as python-control gives it."""
    w = np.concatenate([[0.0], np.logspace(-2, 3, 20_000)])
    lw = np.concatenate([[complex(loop(0))], np.asarray(loop(1j * w[1:]))])
    gm, pm = classical_margins(lw, w)
    gm_ref, pm_ref, *_ = ct.stability_margins(loop)
    assert gm == pytest.approx(gm_want, rel=1e-12) and gm == pytest.approx(gm_ref, rel=1e-9)
    assert pm == pytest.approx(pm_ref, rel=1e-4)


def test_multichannel_loop_transfer_is_the_return_difference_ratio() -> None:
    """Channel i broken, the others closed: ``1 + L_i = det(I - M) / det(I - M_oo)``
    (the return difference of one loop with the rest closed; M = K G, u = K y)."""
    rng = np.random.default_rng(7)
    n, m = 6, 3
    a = rng.normal(size=(n, n)) - 4.0 * np.eye(n)
    ss = StateSpace(
        a,
        rng.normal(size=(n, m)),
        rng.normal(size=(m, n)),
        np.zeros((m, m)),
        tuple(f"x{i}" for i in range(n)),
        tuple(f"u{i}" for i in range(m)),
        tuple(f"y{i}" for i in range(m)),
    )
    ss = StateSpace(
        ss.A,
        np.hstack([ss.B, np.ones((n, 1))]),
        ss.C,
        np.zeros((m, m + 1)),
        ss.states,
        (*ss.inputs, "w"),
        ss.outputs,
    )
    p = plant(
        ss,
        disturbances=["w"],
        controls=list(ss.inputs[:m]),
        measurements=list(ss.outputs),
        performance=["y0"],
    )
    k = local(p, gain=-0.3).controller
    w = np.array([0.0, 0.7, 5.0, 40.0])
    lt = loop_transfers(p, k, w)
    for j, x in enumerate(w):
        g = p.P.C[-m:] @ np.linalg.solve(1j * x * np.eye(n) - p.P.A, p.P.B[:, -m:])
        mm = -0.3 * g
        for i in range(m):
            o = [c for c in range(m) if c != i]
            ratio = np.linalg.det(np.eye(m) - mm) / np.linalg.det(np.eye(m - 1) - mm[np.ix_(o, o)])
            assert 1 + lt[i, j] == pytest.approx(ratio, rel=1e-10)


def test_the_comparison_is_the_gramian_s_and_an_unstable_loop_has_no_rms() -> None:
    from gustwing.control._compare import comparison_rows

    for a, want in ((-1.0, math.sqrt(0.5)), (0.5, math.inf)):  # var of dx = a x + w: -1/(2a)
        ss = StateSpace(
            np.array([[a]]),
            np.array([[1.0, 1.0]]),
            np.array([[1.0]]),
            np.zeros((1, 2)),
            ("x",),
            ("w", "u"),
            ("x",),
        )
        p = plant(
            ss,
            disturbances=["w"],
            controls=["u"],
            measurements=["x"],
            performance=["x"],
            weights=[2.0],
            effort=0.5,
            noise=0.1,
        )
        rows = comparison_rows(p, lqg(p))
        assert rows[1][0] == "x" and rows[1][1] == pytest.approx(want, rel=1e-12)
        assert 0 < rows[1][2] < 1 / math.sqrt(2)  # the loop is stable, and quieter
    with pytest.raises(InputError, match="none zero"):
        plant(
            ss,
            disturbances=["w"],
            controls=["u"],
            measurements=["x"],
            performance=["x"],
            weights=[0.0],
        )


def test_only_coil_currents_are_limited(open_feather) -> None:
    ps, m0, _ = open_feather
    p = plant(
        m0.statespace(),
        disturbances=["gust"],
        controls=["F_link"],  # a force on the linkage: no coil, no current limit
        measurements=["V_pzt"],
        performance=["theta"],
        noise=1e-2,
    )
    cl = controlled(
        m0, design_record(p, local(p, gain=0.1)), limits=ActuatorLimits(1e-3, 1e-3, 2.0, 1.0)
    )
    assert np.all(np.isinf(cl.limits))
