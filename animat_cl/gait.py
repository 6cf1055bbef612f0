"""How a body swims, read from its recorded frames: how far it turned, how long its path was,
and which gaits the swims of one body under many eval seeds settle into.

Used by ``bench/seed_spread.py`` (docs/reproduction.md, "Where the eval
seed's spread comes from").  Frames are ``replay.valid_frames`` output:
positions (T, n, 2) and the centre of mass (T, 2), body units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def body_rotation(positions: np.ndarray) -> np.ndarray:
    """(T,) radians the body turned since the first frame, unwrapped (counter-clockwise > 0).

    The least-squares rotation of the cells about their centre of mass
    (2-D Kabsch): the angle that best maps frame 0's cells, centred, onto
    frame t's.  ``positions``: (T, n, 2).  A rigid body gives its rotation
    exactly; a deforming one the rotation of its best-fitting rigid copy.
    """
    r = positions - positions.mean(axis=1, keepdims=True)
    r0 = r[0]
    cross = (r0[:, 0] * r[..., 1] - r0[:, 1] * r[..., 0]).sum(axis=1)
    dot = (r0 * r).sum(axis=(1, 2))
    return np.unwrap(np.arctan2(cross, dot))


def path_length(com: np.ndarray) -> float:
    """Length of the centre-of-mass path through the frames ``com`` (T, 2), body units
    (at least the displacement; more when the body turns or jiggles between frames)."""
    return float(np.linalg.norm(np.diff(com, axis=0), axis=1).sum())


def gaits(late: np.ndarray, late_turn: np.ndarray, distance: np.ndarray) -> dict:
    """Two gaits of one body: its N swims split at the widest gap of their sorted ``late`` values.

    ``late`` (N,): each swim's displacement over the last quarter of t_sim
    (body units; the gait it settled into), ``late_turn`` (N,) the radians
    it turned then, ``distance`` (N,) its swim distance.  Per group, slow
    first: ``seeds`` (how many), and the means of the three; ``gap``: the
    two ``late`` values either side of the split ([] for fewer than two swims).
    A body with one gait still gets two groups: read the gap against the spread.
    """
    order = np.argsort(late)
    cut = int(np.argmax(np.diff(late[order]))) + 1 if len(late) > 1 else len(late)
    groups = [order[:cut], order[cut:]]
    mean = (lambda x, g: float(x[g].mean()) if len(g) else float("nan"))
    return {"seeds": [len(g) for g in groups], "late_displacement": [mean(late, g) for g in groups],
            "late_turn": [mean(late_turn, g) for g in groups], "distance": [mean(distance, g) for g in groups],
            "gap": [float(late[order[cut - 1]]), float(late[order[cut]])] if 0 < cut < len(late) else []}


@dataclass
class SeedSwims:
    """One body's swims under N eval seeds, (N,) each; NaN where it did not swim (or diverged).

    distance (body units, the fitness function's), path (its centre-of-mass
    path length), turn (radians turned, last frame against the first),
    late and late_turn (displacement and radians turned over the last
    quarter of t_sim), phase_spread (``analysis.phase_spread`` of the CPGs
    over the second half: 0 when they beat in phase).
    """

    distance: np.ndarray
    path: np.ndarray
    turn: np.ndarray
    late: np.ndarray
    late_turn: np.ndarray
    phase_spread: np.ndarray

    def gaits(self) -> dict:
        """``gaits`` of the swims that swam."""
        ok = np.isfinite(self.distance)
        return gaits(self.late[ok], self.late_turn[ok], self.distance[ok])


def seed_swims(embryo, config, seeds, evaluator) -> SeedSwims:
    """Build ``embryo`` with each eval seed and swim it: the distances in one launch (as the run's),
    then each swim recorded (``replay.record_every`` frames) for its path, turning and gait."""
    from .analysis import phase_spread
    from .replay import build_and_swim, phase_shifts, record_every, valid_frames

    n = len(seeds)
    out = {k: np.full(n, np.nan) for k in ("path", "turn", "late", "late_turn", "phase_spread")}
    built, out["distance"] = build_and_swim(embryo, config, seeds, evaluator)
    every = record_every(config.swim.n_steps)
    for i in np.flatnonzero(np.isfinite(out["distance"])):  # swum, not diverged
        fr = valid_frames(evaluator.simulate(built[i][0], every))
        rot = body_rotation(fr.positions)
        q = 3 * (len(fr.com) - 1) // 4  # the last quarter: the gait the swim settled into
        out["path"][i], out["turn"][i] = path_length(fr.com), abs(float(rot[-1]))
        out["late"][i], out["late_turn"][i] = float(np.linalg.norm(fr.com[-1] - fr.com[q])), float(rot[-1] - rot[q])
        out["phase_spread"][i] = phase_spread(phase_shifts(fr.cpg))
    return SeedSwims(**out)


def ring_crosses_itself(positions: np.ndarray, ring: np.ndarray) -> bool:
    """Whether the closed outer ring through ``positions[ring]`` crosses itself (the body folded).

    ``positions`` (n, 2), ``ring`` (b,) cell indices in ring order (a cell may
    appear twice).  Two ring segments cross when each one's end points lie
    strictly on opposite sides of the other; segments that share a cell never
    count (they meet there), nor do touching or collinear ones.
    """
    return bool(ring_crossings(np.asarray(positions)[None], ring)[0])


def ring_crossings(frames: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """(T,) bool: ``ring_crosses_itself`` of each frame of ``frames`` (T, n, 2), all frames at once."""
    ring = np.asarray(ring)
    m = len(ring)
    if m < 4:
        return np.zeros(len(frames), bool)
    nxt = np.roll(ring, -1)
    i, j = np.triu_indices(m, 2)
    cells = np.stack([ring[i], nxt[i], ring[j], nxt[j]], axis=1)
    share = (cells[:, :2, None] == cells[:, None, 2:]).any(axis=(1, 2))
    i, j = i[~share], j[~share]
    a, b, c, d = (frames[:, idx] for idx in (ring[i], nxt[i], ring[j], nxt[j]))  # (T, pairs, 2)

    def side(p, q, r):  # > 0: r left of p->q
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    return np.any((side(c, d, a) * side(c, d, b) < 0) & (side(a, b, c) * side(a, b, d) < 0), axis=1)
