"""The uav's airframe besides its wings: tail, fuselage, the wings' camber moment,
the surfaces' loads on the body, and the aircraft's outputs (see :mod:`._uav`)."""

from __future__ import annotations

from ..aero import StripLoads, StripMotion, add_strip_aero
from ..bondgraph import BondGraph
from ..models import balanced_sum
from ._body import Q, U, W

__all__ = [
    "SIDES",
    "WING_GUST",
    "add_loads",
    "add_tail",
    "add_body_loads",
    "add_outputs",
    "add_power_output",
]

SIDES = ("left", "right")
#: The gust normal to the wing (the input ``wing.gust`` is vertical).
WING_GUST = "cos(phi_glide)*wing.gust"


def add_loads(bg: BondGraph, s: str, loads: StripLoads, relief: str = "") -> tuple[str, str]:
    """MSe ``s_Z`` on the junction ``s`` (the force along its normal, down; ``relief``
    added) and ``s_X`` on the surge, of a surface's ``loads``; returns their efforts."""
    bg.add(f"{s}_Z", "MSe", expr=f"-{loads.fz}{relief}", description="normal force (down)")
    bg.connect(f"{s}_Z", s)
    bg.add(f"{s}_X", "MSe", expr=loads.fx, description="force along the body x axis")
    bg.connect(f"{s}_X", "body.u")
    return f"{s}_Z.e", f"{s}_X.e"


def add_tail(bg: BondGraph, *, pitch: bool, zs: list[str], xs: list[str]) -> None:
    """Quasi-steady tail with the wing's downwash, lagged by l_tail / V_flight."""
    bg.input("tail.gust")
    bg.input("delta_e")
    bg.parameter(
        "tail.x_gust",
        bg.parameters["x_cg"].value + bg.parameters["l_tail"].value,
        unit="m",
        source="derived",
        description="tail aerodynamic centre aft of the nose (x_cg + l_tail)",
    )
    gust = WING_GUST
    # downwash: eps = deps_dalpha * (wing angle l_tail/V ago), a first-order lag
    # (the classical delay, to first order in its time: the M_alpha-dot term)
    bg.add("tail.eps", "C", value=1.0, description="lagged wing angle of attack [rad]")
    bg.add("tail.eps_J", "0", description="downwash lag")
    bg.add(
        "tail.eps_S",
        "MSf",
        expr=f"V_flight/l_tail*((i_wing + atan2({W} + {gust}, {U})) - tail.eps.q)",
        description="rate of the downwash lag: (V/l_tail)(alpha_wing - lagged), the gust's "
        "angle at the wing included (its lift makes downwash too)",
    )
    bg.connect("tail.eps_S", "tail.eps_J")
    bg.connect("tail.eps_J", "tail.eps")
    bg.add("tail.s", "1", description="tail normal velocity (down)")
    bg.add("tail.v", "0", description="tail: heave and pitch-rate shares")
    bg.connect("tail.v", "tail.s")
    terms = [("body.w", "1")] + ([("body.q", "l_tail")] if pitch else [])
    for j, (junction, ratio) in enumerate(terms):
        bg.add(f"tail.T{j}", "TF", ratio=ratio, description="tail velocity share")
        bg.connect(junction, f"tail.T{j}")
        bg.connect(f"tail.T{j}", "tail.v")
    # quasi-steady, its setting and the downwash as its incidence, the full suction:
    # lift normal to the tail's relative wind, drag along it
    motion = StripMotion(
        u=U,
        w="tail.s.f",
        gust="tail.gust",
        incidence="(i_tail + delta_e - deps_dalpha*tail.eps.q)",
    )
    loads = add_strip_aero(
        bg,
        "tail.s",
        motion,
        area="S_tail",
        aero="quasi-steady",
        lift_slope="a_tail",
        cd="CD0_tail + {CL}**2/(pi*e_oswald*AR_tail)",
        suction="1",
    )
    z, x = add_loads(bg, "tail.s", loads)
    zs.append(z)
    xs.append(x)
    bg.output("delta_e_out", "delta_e")


def add_body_loads(bg: BondGraph, *, pitch: bool, zs: list[str], xs: list[str]) -> None:
    """Fuselage drag along the CG's relative wind, and the wing's camber moment."""
    V = f"sqrt({U}**2 + {W}**2)"  # noqa: N806
    bg.add("body.Dx", "MSe", expr=f"-0.5*rho*CDA_body*{V}*{U}", description="fuselage drag, x")
    bg.add("body.Dz", "MSe", expr=f"-0.5*rho*CDA_body*{V}*{W}", description="fuselage drag, z")
    bg.connect("body.Dx", "body.u")
    bg.connect("body.Dz", "body.w")
    xs.append("body.Dx.e")
    zs.append("body.Dz.e")
    if pitch:
        bg.add(
            "body.M0",
            "MSe",
            expr=f"0.5*rho*({U}**2 + {W}**2)*2*semi_span*chord*chord*Cm0_wing",
            description="pitching moment of both wings about their aerodynamic centre",
        )
        bg.connect("body.M0", "body.q")


def add_outputs(bg: BondGraph, zs: list[str], xs: list[str], lifts: list[str], theta: str) -> None:
    # zs and xs hold the aerodynamic forces only (the GMS's weight is not in them)
    Z, X = balanced_sum(zs), balanced_sum(xs)  # noqa: N806
    V = f"sqrt({U}**2 + {W}**2)"  # noqa: N806
    bg.output("nz", f"((-({Z}))*{U} + ({X})*{W})/({V}*m_total*g)")
    bg.output("q", Q)
    bg.output("theta", theta)
    bg.output("alpha", f"atan2({W}, {U})")
    bg.output("gamma", f"{theta} - atan2({W}, {U})")
    # aerodynamic lift and drag in wind axes (of the CG's relative wind)
    bg.output("L", f"((-({Z}))*{U} + ({X})*{W})/{V}")
    bg.output("D", f"(-({X})*{U} - ({Z})*{W})/{V}")
    bg.output("V", V)
    bg.output("u", U)
    bg.output("w", W)
    bg.output("h", "-body.z.q")
    bg.output("x", "body.x.q")
    bg.output("L_wing", balanced_sum(lifts))


def add_power_output(bg: BondGraph, n_strips: int, pitch: bool) -> None:
    """``P_aero``: the power of the aerodynamic forces on wings, tail and body."""
    terms = [
        f"{P}.s{k}_Z.e*{P}.s{k}.f + {P}.s{k}_X.e*{U}"
        for P in (f"wing_{side}" for side in SIDES)
        for k in range(1, n_strips + 1)
    ]
    terms += ["tail.s_Z.e*tail.s.f + tail.s_X.e*" + U, f"body.Dx.e*{U} + body.Dz.e*{W}"]
    if pitch:
        terms.append(f"body.M0.e*{Q}")
    bg.output("P_aero", balanced_sum(terms))
