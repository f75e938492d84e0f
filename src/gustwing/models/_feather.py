"""The electromechanical (EM) feather of sec. 2 and 3.1, as a bond graph.

Bond graph (absolute velocities on 1-junctions; a relative motion between two
of them is the 0-junction between them, its elements on a 1-junction below)::

    Sf:gust -> 0:A -> R:Raero               aerodynamic force c (w_gust - v_flap)
               0:A -> 1:F -> I:Iflap         flap
    1:F -> 0:FB -> 1:B (base)               flap hinge on the base
           0:FB -> 1:dF -> R:Rflap, TF:TFlink (0.2) -> 1:dL
    1:B, 1:dL -> 0:L0 -> 1:L                linkage end: v_L = v_B + 0.2 (v_F - v_B)
    Se:Flink -> 1:L                         controllable force on the linkage (MSe)
    1:L -> 0:LS -> 1:S -> I:Istack          spring C between linkage and PZT stack mass
           0:LS -> 1:dLS -> C:Cspring, R:Rspring
    1:S -> 0:SB -> 1:B                      PZT stack between its mass and the base
           0:SB -> 1:dSB -> C:Cpzt, TF:TFpzt (0.478) -> 0:P
    0:P -> C:Cp (1.5e-7 F), 1:ser -> R:Rser (5 ohm), 0:In -> R:Rin (amplifier input)
    MSf:buf (In.e/R_f) -> 0:Fc -> C:Cf, R:Rf          controller input filter
    MSe:amp (K_amp (K_ctl Fc.e + i_cmd - i)) -> 1:coil -> I:Lvc (0.89 H), R:Rcoil, GY:GYvc
    1:SH (shaft) -> 0:SL -> 1:L;  0:SL -> 1:dSL -> C:Cvc (0.589 kN/m)
    1:SH -> 0:SHB -> 1:B;  0:SHB -> 1:dSHB -> R:Rshaft;  GY:GYvc -> 1:dSHB

Eight storage elements: Iflap, Cspring, Istack, Cpzt, Cp, Cvc, Lvc, Cf. The
compliances form a tree (base-stack, stack-linkage, linkage-shaft), so no
combination of displacements is conserved and every pole can be stable,
unlike the printed equations (see :func:`feather_printed`).
"""

from __future__ import annotations

from ..bondgraph import BondGraph
from ._params import ParameterSet, default_parameters

__all__ = ["feather", "feather_printed", "FEATHER_PARAMETERS"]

FEATHER_PARAMETERS = (
    "m_flap",
    "k_spring",
    "r_link",
    "m_stack",
    "k_pzt",
    "n_pzt",
    "C_pzt",
    "R_pzt",
    "L_vc",
    "k_vc",
    "c_aero_wing",
    "patch_span",
    "patch_chord",
    "wing_area",
    "c_flap",
    "c_spring",
    "flap_arm",
    "R_in",
    "R_f",
    "C_f",
    "K_ctl",
    "K_amp",
    "R_coil",
    "Bl",
    "c_shaft",
)

_BONDS = [
    ("gust", "A"),
    ("A", "Raero"),
    ("A", "F"),
    ("F", "Iflap"),
    ("F", "FB"),
    ("FB", "B"),
    ("FB", "dF"),
    ("dF", "Rflap"),
    ("dF", "TFlink"),
    ("TFlink", "dL"),
    ("dL", "L0"),
    ("B", "L0"),
    ("L0", "L"),
    ("Flink", "L"),
    ("latch", "dF"),
    ("L", "LS"),
    ("LS", "S"),
    ("LS", "dLS"),
    ("dLS", "Cspring"),
    ("dLS", "Rspring"),
    ("S", "Istack"),
    ("S", "SB"),
    ("SB", "B"),
    ("SB", "dSB"),
    ("dSB", "Cpzt"),
    ("dSB", "TFpzt"),
    ("TFpzt", "P"),
    ("P", "Cp"),
    ("P", "ser"),
    ("ser", "Rser"),
    ("ser", "In"),
    ("In", "Rin"),
    ("buf", "Fc"),
    ("Fc", "Cf"),
    ("Fc", "Rf"),
    ("amp", "coil"),
    ("coil", "Lvc"),
    ("coil", "Rcoil"),
    ("coil", "GYvc"),
    ("SH", "SL"),
    ("SL", "L"),
    ("SL", "dSL"),
    ("dSL", "Cvc"),
    ("SH", "SHB"),
    ("SHB", "B"),
    ("SHB", "dSHB"),
    ("dSHB", "Rshaft"),
    ("GYvc", "dSHB"),
]

_ELEMENTS = [
    # name, kind, keyword arguments, meaning
    ("gust", "Sf", {"input": "gust"}, "gust velocity on the flap [m/s] (Sf)"),
    ("A", "0", {}, "aerodynamic force on the flap (common effort)"),
    (
        "Raero",
        "R",
        {"value": "c_aero_wing*patch_span*patch_chord/wing_area*feather_share"},
        "gust-to-force factor of the flap: its share of the wing's (the patch's area share / n)",
    ),
    ("F", "1", {}, "flap velocity (absolute)"),
    ("Iflap", "I", {"value": "m_flap"}, "flap mass (Table 2: I, 0.018 kg)"),
    ("FB", "0", {}, "hinge force between flap and base"),
    ("dF", "1", {}, "flap velocity relative to the base"),
    ("Rflap", "R", {"value": "c_flap"}, "hinge damping"),
    ("TFlink", "TF", {"ratio": "r_link"}, "mechanical linkage (Table 2: TF 0.2)"),
    ("dL", "1", {}, "linkage velocity relative to the base"),
    ("L0", "0", {}, "linkage force"),
    ("L", "1", {}, "linkage end velocity (absolute)"),
    ("Flink", "Se", {"input": "F_link"}, "controllable force on the linkage [N] (MSe)"),
    (
        "latch",
        "Se",
        {"input": "F_latch"},
        "holding force of the closed feather on its hinge [N]: -c*min(gust, w_activation)",
    ),
    ("LS", "0", {}, "spring force between linkage and stack"),
    ("dLS", "1", {}, "spring deflection rate"),
    ("Cspring", "C", {"value": "1/k_spring"}, "spring (Table 2: C, 0.03 kN/m)"),
    ("Rspring", "R", {"value": "c_spring"}, "spring damping"),
    ("S", "1", {}, "PZT stack mass velocity (absolute)"),
    ("Istack", "I", {"value": "m_stack"}, "PZT stack mass (Table 2: I1, 0.008 kg)"),
    ("SB", "0", {}, "force of the PZT stack on the base"),
    ("dSB", "1", {}, "PZT stack compression rate"),
    ("Cpzt", "C", {"value": "1/k_pzt"}, "PZT spring (Table 2: C1, 0.024 kN/m)"),
    ("TFpzt", "TF", {"ratio": "n_pzt"}, "electromechanical coupling (Table 2: TF1, 0.478 N/V)"),
    ("P", "0", {}, "PZT voltage"),
    ("Cp", "C", {"value": "C_pzt"}, "PZT capacitance (Table 2: C2, 1.5e-7 F)"),
    ("ser", "1", {}, "current from the PZT to the amplifier"),
    ("Rser", "R", {"value": "R_pzt"}, "resistance between PZT and amplifier (Table 2: R, 5 ohm)"),
    ("In", "0", {}, "amplifier input voltage"),
    ("Rin", "R", {"value": "R_in"}, "amplifier input resistance"),
    ("buf", "MSf", {"expr": "In.e/R_f"}, "controller input buffer (current In.e/R_f)"),
    ("Fc", "0", {}, "filtered PZT voltage, the controller's measurement"),
    ("Cf", "C", {"value": "C_f"}, "controller filter capacitor"),
    ("Rf", "R", {"value": "R_f"}, "controller filter resistor"),
    (
        "amp",
        "MSe",
        {"expr": "K_amp*(K_ctl*Fc.e + i_cmd - coil.f)"},
        "current-mode amplifier: voice-coil current follows K_ctl*Fc.e + i_cmd (MSf of the paper)",
    ),
    ("coil", "1", {}, "voice-coil current"),
    ("Lvc", "I", {"value": "L_vc"}, "voice-coil inductance (Table 2: IC, 0.89 H)"),
    ("Rcoil", "R", {"value": "R_coil"}, "voice-coil winding resistance"),
    ("GYvc", "GY", {"ratio": "Bl"}, "voice-coil motor: force = Bl i, back-emf = Bl v"),
    ("SH", "1", {}, "voice-coil shaft velocity (absolute; shaft mass neglected)"),
    ("SL", "0", {}, "force of the shaft on the linkage"),
    ("dSL", "1", {}, "shaft-linkage coupling deflection rate"),
    ("Cvc", "C", {"value": "1/k_vc"}, "voice-coil stiffness (Table 2: 0.589 kN/m)"),
    ("SHB", "0", {}, "force of the shaft on its housing"),
    ("dSHB", "1", {}, "shaft velocity relative to the housing (base)"),
    ("Rshaft", "R", {"value": "c_shaft"}, "shaft damping in the housing"),
]

#: Outputs of a feather: name -> (expression, unit, meaning).
FEATHER_OUTPUTS = {
    "F_flap": (
        "Cvc.e",
        "N",
        "force of the voice coil on the flap mechanism (through its coupling)",
    ),
    "v_flap": ("dF.f", "m/s", "flap speed relative to the skeleton"),
    "theta": ("(Cspring.q + Cpzt.q)/(r_link*flap_arm)", "rad", "flap deflection angle"),
    "V_pzt": ("P.e", "V", "PZT voltage"),
    "F_aero": ("Raero.e", "N", "aerodynamic force of the gust on the flap"),
    "i_coil": ("coil.f", "A", "voice-coil current"),
    "V_ctl": ("Fc.e", "V", "filtered PZT voltage: what the local controller reads"),
}


def feather(
    params: ParameterSet | None = None,
    *,
    base: str = "fixed",
    n_share: int = 16,
    aero: str = "paper",
    aero_frame: str = "absolute",
) -> BondGraph:
    """The EM feather: 8 states, inputs ``gust``, ``F_link``, ``i_cmd``.

    Parameters
    ----------
    params : ParameterSet, optional
        Default: Table 2 and the assumed values (:func:`default_parameters`).
    base : {"fixed", "port"}
        ``"fixed"``: the base (skeleton) is held still (a zero flow source).
        ``"port"``: the base 1-junction ``B`` is left as port ``base`` for a
        skeleton to drive (used by :func:`gustwing.models.gms`).
    aero : {"paper", "quasi-steady", "unsteady"}
        ``"paper"``: the flap's share of the wing's ``c_aero_wing``; otherwise the
        flap's share of the quasi-steady lift ``0.5 rho V a S`` (the flap's own
        lag is neglected: its chord is a third of the wing's).
    aero_frame : {"absolute", "base"}
        What the flap's gust load ``c (w - v)`` takes as ``v``: its absolute
        velocity (a wing held at its root: the paper's), or its velocity relative
        to its base (a wing in flight, whose own motion is already in the lift of
        the wing the base sits on; the source of flow becomes an MSf ``gust + B.f``).
    n_share : int
        Number of feathers sharing the patch's part of the wing's gust load: a
        flap's gust-to-force factor is ``c_aero_wing * (patch area / wing area) /
        n_share``, so the GMS carries exactly the patch's share of the wing's load.

    Returns
    -------
    BondGraph
        Inputs ``gust`` [m/s], ``F_link`` [N], ``i_cmd`` [A] and ``F_latch`` [N]
        (the activation threshold: while the gust is below ``w_activation`` the
        feather is held closed; a gust ``w`` above it is met by a holding force
        ``-c * w_activation`` between flap and base (c: the flap's gust-to-force
        factor, ``Raero``), so the flap opens under
        ``c (w - w_activation)`` while the wing still carries ``c w``).
        Outputs ``F_flap`` [N], ``v_flap`` [m/s], ``theta`` [rad], ``V_pzt`` [V],
        ``F_aero`` [N], ``i_coil`` [A], ``V_ctl`` [V] (the filtered voltage the
        local controller reads).
    """
    ps = params or default_parameters()
    ps.require(FEATHER_PARAMETERS, "feather")
    bg = BondGraph("feather")
    ps.declare(bg, FEATHER_PARAMETERS)
    if aero != "paper":  # a physical load: the flap's share of the quasi-steady lift
        ps.declare(bg, ["rho", "V_flight", "a_lift"])
    bg.parameter(
        "feather_share",
        1.0 / n_share,
        unit="1",
        source="derived",
        description=f"share of the patch's gust load carried by one of {n_share} feathers",
    )
    bg.input("i_cmd")
    if aero_frame not in ("absolute", "base"):
        raise ValueError(f"feather: aero_frame must be 'absolute' or 'base', found {aero_frame!r}")
    for name, kind, kw, meaning in _ELEMENTS:
        if name == "gust" and aero_frame == "base":
            bg.input("gust")
            kind, kw = "MSf", {"expr": "gust + B.f"}
            meaning = "gust velocity on the flap, seen from its moving base [m/s] (MSf)"
        if name == "Raero" and aero != "paper":
            kw = {"value": "0.5*rho*V_flight*a_lift*patch_span*patch_chord*feather_share"}
            meaning = "quasi-steady lift factor of the flap, 0.5 rho V a S_flap"
        bg.add(name, kind, description=meaning, **kw)
    bg.add("B", "1", description="base (skeleton) velocity")
    for t, h in _BONDS:
        bg.connect(t, h)
    if base == "fixed":
        bg.add("ground", "Sf", value=0.0, description="base held still")
        bg.connect("ground", "B")
    elif base == "port":
        bg.port("base", "B")
    else:
        raise ValueError(f"feather: base must be 'fixed' or 'port', found {base!r}")
    for name, (expr, _, _) in FEATHER_OUTPUTS.items():
        bg.output(name, expr)
    return bg


def feather_printed(params: ParameterSet | None = None, *, ic: float = 589.0) -> BondGraph:
    """The printed state equations (1)-(8) of the paper, realised as a bond graph.

    Each state is a storage element of unit value driven by a modulated source
    whose expression is the printed right-hand side, so the state space is
    exactly Eqs. (1)-(8) (with C, C1 taken as compliances, 1/stiffness, and
    ``m`` = TF1, ``l`` = TF). ``ic`` is the coefficient the paper never defines.

    Its state matrix has rank 6 whatever ``ic`` is (dq1/dt = dq2/dt and
    dq5/dt = (dq1/dt)/l), so two poles are exactly zero; see docs/models.md.
    """
    ps = params or default_parameters()
    bg = BondGraph("feather-printed")
    vals = {
        "I": ("m_flap", "kg"),
        "I1": ("m_stack", "kg"),
        "l": ("r_link", "1"),
        "m": ("n_pzt", "N/V"),
        "C2": ("C_pzt", "F"),
        "R": ("R_pzt", "ohm"),
    }
    for sym, (name, unit) in vals.items():
        p = ps.get(name)
        bg.parameter(sym, p.value, unit=unit, source=p.source, description=p.description)
    bg.parameter(
        "C",
        1.0 / ps["k_spring"],
        unit="m/N",
        source="table2",
        description="compliance of the spring, 1/(0.03 kN/m)",
    )
    bg.parameter(
        "C1",
        1.0 / ps["k_pzt"],
        unit="m/N",
        source="table2",
        description="compliance of the PZT spring, 1/(0.024 kN/m)",
    )
    bg.parameter(
        "ic",
        float(ic),
        unit="?",
        source="assumed",
        description="coefficient used but never defined by the paper",
    )
    rhs = {
        "p1": ("I", "ic*p3.p + ic*q3.q"),
        "q1": ("C", "p2.p/I1"),
        "p2": ("I", "ic/l*p3.p + ic/l*q3.q - q1.q/C - q2.q/C1 - m/C2*q4.q"),
        "q2": ("C", "p2.p/I1"),
        "p3": ("I", "q5.q"),
        "q3": ("C", "Sf - p2.p/(l*I1) - p1.p/I"),
        "q4": ("C", "m/I1*p2.p - R/C2*q4.q"),
        "q5": ("C", "p2.p/(l*I1)"),
    }
    bg.input("Sf")
    for state, (kind, expr) in rhs.items():
        j = f"J_{state}"
        src = f"S_{state}"
        bg.add(state, kind, value=1.0, description=f"state {state} of Eqs. (1)-(8)")
        if kind == "I":  # dp/dt = effort of a 1-junction driven by an MSe
            bg.add(j, "1")
            bg.add(src, "MSe", expr=expr)
        else:  # dq/dt = flow of a 0-junction driven by an MSf
            bg.add(j, "0")
            bg.add(src, "MSf", expr=expr)
        bg.connect(src, j)
        bg.connect(j, state)
    bg.output("p1", "p1.p")
    return bg
