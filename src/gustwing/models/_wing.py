"""The elastic wing of sec. 3.2 (Fig. 9): a pinned-free beam by the modal approach.

Bond graph (one rigid-body mode, ``n_modes`` elastic modes; the transformers
are the mode-shape values at the force point, so the point's velocity is the
sum of the modal velocities they carry)::

    1:rigid -> I:Jroot, C:Croot, R:Rroot;  1:rigid -> TF:TFrigid (lever) -> 0:sum
    1:mode1 -> I:M1, C:K1, R:D1;           1:mode1 -> TF:TF1 (phi_1)    -> 0:sum
    ...
    0:sum -> 1:point <- 0:A <- Sf:gust;    0:A -> R:Raero   (gust force)

A pinned-free beam has no static stiffness: the rigid mode would turn without
bound under a steady gust force. We hold the root with the flapping drive, a
torsional spring ``k_root`` and damper ``c_root`` on the rigid mode (the GMS
acts in gliding flight, when the drive holds the wing); this adds one state to
the paper's count, which the GMS skeleton gives back (it moves with the wing,
so its inertia is in derivative causality; see :func:`wing_gms`).
"""

from __future__ import annotations

from ..aero import AERO_MODELS, AERO_PARAMETERS, add_gust_load
from ..bondgraph import BondGraph
from ._beam import beam_modes
from ._params import ParameterSet, default_parameters

__all__ = ["wing", "WING_OUTPUTS"]

#: Outputs of the wing: name -> (unit, meaning).
WING_OUTPUTS = {
    "z": ("m", "vertical displacement of the force point"),
    "F": ("N", "gust force carried by the wing"),
    "theta_root": ("rad", "rotation of the rigid-body mode"),
}


def wing(
    n_modes: int = 2,
    params: ParameterSet | None = None,
    *,
    modal: str = "table2",
    bare_patch: bool = False,
    aero: str = "paper",
    stall: bool = False,
) -> BondGraph:
    """The elastic wing without GMS: ``2 + 2 n_modes`` states, input ``gust`` [m/s].

    Parameters
    ----------
    n_modes : int
        Number of elastic modes (the paper: 2).
    params : ParameterSet, optional
    modal : {"table2", "beam"}
        ``"table2"``: Table 2's modal mass, stiffness and transformer moduli
        (the same for every mode). ``"beam"``: computed from ``EI``, ``rhoA``,
        ``length`` and ``x_force`` (pinned-free modes, shapes scaled to 1 at the tip).
    aero : {"paper", "quasi-steady", "unsteady"}
        The gust load: the paper's source of flow through ``c_aero_wing``, or a
        physical lift (:func:`gustwing.aero.add_gust_load`: quasi-steady, or
        Küssner and Wagner lag states).
    stall : bool
        Cap a physical lift at stall (nonlinear).
    bare_patch : bool
        Leave out the GMS patch's share of the gust load (its feathers carry it;
        used by :func:`gustwing.models.wing_gms`).

    Returns
    -------
    BondGraph
        Outputs ``z`` [m], ``F`` [N], ``theta_root`` [rad]; port ``point`` (the
        1-junction of the force point's velocity), where the GMS attaches.
    """
    if not isinstance(n_modes, int) or n_modes < 0:
        raise ValueError(f"wing: n_modes must be a non-negative integer, found {n_modes!r}")
    ps = params or default_parameters()
    bg = BondGraph("wing")
    common = ["k_root", "c_root", "c_modal", "c_aero_wing"]
    if bare_patch:
        common += ["patch_span", "patch_chord", "wing_area"]
    if modal == "table2":
        ps.declare(bg, common + ["J_root", "r_rigid", "m_modal", "k_modal", "phi_modal"])
        masses = ["m_modal"] * n_modes
        stiff = ["k_modal"] * n_modes
        phis = ["phi_modal"] * n_modes
        jroot, lever = "J_root", "r_rigid"
    elif modal == "beam":
        ps.declare(bg, common + ["EI", "rhoA", "length", "x_force"])
        bm = beam_modes(n_modes, ps["EI"], ps["rhoA"], ps["length"], ps["x_force"])
        src = "computed from EI, rhoA, length, x_force (pinned-free modes)"
        bg.parameter(
            "J_beam",
            bm.J_root,
            unit="kg m^2",
            source="beam",
            description=f"rigid-mode inertia rhoA l^3/3, {src}",
        )
        bg.parameter("lever", bm.lever, unit="m", source="beam", description="x_force")
        masses, stiff, phis = [], [], []
        for n in range(n_modes):
            for key, val, unit in (
                ("m", bm.mass[n], "kg"),
                ("k", bm.stiffness[n], "N/m"),
                ("phi", bm.phi[n], "1"),
            ):
                bg.parameter(
                    f"{key}{n + 1}",
                    float(val),
                    unit=unit,
                    source="beam",
                    description=f"mode {n + 1} (b l = {bm.bl[n]:.6f}), {src}",
                )
            masses.append(f"m{n + 1}")
            stiff.append(f"k{n + 1}")
            phis.append(f"phi{n + 1}")
        jroot, lever = "J_beam", "lever"
    else:
        raise ValueError(f"wing: modal must be 'table2' or 'beam', found {modal!r}")

    bg.add("point", "1", description="vertical velocity of the force point")
    bg.add("sum", "0", description="force at the point; its velocity is the sum of the modes'")
    share = "(1 - patch_span*patch_chord/wing_area)" if bare_patch else "1"
    if aero == "paper":
        bg.add("gust", "Sf", input="gust", description="vertical gust velocity on the wing [m/s]")
        bg.add("A", "0", description="gust force on the wing")
        bg.add(
            "Raero",
            "R",
            value=f"c_aero_wing*{share}" if bare_patch else "c_aero_wing",
            description="gust-to-force factor of the wing"
            + (" outside the GMS patch" if bare_patch else ""),
        )
        bg.connect("gust", "A")
        bg.connect("A", "Raero")
        bg.connect("A", "point")
        force = "Raero.e"
    elif aero in AERO_MODELS:
        ps.declare(bg, [p for p in AERO_PARAMETERS if p not in bg.parameters])
        if "wing_area" not in bg.parameters:
            ps.declare(bg, ["wing_area"])
        force = (
            add_gust_load(
                bg, "point", model=aero, area=f"wing_area*{share}", cap=stall, name="Lift"
            )
            + ".e"
        )
    else:
        raise ValueError(f"wing: aero must be one of {', '.join(AERO_MODELS)}, found {aero!r}")
    bg.connect("sum", "point")
    bg.add("rigid", "1", description="rigid-body rotation rate about the pin")
    bg.add("Jroot", "I", value=jroot, description="rigid-mode inertia (Table 2: I13)")
    bg.add("Croot", "C", value="1/k_root", description="root restoring stiffness (flapping drive)")
    bg.add("Rroot", "R", value="c_root", description="root damping (flapping drive)")
    bg.add("TFrigid", "TF", ratio=lever, description="rigid-mode lever arm (Table 2: TF2)")
    for t, h in (
        ("rigid", "Jroot"),
        ("rigid", "Croot"),
        ("rigid", "Rroot"),
        ("rigid", "TFrigid"),
        ("TFrigid", "sum"),
    ):
        bg.connect(t, h)
    z = [f"{lever}*Croot.q"]
    for n in range(1, n_modes + 1):
        j = f"mode{n}"
        bg.add(j, "1", description=f"modal velocity of elastic mode {n}")
        bg.add(f"M{n}", "I", value=masses[n - 1], description=f"modal mass of mode {n}")
        bg.add(f"K{n}", "C", value=f"1/{stiff[n - 1]}", description=f"modal stiffness of mode {n}")
        bg.add(f"D{n}", "R", value="c_modal", description=f"modal damping of mode {n}")
        bg.add(
            f"TF{n}",
            "TF",
            ratio=phis[n - 1],
            description=f"mode-shape value of mode {n} at the force point",
        )
        for t, h in ((j, f"M{n}"), (j, f"K{n}"), (j, f"D{n}"), (j, f"TF{n}"), (f"TF{n}", "sum")):
            bg.connect(t, h)
        z.append(f"{phis[n - 1]}*K{n}.q")
    from ._gms import balanced_sum  # here: _gms imports this module

    bg.output("z", balanced_sum(z))  # a flat sum of many modes overflows the parser's stack
    bg.output("F", force)
    bg.output("theta_root", "Croot.q")
    bg.port("point", "point")
    return bg
