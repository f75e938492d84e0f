"""Designed controllers against the paper's local feedback, on the gliding UAV.

The ``uav`` at its glide trim (8 m/s, the lift capped at stall), its 32
feathers' own loops opened (``K_ctl = 0``) so that each controller below is
the only one:

* ``passive``: no controller (the feathers free, their coils idle);
* ``paper``: the paper's law, each feather's filtered PZT voltage to its own
  coil current at its calibrated gain ``K_ctl`` (the same loop the feather's
  amplifier closes inside the model: a test holds the two to 1e-12);
* ``local, tuned``: the same structure, its one gain minimising the H2 norm
  below;
* ``LQG``, ``H2``, ``H-infinity``: centralised, one coil current per wing
  (all 16 feathers of a wing commanded together) from each wing's mean PZT
  voltage, the load factor and the pitch rate (the body's accelerometer and
  gyro), designed on a balanced truncation to :data:`ORDER` states of the
  plant.

Every design is on the plant linearised at the trim, driven by moderate
Dryden turbulence (its forming filter, 50 m) on the wing, the tail and every
feather at once, with the performance :data:`PERFORMANCE`: the load factor,
the left wing's root bending moment, and each wing's mean flap angle (the
flaps' travel: so that a design does not buy its relief with flap motion),
every coil current penalised by
:data:`EFFORT` per ampere, and 0.01 V of noise on every measurement.

What is measured, for each controller:

* the stationary RMS of each output in that turbulence (the closed loop's
  Gramian: exact for the linear loop);
* a Monte Carlo of :data:`FLIGHTS` turbulent flights of :data:`TURB_T` s
  through the linear closed loop (exact discretisation), their RMS and peak
  load factor and root moment (mean and spread over the flights), the coil
  currents' RMS and the share of the time the command exceeds the current
  limit;
* a 1-cosine gust of the CS-VLA/CS-23 shape (``H = 12.5 c``, 1 m/s, as in the
  flight study): the linear loop's peak and settling time (the load factor
  within 5 % of its peak for good, from the gust's start: the phugoid, which
  the feathers cannot reach, sets it), and the nonlinear uav itself with the
  controller closed around it, the actuators limited (``i_max``, ``F_max``)
  with anti-windup, at ``rtol = 1e-5``: peak load factor and root moment,
  the time at the current limit, and the largest flap angle;
* each control channel's gain, phase and disk margins (the smallest);
* robustness: the feathers' ``m_flap``, ``k_spring`` and ``Bl`` each 30 %
  lower and higher (the plant re-trimmed and re-linearised, the controller
  kept): whether the loop stays stable, and its worst stationary RMS load
  factor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["ControlRow", "ControlStudy", "control_study"]

TURBULENCE = "dryden:component=w,h=50,severity=moderate,V=8"
DISTURBANCES = ("wing.gust", "tail.gust", "wing_*.feather*.gust")
PERFORMANCE = ("nz", "M_root_left", "wing_left.feather*.theta", "wing_right.feather*.theta")
WEIGHTS = (1.0, 0.2, 0.3, 0.3)  # per unit of each: nz, N m, rad, rad
EFFORT = 0.1  # per A
NOISE = 0.01  # V (and the same number in nz and rad/s)
ORDER = 30
CENTRAL = {
    "controls": ("wing_left.feather*.i_cmd", "wing_right.feather*.i_cmd"),
    "measurements": ("wing_left.feather*.V_pzt", "wing_right.feather*.V_pzt", "nz", "q"),
}
FLIGHTS, TURB_T, DT = 8, 20.0, 0.01
GUST = "one-minus-cosine:H=3.125,U_ds=1,V=8,t0=0.2"
GUST_T, SETTLE_T = 3.0, 60.0
RTOL, ATOL = 1e-5, 1e-7
ROBUST = ("m_flap", "k_spring", "Bl")
NAMES = {
    "passive": "passive (no controller)",
    "paper": "paper's local law",
    "local": "local, tuned",
    "lqg": "LQG",
    "h2": "H2",
    "hinf": "H-infinity",
}


@dataclass(frozen=True, eq=False)
class ControlRow:
    """One controller and what it did."""

    key: str
    states: int
    gain: float | None
    rms: dict[str, float]  # stationary, by performance output and "i" (coil current, A)
    mc: dict[str, tuple[float, float]]  # Monte Carlo: mean, spread (sd)
    gust_linear: dict[str, float]  # peak_nz, settling
    gust: dict[str, float]  # nonlinear: peak_nz, peak_root, at_limit, flap_max
    margins: dict[str, float]  # disk, gain, phase (smallest)
    robust: dict[str, float]  # stable (1/0), worst_rms_nz
    nz_t: np.ndarray = field(repr=False)  # nonlinear 1-cosine response
    t: np.ndarray = field(repr=False)


@dataclass(frozen=True, eq=False)
class ControlStudy:
    """The comparison (see the module)."""

    trim_nz: float
    limit: float  # A
    rows: tuple[ControlRow, ...]

    def row(self, key: str) -> ControlRow:
        return next(r for r in self.rows if r.key == key)

    def change(self, key: str, what: str = "nz") -> float:
        """Stationary RMS change of ``what`` against the passive feathers [%]."""
        a, b = self.row("passive").rms[what], self.row(key).rms[what]
        return 100.0 * (b - a) / a

    def markdown(self) -> list[str]:
        """The report's section."""
        lines = [
            "## Designed controllers against the paper's local law",
            "",
            "The gliding `uav` (at its trim), its feathers' own loops opened, with each "
            "controller in turn: the paper's local law (each feather's filtered PZT voltage "
            "to its coil, the calibrated gain), the same law with its gain tuned, and LQG, "
            f"H2 and H-infinity controllers (one coil current per wing, from each wing's mean "
            f"PZT voltage, the load factor and the pitch rate; designed on a {ORDER}-state "
            "balanced truncation). All are designed for moderate Dryden turbulence on the "
            "wing, the tail and every feather, weighing the load factor, the root bending "
            "moment, the flaps' deflection (their travel) and the coil current "
            "(`docs/control.md` gives the weights and why).",
            "",
            "| controller | states | gain [A/V] | RMS nz | RMS root moment [N m] | RMS flap "
            "[rad] | RMS coil current [A] | Monte Carlo RMS nz | Monte Carlo peak nz - trim | "
            "Monte Carlo peak root moment [N m] | command over the limit |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in self.rows:
            gain = f"{r.gain:.4g}" if r.gain is not None else ""
            mc = r.mc
            lines.append(
                f"| {NAMES[r.key]} | {r.states} | {gain} | {r.rms['nz']:.4f} "
                f"({self.change(r.key):+.1f} %) | {r.rms['M_root_left']:.4f} "
                f"({self.change(r.key, 'M_root_left'):+.1f} %) | {r.rms['flap']:.3f} | "
                f"{r.rms['i']:.3f} | {mc['rms_nz'][0]:.4f} ± {mc['rms_nz'][1]:.4f} | "
                f"{mc['peak_nz'][0]:.3f} ± {mc['peak_nz'][1]:.3f} | "
                f"{mc['peak_root'][0]:.3f} ± {mc['peak_root'][1]:.3f} | "
                f"{100 * mc['at_limit'][0]:.2f} % |"
            )
        lines += [
            "",
            f"RMS: stationary, of the linear loop in the turbulence (change against the "
            f"passive feathers). Monte Carlo: {FLIGHTS} flights of {TURB_T:g} s each through "
            "the linear loop, mean ± standard deviation over the flights; the last column is "
            f"the share of the time a coil's command exceeds the {self.limit:g} A current "
            "limit (`i_max`, `F_max`/`Bl`).",
            "",
            "| controller | 1-cosine peak nz - trim: linear / nonlinear | settling time (5 %) "
            "| nonlinear: peak root moment [N m] | at the current limit | largest flap angle "
            "[rad] | disk margin (gain, phase) | gain margin | phase margin | ±30 % feather "
            "parameters: stable, worst RMS nz |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in self.rows:
            g, gl, m, rb = r.gust, r.gust_linear, r.margins, r.robust
            if r.key == "passive":
                marg = "| | | |"
            else:
                marg = (
                    f"| {m['disk']:.3g} ({m['disk_gain']:.3g}, {m['disk_phase']:.3g} deg) | "
                    f"{m['gain']:.3g} | {m['phase']:.3g} deg |"
                )
            lines.append(
                f"| {NAMES[r.key]} | {gl['peak_nz']:.3f} / {g['peak_nz']:.3f} | "
                f"{gl['settling']:.3g} s | {g['peak_root']:.3f} | {100 * g['at_limit']:.1f} % | "
                f"{g['flap_max']:.2f} {marg} {'yes' if rb['stable'] else 'no'}, "
                f"{rb['worst_rms_nz']:.4f} |"
            )
        best = min((r for r in self.rows if r.key != "passive"), key=lambda r: r.rms["nz"])
        paper = self.row("paper")

        def verb(x: float) -> str:
            return "lowers" if x < 0 else "raises"

        cp, cb = self.change("paper"), self.change(best.key)
        mp, mb = self.change("paper", "M_root_left"), self.change(best.key, "M_root_left")
        lines += [
            "",
            f"The paper's law {verb(cp)} the load factor's RMS ({cp:+.1f} %) and "
            f"{'' if verb(mp) == verb(cp) else verb(mp) + ' '}the root moment's "
            f"({mp:+.1f} %), its flaps' RMS "
            f"{paper.rms['flap']:.2f} rad against the passive feathers' "
            f"{self.row('passive').rms['flap']:.2f} rad; the best designed controller here "
            f"({NAMES[best.key]}) {verb(cb)} the load factor's RMS ({cb:+.1f} %) and "
            f"{'' if verb(mb) == verb(cb) else verb(mb) + ' '}the root moment's "
            f"({mb:+.1f} %), its flaps' RMS "
            f"{best.rms['flap']:.2f} rad. Linearised at the trim, where every feather is "
            "shut, the GMS's relief (the bilinear gust share of an open feather, "
            "proportional to its angle times the gust) is zero to first order: what a "
            "linear design can use is the feathers' inertia and their own aerodynamic "
            "force.",
            "",
        ]
        return lines

    def _flap_change(self, key: str) -> float:
        a, b = self.row("passive").rms["flap"], self.row(key).rms["flap"]
        return 100.0 * (b - a) / a

    def to_csv(self, path: str | Path) -> Path:
        """The nonlinear 1-cosine load factor of each controller."""
        from .._io import atomic_write_text

        cols = [self.rows[0].t] + [r.nz_t for r in self.rows]
        head = ["t"] + [f"nz_{r.key}" for r in self.rows]
        body = "\n".join(",".join(f"{v:.9g}" for v in row) for row in np.column_stack(cols))
        atomic_write_text(Path(path), ",".join(head) + "\n" + body + "\n")
        return Path(path)


def _plant(ss, design_key: str, forming):
    from ..control import plant

    if design_key in ("paper", "local", "passive"):
        ctrl = tuple(n for n in ss.inputs if n.endswith(".i_cmd"))
        chans = {"controls": ctrl, "measurements": tuple(n[:-5] + "V_ctl" for n in ctrl)}
    else:
        chans = CENTRAL
    return plant(
        ss,
        disturbances=DISTURBANCES,
        performance=PERFORMANCE,
        weights=WEIGHTS,
        effort=EFFORT,
        noise=NOISE,
        forming=forming,
        **chans,
    )


def _designs(ss, ps, forming, step) -> dict:
    """Each controller's (plant, Design, or None for the passive feathers)."""
    from ..control import h2, hinf, local, lqg

    out = {}
    p_local = _plant(ss, "local", forming)
    out["passive"] = (p_local, None)
    step("controllers: the paper's local law and the tuned one")
    out["paper"] = (p_local, local(p_local, gain=float(ps["K_ctl"])))
    out["local"] = (p_local, local(p_local))
    p_c = _plant(ss, "h2", forming)
    for key, fn in (("lqg", lqg), ("h2", h2), ("hinf", hinf)):
        step(f"controllers: {NAMES[key]} (order {ORDER})")
        out[key] = (p_c, fn(p_c, order=ORDER))
    return out


def _zero(p):
    from ..control._design import static_law

    return static_law(p, np.zeros((p.n_u, p.n_y)), "none")


def _stationary(p, k) -> dict[str, float]:
    from ..control import closed_loop
    from ..control._compare import scaled_rms

    rms = scaled_rms(p, closed_loop(p, k))
    nperf = len(p.weights)
    return {
        "nz": float(rms[0]),
        "M_root_left": float(rms[1]),
        "flap": float(np.mean(rms[2:nperf])),
        "i": float(np.sqrt(np.mean(rms[nperf:] ** 2))),
    }


def _linear_runs(p_sim, k, limit: float) -> tuple[dict, dict]:
    """Monte Carlo and 1-cosine gust through the linear closed loop."""
    from ..control import closed_loop
    from ..gusts import parse_gust
    from ..simulate import simulate

    cl = closed_loop(p_sim, k)
    w = np.asarray(p_sim.weights)
    nperf = w.size
    zero = {n: 0.0 for n in cl.inputs if n.startswith("v:")}

    def fly(sig, t_end):
        ins = {**zero, **{n: sig for n in cl.inputs if n.startswith("w:")}}
        return simulate(cl, ins, t_end=t_end, dt=DT)

    stats: dict[str, list[float]] = {k2: [] for k2 in ("rms_nz", "peak_nz", "peak_root")}
    stats["at_limit"] = []
    for seed in range(FLIGHTS):
        r = fly(parse_gust(f"{TURBULENCE},seed={seed}"), TURB_T)
        nz = r.y[:, 0] / w[0]
        stats["rms_nz"].append(float(np.sqrt(np.mean(nz**2))))
        stats["peak_nz"].append(float(np.max(nz)))
        stats["peak_root"].append(float(np.max(np.abs(r.y[:, 1] / w[1]))))
        cur = r.y[:, nperf:] / p_sim.effort
        stats["at_limit"].append(float(np.mean(np.any(np.abs(cur) > limit, axis=1))))
    mc = {k2: (float(np.mean(v)), float(np.std(v, ddof=1))) for k2, v in stats.items()}
    r = fly(parse_gust(GUST), SETTLE_T)
    nz = r.y[:, 0] / w[0]
    peak = float(np.max(np.abs(nz)))
    out = np.flatnonzero(np.abs(nz) > 0.05 * peak)
    settle = float(r.t[out[-1]] - 0.2) if out.size else 0.0
    if out.size and out[-1] >= r.t.size - 1:
        settle = math.inf  # not settled within SETTLE_T
    return mc, {"peak_nz": float(np.max(nz)), "settling": settle}


def _nonlinear_gust(model, tr, rec, limits) -> tuple[dict, np.ndarray, np.ndarray]:
    """The uav itself through the 1-cosine gust, the controller closed around it."""
    from ..control import controlled, saturation_statistics
    from ..gusts import delayed, parse_gust, penetration_delays
    from ..simulate import simulate

    gust = parse_gust(GUST)
    system = model if rec is None else controlled(model, rec, limits=limits)
    inputs = {n: v for n, v in tr.inputs.items() if n in system.inputs}
    for n, tau in penetration_delays(model.inputs, model.parameters, tr.V).items():
        inputs[n] = delayed(gust, tau)
    r = simulate(system, inputs, t_end=GUST_T, dt=DT, x0=dict(tr.state), rtol=RTOL, atol=ATOL)
    thetas = [n for n in model.output_names if n.endswith(".theta")]
    flap = float(np.max(np.abs(np.column_stack([r[n] for n in thetas]))))
    at = 0.0
    if rec is not None:
        st = saturation_statistics(r, system, limits)
        at = float(max(st.fraction))
    nz = np.asarray(r["nz"])
    out = {
        "peak_nz": float(nz.max() - tr.outputs["nz"]),
        "peak_root": float(np.max(np.abs(np.asarray(r["M_root_left"])))),
        "at_limit": at,
        "flap_max": flap,
    }
    return out, np.asarray(r.t), nz


def _margins(d) -> dict[str, float]:
    if d is None:
        return {}
    ms = d.margins
    disk = min(ms, key=lambda m: m.disk_margin)
    # a gain margin below 1 (a loop that goes unstable when its gain drops) is as
    # small as its inverse above 1; a phase margin keeps its sign
    gain = min(ms, key=lambda m: abs(math.log(m.gain_margin)))
    phase = min(ms, key=lambda m: abs(m.phase_margin))
    return {
        "disk": disk.disk_margin,
        "disk_gain": disk.disk_gain_margin,
        "disk_phase": disk.disk_phase_margin,
        "gain": gain.gain_margin,
        "phase": phase.phase_margin,
    }


def _robustness(ps, designs: dict, forming, step) -> dict[str, dict[str, float]]:
    from ..control import closed_loop
    from ..control._compare import scaled_rms
    from ..flight import trim
    from ..models import builtin

    worst = {k: {"stable": 1.0, "worst_rms_nz": 0.0} for k in designs}
    for name in ROBUST:
        for f in (0.7, 1.3):
            step(f"controllers: robustness, {name} x {f:g}")
            vps = ps.updated({name: f * float(ps[name]), "K_ctl": 0.0}, source="assumed")
            m = builtin("uav", vps, stall=True).build()
            t = trim(m)
            ss = m.linearize(dict(t.state), dict(t.inputs))
            for key, (_, d) in designs.items():
                p = _plant(ss, key, forming)
                # an unstable loop has an infinite RMS (stationary_rms checks)
                rms = float(
                    scaled_rms(p, closed_loop(p, _zero(p) if d is None else d.controller))[0]
                )
                if not math.isfinite(rms):
                    worst[key]["stable"] = 0.0
                worst[key]["worst_rms_nz"] = max(worst[key]["worst_rms_nz"], rms)
    return worst


def control_study(ps, *, step=None) -> ControlStudy:
    """The comparison on the gliding uav (see the module)."""
    from ..control import actuator_limits, design_record, turbulence_filter
    from ..control._loop import outputs_at
    from ..flight import trim
    from ..models import builtin

    step = step or (lambda _s: None)
    step("controllers: the uav's trim and its linearisation")
    ops = ps.updated({"K_ctl": 0.0}, source="assumed")
    model = builtin("uav", ops, stall=True).build()
    tr = trim(model)
    ss = model.linearize(dict(tr.state), dict(tr.inputs))
    forming = turbulence_filter(TURBULENCE)
    limits = actuator_limits(ps)
    designs = _designs(ss, ps, forming, step)
    y_op = outputs_at(model, tr.state, tr.inputs)
    robust = _robustness(ps, designs, forming, step)
    rows = []
    for key, (p, d) in designs.items():
        step(f"controllers: {NAMES[key]}, Monte Carlo and the 1-cosine gust")
        k = _zero(p) if d is None else d.controller
        p_sim = _plant(ss, key, None)
        mc, gl = _linear_runs(p_sim, k, limits.current)
        rec = None if d is None else design_record(p, d, outputs=y_op, inputs=dict(tr.inputs))
        g, t, nz = _nonlinear_gust(model, tr, rec, limits)
        rows.append(
            ControlRow(
                key,
                0 if d is None else len(d.controller.states),
                None if d is None else d.gain,
                _stationary(p, k),
                mc,
                gl,
                g,
                _margins(d),
                robust[key],
                nz,
                t,
            )
        )
    return ControlStudy(float(tr.outputs["nz"]), limits.current, tuple(rows))
