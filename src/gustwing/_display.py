"""Rich display in notebooks: the pieces the ``_repr_*_`` methods share.

Jupyter calls ``_repr_html_``, ``_repr_svg_`` or ``_repr_latex_`` when an object
is the value of a cell; nothing here runs otherwise, and Matplotlib is imported
only when a figure is drawn (``import gustwing`` stays free of it).
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Iterable, Sequence
from typing import Any

__all__ = ["figure_html", "html_block", "html_table", "names_html", "roots_html"]

#: Names listed before the rest is counted
NAMES_SHOWN = 12


def esc(x: Any) -> str:
    return html.escape(str(x))


def html_table(head: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A small HTML table (every cell escaped)."""
    out = ["<table><thead><tr>"]
    out += [f"<th>{esc(h)}</th>" for h in head]
    out.append("</tr></thead><tbody>")
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in r) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def names_html(label: str, names: Sequence[str]) -> str:
    """``label (n): a, b, c, ... and k more``."""
    shown = ", ".join(f"<code>{esc(n)}</code>" for n in names[:NAMES_SHOWN])
    more = f" … and {len(names) - NAMES_SHOWN} more" if len(names) > NAMES_SHOWN else ""
    return f"<p><b>{esc(label)} ({len(names)})</b>: {shown or 'none'}{more}</p>"


def roots_html(table) -> str:
    """A :class:`~gustwing._roots.RootTable`: its headline and rows."""
    from ._roots import SHOWN

    shown = 2 * SHOWN.get(table.kind, 12)  # a notebook has room for more
    head = "".join(f"<li>{esc(h)}</li>" for h in table.headline())
    rows = [
        [
            r.value(),
            f"×{r.multiplicity}" if r.multiplicity > 1 else "",
            f"{r.wn:.4g}",
            f"{r.zeta:.3g}",
            r.time_text(table.kind),
        ]
        for r in table.rows[:shown]
    ]
    more = len(table.rows) - shown
    tail = f"<p>… {more} more distinct {esc(table.kind)}</p>" if more > 0 else ""
    return (
        f"<p><b>{esc(table.kind)} ({table.count}, {len(table.rows)} distinct)</b></p>"
        f"<ul>{head}</ul>" + html_table(["value [1/s]", "", "wn [rad/s]", "zeta", ""], rows) + tail
    )


def figure_html(fig) -> str:
    """A Matplotlib figure as an inline PNG ``<img>`` (no file)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    data = base64.b64encode(buf.getvalue()).decode("ascii")
    return f"<img alt='plot' src='data:image/png;base64,{data}'>"


def html_block(title: str, *parts: str) -> str:
    """The frame every summary uses: a heading and its parts."""
    return f"<div class='gustwing'><p><b>{esc(title)}</b></p>" + "".join(parts) + "</div>"


def new_axes(w: float = 6.5, h: float = 3.2):
    """A figure and axes without pyplot (the library never shows a window)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h))
    return fig, fig.add_subplot(1, 1, 1)
