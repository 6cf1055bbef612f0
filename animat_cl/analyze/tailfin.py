"""Does a body end in a tail-fin-like triangle (paper, Fig. 9)?  Definition: docs/analysis.md.

The paper's best of run 2 grows "a triangle [...] which has the appearance
and seems to fulfill the function of a tail fin" at its rear end.  Here that
is measured on the cell positions at t = 0: the body is cut into slices
across its midline, each as thick as the median nearest-neighbour distance
(as ``shape.shape`` does), and the width at a slice is the extent across
the midline of the cells within one spacing of it, plus that spacing (one
cell is one spacing wide).  The midline is the least-squares parabola of the
cells in the frame of their principal axes (``MIDLINE_DEGREE``), each cell
placed by its nearest point on it (arc length along, signed distance
across; ``shape.midline_coordinates``): a body that bends is then cut square to its bend,
where slices across a straight axis would cut its ends obliquely and read
the bend as a flare.  ``degree=0`` is the straight first principal axis.  At each end the *flare* is

    max slice width in the end's last ``FIN_END`` of the length
    / min slice width in the stretch ``WAIST`` of the length before it

so a body that narrows to a waist and widens again towards an end has a
flare well above 1 there, a plain rod, a lens or a tapering end about 1 or
below.  A wedge flares at its broad end (the whole body is the triangle).  A
tail-fin-like triangle is a flare of at least ``FIN_RATIO`` at the *rear*
end, the end away from the direction the body swims (``heading``);
``fin_ends`` counts the sampled bests of a run with such a flare at either
end.  Lengths are in the positions' units; the figures are ratios.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from animat_cl.analyze.replay import Individual
from animat_cl.organism.shape import MIDLINE_DEGREE, cell_spacing, midline_coordinates, principal_axes
from animat_cl.swim.body import Body
from animat_cl.swim.evaluator import Evaluator
from animat_cl.swim.frames import record_every, valid_frames

FIN_END = 0.2          # the terminal fraction of the length that holds a fin
WAIST = (0.2, 0.5)     # the fractions of the length (from the same end) where the waist is looked for
FIN_RATIO = 1.5        # a flare at least this large is a fin
MIN_SLICES = 6         # bodies shorter than this many slices have no measurable fin (NaN flares)


@dataclass(frozen=True)
class Flares:
    """Flare at each end of the first principal axis (NaN: too short to measure).

    plus, minus   flare at the end where the axis coordinate is largest, smallest
    axis          (2,) the first principal axis (unit; its + direction is the "plus" end)
    """

    plus: float
    minus: float
    axis: np.ndarray


def _slice_widths(along: np.ndarray, across: np.ndarray, spacing: float) -> np.ndarray:
    """(S,) width at slice centres along.min() + s * spacing, s = 0 .. S-1, from the minimum up (NaN: gap).

    The width at a centre is the extent across of the cells within one spacing of it (a window two
    spacings thick) plus one spacing.  A thinner window catches one row of an irregular lattice in
    one slice and none in the next, and the profile then zig-zags between neighbouring slices.
    """
    lo = along.min()
    centres = lo + spacing * np.arange(int(np.floor((along.max() - lo) / spacing + 0.5)) + 1)
    inside = np.abs(along[None, :] - centres[:, None]) <= spacing * (1 + 1e-9)   # (S, n)
    hi = np.where(inside, across[None, :], -np.inf).max(axis=1)
    low = np.where(inside, across[None, :], np.inf).min(axis=1)
    w = hi - low + spacing
    w[~np.isfinite(w)] = np.nan  # no cell within one spacing: a gap along a chain
    return w


def _flare(widths: np.ndarray) -> float:
    """Flare at the end of ``widths`` with index 0 (see the module docstring)."""
    s = len(widths)
    fin = widths[: max(1, int(round(FIN_END * s)))]
    waist = widths[int(round(WAIST[0] * s)): max(int(round(WAIST[0] * s)) + 1, int(round(WAIST[1] * s)))]
    if np.all(np.isnan(fin)) or np.all(np.isnan(waist)):
        return float("nan")
    return float(np.nanmax(fin) / np.nanmin(waist))


def flares(positions: np.ndarray, degree: int = MIDLINE_DEGREE) -> Flares:
    """``Flares`` of cell positions (n, 2), n >= 2, sliced across the midline of ``degree``."""
    p = np.asarray(positions, np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise ValueError(f"flares: expected (n, 2) positions with n >= 2, got shape {p.shape}")
    axes = principal_axes(p)
    q = (p - p.mean(axis=0)) @ axes.T
    spacing = cell_spacing(p)
    if not spacing > 0:
        raise ValueError("flares: cells at one point (zero nearest-neighbour spacing)")
    w = _slice_widths(*midline_coordinates(q, degree), spacing)
    if len(w) < MIN_SLICES:
        return Flares(float("nan"), float("nan"), axes[0])
    return Flares(_flare(w[::-1]), _flare(w), axes[0])


def rear_flare(positions: np.ndarray, heading: np.ndarray) -> float:
    """Flare at the rear end of a body swimming along ``heading`` (2,) (any length; NaN if zero)."""
    f = flares(positions)
    h = float(np.dot(f.axis, np.asarray(heading, np.float64)))
    if h == 0 or not np.isfinite(h):
        return float("nan")
    return f.minus if h > 0 else f.plus


def has_tail_fin(positions: np.ndarray, heading: np.ndarray) -> bool:
    """A tail-fin-like triangle: ``rear_flare`` at least ``FIN_RATIO``."""
    return bool(rear_flare(positions, heading) >= FIN_RATIO)


def rear_flare_of_swim(positions: np.ndarray, frames: np.ndarray) -> float:
    """Flare at the end that trails while the body swims, from recorded frames (T, n, 2), T >= 2.

    The body's ends are its two extreme cells along the first principal axis at t = 0
    (``positions`` (n, 2)); at each frame the direction from the minus to the plus cell is the body's
    current axis, so a body that turns keeps its ends.  The leading end is the one the centre of mass
    moves towards, summed over the frames; the flare of the other end is returned (NaN: no motion).
    """
    p = np.asarray(positions, np.float64)
    fr = np.asarray(frames, np.float64)
    if fr.ndim != 3 or fr.shape[1:] != p.shape or len(fr) < 2:
        raise ValueError(f"rear_flare_of_swim: expected frames (T >= 2, {len(p)}, 2), got shape {fr.shape}")
    f = flares(p)
    along = (p - p.mean(axis=0)) @ f.axis
    ax = fr[:, int(np.argmax(along))] - fr[:, int(np.argmin(along))]
    ax /= np.maximum(np.linalg.norm(ax, axis=1, keepdims=True), 1e-300)
    lead = float(np.sum(np.diff(fr.mean(axis=1), axis=0) * ax[:-1]))
    if lead == 0 or not np.isfinite(lead):
        return float("nan")
    return f.minus if lead > 0 else f.plus


def rear_flare_of_body(body: Body, config, evaluator=None) -> float:
    """``rear_flare_of_swim`` of ``body``'s swim (re-simulated with the eval seed it was built with, at most
    ``swim.frames.MAX_RECORDS`` + 1 frames); NaN when it diverges before a second frame."""
    frames = valid_frames((evaluator or Evaluator(config)).simulate(body, record_every(config.swim.n_steps)))
    return rear_flare_of_swim(body.positions, frames.positions) if len(frames.t) >= 2 else float("nan")


def rear_flare_of(ind: Individual, config, evaluator=None) -> float:
    """``rear_flare_of_body`` of a stored best (built with its stored eval seed); NaN when it does not swim."""
    return rear_flare_of_body(ind.body, config, evaluator) if ind.swims else float("nan")


def fin_ends(generations: list, bodies: list) -> dict:
    """How often a run's sampled bests end in a fin-like flare, at either end (no swim: which end
    trails is not asked).

    ``bodies[i]``: the best of ``generations[i]`` (anything with ``positions`` (n, 2) float and
    ``n_cells``, such as a ``Body``), or None where it built no body.  Bodies too short to measure
    (``flares`` NaN at both ends, or fewer than two cells) count as not flared.  Returns
    ``fin_end_share`` (the share of all sampled bodies with a flare of at least ``FIN_RATIO`` at an
    end, 3 decimals), ``largest_end_flare`` (the largest end flare of any, 2 decimals; None: none
    measurable) and ``largest_end_flare_generation`` (its generation; None likewise).
    """
    if not len(generations) or len(generations) != len(bodies):
        raise ValueError(f"fin_ends: {len(generations)} generations for {len(bodies)} bodies (need >= 1, equal)")
    ends = []
    for g, body in zip(generations, bodies):
        f = flares(body.positions) if body is not None and body.n_cells >= 2 else None
        m = max((x for x in (f.plus, f.minus) if np.isfinite(x)), default=np.nan) if f else np.nan
        ends.append((m, g))
    finned = [m >= FIN_RATIO for m, _ in ends if np.isfinite(m)]
    largest = max(((m, g) for m, g in ends if np.isfinite(m)), default=(np.nan, None))
    return {"fin_end_share": round(sum(finned) / len(ends), 3),
            "largest_end_flare": None if np.isnan(largest[0]) else round(float(largest[0]), 2),
            "largest_end_flare_generation": largest[1]}
