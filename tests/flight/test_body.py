"""The body's equations about a point that is not the CG, against equations written
about the true CG (Newton-Euler at the CG, body axes).

The uav's body axes sit at the airframe's CG; the GMS weighs 1.03 kg on wings 2 cm
behind it. About such an origin, each mass off it needs its own rotating-frame
terms (``omega x p``): the pitch equation's ``-m x (w' - q u)`` and the surge's
``m q^2 x``. Both checks below fail by 10-30 % without them (measured: the bare
body's pitch acceleration off by 0.16 N m s/rad times q, the uav's phugoid at 1.20
rad/s against 1.36), and the energy balance cannot see them (a gyrator stores
nothing).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from gustwing.bondgraph import BondGraph
from gustwing.flight import modes, trim, uav
from gustwing.flight._body import add_body, add_frame_coupling
from gustwing.models import load_parameters

M0, MC, XC, I0, G = 0.45, 1.03, -0.02, 0.025, 9.80665


def _offset_mass_body() -> BondGraph:
    """The uav's body with one point mass ``MC`` at ``XC`` on the x axis, on a
    junction whose flow is its velocity down (``w - XC q``), as the GMS sits on its
    strip; constant forces ``X``, ``Z`` at the origin and a couple ``M`` as inputs."""
    bg = BondGraph("offset")
    for name, v in (("g", G), ("V_flight", 8.0), ("m0", M0), ("mc", MC), ("xc", XC), ("I0", I0)):
        bg.parameter(name, v, unit="SI", source="assumed", description=name)
    theta = add_body(
        bg, mass="m0 + mc", heave_mass="m0", inertia="I0", dof="full", weight="m0", origin_mass="m0"
    )
    bg.add("p.v", "0", description="the mass's velocity from the body's")
    bg.add("p", "1", description="the mass's velocity, down")
    bg.add("p.Tw", "TF", ratio="1", description="heave")
    bg.add("p.Tq", "TF", ratio="-xc", description="pitch rate times the arm")
    bg.add("p.I", "I", value="mc", description="the offset mass (derivative causality)")
    bg.add("p.W", "MSe", expr=f"mc*g*cos({theta})", description="its weight, down")
    bg.add("p.Wx", "MSe", expr=f"-mc*g*sin({theta})", description="its weight along x")
    for t, h in (
        ("body.w", "p.Tw"),
        ("body.q", "p.Tq"),
        ("p.Tw", "p.v"),
        ("p.Tq", "p.v"),
        ("p.v", "p"),
        ("p", "p.I"),
        ("p.W", "p"),
        ("p.Wx", "body.u"),
    ):
        bg.connect(t, h)
    add_frame_coupling(bg, "p.frame", "p", "mc")
    for name, junction in (("X", "body.u"), ("Z", "body.w"), ("M", "body.q")):
        bg.input(name)
        bg.add(f"F{name}", "MSe", expr=name, description=f"applied {name}")
        bg.connect(f"F{name}", junction)
    return bg


def test_an_offset_mass_moves_as_newton_euler_about_the_true_cg() -> None:
    m = _offset_mass_body().build()
    rhs = m.compiled().rhs
    idx = {s: i for i, s in enumerate(m.states)}
    mt = M0 + MC
    xg = MC * XC / mt  # the CG on the x axis
    ig = I0 + M0 * xg**2 + MC * (XC - xg) ** 2  # pitch inertia about it
    rng = np.random.default_rng(11)
    for _ in range(20):
        u, w, q, th = 8 + rng.normal(), rng.normal(), 3 * rng.normal(), rng.normal()
        fx, fz, my = rng.normal(size=3) * 5
        x = np.zeros(len(m.states))
        x[idx["body.Mu.p"]], x[idx["body.Mw.p"]], x[idx["body.Jq.p"]] = mt * u, M0 * w, I0 * q
        x[idx["body.theta.q"]] = th
        dx = rhs(0.0, x, np.array([{"X": fx, "Z": fz, "M": my}[n] for n in m.inputs]))
        du, dw, dq = (
            dx[idx[s]] / k for s, k in (("body.Mu.p", mt), ("body.Mw.p", M0), ("body.Jq.p", I0))
        )
        # about the CG: its velocity is (u, w - xg q), the weight there has no moment,
        # and the force Z at the origin, -xg from the CG, has the moment xg Z
        # (1e-10: rounding of the compiled right-hand side and the derivative-causality
        # solve; the equations are exact)
        ug, wg = u, w - xg * q
        dug, dwg = du, dw - xg * dq
        assert mt * (dug + q * wg) == pytest.approx(fx - mt * G * math.sin(th), rel=1e-10)
        assert mt * (dwg - q * ug) == pytest.approx(fz + mt * G * math.cos(th), rel=1e-10)
        assert ig * dq == pytest.approx(my + xg * fz, rel=1e-10, abs=1e-12)


# --- an independent rigid aircraft, about its true CG ---------------------------------
STIFF = {"k_hinge": 1e5}  # a drive that holds the wings: the rigid aircraft


def _coefficients(p: dict, alpha: float, slope: float, cd0: float, k: float, eta: float):
    """Normal and chordwise force coefficients of a section at ``alpha`` (lift normal
    to the relative wind, a share ``eta`` of its leading-edge suction, drag along it)
    in the wind's and the chord's frames: returns (CL, CD, normal, chordwise)."""
    cl = slope * alpha
    return cl, cd0 + k * cl**2, cl * math.cos(alpha), eta * cl * math.sin(alpha)


def _independent(p: dict):
    """Rates of (u, w_G, q, theta, eps) of the rigid aircraft about its CG, written
    from the aircraft's description, not from the bond graph."""
    mt = p["m_airframe"] + 2 * p["m_gms"]
    xw, lt = p["x_wing"], p["l_tail"]
    xg = 2 * p["m_gms"] * xw / mt
    iyy = p["Iyy_airframe"] + 2 * p["m_gms"] * xw**2 - mt * xg**2
    s_w, rho, c = 2 * p["semi_span"] * p["chord"], p["rho"], p["chord"]

    def surface(u, w_p, incidence, area, slope, cd0, k, eta):
        """Forces (X forward, Z down) of a surface whose reference point moves down at w_p."""
        a = incidence + math.atan2(w_p, u)
        cl, cd, cn, cc = _coefficients(p, a, slope, cd0, k, eta)
        ti = incidence
        qa = 0.5 * rho * area * (u * u + w_p * w_p)
        vv = math.hypot(u, w_p)
        fx = qa * (cc * math.cos(ti) - cn * math.sin(ti)) - 0.5 * rho * area * vv * cd * u
        fz_up = qa * (cn * math.cos(ti) + cc * math.sin(ti)) + 0.5 * rho * area * vv * cd * w_p
        return fx, -fz_up

    def f(x, de):
        u, wg, q, th, eps = x
        w0 = wg + xg * q  # the origin's heave
        wx, wz = surface(
            u,
            w0 - xw * q,
            p["i_wing"],
            s_w,
            p["a_wing"],
            p["CD0_wing"],
            p["k_induced"],
            p["eta_suction"],
        )
        tx, tz = surface(
            u,
            w0 + lt * q,
            p["i_tail"] + de - p["deps_dalpha"] * eps,
            p["S_tail"],
            p["a_tail"],
            p["CD0_tail"],
            1 / (math.pi * p["e_oswald"] * p["AR_tail"]),
            1.0,
        )
        v0 = math.hypot(u, w0)
        bx, bz = -0.5 * rho * p["CDA_body"] * v0 * u, -0.5 * rho * p["CDA_body"] * v0 * w0
        m0 = 0.5 * rho * v0**2 * s_w * c * p["Cm0_wing"]
        fx, fz = wx + tx + bx, wz + tz + bz
        # moments about the CG: a force Z at x (from the origin) gives -(x - xg) Z
        my = m0 - (xw - xg) * wz - (-lt - xg) * tz - (0 - xg) * bz
        g = p["g"]
        return np.array(
            [
                fx / mt - q * wg - g * math.sin(th),
                fz / mt + q * u + g * math.cos(th),
                my / iyy,
                q,
                p["V_flight"] / lt * (p["i_wing"] + math.atan2(w0, u) - eps),
            ]
        )

    return f


def test_the_phugoid_and_short_period_are_those_of_the_aircraft_about_its_cg() -> None:
    model = uav(load_parameters([], STIFF), gms=False, rigid=True, aero="quasi-steady").build()
    p = {k: v.value for k, v in model.parameters.items()}
    f = _independent(p)
    V = p["V_flight"]  # noqa: N806

    def residual(z):
        alpha, th, de = z
        x = [V * math.cos(alpha), V * math.sin(alpha), 0.0, th, p["i_wing"] + alpha]
        return f(x, de)[:3]

    alpha, th, de = fsolve(residual, [0.1, 0.0, -0.1], xtol=1e-13)
    x0 = np.array([V * math.cos(alpha), V * math.sin(alpha), 0.0, th, p["i_wing"] + alpha])
    tr = trim(model)
    # the same trim, found two ways: alpha 1e-9 (the solvers' tolerance)
    assert tr.alpha == pytest.approx(alpha, abs=1e-9)
    assert tr.inputs["delta_e"] == pytest.approx(de, abs=1e-8)
    h = 1e-6
    a = np.column_stack(
        [(f(x0 + h * e, de) - f(x0 - h * e, de)) / (2 * h) for e in np.eye(len(x0))]
    )
    ev = np.linalg.eigvals(a)
    pairs = sorted((e for e in ev if e.imag > 0), key=abs)
    md = modes(model)
    for mine, name in zip(pairs, ("phugoid", "short period"), strict=True):
        theirs = md[name]
        wn, zeta = abs(mine), -mine.real / abs(mine)
        # 5e-4: the bond graph keeps the wings' hinge modes (a 1e5 N m/rad drive, 2400
        # rad/s, whose deflection under the load shifts the modes) and the earth
        # position states; measured 7e-7 and 2.4e-5 on omega_n, 5e-5 and 5e-6 on zeta.
        # Without the offset masses' rotating-frame terms: 13 % and 18 % on omega_n
        assert theirs.omega_n == pytest.approx(wn, rel=5e-4), name
        assert theirs.zeta == pytest.approx(zeta, rel=5e-4), name
