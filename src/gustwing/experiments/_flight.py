"""The GMS question, answered in flight: the gliding UAV through gusts and turbulence.

The ``uav`` at its trim (8 m/s) flies through

* 1-cosine gusts of the certification shape (CS-VLA/CS-23 use a gust 25 mean
  chords long, ``H = 12.5 c``; here also 2 and 4 times that), of 1 m/s: the
  rules' 15.24 m/s at cruise is twice this aircraft's airspeed (a 62 deg gust
  angle), so the amplitude is one the air has at this scale: two thirds of the
  standard deviation of moderate turbulence at 50 m (1.54 m/s, the Dryden
  record's), a gust this aircraft meets every few seconds;
* moderate Dryden and von Kármán turbulence (the existing records, 50 m);
* a Monte Carlo of turbulent flights through :func:`gustwing.sweep.run_sweep`:
  the probability that a flight's load factor exceeds a level.

Each with the GMS active (its feathers free to open: no activation threshold;
with the wing study's 8 m/s threshold none of these gusts would open one) and
latched shut, the lift capped at stall. Where stall begins: the smallest
1-cosine amplitude at which the stall cap changes the peak load factor by
more than 1 %. Flown by the exponential integrator (``method="etd"``, its default
tolerance: 4e-4 of each output's peak against CVODES at rtol 1e-9), latched and
active alike, so that their paired differences carry no difference of method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["FlightCase", "FlightStudy", "flight_study"]

V = 8.0  # m/s: the uav's V_flight
METHOD = "etd"  # both configurations, the 99-state latched one too
DT = 0.01
TURB_T = 4.0  # s of each turbulent flight
LEVELS = (1.5, 2.0)  # load factors whose exceedance the Monte Carlo counts
TURBULENCE = {
    "Dryden": "dryden:component=w,h=50,severity=moderate,V=8,seed={seed}",
    "von Kármán": "von-karman:component=w,h=50,severity=moderate,V=8,seed={seed}",
}


@dataclass(frozen=True, eq=False)
class FlightCase:
    """One flight: the disturbance, with or without GMS, and what it did."""

    case: str
    gms: bool
    t: np.ndarray = field(repr=False)
    nz: np.ndarray = field(repr=False)
    peak_nz: float
    rms_dnz: float
    pitch_upset: float  # max |theta - theta_trim| [rad]
    peak_root_moment: float  # max |M_root_left| [N m]


@dataclass(frozen=True)
class FlightStudy:
    """The trim, the flights, where stall begins and the Monte Carlo's exceedances."""

    trim: dict[str, float]
    cases: tuple[FlightCase, ...]
    stall_onset: float | None  # m/s of a 1-cosine gust (H = 12.5 c); None: beyond the scan
    scan: tuple[tuple[float, float, float], ...]  # (U, peak nz no cap, peak nz capped)
    exceedance: dict[str, dict[str, Any]]  # "on"/"off" -> flights, probability per level
    flights: int

    def table(self) -> list[list[str]]:
        """Rows: case, peak nz and RMS (off / on / change), pitch upset, root moment."""
        rows = []
        cases = list(dict.fromkeys(c.case for c in self.cases))
        for case in cases:
            off = next(c for c in self.cases if c.case == case and not c.gms)
            on = next(c for c in self.cases if c.case == case and c.gms)

            def pair(a: float, b: float, fmt: str = ".3f") -> str:
                ch = 100 * (b - a) / a if a else float("nan")
                return f"{a:{fmt}} / {b:{fmt}} ({ch:+.1f} %)"

            rows.append(
                [
                    case,
                    pair(off.peak_nz - self.trim["nz"], on.peak_nz - self.trim["nz"]),
                    pair(off.rms_dnz, on.rms_dnz, ".4f"),
                    pair(math.degrees(off.pitch_upset), math.degrees(on.pitch_upset), ".2f"),
                    pair(off.peak_root_moment, on.peak_root_moment),
                ]
            )
        return rows

    HEAD = (
        "disturbance",
        "peak nz - trim: latched / GMS",
        "RMS of nz - trim",
        "pitch upset [deg]",
        "peak root moment [N m]",
    )

    def markdown(self) -> list[str]:
        """The report's section, as Markdown lines."""
        tr = self.trim
        lines = [
            "## The GMS in flight: the gliding UAV through gusts and turbulence",
            "",
            f"The `uav` (SmartBird-class, {tr['m_total']:.3g} kg with both GMS, "
            f"W/S = {tr['W_over_S']:.3g} N/m^2) glides at its trim: V = {tr['V']:.3g} m/s, "
            f"alpha = {math.degrees(tr['alpha']):.2f} deg, gamma = "
            f"{math.degrees(tr['gamma']):.2f} deg, L/D = {tr['L_over_D']:.2f}, nz = "
            f"{tr['nz']:.4f} (cos gamma). Every flight starts there, with the lift capped "
            "at stall; the GMS is either active (its feathers free to open) or latched shut "
            "(the same mass, no feather motion, no relief).",
            "",
            "| " + " | ".join(self.HEAD) + " |",
            "|" + "---|" * len(self.HEAD),
        ]
        lines += ["| " + " | ".join(r) + " |" for r in self.table()]
        lines += [
            "",
            "1-cosine gusts of 1 m/s: the certification rules' 15.24 m/s (CS-VLA, CS-23 at "
            "cruise) is twice this aircraft's airspeed, a 62 deg gust angle; 1 m/s is two "
            "thirds of the standard deviation of moderate turbulence at 50 m (1.54 m/s). "
            "H = 12.5 c is the rules' gust (25 mean chords long).",
            "",
            self._stall_text(),
            "",
            f"Monte Carlo ({self.flights} turbulent flights of {TURB_T:g} s per case, moderate "
            "Dryden at 50 m, through `gustwing sweep`): the probability that a flight's load "
            "factor exceeds a level, with a 95 % Wilson interval.",
            "",
            "| GMS | " + " | ".join(f"P(nz > {lv:g})" for lv in LEVELS) + " | mean peak nz |",
            "|---|" + "---|" * (len(LEVELS) + 1),
        ]
        for key, ex in self.exceedance.items():
            cells = []
            for lv in LEVELS:
                p, lo, hi = ex["p"][str(lv)]
                cells.append(f"{p:.2f} [{lo:.2f}, {hi:.2f}]")
            lines.append(f"| {key} | " + " | ".join(cells) + f" | {ex['mean_peak']:.4f} |")
        d, se = self.exceedance["active"]["paired_change"]
        z = 1.959963984540054
        lines += [
            "",
            f"Flight by flight (the same {self.flights} turbulence records with the GMS latched "
            f"and active), the GMS changes the peak load factor by {d:+.4f} on average, "
            f"95 % interval [{d - z * se:+.4f}, {d + z * se:+.4f}] (standard error {se:.4f}): "
            + (
                "an effect told from none."
                if abs(d) > z * se
                else "the interval holds zero: no effect this Monte Carlo can tell from none."
            )
            + " Both configurations fly by the same integrator, whose error on a flight's "
            "peak is at most 1e-3 of it (4e-4 measured on nz, docs/flight.md): a difference "
            f"of method could move the mean by {2e-3 * self.exceedance['active']['mean_peak']:.4f}"
            " at most.",
        ]
        lines += [
            "",
            "The paper's claim, for comparison: the GMS halves the wing's displacement under "
            "a 25 m/s gust on a wing held at its root (Table 1). In flight the patch is "
            "18.6 % of the wing, the aircraft's own plunge relieves the gust on all of it "
            "(Pratt's K_g, 0.36 here), and the feathers open only as fast as their "
            "mechanism lets them: the change the GMS makes to the load factor is the "
            "second column above, a few percent, and the pitch upset grows.",
        ]
        return lines

    def to_csv(self, path: str | Path) -> Path:
        """Every flight's load factor, long form: ``case,gms,t,nz``."""
        from .._io import atomic_write_text

        lines = ["case,gms,t,nz"]
        for c in self.cases:
            name = c.case.replace('"', "'")
            lines += [
                f'"{name}",{int(c.gms)},{t:.6g},{v:.10g}' for t, v in zip(c.t, c.nz, strict=True)
            ]
        atomic_write_text(Path(path), "\n".join(lines) + "\n")
        return Path(path)

    def _stall_text(self) -> str:
        scan = ", ".join(
            f"{u:g} m/s: {a - self.trim['nz']:.3f} / {b - self.trim['nz']:.3f}"
            for u, a, b in self.scan
        )
        where = (
            f"stall begins at a 1-cosine gust (H = 12.5 c) of {self.stall_onset:g} m/s"
            if self.stall_onset is not None
            else "no gust of the scan reaches stall"
        )
        return (
            f"Where stall begins: {where} (the stall cap changes the peak load factor by more "
            f"than 1 %; peak nz - trim without / with the cap, GMS latched: {scan})."
        )


def _case(name: str, gms: bool, res, tr) -> FlightCase:
    nz = np.asarray(res["nz"])
    return FlightCase(
        name,
        gms,
        np.asarray(res.t),
        nz,
        float(nz.max()),
        float(np.sqrt(np.mean((nz - tr.outputs["nz"]) ** 2))),
        float(np.max(np.abs(np.asarray(res["theta"]) - tr.theta))),
        float(np.max(np.abs(np.asarray(res["M_root_left"])))),
    )


def _fly(model, tr, gust, t_end: float):
    from ..gusts import delayed, penetration_delays
    from ..simulate import simulate

    inputs = dict(tr.inputs)
    for n, tau in penetration_delays(model.inputs, model.parameters, tr.V).items():
        inputs[n] = delayed(gust, tau)
    return simulate(model, inputs, t_end=t_end, dt=DT, x0=dict(tr.state), method=METHOD)


def _wilson(k: int, n: int) -> tuple[float, float, float]:
    """Proportion k/n and its 95 % Wilson score interval."""
    if n == 0:
        return float("nan"), 0.0, 1.0
    z = 1.959963984540054
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return p, max(0.0, mid - half), min(1.0, mid + half)


def exceedance_curve(peaks) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(n, P(peak > n), lower, upper)`` at each distinct peak: the empirical
    exceedance and its 95 % Wilson interval (so a level no flight reached has an
    upper bound, not a zero)."""
    x = np.sort(np.asarray(peaks, dtype=float))
    n = np.concatenate([[x[0] - 1e-3], x])
    k = x.size - np.searchsorted(x, n, side="right")
    ci = np.array([_wilson(int(kk), x.size) for kk in k])
    return n, ci[:, 0], ci[:, 1], ci[:, 2]


def _monte_carlo(ps, folder: Path, flights: int, workers: int) -> dict[str, dict[str, Any]]:
    from ..sweep import parse_spec, read_results, run_sweep
    from ..sweep._recipe import exceed_column

    out = {}
    params = {k: ps[k] for k in ps if ps.get(k).source in ("calibrated", "override", "--set")}
    for gms in (False, True):
        spec = parse_spec(
            {
                "model": "uav",
                "t_end": TURB_T,
                "dt": DT,
                "method": METHOD,
                "options": {"gms": gms, "stall": True},
                "parameters": params,
                "inputs": {
                    "wing.gust": TURBULENCE["Dryden"],
                    "tail.gust": TURBULENCE["Dryden"],
                    "*.gust": TURBULENCE["Dryden"],
                    "seeds": {"count": flights, "start": 100},
                },
                "outputs": {"names": ["nz"], "exceed": {"nz": list(LEVELS)}, "rms": True},
            },
            source="reproduce: flight Monte Carlo",
        )
        where = folder / f"flight_mc_gms_{'on' if gms else 'off'}"
        run_sweep(spec, where, n_workers=workers, progress=False)
        table = read_results(spec, where)
        peaks = np.asarray(table.column("nz:peak"))
        ex = {}
        for lv in LEVELS:
            col = np.asarray(table.column(exceed_column("nz", lv)))
            ex[str(lv)] = _wilson(int(np.count_nonzero(col > 0)), len(col))
        out["active" if gms else "latched"] = {
            "flights": len(peaks),
            "p": ex,
            "mean_peak": float(peaks.mean()),
            "peaks": peaks.tolist(),
        }
    # the same seeds fly both: the paired difference of the peaks, and its standard error
    d = np.asarray(out["active"]["peaks"]) - np.asarray(out["latched"]["peaks"])
    se = float(d.std(ddof=1) / np.sqrt(d.size)) if d.size > 1 else float("nan")
    out["active"]["paired_change"] = (float(d.mean()), se)
    return out


def flight_study(
    ps, folder: str | Path, *, flights: int = 200, workers: int = 2, step=None
) -> FlightStudy:
    """Fly the uav through the gusts and turbulence of the module; see its docstring.

    Parameters
    ----------
    ps : ParameterSet
    folder : path
        Where the Monte Carlo sweeps write their folders.
    flights : int
        Turbulent flights per configuration in the Monte Carlo.
    workers : int
        Dask worker processes for the Monte Carlo.
    step : callable, optional
        Called with a line of progress.
    """
    from ..flight import trim
    from ..gusts import parse_gust
    from ..models import builtin

    step = step or (lambda _s: None)
    folder = Path(folder)
    models, trims = {}, {}
    for gms in (False, True):
        m = builtin("uav", ps, gms=gms, stall=True).build()
        models[gms], trims[gms] = m, trim(m)
    tr = trims[True]
    c = ps["chord"]
    cases = []
    step("flight: 1-cosine gusts, GMS latched and active")
    for k in (1, 2, 4):
        H = 12.5 * c * k  # noqa: N806
        gust = parse_gust(f"one-minus-cosine:H={H:g},V={V:g},U_ds=1")
        name = f"1-cosine, H = {H:g} m ({25 * k:g} chords), 1 m/s"
        t_end = round(2 * H / V + 1.5, 2)
        for gms in (False, True):
            cases.append(_case(name, gms, _fly(models[gms], trims[gms], gust, t_end), trims[gms]))
    step("flight: where stall begins")
    uncapped = builtin("uav", ps, gms=False).build()
    tr_u = trim(uncapped)
    scan, onset = [], None
    H0 = 12.5 * c  # noqa: N806
    for U in (0.5, 1.0, 1.5, 2.0, 3.0):  # noqa: N806
        gust = parse_gust(f"one-minus-cosine:H={H0:g},V={V:g},U_ds={U:g}")
        t_end = round(2 * H0 / V + 1.0, 2)
        a = float(np.max(_fly(uncapped, tr_u, gust, t_end)["nz"]))
        b = float(np.max(_fly(models[False], trims[False], gust, t_end)["nz"]))
        scan.append((U, a, b))
        if onset is None and abs(b - a) > 0.01 * abs(a - tr_u.outputs["nz"]):
            onset = U
    step("flight: moderate Dryden and von Kármán turbulence")
    for label, spec in TURBULENCE.items():
        gust = parse_gust(spec.replace("{seed}", "1"))
        for gms in (False, True):
            cases.append(
                _case(
                    f"{label}, moderate, 50 m",
                    gms,
                    _fly(models[gms], trims[gms], gust, TURB_T),
                    trims[gms],
                )
            )
    step(f"flight: Monte Carlo of {flights} turbulent flights per case (gustwing sweep)")
    exceed = _monte_carlo(ps, folder, flights, workers)
    summary = {
        "V": tr.V,
        "alpha": tr.alpha,
        "gamma": tr.gamma,
        "theta": tr.theta,
        "L_over_D": tr.L_over_D,
        "W_over_S": tr.W_over_S,
        "nz": tr.outputs["nz"],
        "m_total": models[True].parameters["m_total"].value,
    }
    return FlightStudy(summary, tuple(cases), onset, tuple(scan), exceed, flights)
