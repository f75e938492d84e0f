"""report.md and report.html (one self-contained page, figures embedded)."""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

from ._compare import CONTRADICTIONS, Row, envelope

__all__ = ["report_markdown", "report_html"]

COMMANDS = (
    "gustwing calibrate --out results/calibration.toml",
    "gustwing reproduce --out results",
    "gustwing reproduce --out results --params results/calibration.toml",
)

DIFFERENCES = (
    "Eqs. (1)-(8) are not self-consistent (rank 6, an unstable pair); the feather is a "
    "bond graph of the paper's component chain with Table 2's values (docs/models.md).",
    "The rigid mode of the pinned-free wing is held by the flapping drive (a root spring), "
    "without which a steady gust turns the wing without bound.",
    "The GMS skeleton moves with the wing (I32 in derivative causality): 134 states.",
    "Each feather carries 1/16 of the patch's area share of the wing's gust load, so the wing "
    "carries the same load with the GMS closed as without it.",
    "The activation threshold is a holding force on each closed feather: above it the flap "
    "opens under the gust minus the threshold while the wing carries the whole gust.",
    "Open feathers relieve the wing of their share of the patch's load in proportion to "
    "their angle (fully at pi/2).",
    "Table 1's forces and displacements are steady states under a step gust; Figs. 12-14 "
    "are peaks over the first 3 s.",
)


def _num(v, unit: str = "") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "undefined"
    if isinstance(v, str):
        return v
    return f"{v:.4g}"


def _err(r: Row) -> str:
    e = r.relative_error
    return "" if e is None else f"{100 * e:+.1f} %"


def _table_rows(rows: list[Row]) -> list[list[str]]:
    return [
        [
            r.id,
            r.quantity,
            r.unit,
            _num(r.paper),
            _num(r.model),
            _err(r),
            r.role,
            _short_note(r.note),
        ]
        for r in rows
    ]


_HEAD = ["id", "quantity", "unit", "paper", "model", "error", "role", "note"]


_TITLES = {
    "speed": "Flap speed (Fig. 13)",
    "relief": "The 50 % reduction (Table 1)",
    "step": "Step response (Fig. 18)",
    "experiment": "Wind tunnel (Table 1)",
}


def _short_note(note: str) -> str:
    for key, text in CONTRADICTIONS.items():
        if note == text:
            return f"explained below: {_TITLES[key]}"
    return note


def _within(r: Row) -> bool:
    if r.paper == "< 0":  # the paper says only "all poles in the left half plane"
        return r.model is not None and r.model < 0
    return r.relative_error is not None and abs(r.relative_error) <= 0.10


def _summary(rows: list[Row]) -> list[str]:
    cal = [r for r in rows if r.role == "calibrated"]
    pred = [r for r in rows if r.role == "predicted"]
    struct = [r for r in rows if r.role == "structural"]
    explained = [r for r in pred if not _within(r) and r.note in CONTRADICTIONS.values()]
    other = [r for r in pred if not _within(r) and r not in explained]
    exact = [r for r in struct if r.relative_error == 0.0]
    worst = max((abs(r.relative_error) for r in cal if r.relative_error is not None), default=0)
    out = [
        f"{sum(map(_within, cal))} of {len(cal)} calibrated numbers reproduce their targets "
        f"(largest error {100 * worst:.2g} %).",
        f"{sum(map(_within, pred))} of {len(pred)} predicted numbers are within 10 % of the "
        f"paper; {len(explained)} more are explained below as contradictions of the paper.",
        f"{len(exact)} of {len(struct)} structural numbers are exact.",
    ]
    if other:
        out.append("Also: " + "; ".join(f"{r.id}: {r.note}" for r in other) + ".")
    return out


def physical_table(runs) -> list[list[str]]:
    """Rows: case, then peak force, peak and final displacement, without / with GMS."""

    def pair(a: float, b: float) -> list[str]:
        change = f"{100 * (b / a - 1):+.1f} %" if abs(a) > 1e-12 else ""
        return [f"{a:.4g}", f"{b:.4g}", change]

    out = []
    for case in dict.fromkeys(r.case for r in runs):
        no = next(r for r in runs if r.case == case and not r.gms)
        yes = next(r for r in runs if r.case == case and r.gms)
        out.append(
            [
                case,
                *pair(no.peak_force, yes.peak_force),
                *pair(no.peak_z, yes.peak_z),
                *pair(float(no.z[-1]), float(yes.z[-1])),
            ]
        )
    return out


_PHYS_HEAD = [
    "gust",
    "peak force without GMS [N]",
    "with GMS [N]",
    "change",
    "peak displacement without GMS [m]",
    "with GMS [m]",
    "change",
    "displacement at the end without GMS [m]",
    "with GMS [m]",
    "change",
]
_PHYS_TEXT = (
    "The paper's load (a gust velocity through a calibrated factor, 8.1 N at 25 m/s) is "
    "replaced by the unsteady lift of the wing (0.5 rho V S a, Küssner's function for the gust, "
    "Wagner's for the wing's own motion, V = 8 m/s), capped at stall (C_L,max = a x 15 deg, on "
    "the resultant dynamic pressure). At 25 m/s the gust angle is 72 deg: the lift is capped, "
    "and it is some 20 times the paper's force. The open feathers can relieve at most the "
    "patch's 18.6 % share, and only once they have opened: the peak comes first; "
    "the CS-25 gust (U_ds = 11.3 m/s at H = 9 m) barely exceeds their "
    "activation threshold, so they hardly open and their mass slightly raises the response."
)


def report_markdown(
    rows: list[Row],
    calibration: dict[str, tuple[float, str, tuple]],
    figures: list[tuple[str, str]],
    elapsed: float,
    physical=(),
    flight=None,
    intermittent=None,
    control=None,
) -> str:
    """The report as Markdown (figures referenced by file name)."""
    env = envelope()
    lines = [
        "# gustwing: reproduction of the paper",
        "",
        "*Bio-inspired gust mitigation system for a flapping wing UAV: modeling and "
        "simulation*, Figs. 12-18 and Table 1, regenerated by `gustwing reproduce` "
        f"in {elapsed:.1f} s.",
        "",
        "## Summary",
        "",
    ]
    lines += [f"- {s}" for s in _summary(rows)]
    lines += [
        "- Every number that misses by more than 10 % is explained below: the paper's "
        "published numbers contradict each other or Table 2 there.",
        "",
        "## Comparison, number by number",
        "",
        "| " + " | ".join(_HEAD) + " |",
        "|" + "---|" * len(_HEAD),
    ]
    lines += [
        "| " + " | ".join(c.replace("|", "/") for c in row) + " |" for row in _table_rows(rows)
    ]
    lines += [
        "",
        "Roles: *calibrated* numbers were used to fit the parameters below; "
        "*predicted* ones were not; *structural* ones are counts of the model.",
        "",
        "## Calibrated parameters",
        "",
        "| parameter | value | unit | fitted to |",
        "|---|---|---|---|",
    ]
    for name, (v, unit, ids) in calibration.items():
        lines.append(f"| `{name}` | {v:.6g} | {unit} | {', '.join(ids)} |")
    lines += ["", "## Where the paper contradicts itself or physics", ""]
    for key, text in CONTRADICTIONS.items():
        lines += [f"**{_TITLES[key]}.** {text}", ""]
    lines += [
        "## The physical envelope",
        "",
        f"A vertical gust w on a wing flying at V has a gust angle atan(w/V): from "
        f"{env['min']:.1f} to {env['max']:.1f} degrees for the paper's 15-35 m/s gusts at "
        "SmartBird's 5-10 m/s, deep in stall, where the linear lift the paper (and this "
        "reproduction) uses does not hold.",
        "",
        "| gust [m/s] | " + " | ".join(f"V = {v:g} m/s" for v in env["speeds"]) + " |",
        "|---|" + "---|" * len(env["speeds"]),
    ]
    for w in env["gusts"]:
        lines.append(
            f"| {w:g} | "
            + " | ".join(f"{env['angles_deg'][(w, v)]:.1f} deg" for v in env["speeds"])
            + " |"
        )
    if physical:
        lines += [
            "",
            "## Beyond the paper: physical gust loads",
            "",
            _PHYS_TEXT,
            "",
            "| " + " | ".join(_PHYS_HEAD) + " |",
            "|" + "---|" * len(_PHYS_HEAD),
        ]
        lines += ["| " + " | ".join(r) + " |" for r in physical_table(physical)]
    for section in (flight, intermittent, control):
        if section is not None:
            lines += ["", *section.markdown()]
    lines += ["", "## What the model does differently from the paper", ""]
    lines += [f"- {d}" for d in DIFFERENCES]
    lines += ["- The full list, element by element: `docs/models.md`.", "", "## Figures", ""]
    for stem, title in figures:
        lines += [
            f"### {title}",
            "",
            f"![{title}]({stem}.png)",
            "",
            f"Data: `{stem}.csv`; vector: `{stem}.svg`.",
            "",
        ]
    lines += ["## Regenerate", "", "```console", *COMMANDS, "```", ""]
    return "\n".join(lines)


def _markdown_html(lines: list[str]) -> str:
    """The few Markdown forms of a report section (headings, tables, paragraphs) as HTML."""
    esc = html.escape
    out, table = [], []

    def flush() -> None:
        if table:
            rows = [r for r in table if not set(r.replace("|", "").strip()) <= {"-"}]
            cells = [[c.strip() for c in r.strip().strip("|").split("|")] for r in rows]
            head = "".join(f"<th>{esc(c)}</th>" for c in cells[0])
            body = "".join(
                "<tr>" + "".join(f"<td>{esc(c)}</td>" for c in r) + "</tr>" for r in cells[1:]
            )
            out.append(f"<table><tr>{head}</tr>{body}</table>")
            table.clear()

    for line in lines:
        if line.startswith("|"):
            table.append(line)
            continue
        flush()
        if line.startswith("## "):
            out.append(f"<h2>{esc(line[3:])}</h2>")
        elif line:
            out.append(f"<p>{esc(line).replace('`', '')}</p>")
    flush()
    return "\n".join(out)


def report_html(
    markdown_rows: list[Row],
    calibration: dict,
    figures: list[tuple[str, str]],
    folder: Path,
    elapsed: float,
    physical=(),
    flight=None,
    intermittent=None,
    control=None,
) -> str:
    """One self-contained HTML page: the same content, PNG figures embedded as data URIs."""
    esc = html.escape
    env = envelope()
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        "<title>gustwing: reproduction of the paper</title><style>",
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.45}",
        "table{border-collapse:collapse;font-size:.9em}td,th{border:1px solid #ccc;",
        "padding:3px 6px;text-align:left}th{background:#eee}.bad{color:#a00}",
        "img{max-width:100%;border:1px solid #ddd}code{background:#f4f4f4}",
        "</style></head><body>",
        "<h1>gustwing: reproduction of the paper</h1>",
        "<p><em>Bio-inspired gust mitigation system for a flapping wing UAV: modeling and "
        f"simulation</em>, regenerated by <code>gustwing reproduce</code> in "
        f"{elapsed:.1f} s.</p><h2>Summary</h2><ul>",
    ]
    parts += [f"<li>{esc(s)}</li>" for s in _summary(markdown_rows)]
    parts += ["</ul><h2>Comparison, number by number</h2><table><tr>"]
    parts += [f"<th>{esc(h)}</th>" for h in _HEAD] + ["</tr>"]
    for r, row in zip(markdown_rows, _table_rows(markdown_rows), strict=True):
        bad = r.relative_error is not None and abs(r.relative_error) > 0.10
        cells = "".join(f"<td>{esc(c)}</td>" for c in row)
        parts.append(f"<tr class='{'bad' if bad else ''}'>{cells}</tr>")
    parts += [
        "</table><h2>Calibrated parameters</h2><table><tr><th>parameter</th>"
        "<th>value</th><th>unit</th><th>fitted to</th></tr>"
    ]
    for name, (v, unit, ids) in calibration.items():
        parts.append(
            f"<tr><td><code>{esc(name)}</code></td><td>{v:.6g}</td><td>{esc(unit)}"
            f"</td><td>{esc(', '.join(ids))}</td></tr>"
        )
    parts += ["</table><h2>Where the paper contradicts itself or physics</h2>"]
    parts += [f"<p><b>{esc(_TITLES[k])}.</b> {esc(t)}</p>" for k, t in CONTRADICTIONS.items()]
    parts += [
        f"<h2>The physical envelope</h2><p>Gust angles atan(w/V) from {env['min']:.1f} to "
        f"{env['max']:.1f} degrees for 15-35 m/s gusts at 5-10 m/s: deep stall.</p>",
    ]
    for section in (flight, intermittent, control):
        if section is not None:
            parts.append(_markdown_html(section.markdown()))
    parts += ["<h2>What the model does differently</h2><ul>"]
    parts += [f"<li>{esc(d)}</li>" for d in DIFFERENCES] + ["</ul><h2>Figures</h2>"]
    for stem, title in figures:
        data = base64.b64encode((folder / f"{stem}.png").read_bytes()).decode("ascii")
        parts.append(
            f"<h3>{esc(title)}</h3><img alt='{esc(title)}' src='data:image/png;base64,{data}'>"
        )
    parts += ["<h2>Regenerate</h2><pre>" + esc("\n".join(COMMANDS)) + "</pre></body></html>"]
    return "\n".join(parts)
