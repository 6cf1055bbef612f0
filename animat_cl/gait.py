"""How a body swims, read from its recorded frames: how far it turned, how long its path was,
and which gaits the swims of one body under many eval seeds settle into.

Used by ``bench/seed_spread.py`` (docs/reproduction.md, "Where the eval
seed's spread comes from").  Frames are ``replay.valid_frames`` output:
positions (T, n, 2) and the centre of mass (T, 2), body units.
"""

from __future__ import annotations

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
