"""Benchmark: a batch of 100 nonlinear runs in one call (issue 10, item 3).

``wing --aero unsteady --stall`` (11 states: 6 structural, 5 aerodynamic lag
states; the stall cap makes it nonlinear), 8 s at dt = 0.01 s (801 samples)
under 25 m/s-class steps of 100 different amplitudes, 1 to 40 m/s (the upper
ones stall), all outputs, states and inputs kept. Timed, each in this process
with the model built first (build and compile counted in the batch figures):

* ``simulate_batch`` with 2 worker processes (forked after the compile);
* ``simulate_batch`` with 1 worker (the cases one after another, compiled);
* the interpretive reference: ``simulate(..., method="Radau")`` on 3 of the
  cases, extrapolated to 100 (its time per case barely depends on the amplitude).

Goal: the 100 runs under 20 s on 2 cores.
"""

from __future__ import annotations

import time

import numpy as np

from gustwing.models import builtin
from gustwing.simulate import Step, simulate, simulate_batch

N_CASES = 100
T_END, DT = 8.0, 0.01


def cases() -> list[dict]:
    return [{"inputs": {"gust": Step(float(a))}} for a in np.linspace(1.0, 40.0, N_CASES)]


def batch(workers: int) -> tuple[float, list]:
    from gustwing.bondgraph import _compiled
    from gustwing.simulate import _compiled as _sim_compiled

    _compiled.clear_cache()  # as in a new process: the compile is part of the figure
    _sim_compiled.clear_integrators()
    t0 = time.perf_counter()
    model = builtin("wing", aero="unsteady", stall=True).build()
    res = simulate_batch(model, cases(), t_end=T_END, dt=DT, workers=workers)
    return time.perf_counter() - t0, res


def main() -> None:
    t2, r2 = batch(2)
    t1, r1 = batch(1)
    model = builtin("wing", aero="unsteady", stall=True).build()
    idx = [0, N_CASES // 3, 2 * N_CASES // 3]
    all_cases = cases()
    t0 = time.perf_counter()
    refs = [
        simulate(
            model,
            all_cases[k]["inputs"],
            t_end=T_END,
            dt=DT,
            method="Radau",
            rtol=1e-8,
            atol=1e-10,
        )
        for k in idx
    ]
    t_ref = (time.perf_counter() - t0) / len(refs) * N_CASES
    err = max(
        float(np.max(np.abs(r2[k].y - ref.y)) / max(np.max(np.abs(ref.y)), 1e-300))
        for k, ref in zip(idx, refs, strict=True)
    )
    same = all(np.array_equal(a.y, b.y) for a, b in zip(r1, r2, strict=True))
    print(f"{N_CASES} runs of wing --aero unsteady --stall, {T_END:g} s at dt = {DT:g} s")
    print(
        f"  simulate_batch, 2 workers: {t2:6.2f} s  (goal < 20 s)  {'met' if t2 < 20 else 'MISSED'}"
    )
    print(f"  simulate_batch, 1 worker:  {t1:6.2f} s  ({t1 / t2:.2f}x the 2-worker time)")
    print(f"  interpretive Radau, extrapolated from 3: {t_ref:6.1f} s  ({t_ref / t2:.0f}x slower)")
    print(
        f"  1 and 2 workers identical: {same}; largest difference from Radau: {err:.1e} of max|y|"
    )


if __name__ == "__main__":
    main()
