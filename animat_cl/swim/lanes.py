"""Lane groups: bodies with the same spring and ring tables swum in the SIMD lanes of one work-item.

The bodies of an evolved generation are near-clones: in the paper runs' last
generations 292 of 299 offspring share one cell count, and all but a few
share one spring and ring topology (docs/performance.md, "Lane groups"), while
their rest lengths, states and CPG links differ.  ``kernels/swim.cl`` built
with ``-DVW=W`` swims W such bodies in the lanes of one work-item's vector
types, reading the shared integer tables once (no gathers, no padding, no
masks); every other body is a one-body unit, as before.  Each lane does the
one-body code's operations in its order, so results are bit for bit the same
(tests/swim/test_lanes.py).  Groups of bodies with their own tables, padded
and gathered, were bit for bit too but slower than one body per work-item
(commit a4a7b43; docs/performance.md, "Lane groups").

``plan`` orders a launch's bodies so that each group's bodies are
consecutive; ``units`` checks the packed tables and lists the work-items;
``interleave`` rewrites each group's per-body real arrays (and link counts)
lane-fastest, the layout the kernel's lane code reads.
"""

from __future__ import annotations

import hashlib
from collections import defaultdict
from dataclasses import replace

import numpy as np

from animat_cl.swim.body import Body
from animat_cl.swim.pack import M, Batch

WIDTHS = (0, 4, 8, 16)  # 0: one body per work-item only
# A clone group's swim over its bodies' one-body swims, by cell count, measured at W = 8 (docs/performance.md,
# "Lane groups": 32 bodies of one genome under 32 eval seeds, and the paper runs' offspring).  A key's last
# bodies fill a group of their own, its spare lanes repeating its last body, when that is cheaper than one
# work-item each: when they are more than width * cost of its lanes (3 of 8 at 14-90 cells, 6 at 466).
LANE_COST = ((14, 0.26), (44, 0.29), (87, 0.35), (128, 0.57), (272, 0.64), (466, 0.70))


def partial_min(n_cells: int, width: int) -> int:
    """The fewest bodies of one key that fill a lane group of ``width`` (spare lanes repeating one)."""
    cells, cost = zip(*LANE_COST)
    return int(np.floor(width * np.interp(n_cells, cells, cost))) + 1


def table_key(body: Body) -> bytes:
    """What the kernel's shared tables are a function of: cell and CPG counts, springs, ring, muscles."""
    h = hashlib.blake2b(digest_size=16)
    h.update(np.array([body.n_cells, body.n_cpg], np.int64).tobytes())
    for a in (body.springs, body.ring, body.muscle_cpg, body.muscle_neuron):
        h.update(np.ascontiguousarray(a, np.int64).tobytes())
    return h.digest()


def plan(bodies: list[Body], width: int) -> tuple[np.ndarray, int]:
    """``(perm, n_grouped)``: pack ``bodies[perm]``; its first ``n_grouped`` form groups of ``width``.

    A group's spare lanes (``partial_min``) repeat its last body, so
    ``perm`` may hold an index more than once: a body's results are those of
    its first place in ``perm`` (``first_places``).  Groups keep the given
    order of their first members (evaluate gives the largest bodies first);
    the ungrouped bodies follow in their given order.
    """
    if width not in WIDTHS:
        raise ValueError(f"lane width must be one of {WIDTHS}, got {width!r}")
    n = len(bodies)
    if width == 0:
        return np.arange(n), 0
    by_key = defaultdict(list)
    for i, b in enumerate(bodies):
        by_key[table_key(b)].append(i)
    groups, rest = [], []
    for members in by_key.values():
        full = len(members) - len(members) % width
        groups += [members[j:j + width] for j in range(0, full, width)]
        left = members[full:]
        if left and len(left) >= partial_min(bodies[left[0]].n_cells, width):
            groups.append(left + [left[-1]] * (width - len(left)))
        else:
            rest += left
    groups.sort(key=lambda g: g[0])
    grouped = [i for g in groups for i in g]
    return np.array(grouped + sorted(rest), np.int64), len(grouped)


def first_places(perm: np.ndarray) -> np.ndarray:
    """``places[i]``: the first position of body i in ``perm`` (which holds every index at least once)."""
    values, places = np.unique(perm, return_index=True)
    if not np.array_equal(values, np.arange(len(values))):
        raise ValueError("plan's order must hold every body")
    return places


_TABLES = (("partner", "out_off", lambda m: m[M["n_out"]] * m[M["n_cells"]]),
           ("src", "out_off", lambda m: m[M["n_out"]] * m[M["n_cells"]]),
           ("out_len", "outlen_off", lambda m: m[M["n_out"]]),
           ("in_idx", "in_off", lambda m: m[M["n_in"]] * m[M["n_cells"]]),
           ("ring_c", "ring_off", lambda m: m[M["n_ring"]]), ("ring_p", "ring_off", lambda m: m[M["n_ring"]]),
           ("ring_n", "ring_off", lambda m: m[M["n_ring"]]), ("ring_hang", "ring_off", lambda m: m[M["n_ring"]]))
_COUNTS = [M[c] for c in ("n_cells", "n_ring", "n_cpg", "n_out", "n_in")]


def _same_tables(batch: Batch, first: int, width: int) -> bool:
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


def one_per_body(start: int, stop: int) -> np.ndarray:
    """(stop - start, 2) int32 work-items of bodies start .. stop - 1, one body each."""
    b = np.arange(start, stop, dtype=np.int32)
    return np.column_stack([b, np.ones_like(b)])


def units(batch: Batch, n_grouped: int, width: int) -> np.ndarray:
    """(U, 2) int32 work-items: first body and lanes (``width`` for a group, 1 for one body).

    A planned group whose packed tables differ after all (``table_key`` is a
    hash) becomes ``width`` one-body units; with ``width`` 0, every body is one.
    """
    out = []
    for first in range(0, n_grouped, width or 1):
        if _same_tables(batch, first, width):
            out.append(np.array([[first, width]], np.int32))
        else:
            out.append(one_per_body(first, first + width))
    out.append(one_per_body(n_grouped, batch.n_bodies))
    return np.concatenate(out)


def _lane_fastest(a: np.ndarray, starts: np.ndarray, length: np.ndarray, width: int) -> np.ndarray:
    """Each block ``a[s : s + width*L]`` ((width, L) body-major) rewritten (L, width)."""
    a = a.copy()
    for s, L in zip(starts.tolist(), length.tolist()):
        if L:
            blk = a[s:s + width * L]
            a[s:s + width * L] = blk.reshape(width, L).T.ravel()
    return a


def interleave(batch: Batch, unit_table: np.ndarray, width: int) -> Batch:
    """A copy of ``batch`` with every lane group's per-body arrays lane-fastest (kernels/swim.cl's header)."""
    first = unit_table[unit_table[:, 1] > 1, 0]
    if not len(first):
        return batch
    m = batch.meta[first].astype(np.int64)
    n, k, Do = m[:, M["n_cells"]], m[:, M["n_cpg"]], m[:, M["n_out"]]
    fields = dict(
        state=(4 * m[:, M["cell_off"]], 4 * n), cpg_state=(2 * m[:, M["cpg_off"]], 2 * k),
        rest=(m[:, M["out_off"]], Do * n), cpg_degree=(m[:, M["cpg_off"]], k))
    if batch.real_matrix:
        fields.update(mat_cos=(m[:, M["mat_off"]], k * k), mat_sin=(m[:, M["mat_off"]], k * k))
    else:
        fields.update(mat_count=(m[:, M["mat_off"]], k * k))
    return replace(batch, **{name: _lane_fastest(getattr(batch, name), s, L, width)
                             for name, (s, L) in fields.items()})
