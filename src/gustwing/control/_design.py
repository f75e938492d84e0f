"""Controllers designed on a generalised plant: LQG, H2, H-infinity, a tuned local law.

Every design returns a :class:`Design`: the controller as a gustwing
:class:`~gustwing.bondgraph.StateSpace` (inputs the measurements, outputs the
controls), the closed loop from the disturbances and noise to the performance
outputs (the lower linear fractional transformation of the plant and the
controller), its poles and its H2 and H-infinity norms.

* ``lqg``: the LQR gain of ``Cz^T Cz`` and ``effort^2`` (the plant's weights)
  and the Kalman gain of unit disturbance and ``noise^2`` measurement
  intensities, joined as an observer-based controller.
* ``h2``, ``hinf``: python-control's ``h2syn`` (Slycot's SB10HD), and for
  H-infinity the central controller by Slycot's SB10FD at 1.1 times the optimal
  gamma (at the optimum itself the controller is ill-conditioned), accepted
  only when its closed loop on the synthesis plant is stable and its norm
  (AB13DD) is at most that gamma. The optimum is Slycot's SB10AD's (what
  ``hinfsyn`` calls) when that holds; SB10AD's bisection tests the closed
  loop's stability, not its norm, and on an ill-conditioned plant (the uav) its
  gamma is one no controller achieves, so failing that the optimum is the
  smallest gamma whose central controller achieves it (a bisection); no such
  gamma is a :class:`~gustwing.errors.ModelError`.
* ``local``: the paper's architecture, each measurement fed back to its own
  control with one gain, ``u_i = k y_i`` (decentralised; static, or through a
  first-order filter ``k/(tau s + 1)``), ``k`` given (the paper's calibrated
  ``K_ctl``) or the minimiser of the closed loop's H2 norm from the
  disturbances (a Lyapunov equation per trial) over the gains that stabilise.
  The sign is the paper's: a positive ``k`` is current per volt in the sense
  of the feather's own law.

A stiff plant (the wing with its GMS: poles from -6e4 to -0.4 1/s) defeats the
Riccati solvers of the synthesis; ``order=`` synthesises (LQG, H2,
H-infinity) on its balanced truncation instead, and the closed loop is still
the full plant's. Every design carries each control channel's gain, phase and
disk margins (:mod:`gustwing.control._margins`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from ..bondgraph import StateSpace
from ..errors import InputError, ModelError
from ._margins import LoopMargins, loop_margins
from ._norms import h2_norm, h2_norm_if_stable, hinf_norm
from ._plant import Plant

__all__ = ["Design", "closed_loop", "design_record", "lqg", "h2", "hinf", "local"]


@dataclass(frozen=True, eq=False)
class Design:
    """A controller and what it achieves on its plant.

    Attributes
    ----------
    kind : str
        ``"lqg"``, ``"h2"``, ``"hinf"`` or ``"local"``.
    controller : StateSpace
        Inputs the plant's measurements, outputs its controls (``u = K y``).
    closed_loop : StateSpace
        From ``[w; v]`` to ``z``.
    h2_norm, hinf_norm : float
        Of the closed loop, from ``[w; v]`` (the norms the synthesis minimises).
    h2_disturbance : float
        The H2 norm from the disturbances ``w`` alone (the turbulence's RMS effect
        on ``z`` when ``w`` is its forming filter's white noise): finite for a
        static law, through which white measurement noise would pass unfiltered.
    gamma : float or None
        H-infinity designs: the gamma the controller was synthesised at, which its
        closed loop on the synthesis plant achieves (``hinf_synthesis <= gamma``).
    gamma_opt : float or None
        H-infinity designs: the optimal gamma ``gamma`` is a multiple of (1.1
        times, unless the controller there does not achieve it): SB10AD's, or
        where no controller achieves 1.1 times that, the smallest gamma found
        (to :data:`GAMMA_RTOL`) whose central controller achieves it.
    hinf_synthesis : float or None
        H-infinity designs: the closed loop's H-infinity norm on the synthesis
        plant (the truncation's when ``order`` is given; else ``hinf_norm``).
    gain : float or None
        The local law's gain ``k`` in ``u_i = k y_i`` (local designs).
    tau : float or None
        The local law's filter time constant [s] (None: static).
    order : int or None
        The order of the balanced truncation the synthesis ran on (None: the full
        plant); the closed loop is always the full plant's.
    synthesis_plant : StateSpace or None
        That truncation, with the plant's inputs and outputs (None: the full
        plant, or a local law).
    margins : tuple of LoopMargins
        Per control channel, the other loops closed.
    """

    kind: str
    controller: StateSpace
    closed_loop: StateSpace
    h2_norm: float
    hinf_norm: float
    gamma: float | None = None
    gain: float | None = None
    order: int | None = None
    tau: float | None = None
    margins: tuple[LoopMargins, ...] = ()
    h2_disturbance: float = float("nan")
    gamma_opt: float | None = None
    hinf_synthesis: float | None = None
    synthesis_plant: StateSpace | None = None

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of the closed loop [1/s]."""
        return np.linalg.eigvals(self.closed_loop.A)

    def to_dict(self) -> dict:
        """The design as plain data: the norms, and the controller and closed loop in
        the format of ``gustwing statespace --json``."""
        return {
            "kind": self.kind,
            "h2_norm": self.h2_norm,
            "h2_disturbance": self.h2_disturbance,
            "hinf_norm": self.hinf_norm,
            "gamma": self.gamma,
            "gamma_opt": self.gamma_opt,
            "hinf_synthesis": self.hinf_synthesis,
            "gain": self.gain,
            "tau": self.tau,
            "order": self.order,
            "margins": [m.to_dict() for m in self.margins],
            "controller": self.controller.to_dict(),
            "closed_loop": self.closed_loop.to_dict(),
            "synthesis_plant": _dict_or_none(self.synthesis_plant),
        }

    def to_json(self) -> str:
        """:meth:`to_dict` as JSON."""
        return json.dumps(self.to_dict())

    def _repr_html_(self) -> str:
        from .._display import html_block, html_table

        rows = [
            ["controller states", len(self.controller.states)],
            ["H2 norm (disturbances and noise)", f"{self.h2_norm:.6g}"],
            ["H2 norm (disturbances)", f"{self.h2_disturbance:.6g}"],
            ["H-infinity norm", f"{self.hinf_norm:.6g}"],
        ]
        rows += [
            [k, f"{v:.6g}"]
            for k, v in (
                ("gamma", self.gamma),
                ("optimal gamma", self.gamma_opt),
                ("H-infinity norm on the synthesis plant", self.hinf_synthesis),
                ("gain", self.gain),
            )
            if v is not None
        ]
        marg = [
            [m.control, f"{m.gain_margin:.3g}", f"{m.phase_margin:.3g}", f"{m.disk_margin:.3g}"]
            for m in self.margins
        ]
        return html_block(
            f"{self.kind} design",
            html_table(["", ""], rows),
            html_table(["channel", "gain margin", "phase margin [deg]", "disk margin"], marg),
        )


def design_record(
    p: Plant,
    d: Design,
    *,
    outputs: dict[str, float] | None = None,
    inputs: dict[str, float] | None = None,
) -> dict:
    """What ``gustwing design`` writes to ``design.json``: the generalised ``plant``,
    the ``controller`` and the ``closed_loop`` (each in the format of ``statespace
    --json``), the ``connections`` (plant output to controller input, controller
    output to plant input), the ``kind``, the norms, and the ``disturbances`` and
    ``performance`` they refer to. The closed loop is the lower LFT of the plant
    and the controller through those connections.

    For closing the loop on the model itself (:func:`~gustwing.control.controlled`):
    ``model`` (which model inputs each control drives, which outputs each
    measurement averages), ``D22`` (the measurements' direct dependence on the
    controls) and ``operating_point``: the measurements' and controls' values
    where the model was linearised, from ``outputs`` and ``inputs`` (the model's
    values there, by name; default zero: a linear model). ``synthesis_plant``: the
    balanced truncation a design with ``order`` was synthesised on (else null),
    with ``plant``'s inputs and outputs; an H-infinity design's ``gamma`` bounds
    its closed loop there (``hinf_synthesis``)."""
    nz, nwv = p.n_z, p.n_w + p.n_v
    outs, ins = outputs or {}, inputs or {}
    op = {
        "controls": {
            c: float(np.mean([ins.get(n, 0.0) for n in m]))
            for c, m in zip(p.controls, p.control_map, strict=True)
        },
        "measurements": {
            y: float(np.mean([outs.get(n, 0.0) for n in m]))
            for y, m in zip(p.measurements, p.measurement_map, strict=True)
        },
    }
    return {
        "kind": d.kind,
        "h2_norm": d.h2_norm,
        "h2_disturbance": d.h2_disturbance,
        "hinf_norm": d.hinf_norm,
        "gamma": d.gamma,
        "gamma_opt": d.gamma_opt,
        "hinf_synthesis": d.hinf_synthesis,
        "gain": d.gain,
        "tau": d.tau,
        "order": d.order,
        "margins": [m.to_dict() for m in d.margins],
        "disturbances": list(p.P.inputs[:nwv]),
        "performance": list(p.P.outputs[:nz]),
        "connections": {
            "measurements": [[p.P.outputs[nz + i], d.controller.inputs[i]] for i in range(p.n_y)],
            "controls": [[d.controller.outputs[i], p.P.inputs[nwv + i]] for i in range(p.n_u)],
        },
        # what each channel is in the model itself: the inputs a control drives (all
        # with its signal), the outputs a measurement averages
        "model": {
            "name": p.open_loop.name,
            "controls": {c: list(m) for c, m in zip(p.controls, p.control_map, strict=True)},
            "measurements": {
                y: list(m) for y, m in zip(p.measurements, p.measurement_map, strict=True)
            },
            "dropped_states": list(p.dropped),
        },
        "operating_point": op,
        "D22": p.blocks()["D22"].tolist(),
        "plant": p.P.to_dict(),
        # the truncation the synthesis ran on (null: ``plant`` itself), through the
        # same connections: an H-infinity design's gamma bounds its closed loop
        "synthesis_plant": _dict_or_none(d.synthesis_plant),
        "controller": d.controller.to_dict(),
        "closed_loop": d.closed_loop.to_dict(),
    }


def _dict_or_none(ss: StateSpace | None) -> dict | None:
    return None if ss is None else ss.to_dict()


def closed_loop(p: Plant, k: StateSpace) -> StateSpace:
    """The lower LFT of the plant ``p`` with the controller ``k`` (``u = K y``):
    from ``[w; v]`` to ``z``. Needs ``I - D22 Dk`` invertible."""
    if k.B.shape[1] != p.n_y or k.C.shape[0] != p.n_u:
        raise InputError(
            f"controller: expected {p.n_y} inputs and {p.n_u} outputs, found "
            f"{k.B.shape[1]} and {k.C.shape[0]}"
        )
    A, B, C, D = _lft(p.blocks(), k.A, k.B, k.C, k.D)  # noqa: N806
    n_wv = p.n_w + p.n_v
    return StateSpace(
        A,
        B,
        C,
        D,
        p.P.states + tuple(f"controller.{s}" for s in k.states),
        p.P.inputs[:n_wv],
        p.P.outputs[: p.n_z],
        name=f"{p.open_loop.name}: closed loop",
    )


def _lft(
    b: dict[str, np.ndarray],
    Ak: np.ndarray,  # noqa: N803
    Bk: np.ndarray,  # noqa: N803
    Ck: np.ndarray,  # noqa: N803
    Dk: np.ndarray,  # noqa: N803
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)``: the lower LFT of a plant's blocks ``b`` (:meth:`Plant.blocks`,
    :func:`_blocks`) with the controller ``(Ak, Bk, Ck, Dk)``, ``u = K y``."""
    n_u, n_y, n_z = b["B2"].shape[1], b["C2"].shape[0], b["C1"].shape[0]
    M = np.eye(n_u) - Dk @ b["D22"]  # noqa: N806
    Minv = np.linalg.inv(M)  # noqa: N806
    # u = Minv (Ck xk + Dk (C2 x + D21 w))
    Uu = Minv @ np.hstack([Dk @ b["C2"], Ck])  # noqa: N806 - u from [x; xk]
    Uw = Minv @ Dk @ b["D21"]  # noqa: N806 - u from w
    Y = np.hstack([b["C2"], np.zeros((n_y, Ak.shape[0]))]) + b["D22"] @ Uu  # noqa: N806
    Yw = b["D21"] + b["D22"] @ Uw  # noqa: N806
    nx = b["A"].shape[0]
    A = np.block([[b["A"], np.zeros((nx, Ak.shape[0]))], [np.zeros((Ak.shape[0], nx)), Ak]])  # noqa: N806
    A = A + np.vstack([b["B2"] @ Uu, Bk @ Y])  # noqa: N806
    B = np.vstack([b["B1"] + b["B2"] @ Uw, Bk @ Yw])  # noqa: N806
    C = np.hstack([b["C1"], np.zeros((n_z, Ak.shape[0]))]) + b["D12"] @ Uu  # noqa: N806
    D = b["D11"] + b["D12"] @ Uw  # noqa: N806
    return A, B, C, D


def _controller(p: Plant, a, b, c, d, kind: str) -> StateSpace:
    n = np.atleast_2d(a).shape[0]
    return StateSpace(
        np.atleast_2d(a).reshape(n, n),
        np.asarray(b, dtype=float).reshape(n, p.n_y),
        np.asarray(c, dtype=float).reshape(p.n_u, n),
        np.asarray(d, dtype=float).reshape(p.n_u, p.n_y),
        tuple(f"{kind}{i + 1}" for i in range(n)),
        p.measurements,
        p.controls,
        name=f"{kind} controller",
    )


def static_law(p: Plant, gain: np.ndarray, kind: str) -> StateSpace:
    """The static controller ``u = gain y`` (no states); ``gain`` of shape
    ``(n_u, n_y)``, zero for the open loop."""
    return _controller(p, np.zeros((0, 0)), np.zeros((0, p.n_y)), np.zeros((p.n_u, 0)), gain, kind)


def _design(p: Plant, k: StateSpace, kind: str, **extra) -> Design:
    cl = closed_loop(p, k)
    if np.max(np.linalg.eigvals(cl.A).real) >= 0:
        raise ModelError(f"{kind}: the designed controller does not stabilise the plant")
    margins = loop_margins(p, k)
    h2w = _h2_disturbance(cl, p.n_w)
    return Design(kind, k, cl, h2_norm(cl), _peak(cl), margins=margins, h2_disturbance=h2w, **extra)


def _h2_disturbance(cl: StateSpace, n_w: int) -> float:
    if np.any(cl.D[:, :n_w]):
        return float("inf")
    return h2_norm_if_stable(cl.A, cl.B[:, :n_w], cl.C)


def _peak(cl: StateSpace) -> float:
    """The closed loop's H-infinity norm by Slycot's AB13DD (``control.linfnorm``, a
    Hamiltonian bisection: seconds where the frequency sweep of :func:`hinf_norm`,
    its check in the tests, takes tens on the uav)."""
    try:
        return _linf(cl.A, cl.B, cl.C, cl.D)
    except ImportError:  # Slycot missing: the sweep
        return hinf_norm(cl)[0]


def _split(p: Plant, sys) -> dict[str, np.ndarray]:
    """The blocks of a python-control state space with ``p``'s channel sizes."""
    return _blocks(sys, p.n_u, p.n_y)


def _blocks(sys, n_u: int, n_y: int) -> dict[str, np.ndarray]:
    """The blocks of a state space whose last ``n_u`` inputs are the controls and
    last ``n_y`` outputs the measurements."""
    A, B, C, D = (np.atleast_2d(np.asarray(getattr(sys, k), dtype=float)) for k in "ABCD")  # noqa: N806
    nwv, nz = B.shape[1] - n_u, C.shape[0] - n_y
    return {
        "A": A,
        "B1": B[:, :nwv],
        "B2": B[:, nwv:],
        "C1": C[:nz],
        "C2": C[nz:],
        "D11": D[:nz, :nwv],
        "D12": D[:nz, nwv:],
        "D21": D[nz:, :nwv],
        "D22": D[nz:, nwv:],
    }


def lqg(p: Plant, *, order: int | None = None) -> Design:
    """LQR with the plant's weights, and a Kalman filter of its noise intensities
    (of the plant, or of its balanced truncation to ``order`` states)."""
    import control

    red = None if order is None else _reduced(p, order)
    b = p.blocks() if red is None else _split(p, red)
    Bw, Bv = b["B1"][:, : p.n_w], b["B1"][:, p.n_w :]  # noqa: N806
    if np.any(Bv) or np.any(b["D22"]):
        raise InputError("lqg: the measurement noise must not enter the states, nor u the outputs")
    C1, D12 = b["C1"], b["D12"]  # noqa: N806
    Q, R, N = C1.T @ C1, D12.T @ D12, C1.T @ D12  # noqa: N806
    K, _, _ = control.lqr(b["A"], b["B2"], Q, R, N)  # noqa: N806
    Dw, Dv = b["D21"][:, : p.n_w], b["D21"][:, p.n_w :]  # noqa: N806
    W, V, NN = Bw @ Bw.T, Dv @ Dv.T + Dw @ Dw.T, Bw @ Dw.T  # noqa: N806
    if np.any(NN):
        raise InputError(
            "lqg: a disturbance that reaches a measurement directly (D21 w) correlates the "
            "process and measurement noises, which python-control's lqe does not take"
        )
    L, _, _ = control.lqe(b["A"], np.eye(b["A"].shape[0]), b["C2"], W, V)  # noqa: N806
    A, B2, C2 = b["A"], b["B2"], b["C2"]  # noqa: N806
    k = _controller(p, A - B2 @ K - L @ C2, L, -K, np.zeros((p.n_u, p.n_y)), "lqg")
    return _design(p, k, "lqg", order=order, synthesis_plant=_named(p, red))


def _reduced(p: Plant, order: int | None):
    """The plant for the synthesis: the full one, or its balanced truncation to
    ``order`` states (python-control ``balred``, Slycot AB09AD), unnamed."""
    import control

    sys = control.ss(p.P.A, p.P.B, p.P.C, p.P.D)  # unnamed: its names take no dots
    if order is None:
        return sys
    n = p.P.A.shape[0]
    if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order < n:
        raise InputError(f"order: expected a whole number from 1 to {n - 1}, found {order!r}")
    try:
        return control.balred(sys, order, method="truncate")
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        raise ModelError(f"order {order}: the balanced truncation failed ({exc})") from None


def _named(p: Plant, red) -> StateSpace | None:
    """The truncation ``red`` (python-control) as a gustwing state space with the
    plant's inputs and outputs (None: no truncation)."""
    if red is None:
        return None
    a, b, c, d = (np.atleast_2d(np.asarray(getattr(red, k), dtype=float)) for k in "ABCD")
    n = a.shape[0]
    return StateSpace(
        a.reshape(n, n),
        b.reshape(n, len(p.P.inputs)),
        c.reshape(len(p.P.outputs), n),
        d,
        tuple(f"truncation{i + 1}" for i in range(n)),
        p.P.inputs,
        p.P.outputs,
        name=f"{p.open_loop.name}: balanced truncation to {n} states",
    )


#: The H-infinity controller is the central one at the first of these multiples of
#: the optimal gamma whose closed loop achieves it: at the optimum itself the central
#: controller is ill-conditioned (on the uav its margins changed with the BLAS
#: thread count, a disk margin of 1.36 or 1.01), and SB10FD may fail just above it
#: (on the calibrated uav at 1.1 times SB10AD's gamma)
GAMMA_FACTORS = (1.1, 1.25, 1.5, 2.0, 3.0)
#: Where none of them achieves SB10AD's optimum times it, the search for a gamma
#: that is achieved goes on doubling the factor up to this one: as gamma grows the
#: central controller tends to the H2-optimal one, whose closed loop's norm is
#: finite, so a large enough gamma is achieved unless the synthesis itself fails
GAMMA_CEILING = 1e6
#: The relative resolution of the bisection for the smallest achieved gamma (the
#: design sits 10 % above it, so 1 % puts it within 1 % of 1.1 times the optimum)
GAMMA_RTOL = 1e-2
#: A central controller achieves gamma when its closed loop's norm (AB13DD, to a
#: relative 1e-10) is at most ``gamma (1 + HINF_RTOL)``: that tolerance and the
#: rounding of the closed loop's matrices (1e-12 relative on the uav's), with room.
#: In exact arithmetic the central controller at a feasible gamma stays strictly
#: below it, at 1.1 times the optimum by 0.3 % to 8 % (the feather, the uav, 40
#: random plants), so the tolerance decides nothing but rounding
HINF_RTOL = 1e-6


@dataclass(frozen=True)
class _Central:
    """A central controller that achieves its gamma on the synthesis plant."""

    gamma: float
    k: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    norm: float


def _hinfsyn(sys, n_y: int, n_u: int) -> tuple[_Central, float]:
    """``(controller, gamma_opt)``: SB10FD's central controller at the first of
    :data:`GAMMA_FACTORS` times the optimal gamma whose closed loop on ``sys`` is
    stable with a norm of at most that gamma (:data:`HINF_RTOL`), failing that the
    optimum's own; and the optimum.

    The optimum is SB10AD's (bisection and scan, as ``control.hinfsyn`` calls it)
    when the controller at 1.1 times it achieves its gamma. SB10AD judges a gamma
    by the stability of its closed loop, not its norm: on an ill-conditioned plant
    (the uav, Riccati solutions of reciprocal condition 1e-17) it returns a gamma
    that no controller it gives achieves. Then the optimum is the smallest gamma
    whose central controller achieves it: the factors doubled up to
    :data:`GAMMA_CEILING` until one is, and a bisection between it and the one below
    to :data:`GAMMA_RTOL`. ``ValueError`` when no gamma up to the ceiling is
    achieved."""
    from slycot import sb10ad

    a, b, c, d = (np.asarray(getattr(sys, k), dtype=float) for k in "ABCD")
    dims = (a.shape[0], b.shape[1], c.shape[0], n_u, n_y)
    blocks = _blocks(sys, n_u, n_y)
    g_sb = float(sb10ad(*dims, 1e100, a, b, c, d)[0])
    if not (np.isfinite(g_sb) and g_sb > 0):
        raise ValueError(f"SB10AD found no optimal gamma (it returned {g_sb!r})")

    def central(g: float) -> _Central | str:
        return _central(a, b, c, d, dims, blocks, g)

    factors = list(GAMMA_FACTORS)
    while factors[-1] * 2 <= GAMMA_CEILING:
        factors.append(factors[-1] * 2)
    lo, why, best = g_sb, "no gamma tried", None
    for i, f in enumerate(factors):
        got = central(f * g_sb)
        if isinstance(got, _Central):
            if i == 0:  # SB10AD's optimum holds: the design at 1.1 times it
                return got, g_sb
            best = got
            break
        lo, why = f * g_sb, got
    if best is None:
        raise ValueError(
            f"no central controller achieves its gamma, from {factors[0]:g} to "
            f"{factors[-1]:.3g} times SB10AD's optimum {g_sb:.4g} ({why})"
        )
    # SB10AD's optimum does not hold: the smallest achieved gamma by a (geometric)
    # bisection between the last factor that failed (lo) and the first achieved
    while best.gamma > lo * (1 + GAMMA_RTOL):
        mid = float(np.sqrt(lo * best.gamma))
        got = central(mid)
        if isinstance(got, _Central):
            best = got
        else:
            lo = mid
    g_opt = best.gamma
    for f in GAMMA_FACTORS:
        got = central(f * g_opt)
        if isinstance(got, _Central):
            return got, g_opt
    return best, g_opt  # achieved too, at the optimum found


def _central(a, b, c, d, dims, blocks, g: float) -> _Central | str:
    """SB10FD's central controller at ``g`` if its closed loop on the plant
    ``(a, b, c, d)`` is stable with a norm of at most ``g`` (:data:`HINF_RTOL`), else
    why not (one phrase)."""
    from slycot import sb10fd

    try:
        ak, bk, ck, dk, _ = sb10fd(*dims, g, a, b, c, d)
        A, B, C, D = _lft(blocks, ak, bk, ck, dk)  # noqa: N806
        if A.size and np.max(np.linalg.eigvals(A).real) >= 0:
            return f"at gamma {g:.4g} the closed loop is unstable"
        norm = _linf(A, B, C, D)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        return f"at gamma {g:.4g}: " + " ".join(str(exc).split())
    if not norm <= g * (1 + HINF_RTOL):
        return f"at gamma {g:.4g} the closed loop's norm is {norm:.4g}"
    return _Central(float(g), (ak, bk, ck, dk), norm)


def _linf(A, B, C, D) -> float:  # noqa: N803
    """The H-infinity norm of a stable ``(A, B, C, D)`` by Slycot's AB13DD."""
    import control

    return float(control.linfnorm(control.ss(A, B, C, D))[0])


def _synthesis(p: Plant, which: str, order: int | None) -> tuple[StateSpace, dict]:
    """The controller of ``which`` (``"h2"``, ``"hinf"``) and what :class:`Design`
    carries of its synthesis (``synthesis_plant``; for H-infinity ``gamma``,
    ``gamma_opt``, ``hinf_synthesis``)."""
    import control

    sys = _reduced(p, order)
    extra: dict = {"synthesis_plant": _named(p, None if order is None else sys)}
    try:
        if which == "h2":
            k = control.h2syn(sys, p.n_y, p.n_u)
            ak, bk, ck, dk = k.A, k.B, k.C, k.D
        else:
            got, g_opt = _hinfsyn(sys, p.n_y, p.n_u)
            ak, bk, ck, dk = got.k
            extra |= {"gamma": got.gamma, "gamma_opt": g_opt, "hinf_synthesis": got.norm}
    except ImportError as exc:  # Slycot missing
        raise ModelError(f"{which}: needs Slycot (pip install slycot): {exc}") from None
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        why = " ".join(str(exc).split())
        hint = "" if order is not None else "; a stiff plant: try a balanced truncation (order=N)"
        raise ModelError(f"{which}: the synthesis failed on this plant ({why}){hint}") from None
    return _controller(p, ak, bk, ck, dk, which), extra


def h2(p: Plant, *, order: int | None = None) -> Design:
    """The H2-optimal controller (``control.h2syn``), of the plant or of its balanced
    truncation to ``order`` states (the stiff models: see the module)."""
    k, extra = _synthesis(p, "h2", order)
    return _design(p, k, "h2", order=order, **extra)


def hinf(p: Plant, *, order: int | None = None) -> Design:
    """The H-infinity suboptimal controller (Slycot's SB10FD) at 1.1 times the optimal
    gamma (or 1.25, 1.5, 2, 3: the first whose closed loop achieves it; see
    :func:`_hinfsyn`), of the plant or of its balanced truncation to ``order``
    states, and that ``gamma``, which its closed loop there achieves
    (``hinf_synthesis``; the full plant's closed loop's norm is ``hinf_norm``).
    A :class:`~gustwing.errors.ModelError` when no gamma is achieved."""
    k, extra = _synthesis(p, "hinf", order)
    return _design(p, k, "hinf", order=order, **extra)


def local(
    p: Plant,
    *,
    gain: float | None = None,
    tau: float | None = None,
    bounds: tuple[float, float] = (-1e3, 1e3),
) -> Design:
    """The decentralised law ``u_i = k y_i`` (static, or ``k/(tau s + 1)`` with
    ``tau`` [s]), each control with its own measurement, paired in order: ``k`` as
    given (the paper's calibrated gain), else the minimiser of the closed loop's
    H2 norm from the disturbances (``h2_disturbance``) within ``bounds``."""
    from scipy.optimize import minimize_scalar

    if p.n_u != p.n_y:
        raise InputError(
            f"local: each control needs its own measurement; found {p.n_u} controls and "
            f"{p.n_y} measurements"
        )
    if tau is not None and not (np.isfinite(tau) and tau > 0):
        raise InputError(f"local: tau must be a time constant > 0 s, found {tau!r}")
    n = p.n_u

    def law(kk: float) -> StateSpace:
        if tau is None:
            return static_law(p, kk * np.eye(n), "local")
        eye = np.eye(n)
        return _controller(p, -eye / tau, eye / tau, kk * eye, np.zeros((n, n)), "local")

    if gain is not None:
        if not np.isfinite(gain):
            raise InputError(f"local: gain must be a finite number, found {gain!r}")
        return _design(p, law(float(gain)), "local", gain=float(gain), tau=tau)

    def cost(kk: float) -> float:
        # the turbulence's norm: white measurement noise through a static gain has
        # an infinite one, which would leave k = 0 the only finite choice
        h = _h2_disturbance(closed_loop(p, law(kk)), p.n_w)
        return h if np.isfinite(h) else 1e300

    # a coarse log-spaced scan (both signs) finds the basin, a bounded search its floor
    lo, hi = bounds
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < -1e-3 and hi > 1e-3):
        raise InputError(
            f"local: bounds must hold gains of both signs, lo < -1e-3 < 1e-3 < hi, found {bounds!r}"
        )
    scan = np.concatenate(
        [-np.logspace(-3, np.log10(-lo), 20)[::-1], [0.0], np.logspace(-3, np.log10(hi), 20)]
    )
    costs = np.array([cost(kk) for kk in scan])
    i = int(np.argmin(costs))
    if not np.isfinite(costs[i]) or costs[i] >= 1e300:
        raise ModelError("local: no gain of the scan stabilises the plant")
    a, b = scan[max(i - 1, 0)], scan[min(i + 1, scan.size - 1)]
    best = minimize_scalar(
        cost, bounds=(a, b), method="bounded", options={"xatol": 1e-6 * max(abs(a), abs(b))}
    )
    kk = float(best.x) if best.fun <= costs[i] else float(scan[i])
    return _design(p, law(kk), "local", gain=kk, tau=tau)
