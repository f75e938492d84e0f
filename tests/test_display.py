"""Notebook display: every object that Jupyter shows renders (without a notebook:
its ``_repr_*_`` methods), nothing imports Matplotlib before a notebook asks; and
the example notebook runs headless with every rich output there."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from gustwing.analysis import analyze, frequency_response, step_response
from gustwing.bondgraph import load_model
from gustwing.examples import EXAMPLES_DIR, mass_spring_damper
from gustwing.simulate import simulate

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs" / "examples" / "quickstart.ipynb"


@pytest.fixture(scope="module")
def msd():
    return load_model(EXAMPLES_DIR / "mass_spring_damper.toml")


def test_bond_graphs_draw_themselves(msd) -> None:
    svg = msd._repr_svg_()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    # a graph still being assembled draws too, without causality
    bg = mass_spring_damper()
    assert "<svg" in bg._repr_svg_()
    bg.add("X", "C", value=1.0)  # left unconnected: it does not build
    assert "not built" in bg._repr_svg_()


def test_a_state_space_shows_its_names_poles_and_equations(msd) -> None:
    ss = msd.statespace()
    html = ss._repr_html_()
    assert "2 states" in html and "<code>F</code>" in html and "poles (2, 1 distinct)" in html
    tex = ss._repr_latex_()
    assert tex.startswith("$") and r"\frac{d}{dt}" in tex and "bmatrix" in tex
    assert r"\mathrm{M.p}" in tex and r"\frac{d}{dt}" in html  # the HTML carries it too


def test_a_large_state_space_shows_no_equations() -> None:
    from gustwing.models import builtin

    ss = builtin("wing-gms").build().statespace()
    assert ss._repr_latex_() is None
    html = ss._repr_html_()
    assert "134 states" in html and "and 122 more" in html and "×15" in html


def test_results_summarise_themselves_with_their_plot(msd) -> None:
    ss = msd.statespace()
    for obj, words in (
        (simulate(msd, {"F": "step:1"}, t_end=5.0, dt=0.01), "501 samples"),
        (step_response(ss, "F", "x"), "settling time"),
        (frequency_response(ss, "F", "x"), "phase margin"),
        (analyze(ss, "F", "x"), "DC gain"),
    ):
        html = obj._repr_html_()
        assert words in html, type(obj).__name__
        assert "data:image/png;base64," in html, type(obj).__name__


def test_nothing_draws_at_import() -> None:
    code = (
        "import sys, gustwing, gustwing.bondgraph, gustwing.simulate, gustwing.analysis, "
        "gustwing.control, gustwing.fmi, gustwing.flight, gustwing.sweep, gustwing.experiments"
        "\nprint('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.slow
def test_the_example_notebook_runs_and_shows_everything() -> None:
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    # kept in git without outputs
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code")
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3").execute()
    code = [c for c in nb.cells if c.cell_type == "code"]
    for c in code:
        assert not [o for o in c.outputs if o.output_type == "error"], c.source
    kinds = [
        {k for o in c.outputs if o.output_type == "execute_result" for k in o.get("data", {})}
        for c in code
    ]
    assert "image/svg+xml" in kinds[0]  # the bond graph
    assert {"text/html", "text/latex"} <= kinds[1]  # the state space
    for k in kinds[2:]:
        assert "text/html" in k
    fig16 = next(o for o in code[-1].outputs if o.output_type == "execute_result")
    assert "poles (134, 17 distinct)" in fig16["data"]["text/html"]
    assert "data:image/png;base64," in fig16["data"]["text/html"]


def test_designs_sweeps_and_the_reproduction_summarise_themselves(tmp_path) -> None:
    from gustwing.control import local, plant
    from gustwing.experiments._compare import Row
    from gustwing.experiments._reproduce import Reproduction
    from gustwing.models import builtin, default_parameters
    from gustwing.sweep._run import SweepResult

    ss = builtin("feather", default_parameters().updated({"K_ctl": 0.0})).build().statespace()
    p = plant(
        ss,
        disturbances=["gust"],
        controls=["i_cmd"],
        measurements=["V_ctl"],
        performance=["theta"],
        noise=0.01,
    )
    html = local(p, gain=0.05)._repr_html_()
    assert "local design" in html and "disk margin" in html and "i_cmd" in html
    summary = {
        "count": 2,
        "complete": True,
        "outputs": {"theta": {"peak": {"mean": 0.1, "std": 0.01, "max": 0.11}}},
    }
    html = SweepResult(tmp_path, 2, 2, 0, 1.5, summary)._repr_html_()
    assert "cases" in html and "theta" in html and "0.11" in html
    rows = (
        Row("a", "force", "N", 8.1, 8.1, "calibrated", ""),
        Row("b", "angle", "rad", 1.0, 1.5, "predicted", "off"),
    )
    rep = Reproduction(rows, (), None, None, None, default_parameters(), (), 1.0)
    html = rep._repr_html_()
    assert "1 of 1 calibrated numbers" in html and "<td>b</td>" in html
