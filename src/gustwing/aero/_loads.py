"""Aerodynamic gust loads joined to a bond graph as a modulated effort source.

``add_gust_load`` replaces the paper's source of flow (a gust velocity pushed
through a resistance) by a physical lift at a velocity junction of the
structure:

* ``quasi-steady``: ``L = 0.5 rho V S a (w_g - v)``, with ``v`` the structure's
  vertical velocity there (its own motion changes the angle of attack);
* ``unsteady``: the gust through Küssner's function and the motion through
  Wagner's, as lag states (C elements driven by MSf) of the bond graph;
* optionally capped at stall: ``|L| <= C_L,max 0.5 rho (V^2 + w_g^2) S`` with
  ``C_L,max = a * alpha_stall`` (a nonlinear model).
"""

from __future__ import annotations

from ..bondgraph import BondGraph
from ._indicial import KUSSNER, WAGNER, IndicialFit

__all__ = ["AERO_MODELS", "add_gust_load", "add_lag_states", "AERO_PARAMETERS"]

AERO_MODELS = ("paper", "quasi-steady", "unsteady")
#: Parameters a physical load needs (names in the parameter set).
AERO_PARAMETERS = ("rho", "V_flight", "a_lift", "chord", "alpha_stall")


def add_lag_states(bg: BondGraph, prefix: str, fit: IndicialFit, source: str) -> str:
    """Lag states of ``fit`` driven by the expression ``source``; returns ``w_eff``.

    One C element per term (``PREFIXi``, state ``PREFIXi.q``, same unit as the
    input) filled by an MSf at ``(2 V_flight b_i / chord)(input - lag)``; the
    graph must declare ``V_flight`` [m/s] and ``chord`` [m].
    """
    terms = [f"{fit.direct!r}*({source})"]
    for i, (a, b) in enumerate(zip(fit.a, fit.b, strict=True), 1):
        name = f"{prefix}{i}"
        bg.add(f"{name}_J", "0", description=f"lag state {i} of {fit.name}")
        bg.add(name, "C", value=1.0, description=f"lag state {i} of {fit.name} [m/s]")
        bg.add(
            f"{name}_S",
            "MSf",
            expr=f"2*V_flight*{b!r}/chord*(({source}) - {name}.q)",
            description=f"rate of lag {i}: (2 V b_{i} / c)(input - lag)",
        )
        bg.connect(f"{name}_S", f"{name}_J")
        bg.connect(f"{name}_J", name)
        terms.append(f"{a!r}*{name}.q")
    return " + ".join(terms)


def add_gust_load(
    bg: BondGraph,
    point: str,
    *,
    model: str,
    area: str,
    gust: str = "gust",
    name: str = "Lift",
    cap: bool = False,
) -> str:
    """Add the gust lift on the 1-junction ``point`` (its flow: vertical velocity).

    Parameters
    ----------
    bg : BondGraph
        Must declare the parameters of :data:`AERO_PARAMETERS` and ``area``.
    point : str
        A 1-junction whose flow is the structure's vertical velocity [m/s] where
        the lift acts.
    model : {"quasi-steady", "unsteady"}
    area : str
        Expression of the lifting area [m^2].
    gust : str
        The input carrying the vertical gust velocity [m/s] (declared here).
    cap : bool
        Cap the lift at stall (makes the model nonlinear).

    Returns
    -------
    str
        The name of the MSe that applies the lift (its effort is the lift [N]).
    """
    if model not in ("quasi-steady", "unsteady"):
        raise ValueError(
            f"add_gust_load: model must be 'quasi-steady' or 'unsteady', found {model!r}"
        )
    bg.input(gust)
    if model == "quasi-steady":
        w_eff, v_eff = gust, f"{point}.f"
    else:
        w_eff = add_lag_states(bg, f"{name}_K", KUSSNER, gust)
        v_eff = add_lag_states(bg, f"{name}_W", WAGNER, f"{point}.f")
    lift = f"0.5*rho*V_flight*({area})*a_lift*(({w_eff}) - ({v_eff}))"
    if cap:
        lmax = f"a_lift*alpha_stall*0.5*rho*(V_flight**2 + {gust}**2)*({area})"
        lift = f"min(max({lift}, -({lmax})), {lmax})"
    bg.add(
        name,
        "MSe",
        expr=lift,
        description=f"{model} gust lift" + (", capped at stall" if cap else ""),
    )
    bg.connect(name, point)
    return name
