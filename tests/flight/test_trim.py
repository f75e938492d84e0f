"""Trim of the gliding UAV: a steady glide that stays steady, at the glide angle of its forces."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gustwing.flight import TrimError, trim, uav
from gustwing.gusts import parse_gust
from gustwing.models import load_parameters
from gustwing.simulate import simulate

SMALL = {"n_feathers": 2, "n_strips": 4}


@pytest.fixture(scope="module")
def small():
    m = uav(**SMALL).build()
    return m, trim(m)


def test_the_trim_is_a_steady_glide_at_v_flight(small) -> None:
    m, tr = small
    assert tr.V == pytest.approx(8.0, rel=1e-12)
    assert tr.residual < 1e-9
    assert tr.gamma < 0  # a glider descends
    assert tr.theta == pytest.approx(tr.alpha + tr.gamma, abs=1e-12)
    # load factor: lift over weight, cos(gamma) in the glide (the lift carries the
    # weight's part normal to the path, the drag the rest)
    assert tr.outputs["nz"] == pytest.approx(math.cos(tr.gamma), rel=1e-9)
    assert tr.W_over_S == pytest.approx(
        (0.45 + 2 * (0.098 + 2 * 0.026)) * 9.80665 / (2 * 0.98 * 0.25), rel=1e-12
    )
    assert set(tr.state) == set(m.states) and set(tr.inputs) == set(m.inputs)


def test_the_glide_angle_is_minus_atan_d_over_l(small) -> None:
    # gamma from the kinematics (theta - alpha), D/L from the force sums
    _, tr = small
    assert tr.gamma == pytest.approx(-math.atan(tr.outputs["D"] / tr.outputs["L"]), abs=1e-10)
    assert tr.L_over_D == pytest.approx(-1.0 / math.tan(tr.gamma), rel=1e-9)


def test_a_trimmed_glide_stays_trimmed_for_60_s(small) -> None:
    m, tr = small
    res = simulate(m, dict(tr.inputs), t_end=60.0, dt=0.5, x0=dict(tr.state))
    for s in m.states:
        if s in ("body.x.q", "body.z.q"):
            continue
        ref = tr.state[s]
        dev = np.max(np.abs(res[s] - ref))
        assert dev <= 1e-6 * max(1.0, abs(ref)), (s, dev)
    # and flies its straight path: x and h grow at V cos(gamma) and V sin(gamma)
    np.testing.assert_allclose(res["x"], tr.V * math.cos(tr.gamma) * res.t, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(res["h"], tr.V * math.sin(tr.gamma) * res.t, rtol=1e-6, atol=1e-6)


def test_the_whole_aircraft_lift_slope_is_the_textbook_one() -> None:
    # a_w + a_t (S_t/S)(1 - deps/dalpha) (the wing's Helmbold slope, the tail's, the
    # downwash) to 5 %: the model resolves the forces along the local winds at a
    # 6 deg trim exactly, which adds terms of order alpha CL/a (3 %) to linear theory
    m = uav(gms=False, rigid=True, aero="quasi-steady").build()
    p = {k: v.value for k, v in m.parameters.items()}
    S = 2 * p["semi_span"] * p["chord"]  # noqa: N806
    textbook = p["a_wing"] + p["a_tail"] * p["S_tail"] / S * (1 - p["deps_dalpha"])
    assert trim(m).CL_alpha == pytest.approx(textbook, rel=0.05)
    # Helmbold's slope of the AR 7.84 wing: 2 pi A / (2 + sqrt(A^2 + 4))
    A = 2 * 0.98 / 0.25  # noqa: N806
    assert p["a_wing"] == pytest.approx(2 * math.pi * A / (2 + math.sqrt(A * A + 4)), rel=1e-4)


def test_the_plunge_case_trims_level() -> None:
    m = uav(gms=False, dof="plunge", aero="quasi-steady").build()
    tr = trim(m)
    assert tr.dof == "plunge" and abs(tr.gamma) < 1e-10
    # level: lift and the held surge's force (a thrust along the body axis, tilted up
    # by alpha) carry the weight: nz = 1 - T sin(alpha) / W, T = D / cos(alpha)
    p = {k: v.value for k, v in m.parameters.items()}
    weight = p["m_total"] * p["g"]
    thrust = tr.outputs["D"] / math.cos(tr.alpha)
    assert tr.outputs["nz"] == pytest.approx(1.0 - thrust * math.sin(tr.alpha) / weight, rel=1e-9)
    assert tr.inputs["theta_hold"] == pytest.approx(tr.alpha, abs=1e-10)


@pytest.mark.parametrize(
    ("sets", "word"),
    [({"V_flight": 3.0}, "stall"), ({"l_tail": 0.01}, "tail")],
)
def test_an_untrimmable_aircraft_is_a_trim_error_naming_why(sets, word) -> None:
    m = uav(load_parameters([], sets), gms=False, aero="quasi-steady").build()
    with pytest.raises(TrimError, match=word):
        trim(m)


def test_a_parameter_the_uav_cannot_fly_with_is_named_when_it_is_built() -> None:
    from gustwing.errors import ModelError

    with pytest.raises(ModelError, match="'V_flight' must be > 0"):
        uav(load_parameters([], {"V_flight": 0.0}))


@pytest.mark.parametrize(("gms", "tol"), [(False, 1e-3), (True, 5e-3)])
def test_small_gusts_meet_the_linearisation(gms, tol) -> None:
    # the nonlinear model and its tangent at the trim, through a 1 mm/s gust with its
    # penetration delays: they differ by second-order terms, of order U/V = 1.2e-4 of
    # the response (3 mm/s gives 1.2e-3 in theta: it scales), so 1e-3 of the peak
    # (the solver's error, 1e-10 of the trim's states, is 1e-4 of it). With the GMS,
    # the relief's clip max(theta, 0) has its kink at the closed feather, the trim:
    # its tangent is one-sided there, and the
    # relief is off by its asymmetric part: 2.5e-3 measured, so 5e-3 (3.2e-4 without)
    from gustwing.gusts import penetration_delays

    m = uav(gms=gms, **SMALL).build()
    tr = trim(m)
    ss = m.linearize(dict(tr.state), dict(tr.inputs))
    g = parse_gust("one-minus-cosine:H=3,V=8,U_ds=0.001")
    taus = penetration_delays(m.inputs, m.parameters, 8.0)
    gusts = {n: g.delayed(t) for n, t in taus.items()}
    nl = simulate(
        m, dict(tr.inputs) | gusts, t_end=2.0, dt=0.005, x0=dict(tr.state), rtol=1e-10, atol=1e-12
    )
    lin = simulate(ss, {n: 0.0 for n in ss.inputs} | gusts, t_end=2.0, dt=0.005)
    outs = ["nz", "q", "theta", "M_root_left"] + (["wing_left.feather1.theta"] if gms else [])
    for out in outs:
        d_nl = nl[out] - tr.outputs[out]
        peak = np.max(np.abs(d_nl))
        assert peak > 0
        np.testing.assert_allclose(d_nl, lin[out], atol=tol * peak, err_msg=out)
