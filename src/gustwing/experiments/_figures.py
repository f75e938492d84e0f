"""The paper's figures, redrawn from our simulations (paper values marked)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .._io import atomic_path
from ..analysis._plots import plot_pole_zero
from ._paper import published
from ._scenarios import FEATHER_OUTPUTS, FeatherResponse, LinearChannel, WingResponse

__all__ = [
    "save_figure",
    "feather_figure",
    "wing_figure",
    "pole_zero_figure",
    "bode_figure",
    "step_figure",
    "intermittent_figure",
    "wingbeat_figure",
]

_FEATHER_FIG = {
    "F_flap": ("fig12", "force", "Fig. 12: force on the flaps from the voice coil", "force [N]"),
    "v_flap": ("fig13", "speed", "Fig. 13: speed of the flaps", "flap speed [m/s]"),
    "theta": ("fig14", "angle", "Fig. 14: deflection angle of the flaps", "angle [rad]"),
}


def _figure(w: float = 7.0, h: float = 4.2) -> Figure:
    fig = Figure(figsize=(w, h))
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, folder: Path, stem: str) -> list[Path]:
    """Write ``stem.png`` and ``stem.svg`` atomically; returns the paths."""
    out = []
    for ext in ("png", "svg"):
        path = folder / f"{stem}.{ext}"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=ext, dpi=110, bbox_inches="tight")
        out.append(path)
    return out


def feather_figure(runs: list[FeatherResponse], output: str) -> Figure:
    """Figs. 12-14: one output of feathers 1, 4, 6 under 35, 25, 15 m/s gusts."""
    fig_id, key, title, ylabel = _FEATHER_FIG[output]
    fig = _figure()
    ax = fig.add_subplot()
    k = FEATHER_OUTPUTS.index(output)
    for i, r in enumerate(runs):
        color = f"C{i}"
        ax.plot(r.t, r.y[:, k], color=color, label=f"{r.feather}, {r.gust:g} m/s gust (model)")
        paper = published(f"{fig_id}.{key}.{r.feather}").paper
        ax.axhline(paper, color=color, ls="--", lw=0.9, label=f"{r.feather}: paper {paper:g}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return fig


def wing_figure(runs: list[WingResponse]) -> Figure:
    """Fig. 15: vertical displacement of the wing with and without GMS, 25 m/s."""
    fig = _figure()
    ax = fig.add_subplot()
    for i, r in enumerate(runs):
        tag = "with GMS" if r.gms else "without GMS"
        ax.plot(r.t, r.z, color=f"C{i}", label=f"{tag} (model)")
        key = "with_gms" if r.gms else "without_gms"
        paper = published(f"table1.displacement.{key}").paper
        ax.axhline(paper, color=f"C{i}", ls="--", lw=0.9, label=f"{tag}: paper {paper:g} m")
    exp = published("table1.experiment.displacement").paper
    ax.axhline(exp, color="k", ls=":", lw=0.9, label=f"wind tunnel [41]: {exp:g} m")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vertical displacement [m]")
    ax.set_title(f"Fig. 15: wing under a {runs[0].gust:g} m/s vertical gust")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return fig


def pole_zero_figure(ch: LinearChannel) -> Figure:
    """Fig. 16: pole-zero map (symmetric-log real axis: the poles span five decades)."""
    fig = _figure()
    ax = fig.add_subplot()
    plot_pole_zero(
        ch.poles,
        ch.zeros,
        ax=ax,
        title=f"Fig. 16: pole-zero map, {ch.ss.n_states} states "
        "(gust on feather 2 -> its flap force)",
    )
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_yscale("symlog", linthresh=1.0)
    return fig


def bode_figure(ch: LinearChannel) -> Figure:
    """Fig. 17: Bode plot of the same channel."""
    mag, ph = ch.bode.plot()
    mag.set_title("Fig. 17: Bode plot, gust on feather 2 [m/s] -> force on its flap [N]")
    return mag.figure


def step_figure(ch: LinearChannel) -> Figure:
    """Fig. 18: unit-step response of the same channel, paper's figures marked."""
    fig = _figure()
    ax = fig.add_subplot()
    s = ch.step
    ax.plot(s.t, s.y, label="model: 1 m/s step of gust on feather 2")
    ss_p = published("fig18.steady_state").paper
    ax.axhline(ss_p, color="C1", ls="--", lw=0.9, label=f"paper: steady state {ss_p:g} N")
    for key, ls in (("rise_time", ":"), ("settling_time", "-.")):
        v = published(f"fig18.{key}").paper
        ax.axvline(v, color="C1", ls=ls, lw=0.9, label=f"paper: {key.replace('_', ' ')} {v:g} s")
    if np.isfinite(s.info.settling_time):
        ax.axvline(
            s.info.settling_time,
            color="C0",
            ls="-.",
            lw=0.9,
            label=f"model: settling {s.info.settling_time:.3g} s",
        )
    ax.set_xscale("symlog", linthresh=0.01)
    ax.set_xlim(0.0, float(s.t[-1]))
    ax.set_xlabel("time [s] (linear to 0.01 s, then logarithmic)")
    ax.set_ylabel("force on the flap [N]")
    ax.set_title("Fig. 18: step response of the linearised model")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return fig


def physical_figure(runs) -> Figure:
    """The wing's displacement under physical loads, one panel per gust case."""
    cases = list(dict.fromkeys(r.case for r in runs))
    fig = _figure(9.0, 3.8)
    for k, case in enumerate(cases):
        ax = fig.add_subplot(1, len(cases), k + 1)
        for r in (r for r in runs if r.case == case):
            ax.plot(r.t, r.z, label=("with GMS" if r.gms else "without GMS"))
        ax.set_title(case, fontsize=9)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("vertical displacement [m]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Unsteady lift (Küssner, Wagner), capped at stall", fontsize=10)
    return fig


def flight_figure(study) -> Figure:
    """The UAV's load factor in flight, GMS latched and active: a 1-cosine gust, turbulence,
    and the Monte Carlo's exceedance curves ``P(peak nz > n)`` with 95 % Wilson intervals."""
    from ._flight import exceedance_curve

    fig = _figure(13.0, 3.8)
    cases = list(dict.fromkeys(c.case for c in study.cases))
    shown = [cases[0], next(c for c in cases if c.startswith("Dryden"))]
    ax = fig.add_subplot(1, 3, 3)
    for key, label in (("latched", "GMS latched"), ("active", "GMS active")):
        n, p, lo, hi = exceedance_curve(study.exceedance[key]["peaks"])
        (line,) = ax.step(n, p, where="post", lw=1.2, label=label)
        ax.fill_between(n, lo, hi, step="post", color=line.get_color(), alpha=0.2, lw=0)
    ax.set_yscale("log")
    # below a third of one flight's share the curve says nothing: no flight got there
    ax.set_ylim(0.3 / max(study.flights, 1), 1.5)
    ax.set_title(f"peaks of {study.flights} turbulent flights", fontsize=9)
    ax.set_xlabel("load factor n")
    ax.set_ylabel("P(peak nz > n)")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(fontsize=8)
    for k, case in enumerate(shown):
        ax = fig.add_subplot(1, 3, k + 1)
        for c in (c for c in study.cases if c.case == case):
            ax.plot(c.t, c.nz, lw=1.2, label="GMS active" if c.gms else "GMS latched")
        ax.axhline(study.trim["nz"], color="0.5", lw=0.6, ls=":")
        ax.set_title(case, fontsize=9)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("load factor nz")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def intermittent_figure(study) -> Figure:
    """Load factor and drive power through a flap-glide cycle, for each gating of the GMS."""
    from ._intermittent import GATINGS

    fig = _figure(9.0, 5.0)
    ax1, ax2 = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)
    for r in study.runs:
        ax1.plot(r.t, r.nz, lw=1.0, label=f"GMS {GATINGS[r.gating]}")
    gated = next(r for r in study.runs if r.gating == "gated")
    ax2.plot(gated.t, gated.power, lw=0.8, color="C3")
    for ax in (ax1, ax2):
        on = gated.t[gated.flapping]
        if on.size:
            ax.axvspan(on[0], on[-1], color="0.9", zorder=0)
        ax.grid(True, alpha=0.3)
    ax1.set_ylabel("load factor nz")
    ax1.legend(fontsize=8, loc="upper right")
    ax1.set_title("flapping (shaded), then gliding, in moderate Dryden turbulence", fontsize=9)
    ax2.set_ylabel("drive power [W]")
    ax2.set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def wingbeat_figure(study) -> Figure:
    """One wing beat: flap angle, lift and net thrust of the aircraft over a cycle."""
    c = study.cycle
    fig = _figure(6.5, 4.6)
    axes = [fig.add_subplot(3, 1, k + 1) for k in range(3)]
    axes[0].plot(c["t"], np.degrees(c["phi"]), color="C0")
    axes[0].set_ylabel("flap angle [deg]")
    axes[1].plot(c["t"], c["L"], color="C1")
    axes[1].set_ylabel("lift [N]")
    axes[2].plot(c["t"], c["T"], color="C2")
    axes[2].set_ylabel("net thrust [N]")
    axes[2].set_xlabel("time in the beat [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def control_figure(study) -> Figure:
    """Each controller's stationary RMS change against the passive feathers, and the
    nonlinear uav's load factor through the 1-cosine gust."""
    from ._control import NAMES

    fig = _figure(10.0, 4.2)
    ax1, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    rows = [r for r in study.rows if r.key != "passive"]
    x = np.arange(len(rows))
    for j, (what, label) in enumerate((("nz", "load factor"), ("M_root_left", "root moment"))):
        ax1.bar(x + 0.4 * (j - 0.5), [study.change(r.key, what) for r in rows], 0.4, label=label)
    ax1.axhline(0.0, color="k", lw=0.6)
    ax1.set_xticks(x, [NAMES[r.key] for r in rows], rotation=25, ha="right", fontsize=8)
    ax1.set_ylabel("RMS in turbulence, change [%]")
    ax1.legend(fontsize=8)
    ax1.grid(True, axis="y", alpha=0.3)
    for r in study.rows:
        ax2.plot(r.t, r.nz_t, lw=1.0, label=NAMES[r.key])
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("load factor nz (nonlinear uav)")
    ax2.set_title("1-cosine gust, H = 12.5 c, 1 m/s", fontsize=9)
    ax2.legend(fontsize=7)
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
