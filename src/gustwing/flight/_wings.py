"""The UAV's elastic wings: a hinged pinned-free beam on the moving body.

Each wing is the pinned-free Euler-Bernoulli beam of the paper's wing
(:func:`gustwing.models.beam_modes`), hinged on the body's centreline by the
flapping drive. Its generalised coordinates are the hinge rotation (rigid mode,
shape ``y/l``) and ``n_modes`` elastic modes, all scaled to a unit tip
deflection (upward). With the body's heave ``w`` (down), a point at span ``y``
moves up at ``sum_n Y_n(y) deta_n/dt - w``, so the kinetic energy is

    T = 1/2 m_w w^2 - w sum_n L_n deta_n/dt + 1/2 sum_n M_n (deta_n/dt)^2,

``M_n = rhoA int Y_n^2 dy``, ``L_n = rhoA int Y_n dy`` (the modes are orthogonal
in mass). Completing the square gives one momentum per mode, on the modal
velocity ``v_n = deta_n/dt - (L_n/M_n) w``, and leaves ``m_w - sum L_n^2/M_n``
on the body's heave: exact, and every inertia in integral causality::

    1:body.w -> TF:Wx.cN (-L_n/M_n) -> 0:Wx.relN <- 1:Wx.etaN -> C:Wx.KN, R:Wx.DN
                                       0:Wx.relN -> 1:Wx.absN -> I:Wx.MN

The hinge mode's stiffness is the drive's, ``k_hinge / l^2`` (tip coordinate);
the root bending moment is the drive's torque. The wing's elastic axis passes
through the CG (so the modes do not couple to pitch, an assumption) and gravity
acts on the whole aircraft at its CG (the wing's sag under its own weight, 3 %
of the load it carries, is left out).

Each strip ``k`` (span centre ``y_k``) is a 1-junction ``Wx.sK`` whose flow is
the velocity of its quarter-chord point normal to the wing, down:
``cos(phi_glide) (w - x_wing q) - sum_n Y_n(y_k) deta_n/dt``, summed through
transformers on the 0-junction ``Wx.sK_v``; its aerodynamic force (along the
same normal, down) is an MSe on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bondgraph import BondGraph
from ._body import add_frame_coupling

__all__ = ["WingModes", "wing_modes", "add_wing_structure", "add_frame_terms"]


@dataclass(frozen=True)
class WingModes:
    """Modal data of one hinged wing (tip-normalised shapes).

    Attributes
    ----------
    names : tuple of str
        ``"hinge"`` (unless the drive is rigid), then ``"bend1"``, ``"bend2"``, ...
    mass, stiffness, damping, coupling : ndarray
        ``M_n`` [kg], ``K_n`` [N/m], ``D_n`` [N s/m], ``L_n`` [kg].
    bl : ndarray
        Roots ``b_n l`` of the elastic modes (the hinge mode has none).
    length : float
        Hinge to tip [m].
    hinge : bool
        Whether the first mode is the hinge's (False: the drive prescribes the
        flap, and the wing keeps its elastic modes only).
    """

    names: tuple[str, ...]
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    coupling: np.ndarray
    bl: np.ndarray
    length: float
    hinge: bool = True

    def shape(self, n: int, y) -> np.ndarray:
        """Mode shape ``Y_n(y)`` (1 at the tip) of the ``n``-th mode of :attr:`names`."""
        from ..models import mode_shape

        y = np.asarray(y, dtype=float)
        if self.hinge and n == 0:
            return y / self.length
        bl = self.bl[n - 1 if self.hinge else n]
        return mode_shape(bl, self.length, y) / float(mode_shape(bl, self.length, self.length))


def wing_modes(
    n_modes: int,
    *,
    EI: float,  # noqa: N803
    rhoA: float,  # noqa: N803
    length: float,
    k_hinge: float,
    c_hinge: float,
    zeta: float,
    hinge: bool = True,
) -> WingModes:
    """Hinge mode and ``n_modes`` pinned-free bending modes of a uniform wing
    (``hinge=False``: the elastic modes only, the drive prescribing the flap)."""
    from scipy.integrate import quad

    from ..models import beam_modes

    bm = beam_modes(n_modes, EI, rhoA, length, length)
    wm = WingModes(("hinge",), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), bm.bl, length)
    mass = [rhoA * length / 3.0]
    stiff = [k_hinge / length**2]
    damp = [c_hinge / length**2]
    coup = [rhoA * length / 2.0]
    for n in range(1, n_modes + 1):
        mass.append(float(bm.mass[n - 1]))
        stiff.append(float(bm.stiffness[n - 1]))
        damp.append(2.0 * zeta * float(bm.omega[n - 1]) * float(bm.mass[n - 1]))
        coup.append(rhoA * quad(lambda y, n=n: float(wm.shape(n, y)), 0.0, length, epsabs=1e-13)[0])
    first = 0 if hinge else 1
    return WingModes(
        ("hinge", *(f"bend{n}" for n in range(1, n_modes + 1)))[first:],
        np.array(mass)[first:],
        np.array(stiff)[first:],
        np.array(damp)[first:],
        np.array(coup)[first:],
        bm.bl,
        length,
        hinge,
    )


def add_wing_structure(
    bg: BondGraph,
    prefix: str,
    modes: WingModes,
    strips: np.ndarray,
    *,
    pitch: bool,
    flap: tuple[str, str] | None = None,
) -> None:
    """Add one wing's modal coordinates and strip junctions (see the module).

    Parameters
    ----------
    prefix : str
        ``"wing_left"`` or ``"wing_right"``.
    strips : ndarray
        Span centres ``y_k`` of the strips [m].
    pitch : bool
        Whether the body pitches (the strip's pitch-rate term).
    flap : (str, str), optional
        Expressions of the prescribed flap angle and its rate: the heave and
        pitch shares become modulated by ``cos(phi)`` and a flow source adds the
        flap's ``-y_k dphi/dt`` (see :mod:`gustwing.flight._flapping`).
    """
    P = prefix  # noqa: N806
    for n, name in enumerate(modes.names):
        for key, val, unit, what in (
            ("M", modes.mass[n], "kg", "modal mass rhoA int Y^2 dy"),
            ("K", modes.stiffness[n], "N/m", "modal stiffness"),
            ("D", modes.damping[n], "N s/m", "modal damping"),
            ("c", -modes.coupling[n] / modes.mass[n], "1", "heave coupling -L_n/M_n"),
        ):
            bg.parameter(
                f"{P}.{name}.{key}",
                float(val),
                unit=unit,
                source="derived",
                description=f"{what} of the {name} mode (tip-normalised shape)",
            )
        bg.add(
            f"{P}.eta_{name}", "1", description=f"{name} mode: tip velocity relative to the body"
        )
        bg.add(f"{P}.rel_{name}", "0", description=f"{name} mode: modal force")
        bg.add(
            f"{P}.abs_{name}", "1", description=f"{name} mode: modal velocity with the heave share"
        )
        bg.add(f"{P}.M_{name}", "I", value=f"{P}.{name}.M", description=f"{name} modal mass")
        bg.add(f"{P}.K_{name}", "C", value=f"1/{P}.{name}.K", description=f"{name} stiffness")
        bg.add(f"{P}.D_{name}", "R", value=f"{P}.{name}.D", description=f"{name} damping")
        bg.add(f"{P}.c_{name}", "TF", ratio=f"{P}.{name}.c", description="heave share of the mode")
        for t, h in (
            ("body.w", f"{P}.c_{name}"),
            (f"{P}.c_{name}", f"{P}.rel_{name}"),
            (f"{P}.eta_{name}", f"{P}.rel_{name}"),
            (f"{P}.rel_{name}", f"{P}.abs_{name}"),
            (f"{P}.abs_{name}", f"{P}.M_{name}"),
            (f"{P}.eta_{name}", f"{P}.K_{name}"),
            (f"{P}.eta_{name}", f"{P}.D_{name}"),
        ):
            bg.connect(t, h)
    for k, y in enumerate(strips, 1):
        s = f"{P}.s{k}"
        bg.add(s, "1", description=f"strip {k} at y = {y:.4g} m: normal velocity (down)")
        bg.add(f"{s}_v", "0", description=f"strip {k}: sum of the body's and the modes' shares")
        bg.connect(f"{s}_v", s)
        cos = "cos(phi_glide)" if flap is None else f"cos({flap[0]})"
        terms = [("body.w", cos, "heave")]
        if pitch:
            terms.append(("body.q", f"-x_wing*{cos}", "pitch rate times the arm"))
        for n, name in enumerate(modes.names):
            y_n = float(modes.shape(n, y))
            if y_n != 0.0:
                terms.append((f"{P}.eta_{name}", repr(-y_n), f"mode {name}: -Y(y_k)"))
        for j, (junction, ratio, what) in enumerate(terms):
            tf = f"{s}_T{j}"
            kind = "MTF" if flap is not None and j < (2 if pitch else 1) else "TF"
            bg.add(tf, kind, ratio=ratio, description=f"strip {k}: {what}")
            bg.connect(junction, tf)
            bg.connect(tf, f"{s}_v")
        if flap is not None:
            bg.add(
                f"{s}_flap",
                "MSf",
                expr=f"-{float(y)!r}*{flap[1]}",
                description=f"strip {k}: the drive's flap, -y_k dphi/dt (its effort: the "
                "force the drive works against)",
            )
            bg.connect(f"{s}_flap", f"{s}_v")


def add_frame_terms(  # noqa: N803
    bg: BondGraph,
    P: str,
    modes: WingModes,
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
