"""Poles and zeros as tables: rounding's imaginary parts gone, repeats counted, the
slowest first, the headline right; the issue's `analyze` of the wing with its GMS
reads in about 30 lines and its JSON and CSV keep every pole."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gustwing.analysis import analyze
from gustwing.analysis._roots import root_table
from gustwing.cli import main
from gustwing.models import builtin


def test_rounding_noise_is_real_and_repeats_are_counted() -> None:
    v = np.array(
        [-3160.04 + 1.37838e-12j, -3160.04 - 1.37838e-12j]
        + [-1.60977 + 7.20779j, -1.60977 - 7.20779j] * 15
        + [-0.4 + 14.1365j, -0.4 - 14.1365j, 0.0, 2.0]
    )
    t = root_table(v)
    assert t.count == v.size
    values = [(r.real, r.imag, r.multiplicity) for r in t.rows]
    assert values[0] == (2.0, 0.0, 1)  # the unstable one first
    assert (0.0, 0.0, 1) in values  # an integrator
    pair = next(r for r in t.rows if r.imag == pytest.approx(7.20779))
    assert pair.multiplicity == 15 and pair.zeta == pytest.approx(1.60977 / abs(v[2]))
    assert pair.time == pytest.approx(2 * math.pi / 7.20779)
    real = next(r for r in t.rows if r.real == pytest.approx(-3160.04))
    assert real.imag == 0.0 and real.multiplicity == 2 and real.time == pytest.approx(1 / 3160.04)
    head = t.headline()
    assert head[0].startswith("slowest pole: -0.4 ± 14.1365j")
    assert "least damped pair: -0.4 ± 14.1365j" in head[1]
    assert head[2] == "on or right of the imaginary axis: 2, 0"
    assert "×15" in t.to_text()


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-1e4, -1e-2),
            st.floats(0, 1e3),
            st.integers(1, 5),
        ),
        min_size=1,
        max_size=8,
    )
)
def test_every_root_is_counted_once(roots) -> None:
    """Whatever the roots, the rows' multiplicities account for every one (a pair
    twice), and the rows run from the largest real part down."""
    vals = []
    for re, im, m in roots:
        im = 0.0 if im < 1e-3 else im
        vals += [complex(re, im)] * m + ([complex(re, -im)] * m if im else [])
    t = root_table(np.array(vals))
    assert sum(r.multiplicity * (2 if r.imag else 1) for r in t.rows) == len(vals)
    reals = [r.real for r in t.rows]
    assert reals == sorted(reals, reverse=True)


def test_zero_notes() -> None:
    t = root_table(np.array([1e-13, -5.0, 7.8]), "zeros")
    head = " ".join(t.headline())
    assert "a zero at the origin (×1)" in head and "non-minimum phase): 7.8" in head


def test_the_issue_s_analyze_reads_in_about_30_lines(tmp_path, capsys) -> None:
    csv_path = tmp_path / "poles.csv"
    argv = ["analyze", "wing-gms", "--input", "feather2.gust", "--output", "feather2.F_flap"]
    assert main([*argv, "--poles", str(csv_path)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert 25 <= len(lines) <= 50, len(lines)
    assert max(len(x) for x in lines) < 120
    assert "poles (134, 17 distinct):" in out and "×15" in out
    assert "1.37838e-12" not in out and "e-12j" not in out
    assert "slowest pole:" in out and "least damped pair:" in out
    assert "a zero at the origin" in out
    # the CSV and the JSON keep every pole
    with csv_path.open() as fh:
        rows = [r for r in csv.DictReader(fh) if r["kind"] == "pole"]
    n = sum(int(r["multiplicity"]) * (2 if float(r["imag"]) else 1) for r in rows)
    assert n == 134
    assert main([*argv, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["poles"]) == 134 and d["pole_table"]["count"] == 134
    ss = builtin("wing-gms").build().statespace()
    rep = analyze(ss, "feather2.gust", "feather2.F_flap")
    assert rep.pole_table.rows[0].real == pytest.approx(-0.4, rel=1e-6)


def test_modes_group_by_the_same_rule(capsys) -> None:
    assert main(["modes", "uav"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].startswith("slowest pole:")
    assert "least damped pair" in out
