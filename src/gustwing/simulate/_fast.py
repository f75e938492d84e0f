"""Fast exact simulation of linear time-invariant models, for long and many records.

:func:`simulate_lti` steps ``x[k+1] = Ad x[k] + Bd u[k]`` once per sample. That is
exact, but slow when a model has a hundred states and a record a hundred
thousand samples, and slower still for a hundred records. :class:`FastLTI`
discretises once, with the matrix exponential of an augmented matrix exactly as
:func:`scipy.signal.lsim` does (zero-order hold = ``interp=False``, first-order
hold = ``interp=True``), and then computes the *same* discrete-time response
with far fewer, far larger operations:

* **modal form** -- ``Ad`` is diagonalised, after balancing, in real block form
  (1x1 blocks for real eigenvalues, 2x2 rotation-scaling blocks for complex
  pairs), so that the state recurrence is elementwise. It is used when the
  eigenbasis is well conditioned (:data:`COND_MAX`, :data:`RECON_TOL`); for a
  defective or nearly defective ``Ad`` the recurrence keeps ``Ad`` ("dense").
* **lifting** -- records are cut into blocks of ``L`` samples. Given the states
  at the block starts, the outputs of every block are one matrix product (the
  free response) plus another (the block-Toeplitz matrix of Markov parameters
  times the block's inputs), for all blocks and records at once. The states at
  the block starts obey a recurrence with ``Ad**L``, solved in two levels
  (about ``2 sqrt(n_blocks)`` vectorised steps). No Python loop runs per sample.
* **decoupled channels** -- when orthogonal changes of input and output
  coordinates make the transfer matrix block diagonal (a model made of
  identical, symmetrically coupled parts, such as 16 feathers on one wing),
  each block is simulated with only its own modes, inputs and outputs. The
  blocks are the joint eigenspaces of a random element of the commutant of the
  modal residues; a decomposition is used only once it has been verified to
  reproduce all of them (:data:`DECOUPLE_TOL`).
* **chunking and threads** -- long records are processed in time chunks (the
  states carried over), so that the temporaries stay small and in cache; the
  records of a batch are shared out over the CPU cores (numpy releases the GIL
  in its loops), with BLAS on one thread (its matrices are small). One long
  record steps its states on one thread while an idle core, if there is one,
  computes the outputs of the chunks already stepped through.
* **inputs that share directions** -- where many inputs enter through few
  directions (forces on one mass), the engine sees only those directions.
* **a cache of builds** -- a build is kept, by the contents of the matrices, the
  step, the holds and the method, so that simulating one model again (a sweep, a
  script) does not build it again.

All of this is exact in exact arithmetic; in floating point the response agrees
with :func:`scipy.signal.lsim` to about ``1e-10`` of its scale or better.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import threading
from collections import OrderedDict
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._budget import check_allocation
from ..bondgraph._statespace import StateSpace
from ..errors import InputError, ModelError
from ._fast_channels import DECOUPLE_TOL, _decouple, _describe, _group_channels
from ._fast_drive import _idle_cores, _one_blas_thread, _run_full, _run_groups, _workers
from ._fast_engine import _Dyn, _engines
from ._fast_modal import COND_MAX, RECON_TOL, _real_modal
from ._lti import discretise

__all__ = ["FastLTI", "simulate_fast", "COND_MAX", "RECON_TOL", "DECOUPLE_TOL"]

# batches of at least this many samples (all records) are shared out over the cores
_MIN_THREAD_SAMPLES = 200_000
# one long record whose simulation takes at least this many flops has its outputs
# computed on a pool of threads (about 30 ms of work on one core: the threads' start
# and the hand-over of each chunk are paid many times over)
_MIN_PIPELINE_FLOPS = 5e8

# Built models, by the contents of their matrices, the step, the holds and the method:
# a sweep or a script simulates the same model many times, and a build (the matrix
# exponential, the eigenbasis, the channel search) costs as much as a long simulation.
# Models up to _CACHE_STATES states only: larger ones' engines hold large tables.
_CACHE: OrderedDict[bytes, Any] = OrderedDict()
_CACHE_SIZE = 8
_CACHE_STATES = 1000
_CACHE_LOCK = threading.Lock()


def _cache_key(ss: StateSpace, dt: float, holds: tuple[str, ...], method: str) -> bytes:
    h = hashlib.blake2b(digest_size=16)
    for M in (ss.A, ss.B, ss.C, ss.D):
        h.update(repr(M.shape).encode())
        h.update(np.ascontiguousarray(M, dtype=float).tobytes())
    h.update(repr((float(dt), holds, method)).encode())
    return h.digest()


# -- argument checks -------------------------------------------------------------------


def _check_holds(hold: str | Sequence[str], m: int, where: str) -> tuple[str, ...]:
    if isinstance(hold, str):
        if hold.lower() not in ("zoh", "foh"):
            raise InputError(f"{where}: hold must be 'zoh' or 'foh', found {hold!r}")
        return (hold.lower(),) * m
    items = tuple(hold)
    if len(items) != m:
        raise InputError(
            f"{where}: hold must be 'zoh', 'foh' or one of them per input ({m}), "
            f"found {len(items)} values"
        )
    for h in items:
        if str(h).lower() not in ("zoh", "foh"):
            raise InputError(f"{where}: hold must be 'zoh' or 'foh', found {h!r}")
    return tuple(str(h).lower() for h in items)


def _check_model(ss: Any, where: str) -> StateSpace:
    if not isinstance(ss, StateSpace):
        raise ModelError(f"{where}: ss must be a StateSpace, found {type(ss).__name__}")
    for key in ("A", "B", "C", "D"):
        if not np.all(np.isfinite(getattr(ss, key))):
            raise ModelError(f"{where}: model '{ss.name}': {key} has NaN or inf entries")
    return ss


# -- the public object -----------------------------------------------------------------


@dataclass(frozen=True)
class FastLTI:
    """A state-space model discretised once, for fast exact simulation on a uniform grid.

    Build with :meth:`FastLTI.build`, then call :meth:`simulate` with one input
    record or a batch of them. The response equals that of
    :func:`scipy.signal.lsim` (``interp=False`` for ``hold="zoh"``, ``True``
    for ``"foh"``) and of :func:`gustwing.simulate.simulate_lti` up to rounding.

    Attributes
    ----------
    ss : StateSpace
        The model.
    dt : float
        Sample interval (s).
    hold : tuple of str
        ``"zoh"`` or ``"foh"`` per input.
    method : {"modal", "dense"}
        How the state recurrence is solved: in the (real block) eigenbasis of
        ``Ad``, or with ``Ad`` itself.
    reason : str
        Why: the conditioning figures or the cause of the fallback, and the
        channel structure found (or why none is used).
    channels : tuple of (int, int, int)
        ``(inputs, outputs, modes)`` of each decoupled channel that carries the
        input-output path; one entry (all inputs, outputs and states) when the
        model does not decouple.
    cond : float
        2-norm condition number of the balanced real eigenbasis of ``Ad``
        (``inf`` where it was not computed: "dense" requested).
    """

    ss: StateSpace
    dt: float
    hold: tuple[str, ...]
    method: str
    reason: str
    channels: tuple[tuple[int, int, int], ...]
    cond: float
    _parts: dict = field(repr=False, compare=False)

    @classmethod
    def build(
        cls,
        ss: StateSpace,
        dt: float,
        hold: str | Sequence[str] = "zoh",
        method: str = "auto",
    ) -> FastLTI:
        """Discretise ``ss`` over steps of ``dt`` and prepare the fast recurrence.

        The last builds (of models up to 1000 states) are cached by the contents of
        the matrices, ``dt``, ``hold`` and ``method``: building the same model again
        costs a hash of its matrices.

        Parameters
        ----------
        ss : StateSpace
            The model.
        dt : float
            Sample interval (s), > 0.
        hold : {"zoh", "foh"} or sequence of them, default "zoh"
            Zero-order hold (``u[k]`` held over ``[t[k], t[k+1])``) or first-order
            hold (linear between samples), for all inputs or per input.
        method : {"auto", "modal", "dense"}, default "auto"
            "modal" uses the eigenbasis of ``Ad`` and raises :class:`ModelError`
            (saying why) when ``Ad`` is defective or its eigenbasis ill-conditioned
            (:data:`COND_MAX`, :data:`RECON_TOL`); "dense" keeps ``Ad``; "auto"
            tries "modal" and falls back to "dense", saying why in :attr:`reason`.

        Raises
        ------
        InputError
            Bad ``dt``, ``hold`` or ``method``.
        ModelError
            ``ss`` is not a StateSpace or has non-finite matrices; "modal" on a
            model without a well-conditioned eigenbasis.
        """
        with _one_blas_thread():  # small dense linear algebra
            return cls._build(ss, dt, hold, method)

    @classmethod
    def _build(cls, ss, dt, hold, method) -> FastLTI:
        where = "FastLTI.build"
        ss = _check_model(ss, where)
        try:
            dt = float(dt)
        except (TypeError, ValueError):
            raise InputError(f"{where}: dt must be a number, found {dt!r}") from None
        if not (math.isfinite(dt) and dt > 0):
            raise InputError(f"{where}: dt must be finite and > 0, found {dt!r}")
        key = str(method).lower()
        if key not in ("auto", "modal", "dense"):
            raise InputError(
                f"{where}: method must be 'auto', 'modal' or 'dense', found {method!r}"
            )
        n, m = ss.B.shape
        p = ss.C.shape[0]
        holds = _check_holds(hold, m, where)
        ckey = _cache_key(ss, dt, holds, key) if n <= _CACHE_STATES else None
        with _CACHE_LOCK:
            hit = _CACHE.get(ckey) if ckey is not None else None
            if hit is not None:
                _CACHE.move_to_end(ckey)
        if hit is not None:  # the same matrices: only the names may differ
            return dataclasses.replace(hit, ss=ss)
        Ad, Bd0, Bd1 = discretise(ss.A, ss.B, dt, holds)
        # first-order hold as a zero-order-hold system in xi = x - Bd1 u:
        # xi[k+1] = Ad xi[k] + (Bd0 + Ad Bd1) u[k], y = C xi + (D + C Bd1) u
        Bh = Bd0 + Ad @ Bd1
        Dh = ss.D + ss.C @ Bd1
        foh = np.array([h == "foh" for h in holds], dtype=bool)
        parts: dict[str, Any] = {"foh": foh}
        md, why, cond = None, "", math.inf
        if key != "dense" and n:
            md, why, cond = _real_modal(Ad)
            if md is None and key == "modal":
                raise ModelError(f"{where}: model '{ss.name}': method 'modal' impossible: {why}")
        chans: tuple[tuple[int, int, int], ...] = ((m, p, n),)
        if n == 0:
            method_, cond = "modal", 1.0
            reason = "modal: no states, the output is the feed-through"
            dyn = _Dyn("modal", np.zeros((1, 0)), np.zeros((1, 0)))
            z = np.zeros((0, m))
            parts.update(T=np.zeros((0, 0)), scale=np.zeros(0), Bm1=z)
            parts.update(_engines(dyn, z, np.zeros((p, 0)), Dh, np.zeros((0, 0)), z))
        elif md is not None:
            method_, cond = "modal", md.cond
            reason = (
                f"modal: balanced eigenbasis condition number {md.cond:.3g} <= "
                f"{COND_MAX:.0e}, reconstruction error {md.recon:.2g}"
            )
            Bm = np.linalg.solve(md.T, Bh / md.scale[:, None])
            Bm1 = np.linalg.solve(md.T, Bd1 / md.scale[:, None])
            Cm = (ss.C * md.scale) @ md.T
            dyn = _Dyn("modal", md.lr[None], md.lc[None])
            parts.update(T=md.T, scale=md.scale, Bm1=Bm1)
            parts.update(_engines(dyn, Bm, Cm, Dh, md.scale[:, None] * md.T, Bd1))
            channels, why_not = _decouple(md, Bm, Cm, Dh, Bm1, foh)
            if channels is None:
                reason += f"; one channel ({why_not})"
            else:
                groups = _group_channels(channels)
                cost = sum(g.copies * g.engine.flops_per_sample() for g in groups)
                cost += 2 * (m * m + p * p)
                full = parts["out"].flops_per_sample() + parts["inputs"].flops_per_sample(m)
                if cost < 0.8 * full:
                    parts["groups"] = groups
                    reason += "; " + _describe(channels)
                    chans = tuple(
                        (g.engine.m, g.engine.p, g.engine.n)
                        for g in groups
                        for _ in range(g.qin.shape[0])
                    )
                else:
                    reason += "; one channel (decoupled channels would not be cheaper)"
        else:
            method_ = "dense"
            reason = "dense: " + (why or "requested")
            dyn = _Dyn("dense", P=Ad.T.copy())
            parts.update(T=np.eye(n), scale=np.ones(n), Bm1=Bd1)
            parts.update(_engines(dyn, Bh, ss.C.copy(), Dh, np.eye(n), Bd1))
        built = cls(ss, dt, holds, method_, reason, chans, float(cond), parts)
        if ckey is not None:
            with _CACHE_LOCK:
                _CACHE[ckey] = built
                while len(_CACHE) > _CACHE_SIZE:
                    _CACHE.popitem(last=False)
        return built

    def simulate(
        self,
        u: np.ndarray,
        x0: np.ndarray | Sequence[float] | None = None,
        states: bool = False,
    ) -> tuple[np.ndarray | None, np.ndarray]:
        """Response to one input record or a batch of them.

        Parameters
        ----------
        u : numpy.ndarray
            Inputs at the sample times, ``(n_t, n_inputs)`` for one record or
            ``(n_batch, n_t, n_inputs)`` for a batch (a 1-D array for one input).
        x0 : array_like, optional
            State at the first sample: ``(n_states,)`` for every record, or
            ``(n_batch, n_states)``; zeros by default.
        states : bool, default False
            Also return the states (``n_states`` values per sample, often far
            more than the outputs).

        Returns
        -------
        x : numpy.ndarray or None
            States ``(n_t, n_states)`` or ``(n_batch, n_t, n_states)`` if asked.
        y : numpy.ndarray
            Outputs ``(n_t, n_outputs)`` or ``(n_batch, n_t, n_outputs)``.

        Raises
        ------
        InputError
            Wrong shapes, non-finite values.
        """
        where = "FastLTI.simulate"
        n, m = self.ss.B.shape
        p = self.ss.C.shape[0]
        if u is None:
            raise InputError(f"{where}: u must be an array of (n_t, {m}) inputs, found None")
        u = np.asarray(u, dtype=float)
        shape = u.shape
        if u.ndim == 1 and m == 1:
            u = u[:, None]
        single = u.ndim == 2
        if single:
            u = u[None]
        if u.ndim != 3 or u.shape[2] != m or u.shape[1] == 0:
            raise InputError(
                f"{where}: u must be (n_t, {m}) or (n_batch, n_t, {m}) with n_t >= 1 "
                f"(inputs {self.ss.inputs}), found shape {shape}"
            )
        if not (np.isfinite(np.sum(u)) or np.all(np.isfinite(u))):  # the sum: no temporary
            raise InputError(f"{where}: u must be finite, found NaN or inf")
        nbt, n_t, _ = u.shape
        if x0 is not None:
            x0 = np.asarray(x0, dtype=float)
            if x0.shape == (n,):
                x0 = np.broadcast_to(x0, (nbt, n))
            elif single or x0.shape != (nbt, n):
                raise InputError(
                    f"{where}: x0 must have {n} values (one per state)"
                    + ("" if single else f" or be ({nbt}, {n}), one row per record")
                    + f", found shape {x0.shape}"
                )
            if not np.all(np.isfinite(x0)):
                raise InputError(f"{where}: x0 must be finite, found NaN or inf")
            if not np.any(x0):
                x0 = None
        check_allocation(
            where, n_t, p + (n if states else 0), n_batch=nbt, hint="use fewer or shorter records"
        )
        y = np.empty((nbt, n_t, p))
        x = np.empty((nbt, n_t, n)) if states else None

        def run(a: int, b: int, pool: ThreadPoolExecutor | None = None) -> None:
            xa = None if x0 is None else x0[a:b]
            if full_path:
                xs = None if x is None else x[a:b]
                _run_full(self._parts, u[a:b], xa, y[a:b], xs, pool)
            else:
                _run_groups(self._parts, u[a:b], xa, y[a:b])

        # records are independent: share them out over the cores (numpy releases the
        # GIL in its loops and matrix products)
        big = nbt * n_t >= _MIN_THREAD_SAMPLES
        full_path = states or "groups" not in self._parts
        workers = min(nbt, _workers()) if big else 1
        # the matrix products are small: on one BLAS thread each (more threads only
        # contend, the more so on a busy machine), the records over the cores
        with _one_blas_thread():
            if workers > 1:
                cuts = np.linspace(0, nbt, workers + 1).round().astype(int)
                with ThreadPoolExecutor(workers) as pool:
                    list(pool.map(run, cuts[:-1], cuts[1:]))
            elif full_path and self._pipelined(nbt * n_t) and _idle_cores() >= 1:
                # one long record: the states are sequential, but the outputs of the
                # chunks already stepped through can be computed on an idle core (on
                # a busy one the threads only contend: measured 30 % slower)
                with ThreadPoolExecutor(2) as pool:
                    run(0, nbt, pool)
            else:
                run(0, nbt)
        if single:
            return (None if x is None else x[0]), y[0]
        return x, y

    def _pipelined(self, samples: int) -> bool:
        return samples * self._parts["out"].flops_per_sample() >= _MIN_PIPELINE_FLOPS


def simulate_fast(
    ss: StateSpace,
    u: np.ndarray | None,
    t: np.ndarray,
    x0: np.ndarray | Sequence[float] | None = None,
    hold: str | Sequence[str] = "zoh",
    method: str = "auto",
    states: bool = False,
) -> tuple[np.ndarray | None, np.ndarray]:
    """Simulate ``ss`` on the uniform grid ``t`` with :class:`FastLTI`.

    Parameters
    ----------
    ss : StateSpace
        The model.
    u : numpy.ndarray or None
        Inputs at ``t``: ``(n_t, n_inputs)``, or ``(n_batch, n_t, n_inputs)`` for a
        batch of records (None for a model without inputs).
    t : numpy.ndarray
        Uniformly spaced, increasing times (s), ``(n_t,)``; ``x0`` is the state at
        ``t[0]``.
    x0, hold, method, states
        As for :meth:`FastLTI.build` and :meth:`FastLTI.simulate`.

    Returns
    -------
    x : numpy.ndarray or None
        The states if ``states``, else None.
    y : numpy.ndarray
        The outputs, ``(n_t, n_outputs)`` or ``(n_batch, n_t, n_outputs)``.

    Raises
    ------
    InputError
        A non-uniform, non-increasing or non-finite ``t``; bad ``u``, ``x0``,
        ``hold`` or ``method``.
    ModelError
        As for :meth:`FastLTI.build`.
    """
    where = "simulate_fast"
    ss = _check_model(ss, where)
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise InputError(f"{where}: t must be a non-empty 1-D array, found shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise InputError(f"{where}: t must be finite, found NaN or inf")
    n_t = t.size
    h = 1.0
    if n_t > 1:
        steps = np.diff(t)
        h = (t[-1] - t[0]) / (n_t - 1)
        if h <= 0.0 or np.max(np.abs(steps - h)) > 1e-9 * h:
            raise InputError(
                f"{where}: t must be increasing and uniformly spaced, found steps from "
                f"{float(steps.min())!r} to {float(steps.max())!r} s"
            )
    m = len(ss.inputs)
    if u is None:
        if m:
            raise InputError(f"{where}: u must be ({n_t}, {m}) for inputs {ss.inputs}, found None")
        u = np.zeros((n_t, 0))
    u = np.asarray(u, dtype=float)
    if u.ndim == 1 and m == 1:
        u = u[:, None]
    if u.ndim not in (2, 3) or u.shape[-2] != n_t or u.shape[-1] != m:
        raise InputError(
            f"{where}: u must be ({n_t}, {m}) or (n_batch, {n_t}, {m}) (times x inputs "
            f"{ss.inputs}), found shape {u.shape}"
        )
    fast = FastLTI.build(ss, h, hold, method)
    return fast.simulate(u, x0, states)
