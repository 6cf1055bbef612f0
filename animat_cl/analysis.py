"""Numbers about bodies and runs, no drawing (figures: plots.py).

``shape`` measures what the issues about degenerate bodies ask of a body:
its length and width along its principal axes, how many cells wide it is,
and how long its longest springs are relative to l_n.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .body import Body

LONG_SPRING = 2.5  # a spring longer than this times l_n counts as long (issue "Physical bodies")


@dataclass(frozen=True)
class Shape:
    """Geometry of one body, body units (the median spring is l_n).

    length, width     extent along the first and second principal axis of the cell positions
    cells_across      median number of cells in slices across the first axis, each as thick as
                      the median nearest-neighbour distance: 1 for a one-cell-wide chain,
                      2 or more for a 2D body
    longest_spring    longest spring at t = 0; longest_over_median: that over the median spring
    long_springs      springs longer than ``LONG_SPRING`` * l_n
    """

    length: float
    width: float
    cells_across: float
    longest_spring: float
    longest_over_median: float
    long_springs: int

    @property
    def aspect(self) -> float:
        return self.length / self.width if self.width > 0 else float("inf")


def principal_axes(positions: np.ndarray) -> np.ndarray:
    """(2, 2) unit rows: the first and second principal axis of (n, 2) positions."""
    p = positions - positions.mean(axis=0)
    _, vecs = np.linalg.eigh(p.T @ p)
    return vecs[:, ::-1].T  # eigh sorts ascending


def shape(body: Body, rest_normal: float = 2.0) -> Shape:
    """The ``Shape`` of ``body``; ``rest_normal`` is l_n (``config.body.rest_normal``)."""
    p = body.positions - body.positions.mean(axis=0)
    proj = p @ principal_axes(body.positions).T                      # (n, 2) along, across
    extent = proj.max(axis=0) - proj.min(axis=0)
    spacing = float(np.median(cKDTree(p).query(p, k=2)[0][:, 1])) if len(p) > 1 else 1.0
    slab = np.floor((proj[:, 0] - proj[:, 0].min()) / max(spacing, 1e-12)).astype(np.int64)
    counts = np.bincount(slab)
    lengths = body.spring_lengths()
    longest = float(lengths.max()) if len(lengths) else 0.0
    return Shape(float(extent[0]), float(extent[1]), float(np.median(counts[counts > 0])), longest,
                 longest / float(np.median(lengths)) if len(lengths) else 0.0,
                 int(np.count_nonzero(lengths > LONG_SPRING * rest_normal)))
