"""Every user mistake: exit code 2 and one ``error:`` line naming the culprit."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import gustwing
from gustwing.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _models import MSD, variant  # noqa: E402

GOOD = MSD


CASES = {
    "toml-syntax": ('name = "x\nbonds = [', ["TOML does not parse"]),
    "unknown-kind": (
        variant('kind = "R", value = 0.5', 'kind = "Q", value = 0.5'),
        ["element 'B'", "unknown kind 'Q'", "Se Sf MSe"],
    ),
    "missing-element": (
        variant('["J", "B"]', '["J", "Bx"]'),
        ["bond 3 (J -> Bx)", "'Bx' does not exist"],
    ),
    "no-bond": (
        variant('["J", "B"]]', "]").replace('["J", "K"], ', '["J", "K"]'),
        ["element 'B'", "has no bond"],
    ),
    "too-many-bonds": (
        variant('["J", "B"]]', '["J", "B"], ["B", "K"]]'),
        ["element 'K'", "exactly one bond", "found 2"],
    ),
    "missing-value": (
        variant('B = { kind = "R", value = 0.5 }', 'B = { kind = "R" }'),
        ["element 'B'", "exactly one of value", "found none"],
    ),
    "nonfinite-value": (
        variant("value = 0.25", "value = inf"),
        ["element 'K' value", "finite", "inf"],
    ),
    "nan-parameter": (variant("m = 2.0", "m = nan"), ["parameter 'm'", "finite"]),
    "inertance-zero": (
        variant('value = "m"', "value = 0.0"),
        ["element 'M' value", "inertance", "> 0", "found 0"],
    ),
    "compliance-negative": (
        variant("value = 0.25", "value = -0.25"),
        ["element 'K' value", "compliance", "found -0.25"],
    ),
    "resistance-negative": (
        variant("value = 0.5", "value = -1.0"),
        ["element 'B' value", "resistance", ">= 0", "found -1"],
    ),
    "unknown-parameter": (
        variant('value = "m"', 'value = "mass"'),
        ["element 'M' value", "unknown parameter 'mass'", "m"],
    ),
    "bad-output": (variant('x = "K.q"', 'x = "Kx.q"'), ["output 'x'", "unknown name 'Kx.q'"]),
    "bad-output-var": (variant('x = "K.q"', 'x = "K.p"'), ["output 'x'", ".p needs an I"]),
    "two-effort-sources": (
        """
name = "c"
bonds = [["S1", "N"], ["S2", "N"], ["N", "Cap"]]
[elements]
S1 = { kind = "Se", input = "u1" }
S2 = { kind = "Se", input = "u2" }
N = { kind = "0" }
Cap = { kind = "C", value = 1.0 }
""",
        ["causal conflict", "'S2'", "'N'", "'S1'"],
    ),
    "two-flow-sources": (
        """
name = "c"
bonds = [["S1", "J"], ["S2", "J"], ["J", "M"]]
[elements]
S1 = { kind = "Sf", input = "u1" }
S2 = { kind = "Sf", input = "u2" }
J = { kind = "1" }
M = { kind = "I", value = 1.0 }
""",
        ["causal conflict", "'S2'", "1-junction 'J'", "'S1'"],
    ),
    "ratio-zero": (
        """
name = "t"
bonds = [["F", "T"], ["T", "M"]]
[elements]
F = { kind = "Se", input = "F" }
T = { kind = "TF", ratio = 0 }
M = { kind = "I", value = 1.0 }
""",
        ["element 'T' ratio", "non-zero", "found 0"],
    ),
    "unknown-key": (
        variant('J = { kind = "1" }', 'J = { kind = "1", ratio = 2 }'),
        ["element 'J'", "key 'ratio' does not apply", "1-junction"],
    ),
    "unknown-top-key": ("nme = 1\n" + GOOD, ["unknown top-level key 'nme'"]),
    "bond-shape": (variant('["J", "B"]]', '["J"]]'), ["bond 3", "expected [tail, head]"]),
    "self-bond": (
        variant('["J", "B"]]', '["J", "B"], ["J", "J"]]'),
        ["bond 4 (J -> J)", "two different elements"],
    ),
    "bad-expression": (
        variant('F = { kind = "Se", input = "F" }', 'F = { kind = "MSe", expr = "2*(K.q" }'),
        ["element 'F' expr", "does not parse"],
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_model_file(case, tmp_path, capsys):
    text, needles = CASES[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(text)
    rc = main(["statespace", str(path)])
    out, err = capsys.readouterr()
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    assert str(path) in lines[0]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert out == ""


@pytest.mark.parametrize(
    "argv, needles",
    [
        (["statespace", "nope.toml"], ["nope.toml", "not found"]),
        (
            ["simulate", "{model}", "--t-end", "1", "--dt", "0.1", "--out", "{out}"],
            ["no signal given for input(s) F"],
        ),
        (
            [
                "simulate",
                "{model}",
                "--input",
                "F=stp:1",
                "--t-end",
                "1",
                "--dt",
                "0.1",
                "--out",
                "{out}",
            ],
            ["F", "stp"],
        ),
        (
            [
                "simulate",
                "{model}",
                "--input",
                "G=1",
                "--t-end",
                "1",
                "--dt",
                "0.1",
                "--out",
                "{out}",
            ],
            ["unknown input", "G"],
        ),
        (
            [
                "simulate",
                "{model}",
                "--input",
                "F",
                "--t-end",
                "1",
                "--dt",
                "0.1",
                "--out",
                "{out}",
            ],
            ["--input 'F'", "NAME=VALUE"],
        ),
        (
            [
                "simulate",
                "{model}",
                "--input",
                "F=1",
                "--t-end",
                "-1",
                "--dt",
                "0.1",
                "--out",
                "{out}",
            ],
            ["t_end"],
        ),
        (["analyze", "{model}", "--input", "F", "--output", "y"], ["unknown output 'y'", "x"]),
        (["draw", "{model}", "--out", "{tmp}/g.pdf"], ["g.pdf", ".svg or .png"]),
        (["statespace"], ["the following arguments are required: model"]),
        (["frobnicate"], ["invalid choice"]),
        (["statespace", "{model}", "--at", "Z=1"], ["--at"]),
    ],
)
def test_bad_command_line(argv, needles, tmp_path, capsys):
    model = tmp_path / "m.toml"
    model.write_text(GOOD)
    argv = [a.format(model=model, out=tmp_path / "o.csv", tmp=tmp_path) for a in argv]
    rc = main(argv)
    _, err = capsys.readouterr()
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert not (tmp_path / "o.csv").exists()


def test_no_traceback_through_python_m(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(variant("value = 0.25", "value = -0.25"))
    src = str(Path(gustwing.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": src}
    proc = subprocess.run(
        [sys.executable, "-m", "gustwing", "statespace", str(path)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: ") and "Traceback" not in proc.stderr
