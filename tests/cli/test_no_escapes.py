"""Arithmetic and odd values that once escaped as tracebacks (found by the fuzz campaign).

Each case is a command line with the files it reads; each must end with exit 2
and one ``error:`` line that names the element, parameter or key at fault
(or, where noted, exit 0 with nothing on stderr).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import pytest

from gustwing.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _models import MSD, variant  # noqa: E402

MOTOR = """
name = "motor"
bonds = [["V", "E"], ["E", "Ra"], ["E", "La"], ["E", "K"], ["K", "W"], ["W", "Jm"], ["W", "b"]]
[elements]
V = { kind = "Se", input = "V" }
E = { kind = "1" }
Ra = { kind = "R", value = 1.2 }
La = { kind = "I", value = 0.05 }
K = { kind = "GY", ratio = 0.08 }
W = { kind = "1" }
Jm = { kind = "I", value = 2e-4 }
b = { kind = "R", value = 1e-4 }
[outputs]
w = "W.f"
"""
R_ON_ZERO_JUNCTION = """
name = "r0"
bonds = [["S", "N"], ["N", "B"], ["N", "M"]]
[elements]
S = { kind = "Se", input = "u" }
N = { kind = "0" }
B = { kind = "R", value = 0.0 }
M = { kind = "I", value = 1.0 }
"""
CELL = """
name = "cell"
bonds = [["S", "K"], ["S", "V"], ["V", "M"]]
[parameters]
m = 1.0
[elements]
S = { kind = "0" }
K = { kind = "C", value = 0.01 }
V = { kind = "1" }
M = { kind = "I", value = "m" }
[ports]
left = "S"
"""
HUGE_INT = "1" + "0" * 400  # a TOML integer no double holds


msd = variant  # the mass-spring-damper with one line changed


def motor(old: str, new: str) -> str:
    assert old in MOTOR
    return MOTOR.replace(old, new)


def chain(component: str) -> str:
    return (
        'name = "c"\nbonds = [["F", "cell.left"]]\n[elements]\nF = { kind = "Se", input = "F" }\n'
        f"[components.cell]\n{component}\n"
    )


SIM = ["--t-end", "1", "--dt", "0.1", "--out", "o.csv"]
GUST = ["--t-end", "1", "--dt", "0.01", "--out", "g.csv"]

# name: (files, argv, needles of the one error line)
CASES: dict[str, tuple[dict[str, str | bytes], list[str], list[str]]] = {
    # a subnormal value has no finite reciprocal (float ** -1 raised OverflowError)
    **{
        f"subnormal-compliance-{cmd[0]}": (
            {"m.toml": msd("value = 0.25", "value = 1e-320")},
            [*cmd[:1], "m.toml", *cmd[1:]],
            ["element 'K' value 1e-320", "the coefficient 1/K overflows"],
        )
        for cmd in (
            ["statespace"],
            ["equations"],
            ["equations", "--latex"],
            ["simulate", "--input", "F=1", *SIM],
        )
    },
    "subnormal-parameter": (
        {"m.toml": msd("m = 2.0", "m = 5e-324")},
        ["statespace", "m.toml"],
        ["element 'M' value 5e-324", "1/M overflows"],
    ),
    # float ** -1 of 0.0 raised ZeroDivisionError
    "zero-resistance-in-conductance": (
        {"m.toml": R_ON_ZERO_JUNCTION},
        ["statespace", "m.toml"],
        ["element 'B' value 0.0", "f = e/R", "divides by zero"],
    ),
    # finite coefficients whose product is not: the state space held inf, simulate wrote NaN
    "ratio-product-overflows": (
        {"m.toml": motor("ratio = 0.08", "ratio = 1e308")},
        ["statespace", "m.toml"],
        ["the state space overflows", "A[La.p, Jm.p]", "element 'K' (coefficient 1e+308)"],
    ),
    "ratio-product-overflows-simulate": (
        {"m.toml": motor("ratio = 0.08", "ratio = 1e308")},
        ["simulate", "m.toml", "--input", "V=1", *SIM],
        ["the state space overflows", "element 'K'"],
    ),
    "huge-entries-exact-simulation": (
        {"m.toml": motor("ratio = 0.08", "ratio = 1e200")},
        ["simulate", "m.toml", "--input", "V=1", *SIM],
        ["exact discretisation over dt = 0.1 s overflows", "A[La.p, Jm.p] = -5e+203"],
    ),
    "huge-entries-analysis": (
        {"m.toml": motor("ratio = 0.08", "ratio = 1e200")},
        ["analyze", "m.toml", "--input", "V", "--output", "w"],
        ["A[La.p, Jm.p] = -5e+203 is too large to analyse"],
    ),
    "tiny-compliance-analysis": (
        {"m.toml": msd("value = 0.25", "value = 1e-308")},
        ["analyze", "m.toml", "--input", "F", "--output", "x"],
        ["A[M.p, K.q] = -1e+308 is too large to analyse"],
    ),
    # a division by a constant 0 was left to the numeric path: an output of NaN and inf
    "output-divides-by-zero-parameter": (
        {},
        ["simulate", "feather", "--set", "flap_arm=0", "--input", "*=0", *SIM],
        ["output 'theta'", "divides by 'r_link * flap_arm' = 0"],
    ),
    # constant parts of an expression that overflow (NumPy warned, then inf coefficients)
    "modulation-overflows": (
        {"m.toml": msd('kind = "Se", input = "F"', 'kind = "MSe", expr = "1e200*1e200*M.f"')},
        ["statespace", "m.toml"],
        ["element 'F' expr", "overflows"],
    ),
    "modulation-function-overflows": (
        {"m.toml": msd('kind = "Se", input = "F"', 'kind = "MSe", expr = "exp(1000)*M.f"')},
        ["statespace", "m.toml"],
        ["element 'F' expr", "'exp(1000)' is inf"],
    ),
    # a name with a line break made the error line two lines
    "line-break-in-a-name": (
        {"m.toml": msd('["F", "J"]', '["F", "a\\nb"]')},
        ["statespace", "m.toml"],
        ["bond 0 (F -> a\\nb)", "'a\\nb' does not exist"],
    ),
    # NumPy took a second argument as its output array: TypeError
    "function-arity": (
        {"m.toml": msd("value = 0.25", 'value = "tanh(5e-3, 24)"')},
        ["statespace", "m.toml"],
        ["element 'K' value", "function 'tanh' takes 1 argument, found 2"],
    ),
    # a flat sum of 300 terms: RecursionError in the expression visitors
    "flat-sum-too-deep": (
        {"m.toml": msd('x = "K.q"', 'x = "' + " + ".join(["K.q"] * 300) + '"')},
        ["statespace", "m.toml"],
        ["output 'x'", "nested more than 200 levels deep", "balanced"],
    ),
    # TOML integers have no size limit: float() and math.isfinite() raised OverflowError
    "huge-int-parameter": (
        {"m.toml": msd("m = 2.0", f"m = {HUGE_INT}")},
        ["statespace", "m.toml"],
        ["parameter 'm'", "integer of 401 digits"],
    ),
    "huge-int-parameter-table": (
        {"m.toml": msd("m = 2.0", f"m = {{ value = {HUGE_INT} }}")},
        ["statespace", "m.toml"],
        ["parameter 'm'", "integer of 401 digits"],
    ),
    "huge-int-value": (
        {"m.toml": msd("value = 0.25", f"value = {HUGE_INT}")},
        ["statespace", "m.toml"],
        ["element 'K' value", "integer of 401 digits"],
    ),
    "huge-int-params-file": (
        {"m.toml": MSD, "p.toml": f"m = {HUGE_INT}\n"},
        ["statespace", "m.toml", "--params", "p.toml"],
        ["p.toml", "parameter 'm'", "finite number"],
    ),
    "huge-int-params-file-builtin": (
        {"p.toml": f"K_ctl = {{ value = {HUGE_INT} }}\n"},
        ["statespace", "feather", "--params", "p.toml"],
        ["p.toml", "parameter 'K_ctl'", "finite number"],
    ),
    "huge-int-component-parameter": (
        {
            "m.toml": chain(f'model = "cell.toml"\nparameters = {{ m = {HUGE_INT} }}'),
            "cell.toml": CELL,
        },
        ["statespace", "m.toml"],
        ["component 'cell' parameter 'm'", "integer of 401 digits"],
    ),
    "huge-copies": (
        {"m.toml": chain(f'model = "cell.toml"\ncopies = {HUGE_INT}'), "cell.toml": CELL},
        ["statespace", "m.toml"],
        ["component 'cell' copies", "at most 100000"],
    ),
    "huge-int-sweep-parameter": (
        {
            "s.toml": 'model = "feather"\nt_end = 0.05\ndt = 0.001\n[parameters]\n'
            f'K_ctl = {HUGE_INT}\n[inputs]\n"*" = 0\n[outputs]\nnames = ["F_flap"]\n'
        },
        ["sweep", "s.toml", "--out", "out", "--limit", "0", "--quiet"],
        ["s.toml", "parameters.K_ctl", "expected a number"],
    ),
    # a component's model must be a path: Path(False) raised TypeError, a NUL ValueError
    **{
        f"component-model-{name}": (
            {"m.toml": chain(f"model = {value}"), "cell.toml": CELL},
            ["statespace", "m.toml"],
            ["component 'cell' model", "expected the path of a model file"],
        )
        for name, value in (("bool", "false"), ("empty", '""'), ("nul", '"cell\\u0000.toml"'))
    },
    # a parameters file that is not UTF-8: UnicodeDecodeError
    "params-not-utf8": (
        {"m.toml": MSD, "p.toml": b"m = 2.0 # \xff\xfe\n"},
        ["statespace", "m.toml", "--params", "p.toml"],
        ["p.toml", "cannot read the parameters file"],
    ),
    "params-not-utf8-builtin": (
        {"p.toml": b"K_ctl = 0.1 # \xff\xfe\n"},
        ["statespace", "feather", "--params", "p.toml"],
        ["p.toml", "cannot read the parameters file"],
    ),
    # turbulence parameters whose ratios and counts overflow
    "turbulence-tiny-airspeed": (
        {},
        ["gust", "dryden:h=50,V=1e-320", *GUST],
        ["correlation time L/V", "1e-320"],
    ),
    "turbulence-huge-airspeed-filter": (
        {},
        ["gust", "von-karman:sigma=1.5,L=300,V=1e308", *GUST],
        ["forming filter cannot be discretised", "dt*V/L"],
    ),
    "turbulence-huge-airspeed-dryden": (
        {},
        ["gust", "dryden:h=50,V=1e154", *GUST],
        ["dt*V/L"],
    ),
    "turbulence-huge-duration": (
        {},
        ["gust", "dryden:h=50,V=10,duration=1e308", *GUST],
        ["samples (duration/dt", "more than"],
    ),
    "turbulence-subnormal-dt": (
        {},
        ["gust", "dryden:h=50,V=10,dt=1e-320", *GUST],
        ["samples (duration/dt", "more than"],
    ),
    "turbulence-huge-dt": (
        {},
        ["gust", "dryden:h=50,V=10,dt=1e308", *GUST],
        ["fewer than 2 samples"],
    ),
    "turbulence-huge-t0": (
        {},
        ["gust", "dryden:h=50,V=10,t0=1e308", *GUST],
        ["t0 = 1e+308 s", "2**53 steps"],
    ),
    "turbulence-tiny-length": (
        {},
        ["gust", "dryden:sigma=1.5,L=1e-320,V=10", *GUST],
        ["turbulence", "L = 1e-320 m"],
    ),
    "turbulence-huge-intensity": (
        {},
        ["gust", "dryden:sigma=1e308,L=300,V=10", *GUST],
        ["the dryden record overflows", "sigma = 1e+308"],
    ),
    "gust-grid-overflows": (
        {},
        ["gust", "step:amp=1", "--t-end", "1e308", "--dt", "0.01", "--out", "g.csv"],
        ["--t-end 1e+308 s at --dt 0.01 s", "t_end/dt overflows"],
    ),
    # matplotlib raised ValueError for an unknown format, and for axes near 1e308
    "gust-plot-format": (
        {},
        ["gust", "step:amp=1", *GUST, "--plot", "g.xyz"],
        ["--plot g.xyz", "unknown image format '.xyz'", "png"],
    ),
    "gust-plot-huge-values": (
        {},
        ["gust", "sharp-edged:U=1e308", *GUST, "--plot", "g.png"],
        ["--plot g.png", "too large to plot"],
    ),
    # brentq raised ValueError when the start values moved the target out of its bracket
    "calibrate-target-out-of-reach": (
        {},
        ["calibrate", "--out", "c.toml", "--set", "r_rigid=1e-9"],
        ["calibrate: cannot fit the root stiffness k_root", "never crosses zero"],
    ),
    "simulate-gust-huge-airspeed": (
        {},
        ["simulate", "wing", "--gust", "von-karman:sigma=1.5,L=300,V=1e308", *SIM],
        ["forming filter cannot be discretised"],
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_one_error_line(case: str, tmp_path: Path, capsys, monkeypatch) -> None:
    files, argv, needles = CASES[case]
    for name, body in files.items():
        path = tmp_path / name
        path.write_bytes(body) if isinstance(body, bytes) else path.write_text(body)
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning on the way is an escape too
        rc = main(argv)
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("error: "), err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


def test_the_error_names_the_file_once(tmp_path, capsys) -> None:
    path = tmp_path / "m.toml"
    path.write_text(msd("value = 0.25", 'value = "2*(1"'))
    assert main(["statespace", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count(str(path)) == 1, err


def test_a_wing_of_many_modes_builds(capsys) -> None:
    # its output z summed the modes flat: RecursionError from 500 modes on
    assert main(["statespace", "wing", "--modes", "500", "--json"]) == 0
    assert '"states"' in capsys.readouterr().out


@pytest.mark.slow
def test_calibrate_gives_up_bracketing_a_gain_that_does_nothing(tmp_path, capsys) -> None:
    # with K_amp = 0 the gain cannot move the force: the bracketing loop stepped K_ctl
    # up by 1.5 until it overflowed (minutes)
    rc = main(["calibrate", "--out", str(tmp_path / "c.toml"), "--set", "K_amp=0"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert "cannot fit the controller gain K_ctl" in err[0] and "40 steps" in err[0]


def test_equations_with_a_zero_gain(capsys) -> None:
    # K_amp = 0 dropped the amplifier's terms from the causal order, but SymPy still
    # read them: TypeError 'One' * 'NoneType'
    assert main(["equations", "feather", "--set", "K_amp=0"]) == 0
    assert "K_amp" in capsys.readouterr().out


# values that are legal and must stay quiet: no RuntimeWarning, no NaN in the output
QUIET: dict[str, tuple[dict[str, str], list[str]]] = {
    # SciPy's matrix_balance warned while casting its (unused) permutation
    "analyze-tiny-entry": (
        {"m.toml": msd("value = 0.25", "value = 1e300")},
        ["analyze", "m.toml", "--input", "F", "--output", "x"],
    ),
    # V (t - t0) overflowed to inf after a fast gust has passed: the value is 0, quietly
    "fast-one-minus-cosine": ({}, ["gust", "one-minus-cosine:H=9,V=1e308", *GUST]),
    "far-mil-discrete": ({}, ["gust", "mil-discrete:d=20,Vm=3,V=10,t0=1e308", *GUST]),
    # a zero record has no PSD to draw on log axes (matplotlib warned)
    "zero-record-plot": ({}, ["gust", "sharp-edged:U=2,t0=9", *GUST, "--plot", "g.png"]),
    # the rms of values near 1e200 squared them
    "large-record-rms": ({}, ["gust", "sharp-edged:U=1e200", *GUST]),
}


@pytest.mark.parametrize("case", sorted(QUIET))
def test_legal_extremes_stay_quiet(case: str, tmp_path: Path, capsys, monkeypatch) -> None:
    files, argv = QUIET[case]
    for name, body in files.items():
        (tmp_path / name).write_text(body)
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rc = main(argv)
    out, err = capsys.readouterr()
    assert rc == 0 and err == "", err
    for csv in tmp_path.glob("*.csv"):
        text = csv.read_text().lower()
        assert "nan" not in text and "inf" not in text, csv


@pytest.mark.parametrize("R", [1.0, 100.0, 1e6, 1e60, 1e200])
def test_a_resistor_loop_is_regular_whatever_its_units(R: float) -> None:
    # the loop test compared det(I - T) with max|entry|**n: a loop of 100-ohm resistors
    # was "singular", and large ones overflowed (a RuntimeWarning) on the way
    from gustwing.examples import resistor_loop

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ss = resistor_loop(R, 2 * R, 3 * R, 0.5).build().statespace()
    tau = (R * 2 * R / (3 * R) + 3 * R) * 0.5  # Thevenin
    assert ss.A[0, 0] == pytest.approx(-1.0 / tau, rel=1e-9)


def test_the_loop_test_still_finds_singular_loops() -> None:
    import numpy as np

    from gustwing.bondgraph._linear import _singular

    assert _singular(np.array([[1.0, -1.0], [-1.0, 1.0]]))  # loop gain 1
    assert _singular(np.array([[1.0, -1e60], [-1e-60, 1.0]]))  # the same, in other units
    assert _singular(np.array([[1.0, 0.0], [0.0, 0.0]]))
    assert not _singular(np.array([[1.0, -1e60], [1e-60, 1.0]]))
    assert not _singular(np.eye(3))
