"""Pack many ``Body`` objects into the flat arrays that ``kernels/swim.cl`` reads.

Every body's arrays are concatenated; ``meta[b]`` holds body b's offsets and
counts (the names in ``META``, passed to the kernel as ``-D M_<NAME>=<i>`` so
the two sides cannot drift apart).  Cell indices inside a body stay local.

Layout, chosen so that every loop in the kernel vectorises (PoCL vectorises a
work-item's own inner loops only, and gathers beat scatter-adds):

* Each spring is *owned* by one end cell.  The owner computes the force with
  its own state read contiguously and the partner's gathered, adds it to its
  own total, and stores it in the force scratch.  A cell's springs sit in
  slots d = 0, 1, ..., slot-major (``partner[d*n + i]``).  Cells are
  renumbered by falling number of owned springs, so slot d is a prefix of
  ``out_len[d]`` cells: no padded spring evaluations.
* The other end gathers the reaction from the scratch through an in-table
  (``in_idx[d*n + i]``, padded with an always-zero entry).  Ownership is
  balanced so that no cell receives many reactions (short in-table).
* Drag on ring entry r is stored, negated, after the springs in the scratch
  and reaches its cell through the same in-table.
* The CPG coupling of Eq. (1) is a dense k x k matrix per body, sender-major
  (``mat_cos[j*k + i]``), so the kernel adds column after column with
  contiguous, vectorised loops.  Evolved networks are dense (link
  probability >= 1/2, docs/model.md, "CPG links (Eq. 9) and initial states"): a body with 250 CPGs has ~30,000
  links, and a per-link loop was the swim's bottleneck.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from animat_cl.swim.body import Body
from animat_cl.config import Config

META = ("cell_off", "n_cells", "ring_off", "n_ring", "cpg_off", "n_cpg", "mat_off",
        "out_off", "n_out", "outlen_off", "in_off", "n_in", "fs_off", "rec_off")
M = {name: i for i, name in enumerate(META)}
BALANCE_ROUNDS = 64  # rounds of reaction re-assignment; converges in ~10 on Delaunay bodies


@dataclass
class Batch:
    """Flat host arrays for one launch; ``real`` is float64 or float32.

    ``order[b]`` maps body b's kernel cell numbering to its own: kernel cell j
    is the body's cell ``order[b][j]``.
    """

    meta: np.ndarray        # (B, len(META)) int32
    centre: np.ndarray      # (B, 2) float64, subtracted from positions (float32 accuracy)
    order: list             # B arrays (n,) int64
    state: np.ndarray       # (4 N,) real: per body [px | py | vx | vy], each n long
    cpg_state: np.ndarray   # (2 K,) real: per body [u | v], each k long
    partner: np.ndarray     # (sum Do*n,) int32: partner cell of spring slot (d, i)
    rest: np.ndarray        # (sum Do*n,) real: L0 of that spring
    src: np.ndarray         # (sum Do*n,) int32: index into the body's muscle inputs [y_u | y_v | -1]
    out_len: np.ndarray     # (sum Do,) int32: cells with more than d springs
    in_idx: np.ndarray      # (sum Di*n,) int32: force-scratch entries each cell subtracts
    ring_c: np.ndarray      # (R,) int32: cell, previous and next ring cell, hanging flag
    ring_p: np.ndarray
    ring_n: np.ndarray
    ring_hang: np.ndarray
    cpg_degree: np.ndarray  # (K,) real: |N_i|, links into CPG i
    mat_count: np.ndarray   # (sum k^2,) uint8: [j*k + i] = number of links (i, j); used unless real_matrix
    mat_cos: np.ndarray     # (sum k^2,) real: [j*k + i] = sum of cos phi_ij over links (i, j); when real_matrix
    mat_sin: np.ndarray     # (sum k^2,) real: the same with sin phi_ij
    real_matrix: bool       # the coupling uses mat_cos/mat_sin: a phase delay is non-zero, or a pair has > 255 links

    @property
    def n_bodies(self) -> int:
        return len(self.meta)

    def total(self, name: str) -> int:
        return int(self.meta[:, M[name]].sum())

    @property
    def fs_size(self) -> int:
        """Entries of the force scratch over the batch."""
        m = self.meta
        return int((m[:, M["n_out"]] * m[:, M["n_cells"]] + m[:, M["n_ring"]] + 1).sum())


def _rank_within(keys: np.ndarray) -> np.ndarray:
    """For each element, how many earlier elements share its key."""
    order = np.argsort(keys, kind="stable")
    sk = keys[order]
    start = np.r_[0, np.flatnonzero(sk[1:] != sk[:-1]) + 1]
    counts = np.diff(np.r_[start, len(sk)])
    rank = np.empty(len(keys), np.int64)
    rank[order] = np.arange(len(sk)) - np.repeat(start, counts)
    return rank


def balance_receivers(a: np.ndarray, b: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """Choose for each edge (a, b) the end that receives its reaction.

    ``fixed`` (N,) counts loads that cannot move (ring entries).  Moves one
    edge per cell and round from a cell to its partner while that lowers the
    larger of the two loads; returns the receiving cell of each edge.
    """
    deg = np.bincount(np.r_[a, b], minlength=len(fixed)) + fixed
    recv = np.where(deg[a] <= deg[b], a, b)
    for _ in range(BALANCE_ROUNDS):
        load = np.bincount(recv, minlength=len(fixed)) + fixed
        other = a + b - recv
        cand = np.flatnonzero(load[recv] > load[other] + 1)
        if not len(cand):
            break
        cand = cand[np.unique(recv[cand], return_index=True)[1]]
        cand = cand[np.unique(other[cand], return_index=True)[1]]
        recv[cand] = other[cand]
    return recv


def _offsets(c: np.ndarray) -> np.ndarray:
    """Exclusive prefix sums: where each body's block starts."""
    return np.r_[0, np.cumsum(c)[:-1]].astype(np.int64) if len(c) else np.zeros(0, np.int64)


def _cat(xs: list) -> np.ndarray:
    return np.concatenate(xs) if xs else np.zeros(0)


@dataclass
class _Index:
    """Per-batch counts and offsets, and the springs and ring in global cell numbers."""

    n: np.ndarray            # (B,) cells, springs s, ring entries r, CPGs k of each body
    s: np.ndarray
    r: np.ndarray
    k: np.ndarray
    cell_off: np.ndarray     # (B,) where each body's cells, ring entries, CPGs, k x k matrix start
    ring_off: np.ndarray
    cpg_off: np.ndarray
    mat_off: np.ndarray
    body_of_cell: np.ndarray    # (N,)
    body_of_spring: np.ndarray  # (S,)
    sa: np.ndarray           # (S,) spring ends, global cell numbers
    sb: np.ndarray
    ring: np.ndarray         # (R,) ring cells, global

    @classmethod
    def of(cls, bodies: list[Body]) -> "_Index":
        n, s, r, k = (np.array([f(b) for b in bodies], np.int64) for f in
                      (lambda b: b.n_cells, lambda b: b.n_springs, lambda b: len(b.ring), lambda b: b.n_cpg))
        cell_off, ring_off, cpg_off, mat_off = map(_offsets, (n, r, k, k * k))
        bos = np.repeat(np.arange(len(bodies)), s)
        sa = _cat([b.springs[:, 0] for b in bodies]).astype(np.int64) + cell_off[bos]
        sb = _cat([b.springs[:, 1] for b in bodies]).astype(np.int64) + cell_off[bos]
        ring = _cat([b.ring for b in bodies]).astype(np.int64) + np.repeat(cell_off, r)
        return cls(n, s, r, k, cell_off, ring_off, cpg_off, mat_off, np.repeat(np.arange(len(bodies)), n), bos,
                   sa, sb, ring)

    @property
    def n_cells(self) -> int:
        return int(self.n.sum())


@dataclass
class _Owners:
    """Which end owns each spring, and the cells renumbered by falling number of owned springs."""

    recv: np.ndarray         # (S,) the end that gathers the reaction (global)
    owner: np.ndarray        # (S,) the end that computes and keeps the force (global)
    new_order: np.ndarray    # (N,) kernel cell j is global cell new_order[j] (grouped by body)
    local: np.ndarray        # (N,) global cell -> its kernel index within its body
    Do: np.ndarray           # (B,) spring slots: the most springs a cell of the body owns
    d_out: np.ndarray        # (S,) the spring's slot at its owner

    @classmethod
    def of(cls, ix: _Index) -> "_Owners":
        N = ix.n_cells
        recv = balance_receivers(ix.sa, ix.sb, np.bincount(ix.ring, minlength=N))
        owner = ix.sa + ix.sb - recv
        out_deg = np.bincount(owner, minlength=N)
        new_order = np.lexsort((np.arange(N), -out_deg, ix.body_of_cell))
        new_of = np.empty(N, np.int64)
        new_of[new_order] = np.arange(N)
        Do = np.zeros(len(ix.n), np.int64)
        np.maximum.at(Do, ix.body_of_cell, out_deg)
        return cls(recv, owner, new_order, new_of - ix.cell_off[ix.body_of_cell], Do, _rank_within(owner))


def _out_table(ix: _Index, ow: _Owners, bodies: list[Body]):
    """Spring slot (d, i) of each owner: partner, rest length, muscle input; and out_len per slot."""
    o_body = ix.body_of_spring
    out_off = _offsets(ow.Do * ix.n)
    slot = out_off[o_body] + ow.d_out * ix.n[o_body] + ow.local[ow.owner]
    size_out = int((ow.Do * ix.n).sum())
    partner, rest, src = np.zeros(size_out, np.int64), np.zeros(size_out), np.zeros(size_out, np.int64)
    partner[slot] = ow.local[ow.recv]
    rest[slot] = _cat([b.rest_lengths for b in bodies])
    mcpg = _cat([b.muscle_cpg for b in bodies]).astype(np.int64)
    mneu = _cat([b.muscle_neuron for b in bodies]).astype(np.int64)
    kk = ix.k[o_body]
    src[slot] = np.where(mcpg < 0, 2 * kk, mneu * kk + mcpg)  # 2k: the passive entry y = -1
    outlen_off = _offsets(ow.Do)
    out_len = np.zeros(int(ow.Do.sum()), np.int64)
    if len(ow.owner):  # cells with more than d owned springs
        out_len[:] = np.bincount(outlen_off[o_body] + ow.d_out, minlength=len(out_len))
    return partner, rest, src, out_len, out_off, outlen_off


def _in_table(ix: _Index, ow: _Owners):
    """The force-scratch entries each cell subtracts: its reactions and the (negated) drag of its ring entries."""
    B = len(ix.n)
    o_body = ix.body_of_spring
    fs_off = _offsets(ow.Do * ix.n + ix.r + 1)
    fs_spring = ow.d_out * ix.n[o_body] + ow.local[ow.owner]       # local in the body's scratch
    ring_body = np.repeat(np.arange(B), ix.r)
    fs_ring = (ow.Do * ix.n)[ring_body] + np.arange(len(ix.ring)) - ix.ring_off[ring_body]
    tgt = np.r_[ow.recv, ix.ring]
    d_in = _rank_within(tgt)
    Di = np.zeros(B, np.int64)
    np.maximum.at(Di, ix.body_of_cell[tgt], d_in + 1)
    in_off = _offsets(Di * ix.n)
    in_idx = np.repeat(ow.Do * ix.n + ix.r, Di * ix.n)               # pad: the always-zero last entry
    tb = ix.body_of_cell[tgt]
    in_idx[in_off[tb] + d_in * ix.n[tb] + ow.local[tgt]] = np.r_[fs_spring, fs_ring]
    return in_idx, in_off, Di, fs_off


def _cell_state(ix: _Index, ow: _Owners, bodies: list[Body]):
    """[px | py | vx | vy] per body in kernel numbering, positions about each body's centroid; the centroids."""
    N, cb = ix.n_cells, ix.body_of_cell  # kernel cell j belongs to body cb[j] (the grouping is unchanged)
    pos = _cat([b.positions for b in bodies]).reshape(-1, 2)
    centre = np.zeros((len(ix.n), 2))
    np.add.at(centre, cb, pos)
    centre /= np.maximum(ix.n, 1)[:, None]
    pos_new = (pos - centre[cb])[ow.new_order]
    state = np.zeros(4 * N)
    jl = np.arange(N) - ix.cell_off[cb]
    base = 4 * ix.cell_off[cb]
    state[base + jl] = pos_new[:, 0]
    state[base + ix.n[cb] + jl] = pos_new[:, 1]
    return state, centre


def _cpg_state(bodies: list[Body], amp: float) -> np.ndarray:
    """[u | v] per body; a body without cpg_state0 starts at phase 0 on the limit cycle."""
    cpg = []
    for b in bodies:
        kb = b.n_cpg
        st0 = b.cpg_state0 if b.cpg_state0 is not None else np.column_stack([np.full(kb, amp), np.zeros(kb)])
        cpg += [st0[:, 0], st0[:, 1]]
    return _cat(cpg)


def _ring_tables(ix: _Index, ow: _Owners, bodies: list[Body]):
    """Ring entry r: its cell, previous and next ring cell (kernel numbering), hanging flag."""
    prev = _cat([np.roll(b.ring, 1) for b in bodies]).astype(np.int64) + np.repeat(ix.cell_off, ix.r)
    nxt = _cat([np.roll(b.ring, -1) for b in bodies]).astype(np.int64) + np.repeat(ix.cell_off, ix.r)
    return ow.local[ix.ring], ow.local[prev], ow.local[nxt], (prev == nxt)


def _coupling(ix: _Index, bodies: list[Body]):
    """Dense sender-major coupling matrices (link (i, j) at [j*k + i]) and |N_i|.

    Link counts as uint8 unless a phase delay is non-zero or a pair has more
    than 255 links (real_matrix): then cos/sin sums of the delays.
    """
    e = np.array([len(b.cpg_links) for b in bodies], np.int64)
    link_body = np.repeat(np.arange(len(bodies)), e)
    links = _cat([b.cpg_links for b in bodies]).reshape(-1, 2).astype(np.int64)
    phase = _cat([b.cpg_phase for b in bodies])
    at = ix.mat_off[link_body] + links[:, 1] * ix.k[link_body] + links[:, 0]
    size_mat = int((ix.k * ix.k).sum())
    count = np.bincount(at, minlength=size_mat)
    real_matrix = bool(np.any(phase != 0) or (count.size and count.max() > 255))  # uint8 counts would wrap
    if real_matrix:
        mat_cos, mat_sin = np.bincount(at, np.cos(phase), size_mat), np.bincount(at, np.sin(phase), size_mat)
        count = np.zeros(0)
    else:
        mat_cos = mat_sin = np.zeros(0)
    degree = np.bincount(ix.cpg_off[link_body] + links[:, 0], minlength=int(ix.k.sum())).astype(np.float64)
    return count, mat_cos, mat_sin, real_matrix, degree, size_mat


def pack(bodies: list[Body], config: Config, record_every: int = 0) -> Batch:
    """Concatenate ``bodies`` into one launch's arrays (vectorised over the batch)."""
    real = np.float64 if config.swim.precision == "float64" else np.float32
    ix = _Index.of(bodies)
    ow = _Owners.of(ix)
    partner, rest, src, out_len, out_off, outlen_off = _out_table(ix, ow, bodies)
    in_idx, in_off, Di, fs_off = _in_table(ix, ow)
    state, centre = _cell_state(ix, ow, bodies)
    cpg = _cpg_state(bodies, config.cpg.rho * np.sqrt(config.cpg.sigma))
    ring_c, ring_p, ring_n, ring_hang = _ring_tables(ix, ow, bodies)
    count, mat_cos, mat_sin, real_matrix, cpg_degree, size_mat = _coupling(ix, bodies)
    n, k = ix.n, ix.k
    n_rec = config.swim.n_steps // record_every + 1 if record_every > 0 else 0
    rec_off = _offsets(n_rec * 2 * (n + k))

    meta = np.column_stack([ix.cell_off, n, ix.ring_off, ix.r, ix.cpg_off, k, ix.mat_off,
                            out_off, ow.Do, outlen_off, in_off, Di, fs_off, rec_off])
    big = max([int(meta.max()) if meta.size else 0, len(partner), len(in_idx), size_mat,
               int((n_rec * 2 * (n + k)).sum())])
    if big >= 2**31:
        raise ValueError("batch too large for 32-bit indices; evaluate fewer bodies per call")
    order = [ow.new_order[ix.cell_off[i]:ix.cell_off[i] + n[i]] - ix.cell_off[i] for i in range(len(bodies))]
    i32 = np.int32
    return Batch(
        meta=meta.astype(i32), centre=centre, order=order,
        state=state.astype(real), cpg_state=cpg.astype(real),
        partner=partner.astype(i32), rest=rest.astype(real), src=src.astype(i32),
        out_len=out_len.astype(i32), in_idx=in_idx.astype(i32),
        ring_c=ring_c.astype(i32), ring_p=ring_p.astype(i32), ring_n=ring_n.astype(i32),
        ring_hang=ring_hang.astype(i32),
        cpg_degree=cpg_degree.astype(real), mat_count=count.astype(np.uint8),
        mat_cos=mat_cos.astype(real), mat_sin=mat_sin.astype(real), real_matrix=real_matrix)
