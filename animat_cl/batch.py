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
  probability >= 1/2, MODEL.md section 5): a body with 250 CPGs has ~30,000
  links, and a per-link loop was the swim's bottleneck.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .body import Body
from .config import Config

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
    mat_count: np.ndarray   # (sum k^2,) uint8: [j*k + i] = number of links (i, j); used when not has_phase
    mat_cos: np.ndarray     # (sum k^2,) real: [j*k + i] = sum of cos phi_ij over links (i, j); when has_phase
    mat_sin: np.ndarray     # (sum k^2,) real: the same with sin phi_ij
    has_phase: bool         # some link has a non-zero phase delay (or a pair has over 255 links)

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


def pack(bodies: list[Body], config: Config, record_every: int = 0) -> Batch:
    """Concatenate ``bodies`` into one launch's arrays (vectorised over the batch)."""
    real = np.float64 if config.swim.precision == "float64" else np.float32
    amp = config.cpg.rho * np.sqrt(config.cpg.sigma)
    B = len(bodies)
    n = np.array([b.n_cells for b in bodies], np.int64)
    s = np.array([b.n_springs for b in bodies], np.int64)
    r = np.array([len(b.ring) for b in bodies], np.int64)
    k = np.array([b.n_cpg for b in bodies], np.int64)

    def offsets(c):
        return np.r_[0, np.cumsum(c)[:-1]].astype(np.int64) if len(c) else np.zeros(0, np.int64)

    cell_off, spring_off, ring_off, cpg_off, mat_off = map(offsets, (n, s, r, k, k * k))
    N = int(n.sum())
    body_of_cell = np.repeat(np.arange(B), n)
    body_of_spring = np.repeat(np.arange(B), s)
    cat = (lambda xs: np.concatenate(xs) if xs else np.zeros(0))
    sa = cat([b.springs[:, 0] for b in bodies]).astype(np.int64) + cell_off[body_of_spring]
    sb = cat([b.springs[:, 1] for b in bodies]).astype(np.int64) + cell_off[body_of_spring]
    ring = cat([b.ring for b in bodies]).astype(np.int64) + np.repeat(cell_off, r)

    # Who owns each spring, and the renumbering by falling out-degree.
    recv = balance_receivers(sa, sb, np.bincount(ring, minlength=N))
    owner = sa + sb - recv
    out_deg = np.bincount(owner, minlength=N)
    new_order = np.lexsort((np.arange(N), -out_deg, body_of_cell))  # global, grouped by body
    new_of = np.empty(N, np.int64)
    new_of[new_order] = np.arange(N)
    local = new_of - cell_off[body_of_cell]  # old global cell -> new local index
    Do = np.zeros(B, np.int64)
    np.maximum.at(Do, body_of_cell, out_deg)

    # Out table: spring slot (d, i) of its owner.
    d_out = _rank_within(owner)
    out_off = offsets(Do * n)
    o_body = body_of_spring
    slot = out_off[o_body] + d_out * n[o_body] + local[owner]
    size_out = int((Do * n).sum())
    partner = np.zeros(size_out, np.int64)
    rest = np.zeros(size_out)
    src = np.zeros(size_out, np.int64)
    partner[slot] = local[recv]
    rest[slot] = cat([b.rest_lengths for b in bodies])
    mcpg = cat([b.muscle_cpg for b in bodies]).astype(np.int64)
    mneu = cat([b.muscle_neuron for b in bodies]).astype(np.int64)
    kk = k[o_body]
    src[slot] = np.where(mcpg < 0, 2 * kk, mneu * kk + mcpg)
    outlen_off = offsets(Do)
    out_len = np.zeros(int(Do.sum()), np.int64)
    if len(owner):  # cells with more than d owned springs
        cnt = np.bincount(outlen_off[o_body] + d_out, minlength=len(out_len))
        out_len[:] = cnt

    # In table: each receiver subtracts its reactions and (negated) drags.
    fs_off = offsets(Do * n + r + 1)
    fs_spring = d_out * n[o_body] + local[owner]            # local in the body's scratch
    ring_body = np.repeat(np.arange(B), r)
    ring_local = np.arange(len(ring)) - ring_off[ring_body]
    fs_ring = (Do * n)[ring_body] + ring_local
    tgt = np.r_[recv, ring]
    ent = np.r_[fs_spring, fs_ring]
    d_in = _rank_within(tgt)
    Di = np.zeros(B, np.int64)
    np.maximum.at(Di, body_of_cell[tgt], d_in + 1)
    in_off = offsets(Di * n)
    in_idx = np.repeat(Do * n + r, Di * n)                  # pad: the always-zero last entry
    tb = body_of_cell[tgt]
    in_idx[in_off[tb] + d_in * n[tb] + local[tgt]] = ent

    # Cell state, renumbered; positions about each body's centroid.
    pos = cat([b.positions for b in bodies]).reshape(-1, 2)
    centre = np.zeros((B, 2))
    np.add.at(centre, body_of_cell, pos)
    centre /= np.maximum(n, 1)[:, None]
    pos_new = (pos - centre[body_of_cell])[new_order]
    state = np.zeros(4 * N)
    cb = body_of_cell  # new global cell j belongs to body cb[j] (grouping unchanged)
    jl = np.arange(N) - cell_off[cb]
    base = 4 * cell_off[cb]
    state[base + jl] = pos_new[:, 0]
    state[base + n[cb] + jl] = pos_new[:, 1]

    cpg = []
    for b, kb in zip(bodies, k):
        st0 = b.cpg_state0 if b.cpg_state0 is not None else np.column_stack([np.full(kb, amp), np.zeros(kb)])
        cpg += [st0[:, 0], st0[:, 1]]

    prev = cat([np.roll(b.ring, 1) for b in bodies]).astype(np.int64) + np.repeat(cell_off, r)
    nxt = cat([np.roll(b.ring, -1) for b in bodies]).astype(np.int64) + np.repeat(cell_off, r)
    # Dense coupling matrices: link (i, j) of body b adds cos/sin phi_ij at [j*k + i].
    e = np.array([len(b.cpg_links) for b in bodies], np.int64)
    link_body = np.repeat(np.arange(B), e)
    links = cat([b.cpg_links for b in bodies]).reshape(-1, 2).astype(np.int64)
    phase = cat([b.cpg_phase for b in bodies])
    at = mat_off[link_body] + links[:, 1] * k[link_body] + links[:, 0]
    size_mat = int((k * k).sum())
    count = np.bincount(at, minlength=size_mat)
    has_phase = bool(np.any(phase != 0) or (count.size and count.max() > 255))
    if has_phase:
        mat_cos, mat_sin = np.bincount(at, np.cos(phase), size_mat), np.bincount(at, np.sin(phase), size_mat)
        count = np.zeros(0)
    else:
        mat_cos = mat_sin = np.zeros(0)
    cpg_degree = np.bincount(cpg_off[link_body] + links[:, 0], minlength=int(k.sum())).astype(np.float64)
    n_rec = config.swim.n_steps // record_every + 1 if record_every > 0 else 0
    rec_off = offsets(n_rec * 2 * (n + k))

    meta = np.column_stack([cell_off, n, ring_off, r, cpg_off, k, mat_off,
                            out_off, Do, outlen_off, in_off, Di, fs_off, rec_off])
    big = max([int(meta.max()) if meta.size else 0, size_out, len(in_idx), size_mat,
               int((n_rec * 2 * (n + k)).sum())])
    if big >= 2**31:
        raise ValueError("batch too large for 32-bit indices; evaluate fewer bodies per call")
    order = [new_order[cell_off[i]:cell_off[i] + n[i]] - cell_off[i] for i in range(B)]
    i32 = np.int32
    return Batch(
        meta=meta.astype(i32), centre=centre, order=order,
        state=state.astype(real), cpg_state=cat(cpg).astype(real),
        partner=partner.astype(i32), rest=rest.astype(real), src=src.astype(i32),
        out_len=out_len.astype(i32), in_idx=in_idx.astype(i32),
        ring_c=local[ring].astype(i32), ring_p=local[prev].astype(i32), ring_n=local[nxt].astype(i32),
        ring_hang=(prev == nxt).astype(i32),
        cpg_degree=cpg_degree.astype(real), mat_count=count.astype(np.uint8),
        mat_cos=mat_cos.astype(real), mat_sin=mat_sin.astype(real), has_phase=has_phase)
