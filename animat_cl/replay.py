"""Re-developing and re-swimming stored individuals, and their robust (many-seed) distance.

An individual's distance is a random variable of its eval seed: the seed
draws its Eq. (9) links and its initial CPG phases, while development and
body geometry do not depend on it.  ``robust`` swims a stored best with N
fresh eval seeds in one launch; the seeds derive from the run seed and the
generation alone, so the same call gives the same numbers, and the robust
figure a run stores at its end (``runfile.write_robust``) is exactly what
``animat-cl replay --seeds N`` prints for that generation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import runfile
from .config import Config
from .development import develop
from .fitness import SWIM_CASES
from .morphology import build_body

ROBUST_SEEDS = 30   # eval seeds of the robust figure stored at the end of a run
_ROBUST_TAG = 0x726F62  # keeps these streams apart from any other use of (run seed, generation)


def robust_seeds(run_seed: int, generation: int, n: int) -> np.ndarray:
    """(n,) uint64 eval seeds, a pure function of (run seed, generation); the first k of n are those of k."""
    ss = np.random.SeedSequence([int(run_seed), int(generation), _ROBUST_TAG])
    return np.random.Generator(np.random.PCG64(ss)).integers(0, 2**64, size=n, dtype=np.uint64)


@dataclass
class Robust:
    """The swim of one genome under many eval seeds.

    seeds (N,) uint64; distances (N,) float64 (NaN: not swimmable under that
    seed, or diverged); mean, sd (sample sd, ddof 1), min, max over the finite
    distances (NaN when none is finite); case of the first seed.
    """

    generation: int
    seeds: np.ndarray
    distances: np.ndarray
    case: str

    @property
    def finite(self) -> np.ndarray:
        return self.distances[np.isfinite(self.distances)]

    @property
    def mean(self) -> float:
        return float(self.finite.mean()) if len(self.finite) else math.nan

    @property
    def sd(self) -> float:
        return float(self.finite.std(ddof=1)) if len(self.finite) > 1 else math.nan

    @property
    def min(self) -> float:
        return float(self.finite.min()) if len(self.finite) else math.nan

    @property
    def max(self) -> float:
        return float(self.finite.max()) if len(self.finite) else math.nan


def swim_seeds(genome, config: Config, seeds, evaluator, generation: int = -1) -> Robust:
    """Develop ``genome`` once, build it with each eval seed and swim all bodies in one launch."""
    seeds = np.asarray(seeds, np.uint64)
    emb = develop(genome, config)
    built = [build_body(emb, config, int(s)) for s in seeds]
    swim = [i for i, (b, case) in enumerate(built) if case in SWIM_CASES]
    dist = np.full(len(seeds), np.nan)
    if swim:
        res = evaluator.evaluate([built[i][0] for i in swim])
        dist[swim] = np.where(res.diverged, np.nan, res.distance)
    return Robust(generation, seeds, dist, built[0][1] if built else "")


def robust(path, generation: int, n: int, evaluator=None, device=None) -> Robust:
    """The stored best of ``generation`` in run file ``path``, swum with ``robust_seeds(...)``."""
    from .evaluator import Evaluator

    config, run_seed = runfile.read_config(path)
    genome, _, _, _ = runfile.read_best(path, generation)
    evaluator = evaluator or Evaluator(config, device=device)
    return swim_seeds(genome, config, robust_seeds(run_seed, generation, n), evaluator, generation)
