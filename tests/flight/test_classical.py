"""Classical gust-load and flight-dynamics results that a correct UAV model reproduces.

* Sharp-edged gust, quasi-steady, plunge only: the load factor jumps by
  ``rho V a U / (2 W/S)`` and decays as ``exp(-t / tau)``, ``tau = 2 m / (rho V S a)``.
* Pratt-Walker (NACA TN 2964, 1953; the gust alleviation factor of FAR/CS-23
  and CS-VLA): a 1-cosine gust 25 chords long on a rigid aircraft in plunge
  with unsteady lift gives ``K_g rho V a U / (2 W/S)``, ``K_g = 0.88 mu /
  (5.3 + mu)``, ``mu = 2 (W/S) / (rho c a g)``.
* Lanchester's phugoid (1908): at constant angle of attack the speed-height
  exchange has ``omega = sqrt(2) g / V``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gustwing.flight import modes, trim, uav
from gustwing.gusts import parse_gust
from gustwing.models import load_parameters
from gustwing.simulate import Step, simulate

# a drive stiff enough that the wing does not flap up under the gust: the rigid aircraft
STIFF = {"k_hinge": 1e5}


def _plunge(aero: str):
    m = uav(load_parameters([], STIFF), gms=False, rigid=True, aero=aero, dof="plunge").build()
    tr = trim(m)
    p = {k: v.value for k, v in m.parameters.items()}
    return m, tr, p


def _gust_response(m, tr, gust, t_end: float, dt: float = 0.001) -> tuple[np.ndarray, np.ndarray]:
    # the whole aircraft meets the gust at once (the classical results have no penetration)
    inputs = dict(tr.inputs) | {"wing.gust": gust, "tail.gust": gust}
    res = simulate(m, inputs, t_end=t_end, dt=dt, x0=dict(tr.state))
    return res.t, res["nz"] - tr.outputs["nz"]


def test_a_sharp_edged_gust_in_plunge_is_the_quasi_steady_jump_and_decay() -> None:
    m, tr, p = _plunge("quasi-steady")
    U = 0.1  # m/s: small, so that the linear result applies  # noqa: N806
    S = 2 * p["semi_span"] * p["chord"]  # noqa: N806
    W = p["m_total"] * p["g"]  # noqa: N806
    # at t = 0+ the tail's downwash has not yet changed: the slope without it
    a0 = p["a_wing"] + p["a_tail"] * p["S_tail"] / S
    t, dn = _gust_response(m, tr, Step(U), 0.6)
    jump = p["rho"] * tr.V * a0 * U / (2 * W / S)
    # 3 %: the exact resolution of the forces at the 5 deg trim (order alpha CL / a;
    # 1.7 % measured)
    assert dn[1] == pytest.approx(jump, rel=0.03)
    tau = 2 * p["m_total"] / (p["rho"] * tr.V * S * tr.CL_alpha)
    t_e = t[np.argmax(dn < dn[1] / math.e)]
    # 1 %: the decay uses the settled slope CL_alpha itself (0.5 % measured, of
    # which the 1 ms grid is 0.9 % at most)
    assert t_e == pytest.approx(tau, rel=0.01)


def test_a_one_minus_cosine_gust_in_plunge_meets_pratt_walker() -> None:
    m, tr, p = _plunge("unsteady")
    S = 2 * p["semi_span"] * p["chord"]  # noqa: N806
    wl = p["m_total"] * p["g"] / S
    a = tr.CL_alpha
    U, H = 0.1, 12.5 * p["chord"]  # noqa: N806 - the rule's gust: 25 chords long
    gust = parse_gust(f"one-minus-cosine:H={H},V={tr.V},U_ds={U}")
    _, dn = _gust_response(m, tr, gust, round(2 * H / tr.V + 1.0, 3))
    mu = 2 * wl / (p["rho"] * p["chord"] * a * p["g"])
    kg = 0.88 * mu / (5.3 + mu)
    # 5 %: K_g is Pratt's fit to such computations, good to a few percent
    assert dn.max() == pytest.approx(kg * p["rho"] * tr.V * a * U / (2 * wl), rel=0.05)
    assert 2.0 < mu < 6.0  # a light UAV: far below an airliner's mu of 50-100


def test_lanchester_s_phugoid_where_its_assumptions_hold() -> None:
    # Lanchester holds the angle of attack constant: stability from the wing itself
    # (its centre behind the CG, a reflexed section trims it), a token tail so that
    # pitch damping is negligible, and no drag
    sets = STIFF | {"x_wing": -0.05, "Cm0_wing": 0.15, "S_tail": 0.002}
    sets |= {"CD0_wing": 0.0, "CD0_tail": 0.0, "CDA_body": 0.0, "e_oswald": 1e6}
    # and the GMS's mass in the airframe, at the CG (behind it, on the wing, its
    # weight would need more than the token tail to trim)
    sets |= {"m_skeleton": 1e-15, "m_flap": 1e-15, "m_stack": 1e-15, "m_airframe": 1.478}
    m = uav(load_parameters([], sets), gms=False, rigid=True, aero="quasi-steady").build()
    ph = modes(m)["phugoid"]
    # 3 %: what is left of pitch damping and the body-axis coupling (0.9 % measured)
    assert ph.omega_n == pytest.approx(math.sqrt(2) * 9.80665 / 8.0, rel=0.03)
    assert abs(ph.zeta) < 0.1


def test_the_baseline_uav_has_a_phugoid_and_a_short_period() -> None:
    md = modes(uav(n_feathers=2, n_strips=4).build())
    ph, sp = md["phugoid"], md["short period"]
    assert 0 < ph.zeta < 0.2 and ph.period > 2.0  # slow, lightly damped
    assert sp.omega_n > 5 * ph.omega_n and sp.zeta > 0.3  # fast, well damped
    assert any(n.startswith("wing bend1 symmetric") for n in md.names)
    assert any(n.startswith("wing bend1 antisymmetric") for n in md.names)
    assert any(n.startswith("feather") for n in md.names)
    # every eigenvalue is counted once: pairs once each, repeats by multiplicity
    n = sum(mm.multiplicity * (2 if mm.eigenvalue.imag else 1) for mm in md.modes)
    assert n == md.n_states
