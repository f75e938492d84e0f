"""gustwing sweep: specification, runs on a real Dask LocalCluster, resume, errors."""

from __future__ import annotations

import argparse
import io
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
pq = pytest.importorskip("pyarrow.parquet")

from gustwing.cli._sweep import add_sweep_parser, cmd_sweep  # noqa: E402
from gustwing.errors import GustwingError, InputError  # noqa: E402
from gustwing.models import builtin, load_parameters  # noqa: E402
from gustwing.simulate import simulate  # noqa: E402
from gustwing.sweep import SweepError, load_spec, run_sweep  # noqa: E402

SRC = Path(__file__).resolve().parents[2] / "src"

FEATHER = """
model = "feather"
t_end = 0.2
dt = 0.001

[parameters]
K_ctl = [0.1, 0.14]

[inputs]
gust = "step:amp={seed},t0=0.01"
"*" = 0
seeds = { count = 3, start = 1 }

[outputs]
names = ["F_flap", "theta"]
exceed = { F_flap = [0.001, 0.01] }
"""

WING = """
model = "wing"
t_end = 0.5
dt = 0.005

[parameters]
k_root = [0.5, 1.0, 2.0]

[inputs]
gust = "sine:amp=1,freq=2"

[outputs]
names = ["z", "F"]
exceed = [0.001]
history = true
"""

STATS = ["F_flap:peak", "F_flap:rms", "F_flap:exceed>0.001", "F_flap:exceed>0.01"]
STATS += ["theta:peak", "theta:rms"]


def write(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def parts(out: Path) -> dict[str, os.stat_result]:
    return {p.name: p.stat() for p in (out / "cases").glob("part-*.parquet")}


def stats_of(out: Path) -> list[dict]:
    rows = pq.read_table(out / "results.parquet").to_pylist()
    for r in rows:
        r.pop("elapsed_s")
    return rows


def crossings(y: np.ndarray, level: float) -> int:
    """Upcrossings of |y| through level, counted one sample at a time."""
    n, above = 0, False
    for v in np.abs(y):
        if v > level and not above:
            n += 1
        above = v > level
    return n


@pytest.fixture(scope="module")
def cluster():
    """One real LocalCluster of 2 processes for the tests that connect by address."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as c:
        yield c


# -- the specification ------------------------------------------------------------------


def test_cases_are_the_product_and_ids_are_stable(tmp_path):
    spec = load_spec(write(tmp_path, FEATHER))
    assert len(spec) == 6
    assert [(dict(c.parameters)["K_ctl"], c.seed) for c in spec.cases] == [
        (k, s) for k in (0.1, 0.14) for s in (1, 2, 3)
    ]
    assert len({c.case_id for c in spec.cases}) == 6
    again = load_spec(write(tmp_path, FEATHER.replace("t_end = 0.2", "t_end = 0.3"), "b.toml"))
    # the id depends on the swept values and the seed only
    assert [c.case_id for c in again.cases] == [c.case_id for c in spec.cases]
    assert spec.recipe.fingerprint != again.recipe.fingerprint
    # every input of the model has its spec: exact names first, then "*"
    assert dict(spec.recipe.inputs) == {
        "i_cmd": 0.0,
        "gust": "step:amp={seed},t0=0.01",
        "F_link": 0.0,
        "F_latch": 0.0,
    }


def test_random_samples_are_seeded_and_keep_their_prefix(tmp_path):
    text = FEATHER.replace(
        "K_ctl = [0.1, 0.14]", 'K_ctl = { distribution = "uniform", low = 0.1, high = 0.2 }'
    )
    text = text.replace('model = "feather"', 'model = "feather"\nsamples = 4\nseed = 7')
    a = load_spec(write(tmp_path, text, "a.toml"))
    b = load_spec(write(tmp_path, text, "b.toml"))
    more = load_spec(write(tmp_path, text.replace("samples = 4", "samples = 6"), "c.toml"))
    other = load_spec(write(tmp_path, text.replace("seed = 7", "seed = 8"), "d.toml"))
    ks = [dict(c.parameters)["K_ctl"] for c in a.cases]
    assert len(a) == 12 and len(set(ks)) == 4 and all(0.1 <= k < 0.2 for k in ks)
    assert a.cases == b.cases
    assert more.cases[:12] == a.cases
    assert {dict(c.parameters)["K_ctl"] for c in other.cases}.isdisjoint(ks)


# -- running ------------------------------------------------------------------------------


def test_embedded_local_cluster_rows_equal_direct_simulation(tmp_path):
    spec_path = write(tmp_path, WING)
    out = tmp_path / "run"
    log = io.StringIO()
    res = run_sweep(spec_path, out, n_workers=2, progress=log)
    assert (res.total, res.computed, res.skipped, res.complete) == (3, 3, 0, True)
    assert "sweep 3/3 cases" in log.getvalue()
    table = pq.read_table(out / "results.parquet")
    assert table.column_names == [
        "case_id",
        "seed",
        "k_root",
        "z:peak",
        "z:rms",
        "z:exceed>0.001",
        "z:history",
        "F:peak",
        "F:rms",
        "F:exceed>0.001",
        "F:history",
        "elapsed_s",
    ]
    assert len(parts(out)) == 3
    for row, k in zip(table.to_pylist(), (0.5, 1.0, 2.0), strict=True):
        assert row["k_root"] == k and row["seed"] is None
        ss = builtin("wing", load_parameters([], {"k_root": k})).build().statespace()
        direct = simulate(ss, {"gust": "sine:amp=1,freq=2"}, t_end=0.5, dt=0.005)
        for o in ("z", "F"):
            y = direct[o]
            np.testing.assert_allclose(row[f"{o}:history"], y, rtol=1e-12, atol=0)
            assert row[f"{o}:peak"] == pytest.approx(np.max(np.abs(y)), rel=1e-12)
            assert row[f"{o}:rms"] == pytest.approx(np.sqrt(np.mean(y**2)), rel=1e-12)
            assert row[f"{o}:exceed>0.001"] == crossings(y, 0.001)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["count"] == 3 and summary["complete"]
    z = table.column("z:peak").to_numpy()
    assert summary["outputs"]["z"]["peak"]["max"] == pytest.approx(z.max())
    assert summary["outputs"]["z"]["peak"]["std"] == pytest.approx(np.std(z, ddof=1))
    prob = summary["outputs"]["F"]["exceed"]["0.001"]["probability"]
    assert prob == np.mean(table.column("F:exceed>0.001").to_numpy() > 0)


def test_feather_rows_on_a_scheduler_address(tmp_path, cluster):
    out = tmp_path / "run"
    res = run_sweep(
        write(tmp_path, FEATHER), out, scheduler=cluster.scheduler_address, progress=False
    )
    assert res.computed == 6
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert [(r["K_ctl"], r["seed"]) for r in rows] == [
        (k, s) for k in (0.1, 0.14) for s in (1, 2, 3)
    ]
    for r in rows:
        model = builtin("feather", load_parameters([], {"K_ctl": r["K_ctl"]})).build()
        ins = {"i_cmd": 0, "F_link": 0, "F_latch": 0, "gust": f"step:amp={r['seed']},t0=0.01"}
        direct = simulate(model, ins, t_end=0.2, dt=0.001)
        f = direct["F_flap"]
        assert r["F_flap:peak"] == pytest.approx(np.abs(f).max(), rel=1e-12)
        assert r["theta:rms"] == pytest.approx(np.sqrt(np.mean(direct["theta"] ** 2)), rel=1e-12)
        assert r["F_flap:exceed>0.01"] == crossings(f, 0.01)
    summary = json.loads((out / "summary.json").read_text())
    # three seeds per K_ctl: the statistics per parameter set as well
    assert [g["count"] for g in summary["by_parameters"]] == [3, 3]


def test_resume_redoes_nothing_and_loses_nothing(tmp_path, cluster):
    addr = cluster.scheduler_address
    spec = write(tmp_path, FEATHER)
    out = tmp_path / "run"
    # stopped halfway: only 2 of 6 cases
    first = run_sweep(spec, out, scheduler=addr, progress=False, limit=2)
    assert (first.computed, first.complete, first.summary["count"]) == (2, False, 2)
    before = parts(out)
    time.sleep(0.05)
    second = run_sweep(spec, out, scheduler=addr, progress=False)
    assert (second.computed, second.skipped, second.complete) == (4, 2, True)
    after = parts(out)
    assert len(after) == 6
    for name, st in before.items():  # untouched: not rewritten
        assert (after[name].st_mtime_ns, after[name].st_ino) == (st.st_mtime_ns, st.st_ino)
    full = stats_of(out)
    # parts lost (deleted): only those are redone, and the results are the same
    for name in sorted(after)[:3]:
        (out / "cases" / name).unlink()
    third = run_sweep(spec, out, scheduler=addr, progress=False)
    assert (third.computed, third.skipped) == (3, 3)
    assert stats_of(out) == full
    # a complete sweep: nothing to compute, no cluster needed
    assert run_sweep(spec, out, scheduler="tcp://127.0.0.1:1", progress=False).computed == 0
    # more seeds: only the new cases run
    more = write(tmp_path, FEATHER.replace("count = 3", "count = 5"), "more.toml")
    fourth = run_sweep(more, out, scheduler=addr, progress=False)
    assert (fourth.computed, fourth.skipped, fourth.total) == (4, 6, 10)
    assert [r for r in stats_of(out) if r["seed"] <= 3] == full


def test_resume_after_the_client_is_killed(tmp_path, cluster):
    text = FEATHER.replace("count = 3", "count = 150")
    spec = write(tmp_path, text)
    out = tmp_path / "run"
    code = (
        "import sys; from gustwing.sweep import run_sweep; "
        "run_sweep(sys.argv[1], sys.argv[2], scheduler=sys.argv[3], progress=False)"
    )
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    proc = subprocess.Popen(
        [sys.executable, "-c", code, str(spec), str(out), cluster.scheduler_address], env=env
    )
    try:
        deadline = time.monotonic() + 30
        while len(parts(out)) < 20 if (out / "cases").is_dir() else True:
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    survived = parts(out)
    assert 20 <= len(survived) < 300
    for name in survived:  # every part file is whole
        assert pq.read_table(out / "cases" / name).num_rows == 1
    res = run_sweep(spec, out, scheduler=cluster.scheduler_address, progress=False)
    assert (res.computed, res.skipped, res.summary["count"]) == (
        300 - len(survived),
        len(survived),
        300,
    )
    assert not list((out / "cases").glob(".*.tmp"))
    after = parts(out)
    for name, st in survived.items():
        assert after[name].st_mtime_ns == st.st_mtime_ns


def test_identical_seeds_give_identical_results(tmp_path, cluster):
    text = FEATHER.replace(
        "K_ctl = [0.1, 0.14]", 'K_ctl = { distribution = "normal", mean = 0.12, std = 0.01 }'
    ).replace('model = "feather"', 'model = "feather"\nsamples = 2\nseed = 3')
    spec = write(tmp_path, text)
    a, b = tmp_path / "a", tmp_path / "b"
    run_sweep(spec, a, scheduler=cluster.scheduler_address, progress=False)
    run_sweep(spec, b, scheduler=cluster.scheduler_address, progress=False)
    ra, rb = stats_of(a), stats_of(b)
    assert ra == rb and len(ra) == 6
    assert ra[0]["theta:peak"] != ra[1]["theta:peak"]  # the seeds do differ
    other = write(tmp_path, text.replace("seed = 3", "seed = 4"), "other.toml")
    run_sweep(other, tmp_path / "c", scheduler=cluster.scheduler_address, progress=False)
    assert stats_of(tmp_path / "c") != ra


def test_a_folder_of_another_recipe_is_refused(tmp_path, cluster):
    out = tmp_path / "run"
    run_sweep(write(tmp_path, FEATHER), out, scheduler=cluster.scheduler_address, progress=False)
    changed = write(tmp_path, FEATHER.replace("t_end = 0.2", "t_end = 0.4"), "b.toml")
    with pytest.raises(InputError, match="differs in: t_end"):
        run_sweep(changed, out, scheduler=cluster.scheduler_address, progress=False)


def test_a_failing_case_names_itself(tmp_path, cluster):
    # a zero capacitance: the spec is fine, the model of that case does not build
    text = FEATHER.replace("K_ctl = [0.1, 0.14]", "C_pzt = [1e-6, 0.0]")
    out = tmp_path / "run"
    with pytest.raises(SweepError, match=r"case [0-9a-f]{16} \(C_pzt=0.0, seed=\d\) failed: .*Cp"):
        run_sweep(write(tmp_path, text), out, scheduler=cluster.scheduler_address, progress=False)
    # what finished is kept; the failed case has no part file
    assert all(
        pq.read_table(out / "cases" / n).column("C_pzt").to_pylist() == [1e-6] for n in parts(out)
    )


# -- mistakes: InputError naming the key; the CLI: exit code 2, one error: line --------------


def cli(argv: list[str]) -> int:
    """``gustwing`` if it has the sweep command, else a harness doing what its main does."""
    from gustwing.cli import _main

    parser = _main.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    if "sweep" in sub.choices:
        return _main.main(argv)
    p = _main._Parser(prog="gustwing")
    subs = p.add_subparsers(dest="command", required=True, parser_class=_main._Parser)
    common = _main._Parser(add_help=False)
    common.add_argument("--set", action="append")
    common.add_argument("--params", action="append")
    common.add_argument("--feathers", type=int)
    common.add_argument("--modes", type=int)
    common.add_argument("--modal")
    add_sweep_parser(subs, common)
    try:
        args = p.parse_args(argv)
        assert args.fn is cmd_sweep
        return args.fn(args)
    except GustwingError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


BAD = {
    "no-model": (FEATHER.replace('model = "feather"', ""), ["model: missing", "wing-gms"]),
    "bad-model": (FEATHER.replace('"feather"', '"bird"'), ["model: expected", "'bird'"]),
    "unknown-key": (FEATHER.replace("dt = 0.001", "dt = 0.001\ntend = 3"), ["tend: unknown key"]),
    "unknown-parameter": (
        FEATHER.replace("K_ctl =", "K_ctrl ="),
        ["parameters.K_ctrl: unknown parameter", "K_ctl"],
    ),
    "grid-not-numbers": (
        FEATHER.replace("[0.1, 0.14]", '[0.1, "x"]'),
        ["parameters.K_ctl[1]: expected a finite number", "'x'"],
    ),
    "bad-distribution": (
        FEATHER.replace("[0.1, 0.14]", '{ distribution = "beta", a = 1 }'),
        ["parameters.K_ctl.distribution", "uniform", "'beta'"],
    ),
    "no-samples": (
        FEATHER.replace("[0.1, 0.14]", '{ distribution = "uniform", low = 0.1, high = 0.2 }'),
        ["samples: missing"],
    ),
    "unknown-input": (FEATHER.replace("gust =", "gusts ="), ["inputs.gusts", "i_cmd, gust"]),
    "missing-input": (FEATHER.replace('"*" = 0', ""), ["inputs: no signal", "i_cmd"]),
    "bad-signal": (FEATHER.replace("step:amp", "stp:amp"), ["inputs.gust", "unknown signal kind"]),
    "no-seeds": (
        FEATHER.replace("seeds = { count = 3, start = 1 }", ""),
        ["inputs.seeds: missing"],
    ),
    "bad-seeds": (FEATHER.replace("count = 3", "count = -3"), ["inputs.seeds.count", "-3"]),
    "bad-t-end": (FEATHER.replace("t_end = 0.2", 't_end = "long"'), ["t_end: expected", "long"]),
    "steps": (FEATHER.replace("t_end = 0.2", "t_end = 0.2005"), ["t_end", "whole number"]),
    "bad-output": (FEATHER.replace('"theta"]', '"thetta"]'), ["outputs.names[1]", "thetta"]),
    "bad-exceed": (FEATHER.replace("F_flap = [0.001", "z = [0.001"), ["outputs.exceed.z"]),
    "bad-option": (
        FEATHER.replace("[parameters]", "[options]\nn_modes = 2\n[parameters]"),
        ["options.n_modes", "no options"],
    ),
    "toml": (FEATHER.replace("t_end = 0.2", "t_end = "), ["TOML does not parse"]),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_spec_is_one_error_line_naming_the_key(name, tmp_path, capsys):
    text, fragments = BAD[name]
    spec = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_spec(spec)
    assert str(info.value).startswith(str(spec) + ": ")
    for f in fragments:
        assert f in str(info.value)
    capsys.readouterr()
    assert cli(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_cli_usage_mistakes(tmp_path, capsys):
    spec = write(tmp_path, FEATHER)
    out = str(tmp_path / "out")
    cases = [
        (["sweep", str(spec)], "--out"),
        (["sweep", str(tmp_path / "none.toml"), "--out", out], "not found"),
        (["sweep", str(spec), "--out", out, "--workers", "x"], "--workers"),
        (["sweep", str(spec), "--out", out, "--workers", "0"], "--workers"),
        (["sweep", str(spec), "--out", out, "--scheduler", "nowhere"], "--scheduler"),
        (
            ["sweep", str(spec), "--out", out, "--scheduler", "tcp://a:1", "--workers", "2"],
            "--workers applies",
        ),
        (["sweep", str(spec), "--out", out, "--set", "K_ctl=0.2"], "swept"),
    ]
    for argv, fragment in cases:
        assert cli(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith("error: ") and err.count("\n") == 1 and fragment in err, err
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    assert cli(["sweep", str(spec), "--out", str(tmp_path / "busy")]) == 2
    assert "not a sweep folder" in capsys.readouterr().err


def test_cli_runs_a_sweep(tmp_path, cluster, capsys):
    spec = write(tmp_path, FEATHER)
    out = tmp_path / "out"
    argv = ["sweep", str(spec), "--out", str(out), "--scheduler", cluster.scheduler_address]
    assert cli([*argv, "--quiet", "--set", "k_spring=50"]) == 0
    printed = capsys.readouterr()
    assert "6 of 6 cases (6 computed, 0 done before)" in printed.out and printed.err == ""
    assert json.loads((out / "sweep.json").read_text())["recipe"]["parameters"]["k_spring"] == 50
    assert cli([*argv, "--set", "k_spring=50"]) == 0
    printed = capsys.readouterr()
    assert "(0 computed, 6 done before)" in printed.out


def test_batches_share_tasks_across_workers():
    from gustwing.sweep._run import MAX_BATCH, _batch_size

    # about four tasks per worker thread, never more than MAX_BATCH cases a task
    assert _batch_size(1000, 2) == MAX_BATCH
    assert _batch_size(40, 2) == 5
    assert _batch_size(3, 2) == 1
    assert _batch_size(0, 2) == 1


def test_a_batch_keeps_the_rows_before_a_failure(tmp_path):
    from gustwing.sweep._worker import run_cases

    spec = load_spec(write(tmp_path, FEATHER.replace("K_ctl = [0.1, 0.14]", "C_pzt = [1e-6, 0.0]")))
    cases = tuple(sorted(spec.cases, key=lambda c: dict(c.parameters)["C_pzt"], reverse=True))
    rows, failed = run_cases(spec.recipe, cases)
    good = [c for c in cases if dict(c.parameters)["C_pzt"] > 0]
    assert [r["case_id"] for r in rows] == [c.case_id for c in good]  # all before the failure
    assert failed is not None and dict(failed[0].parameters)["C_pzt"] == 0.0
    assert "Cp" in str(failed[1])


def test_a_designed_controller_rides_in_every_case(tmp_path):
    """``controller = "design.json"``: each case is the model with the loop closed,
    its coils limited by that case's i_max; a row equals the direct simulation."""
    from gustwing.control import actuator_limits, controlled, design_record, lqg, plant

    ps = load_parameters([], {"K_ctl": 0.0})
    m0 = builtin("feather", ps).build()
    p = plant(
        m0.statespace(),
        disturbances=["gust"],
        controls=["i_cmd"],
        measurements=["V_pzt"],
        performance=["theta"],
        noise=1e-2,
    )
    rec = design_record(p, lqg(p))
    rec["parameters"] = {"K_ctl": 0.0}
    (tmp_path / "lqg.json").write_text(json.dumps(rec))
    spec = """
    model = "feather"
    controller = "lqg.json"
    t_end = 0.2
    dt = 0.001

    [parameters]
    K_ctl = 0.0
    i_max = [0.005, 1.0]

    [inputs]
    gust = "step:25"
    "*" = 0

    [outputs]
    names = ["theta", "controller.i_cmd.applied"]
    """
    out = tmp_path / "run"
    res = run_sweep(write(tmp_path, spec), out, n_workers=1, progress=io.StringIO())
    assert res.complete and res.total == 2
    rows = pq.read_table(out / "results.parquet").to_pylist()
    for row in rows:
        cps = load_parameters([], {"K_ctl": 0.0, "i_max": row["i_max"]})
        lim = actuator_limits(cps)
        assert row["controller.i_cmd.applied:peak"] <= lim.current * (1 + 1e-12)
        cl = controlled(builtin("feather", cps).build(), rec, limits=lim)
        ins = {"gust": "step:25", "F_link": 0.0, "F_latch": 0.0}
        direct = simulate(cl, ins, t_end=0.2, dt=0.001)
        assert row["theta:peak"] == pytest.approx(np.max(np.abs(direct["theta"])), rel=1e-9)
    small, large = sorted(rows, key=lambda r: r["i_max"])
    assert small["controller.i_cmd.applied:peak"] == pytest.approx(0.005, rel=1e-9)
    assert large["theta:peak"] != pytest.approx(small["theta:peak"], rel=1e-3)
    with pytest.raises(InputError, match="controller: lqg.json: designed with K_ctl = 0"):
        load_spec(write(tmp_path, spec.replace("K_ctl = 0.0", "K_ctl = 0.05"), "bad.toml"))
