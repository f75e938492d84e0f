"""Benchmark: the fast LTI path against scipy.signal.lsim and python-control.

Run with ``python benchmarks/bench_lti.py`` (one to two minutes). The model is
the built-in 134-state wing with 16 gust-mitigating feathers (``wing-gms``).
The inputs are seeded Gaussian white noise (unit rms), 10 s at 10 kHz (100001
samples), first-order hold unless said otherwise.

0. Every input and every output: all 65 inputs of ``wing-gms`` (its 64 feather
   inputs ``featherK.gust``, ``.F_latch``, ``.F_link``, ``.i_cmd`` and the wing's
   ``gust``) and all 99 outputs (``simulate`` writes these 99, then the 134
   states and the 65 inputs). One call of :func:`gustwing.simulate.simulate_fast`
   with its build (the matrix exponential, the eigenbasis, the channel search)
   against :func:`scipy.signal.lsim`, which also discretises at every call:
   first a cold call (the build caches emptied), then a call that finds its
   build cached (a script or sweep simulating one model again), then with the
   states returned too (lsim returns them anyway).

1. The paper's case: ``wing-gms`` reduced with ``StateSpace.subsystem`` to its
   16 feather gust inputs (``featherK.gust``) and 17 outputs: the wing heave
   ``z`` and the 16 flap forces ``featherK.F_flap``. One record:
   :class:`gustwing.simulate.FastLTI` against
   :func:`scipy.signal.lsim` and ``control.forced_response`` (python-control
   0.10), all with first-order hold (python-control interpolates the input
   linearly between samples; lsim ``interp=True``), then zero-order hold
   against lsim ``interp=False``; with the largest differences between their
   outputs, relative to the largest output magnitude.
2. A batch of 100 records (the paper's 16 inputs and 17 outputs) in one call
   against 100 calls of lsim. lsim is timed on a few records and its time
   extrapolated linearly to 100 (it does the same work for every record); the
   output says so.

Each case also prints its time against the matrix-multiply bound: the time
NumPy takes, in the same run and on one BLAS thread, for the products every
simulation through a state-space model of that size needs, ``U B^T`` (inputs
to states) and ``X C^T`` (states to outputs), plus the state update as one
elementwise multiply-add per state and sample (the diagonal recurrence's
arithmetic, without its sequential dependence), for all samples at once;
``B`` and ``C`` dense, of the model's sizes. (Taking the state update as the
product ``X Ad^T`` instead gives a larger bound, printed beside it.)

Times are medians of a few repeats (``time.perf_counter``) after one warm-up
run, except where noted. Goals (issues "Fast simulation at scale" and 10): one
record at least 10x faster than lsim (with every input and output: including
the build), the batch at least 50x faster than 100 lsim calls, the batched
and modal paths within 3x of the matrix-multiply bound, agreeing with lsim to
1e-8.
"""

from __future__ import annotations

import argparse
import statistics
import time

import control
import numpy as np
from scipy.signal import lsim
from threadpoolctl import threadpool_limits

from gustwing.models import builtin
from gustwing.simulate import _fast, _lti
from gustwing.simulate._fast import FastLTI, simulate_fast

INPUTS = [f"feather{k}.gust" for k in range(1, 17)]
OUTPUTS = ["z"] + [f"feather{k}.F_flap" for k in range(1, 17)]


def timed(fn, repeat: int) -> tuple[float, object]:
    """Median time of ``repeat`` calls (s), and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def cold() -> None:
    """Empty the build caches (FastLTI builds and discretisations), as in a new process."""
    _fast._CACHE.clear()
    _lti._CACHE.clear()


def mm_bound(n_t: int, m: int, n: int, p: int, repeat: int) -> tuple[float, float, str]:
    """The matrix-multiply bound for one record of ``n_t`` samples (s): ``U B^T`` +
    ``X C^T`` + the elementwise state update; the same with ``X Ad^T`` as the state
    update; and the parts, as text."""
    rng = np.random.default_rng(0)
    U, B, C = rng.normal(size=(n_t, m)), rng.normal(size=(n, m)), rng.normal(size=(p, n))
    Ad = rng.normal(size=(n, n)) / n
    ne = n + n % 2  # complex pairs
    X, W = rng.normal(size=(n_t, ne)), rng.normal(size=(n_t, ne))
    lam = np.exp(rng.uniform(-1, 0, ne // 2) + 1j * rng.uniform(0, 1, ne // 2))
    Xc, Wc = X.view(np.complex128), W.view(np.complex128)
    Xn = X[:, :n]

    def update() -> None:
        np.multiply(Xc, lam, out=Xc)
        np.add(Xc, Wc, out=Xc)

    with threadpool_limits(limits=1, user_api="blas"):
        t_ub, _ = timed(lambda: U @ B.T, repeat)
        t_xc, _ = timed(lambda: Xn @ C.T, repeat)
        t_up, _ = timed(update, repeat)
        t_xa, _ = timed(lambda: Xn @ Ad.T, repeat)
    parts = f"U B^T {t_ub:.4f} + X C^T {t_xc:.4f} + update {t_up:.4f} s (X Ad^T {t_xa:.4f} s)"
    return t_ub + t_xc + t_up, t_ub + t_xc + t_xa, parts


def bound_line(label: str, seconds: float, bound: tuple[float, float, str]) -> None:
    print(
        f"  {label:<44s} {seconds / bound[0]:9.2f}x the bound ({bound[0]:.4f} s; "
        f"{seconds / bound[1]:.2f}x with X Ad^T) (goal: at most 3x)"
    )
    print(f"    bound: {bound[2]}")


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def line(label: str, seconds: float, base: float | None = None) -> None:
    ratio = f"  {base / seconds:8.1f}x faster than lsim" if base else ""
    print(f"  {label:<44s} {seconds:9.4f} s{ratio}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenarios", type=int, default=100, help="records in the batch")
    ap.add_argument("--lsim-sample", type=int, default=3, help="lsim calls timed for the batch")
    ap.add_argument("--repeat", type=int, default=3, help="repeats (median of)")
    args = ap.parse_args()

    full = builtin("wing-gms").build().statespace()
    sub = full.subsystem(INPUTS, OUTPUTS)
    dt, n_t = 1e-4, 100001
    t = np.arange(n_t) * dt
    rng = np.random.default_rng(2024)
    u = rng.normal(size=(n_t, len(INPUTS)))
    abcd = (sub.A, sub.B, sub.C, sub.D)
    print(
        f"model wing-gms: {full.n_states} states, {len(full.inputs)} inputs, "
        f"{len(full.outputs)} outputs; {n_t} samples, dt = {dt} s"
    )

    # -- 0. every input and every output --------------------------------------------
    n, m, p = full.n_states, len(full.inputs), len(full.outputs)
    print(
        f"\n0. every input and every output: {m} inputs, {p} outputs, {n} states; one "
        "record, first-order hold"
    )
    ua = rng.normal(size=(n_t, m))
    abcd_a = (full.A, full.B, full.C, full.D)
    t_lsim_a, (_, y_lsim_a, x_lsim_a) = timed(lambda: lsim(abcd_a, ua, t, interp=True), 3)

    def one_call(states: bool = False, fresh: bool = True):
        if fresh:
            cold()
        return simulate_fast(full, ua, t, hold="foh", states=states)

    one_call()  # warm-up (imports, first touch of memory)
    t_cold_a, (_, y_fast_a) = timed(one_call, max(args.repeat, 5))
    t_warm_a, _ = timed(lambda: one_call(fresh=False), max(args.repeat, 5))
    t_st_a, (x_fast_a, _) = timed(lambda: one_call(True, fresh=False), args.repeat)
    fast_a = FastLTI.build(full, dt, "foh")
    print(f"  FastLTI: {fast_a.method}; {fast_a.reason}")
    line("scipy.signal.lsim (interp=True; outputs, states)", t_lsim_a)
    line("simulate_fast, one call with its build (cold)", t_cold_a, t_lsim_a)
    print("    (goal: at least 10x faster than lsim)")
    line("simulate_fast, build found in the cache", t_warm_a, t_lsim_a)
    line("simulate_fast, cached build, states too", t_st_a, t_lsim_a)
    bound_line("simulate_fast, cached build", t_warm_a, mm_bound(n_t, m, n, p, args.repeat))
    print("  largest differences, relative to the largest output (state) magnitude:")
    print(f"    gustwing vs lsim, outputs     {rel(y_fast_a, y_lsim_a):.2e}")
    print(f"    gustwing vs lsim, states      {rel(x_fast_a, x_lsim_a):.2e}")
    del y_lsim_a, x_lsim_a, y_fast_a, x_fast_a  # the batch below needs the memory

    # -- 1. one record -------------------------------------------------------------
    print(
        "\n1. the paper's case: 16 inputs (featherK.gust), 17 outputs (z, featherK.F_flap); "
        "one record, first-order hold (linear input between samples)"
    )
    t_build, fast = timed(lambda: (cold(), FastLTI.build(sub, dt, "foh"))[1], args.repeat)
    print(f"  FastLTI: {fast.method}; {fast.reason}")
    fast.simulate(u)  # warm-up
    t_fast, (_, y_fast) = timed(lambda: fast.simulate(u), max(args.repeat, 5))
    t_dense_build, dense = timed(lambda: FastLTI.build(sub, dt, "foh", "dense"), 1)
    dense.simulate(u)
    t_dense, (_, y_dense) = timed(lambda: dense.simulate(u), args.repeat)
    t_lsim, (_, y_lsim, _) = timed(lambda: lsim(abcd, u, t, interp=True), 2)
    sys_ct = control.ss(*abcd)
    t_ctrl, resp = timed(lambda: control.forced_response(sys_ct, t, u.T), 1)
    y_ctrl = np.asarray(resp.outputs).T
    line("scipy.signal.lsim (interp=True)", t_lsim)
    line("control.forced_response", t_ctrl, t_lsim)
    line("gustwing FastLTI.simulate", t_fast, t_lsim)
    line(f"gustwing FastLTI.build + simulate (build {t_build:.3f} s)", t_build + t_fast, t_lsim)
    t_one, _ = timed(lambda: (cold(), simulate_fast(sub, u, t, hold="foh"))[1], args.repeat)
    line("gustwing simulate_fast, one call with its build", t_one, t_lsim)
    bound_1 = mm_bound(n_t, len(INPUTS), sub.n_states, len(OUTPUTS), args.repeat)
    bound_line("gustwing FastLTI.simulate", t_fast, bound_1)
    line("gustwing FastLTI method='dense' simulate", t_dense, t_lsim)
    print("  largest differences, relative to the largest output magnitude:")
    print(f"    gustwing vs lsim              {rel(y_fast, y_lsim):.2e}")
    print(f"    gustwing vs control           {rel(y_fast, y_ctrl):.2e}")
    print(f"    control vs lsim               {rel(y_ctrl, y_lsim):.2e}")
    print(f"    gustwing dense vs lsim        {rel(y_dense, y_lsim):.2e}")

    print("\n1b. one record, zero-order hold (input held over each step)")
    fast0 = FastLTI.build(sub, dt, "zoh")
    fast0.simulate(u)
    t_fast0, (_, y_fast0) = timed(lambda: fast0.simulate(u), max(args.repeat, 5))
    t_lsim0, (_, y_lsim0, _) = timed(lambda: lsim(abcd, u, t, interp=False), 1)
    line("scipy.signal.lsim (interp=False)", t_lsim0)
    line("gustwing FastLTI.simulate", t_fast0, t_lsim0)
    print(f"    gustwing vs lsim              {rel(y_fast0, y_lsim0):.2e}")

    # -- 2. a batch of records -----------------------------------------------------
    nb, k = args.scenarios, min(args.lsim_sample, args.scenarios)
    print(f"\n2. a batch of {nb} records (first-order hold), each {n_t} samples x 16 inputs")
    ub = rng.normal(size=(nb, n_t, len(INPUTS)))
    t0 = time.perf_counter()
    _, yb = fast.simulate(ub)
    t_cold = time.perf_counter() - t0
    del yb
    t_batch, (_, yb) = timed(lambda: fast.simulate(ub), args.repeat)
    t0 = time.perf_counter()
    y_ref = [np.asarray(lsim(abcd, ub[i], t, interp=True)[1]) for i in range(k)]
    t_lsim_k = time.perf_counter() - t0
    t_lsim_all = t_lsim_k / k * nb
    print(f"  lsim timed on {k} records ({t_lsim_k:.2f} s) and extrapolated linearly to {nb}")
    line(f"{nb} x scipy.signal.lsim (extrapolated)", t_lsim_all)
    line(f"gustwing FastLTI.simulate, {nb} records", t_batch, t_lsim_all)
    line("  the same, first run (cold memory)", t_cold, t_lsim_all)
    line("  per record", t_batch / nb, t_lsim_all / nb)
    worst = max(rel(yb[i], y_ref[i]) for i in range(k))
    print(f"    gustwing vs lsim (the {k} records timed) {worst:.2e}")
    b0, b1, parts = bound_1
    bound_line(f"gustwing, {nb} records", t_batch, (nb * b0, nb * b1, f"{nb} x ({parts})"))


if __name__ == "__main__":
    main()
