"""Numeric state space of a linear bond graph by sparse elimination.

The causal equations are ``z = T z + W w`` with ``z`` the bond variables and
``w = [x; u; k; v]`` (states, inputs, constant pseudo-inputs, rates of storage
in derivative causality). The dependency graph of ``T`` is a DAG apart from
algebraic loops, which are its strongly connected components; we eliminate
level by level in topological order (a sparse product per level) and solve
each loop as a small linear system, so the cost follows the number of
non-zeros, not the square of the number of states. Storage in derivative
causality is then removed: its state is a linear function of the others, and
its rate follows by differentiating that constraint.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import CausalityError, ModelError
from ._structure import Structure

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = ["LinearSystem", "derive_linear", "LoopInfo"]


@dataclass(frozen=True)
class LoopInfo:
    """An algebraic loop that was solved: the elements that form it."""

    elements: tuple[str, ...]


@dataclass(frozen=True)
class LinearSystem:
    """Sparse result of a linear derivation (before packaging as StateSpace)."""

    A: sp.csr_matrix
    B: sp.csr_matrix  # columns: inputs, then constant pseudo-inputs
    C: sp.csr_matrix
    D: sp.csr_matrix
    dependent: sp.csr_matrix  # x_d = dependent @ x
    loops: tuple[LoopInfo, ...]


def _assemble(st: Structure, n_w: tuple[int, int, int, int]):
    import scipy.sparse as sp  # here, not at the top: building a model needs no SciPy

    nz = 2 * st.n_bonds
    nx, nu, nk, nv = n_w
    off = {"x": 0, "u": nx, "k": nx + nu, "v": nx + nu + nk}
    ti, tj, tv, wi, wj, wv = [], [], [], [], [], []
    for i, d in enumerate(st.defs):
        for c, (kind, j) in d.lin:
            if kind == "z":
                ti.append(i)
                tj.append(j)
                tv.append(c.value)
            else:
                wi.append(i)
                wj.append(off[kind] + j)
                wv.append(c.value)
    nw = nx + nu + nk + nv
    T = sp.csr_matrix((tv, (ti, tj)), shape=(nz, nz))
    W = sp.csr_matrix((wv, (wi, wj)), shape=(nz, nw))
    T.sum_duplicates()
    W.sum_duplicates()
    return T, W, off


def _terms_matrix(rows, nz: int, off, nw: int):
    """Rows of linear terms -> (Sz, Sw) sparse matrices."""
    import scipy.sparse as sp  # here, not at the top: building a model needs no SciPy

    zi, zj, zv, wi, wj, wv = [], [], [], [], [], []
    for i, terms in enumerate(rows):
        for c, (kind, j) in terms:
            if kind == "z":
                zi.append(i)
                zj.append(j)
                zv.append(c.value)
            else:
                wi.append(i)
                wj.append(off[kind] + j)
                wv.append(c.value)
    n = len(rows)
    return (
        sp.csr_matrix((zv, (zi, zj)), shape=(n, nz)),
        sp.csr_matrix((wv, (wi, wj)), shape=(n, nw)),
    )


def _eliminate(T: sp.csr_matrix, W: sp.csr_matrix, st: Structure):
    """Solve z = T z + W w for z = Z w, sparse, level by level."""
    import scipy.sparse as sp  # here, not at the top: building a model needs no SciPy
    from scipy.sparse.csgraph import connected_components

    nz = T.shape[0]
    ncomp, labels = connected_components(T, directed=True, connection="strong")
    # Condensed graph: edge comp(i) <- comp(j) when z_i depends on z_j.
    Tc = T.tocoo()
    ci, cj = labels[Tc.row], labels[Tc.col]
    keep = ci != cj
    G = sp.csr_matrix((np.ones(keep.sum()), (ci[keep], cj[keep])), shape=(ncomp, ncomp))
    G.data[:] = 1.0
    G.sum_duplicates()
    G.data[:] = 1.0
    indeg = np.asarray(G.sum(axis=1)).ravel().astype(int)  # unresolved dependencies
    GT = G.T.tocsr()  # successors of each component
    comp_size = np.bincount(labels, minlength=ncomp)
    self_loop = np.zeros(ncomp, bool)
    diag = T.diagonal() != 0
    self_loop[labels[diag]] = True
    members = np.argsort(labels, kind="stable")
    starts = np.concatenate([[0], np.cumsum(comp_size)])
    Z = sp.csr_matrix((nz, W.shape[1]))
    Tcsr = T.tocsr()
    frontier = np.flatnonzero(indeg == 0)
    loops: list[LoopInfo] = []
    done = 0
    while frontier.size:
        simple = frontier[(comp_size[frontier] == 1) & ~self_loop[frontier]]
        rows = members[starts[simple]]
        if rows.size:
            block = Tcsr[rows] @ Z + W[rows]
            P = sp.csr_matrix(
                (np.ones(rows.size), (rows, np.arange(rows.size))), shape=(nz, rows.size)
            )
            Z = Z + P @ block
        loop_comps = frontier[(comp_size[frontier] > 1) | self_loop[frontier]]
        if loop_comps.size:
            # Every loop of this level at once: one block-diagonal sparse solve, one
            # update of Z (a loop at a time would cost O(nnz Z) each: quadratic).
            blocks = [members[starts[c] : starts[c + 1]] for c in loop_comps]
            rows = np.concatenate(blocks)
            local = np.full(nz, -1)
            local[rows] = np.arange(rows.size)
            Tl = Tcsr[rows].tocoo()
            same = np.zeros(Tl.nnz, bool)
            block_of = np.repeat(np.arange(len(blocks)), [b.size for b in blocks])
            inside = local[Tl.col] >= 0
            same[inside] = block_of[local[Tl.col[inside]]] == block_of[Tl.row[inside]]
            Tss = sp.csr_matrix(
                (Tl.data[same], (Tl.row[same], local[Tl.col[same]])), shape=(rows.size, rows.size)
            )
            M = (sp.identity(rows.size, format="csr") - Tss).tocsc()
            rhs = (Tcsr[rows] @ Z + W[rows]).tocsc()
            # Entries of Z at loop rows are still zero, so Tcsr[rows] @ Z has only
            # the terms from outside the loops.
            inverses = []
            for b in blocks:
                lo = local[b[0]]
                sub = M[lo : lo + b.size, lo : lo + b.size].toarray()
                if _singular(sub):
                    names = tuple(dict.fromkeys(st.defs[i].by for i in b))
                    raise CausalityError(
                        "algebraic loop with no unique solution through "
                        + ", ".join(f"'{n}'" for n in names)
                        + " (the loop gain is 1: the junction structure is singular)"
                    )
                inverses.append(np.linalg.inv(sub))
            # Loops are small: invert each block, then one sparse product.
            sol = (sp.block_diag(inverses, format="csr") @ rhs).tocsr()
            P = sp.csr_matrix(
                (np.ones(rows.size), (rows, np.arange(rows.size))), shape=(nz, rows.size)
            )
            Z = Z + P @ sol
            loops.extend(LoopInfo(tuple(dict.fromkeys(st.defs[i].by for i in b))) for b in blocks)
        done += frontier.size
        # Release successors of the frontier.
        succ = GT[frontier]
        dec = np.bincount(succ.indices, minlength=ncomp)
        indeg = indeg - dec
        nxt = np.flatnonzero((dec > 0) & (indeg == 0))
        frontier = nxt
    if done != ncomp:  # cannot happen for a condensation; guard anyway
        raise CausalityError("internal error: causal graph not fully resolved")
    Z.eliminate_zeros()
    return Z.tocsr(), tuple(loops)


def _singular(sub: np.ndarray) -> bool:
    """True if a loop's matrix ``I - T`` is singular to working precision, whatever its units.

    The condition number is taken after balancing (a diagonal similarity, which
    keeps the products around every cycle): a loop through resistances of 100
    ohm mixes R and 1/R entries, and a test of ``det`` against ``max|entry|**n``
    called it singular (and overflowed for large coefficients).
    """
    import warnings

    from scipy.linalg import matrix_balance

    with warnings.catch_warnings():  # SciPy warns casting its (unused) permutation
        warnings.simplefilter("ignore", RuntimeWarning)
        balanced, _ = matrix_balance(sub, permute=False)
    return not np.isfinite(balanced).all() or bool(np.linalg.cond(balanced) > 1e12)


def derive_linear(st: Structure) -> LinearSystem:
    """Sparse A, B, C, D of a linear causal structure.

    Raises
    ------
    CausalityError
        For an algebraic loop with no unique solution, or derivative causality
        that would need the derivative of an input.
    """
    import scipy.sparse as sp  # here, not at the top: building a model needs no SciPy
    from scipy.sparse.linalg import splu

    nx, nu, nk, nv = len(st.states), len(st.inputs), len(st.constants), len(st.deriv_elem)
    T, W, off = _assemble(st, (nx, nu, nk, nv))
    nz = T.shape[0]
    nw = W.shape[1]
    Z, loops = _eliminate(T, W, st)
    Rz, Rw = _terms_matrix(st.rates, nz, off, nw)
    R = Rz @ Z + Rw  # x' = R [x; u; k; v]
    Oz, Ow = _terms_matrix([d.lin for d in st.out_defs], nz, off, nw)
    O = Oz @ Z + Ow
    ix, iu, iv = slice(0, nx), slice(nx, nx + nu + nk), slice(nx + nu + nk, nw)
    if nv:
        Hz, Hw = _terms_matrix(st.deriv_constraint, nz, off, nw)
        H = (Hz @ Z + Hw).tocsc()
        bad_u = np.flatnonzero(np.abs(H[:, iu]).sum(axis=1).A.ravel() > 0)
        if bad_u.size:
            names = ", ".join(f"'{st.deriv_elem[i]}'" for i in bad_u)
            raise CausalityError(
                f"storage in derivative causality driven directly by a source: {names}; "
                "its state would need the time derivative of an input (put a compliance or "
                "inertance between the source and the element)"
            )
        if abs(H[:, iv]).sum() > 0:
            names = ", ".join(f"'{n}'" for n in st.deriv_elem)
            raise CausalityError(f"derivative-causality storage {names} forms an implicit loop")
        Hx = H[:, ix]
        # v = Hx x' = Hx (Rx x + Ru u + Rv v)  =>  (I - Hx Rv) v = Hx Rx x + Hx Ru u
        Rv = R[:, iv]
        M = (sp.identity(nv, format="csc") - Hx @ Rv).tocsc()
        rhs = (Hx @ R[:, : nx + nu + nk]).tocsc()
        try:  # a dense right-hand side: spsolve would loop over its columns
            V = sp.csr_matrix(splu(M).solve(rhs.toarray()).reshape(nv, -1))
        except RuntimeError as exc:  # singular
            raise CausalityError(f"derivative causality could not be resolved: {exc}") from None
        if not np.all(np.isfinite(V.toarray() if V is not None else 0)):
            names = ", ".join(f"'{n}'" for n in st.deriv_elem)
            raise CausalityError(f"derivative causality of {names} has no unique solution")
        R = R[:, : nx + nu + nk] + Rv @ V
        O = O[:, : nx + nu + nk] + O[:, iv] @ V
        dependent = Hx.tocsr()
    else:
        dependent = sp.csr_matrix((0, nx))
    R, O = R.tocsr(), O.tocsr()
    lin = LinearSystem(
        A=R[:, ix], B=R[:, nx:], C=O[:, ix], D=O[:, nx:], dependent=dependent, loops=loops
    )
    _check_finite(lin, st)
    return lin


def _check_finite(lin: LinearSystem, st: Structure) -> None:
    """Refuse a state space with inf or NaN entries: products of huge coefficients overflow.

    Each coefficient is finite (checked where it is made), but an entry of A is a
    product of the coefficients along a causal path (a ratio of 1e200 over an
    inertance of 1e-200 is 1e400), so name the entry and the most extreme ones.
    """
    inputs = list(st.inputs) + [c for c, _ in st.constants]
    for label, M, rows, cols in (
        ("A", lin.A, st.states, st.states),
        ("B", lin.B, st.states, inputs),
        ("C", lin.C, st.outputs, st.states),
        ("D", lin.D, st.outputs, inputs),
    ):
        M = M.tocoo()
        bad = np.flatnonzero(~np.isfinite(M.data))
        if bad.size:
            k = bad[0]
            raise ModelError(
                f"the state space overflows: {label}[{rows[M.row[k]]}, {cols[M.col[k]]}] = "
                f"{M.data[k]}, a product of the coefficients along the bonds; the most extreme "
                f"are {_extremes(st)}; scale the model's units so that its values stay within "
                "about 1e-150 .. 1e150"
            )


def _extremes(st: Structure, n: int = 2) -> str:
    """The ``n`` elements whose coefficients are farthest from 1, for a message."""
    found: dict[str, float] = {}
    for d in [*st.defs, *st.out_defs]:
        for c, _ in d.lin:
            if c.expr is None or not d.by or c.value == 0.0 or not np.isfinite(c.value):
                continue
            if abs(np.log(abs(c.value))) > abs(np.log(abs(found.get(d.by, 1.0)))):
                found[d.by] = c.value
    ranked = sorted(found.items(), key=lambda kv: -abs(np.log(abs(kv[1]))))[:n]
    return " and ".join(f"element '{e}' (coefficient {v:.3g})" for e, v in ranked) or "unknown"
