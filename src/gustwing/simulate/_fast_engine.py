"""The block-lifted recurrence engine of :class:`~gustwing.simulate._fast.FastLTI`.

Stacked channels' state maps (:class:`_Dyn`, modal or dense) and the engine that
simulates them in blocks of ``L`` samples (:class:`_Engine`): the states at the
block starts from a two-level recurrence with ``Ad**L``, the outputs of every
block from matrix products.
"""

from __future__ import annotations

import math
import threading
from typing import Any

import numpy as np
from scipy.linalg import blas

# weight of the recurrence against the Toeplitz products in the choice of block length
_L_WORK = 100
# dense fallback: cap on the elements of the table of powers of Ad**L
_MAX_POWER_ELEMENTS = 4_000_000
# coefficients below this are set to zero (they are irrelevant, and subnormal
# numbers make floating-point arithmetic very slow)
_TINY = 1e-200
# modal channels with at most this many states also keep their dynamics as matrices
_SMALL_MODAL = 64


def _flush(a: np.ndarray) -> np.ndarray:
    a[np.abs(a) < _TINY] = 0.0
    return a


# -- dynamics of stacked channels ------------------------------------------------------


def _coef(c: np.ndarray, ndim: int) -> np.ndarray:
    """``(G, k)`` coefficients shaped to broadcast over ``(G, ..., k)`` arrays."""
    return c.reshape(c.shape[0], *((1,) * (ndim - 2)), c.shape[-1])


class _Dyn:
    """The map ``z -> z P`` of row-vector states of ``G`` stacked channels.

    Modal (``kind == "modal"``): the states are ``nr`` real modes followed by
    ``nc`` complex pairs ``(q1, q2)``, interleaved; a pair of eigenvalue
    ``lam`` maps ``zeta = q1 - i q2`` to ``lam zeta``, i.e. the complex view
    ``w = q1 + i q2`` of the pair to ``conj(lam) w``. Small modal channels are
    also held as (block-diagonal) matrices, since one small matrix product costs
    less than the several elementwise operations. Dense (``G == 1``): a matrix.
    """

    def __init__(self, kind: str, lr=None, lc=None, P=None) -> None:
        self.kind = kind
        if kind == "modal":
            self.lr = np.asarray(lr, dtype=float)  # (G, nr)
            self.lc = np.asarray(lc, dtype=complex)  # (G, nc): the eigenvalues, Im > 0
            self.G, self.nr = self.lr.shape
            self.nc = self.lc.shape[1]
            self.n = self.nr + 2 * self.nc
            self._wc = np.conj(self.lc)
            self.M = None
            if self.n <= _SMALL_MODAL:
                M = np.zeros((self.G, self.n, self.n))
                i = np.arange(self.nr)
                M[:, i, i] = self.lr
                j = self.nr + 2 * np.arange(self.nc)
                M[:, j, j] = M[:, j + 1, j + 1] = self.lc.real
                M[:, j + 1, j] = self.lc.imag
                M[:, j, j + 1] = -self.lc.imag
                self.M = M
        else:
            self.M = np.asarray(P, dtype=float)[None]
            self.G, self.nr, self.nc = 1, 0, 0
            self.n = self.M.shape[1]

    def power(self, k: int) -> _Dyn:
        if self.kind == "modal":
            return _Dyn("modal", _flush(self.lr**k), _flush(self.lc**k))
        return _Dyn("dense", P=_flush(np.linalg.matrix_power(self.M[0], k)))

    def transpose(self) -> _Dyn:
        if self.kind == "modal":
            return _Dyn("modal", self.lr, np.conj(self.lc))
        return _Dyn("dense", P=self.M[0].T)

    def matrix(self, ndim: int) -> np.ndarray:
        """The matrices, shaped to multiply ``(G, ..., n)`` states of ``ndim`` axes."""
        return self.M.reshape(self.G, *((1,) * (ndim - 3)), self.n, self.n)

    def acc(self, dst: np.ndarray, src: np.ndarray) -> None:
        """``dst += src P`` for states on the last axis, ``(G, ..., n)``."""
        # matrix products where they are few (each costs a call), else elementwise
        if self.M is not None and (self.kind == "dense" or math.prod(src.shape[:-2]) <= 16):
            dst += src @ self.matrix(src.ndim)
            return
        nd = max(dst.ndim, src.ndim)
        _acc_modal(dst, src, _coef(self.lr, nd), _coef(self._wc, nd), self.nr)


def _acc_modal(dst, src, lr, wc, nr) -> None:
    """``dst += src P`` with real factors ``lr`` and complex ones ``wc`` (broadcast)."""
    if nr:
        dst[..., :nr] += src[..., :nr] * lr
    if dst.shape[-1] > nr:
        dv = dst[..., nr:].view(np.complex128)
        dv += src[..., nr:].view(np.complex128) * wc


def _scale_modal(src: np.ndarray, kr: np.ndarray, kc: np.ndarray, nr: int) -> np.ndarray:
    """Each mode's state times a factor: real ``kr`` for real modes, complex ``kc``
    (acting on ``zeta = q1 - i q2``) for pairs. ``src`` is ``(G, R, n)``."""
    out = np.empty_like(src)
    out[..., :nr] = src[..., :nr] * _coef(kr, 3)
    if src.shape[-1] > nr:
        out[..., nr:].view(np.complex128)[...] = src[..., nr:].view(np.complex128) * _coef(
            np.conj(kc), 3
        )
    return out


# -- the lifted engine -----------------------------------------------------------------


def _choose_L(m: int, p: int, n: int, dense: bool) -> int:
    """Block length (a power of two) balancing the Toeplitz products (~L m p per
    sample) against the recurrence over blocks (~n / L, or ~n^2 / L if dense)."""
    work = (n * n / 4 + _L_WORK * n) if dense else _L_WORK * n
    L = math.sqrt(work / max(1, m * p))
    return int(min(64, max(1, 2 ** round(math.log2(max(L, 1.0))))))


class _Engine:
    """Block-lifted simulation of ``G`` stacked channels of one shape.

    ``z[k+1] = z[k] Phi^T + u[k] B^T``, ``y[k] = z[k] C^T + u[k] D^T`` in blocks
    of ``L`` samples: the state increments ``W = U_b Gam`` of every block, the
    states ``S`` at the block starts from ``S[b+1] = S[b] P + W[b]`` with
    ``P = (Phi^T)^L``, and the outputs ``Y_b = S[b] O + U_b Tt``.
    """

    def __init__(self, dyn: _Dyn, B: np.ndarray, C: np.ndarray, D: np.ndarray, L: int) -> None:
        G, n, m = B.shape
        p = C.shape[1]
        self.dyn, self.G, self.n, self.m, self.p, self.L = dyn, G, n, m, p, L
        self.B = B
        self.P = dyn.power(L)
        self._tables: dict[int, tuple] = {}
        # rows of B^T propagated: X[k] = B^T (Phi^T)^k, (G, m, n)
        X = np.zeros((L, G, m, n))
        X[0] = np.swapaxes(B, 1, 2)
        for k in range(1, L):
            dyn.acc(X[k], X[k - 1])
        # rows of C propagated: Yc[j] = C Phi^j, (G, p, n)
        dynT = dyn.transpose()
        Yc = np.zeros((L, G, p, n))
        Yc[0] = C
        for j in range(1, L):
            dynT.acc(Yc[j], Yc[j - 1])
        self.Gam = _flush(np.concatenate([X[L - 1 - i] for i in range(L)], axis=1))
        self.O = _flush(np.concatenate([np.swapaxes(Yc[j], 1, 2) for j in range(L)], axis=2))
        # Markov parameters, transposed: h[0] = D^T, h[k] = B^T (Phi^T)^(k-1) C^T
        h = np.empty((L, G, m, p))
        h[0] = np.swapaxes(D, 1, 2)
        for k in range(1, L):
            h[k] = X[k - 1] @ np.swapaxes(C, 1, 2)
        Tt = np.zeros((G, L * m, L * p))
        for i in range(L):
            for j in range(i, L):
                Tt[:, i * m : (i + 1) * m, j * p : (j + 1) * p] = h[j - i]
        self.Tt = _flush(Tt)

    def flops_per_sample(self) -> float:
        m, n, p, L = self.m, self.n, self.p, self.L
        chain = (2 * n * n if self.dyn.M is not None else 8 * n) / L
        return self.G * (2 * m * n + 2 * p * n + 2 * L * m * p + chain)

    def floats_per_sample(self) -> float:
        """Temporaries per sample and record (for sizing chunks)."""
        return self.G * (self.m + 2 * self.p + 3 * self.n / self.L)

    def _layout(self, nb: int) -> tuple[int, int]:
        L2 = max(1, math.isqrt(nb))
        if self.dyn.M is not None:
            L2 = max(1, min(L2, _MAX_POWER_ELEMENTS // max(1, self.n * self.n)))
        return L2, -(-nb // L2)

    def run(
        self, Ub: np.ndarray | None, s0: np.ndarray | None, R: int, nb: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Outputs ``(G, R, nb, L p)`` for block inputs ``Ub`` ``(G, R, nb, L m)``
        (None: zero) from start states ``s0`` ``(G, R, n)`` (None: zero), and the
        states after the last block."""
        G, n, L, p = self.G, self.n, self.L, self.p
        if n == 0:
            forced = Ub is not None and self.m > 0
            Y = Ub @ self.Tt[:, None] if forced else np.zeros((G, R, nb, L * p))
            return Y, np.zeros((G, R, 0))
        buf, end = self.states(Ub, s0, R, nb)
        return self.outputs(buf, Ub, nb), end

    def states(
        self, Ub: np.ndarray | None, s0: np.ndarray | None, R: int, nb: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """The sequential part of :meth:`run` (``n > 0``): the states at the block starts,
        ``buf[:, :, :nb]``, and after the last block."""
        G, n = self.G, self.n
        L2, nsb = self._layout(nb)
        buf = np.empty((G, R, L2 * nsb + 1, n))
        buf[:, :, 0] = 0.0 if s0 is None else s0
        if Ub is not None and self.m > 0:
            np.matmul(Ub, self.Gam[:, None], out=buf[:, :, 1 : nb + 1])
        else:
            buf[:, :, 1 : nb + 1] = 0.0
        buf[:, :, nb + 1 :] = 0.0
        self._chain(buf, L2, nsb)
        return buf, buf[:, :, nb].copy()

    def outputs(
        self, buf: np.ndarray, Ub: np.ndarray | None, nb: int, out: np.ndarray | None = None
    ) -> np.ndarray:
        """The rest of :meth:`run`, independent from block to block: the outputs. With
        ``out`` (one channel, one record: ``(nb, L p)``, C-ordered), written there."""
        forced = Ub is not None and self.m > 0
        if out is not None and self.G == 1 and buf.shape[1] == 1:
            np.matmul(buf[0, 0, :nb], self.O[0], out=out)
            if forced:
                # out += Ub Tt without a temporary: out^T += Tt^T Ub^T on the transposes,
                # which are Fortran-ordered, so that BLAS accumulates in place
                got = blas.dgemm(1.0, self.Tt[0].T, Ub[0, 0].T, 1.0, out.T, overwrite_c=1)
                if not np.shares_memory(got, out):  # pragma: no cover - a copy was made
                    out[...] = got.T
            return out
        Y = np.matmul(buf[:, :, :nb], self.O[:, None])
        if forced:
            Y += Ub @ self.Tt[:, None]
        return Y

    def _chain(self, buf: np.ndarray, L2: int, nsb: int) -> None:
        """On entry ``buf[:, :, 0]`` = start states and ``buf[:, :, 1 + b]`` = increments
        of block ``b``; on exit ``buf[:, :, b]`` = state at the start of block ``b``."""
        G, R, _, n = buf.shape
        P = self.P
        PL2, tab = self._power_table(L2)
        W = buf[:, :, 1:].reshape(G, R, nsb, L2, n)  # a view: one axis split
        if P.M is not None:
            # matrix form, on a copy ordered (G, L2, R nsb, n) so that each step is one
            # product per channel over all records and super-blocks
            N = R * nsb
            Wt = np.ascontiguousarray(W.transpose(0, 3, 1, 2, 4)).reshape(G, L2, N, n)
            for j in range(1, L2):
                Wt[:, j] += Wt[:, j - 1] @ P.M
            ends = Wt[:, L2 - 1].reshape(G, R, nsb, n)
            Sq = np.empty((G, R, nsb, n))
            Sq[:, :, 0] = buf[:, :, 0]
            for q in range(1, nsb):
                Sq[:, :, q] = ends[:, :, q - 1] + Sq[:, :, q - 1] @ PL2.M
            # the states: Wt + Sq P^(j+1), back in time order
            F = (Sq.reshape(G, N, n) @ tab).reshape(G, R, nsb, L2, n)
            np.add(Wt.reshape(G, L2, R, nsb, n).transpose(0, 2, 3, 1, 4), F, out=W)
            return
        # the states at the block ends within each super-block, from zero
        for j in range(1, L2):
            P.acc(W[:, :, :, j], W[:, :, :, j - 1])
        # the states at the super-block starts
        Sq = np.empty((G, R, nsb, n))
        Sq[:, :, 0] = buf[:, :, 0]
        for q in range(1, nsb):
            Sq[:, :, q] = W[:, :, q - 1, L2 - 1]
            PL2.acc(Sq[:, :, q], Sq[:, :, q - 1])
        # plus the free response from each super-block's start: Sq P^(j+1)
        _acc_modal(W, Sq[:, :, :, None, :], tab[0], tab[1], P.nr)

    def _power_table(self, L2: int) -> tuple[_Dyn, Any]:
        got = self._tables.get(L2)
        if got is None:
            P = self.P
            if P.M is not None:
                pw = [P.M]
                for _ in range(1, L2):
                    pw.append(_flush(pw[-1] @ P.M))
                tab: Any = np.concatenate(pw, axis=2)  # (G, n, L2 n)
            else:
                k = np.arange(1, L2 + 1)[:, None]
                sh = (self.G, 1, 1, L2)
                tab = (
                    _flush(P.lr[:, None, :] ** k).reshape(*sh, P.nr),
                    _flush(np.conj(P.lc)[:, None, :] ** k).reshape(*sh, P.nc),
                )
            got = (P.power(L2), tab)
            self._tables[L2] = got
        return got


# -- the inputs an engine sees -----------------------------------------------------------

# an input compression must reproduce each matrix it maps to this, relative to its norm
# (measured on wing-gms, whose 65 inputs span 50 directions: reproduced to 1e-15 .. 1e-14)
_COMPRESS_TOL = 1e-12
# ... and is used only where it saves at least this share of the flops
_COMPRESS_GAIN = 0.7


class _InputMap:
    """The engine's inputs from the model's: ``v = u R^T``, ``R`` with orthonormal rows
    spanning the input directions that reach the states and outputs (several inputs
    entering one equation, as forces on one mass), or None: all of ``u``."""

    def __init__(self, R: np.ndarray | None) -> None:
        self.R = R
        self.RT = None if R is None else np.ascontiguousarray(R.T)

    def flops_per_sample(self, m: int) -> float:
        return 2.0 * m * self.R.shape[0] if self.R is not None else 0.0


def _compression(blocks: list[np.ndarray]) -> np.ndarray | None:
    """Orthonormal rows spanning the input directions (columns) that ``blocks`` use, or
    None if that is all of them or a block would not be reproduced to _COMPRESS_TOL."""
    m = blocks[0].shape[1]
    parts = [b / nb for b in blocks if (nb := float(np.linalg.norm(b))) > 0]
    if not parts or m < 2:
        return None
    _, sv, vt = np.linalg.svd(np.vstack(parts), full_matrices=False)
    r = int(np.sum(sv > _COMPRESS_TOL * sv[0]))
    if r >= m:
        return None
    R = vt[:r]
    for b in parts:  # normalised: the check is relative
        if np.linalg.norm(b - (b @ R.T) @ R) > _COMPRESS_TOL:
            return None
    return R


def _engine_flops(m: int, p: int, n: int, dense: bool) -> float:
    """Flops per sample of one engine (see :meth:`_Engine.flops_per_sample`)."""
    L = _choose_L(m, p, n, dense)
    chain = (2 * n * n if dense or n <= _SMALL_MODAL else 8 * n) / L
    return 2 * m * n + 2 * p * n + 2 * L * m * p + chain


def _input_map(Bm, Dh, Bx, dense: bool) -> tuple[_InputMap, np.ndarray, np.ndarray, np.ndarray]:
    """The :class:`_InputMap` for an engine with input matrix ``Bm``, feed-through ``Dh``
    and state feed-through ``Bx``, and those matrices as the engine then sees them.

    The inputs are compressed only where that saves a good part of the work: the extra
    product with ``R`` has a short inner dimension, which BLAS runs slowly, and costs a
    pass over the inputs. (Measured on wing-gms with every input: its 65 inputs reach
    the states through 33 directions and the outputs through 50; through 33, with the
    model's sparse ``D`` applied beside the engine, 23 % fewer flops took 20 % longer.)
    """
    n, m = Bm.shape
    p = Dh.shape[0]
    R = _compression([Bm, Dh, Bx])
    if R is not None:
        r = R.shape[0]
        cost = 2.0 * m * r + _engine_flops(r, p, n, dense)
        if cost < _COMPRESS_GAIN * _engine_flops(m, p, n, dense):
            return _InputMap(R), Bm @ R.T, Dh @ R.T, Bx @ R.T
    return _InputMap(None), Bm, Dh, Bx


class _LazyEngine:
    """An engine built on first use (the one with the states appended is needed only
    when the states are asked for)."""

    def __init__(self, *args) -> None:
        self._args: tuple | None = args
        self._engine: _Engine | None = None
        self._lock = threading.Lock()

    def get(self) -> _Engine:
        with self._lock:  # the records of a batch run on several threads
            if self._engine is None:
                assert self._args is not None
                self._engine = _Engine(*self._args)
                self._args = None
            return self._engine


def _engines(dyn: _Dyn, Bm, Cm, Dh, Xout, Bx) -> dict[str, Any]:
    """Engines for the outputs, and (built on first use) for the outputs with the states
    appended, and the input map they share."""
    n, m = Bm.shape
    p = Cm.shape[0]
    dense = dyn.kind == "dense"
    imap, Bm, Dh, Bx = _input_map(Bm, Dh, Bx, dense)
    m = Bm.shape[1]
    out = _Engine(dyn, Bm[None], Cm[None], Dh[None], _choose_L(m, p, n, dense))
    Ce, De = np.vstack([Cm, Xout]), np.vstack([Dh, Bx])
    st = _LazyEngine(dyn, Bm[None], Ce[None], De[None], _choose_L(m, p + n, n, dense))
    return {"out": out, "states": st, "inputs": imap}
