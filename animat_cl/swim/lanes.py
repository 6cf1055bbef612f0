"""Lane groups: VW bodies swum in the SIMD lanes of one work-item (kernels/lanes.h).

``kernels/swim.cl`` built with ``-DVW=W`` swims three kinds of unit, one per
work-item, all in one launch:

* one body (``UNIT_ONE``), the layout of ``pack``;
* a clone group (``UNIT_CLONES``): W bodies with the same spring and ring
  tables (``table_key``), consecutive in the batch, their per-body reals and
  link counts rewritten lane-fastest; the tables are read once for all
  lanes.  The offspring of a converged run are such near-clones (paper seeds
  2-4: all but a few of 300);
* a padded group (``UNIT_PADDED``): W bodies with the same cell count and the
  same CPG count // 4 but their own tables (paper seed 1's 128-cell offspring
  differ in a few Delaunay flips), copied into a block after the batch's
  bodies with a meta row of their own: every array padded to the group's
  largest counts and interleaved, loads through the tables gathered, spring
  slots a lane does not own masked.

Each lane does the one-body code's operations in its order, and padding
only ever adds exact zeros (a padded CPG sends 0, a padded in-table entry
subtracts the scratch's zero), so results are bit for bit the same as
``lanes = 0`` (tests/swim/test_lanes.py).  The CPG count // 4 keeps the
coupling's eight- and four-sender passes (kernels/cpg.cl) the same for
every lane of a group: padded senders fall into the one-sender tail.

``plan`` chooses the groups and the packing order, ``arrange`` lays out a
packed batch for them and returns the ``Layout`` the evaluator launches.
"""

from __future__ import annotations

import hashlib
from collections import defaultdict
from dataclasses import dataclass, replace

import numpy as np

from animat_cl.swim.body import Body
from animat_cl.swim.pack import M, Batch

WIDTHS = (0, 4, 8, 16)  # 0: one body per work-item only
UNIT_ONE, UNIT_CLONES, UNIT_PADDED = 0, 1, 2  # kernels/swim.cl's UNIT_* (passed as -D options)
CPG_BLOCK = 4  # a padded group's CPG counts share count // CPG_BLOCK (kernels/cpg.cl's passes)


@dataclass
class Layout:
    """One launch's work-items and the extents of its scratch arrays.

    ``units`` (U, 3) int32: meta row, first body, kind (``UNIT_*``); rows
    ``n_bodies`` and up are padded groups'.  ``cells``, ``cpgs``, ``fs`` and
    ``y`` are the lengths the cell, CPG, force and muscle-input scratch need,
    in cells, CPGs, entries and reals.
    """

    units: np.ndarray
    n_bodies: int
    cells: int
    cpgs: int
    fs: int
    y: int


def one_body(batch: Batch) -> Layout:
    """Every body its own work-item: the layout without lanes."""
    b = batch.n_bodies
    units = np.column_stack([np.arange(b), np.arange(b), np.full(b, UNIT_ONE)]).astype(np.int32)
    return Layout(units, b, batch.total("n_cells"), batch.total("n_cpg"), batch.fs_size,
                  2 * batch.total("n_cpg") + b)


def table_key(body: Body) -> bytes:
    """What the kernel's shared tables are a function of: cell and CPG counts, springs, ring, muscles."""
    h = hashlib.blake2b(digest_size=16)
    h.update(np.array([body.n_cells, body.n_cpg], np.int64).tobytes())
    for a in (body.springs, body.ring, body.muscle_cpg, body.muscle_neuron):
        h.update(np.ascontiguousarray(a, np.int64).tobytes())
    return h.digest()


def plan(bodies: list[Body], width: int, padded: bool = True) -> tuple[np.ndarray, list]:
    """``(perm, groups)``: pack ``bodies[perm]``; ``groups`` lists ``(start, kind)`` of ``width`` consecutive bodies.

    Clone groups first, then (``padded``) groups of the rest with the same
    cell count and CPG count // 4; groups keep the given order of their first
    members (evaluate gives the largest bodies first), the bodies left over
    follow in their given order.
    """
    if width not in WIDTHS:
        raise ValueError(f"lane width must be one of {WIDTHS}, got {width!r}")
    n = len(bodies)
    if width == 0:
        return np.arange(n), []
    groups, rest = _full_groups(range(n), lambda i: table_key(bodies[i]), width, UNIT_CLONES)
    if padded:
        more, rest = _full_groups(rest, lambda i: (bodies[i].n_cells, bodies[i].n_cpg // CPG_BLOCK), width,
                                  UNIT_PADDED)
        groups += more
    groups.sort(key=lambda g: g[0][0])
    perm = [i for members, _ in groups for i in members] + sorted(rest)
    return np.array(perm, np.int64), [(j * width, kind) for j, (_, kind) in enumerate(groups)]


def _full_groups(items, key, width, kind):
    by_key = defaultdict(list)
    for i in items:
        by_key[key(i)].append(i)
    groups, rest = [], []
    for members in by_key.values():
        full = len(members) - len(members) % width
        groups += [(members[j:j + width], kind) for j in range(0, full, width)]
        rest += members[full:]
    return groups, rest


_TABLES = (("partner", "out_off", lambda m: m[M["n_out"]] * m[M["n_cells"]]),
           ("src", "out_off", lambda m: m[M["n_out"]] * m[M["n_cells"]]),
           ("out_len", "outlen_off", lambda m: m[M["n_out"]]),
           ("in_idx", "in_off", lambda m: m[M["n_in"]] * m[M["n_cells"]]),
           ("ring_c", "ring_off", lambda m: m[M["n_ring"]]), ("ring_p", "ring_off", lambda m: m[M["n_ring"]]),
           ("ring_n", "ring_off", lambda m: m[M["n_ring"]]), ("ring_hang", "ring_off", lambda m: m[M["n_ring"]]))
_COUNTS = [M[c] for c in ("n_cells", "n_ring", "n_cpg", "n_out", "n_in")]


def same_tables(batch: Batch, first: int, width: int) -> bool:
    """Whether bodies first .. first + width - 1 have the same counts and integer tables."""
    meta = batch.meta
    if not (meta[first:first + width, _COUNTS] == meta[first, _COUNTS]).all():
        return False
    m0 = meta[first]
    for name, off, size in _TABLES:
        a, L = getattr(batch, name), int(size(m0))
        ref = a[m0[M[off]]:m0[M[off]] + L]
        if any(not np.array_equal(a[meta[b, M[off]]:meta[b, M[off]] + L], ref) for b in range(first + 1, first + width)):
            return False
    return True


def _lane_fastest(a: np.ndarray, starts, length, width: int) -> np.ndarray:
    """Each block ``a[s : s + width*L]`` ((width, L) body-major) rewritten (L, width)."""
    a = a.copy()
    for s, L in zip(starts, length):
        if L:
            a[s:s + width * L] = a[s:s + width * L].reshape(width, L).T.ravel()
    return a


def _interleave_clones(batch: Batch, first: np.ndarray, width: int) -> Batch:
    """Every clone group's per-body reals (and link counts) lane-fastest, in place of the bodies' own."""
    if not len(first):
        return batch
    m = batch.meta[first].astype(np.int64)
    n, k, Do = m[:, M["n_cells"]], m[:, M["n_cpg"]], m[:, M["n_out"]]
    fields = dict(
        state=(4 * m[:, M["cell_off"]], 4 * n), cpg_state=(2 * m[:, M["cpg_off"]], 2 * k),
        rest=(m[:, M["out_off"]], Do * n), cpg_degree=(m[:, M["cpg_off"]], k))
    mats = ("mat_cos", "mat_sin") if batch.real_matrix else ("mat_count",)
    fields.update({name: (m[:, M["mat_off"]], k * k) for name in mats})
    return replace(batch, **{name: _lane_fastest(getattr(batch, name), s.tolist(), L.tolist(), width)
                             for name, (s, L) in fields.items()})


def arrange(batch: Batch, groups: list, width: int) -> tuple[Batch, Layout]:
    """The batch laid out for ``groups`` (from ``plan``, in the packed order), and its ``Layout``.

    A clone group whose packed tables differ after all (``table_key`` is a
    hash) swims as one-body units.
    """
    base = one_body(batch)
    if not groups:
        return batch, base
    units, clones, padded, grouped = [], [], [], set()
    for start, kind in groups:
        if kind == UNIT_CLONES and not same_tables(batch, start, width):
            continue
        (clones if kind == UNIT_CLONES else padded).append(start)
        grouped.update(range(start, start + width))
        units.append((start, kind))
    out = _interleave_clones(batch, np.array(clones, np.int64), width)
    out, rows, extra = _append_padded(out, padded, width, base)
    row_of = dict(zip(padded, rows))
    table = [(row_of.get(s, s), s, kind) for s, kind in units]
    table += [(b, b, UNIT_ONE) for b in range(batch.n_bodies) if b not in grouped]
    return out, Layout(np.array(table, np.int32).reshape(-1, 3), batch.n_bodies, *extra)


def _padded_body(batch: Batch, b: int, N: int, Bn: int, K: int, Do: int, Di: int) -> dict:
    """Body b's arrays padded to N cells, Bn ring entries, K CPGs, Do spring slots and in-table depth Di."""
    m = batch.meta[b].astype(np.int64)
    n, r, k, do, di = (int(m[M[c]]) for c in ("n_cells", "n_ring", "n_cpg", "n_out", "n_in"))
    co, ro, ko, mo, oo = (int(m[M[c]]) for c in ("cell_off", "ring_off", "cpg_off", "mat_off", "out_off"))
    out = {}
    state = np.zeros((4, N), batch.state.dtype)
    state[:, :n] = batch.state[4 * co:4 * (co + n)].reshape(4, n)
    out["state"] = state
    cpg = np.zeros((2, K), batch.cpg_state.dtype)
    cpg[:, :k] = batch.cpg_state[2 * ko:2 * (ko + k)].reshape(2, k)
    out["cpg_state"] = cpg
    partner = np.tile(np.arange(N, dtype=np.int64), (Do, 1))        # a padded slot points at its own cell
    partner[:do, :n] = batch.partner[oo:oo + do * n].reshape(do, n)
    out["partner"] = partner
    src = np.full((Do, N), 2 * K, np.int64)                           # the passive entry y = -1
    s = batch.src[oo:oo + do * n].reshape(do, n).astype(np.int64)
    src[:do, :n] = np.where(s == 2 * k, 2 * K, np.where(s >= k, s - k + K, s))  # [y_u | y_v | -1] of K CPGs
    out["src"] = src
    rest = np.ones((Do, N), batch.rest.dtype)
    rest[:do, :n] = batch.rest[oo:oo + do * n].reshape(do, n)
    out["rest"] = rest
    out_len = np.zeros(Do, np.int64)
    out_len[:do] = batch.out_len[m[M["outlen_off"]]:m[M["outlen_off"]] + do]
    out["out_len"] = out_len
    e = batch.in_idx[m[M["in_off"]]:m[M["in_off"]] + di * n].reshape(di, n).astype(np.int64)
    zero = Do * N + Bn                                                # the scratch's always-zero entry
    spring = e < do * n
    ring = (e >= do * n) & (e < do * n + r)
    e = np.where(spring, (e // n) * N + e % n, np.where(ring, Do * N + (e - do * n), zero))
    in_idx = np.full((Di, N), zero, np.int64)
    in_idx[:di, :n] = e
    out["in_idx"] = in_idx
    for name in ("ring_c", "ring_p", "ring_n", "ring_hang"):
        t = np.zeros(Bn, np.int64)
        t[:r] = getattr(batch, name)[ro:ro + r]
        out[name] = t
    deg = np.zeros(K, batch.cpg_degree.dtype)
    deg[:k] = batch.cpg_degree[ko:ko + k]
    out["cpg_degree"] = deg
    for name in (("mat_cos", "mat_sin") if batch.real_matrix else ("mat_count",)):
        a = getattr(batch, name)
        mat = np.zeros((K, K), a.dtype)
        mat[:k, :k] = a[mo:mo + k * k].reshape(k, k)                  # sender-major [j, i]
        out[name] = mat
    return out


def _append_padded(batch: Batch, starts: list, width: int, base: Layout):
    """The padded groups' blocks appended to the batch's arrays, with a meta row each."""
    extents = [base.cells, base.cpgs, base.fs, base.y]
    if not starts:
        return batch, [], extents
    arrays = {name: [getattr(batch, name)] for name in
              ("state", "cpg_state", "partner", "src", "rest", "out_len", "in_idx", "ring_c", "ring_p", "ring_n",
               "ring_hang", "cpg_degree") + (("mat_cos", "mat_sin") if batch.real_matrix else ("mat_count",))}
    lengths = {name: len(a[0]) for name, a in arrays.items()}
    rows, meta_rows = [], []
    cells, cpgs, fs, y = extents
    for j, start in enumerate(starts):
        mm = batch.meta[start:start + width].astype(np.int64)
        N, Bn, K, Do, Di = (int(mm[:, M[c]].max()) for c in ("n_cells", "n_ring", "n_cpg", "n_out", "n_in"))
        bodies = [_padded_body(batch, b, N, Bn, K, Do, Di) for b in range(start, start + width)]
        row = np.zeros(len(M), np.int64)
        row[[M["n_cells"], M["n_ring"], M["n_cpg"], M["n_out"], M["n_in"]]] = N, Bn, K, Do, Di
        row[M["cell_off"]], row[M["cpg_off"]] = cells, cpgs
        for name, col in (("ring_c", "ring_off"), ("mat_cos" if batch.real_matrix else "mat_count", "mat_off"),
                          ("partner", "out_off"), ("out_len", "outlen_off"), ("in_idx", "in_off")):
            row[M[col]] = lengths[name]
        row[M["fs_off"]], row[M["y_off"]] = fs, y
        for name in arrays:
            block = np.stack([bd[name].ravel() for bd in bodies])    # (width, L), then lane-fastest
            arrays[name].append(block.T.ravel().astype(arrays[name][0].dtype))
            lengths[name] += block.size
        cells, cpgs = cells + width * N, cpgs + width * K
        fs, y = fs + width * (Do * N + Bn + 1), y + width * (2 * K + 1)
        rows.append(batch.n_bodies + j)
        meta_rows.append(row)
    meta = np.vstack([batch.meta, np.array(meta_rows, np.int64).astype(batch.meta.dtype)])
    if meta.max() >= 2**31 or max(lengths.values()) >= 2**31:
        raise ValueError("batch too large for 32-bit indices; evaluate fewer bodies per call")
    out = replace(batch, meta=meta, **{name: np.concatenate(parts) for name, parts in arrays.items()})
    return out, rows, [cells, cpgs, fs, y]
