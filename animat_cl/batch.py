"""Pack many ``Body`` objects into the flat arrays that ``kernels/swim.cl`` reads.

Every body's arrays are concatenated; ``meta[b]`` holds body b's offsets and
counts (the names in ``META``, passed to the kernel as ``-D M_<NAME>=<i>`` so
the two sides cannot drift apart).  Cell indices inside a body stay local.

Spring and drag forces reach the cells by *gather*, not scatter: for each cell
the kernel reads its incident force entries from a slot-major table
(``slot_idx[d * n + i]``, sign ``slot_w``), so each loop over cells vectorises.
Entries 0..s-1 of a body's force scratch are its springs (force on the first
cell: +, on the second: -), entries s..s+b-1 the drag on each ring entry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .body import Body
from .config import Config

META = ("cell_off", "n_cells", "spring_off", "n_springs", "ring_off", "n_ring",
        "cpg_off", "n_cpg", "link_off", "n_links", "slot_off", "n_slots", "rec_off")
M = {name: i for i, name in enumerate(META)}


@dataclass
class Batch:
    """Flat host arrays for one launch; ``real`` is float64 or float32."""

    meta: np.ndarray        # (B, len(META)) int32
    centre: np.ndarray      # (B, 2) float64, subtracted from positions (float32 accuracy)
    state: np.ndarray       # (4 N,) real: per body [px | py | vx | vy], each n long
    cpg_state: np.ndarray   # (2 K,) real: per body [u | v], each k long
    spring_a: np.ndarray    # (S,) int32, local cell index
    spring_b: np.ndarray    # (S,) int32
    spring_src: np.ndarray  # (S,) int32, index into the body's muscle inputs [y_u | y_v | -1]
    rest: np.ndarray        # (S,) real, L0
    ring_c: np.ndarray      # (R,) int32: cell, previous and next ring cell, hanging flag
    ring_p: np.ndarray
    ring_n: np.ndarray
    ring_hang: np.ndarray
    slot_idx: np.ndarray    # (sum n*D,) int32, into the body's force scratch
    slot_w: np.ndarray      # (sum n*D,) real, +1 / -1 / 0
    link_i: np.ndarray      # (E,) int32 local CPG index: receiving CPG
    link_j: np.ndarray      # (E,) int32: sending CPG
    link_cos: np.ndarray    # (E,) real, cos phi_ij
    link_sin: np.ndarray    # (E,) real, sin phi_ij

    @property
    def n_bodies(self) -> int:
        return len(self.meta)

    @property
    def totals(self) -> dict:
        m = self.meta
        return {name: int(m[:, M["n_" + name]].sum()) for name in ("cells", "springs", "ring", "cpg", "links")}


def slot_table(n: int, springs: np.ndarray, ring: np.ndarray):
    """Slot-major gather table of one body: ``(idx (D*n,), w (D*n,), D)``.

    Cell i sums ``w[d*n+i] * f[idx[d*n+i]]`` over d < D, D = largest degree.
    """
    s = len(springs)
    cells = np.concatenate([springs[:, 0], springs[:, 1], ring]).astype(np.int64)
    entry = np.concatenate([np.arange(s), np.arange(s), s + np.arange(len(ring))])
    sign = np.concatenate([np.ones(s), -np.ones(s), np.ones(len(ring))])
    order = np.argsort(cells, kind="stable")
    cells, entry, sign = cells[order], entry[order], sign[order]
    counts = np.bincount(cells, minlength=n)
    D = int(counts.max()) if len(cells) else 0
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rank = np.arange(len(cells)) - start[cells]
    idx = np.zeros(D * n, np.int32)
    w = np.zeros(D * n)
    idx[rank * n + cells] = entry
    w[rank * n + cells] = sign
    return idx, w, D


def pack(bodies: list[Body], config: Config, record_every: int = 0) -> Batch:
    """Concatenate ``bodies`` (one Python step per body, none per cell)."""
    real = np.float64 if config.swim.precision == "float64" else np.float32
    amp = config.cpg.rho * np.sqrt(config.cpg.sigma)
    n_rec = config.swim.n_steps // record_every + 1 if record_every > 0 else 0
    meta = np.zeros((len(bodies), len(META)), np.int64)
    parts = {k: [] for k in ("state", "cpg", "sa", "sb", "src", "rest", "rc", "rp", "rn", "rh",
                             "sidx", "sw", "li", "lj", "lc", "ls")}
    centre = np.zeros((len(bodies), 2))
    off = dict.fromkeys(("cell", "spring", "ring", "cpg", "link", "slot", "rec"), 0)
    for b, body in enumerate(bodies):
        n, s, r, k, e = body.n_cells, body.n_springs, len(body.ring), body.n_cpg, len(body.cpg_links)
        idx, w, D = slot_table(n, body.springs, body.ring)
        meta[b] = (off["cell"], n, off["spring"], s, off["ring"], r, off["cpg"], k,
                   off["link"], e, off["slot"], D, off["rec"])
        centre[b] = body.positions.mean(axis=0)
        pos = body.positions - centre[b]
        parts["state"].append(np.concatenate([pos[:, 0], pos[:, 1], np.zeros(2 * n)]))
        st0 = body.cpg_state0
        if st0 is None:  # phase 0 on the limit cycle
            st0 = np.column_stack([np.full(k, amp), np.zeros(k)])
        parts["cpg"].append(np.concatenate([st0[:, 0], st0[:, 1]]))
        parts["sa"].append(body.springs[:, 0])
        parts["sb"].append(body.springs[:, 1])
        parts["src"].append(np.where(body.muscle_cpg < 0, 2 * k, body.muscle_neuron * k + body.muscle_cpg))
        parts["rest"].append(body.rest_lengths)
        prev, nxt = np.roll(body.ring, 1), np.roll(body.ring, -1)
        parts["rc"].append(body.ring)
        parts["rp"].append(prev)
        parts["rn"].append(nxt)
        parts["rh"].append((prev == nxt).astype(np.int64))
        parts["sidx"].append(idx)
        parts["sw"].append(w)
        parts["li"].append(body.cpg_links[:, 0])
        parts["lj"].append(body.cpg_links[:, 1])
        parts["lc"].append(np.cos(body.cpg_phase))
        parts["ls"].append(np.sin(body.cpg_phase))
        for key, inc in (("cell", n), ("spring", s), ("ring", r), ("cpg", k), ("link", e),
                         ("slot", D * n), ("rec", n_rec * 2 * (n + k))):
            off[key] += inc
    if max(off.values()) >= 2**31:
        raise ValueError("batch too large for 32-bit indices; evaluate fewer bodies per call")

    def cat(key, dtype):
        return np.ascontiguousarray(np.concatenate(parts[key]) if parts[key] else np.zeros(0), dtype=dtype)

    i32 = np.int32
    return Batch(meta.astype(i32), centre, cat("state", real), cat("cpg", real), cat("sa", i32),
                 cat("sb", i32), cat("src", i32), cat("rest", real), cat("rc", i32), cat("rp", i32),
                 cat("rn", i32), cat("rh", i32), cat("sidx", i32), cat("sw", real), cat("li", i32),
                 cat("lj", i32), cat("lc", real), cat("ls", real))
