"""``gustwing reproduce``: every figure, the comparison and the report, in one run."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._io import atomic_write_text
from ..models import ParameterSet, builtin, default_parameters
from . import _figures as figs
from ._calibrate import Calibration, calibrate
from ._compare import Row, compare
from ._control import ControlStudy, control_study
from ._flight import FlightStudy, flight_study
from ._intermittent import IntermittentStudy, intermittent_study
from ._paper import FEATHER_CASES
from ._physical import PhysicalRun, physical_runs
from ._report import report_html, report_markdown
from ._scenarios import FEATHER_OUTPUTS, feather_response, linear_channel, wing_response
from ._threads import one_blas_thread

__all__ = ["Reproduction", "reproduce"]

FIGURES = (
    ("fig12_force", "Fig. 12: force on the flaps from the voice coil"),
    ("fig13_speed", "Fig. 13: speed of the flaps"),
    ("fig14_angle", "Fig. 14: deflection angle of the flaps"),
    ("fig15_wing", "Fig. 15: vertical displacement of the wing, with and without GMS"),
    ("fig16_pzmap", "Fig. 16: pole-zero map of the linearised model"),
    ("fig17_bode", "Fig. 17: Bode plot of the linearised model"),
    ("fig18_step", "Fig. 18: step response of the linearised model"),
    (
        "physical_loads",
        "Beyond the paper: the wing under physical (unsteady, stall-capped) "
        "gust loads, without and with GMS",
    ),
)
FLIGHT_FIGURE = (
    "flight_gms",
    "The GMS in flight: the gliding UAV's load factor, GMS latched and active",
)
INTERMITTENT_FIGURES = (
    ("flight_intermittent", "Intermittent flight: flap 3 s, glide 3 s, GMS gated, free, latched"),
    ("flight_wingbeat", "One wing beat of the flapping UAV: flap angle, lift and thrust"),
)
CONTROL_FIGURE = (
    "flight_controllers",
    "Designed controllers and the paper's local law on the gliding UAV",
)


@dataclass(frozen=True)
class Reproduction:
    """What ``reproduce`` computed and wrote."""

    rows: tuple[Row, ...]
    physical: tuple[PhysicalRun, ...]
    flight: FlightStudy | None
    intermittent: IntermittentStudy | None
    calibration: Calibration | None
    params: ParameterSet
    files: tuple[Path, ...]
    elapsed: float
    control: ControlStudy | None = None

    def to_dict(self) -> list[dict]:
        """The comparison as JSON-ready rows."""
        return [r.to_dict() for r in self.rows]

    def _repr_html_(self) -> str:
        """Notebook display: the summary, and every number beside the paper's."""
        from .._display import esc, html_block, html_table
        from ._report import _HEAD, _summary, _table_rows

        summary = "".join(f"<li>{esc(s)}</li>" for s in _summary(list(self.rows)))
        return html_block(
            f"reproduction of the paper ({self.elapsed:.1f} s, {len(self.files)} files)",
            f"<ul>{summary}</ul>",
            html_table(_HEAD[:7], [r[:7] for r in _table_rows(list(self.rows))]),
        )


def _csv(path: Path, header: list[str], cols: list[np.ndarray]) -> Path:
    data = np.column_stack(cols)
    lines = [",".join(header)] + [",".join(f"{v:.10g}" for v in row) for row in data]
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path


class _Progress:
    """One line per step on stderr: ``[3/9] simulating ... (1.2 s)``."""

    def __init__(self, total: int, stream=None, enabled: bool = True) -> None:
        self.total, self.k, self.t0 = total, 0, time.perf_counter()
        self.stream = stream or sys.stderr
        self.enabled = enabled

    def __call__(self, what: str) -> None:
        self.k += 1
        if self.enabled:
            dt = time.perf_counter() - self.t0
            print(f"[{self.k}/{self.total}] {what} ({dt:.1f} s)", file=self.stream, flush=True)


#: Turbulent flights per configuration in the report's flight Monte Carlo: enough for
#: the paired GMS effect on the peak load factor to be told from none (issue 22).
FLIGHTS = 200


@one_blas_thread
def reproduce(
    out: str | Path = "results",
    params: ParameterSet | None = None,
    *,
    calibrated: bool = False,
    progress: bool | Callable[[str], None] = True,
    flight: bool = True,
    flights: int = FLIGHTS,
) -> Reproduction:
    """Regenerate Figs. 12-18 and Table 1 with a comparison and a report.

    Parameters
    ----------
    out : path
        Folder for the figures (PNG, SVG), their data (CSV), ``comparison.json``,
        ``calibration.toml``, ``report.md`` and ``report.html``.
    params : ParameterSet, optional
        Starting parameters (default: Table 2 and the assumed values).
    calibrated : bool
        ``True`` when ``params`` already holds the calibrated values (from
        ``gustwing calibrate``): skip the fit and use them as they are.
    progress : bool or callable
        Print one line per step on stderr, or call this with each step's name.
    flight : bool
        Also fly the UAV through gusts and turbulence with and without GMS (see
        :mod:`gustwing.experiments._flight`; about two minutes), flap and glide
        (:mod:`~gustwing.experiments._intermittent`) and compare the designed
        controllers with the paper's local law
        (:mod:`~gustwing.experiments._control`; about a minute and a half).
    flights : int
        Turbulent flights per configuration in its Monte Carlo.
    """
    t0 = time.perf_counter()
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    step = (
        progress if callable(progress) else _Progress(35 if flight else 10, enabled=bool(progress))
    )
    ps = params or default_parameters()
    cal = None
    if not calibrated:
        step("calibrating the parameters the paper leaves out")
        cal = calibrate(ps)
        ps = cal.params
        atomic_write_text(folder / "calibration.toml", cal.to_toml())
    else:
        step("using the given calibrated parameters")
    files: list[Path] = []
    step("simulating the feathers (Figs. 12-14)")
    runs = [feather_response(ps, f, w) for f, w in FEATHER_CASES]
    for (stem, _), out_name in zip(FIGURES[:3], FEATHER_OUTPUTS, strict=True):
        k = FEATHER_OUTPUTS.index(out_name)
        files += figs.save_figure(figs.feather_figure(runs, out_name), folder, stem)
        files.append(
            _csv(
                folder / f"{stem}.csv",
                ["t"] + [f"{r.feather}_{r.gust:g}ms" for r in runs],
                [runs[0].t] + [r.y[:, k] for r in runs],
            )
        )
    step("simulating the wing with and without GMS (Fig. 15, Table 1)")
    wings = [wing_response(ps, 25.0, gms=False), wing_response(ps, 25.0, gms=True)]
    files += figs.save_figure(figs.wing_figure(wings), folder, "fig15_wing")
    files.append(
        _csv(
            folder / "fig15_wing.csv",
            ["t", "z_without_gms", "z_with_gms", "force_without_gms", "force_with_gms"],
            [wings[0].t, wings[0].z, wings[1].z, wings[0].force, wings[1].force],
        )
    )
    step("linearising: gust on feather 2 -> force on its flap (Figs. 16-18)")
    ch = linear_channel(ps)
    step("drawing the pole-zero map, Bode plot and step response")
    files += figs.save_figure(figs.pole_zero_figure(ch), folder, "fig16_pzmap")
    pz = np.concatenate([ch.poles, ch.zeros])
    kind = np.concatenate([np.zeros(ch.poles.size), np.ones(ch.zeros.size)])
    files.append(
        _csv(folder / "fig16_pzmap.csv", ["is_zero", "real", "imag"], [kind, pz.real, pz.imag])
    )
    files += figs.save_figure(figs.bode_figure(ch), folder, "fig17_bode")
    files.append(ch.bode.to_csv(folder / "fig17_bode.csv"))
    files += figs.save_figure(figs.step_figure(ch), folder, "fig18_step")
    files.append(_csv(folder / "fig18_step.csv", ["t", "force"], [ch.step.t, ch.step.y]))
    step("physical gust loads: 25 m/s step and CS-25 1-cosine, without and with GMS")
    phys = physical_runs(ps)
    files += figs.save_figure(figs.physical_figure(phys), folder, "physical_loads")
    cols, head = [phys[0].t], ["t"]
    for r in phys:
        tag = f"{'with' if r.gms else 'without'}_gms_{r.case.split()[0].lower()}"
        cols += [r.z, r.force]
        head += [f"z_{tag}", f"force_{tag}"]
    files.append(_csv(folder / "physical_loads.csv", head, cols))
    study = inter = ctrl = None
    figures = list(FIGURES)
    if flight:
        study = flight_study(ps, folder, flights=flights, step=step)
        files += figs.save_figure(figs.flight_figure(study), folder, FLIGHT_FIGURE[0])
        files.append(study.to_csv(folder / f"{FLIGHT_FIGURE[0]}.csv"))
        figures.append(FLIGHT_FIGURE)
        inter = intermittent_study(ps, step=step)
        for (stem, _), fig in zip(
            INTERMITTENT_FIGURES,
            (figs.intermittent_figure(inter), figs.wingbeat_figure(inter)),
            strict=True,
        ):
            files += figs.save_figure(fig, folder, stem)
        files.append(inter.to_csv(folder / f"{INTERMITTENT_FIGURES[0][0]}.csv"))
        figures += INTERMITTENT_FIGURES
        ctrl = control_study(ps, step=step)
        files += figs.save_figure(figs.control_figure(ctrl), folder, CONTROL_FIGURE[0])
        files.append(ctrl.to_csv(folder / f"{CONTROL_FIGURE[0]}.csv"))
        figures.append(CONTROL_FIGURE)
    step("counting the states of the models")
    n_states = {n: len(builtin(n, ps).build().states) for n in ("feather", "gms", "wing-gms")}
    step("comparing with the paper")
    rows = compare(ps, runs, wings, ch, n_states)
    atomic_write_text(
        folder / "comparison.json", json.dumps([r.to_dict() for r in rows], indent=1) + "\n"
    )
    files.append(folder / "comparison.json")
    step("writing report.md and report.html")
    if cal:
        calib = {n: (v, ps.get(n).unit, cal.fitted_to[n]) for n, v in cal.values.items()}
    else:  # values from a calibration file: its descriptions name the targets
        calib = {
            n: (ps[n], ps.get(n).unit, (ps.get(n).description.removeprefix("fitted to "),))
            for n in ps
            if ps.get(n).source == "calibrated"
        }
    elapsed = time.perf_counter() - t0
    atomic_write_text(
        folder / "report.md",
        report_markdown(rows, calib, figures, elapsed, phys, study, inter, ctrl),
    )
    atomic_write_text(
        folder / "report.html",
        report_html(rows, calib, figures, folder, elapsed, phys, study, inter, ctrl),
    )
    files += [folder / "report.md", folder / "report.html"]
    if cal:
        files.append(folder / "calibration.toml")
    step(f"done: {folder / 'report.html'}")
    return Reproduction(
        tuple(rows),
        tuple(phys),
        study,
        inter,
        cal,
        ps,
        tuple(files),
        time.perf_counter() - t0,
        ctrl,
    )
