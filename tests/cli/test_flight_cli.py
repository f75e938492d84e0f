"""The flight commands: trim, modes, and the trim start of statespace, simulate, analyze."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gustwing.cli import main

SMALL = ["--feathers", "2", "--strips", "4"]


def test_trim_uav_json_has_the_issue_s_keys(capsys) -> None:
    assert main(["trim", "uav", "--json", *SMALL]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("V", "alpha", "theta", "gamma", "CL", "CL_alpha", "L_over_D", "W_over_S"):
        assert isinstance(data[key], float), key
    assert data["mean_chord"] == 0.25 and data["V"] == pytest.approx(8.0)
    assert "body.theta.q" in data["state"] and "delta_e" in data["inputs"]


def test_trim_at_another_speed_and_its_text(capsys) -> None:
    assert main(["trim", "uav", "--set", "V_flight=9", *SMALL]) == 0
    out = capsys.readouterr().out
    assert "airspeed V               9 m/s" in out and "lift-to-drag" in out


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["trim", "uav", "--set", "V_flight=3"], ["error:", "CL_max", "fly at least"]),
        (["trim", "wing"], ["error:", "trim applies to the flying UAV"]),
        (["trim", "uav", "--aero", "paper"], ["error:", "aero"]),
        (["trim", "wing-gms", "--gms", "off"], ["error:", "does not take 'gms'"]),
        (["modes", "uav", "--strips", "0"], ["error:", "n_strips"]),
        (["trim", "uav", "--set", "chord=0"], ["error:", "'chord' must be > 0"]),
        (["trim", "uav", "--set", "CDA_body=-1"], ["error:", "'CDA_body' must be >= 0"]),
        (
            [
                "simulate",
                "uav",
                "--x0",
                "nosuch=1",
                "--t-end",
                "1",
                "--dt",
                "0.1",
                "--out",
                "x.csv",
            ],
            ["error:", "--x0 'nosuch'"],
        ),
        (
            ["simulate", "uav", "--rtol", "0", "--t-end", "1", "--dt", "0.1", "--out", "x.csv"],
            ["error:", "--rtol"],
        ),
    ],
)
def test_what_cannot_be_trimmed_is_one_error_line(argv, words, capsys) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    for w in words:
        assert w in err


def test_modes_uav_json_lists_named_modes(capsys) -> None:
    assert main(["modes", "uav", "--json", *SMALL]) == 0
    data = json.loads(capsys.readouterr().out)
    names = [m["name"] for m in data["modes"]]
    assert "phugoid" in names and "short period" in names
    ph = data["modes"][names.index("phugoid")]
    assert set(ph) >= {"name", "eigenvalue", "omega_n", "zeta", "period"}
    re, im = ph["eigenvalue"]
    assert ph["period"] == pytest.approx(2 * np.pi / im) and re < 0


def test_statespace_uav_is_the_linearisation_at_the_trim(capsys) -> None:
    assert main(["statespace", "uav", "--json", *SMALL]) == 0
    cap = capsys.readouterr()
    data = json.loads(cap.out)
    assert "linearised at the trim" in cap.err
    n = len(data["states"])
    assert np.array(data["A"]).shape == (n, n) and "body.theta.q" in data["states"]
    assert "nz" in data["outputs"] and "wing.gust" in data["inputs"]


def test_simulate_uav_through_a_gust_starts_trimmed(tmp_path, capsys) -> None:
    out = tmp_path / "u.csv"
    argv = ["simulate", "uav", "--gust", "one-minus-cosine:H=4,V=8,U_ds=1", *SMALL]
    assert main([*argv, "--t-end", "1", "--dt", "0.01", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "started from the trim" in err and "delta_e = " in err and err.count("\n") == 1
    data = np.genfromtxt(out, delimiter=",", names=True)
    from gustwing.flight import trim
    from gustwing.models import builtin

    tr = trim(builtin("uav", n_feathers=2, n_strips=4).build())
    assert data["nz"][0] == pytest.approx(np.cos(tr.gamma), rel=1e-9)  # the trim's
    assert data["nz"].max() > data["nz"][0] + 0.05  # the gust lifts it


def test_analyze_uav_at_its_trim(capsys) -> None:
    argv = ["analyze", "uav", "--input", "wing.gust", "--output", "nz", "--json", *SMALL]
    assert main(argv) == 0
    rep = json.loads(capsys.readouterr().out)
    poles = np.array([complex(*p) if isinstance(p, list) else p for p in rep["poles"]])
    # the linearisation at the trim is stable but for the neutral position states
    assert np.sum(np.abs(poles) < 1e-9) == 2 and np.max(poles.real) < 1e-9


def test_a_uav_exported_to_a_model_file_trims_as_the_built_in(tmp_path, capsys) -> None:
    path = tmp_path / "uav.toml"
    assert main(["export", "uav", *SMALL, "--out", str(path)]) == 0
    assert main(["trim", "uav", "--json", *SMALL]) == 0
    built = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert main(["trim", str(path), "--json"]) == 0
    from_file = json.loads(capsys.readouterr().out)
    assert from_file["gamma"] == pytest.approx(built["gamma"], rel=1e-9)
