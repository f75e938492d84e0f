"""The flying UAV as a bond graph: structure, parameters, and its equations checked by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gustwing.errors import ModelError
from gustwing.flight import UAV_OUTPUTS, trim, uav
from gustwing.models import BUILTINS, builtin, load_parameters

# the feathers' electrical states are about 1e-7 C: a small GMS keeps the tests quick
SMALL = {"n_feathers": 2, "n_strips": 4}


def _p(model) -> dict[str, float]:
    return {k: v.value for k, v in model.parameters.items()}


def test_the_default_uav_has_the_issue_s_parts() -> None:
    m = uav().build()
    # body 3 momenta + theta + x + z; per wing: hinge + 2 bending modes (2 states
    # each) and 8 strips x (2 Wagner + 3 Küssner lags); tail downwash lag; 32 feathers x 8
    assert len(m.states) == 6 + 2 * (3 * 2 + 8 * 5) + 1 + 32 * 8 == 355
    assert sum(".feather" in s for s in m.states) == 32 * 8
    assert {"wing.gust", "tail.gust", "delta_e"} <= set(m.inputs)
    assert set(UAV_OUTPUTS) <= set(m.output_names)
    assert "wing_right.feather16.theta" in m.output_names
    assert m.dependent_states == ("wing_left.gms.I32.p", "wing_right.gms.I32.p")
    assert BUILTINS["uav"].trimmed


@pytest.mark.parametrize(
    ("options", "states"),
    [
        ({"gms": False, "aero": "quasi-steady"}, 6 + 2 * 6 + 1),
        ({"gms": False, "rigid": True}, 6 + 2 * (2 + 8 * 5) + 1),
        ({"gms": False, "dof": "plunge", "aero": "quasi-steady"}, 3 + 2 * 6 + 1),
        ({"n_strips": 12, "n_feathers": 3, "n_modes": 3}, 6 + 2 * (8 + 12 * 5) + 1 + 48),
    ],
)
def test_options_change_the_state_count_as_they_say(options, states) -> None:
    assert len(builtin("uav", **options).build().states) == states


def test_every_uav_parameter_has_a_unit_and_a_source() -> None:
    bg = uav(**SMALL)
    for p in bg.parameters.values():
        assert p.source in {"published", "assumed", "table2", "paper", "standard", "derived"}, p
        assert p.description, p.name
    ps = load_parameters()
    for name, value in (("m_airframe", 0.45), ("semi_span", 0.98), ("body_length", 1.07)):
        assert ps.get(name).source == "published" and ps[name] == value
    assert ps.get("chord").source == "paper" and ps["chord"] == 0.25


@pytest.mark.parametrize(
    ("options", "word"),
    [
        ({"aero": "paper"}, "aero"),
        ({"n_strips": 0}, "n_strips"),
        ({"dof": "roll"}, "dof"),
        ({"n_modes": -1}, "n_modes"),
    ],
)
def test_bad_options_are_model_errors_that_name_them(options, word) -> None:
    with pytest.raises(ModelError, match=word):
        builtin("uav", **options)


def test_the_rigid_body_equations_match_a_hand_derivation() -> None:
    # aerodynamics off (rho = 0) and a negligible GMS: what is left is the rigid body
    # in body axes, gravity through the pitch angle, and the wings' hinge modes
    # coupled to the heave by their mass (T = 1/2 m w^2 - w L eta' + 1/2 M eta'^2),
    # with the rotating frame's omega x p of the whole momentum, the modes' included
    ps = load_parameters([], {"rho": 0.0, "m_skeleton": 1e-15, "m_flap": 1e-15, "m_stack": 1e-15})
    m = uav(ps, gms=False, rigid=True, aero="quasi-steady").build()
    p = _p(m)
    idx = {s: i for i, s in enumerate(m.states)}
    rng = np.random.default_rng(7)
    x = rng.normal(size=len(m.states))
    x[idx["body.Mu.p"]] = p["m_total"] * 8.3
    rhs = m.compiled().rhs(0.0, x, np.zeros(len(m.inputs)))

    mt, mh = p["m_total"], p["m_heave"]
    u, w = x[idx["body.Mu.p"]] / mt, x[idx["body.Mw.p"]] / mh
    q = x[idx["body.Jq.p"]] / p["Iyy"]
    th = x[idx["body.theta.q"]]
    du, dw = rhs[idx["body.Mu.p"]] / mt, rhs[idx["body.Mw.p"]] / mh
    L0, M0 = p["rhoA_wing"] * p["semi_span"] / 2, p["rhoA_wing"] * p["semi_span"] / 3  # noqa: N806
    eta_acc, eta_rate = {}, {}
    for side in ("left", "right"):
        c = p[f"wing_{side}.hinge.c"]
        assert c == pytest.approx(-L0 / M0, rel=1e-12)
        v = x[idx[f"wing_{side}.M_hinge.p"]] / M0
        eta_dot = v - c * w
        eta = x[idx[f"wing_{side}.K_hinge.q"]]
        acc = rhs[idx[f"wing_{side}.M_hinge.p"]] / M0 - c * dw
        eta_acc[side] = acc
        # M eta'' - L (w' - q u) = -K eta - D eta' (the drive's spring and damper, tip
        # coordinate; w' - q u: the absolute acceleration of the body's axis)
        K, D = p["k_hinge"] / p["semi_span"] ** 2, p["c_hinge"] / p["semi_span"] ** 2  # noqa: N806
        lhs = M0 * acc - L0 * (dw - q * u)
        assert lhs == pytest.approx(-K * eta - D * eta_dot, rel=1e-9, abs=1e-9)
        eta_rate[side] = eta_dot
        assert rhs[idx[f"wing_{side}.K_hinge.q"]] == pytest.approx(eta_dot, rel=1e-12)
    g = p["g"]
    # m u' + q p_z = -m g sin(theta), p_z = m w - sum L eta' the vertical momentum
    p_z = mt * w - L0 * (eta_rate["left"] + eta_rate["right"])
    assert mt * du + q * p_z == pytest.approx(-mt * g * math.sin(th), rel=1e-9)
    # m w' - sum L eta'' = m (q u + g cos(theta)): heave with the wings' share
    lhs = mt * dw - L0 * (eta_acc["left"] + eta_acc["right"])
    assert lhs == pytest.approx(mt * (q * u + g * math.cos(th)), rel=1e-9)
    assert rhs[idx["body.Jq.p"]] == pytest.approx(0.0, abs=1e-12)  # no moment without air
    assert rhs[idx["body.theta.q"]] == pytest.approx(q, rel=1e-12)
    assert rhs[idx["body.z.q"]] == pytest.approx(-u * math.sin(th) + w * math.cos(th), rel=1e-12)
    assert rhs[idx["body.x.q"]] == pytest.approx(u * math.cos(th) + w * math.sin(th), rel=1e-12)


def _energy(m, x: np.ndarray) -> float:
    """Kinetic and elastic energy of the storage states, and the weight's potential
    energy (-m g z, z down); the aerodynamic lag states are signals, not storage."""
    p = _p(m)
    total = 0.0
    for s, v in zip(m.states, x, strict=True):
        el = m.elements[s.rsplit(".", 1)[0]]
        if s == "body.z.q":
            total -= p["m_total"] * p["g"] * v
        elif el.kind == "I":
            total += 0.5 * v**2 / el.value.evaluate(p)
        elif el.law is None and el.name != "tail.eps":  # linear C: 1/2 q^2 / C
            total += 0.5 * v**2 / el.value.evaluate(p)
    return float(total)


def test_energy_is_conserved_with_the_air_and_the_damping_off() -> None:
    from gustwing.simulate import simulate

    # the latched GMS (a mass in derivative causality, not a state) made negligible
    sets = {"rho": 0.0, "zeta_wing": 0.0, "c_hinge": 0.0}
    sets |= {"m_skeleton": 1e-15, "m_flap": 1e-15, "m_stack": 1e-15}
    m = uav(load_parameters([], sets), gms=False, aero="quasi-steady").build()
    idx = {s: i for i, s in enumerate(m.states)}
    x0 = np.zeros(len(m.states))
    p = _p(m)
    x0[idx["body.Mu.p"]] = p["m_total"] * 8.0
    x0[idx["body.Mw.p"]] = p["m_heave"] * 0.5
    x0[idx["body.Jq.p"]] = p["Iyy"] * 0.3
    x0[idx["wing_left.K_bend1.q"]] = 0.01
    x0[idx["wing_right.K_hinge.q"]] = -0.02
    x0[idx["wing_left.M_bend2.p"]] = 0.001
    x0[idx["body.theta.q"]] = 0.1
    res = simulate(
        m,
        {n: 0.0 for n in m.inputs},
        t_end=2.0,
        dt=0.01,
        x0=dict(zip(m.states, x0, strict=True)),
        rtol=1e-11,
        atol=1e-12,
    )
    xs = np.column_stack([res[s] for s in m.states])
    h = np.array([_energy(m, xs[k]) for k in range(0, 201, 10)])
    work = p["m_total"] * p["g"] * np.abs(res["body.z.q"] - x0[idx["body.z.q"]]).max()
    assert work > 30.0  # J: it fell 2 s (no lift), so the weight did real work
    # the stored energy grows by exactly the weight's work: to 1e-8 of it
    assert np.max(np.abs(h - h[0])) < 1e-8 * work


def test_a_symmetric_uav_has_identical_wings() -> None:
    from gustwing.gusts import parse_gust, penetration_delays
    from gustwing.simulate import simulate

    m = uav(**SMALL).build()
    tr = trim(m)
    g = parse_gust("one-minus-cosine:H=4,V=8,U_ds=1.5")
    inputs = dict(tr.inputs)
    inputs.update(
        {n: g.delayed(t) for n, t in penetration_delays(m.inputs, m.parameters, 8.0).items()}
    )
    res = simulate(m, inputs, t_end=1.5, dt=0.01, x0=dict(tr.state))
    for left in [o for o in m.output_names if "left" in o]:
        right = left.replace("left", "right")
        # to 1e-9 of the output's size: the sums over the two wings round differently
        scale = np.max(np.abs(res[left])) + 1e-300
        np.testing.assert_allclose(res[left], res[right], rtol=0, atol=1e-9 * scale, err_msg=left)
    assert np.ptp(res["M_root_left"]) > 0.1  # the gust moved the wings (N m)


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"gms": False, "aero": "quasi-steady", "dof": "plunge"},
        {"rigid": True, "n_feathers": 3, "n_strips": 5},
        {"n_modes": 4, "stall": True},
    ],
)
def test_the_listed_sizes_are_the_built_ones(options) -> None:
    from gustwing.flight import uav_counts

    m = builtin("uav", **options).build()
    assert uav_counts(**options) == (len(m.states), len(m.inputs), len(m.output_names))


def test_the_uav_survives_a_model_file_round_trip(tmp_path) -> None:
    from gustwing.bondgraph import read_model, to_toml

    bg = uav(**SMALL)
    path = tmp_path / "uav.toml"
    path.write_text(to_toml(bg))
    back = read_model(path).build()
    m = bg.build()
    assert back.states == m.states and back.inputs == m.inputs
    tr = trim(m)
    x = np.array([tr.state[s] for s in m.states]) * 1.01
    u = np.array([tr.inputs[s] for s in m.inputs]) + 0.1
    np.testing.assert_allclose(back.compiled().rhs(0, x, u), m.compiled().rhs(0, x, u), rtol=1e-12)


def test_the_aerodynamic_forces_match_a_hand_computation() -> None:
    # every strip, the tail, the fuselage and the camber moment by hand, on a state
    # and inputs where nothing is zero: the surge and pitch rates and the load factor
    sets = {"m_skeleton": 1e-15, "m_flap": 1e-15, "m_stack": 1e-15}
    m = uav(load_parameters([], sets), gms=False, rigid=True, aero="quasi-steady", n_strips=4)
    m = m.build()
    p = _p(m)
    idx = {s: i for i, s in enumerate(m.states)}
    u, w, q, th, eps = 8.0, 0.6, 0.3, 0.05, 0.12
    x = np.zeros(len(m.states))
    x[idx["body.Mu.p"]] = p["m_total"] * u
    x[idx["body.Mw.p"]] = p["m_heave"] * w
    x[idx["body.Jq.p"]] = p["Iyy"] * q
    x[idx["body.theta.q"]] = th
    x[idx["tail.eps.q"]] = eps
    c0 = p["wing_left.hinge.c"]
    eta_dot = {"left": 0.2, "right": -0.1}  # hinge tip velocities relative to the body
    for side, ed in eta_dot.items():
        x[idx[f"wing_{side}.M_hinge.p"]] = p["wing_left.hinge.M"] * (ed + c0 * w)
    gw, gt, de = 0.4, 0.2, -0.1
    uin = np.zeros(len(m.inputs))
    for name, v in (("wing.gust", gw), ("tail.gust", gt), ("delta_e", de)):
        uin[m.inputs.index(name)] = v
    rhs = m.compiled().rhs(0.0, x, uin)
    out = dict(zip(m.output_names, m.compiled().output(0.0, x, uin), strict=True))

    X = Z = M = 0.0  # noqa: N806
    dy = p["semi_span"] / 4
    for ed in eta_dot.values():
        for k in range(4):
            y = (k + 0.5) * dy
            v = (w - p["x_wing"] * q) - y / p["semi_span"] * ed
            W_k = v + gw  # noqa: N806
            cl = p["a_wing"] * (p["i_wing"] + math.atan2(W_k, u))
            cd = p["CD0_wing"] + p["k_induced"] * cl**2
            half = 0.5 * p["rho"] * p["chord"] * dy * math.hypot(u, W_k)
            Zk, Xk = -half * (cl * u + cd * W_k), half * (cl * W_k - cd * u)  # noqa: N806
            X, Z, M = X + Xk, Z + Zk, M - p["x_wing"] * Zk  # noqa: N806
    W_t = w + p["l_tail"] * q + gt  # noqa: N806
    cl = p["a_tail"] * (p["i_tail"] + de + math.atan2(W_t, u) - p["deps_dalpha"] * eps)
    cd = p["CD0_tail"] + cl**2 / (math.pi * p["e_oswald"] * p["AR_tail"])
    half = 0.5 * p["rho"] * p["S_tail"] * math.hypot(u, W_t)
    Zt, Xt = -half * (cl * u + cd * W_t), half * (cl * W_t - cd * u)  # noqa: N806
    V = math.hypot(u, w)  # noqa: N806
    Dx, Dz = -0.5 * p["rho"] * p["CDA_body"] * V * u, -0.5 * p["rho"] * p["CDA_body"] * V * w  # noqa: N806
    M0 = 0.5 * p["rho"] * V**2 * 2 * p["semi_span"] * p["chord"] ** 2 * p["Cm0_wing"]  # noqa: N806
    X, Z, M = X + Xt + Dx, Z + Zt + Dz, M + p["l_tail"] * Zt + M0  # noqa: N806
    mt = p["m_total"]
    # the rotating frame's -q p_z, p_z = m w - sum L eta' (the hinge modes' L = rhoA l/2)
    p_z = mt * w - p["rhoA_wing"] * p["semi_span"] / 2 * sum(eta_dot.values())
    assert rhs[idx["body.Mu.p"]] == pytest.approx(
        X - q * p_z - mt * p["g"] * math.sin(th), rel=1e-9
    )
    assert rhs[idx["body.Jq.p"]] == pytest.approx(M, rel=1e-9)
    assert out["nz"] == pytest.approx((-Z * u + X * w) / V / (mt * p["g"]), rel=1e-9)
    assert out["D"] == pytest.approx((-X * u - Z * w) / V, rel=1e-9)


def test_docs_flight_lists_every_parameter_with_its_value() -> None:
    from pathlib import Path

    from gustwing.flight import UAV_PARAMETERS
    from gustwing.flight._flapping import FLAP_PARAMETERS
    from gustwing.models import SECTION_PARAMETERS

    doc = (Path(__file__).resolve().parents[2] / "docs" / "flight.md").read_text()
    ps = load_parameters()
    section = ("x_pitch", "CD0_section", "m_section", "I_section", "k_plunge", "k_pitch")
    assert set(SECTION_PARAMETERS) <= set(UAV_PARAMETERS) | set(section)
    for name in (*UAV_PARAMETERS, *FLAP_PARAMETERS, *section):
        assert f"| `{name}` | {ps[name]:.6g} | {ps.get(name).unit} | {ps.get(name).source} |" in doc
