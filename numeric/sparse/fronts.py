"""Symbolic analysis of one arm of the multifrontal Cholesky (numeric.sparse.multifrontal).

An *arm* is the variables of one position (3.5, 4.2; and those of position 0
no other position sees); its pattern is analysed once and shared by every arm
with the same sparsity.  :class:`_ArmAnalysis` groups variables with equal
closed neighbourhoods into supernodes, orders them by nested dissection
(numeric.sparse.ordering), and fixes the fronts (:class:`_Front`: pivots, the
later variables each touches, the entries of ``A`` assembled into it) for a
given order of the hub; :class:`_ExtendAdd` says where a front's update goes
in its parent front or in the dense hub matrix.  Supernodal multifrontal
analysis after Duff & Reid (1983) and Liu (1992).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

import numpy as np
import scipy.sparse as sp

from .ordering import nested_dissection

__all__ = ["MAX_RUNS"]

#: Largest number of contiguous runs for which an extend-add goes by slices
#: (``runs (runs + 1) / 2`` block additions); beyond it by fancy indexing.
MAX_RUNS = 40


@dataclass
class _Front:
    """One supernode of an arm's analysis (arm-local numbering).

    ``piv`` pivots (arm-local variables, elimination order), ``bnd`` the later
    variables of the front as codes (``< m``: arm variable, ``>= m``: hub
    variable ``code - m``), sorted by elimination rank; ``children`` /
    ``parent`` indices of fronts; ``e11, d11`` / ``e21, d21``: canonical
    entries of ``A`` assembled into the pivot block / the block below it and
    their flat (column-major) positions; ``na``: how many of ``bnd`` are arm
    variables (they come first); ``add``: where the arm columns of this
    front's update go in its parent, ``hub_add``: where its hub x hub part
    goes in the hub matrix (:class:`_ExtendAdd`)."""

    piv: np.ndarray
    bnd: np.ndarray
    children: list
    parent: int
    e11: np.ndarray = None
    d11: np.ndarray = None
    e21: np.ndarray = None
    d21: np.ndarray = None
    add: "_ExtendAdd" = None
    hub_add: "_ExtendAdd" = None
    na: int = 0


class _ArmAnalysis:
    """Symbolic analysis of one arm pattern (shared by the arms of a group).

    ``rows, codes``: the arm's canonical pattern (arm-local row, code of the
    column; see :class:`_Front`), sorted by row then code.  The constructor
    groups variables into supernodes and orders them (nested dissection);
    :meth:`build_fronts` then fixes the fronts for a given order of the hub."""

    def __init__(self, m: int, nh: int, rows: np.ndarray, codes: np.ndarray, leaf_weight: int):
        self.m, self.nh = m, nh
        self.rows, self.codes = rows, codes
        # -- supernodes: variables with equal closed neighbourhoods ----------
        rng = np.random.default_rng(12345)
        wts = rng.integers(1, 2 ** 62, size=m + nh, dtype=np.int64)
        indptr = np.zeros(m + 1, dtype=np.int64)
        np.cumsum(np.bincount(rows, minlength=m), out=indptr[1:])
        self.indptr = indptr
        has_diag = np.zeros(m, dtype=bool)
        has_diag[rows[rows == codes]] = True
        with np.errstate(over="ignore"):
            h = np.zeros(m, dtype=np.int64)
            np.add.at(h, rows, wts[codes])
            h = h + np.where(has_diag, 0, wts[:m])
        nnz_row = np.diff(indptr) + (~has_diag)
        _, label = np.unique(np.stack([h, nnz_row]), axis=1, return_inverse=True)
        label = label.ravel()
        ng = int(label.max()) + 1 if m else 0
        members = np.argsort(label, kind="stable")
        gstart = np.zeros(ng + 1, dtype=np.int64)
        np.cumsum(np.bincount(label, minlength=ng), out=gstart[1:])
        arm = codes < m
        Gc = sp.csr_matrix((np.ones(int(arm.sum())), (label[rows[arm]], label[codes[arm]])), shape=(ng, ng))
        tree = nested_dissection(Gc, np.diff(gstart), leaf_weight)
        # within a supernode, variables in their original order (along a separator)
        self.piv = [np.sort(np.concatenate([members[gstart[g]:gstart[g + 1]] for g in sn]))
                    for sn in tree.supernodes]
        self.parent = tree.parent
        order = np.concatenate(self.piv) if self.piv else np.zeros(0, np.int64)
        self.rank = np.empty(m, dtype=np.int64)
        self.rank[order] = np.arange(m)

    def hub_first_touch(self) -> np.ndarray:
        """(nh,) for every hub variable the earliest rank of an arm variable
        coupled to it (m + 1 if none): a hub order compatible with this arm's."""
        hubc = self.codes >= self.m
        key = np.full(self.nh, self.m + 1, dtype=np.int64)
        np.minimum.at(key, self.codes[hubc] - self.m, self.rank[self.rows[hubc]])
        return key

    def build_fronts(self, hub_rank: np.ndarray) -> None:
        """Front patterns, assembly and extend-add maps for hub variables
        ranked ``hub_rank`` (nh,) (their positions in the dense hub matrix)."""
        m, nh, rows, codes, indptr = self.m, self.nh, self.rows, self.codes, self.indptr
        rank = np.concatenate([self.rank, m + np.asarray(hub_rank, dtype=np.int64)])
        piv = self.piv
        nf = len(piv)
        children: List[list] = [[] for _ in range(nf)]
        for t, p in enumerate(self.parent):
            if p >= 0:
                children[p].append(t)
        fronts: List[_Front] = []
        for t in range(nf):
            pv = piv[t]
            end = rank[pv].max()
            adj = [codes[indptr[v]:indptr[v + 1]] for v in pv] + [fronts[c].bnd for c in children[t]]
            cand = np.unique(np.concatenate(adj)) if adj else np.zeros(0, np.int64)
            cand = cand[rank[cand] > end]
            bnd = cand[np.argsort(rank[cand], kind="stable")]
            fronts.append(_Front(piv=pv, bnd=bnd, children=children[t], parent=int(self.parent[t])))
        # -- assembly maps: an entry goes once into the front of its earlier variable
        arm = codes < m
        keep = ~arm | (rank[rows] >= rank[np.where(arm, codes, 0)])
        owner_var = np.where(arm, codes, rows)
        sn_of = np.empty(m, dtype=np.int64)
        for t, pv in enumerate(piv):
            sn_of[pv] = t
        ent = np.flatnonzero(keep)
        own = sn_of[owner_var[ent]]
        other = np.where(owner_var[ent] == codes[ent], rows[ent], codes[ent])
        by = np.argsort(own, kind="stable")
        ent, own, other = ent[by], own[by], other[by]
        starts = np.searchsorted(own, np.arange(nf + 1))
        pos = np.full(m + nh, -1, dtype=np.int64)
        for t, fr in enumerate(fronts):
            p, b = fr.piv.size, fr.bnd.size
            pos[fr.piv] = np.arange(p)
            pos[fr.bnd] = p + np.arange(b)
            e = ent[starts[t]:starts[t + 1]]
            r = pos[other[starts[t]:starts[t + 1]]]
            c = pos[owner_var[e]]
            low = r < p
            fr.e11, fr.d11 = e[low], r[low] + c[low] * p
            fr.e21, fr.d21 = e[~low], (r[~low] - p) + c[~low] * b
            fr.na = int(np.count_nonzero(fr.bnd < m))        # arm variables lead the boundary
            for ch in fr.children:
                cf = fronts[ch]
                cf.add = _ExtendAdd(pos[cf.bnd], p, cf.na)
            fr.hub_add = _ExtendAdd(rank[fr.bnd[fr.na:]] - m, 0) if fr.na < b else None
            pos[fr.piv] = -1
            pos[fr.bnd] = -1
        self.fronts = fronts

    def flops(self) -> float:
        """Multiply-adds of one numeric factorisation of an arm."""
        tot = 0.0
        for fr in self.fronts:
            p, b, na = fr.piv.size, fr.bnd.size, fr.na
            tot += p ** 3 / 3 + p * p * b + p * b * na + p * (b - na) * (b - na + 1) / 2
        return tot

    def factor_entries(self) -> int:
        return int(sum(fr.piv.size * (fr.piv.size + fr.bnd.size) for fr in self.fronts))

    def working_bytes(self) -> int:
        """Peak bytes of fronts and pending updates while factoring one arm
        (postorder: an update lives until its parent is assembled)."""
        live, peak = 0, 0
        for fr in self.fronts:
            p, b, na = fr.piv.size, fr.bnd.size, fr.na
            peak = max(peak, live + 8 * (p * p + b * p + b * na + (b - na) ** 2))
            live -= sum(8 * self.fronts[c].bnd.size * self.fronts[c].na for c in fr.children)
            if fr.parent >= 0:
                live += 8 * b * na
        return int(peak)


class _ExtendAdd:
    """Where (part of) a front's update matrix ``U`` goes: its rows (the
    front's boundary) at positions ``dst`` (ascending) in the parent front,
    the first ``p`` of which are the parent's pivots (``p = 0``: the hub
    matrix), and its first ``ncols`` columns (default all): the update's arm
    columns, below them the arm and hub rows (``U`` lower triangle valid).
    Contiguous runs of ``dst`` are added as blocks.

    Storage convention of all fronts (and the hub): a stack ``T`` of shape
    ``(g, cols, rows)`` in C order holds ``g`` matrices ``T[k].T`` (column-major,
    so LAPACK works on them in place); ``M[i, j]`` is ``T[k, j, i]``.  A
    front's blocks: pivots ``T11`` (p x p), below them ``T21`` (boundary x p),
    and ``T22`` (boundary x arm boundary)."""

    def __init__(self, dst: np.ndarray, p: int, ncols: Optional[int] = None):
        dst = np.asarray(dst, dtype=np.int64)
        self.ncols = dst.size if ncols is None else int(ncols)
        self.q = int(np.count_nonzero(dst < p))
        self.ip, self.ib = dst[:self.q], dst[self.q:] - p
        if dst.size:
            brk = np.flatnonzero((np.diff(dst) != 1) | (dst[1:] == p)) + 1
            if 0 < self.ncols < dst.size:
                brk = np.union1d(brk, [self.ncols])
            s = np.concatenate([[0], brk]).astype(np.int64)
            e = np.concatenate([brk, [dst.size]]).astype(np.int64)
        else:
            s = e = np.zeros(0, np.int64)
        self.runs = [(int(a), int(b), int(dst[a]) - (p if dst[a] >= p else 0), bool(dst[a] >= p))
                     for a, b in zip(s, e)]
        self.by_runs = len(self.runs) <= MAX_RUNS

    def covers(self, n: int) -> bool:
        """Whether the update goes to the whole ``n x n`` target in order (one run,
        rows 0..n-1 of a hub matrix): then it can be accumulated in place."""
        return (self.q == 0 and len(self.runs) == 1 and self.runs[0][0] == 0
                and self.runs[0][1] == n and self.runs[0][2] == 0 and self.ncols in (0, n))

    def apply(self, UT: np.ndarray, T11, T21, T22) -> None:
        """Add the stacked updates ``UT`` (g, ncols, b) into the parent's
        stacked blocks (pivots T11, below them T21, boundary T22)."""
        nc = self.ncols
        if self.by_runs:
            runs = self.runs
            for i, (a0, a1, da, ba) in enumerate(runs):
                la = a1 - a0
                for b0, b1, db, bb in runs[:i + 1]:
                    if b0 >= nc:
                        break
                    lb = b1 - b0
                    T = (T22 if bb else T21) if ba else T11
                    T[:, db:db + lb, da:da + la] += UT[:, b0:b1, a0:a1]
            return
        q = self.q
        ip, ib = self.ip, self.ib
        if q:
            T11[:, ip[:, None], ip[None, :]] += UT[:, :q, :q]
        if q < UT.shape[2]:
            if q:
                T21[:, ip[:, None], ib[None, :]] += UT[:, :q, q:]
            if q < nc:
                ibc = ib[:nc - q]
                T22[:, ibc[:, None], ib[None, :]] += UT[:, q:nc, q:]
