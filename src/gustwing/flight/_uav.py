"""The flying UAV: body, two elastic wings with their GMS, and a tail, as one bond graph.

Longitudinal (symmetric) flight of a SmartBird-class ornithopter gliding with
its wings held by the flapping drive::

                     Se:weight -> 1:zd -> C:z             earth frame (MTF of theta)
                                   ^
    MSe:X (strips, tail, body) -> 1:u -> I:Mu   MGY:gyro (m q)   1:q -> I:Jq, C:theta
                                   |________________|             |
                                                    v             |
    MSe:Z_tail -> 1:tail.s <- 0:tail.v <- TF 1, TF l_tail ------- 1:w -> I:Mw
                                                                  |
    per wing (left, right):                                       |
        TF -L_n/M_n (heave share) <-------------------------------+
          -> 0:relN -> 1:absN -> I:MN    1:etaN -> C:KN, R:DN      (hinge, bend1, bend2 ...)
        per strip k:  TF cos(phi), TF -x_wing cos(phi), TF -Y_n(y_k)  -> 0:sK_v -> 1:sK <- MSe:sK_Z
        the GMS:      1:s(patch) -> TF -1 -> 1:gms.skeleton -> I:I32 (derivative causality)
                      16 feathers (8 states each) on the skeleton

Each strip has its own velocity (flight speed, heave, pitch rate times its arm,
its modal deflection rate) and its lift: quasi-steady, or with Wagner lag
states for its own motion and Küssner lag states for the gust (2 + 3 states),
the lift slope of the finite wing (Helmbold), optionally capped at stall, with
profile and induced drag, resolved into body axes along the local relative
wind. The open feathers relieve their own strip (the bilinear relief of
:func:`gustwing.models.wing_gms`), and the patch's share of the gust load
reaches the wing through the feathers. The tail lifts quasi-steadily at its arm
behind the CG, with the wing's downwash lagged by the time the air takes to
reach it (one state). Gust inputs: ``wing.gust`` (every wing strip),
``tail.gust`` and each feather's ``.gust``, each with its distance from the
nose ``.x_gust`` [m], so that each meets a frozen gust ``x / V`` later.
"""

from __future__ import annotations

import math

import numpy as np

from ..aero import StripLoads, StripMotion, add_strip_aero
from ..bondgraph import BondGraph
from ..errors import ModelError
from ..models import (
    ParameterSet,
    balanced_sum,
    default_parameters,
    feather,
    feather_positions,
    flap_factor,
)
from ..models._feather import FEATHER_OUTPUTS
from ._body import Q, U, W, add_body, add_frame_coupling
from ._flapping import FLAP_PARAMETERS, FlapKinematics, add_flap_drive
from ._wings import add_wing_structure, wing_modes

__all__ = ["uav", "uav_counts", "UAV_OUTPUTS", "UAV_PARAMETERS"]

#: Parameters of the uav from the parameter table (besides the feathers').
UAV_PARAMETERS = (
    "m_airframe",
    "semi_span",
    "body_length",
    "m_wing",
    "EI_wing",
    "zeta_wing",
    "k_hinge",
    "c_hinge",
    "phi_glide",
    "Iyy_airframe",
    "x_cg",
    "x_wing",
    "i_wing",
    "Cm0_wing",
    "CD0_wing",
    "e_oswald",
    "S_tail",
    "AR_tail",
    "l_tail",
    "i_tail",
    "CD0_tail",
    "CDA_body",
    "g",
    "rho",
    "V_flight",
    "a_lift",
    "chord",
    "alpha_stall",
    "eta_suction",
    "theta_open",
    "m_skeleton",
    "m_flap",
    "m_stack",
    "patch_span",
    "patch_chord",
)

#: Outputs of the uav: name -> (unit, meaning). Feathers add theirs (prefixed).
UAV_OUTPUTS = {
    "nz": ("1", "load factor at the CG: aerodynamic force normal to the flight path / weight"),
    "q": ("rad/s", "pitch rate"),
    "theta": ("rad", "pitch angle"),
    "alpha": ("rad", "angle of attack of the CG, atan2(w, u)"),
    "gamma": ("rad", "flight-path angle theta - alpha (negative: descending)"),
    "V": ("m/s", "airspeed"),
    "u": ("m/s", "surge velocity"),
    "w": ("m/s", "heave velocity (down)"),
    "h": ("m", "altitude change (up)"),
    "x": ("m", "distance flown"),
    "M_root_left": ("N m", "root bending moment of the left wing: the drive's torque"),
    "M_root_right": ("N m", "root bending moment of the right wing"),
    "tip_left": ("m", "tip deflection of the left wing (up, relative to the body)"),
    "tip_right": ("m", "tip deflection of the right wing"),
    "L": ("N", "aerodynamic lift of the aircraft, normal to the CG's relative wind"),
    "D": ("N", "aerodynamic drag of the aircraft, along the CG's relative wind"),
    "L_wing": ("N", "lift of both wings"),
    "delta_e_out": ("rad", "tail deflection (the input, echoed)"),
    "P_aero": ("W", "power of the aerodynamic forces on wings, tail and body (feathers' excluded)"),
}

#: Outputs the flapping drive adds: name -> (unit, meaning).
FLAP_OUTPUTS = {
    "phi": ("rad", "flap angle of both wings (up), the drive's prescribed motion"),
    "twist_tip": ("rad", "active twist at the tip (nose up), linear along the span"),
    "flap_envelope": ("1", "envelope of the wing beat: 0 gliding, 1 flapping"),
    "tau_drive_left": ("N m", "torque of the left flapping drive (raising the wing positive)"),
    "tau_drive_right": ("N m", "torque of the right flapping drive"),
    "P_drive": ("W", "mechanical power of both flapping drives, tau dphi/dt"),
}

SIDES = ("left", "right")
#: The gust normal to the wing (the input ``wing.gust`` is vertical).
WING_GUST = "cos(phi_glide)*wing.gust"


def uav_counts(
    *,
    n_strips: int = 8,
    n_feathers: int = 16,
    n_modes: int = 2,
    aero: str = "unsteady",
    stall: bool = False,
    gms: bool = True,
    rigid: bool = False,
    dof: str = "full",
    flapping: bool = False,
) -> tuple[int, int, int]:
    """``(states, inputs, outputs)`` of :func:`uav` with these options, without
    building it (``gustwing models`` lists them; a test holds them to the build)."""
    del stall  # a cap changes no count
    body = {"full": 6, "plunge": 3}.get(dof, 2)
    modes = (0 if rigid else n_modes) + (0 if flapping else 1)
    wing = 2 * modes + n_strips * (5 if aero == "unsteady" else 0)
    wing += 2 if flapping else 0  # the GMS's inertia and its mount spring
    feathers = n_feathers if gms else 0
    states = body + 2 * wing + 1 + 2 * 8 * feathers + (3 if flapping else 0)
    inputs = 3 + (dof != "full") + 2 * 4 * feathers + (1 + gms if flapping else 0)
    outputs = (
        len(UAV_OUTPUTS)
        + 2 * len(FEATHER_OUTPUTS) * feathers
        + (len(FLAP_OUTPUTS) if flapping else 0)
    )
    return states, inputs, outputs


#: Parameters that must be > 0 (divisors, masses, lengths, slopes) and >= 0.
_POSITIVE = (
    "m_airframe",
    "semi_span",
    "body_length",
    "m_wing",
    "EI_wing",
    "k_hinge",
    "Iyy_airframe",
    "S_tail",
    "AR_tail",
    "l_tail",
    "e_oswald",
    "g",
    "V_flight",
    "a_lift",
    "chord",
    "alpha_stall",
    "theta_open",
    "m_skeleton",
    "m_flap",
    "m_stack",
    "patch_span",
    "patch_chord",
)
# rho = 0: the air off (the energy tests); the trim refuses it
_NON_NEGATIVE = (
    "rho",
    "zeta_wing",
    "c_hinge",
    "CD0_wing",
    "CD0_tail",
    "CDA_body",
    "patch_x0",
    "eta_suction",
)


#: The flapping drive's: > 0 and >= 0.
_FLAP_POSITIVE = ("flap_f", "flap_ramp", "tau_max", "f_mount")
_FLAP_NON_NEGATIVE = ("k_latch", "c_latch", "zeta_mount")


def _check(ps: ParameterSet, flapping: bool = False) -> None:
    """Every parameter the uav divides by or needs positive, named if it is not."""
    for names, ok, what in (
        (_POSITIVE + (_FLAP_POSITIVE if flapping else ()), lambda v: v > 0, "> 0"),
        (_NON_NEGATIVE + (_FLAP_NON_NEGATIVE if flapping else ()), lambda v: v >= 0, ">= 0"),
    ):
        for name in names:
            if not ok(ps[name]):
                unit = ps.get(name).unit
                raise ModelError(
                    f"uav: parameter '{name}' must be {what} {unit}, found {ps[name]:g}"
                )


def _derived(bg: BondGraph, ps: ParameterSet, n_strips: int, m_gms: float) -> None:
    """Derived parameters (each with its formula), from the table's values."""
    A = 2.0 * ps["semi_span"] / ps["chord"]  # noqa: N806 - aspect ratio of both wings
    a0 = ps["a_lift"]

    def helmbold(a0: float, ar: float) -> float:
        k = a0 / (math.pi * ar)
        return a0 / (math.sqrt(1.0 + k * k) + k)

    m_total = ps["m_airframe"] + 2.0 * m_gms
    a_wing = helmbold(a0, A)
    for name, value, unit, text in (
        ("AR_wing", A, "1", "aspect ratio (2 semi_span)^2 / (2 semi_span chord)"),
        ("a_wing", a_wing, "1/rad", "lift slope of the wing: Helmbold, a_lift and AR"),
        ("a_tail", helmbold(a0, ps["AR_tail"]), "1/rad", "lift slope of the tail: Helmbold"),
        ("k_induced", 1.0 / (math.pi * ps["e_oswald"] * A), "1", "1/(pi e AR)"),
        ("CL_max", a_wing * ps["alpha_stall"], "1", "stall cap a_wing alpha_stall"),
        (
            "deps_dalpha",
            2.0 * a_wing / (math.pi * A),
            "1",
            "downwash gradient at the tail, 2 a_wing / (pi AR) (elliptic wing)",
        ),
        ("S_strip", ps["chord"] * ps["semi_span"] / n_strips, "m^2", "area of one strip"),
        ("m_gms", m_gms, "kg", "mass of one wing's GMS: skeleton + feathers (Table 2)"),
        ("m_total", m_total, "kg", "whole aircraft: m_airframe + 2 m_gms"),
        ("rhoA_wing", ps["m_wing"] / ps["semi_span"], "kg/m", "m_wing / semi_span"),
        (
            "W_over_S",
            m_total * ps["g"] / (2 * ps["chord"] * ps["semi_span"]),
            "N/m^2",
            "wing loading",
        ),
    ):
        bg.parameter(name, value, unit=unit, source="derived", description=text)


def _strip_forces(
    bg: BondGraph,
    s: str,
    *,
    aero: str,
    stall: bool,
    relief: str,
    motion: dict[str, str] | None = None,
    gust: str = WING_GUST,
) -> tuple[str, str, str]:
    """MSe of one strip's normal force and its surge share; returns (Z, X, L) [N].

    ``motion``: the prescribed flapping's fields of :class:`~gustwing.aero.StripMotion`
    (its pitch and normal acceleration), besides the strip's own velocity."""
    m = StripMotion(
        u=U, w=f"{s}.f", gust=gust, incidence="i_wing", x_ref="chord/4", **(motion or {})
    )
    loads = add_strip_aero(
        bg,
        s,
        m,
        area="S_strip",
        aero=aero,
        stall=stall,
        lift_slope="a_wing",
        cd="CD0_wing + k_induced*{CL}**2",
        suction="eta_suction",
    )
    return (*_add_loads(bg, s, loads, relief), loads.lift)


def _add_loads(bg: BondGraph, s: str, loads: StripLoads, relief: str = "") -> tuple[str, str]:
    """MSe ``s_Z`` on the junction ``s`` (the force along its normal, down; ``relief``
    added) and ``s_X`` on the surge, of a surface's ``loads``; returns their efforts."""
    bg.add(f"{s}_Z", "MSe", expr=f"-{loads.fz}{relief}", description="normal force (down)")
    bg.connect(f"{s}_Z", s)
    bg.add(f"{s}_X", "MSe", expr=loads.fx, description="force along the body x axis")
    bg.connect(f"{s}_X", "body.u")
    return f"{s}_Z.e", f"{s}_X.e"


def _strip_at(y: float, dy: float, n_strips: int) -> int:
    """The strip (1-based) that holds span position ``y`` [m]."""
    return int(np.clip(y // dy, 0, n_strips - 1)) + 1


def _add_feathers(
    bg: BondGraph,
    P: str,  # noqa: N803
    ps: ParameterSet,
    n_feathers: int,
    n_strips: int,
    dy: float,
    k_patch: int,
    latch: bool = False,
) -> dict[int, list[str]]:
    """The GMS of one wing on its patch strip ``k_patch``; its feathers by strip.

    ``latch``: each feather gets a latch on its hinge, a stiff spring and damper
    switched in by the input ``gms.latch`` (1: held shut)."""
    g = f"{P}.gms"
    bg.add(f"{g}.skeleton", "1", description="velocity of the GMS skeleton (up)")
    bg.add(f"{g}.I32", "I", value="m_skeleton", description="skeletal structure (Table 2: I32)")
    bg.connect(f"{g}.skeleton", f"{g}.I32")
    _attach(bg, f"{P}.s{k_patch}", f"{g}.skeleton", f"{g}.T", mount=latch, mass="m_skeleton")
    by_strip: dict[int, list[str]] = {}
    proto = feather(ps, base="port", n_share=n_feathers, aero="quasi-steady", aero_frame="base")
    le = ps["x_cg"] - ps["x_wing"] - ps["chord"] / 4  # leading edge aft of the nose
    for i, (xs, yc, surf) in enumerate(feather_positions(n_feathers, ps), 1):
        f = f"{P}.feather{i}"
        bg.add_component(f, proto)
        bg.connect(f"{g}.skeleton", f"{f}.base")
        if latch:
            bg.add(
                f"{f}.latch_hold",
                "MSe",
                expr=f"-gms.latch*(k_latch*flap_arm*{f}.theta + c_latch*{f}.dF.f)",
                description=f"latch of feather {i}: holds it shut while gms.latch = 1",
            )
            bg.connect(f"{f}.latch_hold", f"{f}.dF")
        by_strip.setdefault(_strip_at(xs, dy, n_strips), []).append(f)
        side = "upper" if surf > 0 else "lower"
        for key, val, unit, text in (
            ("x_pos", xs, "m", f"span position of feather {i} ({side} surface)"),
            ("y_pos", yc, "m", f"chord position of feather {i} from the patch's leading edge"),
            ("x_gust", le + yc, "m", f"distance of feather {i} aft of the nose"),
        ):
            bg.parameter(f"{f}.{key}", float(val), unit=unit, source="assumed", description=text)
    return by_strip


def _attach(bg: BondGraph, strip: str, body: str, t: str, *, mount: bool, mass: str) -> None:
    """Join the GMS's 1-junction ``body`` to its strip: rigidly (its inertia then in
    derivative causality, tied to the strip), or on a stiff mount spring of
    ``f_mount`` [Hz] (when the strip's velocity is modulated by the flapping, which
    derivative causality cannot follow); ``t`` names the transformer."""
    bg.add(t, "TF", ratio="-gms_ratio", description="the GMS moves up with its strip")
    bg.connect(strip, t)
    if not mount:
        bg.connect(t, body)
        return
    base, force, rel = f"{body}_base", f"{body}_mountF", f"{body}_rel"
    bg.add(base, "1", description="the strip's velocity at the GMS's mount (up)")
    bg.add(force, "0", description="force of the GMS's mount")
    bg.add(rel, "1", description="mount deflection rate")
    bg.add(
        f"{body}_Kmount",
        "C",
        value=f"1/(({mass})*(2*pi*f_mount)**2)",
        description="mount spring: f_mount with the GMS's mass",
    )
    bg.add(
        f"{body}_Cmount",
        "R",
        value=f"2*zeta_mount*({mass})*2*pi*f_mount",
        description="mount damping, zeta_mount",
    )
    for a, b in ((t, base), (base, force), (force, body), (force, rel)):
        bg.connect(a, b)
    bg.connect(rel, f"{body}_Kmount")
    bg.connect(rel, f"{body}_Cmount")


def uav(
    params: ParameterSet | None = None,
    *,
    n_strips: int = 8,
    n_feathers: int = 16,
    n_modes: int = 2,
    aero: str = "unsteady",
    stall: bool = False,
    gms: bool = True,
    rigid: bool = False,
    dof: str = "full",
    flapping: bool = False,
) -> BondGraph:
    """The flying UAV (see the module for its bond graph).

    Parameters
    ----------
    params : ParameterSet, optional
        Default: the parameter table (``[uav]``, the feathers' Table 2 values).
    n_strips : int
        Spanwise strips per wing (>= 1; 8 or more resolve the bending modes).
    n_feathers : int
        Feathers per wing (the GMS of each wing).
    n_modes : int
        Elastic bending modes per wing (besides the hinge mode).
    aero : {"unsteady", "quasi-steady"}
        Strip lift: Wagner and Küssner lag states, or quasi-steady.
    stall : bool
        Cap each strip's lift coefficient at ``CL_max``.
    gms : bool
        ``False``: the feathers are latched shut (their mass stays on the wing,
        their dynamics and relief go).
    rigid : bool
        Wings without elastic modes (the drive's hinge compliance stays).
    dof : {"full", "plunge", "held"}
        ``"plunge"``: surge and pitch held (the classical gust-load case);
        ``"held"``: the body held in level flight at ``theta_hold`` (the
        cycle-averaged trim of flapping flight).
    flapping : bool
        The flapping drive (:mod:`gustwing.flight._flapping`): the wings' flap
        prescribed (no hinge mode), inputs ``flap.env_acc`` [1/s^2] (the beat's
        envelope acceleration) and ``gms.latch`` [1] (1: feathers held shut),
        outputs :data:`FLAP_OUTPUTS`; the GMS sits on a stiff mount.

    Returns
    -------
    BondGraph
        Inputs ``wing.gust``, ``tail.gust`` [m/s] (upward), ``delta_e`` [rad]
        (tail deflection, trailing edge down positive), ``theta_hold`` [rad]
        (the held pitch, plunge only), each feather's
        ``gust``, ``F_link``, ``i_cmd``, ``F_latch``; outputs :data:`UAV_OUTPUTS`
        and each feather's.
    """
    for name, v, lo in (("n_strips", n_strips, 1), ("n_feathers", n_feathers, 1)):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise ValueError(f"uav: {name} must be an integer >= {lo}, found {v!r}")
    if isinstance(n_modes, bool) or not isinstance(n_modes, int) or n_modes < 0:
        raise ValueError(f"uav: n_modes must be a non-negative integer, found {n_modes!r}")
    ps = params or default_parameters()
    _check(ps, flapping)
    if ps["eta_suction"] > 1:
        raise ModelError(
            f"uav: parameter 'eta_suction' must be at most 1 (the suction of attached "
            f"flow), found {ps['eta_suction']:g}"
        )
    bg = BondGraph("uav")
    ps.declare(bg, UAV_PARAMETERS)
    ps.declare(bg, ["patch_x0", "gms_ratio"])
    if flapping:
        ps.declare(bg, [*FLAP_PARAMETERS, "flap_arm"])
    m_gms = ps["m_skeleton"] + n_feathers * (ps["m_flap"] + ps["m_stack"])
    _derived(bg, ps, n_strips, m_gms)
    l = ps["semi_span"]  # noqa: E741
    modes = wing_modes(
        0 if rigid else n_modes,
        EI=ps["EI_wing"],
        rhoA=ps["m_wing"] / l,
        length=l,
        k_hinge=ps["k_hinge"],
        c_hinge=ps["c_hinge"],
        zeta=ps["zeta_wing"],
        hinge=not flapping,
    )
    heave_share = 2.0 * float(np.sum(modes.coupling**2 / modes.mass))
    bg.parameter(
        "m_heave",
        ps["m_airframe"] - heave_share,
        unit="kg",
        source="derived",
        description="heave junction's mass: the airframe less the wings' modal share "
        "sum L_n^2/M_n (the GMS, active or latched, adds its own through its strip)",
    )
    bg.parameter(
        "Iyy",
        ps["Iyy_airframe"],
        unit="kg m^2",
        source="derived",
        description="pitch inertia of the airframe (the GMS adds its own through the strips)",
    )
    # the GMS's weight acts on its strip (below), the rest at the CG
    weight = "m_total - 2*m_gms"
    # the GMS and the wings' bending carry their own rotating-frame terms (_frame_terms)
    theta = add_body(
        bg,
        mass="m_total",
        heave_mass="m_heave",
        inertia="Iyy",
        dof=dof,
        weight=weight,
        origin_mass=weight,
    )
    pitch = dof != "plunge"  # held: q = 0, but the moments reach the source that holds it
    dy = l / n_strips
    strips = (np.arange(n_strips) + 0.5) * dy
    bg.input("wing.gust")
    bg.parameter(
        "wing.x_gust",
        ps["x_cg"] - ps["x_wing"],
        unit="m",
        source="derived",
        description="wing quarter chord aft of the nose (x_cg - x_wing): where it meets a gust",
    )
    if gms:
        bg.parameter(
            "c_feather",
            flap_factor(ps, "quasi-steady", n_feathers),
            unit="N s/m",
            source="derived",
            description="gust-to-force factor of one flap, 0.5 rho V a S_patch / n",
        )
    kin = _add_flapping(bg, ps) if flapping else None
    if kin is not None and gms:
        bg.input("gms.latch")
    cos_phi = "cos(phi_glide)" if kin is None else f"cos({kin.phi})"
    lifts, zs, xs, roots = [], [], [], []
    for side in SIDES:
        P = f"wing_{side}"  # noqa: N806
        flap = None if kin is None else (kin.phi, kin.phi_dot)
        add_wing_structure(bg, P, modes, strips, pitch=pitch, flap=flap)
        by_strip: dict[int, list[str]] = {}
        k_patch = _strip_at(ps["patch_x0"] + ps["patch_span"] / 2, dy, n_strips)
        if gms:
            by_strip = _add_feathers(
                bg, P, ps, n_feathers, n_strips, dy, k_patch, latch=kin is not None
            )
        elif kin is None:
            bg.add(
                f"{P}.gms_mass", "I", value="m_gms", description="latched GMS, a mass on its strip"
            )
            bg.connect(f"{P}.s{k_patch}", f"{P}.gms_mass")
        else:
            bg.add(f"{P}.gms_latched", "1", description="velocity of the latched GMS (up)")
            bg.add(
                f"{P}.gms_mass", "I", value="m_gms", description="latched GMS, a mass on its mount"
            )
            bg.connect(f"{P}.gms_latched", f"{P}.gms_mass")
            _attach(
                bg, f"{P}.s{k_patch}", f"{P}.gms_latched", f"{P}.gms_T", mount=True, mass="m_gms"
            )
        # its weight, along the strip's normal (down) and the body's x axis
        bg.add(
            f"{P}.gms_weight",
            "MSe",
            expr=f"m_gms*g*cos({theta})*{cos_phi}",
            description="weight of the GMS on its strip, normal component",
        )
        bg.connect(f"{P}.gms_weight", f"{P}.s{k_patch}")
        if kin is not None:
            # the weight's component along the span, carried to the body by the spar
            # (rigid along its length): the strip carries only the normal one
            bg.add(
                f"{P}.gms_weight_span",
                "MSe",
                expr=f"m_gms*g*cos({theta})*sin({kin.phi})**2",
                description="weight of the GMS along the flapping wing's span, its vertical part",
            )
            bg.connect(f"{P}.gms_weight_span", "body.w")
        if pitch:
            bg.add(
                f"{P}.gms_weight_x",
                "MSe",
                expr=f"-m_gms*g*sin({theta})",
                description="weight of the GMS, along the body x axis",
            )
            bg.connect(f"{P}.gms_weight_x", "body.u")
        for k in range(1, n_strips + 1):
            relief = ""
            for f in by_strip.get(k, []):
                # the feather carries its share of the patch's gust load to the wing
                # itself (the strip keeps the lift of the wing's own motion), and an
                # open one lets its share through (the bilinear relief, clipped): both
                # come off the strip's lift
                relief += (
                    f" + c_feather*{f}.gust"
                    f" + c_feather*{f}.gust*min(max({f}.theta, 0), theta_open)/theta_open"
                )
            motion = None if kin is None else _strip_flap_motion(kin, float(strips[k - 1] / l))
            # the gust normal to the (flapping) wing; the feathers take theirs as normal to
            # the patch, as they do in the glide
            z, x, lift = _strip_forces(
                bg,
                f"{P}.s{k}",
                aero=aero,
                stall=stall,
                relief=relief,
                motion=motion,
                gust=f"{cos_phi}*wing.gust",
            )
            zs.append(f"{cos_phi}*{z}")
            xs.append(x)
            lifts.append(lift)
        feathers = [f for fs in by_strip.values() for f in fs]
        if dof == "full":
            _frame_terms(bg, P, modes, feathers, k_patch, cos_phi, gms=gms, mount=kin is not None)
        if feathers:  # the feathers' own gust force, carried up through the skeleton
            sum_f = balanced_sum([f"{f}.F_aero" for f in feathers])
            zs.append(f"-{cos_phi}*gms_ratio*{sum_f}")
        if kin is None:
            root = f"({P}.hinge.K*{P}.K_hinge.q + {P}.D_hinge.e)*semi_span"
        else:
            root = _add_wing_inertia(bg, P, kin, strips, held=dof == "held", theta=theta)
        bg.output(f"M_root_{side}", root)
        roots.append(root)
        bg.output(f"tip_{side}", balanced_sum([f"{P}.K_{n}.q" for n in modes.names]))
    _add_tail(bg, pitch=pitch, zs=zs, xs=xs)
    _add_body_loads(bg, pitch=pitch, zs=zs, xs=xs)
    _outputs(bg, zs, xs, lifts, theta)
    _power_output(bg, n_strips, pitch)
    if dof == "held":  # what holds the body: zero on average in a trimmed flight
        for j, what in (("u", "X"), ("w", "Z"), ("q", "M")):
            bg.output(f"{what}_hold", f"-body.V{j}.e")
    if kin is not None:
        _flap_outputs(bg, kin, roots)
    return bg


def _frame_terms(  # noqa: N803
    bg: BondGraph,
    P: str,
    modes,
    feathers: list[str],
    k_patch: int,
    cos_phi: str,
    *,
    gms: bool,
    mount: bool,
) -> None:
    """Rotating-frame couplings of one wing's masses off the origin (see
    :mod:`gustwing.flight._body`): each bending mode's (momentum ``-L_n cos(phi)``
    on its tip rate, ``L_n = -c_n M_n``) and every mass of the GMS on its own junction
    (up along the normal: ``-m cos(phi)``; the latched GMS without a mount moves with
    its strip, down: ``m cos(phi)``)."""
    for name in modes.names:
        share = f"{P}.{name}.c*{P}.{name}.M*{cos_phi}"
        add_frame_coupling(bg, f"{P}.frame_{name}", f"{P}.eta_{name}", share)
    if not gms:
        if mount:
            add_frame_coupling(bg, f"{P}.gms_frame", f"{P}.gms_latched", f"-m_gms*{cos_phi}")
        else:
            add_frame_coupling(bg, f"{P}.gms_frame", f"{P}.s{k_patch}", f"m_gms*{cos_phi}")
        return
    add_frame_coupling(bg, f"{P}.gms.frame", f"{P}.gms.skeleton", f"-m_skeleton*{cos_phi}")
    for f in feathers:
        add_frame_coupling(bg, f"{f}.frame_flap", f"{f}.F", f"-m_flap*{cos_phi}")
        add_frame_coupling(bg, f"{f}.frame_stack", f"{f}.S", f"-m_stack*{cos_phi}")


def _add_flapping(bg: BondGraph, ps: ParameterSet) -> FlapKinematics:
    """The drive's states, and the wing's rigid inertia about its hinge."""
    m, l = ps["m_wing"], ps["semi_span"]  # noqa: E741
    for name, value, unit, text in (
        ("S1_wing", m * l / 2, "kg m", "first mass moment of one wing about its hinge, m l/2"),
        ("I_wing", m * l * l / 3, "kg m^2", "inertia of one wing about its hinge, m l^2/3"),
    ):
        bg.parameter(name, value, unit=unit, source="derived", description=text)
    return add_flap_drive(bg)


def _strip_flap_motion(kin: FlapKinematics, r: float) -> dict[str, str]:
    """The drive's share of a strip's motion at span fraction ``r = y/l``."""
    y = f"{r!r}*semi_span"
    return {
        "pitch": f"{r!r}*{kin.twist}",
        "pitch_rate": f"{r!r}*{kin.twist_dot}",
        "pitch_accel": f"{r!r}*{kin.twist_ddot}",
        # the mid-chord's acceleration, down: the flap's -y phi'' and the twist's c/4 theta''
        "accel": f"(-{y}*{kin.phi_ddot} + chord/4*{r!r}*{kin.twist_ddot})",
    }


def _add_wing_inertia(  # noqa: N803
    bg: BondGraph, P: str, kin: FlapKinematics, strips, *, held: bool, theta: str
) -> str:
    """The prescribed wing's inertial force on the body; returns the drive's torque.

    From Lagrange's equations with the flap prescribed: the body's heave sees
    ``S_1 d/dt(cos(phi) phi')``; the drive needs ``I_w phi'' - S_1 cos(phi) dw/dt``
    for the wing's rigid inertia, plus the strips' forces times their arms (the
    efforts of their flap sources)."""
    a_p = f"(cos({kin.phi})*{kin.phi_ddot} - sin({kin.phi})*({kin.phi_dot})**2)"
    bg.add(
        f"{P}.flap_inertia",
        "MSe",
        expr=f"S1_wing*{a_p}",
        description="the flapping wing's inertial force on the body's heave (down)",
    )
    bg.connect(f"{P}.flap_inertia", "body.w")
    if not held:
        # the rotating frame's -q p_z of the flapping wing's momentum (p_z = -S_1
        # cos(phi) phi', down) on the surge; its q u share is in the drive's torque
        bg.add(
            f"{P}.flap_frame",
            "MSe",
            expr=f"{Q}*S1_wing*cos({kin.phi})*{kin.phi_dot}",
            description="rotating-frame force of the flapping wing's momentum on the surge",
        )
        bg.connect(f"{P}.flap_frame", "body.u")
    arms = balanced_sum([f"{float(y)!r}*{P}.s{k}_flap.e" for k, y in enumerate(strips, 1)])
    # the body's absolute heave acceleration at the hinge, dw/dt - q u (held: 0): the
    # dw/dt the flap's inertial force acts on and the q u of the surge's flap_frame, so
    # that the drive's power and the graph's energy balance (the q' and q^2 terms of a
    # hinge on the CG's axis vanish); and the wing's own weight about the hinge, which
    # the model applies at the CG: a moment the root carries, whose power averages to
    # zero over a cycle
    body = "" if held else f" - S1_wing*cos({kin.phi})*(body.Mw.e/m_heave - {Q}*{U})"
    weight = f" + S1_wing*g*cos({theta})*cos({kin.phi})"
    return f"(I_wing*{kin.phi_ddot}{body}{weight} - ({arms}))"


def _power_output(bg: BondGraph, n_strips: int, pitch: bool) -> None:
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


def _flap_outputs(bg: BondGraph, kin: FlapKinematics, roots: list[str]) -> None:
    bg.output("phi", kin.phi)
    bg.output("twist_tip", kin.twist)
    bg.output("flap_envelope", "flap.A.q")
    for side, root in zip(SIDES, roots, strict=True):
        bg.output(f"tau_drive_{side}", root)
    bg.output("P_drive", f"({roots[0]} + {roots[1]})*{kin.phi_dot}")


def _add_tail(bg: BondGraph, *, pitch: bool, zs: list[str], xs: list[str]) -> None:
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
    z, x = _add_loads(bg, "tail.s", loads)
    zs.append(z)
    xs.append(x)
    bg.output("delta_e_out", "delta_e")


def _add_body_loads(bg: BondGraph, *, pitch: bool, zs: list[str], xs: list[str]) -> None:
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


def _outputs(bg: BondGraph, zs: list[str], xs: list[str], lifts: list[str], theta: str) -> None:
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
