"""A body's midline: where its cells lie along it and across it, for bodies that bend.

Measures cut along a body's first principal axis (``analysis.shape``'s
length / width, ``tailfin``'s slices) treat a body that bends as short and
wide, and cut its ends obliquely.  The restarted paper runs' bests are such
bodies: strips two cells thick bent by a quarter turn or more
(docs/reproduction.md).  Here the midline is the least-squares polynomial
y = f(x) (``MIDLINE_DEGREE``: a parabola) of the cells in the frame of
their principal axes, and each cell is placed by its nearest point on it.
Lengths are in the positions' units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .analysis import cell_spacing, cells_across, principal_axes

MIDLINE_DEGREE = 2     # the midline: a parabola in the principal-axis frame; 0 = the straight axis
MIDLINE_POINTS = 257   # vertices of the polyline the cells are projected on (exactly, onto its segments)


def midline_coordinates(q: np.ndarray, degree: int = MIDLINE_DEGREE) -> tuple[np.ndarray, np.ndarray]:
    """(along, across) (n,) of points ``q`` (n, 2) given in their principal-axis frame.

    The midline y = f(x) is the least-squares polynomial of ``degree`` over
    x in [min x, max x]; along is the arc length of each point's nearest
    point on it from x = min x (plus min x, so a straight midline gives back
    x), across its signed distance from it (positive to the left going
    along).  ``degree`` 0, or too few distinct x: the straight axis, (x, y).
    """
    x, y = q[:, 0], q[:, 1]
    if degree == 0 or len(np.unique(x)) <= degree:
        return x, y
    coef = np.polyfit(x, y, degree)
    xs = np.linspace(x.min(), x.max(), MIDLINE_POINTS)
    a = np.column_stack([xs, np.polyval(coef, xs)])                      # (M, 2) polyline vertices
    seg = np.diff(a, axis=0)                                             # (M-1, 2)
    length = np.hypot(seg[:, 0], seg[:, 1])
    rel = q[:, None, :] - a[None, :-1, :]                                # (n, M-1, 2)
    t = np.clip((rel * seg).sum(axis=2) / np.maximum(length ** 2, 1e-300), 0.0, 1.0)
    foot = rel - t[..., None] * seg                                      # point minus its foot on each segment
    k = np.argmin((foot ** 2).sum(axis=2), axis=1)                       # the nearest segment
    i = np.arange(len(q))
    start = np.concatenate([[0.0], np.cumsum(length)])[k]
    along = x.min() + start + t[i, k] * length[k]
    across = (seg[k, 0] * foot[i, k, 1] - seg[k, 1] * foot[i, k, 0]) / np.maximum(length[k], 1e-300)
    return along, across


@dataclass(frozen=True)
class BentShape:
    """A body measured along its midline (``bent_shape``).

    length         extent of the cells' arc-length coordinates along the midline
    width          extent of their distances across it
    cells_across   median number of cells in slices across the midline, each one spacing thick
                   (the median nearest-neighbour distance), as ``analysis.Shape.cells_across``
    """

    length: float
    width: float
    cells_across: float

    @property
    def aspect(self) -> float:
        return self.length / self.width if self.width > 0 else float("inf")


def bent_shape(positions: np.ndarray, degree: int = MIDLINE_DEGREE) -> BentShape:
    """``BentShape`` of cell positions (n, 2), n >= 2; a straight body's is its ``analysis.shape``'s."""
    p = np.asarray(positions, np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise ValueError(f"bent_shape: expected (n, 2) positions with n >= 2, got shape {p.shape}")
    q = (p - p.mean(axis=0)) @ principal_axes(p).T
    along, across = midline_coordinates(q, degree)
    spacing = cell_spacing(p)
    return BentShape(float(np.ptp(along)), float(np.ptp(across)), cells_across(along, spacing))
