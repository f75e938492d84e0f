"""The rigid body of the UAV in body axes, and its kinematics to the earth frame.

Bond graph (the 20-sim way: body-axis momenta, the gyroscopic coupling as a
modulated gyrator, the earth frame through modulated transformers of the
pitch angle)::

    1:body.u -> I:body.Mu (m)          surge velocity u (forward)
    1:body.w -> I:body.Mw (m_heave)    heave velocity w (down)
    1:body.q -> I:body.Jq (Iyy)        pitch rate q (nose up)
    1:body.u -> MGY:body.gyro (m_0 q) -> 1:body.w   m(du/dt + q w) = X, m(dw/dt - q u) = Z
    1:body.u -> MGY:<mass>.frame (c m q) -> 1:<the mass's own junction>   (every offset mass)
    1:body.q -> C:body.theta (law 0)   pitch angle theta = int q dt (no stiffness)
    1:body.u -> MTF:body.Tzu (-sin theta) -> 0:body.ze
    1:body.w -> MTF:body.Tzw ( cos theta) -> 0:body.ze -> 1:body.zd <- Se:body.weight (m g)
                                                         1:body.zd -> C:body.z (law 0)
    1:body.u -> MTF:body.Txu ( cos theta) -> 0:body.xe
    1:body.w -> MTF:body.Txw ( sin theta) -> 0:body.xe -> 1:body.xd -> C:body.x (law 0)

The earth-frame velocities are ``dx/dt = u cos(theta) + w sin(theta)`` and
``dz/dt = -u sin(theta) + w cos(theta)`` (z down); the weight acts on the
earth's vertical velocity, so the transformers carry ``-m g sin(theta)`` to the
surge and ``m g cos(theta)`` to the heave. ``m_heave`` is the total mass less
what the wings' modal momenta carry (see :mod:`gustwing.flight._wings`).
With ``dof="plunge"`` surge and pitch are held (flow sources: ``u = V_flight``,
``q = 0``, ``theta`` the input ``theta_hold``, which the trim sets for level
flight): the classical gust-load case. With ``dof="held"`` the heave is held
too, in level flight at ``theta = alpha = theta_hold`` (``u = V cos(theta)``,
``w = V sin(theta)``): the sources' efforts are the forces that hold the body,
which the cycle-averaged trim of flapping flight drives to zero on average.

**Masses away from the origin.** The body axes' origin is the airframe's CG,
not the aircraft's: the GMS sits on the wings behind it and the wings bend.
Newton's law in the rotating body frame, ``dp/dt + omega x p = F``, holds for
each mass with its own momentum ``p``; with ``omega = (0, q, 0)`` its
``omega x p`` is ``(q p_z, 0, -q p_x)``. The mass at the origin (``m_0``,
``body.gyro``) has ``p = m_0 (u, 0, w)``. Any other mass ``m`` whose body-axis
vertical velocity (down) is ``c`` times the flow of its own junction ``j``
(``c = cos(phi)`` on a strip's normal, ``-cos(phi)`` on a junction that moves
up along it) gets its own gyrator :func:`add_frame_coupling` of modulus
``c m q`` between ``1:body.u`` and ``j``. It gives the surge ``-q m v_z`` (the
centripetal ``m q^2 x`` of a mass at ``x``) and the mass ``c m q u``, which
its junction's transformers carry to the heave, to the pitch (``-m x q u``,
the term of the pitch equation about a point other than the CG) and to the
wing's modes. Gyrators store and dissipate nothing, so the energy balance is
the same with and without them: only equations written about the true CG
(``tests/flight/test_body.py``) can tell them apart.
"""

from __future__ import annotations

from ..bondgraph import BondGraph

__all__ = ["add_body", "add_frame_coupling", "U", "W", "Q"]

#: Flows of the body junctions, as expressions read them.
U, W, Q = "body.u.f", "body.w.f", "body.q.f"


def add_body(
    bg: BondGraph,
    *,
    mass: str,
    heave_mass: str,
    inertia: str,
    dof: str,
    weight: str | None = None,
    origin_mass: str | None = None,
) -> str:
    """Add the rigid body (surge, heave, pitch, pitch angle, position).

    Parameters
    ----------
    bg : BondGraph
        Must declare ``g`` [m/s^2] and ``V_flight`` [m/s] and the names used in
        ``mass``, ``heave_mass`` and ``inertia``.
    mass, heave_mass, inertia : str
        Expressions of the total mass [kg], the heave junction's mass [kg] and
        the pitch inertia [kg m^2].
    dof : {"full", "plunge", "held"}
    weight : str, optional
        Expression of the mass whose weight acts at the CG [kg] (default: ``mass``;
        less where a part's weight acts where it sits).
    origin_mass : str, optional
        Expression of the mass that moves with the origin [kg], whose
        rotating-frame coupling is ``body.gyro`` (default: ``mass``; less the
        masses that carry their own, :func:`add_frame_coupling`).

    Returns
    -------
    str
        The pitch angle as expressions read it (the state, or the held input).
    """
    for j, what in (
        ("u", "surge velocity u (body x, forward) [m/s]"),
        ("w", "heave velocity w (body z, down) [m/s]"),
        ("q", "pitch rate q (nose up) [rad/s]"),
    ):
        bg.add(f"body.{j}", "1", description=what)
    if dof != "held":
        bg.add(
            "body.Mw",
            "I",
            value=heave_mass,
            description="heave mass (total less the wings' modal share)",
        )
        bg.connect("body.w", "body.Mw")
    if dof == "full":
        bg.add("body.Mu", "I", value=mass, description="surge mass (the whole aircraft)")
        bg.add("body.Jq", "I", value=inertia, description="pitch inertia about the CG")
        bg.add(
            "body.theta", "C", law="0*q", description="pitch angle (integral of q, no stiffness)"
        )
        bg.add(
            "body.gyro",
            "MGY",
            ratio=f"({origin_mass or mass})*{Q}",
            description="rotating-frame coupling m_0 q of the mass at the origin",
        )
        for t, h in (
            ("body.u", "body.Mu"),
            ("body.q", "body.Jq"),
            ("body.q", "body.theta"),
            ("body.u", "body.gyro"),
            ("body.gyro", "body.w"),
        ):
            bg.connect(t, h)
        theta = "body.theta.q"
    elif dof in ("plunge", "held"):
        held = dof == "held"
        u_held = "V_flight*cos(theta_hold)" if held else "V_flight"
        kw = {"expr": u_held} if held else {"value": u_held}
        bg.add("body.Vu", "MSf" if held else "Sf", description="surge held", **kw)
        bg.add("body.Vq", "Sf", value=0.0, description="pitch held")
        bg.connect("body.Vu", "body.u")
        bg.connect("body.Vq", "body.q")
        # the held pitch angle is an input: the trim sets it for level flight
        bg.input("theta_hold")
        theta = "theta_hold"
        if held:  # level flight at theta = alpha: the heave held too
            bg.add("body.Vw", "MSf", expr="V_flight*sin(theta_hold)", description="heave held")
            bg.connect("body.Vw", "body.w")
    else:
        raise ValueError(f"uav: dof must be 'full', 'plunge' or 'held', found {dof!r}")
    sin, cos = f"sin({theta})", f"cos({theta})"
    bg.add("body.ze", "0", description="earth vertical velocity from u and w")
    bg.add("body.zd", "1", description="earth vertical velocity dz/dt (down)")
    bg.add("body.weight", "Se", value=f"({weight or mass})*g", description="weight at the CG")
    bg.add("body.z", "C", law="0*q", description="earth z position (down) [m]")
    bg.add("body.xe", "0", description="earth horizontal velocity from u and w")
    bg.add("body.xd", "1", description="earth horizontal velocity dx/dt")
    bg.add("body.x", "C", law="0*q", description="earth x position (distance flown) [m]")
    for name, ratio, j, to in (
        ("body.Tzu", f"-{sin}", "body.u", "body.ze"),
        ("body.Tzw", cos, "body.w", "body.ze"),
        ("body.Txu", cos, "body.u", "body.xe"),
        ("body.Txw", sin, "body.w", "body.xe"),
    ):
        bg.add(name, "MTF", ratio=ratio, description="body to earth frame")
        bg.connect(j, name)
        bg.connect(name, to)
    for t, h in (
        ("body.ze", "body.zd"),
        ("body.weight", "body.zd"),
        ("body.zd", "body.z"),
        ("body.xe", "body.xd"),
        ("body.xd", "body.x"),
    ):
        bg.connect(t, h)
    return theta


def add_frame_coupling(bg: BondGraph, name: str, junction: str, momentum: str) -> None:
    """The rotating-frame terms ``omega x p`` of a mass away from the body's origin.

    Parameters
    ----------
    bg : BondGraph
        With the full body of :func:`add_body` (``dof="full"``).
    name : str
        The gyrator's name.
    junction : str
        The 1-junction whose flow ``v`` is the mass's own velocity [m/s].
    momentum : str
        Expression of ``c m`` [kg]: the mass's vertical momentum (down) in body
        axes is ``c m v`` (``c = cos(phi)`` for a velocity down the wing's
        normal, ``-cos(phi)`` up it, ``-L_n cos(phi)`` for a bending mode's tip
        rate, ``L_n`` its first mass moment).
    """
    bg.add(name, "MGY", ratio=f"({momentum})*{Q}", description="rotating-frame coupling c m q")
    bg.connect("body.u", name)
    bg.connect(name, junction)
