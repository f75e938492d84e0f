"""The chunked drivers of :meth:`gustwing.simulate._fast.FastLTI.simulate`.

Records and samples in chunks (the states carried over), through one engine or
the decoupled channels' engines; and the thread settings they run under.
"""

from __future__ import annotations

import os
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor, wait

import numpy as np
from threadpoolctl import ThreadpoolController

from ._fast_channels import _Group
from ._fast_engine import _Engine, _InputMap, _scale_modal

# bytes of temporaries per chunk of samples
_CHUNK_BYTES = 16 * 2**20
_MIN_CHUNK_SAMPLES = 4096
# chunks whose outputs may wait for a thread of the pool (their states are held)
_IN_FLIGHT = 4


def _modal_start(
    parts: dict, u0: np.ndarray, x0: np.ndarray | None, foh: bool
) -> np.ndarray | None:
    """Modal start states ``T^-1 (x0 - Bd1 u0) / scale`` (``(R, n)``), or None if zero."""
    s = None
    if foh and np.any(u0):
        s = -(u0 @ parts["Bm1"].T)
    if x0 is not None:
        q0 = np.linalg.solve(parts["T"], (x0 / parts["scale"]).T).T
        s = q0 if s is None else s + q0
    return s


def _run_full(parts: dict, u, x0, y, x, pool: ThreadPoolExecutor | None = None) -> None:
    """Simulate through one engine, in chunks of records and samples. With a ``pool``,
    the outputs of each chunk are computed on its threads while this one goes on with
    the states of the next chunks (the only sequential part)."""
    eng: _Engine = parts["states"].get() if x is not None else parts["out"]
    imap: _InputMap = parts["inputs"]
    nbt, n_t, m = u.shape
    p, L, me = y.shape[2], eng.L, eng.m
    R, Tc = _chunks(nbt, n_t, eng.floats_per_sample() + m + eng.p, 64)
    foh = bool(parts["foh"].any())
    if eng.n == 0:
        pool = None
    pending: deque[Future] = deque()

    def target(r0: int, r1: int, k0: int, k1: int, nb: int) -> np.ndarray | None:
        """Where the engine may write the outputs itself: a record's whole blocks."""
        if x is None and r1 - r0 == 1 and k1 - k0 == nb * L:
            return y[r0, k0:k1].reshape(nb, L * p)
        return None

    def finish(Y: np.ndarray, r0: int, r1: int, k0: int, k1: int, nb: int) -> None:
        Y = Y.reshape(r1 - r0, nb * L, eng.p)[:, : k1 - k0]
        y[r0:r1, k0:k1] = Y[..., :p]
        if x is not None:
            x[r0:r1, k0:k1] = Y[..., p:]

    def outputs_then_finish(buf, Ub, r0: int, r1: int, k0: int, k1: int, nb: int) -> None:
        out = target(r0, r1, k0, k1, nb)
        Y = eng.outputs(buf, Ub, nb, out)
        if Y is not out:  # else written in place
            finish(Y, r0, r1, k0, k1, nb)

    try:
        for r0 in range(0, nbt, R):
            r1 = min(nbt, r0 + R)
            rr = r1 - r0
            s0 = _modal_start(parts, u[r0:r1, 0], None if x0 is None else x0[r0:r1], foh)
            s = None if s0 is None else s0[None]
            for k0 in range(0, n_t, Tc):
                k1 = min(n_t, k0 + Tc)
                tc, nb = k1 - k0, -(-(k1 - k0) // L)
                uc = u[r0:r1, k0:k1]
                if imap.R is None and tc == nb * L:
                    Ub = uc.reshape(1, rr, nb, L * me)  # whole blocks: a view, no copy
                else:
                    Ub = np.empty((1, rr, nb * L, me))
                    if imap.R is None:
                        Ub[0, :, :tc] = uc
                    else:  # the few input directions the engine needs
                        np.matmul(uc, imap.RT, out=Ub[0, :, :tc])
                    Ub[0, :, tc:] = 0.0
                    Ub = Ub.reshape(1, rr, nb, L * me)
                if eng.n == 0:  # feed-through only
                    Y, s = eng.run(Ub, s, rr, nb)
                    finish(Y, r0, r1, k0, k1, nb)
                    continue
                buf, s = eng.states(Ub, s, rr, nb)
                if pool is None:
                    outputs_then_finish(buf, Ub, r0, r1, k0, k1, nb)
                    continue
                pending.append(pool.submit(outputs_then_finish, buf, Ub, r0, r1, k0, k1, nb))
                while len(pending) > _IN_FLIGHT:  # bounded memory
                    pending.popleft().result()
    except BaseException:
        wait(pending)  # no thread may write into y once the caller has it back
        raise
    for f in pending:
        f.result()


def _run_groups(parts: dict, u, x0, y) -> None:
    groups: list[_Group] = parts["groups"]
    full: _Engine = parts["out"]
    nbt, n_t, m = u.shape
    fps = m + 2 * y.shape[2] + sum(g.copies * g.engine.floats_per_sample() for g in groups)
    if x0 is not None:
        fps += full.floats_per_sample()
    R, Tc = _chunks(nbt, n_t, fps, 64)
    foh = parts["foh"]
    # every channel's outputs side by side, then one product to the model's outputs (a
    # product per channel has a short inner dimension, and each adds a pass over y)
    qout = [g.qoutT if g.engine.p == 1 else g.qoutT.reshape(-1, y.shape[2]) for g in groups]
    Q = np.vstack(qout) if qout else np.zeros((0, y.shape[2]))
    for r0 in range(0, nbt, R):
        r1 = min(nbt, r0 + R)
        rr = r1 - r0
        st: list[np.ndarray | None] = [None] * len(groups)
        u0 = u[r0:r1, 0] * foh
        if np.any(u0):
            for i, g in enumerate(groups):
                if g.engine.n:
                    # xi[0] = -Bd1 u[0]: per mode -kappa (b . u[0])
                    base = (u0 @ g.qin) @ np.swapaxes(g.engine.B, 1, 2)  # (channels, rr, n)
                    base = base.reshape(g.engine.G, -1, g.engine.n)
                    st[i] = _scale_modal(base, -g.kr, -g.kc, g.engine.dyn.nr)
        sf = None
        if x0 is not None:
            sf = _modal_start(parts, u[r0:r1, 0], x0[r0:r1], False)[None]
        for k0 in range(0, n_t, Tc):
            k1 = min(n_t, k0 + Tc)
            tc = k1 - k0
            uc = u[r0:r1, k0:k1]
            yc = y[r0:r1, k0:k1]
            Z = np.empty((rr, tc, Q.shape[0]))
            col = 0
            for i, g in enumerate(groups):
                eng, nch = g.engine, g.qin.shape[0]
                L, nb = eng.L, -(-tc // eng.L)
                Ub = np.empty((nch, rr, nb * L, eng.m))
                Ub[:, :, tc:] = 0.0
                if eng.m == 1:  # all channels at once: (channels, m) @ (m, tc) per record
                    np.matmul(g.qinT, uc.transpose(0, 2, 1), out=Ub[:, :, :tc, 0].swapaxes(0, 1))
                else:
                    for c in range(nch):
                        np.matmul(uc, g.qin[c], out=Ub[c, :, :tc])
                # copies of one channel are extra rows of its engine
                Ub = Ub.reshape(eng.G, g.copies * rr, nb, L * eng.m)
                Y, st[i] = eng.run(Ub, st[i], g.copies * rr, nb)
                Y = Y.reshape(nch, rr, nb * L, eng.p)[:, :, :tc]
                if eng.p == 1:  # the channels' single outputs, sample by sample
                    Z[..., col : col + nch] = Y[..., 0].transpose(1, 2, 0)
                else:
                    Z[..., col : col + nch * eng.p] = Y.transpose(1, 2, 0, 3).reshape(
                        rr, tc, nch * eng.p
                    )
                col += nch * eng.p
            np.matmul(Z, Q, out=yc)  # zero without groups
            if sf is not None:
                L, nb = full.L, -(-tc // full.L)
                Yf, sf = full.run(None, sf, rr, nb)
                y[r0:r1, k0:k1] += Yf.reshape(rr, nb * L, full.p)[:, :tc]


_CONTROLLER: list[ThreadpoolController] = []


def _one_blas_thread():
    """A context in which BLAS runs on one thread (the controller, costly to make, is
    made once)."""
    if not _CONTROLLER:
        _CONTROLLER.append(ThreadpoolController())
    return _CONTROLLER[0].limit(limits=1, user_api="blas")


def _workers() -> int:
    try:
        k = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        k = os.cpu_count() or 1
    return max(1, min(k, 8))


def _idle_cores() -> int:
    """Cores of this process's share that the rest of the machine leaves idle, by the
    1-minute load average (which counts this process too, when it has been running)."""
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):  # pragma: no cover - not Unix
        return 0
    return max(0, int(_workers() - load))


def _chunks(n_rows: int, n_t: int, floats_per_sample: float, align: int) -> tuple[int, int]:
    """Records and samples (a multiple of ``align``) per chunk.

    A chunk holds about ``_CHUNK_BYTES`` of temporaries. Several records per
    chunk make each vectorised step of the recurrences longer (fewer steps in
    all), down to ``_MIN_CHUNK_SAMPLES`` samples per record and chunk.
    """
    S = max(align, int(_CHUNK_BYTES / (8 * max(1.0, floats_per_sample))))
    Tc = max(min(S // n_rows, n_t), min(_MIN_CHUNK_SAMPLES, n_t, S))
    if Tc < n_t:
        Tc = max(align, Tc // align * align)
    return max(1, min(n_rows, S // Tc)), Tc
