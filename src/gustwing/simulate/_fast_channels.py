"""Decoupled channels of a modal model: the channel decomposition of its
input-output map, and the grouping of the channels onto shared engines."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import connected_components

from ._fast_engine import _choose_L, _Dyn, _Engine
from ._fast_modal import _Modal

#: Largest share of the input-output map (residues and feed-through, each
#: residue weighted by its mode's gain ``1 / (1 - |lambda|)``) that a channel
#: decomposition may leave out; the response then changes by at most about
#: this much relative to the map's gain.
DECOUPLE_TOL = 1e-10

# eigenvalues closer than this times their distance from the unit circle are
# one (repeated) eigenvalue when looking for decoupled channels; replacing them
# by their mean changes those modes' part of the response by at most this much
_MERGE_REL = 1e-9
_MERGE_FLOOR = 1e-6
# parts of a channel decomposition weighing less than this (same weighting) are dropped
_DROP_TOL = 1e-14
# singular values of the (weighted) commutant equations below this, relative to
# the largest, span its null space
_NULL_TOL = 1e-10
# commutant searches with more unknowns than this are skipped as too costly
_MAX_COMMUTANT_UNKNOWNS = 1600
# single-input, single-output channels whose realisations agree to this (relative to
# each matrix's largest entry) are one channel simulated for several inputs; their
# realisations differ only by the rounding of the decomposition (about 1e-11)
_SAME_TOL = 1e-10


@dataclass
class _Channel:
    """One block of a channel decomposition: its input and output directions and modes."""

    qin: np.ndarray  # (m, m_b) orthonormal input directions
    qout: np.ndarray  # (p, p_b) orthonormal output directions
    lr: np.ndarray  # (nr,)
    lc: np.ndarray  # (nc,)
    B: np.ndarray  # (n_b, m_b), pairs interleaved
    C: np.ndarray  # (p_b, n_b)
    D: np.ndarray  # (p_b, m_b)
    kr: np.ndarray  # (nr,) first-order-hold start factor per real mode
    kc: np.ndarray  # (nc,) the same, complex, per pair


def _sym(theta: np.ndarray, k: int) -> np.ndarray:
    iu = np.triu_indices(k)
    S = np.zeros((k, k))
    S[iu] = theta
    S[(iu[1], iu[0])] = theta
    return S


def _clusters(lam: np.ndarray) -> list[np.ndarray]:
    """Groups of numerically equal eigenvalues (single linkage)."""
    gap = np.maximum(1.0 - np.abs(lam), _MERGE_FLOOR)
    tol = _MERGE_REL * np.minimum(gap[:, None], gap[None, :])
    adj = np.abs(lam[:, None] - lam[None, :]) <= tol
    k, lab = connected_components(adj, directed=False)
    return [np.flatnonzero(lab == i) for i in range(k)]


def _commutant(gens: np.ndarray, p: int, m: int) -> np.ndarray:
    """Basis (rows) of the symmetric pairs ``(Y, X)`` with ``Y G = G X`` for all the
    generators ``G`` (``gens`` is ``(k, p, m)``), as upper halves ``[Y | X]``."""
    # only the span of the generators matters: a weighted basis of it
    _, sg, vg = np.linalg.svd(gens.reshape(gens.shape[0], p * m), full_matrices=False)
    keep = sg > 0.1 * _NULL_TOL * sg[0]  # weaker directions cannot move the null space
    gens = (sg[keep, None] * vg[keep]).reshape(-1, p, m)
    k = gens.shape[0]
    iy, ix = np.triu_indices(p), np.triu_indices(m)
    ny, nx = iy[0].size, ix[0].size
    M = np.zeros((k, p, m, ny + nx))
    for c, (i, j) in enumerate(zip(*iy, strict=True)):
        M[:, i, :, c] += gens[:, j, :]
        if i != j:
            M[:, j, :, c] += gens[:, i, :]
    for c, (i, j) in enumerate(zip(*ix, strict=True)):
        M[:, :, j, ny + c] -= gens[:, :, i]
        if i != j:
            M[:, :, i, ny + c] -= gens[:, :, j]
    M = M.reshape(k * p * m, ny + nx)
    if M.shape[0] > M.shape[1]:
        M = np.linalg.qr(M, mode="r")
    _, sv, vt = np.linalg.svd(M, full_matrices=True)
    sv_full = np.zeros(vt.shape[0])
    sv_full[: sv.size] = sv
    return vt[sv_full <= _NULL_TOL * sv_full[0]]


def _blocks_of(theta: np.ndarray, p: int, m: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Output and input bases of the blocks: the joint eigenspaces of ``(Y, X)``."""
    ny = p * (p + 1) // 2
    ey, qy = np.linalg.eigh(_sym(theta[:ny], p))
    ex, qx = np.linalg.eigh(_sym(theta[ny:], m))
    ev = np.concatenate([ey, ex])
    ev = ev - np.median(ev)
    spread = float(np.max(np.abs(ev))) or 1.0
    order = np.argsort(ev)
    cuts = np.flatnonzero(np.diff(ev[order]) > 1e-6 * spread)
    labels = np.empty(ev.size, dtype=int)
    for lab, seg in enumerate(np.split(order, cuts + 1)):
        labels[seg] = lab
    ly, lx = labels[:p], labels[p:]
    blocks = [(qy[:, ly == k], qx[:, lx == k]) for k in range(labels.max() + 1)]
    return [(qo, qi) for qo, qi in blocks if qo.shape[1] and qi.shape[1]]


def _complement(Q: np.ndarray) -> np.ndarray:
    """An orthonormal basis of the orthogonal complement of the columns of ``Q``."""
    k, r = Q.shape
    if r == k:
        return np.zeros((k, 0))
    u, _, _ = np.linalg.svd(Q, full_matrices=True)
    return u[:, r:]


def _off_block(blocks, mats: list[np.ndarray], weights: list[float]) -> float:
    """Weighted norm of what the block-diagonal parts of ``mats`` leave out."""
    qo_all = np.hstack([qo for qo, _ in blocks])
    qi_all = np.hstack([qi for _, qi in blocks])
    full_o = np.hstack([qo_all, _complement(qo_all)])
    full_i = np.hstack([qi_all, _complement(qi_all)])
    keep = np.zeros((full_o.shape[1], full_i.shape[1]), dtype=bool)
    r0 = c0 = 0
    for qo, qi in blocks:
        keep[r0 : r0 + qo.shape[1], c0 : c0 + qi.shape[1]] = True
        r0 += qo.shape[1]
        c0 += qi.shape[1]
    return sum(
        w * float(np.linalg.norm((full_o.T @ g @ full_i)[~keep]))
        for g, w in zip(mats, weights, strict=True)
    )


def _decouple(
    md: _Modal,
    Bm: np.ndarray,
    Cm: np.ndarray,
    Dh: np.ndarray,
    B1m: np.ndarray,
    foh: np.ndarray,
) -> tuple[list[_Channel] | None, str]:
    """Split the input-output map into decoupled channels, or say why not.

    The transfer matrix is ``Dh + sum_c R_c / (z - mu_c)`` over the distinct
    eigenvalues ``mu_c`` of ``Ad``. Orthogonal input and output bases make all
    the residues ``R_c`` and ``Dh`` block diagonal at once exactly when they are
    eigenbases of a symmetric pair ``(Y, X)`` with ``Y R_c = R_c X`` (and
    ``Y Dh = Dh X``); a random such pair, from the null space of these linear
    equations, splits the map as far as it goes. Each block is then realised
    with its own modes, from the singular value decomposition of its part of
    each residue. Under first-order hold the start state ``-Bd1 u[0]`` gives,
    per eigenvalue, ``-kappa_c R_c u[0]``, which the channels reproduce with
    start states ``-kappa_c b u[0]``.
    """
    p, m = Dh.shape
    nr, nc = md.lr.size, md.lc.size
    if m < 2 and p < 2:
        return None, "a single input and output"
    if p * (p + 1) // 2 + m * (m + 1) // 2 > _MAX_COMMUTANT_UNKNOWNS:
        return None, f"{m} inputs and {p} outputs are too many to search for decoupled channels"
    # complex modes: the real ones, the pairs (Im > 0), then their conjugates
    i1 = nr + 2 * np.arange(nc)
    lam = np.concatenate([md.lr.astype(complex), md.lc, np.conj(md.lc)])
    cp = 0.5 * (Cm[:, i1] + 1j * Cm[:, i1 + 1])
    c_all = np.hstack([Cm[:, :nr].astype(complex), cp, np.conj(cp)])  # (p, n)

    def rows(Bx: np.ndarray) -> np.ndarray:
        bc = Bx[i1] - 1j * Bx[i1 + 1]
        return np.vstack([Bx[:nr].astype(complex), bc, np.conj(bc)])

    b_all, b1_all = rows(Bm), rows(B1m)
    conj_of = np.concatenate([np.arange(nr), nr + nc + np.arange(nc), nr + np.arange(nc)])
    fmask = foh.astype(float)
    groups = []  # (kind, mean eigenvalue, residue, kappa, first-order-hold misfit)
    for idx in _clusters(lam):
        if set(idx.tolist()) == set(conj_of[idx].tolist()):
            kind = "real"
        elif np.all(lam[idx].imag > 0):
            kind = "upper"
        elif np.all(lam[idx].imag < 0):
            continue  # the conjugate of an upper cluster
        else:
            return None, "a cluster of eigenvalues is not closed under conjugation"
        mu = lam[idx].mean()
        R = c_all[:, idx] @ b_all[idx]
        R1 = c_all[:, idx] @ b1_all[idx]
        RF = R * fmask
        nrf = np.vdot(RF, RF).real
        kappa = np.vdot(RF, R1) / nrf if nrf > 0 else 0.0
        miss = float(np.linalg.norm(R1 - kappa * RF))
        if kind == "real":
            R, mu, kappa = R.real, mu.real, complex(kappa).real
        groups.append((kind, mu, R, kappa, miss))
    weight = [
        (2.0 if g[0] == "upper" else 1.0) / max(1.0 - abs(g[1]), _MERGE_FLOOR) for g in groups
    ]
    total = float(np.linalg.norm(Dh)) + sum(
        w * float(np.linalg.norm(g[2])) for w, g in zip(weight, groups, strict=True)
    )
    if total == 0.0:
        return None, "the input-output map is zero"
    miss = sum(w * g[4] for w, g in zip(weight, groups, strict=True))
    if miss > DECOUPLE_TOL * total:
        return None, "the first-order-hold start terms do not follow the residues"
    # generators: feed-through and residues (real and imaginary parts), weighted by
    # their shares of the map, so that the noise of negligible residues (nearly
    # uncontrollable or unobservable modes) does not spoil the null space
    mats = [Dh] + [g[2] for g in groups]
    wts = [1.0] + weight
    gens = [
        w * part / total
        for w, g in zip(wts, mats, strict=True)
        for part in (np.real(g), np.imag(g))
        if w * np.linalg.norm(part) > _DROP_TOL * total
    ]
    if not gens:
        return None, "the input-output map is negligible"
    null = _commutant(np.asarray(gens), p, m)
    if null.shape[0] <= 1:
        return None, "no decoupled channels (the commutant is trivial)"
    rng = np.random.default_rng(20240607)
    best, best_err = None, math.inf
    for _ in range(3):
        blocks = _blocks_of(rng.standard_normal(null.shape[0]) @ null, p, m)
        if len(blocks) <= 1:
            continue
        err = _off_block(blocks, mats, wts) + miss
        if err < best_err:
            best, best_err = blocks, err
        if err <= 0.1 * DECOUPLE_TOL * total:
            break
    if best is None:
        return None, "no decoupled channels"
    if not best_err <= DECOUPLE_TOL * total:
        return None, f"the channel decomposition would leave out {best_err / total:.2g} of the map"
    channels = []
    # each block's part of every residue, decomposed in one call per kind (a stacked
    # SVD runs the same LAPACK routine per matrix: the same factors, without a Python
    # call per block and eigenvalue; hundreds of them on wing-gms)
    kinds = {
        kd: [i for i, g in enumerate(groups) if (g[0] == "real") == (kd == "real")]
        for kd in ("real", "upper")
    }
    stacks = {kd: np.stack([groups[i][2] for i in idx]) for kd, idx in kinds.items() if idx}
    for qo, qi in best:
        pb, mb = qo.shape[1], qi.shape[1]
        lr, kr, Br, Cr = [], [], [], []
        lc, kc, Bc, Cc = [], [], [], []
        svd_of: dict[int, tuple] = {}
        for kd, st in stacks.items():
            factors = np.linalg.svd(qo.T @ st @ qi, full_matrices=False)
            svd_of.update({gi: tuple(f[j] for f in factors) for j, gi in enumerate(kinds[kd])})
        for gi, (w, (kind, mu, _R, kappa, _)) in enumerate(zip(weight, groups, strict=True)):
            U_, sv_, Vh = svd_of[gi]
            for k in np.flatnonzero(w * sv_ > _DROP_TOL * total):
                r = math.sqrt(sv_[k])
                if kind == "real":
                    lr.append(mu)
                    kr.append(kappa)
                    Br.append(r * Vh[k])
                    Cr.append(r * U_[:, k])
                else:  # sigma u v^H = c b^T / 2 with b = r conj(v), c = 2 r u
                    lc.append(mu)
                    kc.append(kappa)
                    Bc.extend([r * Vh[k].real, -r * Vh[k].imag])
                    Cc.extend([2.0 * r * U_[:, k].real, 2.0 * r * U_[:, k].imag])
        B = np.vstack([np.reshape(Br, (-1, mb)), np.reshape(Bc, (-1, mb))])
        C = np.hstack([np.reshape(Cr, (-1, pb)).T, np.reshape(Cc, (-1, pb)).T])
        channels.append(
            _Channel(
                qi,
                qo,
                np.asarray(lr, dtype=float),
                np.asarray(lc, dtype=complex),
                B,
                C,
                qo.T @ Dh @ qi,
                np.asarray(kr, dtype=float),
                np.asarray(kc, dtype=complex),
            )
        )
    return channels, ""


@dataclass
class _Group:
    """Channels of one shape, simulated together: ``engine.G`` stacked channels, or
    ``copies`` channels with identical dynamics sharing one engine (``engine.G == 1``),
    whose records are simulated as extra rows."""

    engine: _Engine
    copies: int
    qin: np.ndarray  # (channels, m, m_b) input directions per channel
    qoutT: np.ndarray  # (channels, p_b, p) output directions per channel, transposed
    kr: np.ndarray  # (engine.G, nr) first-order-hold start factors
    kc: np.ndarray  # (engine.G, nc)

    def __post_init__(self) -> None:
        nch = self.qin.shape[0]
        # single-input (-output) channels: all their directions as the rows of one matrix
        self.qinT = np.ascontiguousarray(self.qin[:, :, 0]) if self.qin.shape[2] == 1 else None
        if self.qoutT.shape[1] == 1:
            self.qoutT = np.ascontiguousarray(self.qoutT[:, 0, :]).reshape(nch, -1)


def _canonical_siso(ch: _Channel) -> _Channel:
    """A single-input, single-output channel with its signs and phases fixed (positive
    input factors, positive static gain), so that identical channels compare equal."""
    nr = ch.lr.size
    B, C, qin, qout, D = ch.B.copy(), ch.C.copy(), ch.qin.copy(), ch.qout.copy(), ch.D.copy()
    s = np.where(B[:nr, 0] < 0, -1.0, 1.0)
    B[:nr] *= s[:, None]
    C[:, :nr] *= s
    bc = B[nr::2, 0] - 1j * B[nr + 1 :: 2, 0]  # zeta-input factors of the pairs
    cc = C[0, nr::2] + 1j * C[0, nr + 1 :: 2]
    ph = np.exp(-1j * np.angle(bc))
    bc, cc = bc * ph, cc / ph
    B[nr::2, 0], B[nr + 1 :: 2, 0] = bc.real, -bc.imag
    C[0, nr::2], C[0, nr + 1 :: 2] = cc.real, cc.imag
    gain = D[0, 0] + np.sum(C[0, :nr] * B[:nr, 0] / (1.0 - ch.lr))
    gain += np.sum((cc * bc / (1.0 - ch.lc)).real)
    if gain < 0:
        qout, C, D = -qout, -C, -D
    return _Channel(qin, qout, ch.lr, ch.lc, B, C, D, ch.kr, ch.kc)


def _same(a: _Channel, b: _Channel) -> bool:
    def close(x: np.ndarray, y: np.ndarray) -> bool:
        scale = max(float(np.max(np.abs(x), initial=0.0)), float(np.max(np.abs(y), initial=0.0)))
        return bool(np.all(np.abs(x - y) <= _SAME_TOL * scale))

    return all(close(getattr(a, k), getattr(b, k)) for k in ("lr", "lc", "B", "C", "D", "kr", "kc"))


def _group_channels(channels: list[_Channel]) -> list[_Group]:
    by_shape: dict[tuple[int, int, int, int], list[_Channel]] = {}
    for ch in channels:
        key = (ch.qin.shape[1], ch.qout.shape[1], ch.lr.size, ch.lc.size)
        by_shape.setdefault(key, []).append(ch)
    groups = []
    for (mb, pb, nr, nc), chs in by_shape.items():
        L = _choose_L(mb, pb, nr + 2 * nc, False)
        singles = chs
        if mb == pb == 1:
            # identical channels (of a symmetric model) share one engine
            todo, singles = [_canonical_siso(c) for c in chs], []
            while todo:
                flags = [_same(todo[0], c) for c in todo]  # once per pair
                same = [c for c, f in zip(todo, flags, strict=True) if f]
                todo = [c for c, f in zip(todo, flags, strict=True) if not f]
                if len(same) == 1:
                    singles.extend(same)
                    continue
                c0 = same[0]
                eng = _Engine(
                    _Dyn("modal", c0.lr[None], c0.lc[None]), c0.B[None], c0.C[None], c0.D[None], L
                )
                groups.append(
                    _Group(
                        eng,
                        len(same),
                        np.stack([c.qin for c in same]),
                        np.stack([c.qout.T for c in same]),
                        c0.kr[None],
                        c0.kc[None],
                    )
                )
        if singles:
            groups.append(_stacked(singles, mb, pb, nr, nc, L))
    return groups


def _stacked(chs: list[_Channel], mb: int, pb: int, nr: int, nc: int, L: int) -> _Group:
    G, n = len(chs), nr + 2 * nc
    dyn = _Dyn(
        "modal", np.reshape([c.lr for c in chs], (G, nr)), np.reshape([c.lc for c in chs], (G, nc))
    )
    B = np.stack([c.B for c in chs]).reshape(G, n, mb)
    C = np.stack([c.C for c in chs]).reshape(G, pb, n)
    D = np.stack([c.D for c in chs]).reshape(G, pb, mb)
    return _Group(
        _Engine(dyn, B, C, D, L),
        1,
        np.stack([c.qin for c in chs]),
        np.stack([c.qout.T for c in chs]),
        np.reshape([c.kr for c in chs], (G, nr)),
        np.reshape([c.kc for c in chs], (G, nc)),
    )


def _describe(channels: list[_Channel]) -> str:
    shapes: dict[tuple[int, int, int], int] = {}
    for ch in channels:
        key = (ch.qin.shape[1], ch.qout.shape[1], ch.lr.size + 2 * ch.lc.size)
        shapes[key] = shapes.get(key, 0) + 1
    kinds = [f"{k} x ({a} in, {b} out, {c} modes)" for (a, b, c), k in shapes.items()]
    return f"{len(channels)} decoupled channels: " + ", ".join(kinds)
