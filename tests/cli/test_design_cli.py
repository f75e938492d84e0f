"""``gustwing design`` with every controller kind on wing-gms and uav, and
``gustwing simulate --controller``: the files written, the loop closed, and one
error line for each mistake. Every H-infinity ``design.json`` carries a ``gamma``
its closed loop on the plant it was synthesised on achieves (rebuilt here from the
file, issue 21: docs/control.md's uav command is ``_uav("hinf")``); where none is
achieved, one error line and no file."""

from __future__ import annotations

import csv
import json

import control as ct
import numpy as np
import pytest

from gustwing.cli import main
from gustwing.control import hinf_norm
from gustwing.control._loop import statespace_from_dict

FEATHER = ["feather", "--set", "K_ctl=0", "--disturbance", "gust", "--control", "i_cmd"]
FEATHER += ["--measure", "V_pzt", "--output", "theta", "--noise", "0.01"]


def _uav(kind: str) -> list[str]:
    argv = ["uav", "--set", "K_ctl=0", "--controller", kind, "--effort", "0.1"]
    argv += ["--disturbance", "wing.gust", "--disturbance", "tail.gust"]
    argv += ["--disturbance", "wing_*.feather*.gust", "--noise", "0.01"]
    argv += ["--output", "nz", "--output", "M_root_left", "--weight", "1", "--weight", "0.2"]
    argv += ["--turbulence", "dryden:component=w,h=50,severity=moderate,V=8"]
    if kind == "local":
        for side in ("left", "right"):
            for i in range(1, 17):
                f = f"wing_{side}.feather{i}"
                argv += ["--control", f"{f}.i_cmd", "--measure", f"{f}.V_ctl"]
        return argv
    argv += ["--control", "wing_left.feather*.i_cmd", "--control", "wing_right.feather*.i_cmd"]
    argv += ["--measure", "wing_left.feather*.V_pzt", "--measure", "wing_right.feather*.V_pzt"]
    return [*argv, "--measure", "nz", "--measure", "q", "--order", "30"]


def _wing_gms(kind: str) -> list[str]:
    argv = ["wing-gms", "--set", "K_ctl=0", "--controller", kind, "--disturbance", "gust"]
    for i in range(1, 17):
        argv += ["--control", f"feather{i}.i_cmd", "--measure", f"feather{i}.V_ctl"]
    argv += ["--output", "z", "--noise", "0.01"]
    return argv if kind == "local" else [*argv, "--order", "20"]


@pytest.mark.slow
@pytest.mark.parametrize("model", ["wing-gms", "uav"])
@pytest.mark.parametrize("kind", ["local", "lqg", "h2", "hinf"])
def test_every_kind_designs_on_the_wing_and_the_uav(model, kind, tmp_path, capsys) -> None:
    argv = (_uav if model == "uav" else _wing_gms)(kind)
    assert main(["design", *argv, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{kind}: ") and "disk margin" in out
    for name in ("design.json", "controller.json", "comparison.csv", "design.png"):
        assert (tmp_path / name).stat().st_size > 100, name
    rec = json.loads((tmp_path / "design.json").read_text())
    a = np.array(rec["closed_loop"]["A"])
    assert np.max(np.linalg.eigvals(a).real) < 0  # it stabilises
    assert rec["parameters"] == {"K_ctl": 0.0} and rec["margins"]
    rows = list(csv.reader((tmp_path / "comparison.csv").open()))
    assert rows[0] == ["output", "rms_open", "rms_closed", "change_percent"]
    assert all(0 < float(r[2]) < float("inf") for r in rows[1:])  # a stable closed loop
    if model == "uav":
        assert rec["model"]["dropped_states"] == ["body.z.q", "body.x.q"]
    if model == "uav" and kind != "local":
        # the trim's load factor (cos gamma) is what the controller reads about
        assert rec["operating_point"]["measurements"]["nz"] == pytest.approx(0.997, abs=1e-3)
    if kind == "hinf":  # on the uav: docs/control.md's command, issue 21's
        assert f"gamma {rec['gamma']:.6g}" in out
        _assert_achieves_its_gamma(rec)
    else:
        assert rec["gamma"] is None and rec["hinf_synthesis"] is None
    if kind != "local":  # the truncation it was designed on, through the same connections
        s = rec["synthesis_plant"]
        assert len(s["states"]) == rec["order"] and s["inputs"] == rec["plant"]["inputs"]


def _ss(d: dict) -> ct.StateSpace:
    s = statespace_from_dict(d)
    return ct.ss(s.A, s.B, s.C, s.D)


def _assert_achieves_its_gamma(rec: dict) -> None:
    """The controller of ``rec`` (a design.json) closed around the plant it was
    synthesised on (``synthesis_plant``, else ``plant``) by python-control's LFT
    is stable with an H-infinity norm (Slycot's AB13DD, and the frequency sweep of
    ``hinf_norm``, independent of it) of at most ``gamma``: the one it reports as
    ``hinf_synthesis``; and ``hinf_norm`` is the full closed loop's. 1e-6: the
    design's own acceptance tolerance, over AB13DD's 1e-10 and two LFTs' rounding
    (1e-12 measured on the uav: sweep and AB13DD agree to 2e-12)."""
    plant = _ss(rec["synthesis_plant"] or rec["plant"])
    nu, ny = len(rec["connections"]["controls"]), len(rec["connections"]["measurements"])
    cl = plant.lft(_ss(rec["controller"]), nu, ny)
    assert np.max(np.linalg.eigvals(cl.A).real) < 0
    peak = float(ct.linfnorm(cl)[0])
    assert peak <= rec["gamma"] * (1 + 1e-6), (peak, rec["gamma"])
    assert peak == pytest.approx(rec["hinf_synthesis"], rel=1e-6)
    assert hinf_norm(cl)[0] == pytest.approx(peak, rel=1e-6)
    assert rec["gamma_opt"] <= rec["gamma"]
    full = float(ct.linfnorm(_ss(rec["closed_loop"]))[0])
    assert full == pytest.approx(rec["hinf_norm"], rel=1e-6)


def test_hinf_on_the_feather_achieves_its_gamma(tmp_path, capsys) -> None:
    assert main(["design", *FEATHER, "--controller", "hinf", "--out", str(tmp_path)]) == 0
    rec = json.loads((tmp_path / "design.json").read_text())
    assert rec["synthesis_plant"] is None  # the full plant
    _assert_achieves_its_gamma(rec)


@pytest.mark.parametrize(
    "controller, words",
    [
        # a mode of its own that is unstable: no closed loop is stable
        ((np.array([[1.0]]), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1))), "unstable"),
        # no feedback: a stable loop with the open loop's norm, above every gamma tried
        ((-np.eye(1), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1))), "norm is"),
    ],
)
def test_hinf_that_achieves_no_gamma_is_one_line_and_no_file(
    monkeypatch, controller, words, tmp_path, capsys
) -> None:
    """A synthesis whose controllers miss every gamma (SB10FD made to return a bad
    one, SB10AD an optimum of 1e-9 so that every gamma tried lies below the open
    loop's norm): ``design`` says so in one line, exit 2, and writes nothing."""
    import slycot

    monkeypatch.setattr(slycot, "sb10ad", lambda *a, **k: (1e-9,))
    monkeypatch.setattr(slycot, "sb10fd", lambda *a, **k: (*controller, np.ones(4)))
    out = tmp_path / "d"
    assert main(["design", *FEATHER, "--controller", "hinf", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: hinf:"), err
    assert "no central controller achieves its gamma" in err and words in err
    assert not out.exists()


def test_simulate_closes_the_loop_and_says_what_the_coils_did(tmp_path, capsys) -> None:
    d = tmp_path / "lqg"
    assert main(["design", *FEATHER, "--controller", "lqg", "--out", str(d)]) == 0
    capsys.readouterr()
    out = tmp_path / "sim.csv"
    argv = ["simulate", "feather", "--set", "K_ctl=0", "--controller", str(d / "design.json")]
    argv += ["--input", "gust=step:25", "--input", "F_link=0", "--input", "F_latch=0"]
    argv += ["--t-end", "0.2", "--dt", "0.001", "--out", str(out)]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "controller lqg: current limit 0.75 A" in err
    head = out.read_text().splitlines()[0].split(",")
    assert "controller.i_cmd.applied" in head and "controller.lqg1" in head
    # the same without limits says so
    assert main([*argv, "--no-limits"]) == 0
    assert "unlimited" in capsys.readouterr().err
    # a coil limited to 1 mA sits at it for most of the run, and the CSV shows it
    assert main([*argv, "--set", "i_max=0.001"]) == 0
    err = capsys.readouterr().err
    share = float(err.split("i_cmd: at the limit ")[1].split(" %")[0])
    assert 50 < share <= 100, err
    with out.open() as fh:
        rows = list(csv.DictReader(fh))
    applied = np.array([float(r["controller.i_cmd.applied"]) for r in rows])
    assert np.max(np.abs(applied)) == pytest.approx(0.001, rel=1e-12)


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--set", "K_ctl=0.05"], "designed with K_ctl = 0"),
        (["--set", "K_ctl=0", "--input", "i_cmd=0"], "driven by the controller"),
    ],
)
def test_simulate_controller_mistakes_are_one_line(extra, words, tmp_path, capsys) -> None:
    d = tmp_path / "lqg"
    assert main(["design", *FEATHER, "--controller", "lqg", "--out", str(d)]) == 0
    capsys.readouterr()
    argv = ["simulate", "feather", *extra, "--controller", str(d / "design.json")]
    argv += ["--input", "gust=step:1", "--input", "F_link=0", "--input", "F_latch=0"]
    argv += ["--t-end", "0.1", "--dt", "0.01", "--out", str(tmp_path / "x.csv")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error:") and words in err
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--controller", "h2", "--gain", "0.1"], "--gain applies to --controller local"),
        (["--controller", "local", "--order", "3"], "--order applies"),
        (["--controller", "lqg", "--weight", "1", "--weight", "2"], "one per --output"),
        (["--controller", "lqg", "--turbulence", "step:1"], "turbulence"),
    ],
)
def test_design_mistakes_are_one_line(argv, words, tmp_path, capsys) -> None:
    assert main(["design", *FEATHER, *argv, "--out", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error:") and words in err


def test_a_file_that_is_not_a_design_is_one_line(tmp_path, capsys) -> None:
    bad = tmp_path / "x.json"
    bad.write_text("[1, 2]")
    argv = ["simulate", "feather", "--controller", str(bad), "--input", "gust=0"]
    argv += ["--input", "F_link=0", "--input", "F_latch=0", "--input", "i_cmd=0"]
    argv += ["--t-end", "0.1", "--dt", "0.01", "--out", str(tmp_path / "x.csv")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "expected a JSON object" in err


def test_the_comparison_table_is_the_open_loop_gramian_s(tmp_path, capsys) -> None:
    """comparison.csv's open-loop RMS of the flap angle under unit white gust noise is
    sqrt(C W C^T) of the feather itself (K_ctl = 0), W its Gramian (SciPy)."""
    from scipy.linalg import solve_continuous_lyapunov

    from gustwing.models import builtin, default_parameters

    assert main(["design", *FEATHER, "--controller", "h2", "--out", str(tmp_path)]) == 0
    rows = list(csv.reader((tmp_path / "comparison.csv").open()))
    ss = builtin("feather", default_parameters().updated({"K_ctl": 0.0})).build().statespace()
    b = ss.B[:, [ss.inputs.index("gust")]]
    c = ss.C[ss.outputs.index("theta")]
    want = float(np.sqrt(c @ solve_continuous_lyapunov(ss.A, -b @ b.T) @ c))
    assert rows[1][0] == "theta" and float(rows[1][1]) == pytest.approx(want, rel=1e-9)
    assert float(rows[1][2]) < float(rows[1][1])  # the loop lowers it
