"""Benchmark: the flying UAV (issue 11).

Run with ``python benchmarks/bench_flight.py`` (about 5 minutes; ``--quick``
runs 2 s instead of 10 s and skips the Monte Carlo).

1. Build, compile and trim the 355-state ``uav`` (defaults: 2 x 16 feathers,
   8 strips per wing, unsteady lift), each from cold caches: what
   ``gustwing trim uav`` costs after its imports.
2. 10 s of gliding through moderate Dryden turbulence (h = 50 m, V = 8 m/s,
   seed 1) on a 0.01 s output grid (1001 samples of 355 states, 210 outputs),
   from the trim, every gust input delayed to where it sits: the compiled path
   (CVODES) at the default tolerances (rtol 1e-8, atol 1e-10) and at looser ones
   (1e-6 / 1e-8, 1e-5 / 1e-7); with the same run of the GMS latched (99 states)
   and of the linearisation at the trim by the exact LTI path (the peers). Goal:
   the nonlinear run under 1 s.
3. A Monte Carlo of turbulent flights through ``gustwing sweep`` (2 local
   workers, rtol 1e-5, 10 s each): 8 flights timed, 1000 extrapolated from the
   rate. Goal: 1000 in under 10 minutes.
"""

from __future__ import annotations

import argparse
import tempfile
import time

from gustwing.bondgraph import _compiled
from gustwing.flight import trim
from gustwing.gusts import delayed, parse_gust, penetration_delays
from gustwing.models import builtin
from gustwing.simulate import _compiled as _sim_compiled
from gustwing.simulate import simulate

DRYDEN = "dryden:component=w,h=50,severity=moderate,V=8,seed={seed}"


def cold() -> None:
    _compiled.clear_cache()
    _sim_compiled.clear_integrators()


def gusts(model, tr) -> dict:
    """The Dryden record on every gust input of ``model``, delayed to where it sits."""
    g = parse_gust(DRYDEN.format(seed=1))
    taus = penetration_delays(model.inputs, model.parameters, tr.V)
    return {n: delayed(g, tau) for n, tau in taus.items()}


def fly(system, tr, t_end: float, gust: dict, **tol):
    if not hasattr(system, "compiled"):  # the state space: deviations from the trim
        inputs = {n: gust.get(n, 0.0) for n in system.inputs}
        return simulate(system, inputs, t_end=t_end, dt=0.01, **tol)
    inputs = dict(tr.inputs) | gust
    return simulate(system, inputs, t_end=t_end, dt=0.01, x0=dict(tr.state), **tol)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    t_end = 2.0 if args.quick else 10.0

    print("1. the 355-state uav, from cold caches")
    cold()
    t0 = time.perf_counter()
    model = builtin("uav").build()
    t1 = time.perf_counter()
    model.compiled()
    t2 = time.perf_counter()
    tr = trim(model)
    t3 = time.perf_counter()
    print(f"   build {t1 - t0:.2f} s, compile {t2 - t1:.2f} s, trim {t3 - t2:.2f} s", flush=True)

    print(f"2. {t_end:g} s through moderate Dryden turbulence, 0.01 s grid")
    rows = []
    for label, tol in (
        ("rtol 1e-8 (default)", {}),
        ("rtol 1e-6", {"rtol": 1e-6, "atol": 1e-8}),
        ("rtol 1e-5", {"rtol": 1e-5, "atol": 1e-7}),
    ):
        t0 = time.perf_counter()
        fly(model, tr, t_end, gusts(model, tr), **tol)
        rows.append((f"uav, GMS active, {label}", time.perf_counter() - t0))
        print(f"   {rows[-1][0]:<48} {rows[-1][1]:8.2f} s", flush=True)
    off = builtin("uav", gms=False).build()
    tr_off = trim(off)
    fly(off, tr_off, 0.1, gusts(off, tr_off))  # the integrator built once
    t0 = time.perf_counter()
    fly(off, tr_off, t_end, gusts(off, tr_off))
    rows.append(("uav, GMS latched (99 states), rtol 1e-8", time.perf_counter() - t0))
    ss = model.linearize(dict(tr.state), dict(tr.inputs))
    t0 = time.perf_counter()
    fly(ss, tr, t_end, gusts(model, tr))
    rows.append(("its linearisation at the trim, exact LTI path", time.perf_counter() - t0))
    base = rows[0][1]
    print("   all, as ratios to the first:")
    for label, t in rows:
        print(f"   {label:<48} {t:8.2f} s  ({t / t_end:.2f} s per simulated s, x{base / t:.1f})")
    best = min(r[1] for r in rows[:3])
    print(f"   goal: {t_end:g} s in under {t_end / 10:g} s; best nonlinear: {best:.2f} s")

    if args.quick:
        return
    print("3. Monte Carlo through gustwing sweep, 2 workers, rtol 1e-5, 10 s flights")
    from gustwing.sweep import parse_spec, run_sweep

    n = 8
    spec = parse_spec(
        {
            "model": "uav",
            "t_end": 10.0,
            "dt": 0.01,
            "rtol": 1e-5,
            "atol": 1e-7,
            "inputs": {
                "wing.gust": DRYDEN,
                "tail.gust": DRYDEN,
                "*.gust": DRYDEN,
                "seeds": {"count": n, "start": 0},
            },
            "outputs": {"names": ["nz"], "exceed": {"nz": [1.5]}},
        }
    )
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        run_sweep(spec, f"{d}/mc", n_workers=2, progress=False)
        el = time.perf_counter() - t0
    print(f"   {n} flights in {el:.1f} s (cluster start and each worker's build and trim included)")
    print(f"   1000 flights at that rate: {el / n * 1000 / 60:.0f} min (goal: 10 min)")


if __name__ == "__main__":
    main()
