"""The fitness function: genome -> development -> body -> swim (MODEL.md 7).

Where the two wings meet: ``assess`` develops and builds every genome, swims
all swimmable bodies in ONE ``Evaluator.evaluate`` call and scores each with
the case table (minimised; Eq. 17 read as the centre-of-mass distance D):

| case                  | fitness           |
|-----------------------|-------------------|
| too_small (n_c < 10)  | 600 - n_c         |
| too_big (n_c > 500)   | n_c               |
| disconnected, flat    | 100               |
| no_cpg, only_cpg      | 0                 |
| swim                  | -D                |
| swim_cpg_unconnected  | -D / 2            |
| diverged              | 1000              |
| unconverged, folded   | 0 (guard.py)      |

This module is the only home of the case names: ``classify`` decides the
case of a built body, ``build_body`` adds the cell-count window before
building, ``assess`` turns a swim that diverged into "diverged", the
convergence guard (guard.py) marks a candidate whose distance is not
converged in dt "unconverged" and one that folds through itself "folded",
and ``case_fitness`` scores a case.  Everything else uses ``CASES`` and
``SWIM_CASES``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .config import Config
from .development_batch import develop_many
from .genome import Genome
from .morphology import BodyInfo, build

if TYPE_CHECKING:  # only for annotations
    from .body import Body
    from .development import Embryo

# The order is the run file's case code (index into CASES): append only.
CASES = ("too_small", "too_big", "disconnected", "no_cpg", "only_cpg", "swim", "swim_cpg_unconnected", "diverged",
         "unconverged", "flat", "folded")
SWIM_CASES = ("swim", "swim_cpg_unconnected")  # built bodies that are swum
DIVERGED = "diverged"                          # a swim that turned non-finite
UNCONVERGED = "unconverged"                    # a candidate whose distance the guard found not converged in dt
FOLDED = "folded"                              # a candidate whose outer ring crossed itself as it swam
SWUM_CASES = SWIM_CASES + (DIVERGED, UNCONVERGED, FOLDED)  # what a swum body can end as
DEVELOP_CHUNK = 64  # genomes developed before their bodies are built: their TF fields take about 1 MB each


@dataclass
class Assessment:
    """Per genome (n,): fitness float64 (minimised), distance float64 (NaN if
    not swum or diverged), n_cells int64, case (str, one of ``CASES``); and the
    wall time in seconds spent developing, building and swimming; ``bodies``
    (n,) the built bodies (None where none was built), kept for the
    convergence guard (guard.py); ``fold`` (n,) int64, where the swim's
    kernel made the fold check (``guard.kernel_fold_every``): the first
    frame in which the body's outer ring crossed itself, -1 if none or not
    swum; None when it was not made."""

    fitness: np.ndarray
    distance: np.ndarray
    n_cells: np.ndarray
    case: np.ndarray
    seconds_develop: float
    seconds_build: float
    seconds_swim: float
    bodies: list | None = None
    fold: np.ndarray | None = None

    def case_shares(self) -> dict:
        return {c: float(np.mean(self.case == c)) if len(self.case) else 0.0 for c in CASES}


def case_fitness(case: str, n_cells: int, distance: float, config: Config) -> float:
    """The fitness of one individual from its case (the table above)."""
    f = config.fitness
    if case == "too_small":
        return f.too_small_base - n_cells
    if case == "too_big":
        return float(n_cells)
    if case in ("disconnected", "flat"):
        return f.disconnected
    if case in ("no_cpg", "only_cpg"):
        return f.no_motion
    if case == "diverged":
        return f.diverged
    if case == "unconverged":
        return f.unconverged
    if case == "folded":
        return f.folded
    if case == "swim":
        return -distance
    if case == "swim_cpg_unconnected":
        return -distance * f.unconnected_factor
    raise ValueError(f"unknown fitness case {case!r}")


def _count_case(n_cells: int, config: Config) -> str | None:
    """"too_small" or "too_big" when the cell count is outside the window, else None."""
    f = config.fitness
    if n_cells < f.min_cells:
        return "too_small"
    if n_cells > f.max_cells:
        return "too_big"
    return None


def is_flat(info: BodyInfo, config: Config) -> bool:
    """The body's outer ring encloses less than ``body.min_area`` n_cells l_n^2: a flat body.

    Its cells lie on a line a hair apart (every Delaunay triangle a sliver
    that passes ``body.flat_triangle``), so it has no width to be a tissue
    and folds through itself as it swims; evolution found such chains and
    let them win (docs/model.md, "Flat and folding bodies").  Connected 2-D bodies
    enclose 0.27 l_n^2 a cell or more (the lowest 1 % of random ones).
    """
    b = config.body
    return abs(info.ring_area) < b.min_area * info.n_cells * b.rest_normal ** 2


def classify(info: BodyInfo, config: Config) -> str:
    """The fitness case (MODEL.md section 7) of a built body, before the swim.

    ``info`` is ``morphology.build``'s; a body that could not be built has
    ``info.connected`` False, so outside the cell window it is "disconnected".
    """
    count = _count_case(info.n_cells, config)
    if count is not None:
        return count
    if not info.connected:
        return "disconnected"
    if is_flat(info, config):
        return "flat"
    if info.n_cpg == 0:
        return "no_cpg"
    if info.n_cpg == info.n_cells:
        return "only_cpg"
    return "swim" if info.cpg_connected else "swim_cpg_unconnected"


def build_body(embryo: Embryo, config: Config, seed) -> tuple[Body | None, str]:
    """``(body, case)``: the body the fitness function swims, and the case that scores it.

    The body when the case is one of ``SWIM_CASES``, else ``(None, case)``.
    Embryos outside the cell-count window are not built at all: their case
    needs no body, and building a few thousand cells would cost more than
    their whole development.  ``seed`` as for ``morphology.build``.
    """
    count = _count_case(embryo.n_cells, config)
    if count is not None:
        return None, count
    body, info = build(embryo, config, seed)
    case = classify(info, config)
    return (body if case in SWIM_CASES else None), case


def grow(genomes: list[Genome], seeds, config: Config) -> tuple[list, list, list, float, float]:
    """Develop and build each genome: (bodies, cases, n_cells, seconds developing, seconds building).

    ``DEVELOP_CHUNK`` genomes at a time (``development_batch.develop_many``,
    bit for bit ``develop``, in its batches): an embryo carries its TF
    fields (about 1 MB), so only the bodies are kept; memory stays linear in
    the bodies swum.
    """
    bodies, cases, n_cells = [], [], []
    t_dev = t_build = 0.0
    genomes, seeds = list(genomes), list(seeds)
    for a in range(0, len(genomes), DEVELOP_CHUNK):
        t0 = time.perf_counter()
        embryos = develop_many(genomes[a:a + DEVELOP_CHUNK], config)
        t1 = time.perf_counter()
        for emb, seed in zip(embryos, seeds[a:a + DEVELOP_CHUNK]):
            body, case = build_body(emb, config, seed)
            n_cells.append(emb.n_cells)
            bodies.append(body)
            cases.append(case)
        t_build += time.perf_counter() - t1
        t_dev += t1 - t0
    return bodies, cases, n_cells, t_dev, t_build


def assess(genomes: list[Genome], seeds, config: Config, evaluator, workers: int = 1,
           keep_bodies: bool = False) -> Assessment:
    """Fitness of every genome; ``seeds[i]`` is genome i's eval seed (body building).

    ``workers`` > 1 develops and builds the genomes in that many processes
    (``parallel.grow``); the results are bit-identical to ``workers`` = 1.
    The swim is one launch either way.
    """
    genomes = list(genomes)
    seeds = list(seeds)
    if len(seeds) != len(genomes):
        raise ValueError(f"assess: {len(genomes)} genomes but {len(seeds)} seeds")
    n = len(genomes)
    if workers > 1:
        from .parallel import grow as grow_in_pool

        bodies, cases, n_cells, t_dev, t_build = grow_in_pool(genomes, seeds, config, workers)
    else:
        bodies, cases, n_cells, t_dev, t_build = grow(genomes, seeds, config)
    n_cells = np.asarray(n_cells, np.int64).reshape(n)
    t2 = time.perf_counter()
    swim_idx = [i for i, c in enumerate(cases) if c in SWIM_CASES]
    distance = np.full(n, np.nan)
    from .guard import kernel_fold_every  # guard.py imports this module

    fold_every = kernel_fold_every(config, evaluator)
    fold = np.full(n, -1, np.int64) if fold_every else None
    if swim_idx:
        swum = [bodies[i] for i in swim_idx]
        result = evaluator.evaluate(swum, fold_every=fold_every) if fold_every else evaluator.evaluate(swum)
        if fold is not None:
            fold[swim_idx] = result.fold
        for i, d, bad in zip(swim_idx, result.distance, result.diverged):
            if bad:
                cases[i] = "diverged"
            else:
                distance[i] = d
    t3 = time.perf_counter()
    fitness = np.array([case_fitness(c, nc, d, config) for c, nc, d in zip(cases, n_cells, distance)])
    return Assessment(fitness, distance, n_cells, np.array(cases, dtype=object), t_dev, t_build, t3 - t2,
                      bodies if keep_bodies else None, fold)
