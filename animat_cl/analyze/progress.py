"""How a run's best got on: its 30-seed mean distance every N generations, and the search's own figures.

The stored best distance of a generation is one draw of its eval seed, often
a lucky one; the number to follow is the best's mean over many fresh eval
seeds (``search.robust.robust_seeds``, as ``animat-cl replay --seeds N``).
``robust_progress`` swims the stored bests of every N-th generation (and the
last) under N seeds, all in one launch (``robust_generations``: of any
generations, such as morphology.png's).  ``search_history`` reads the
search's per-generation figures from the run file: step sizes, the share of
offspring with a new body plan, the number of plans, the draws made.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from animat_cl.organism.development import develop
from animat_cl.search.robust import ROBUST_SEEDS, Robust, robust_seeds, seed_bodies, swim_groups
from animat_cl.store import runfile
from animat_cl.swim.evaluator import Evaluator


@dataclass
class Progress:
    """The bests of sampled generations (G,) under ``n_seeds`` eval seeds: ``robust`` one
    ``search.robust.Robust`` each (mean, sd, ...); ``generations`` (G,) int; ``swims`` (G,) int64 the
    fitness draws made up to and including each (-1: not counted in this run file); ``extra``
    ``{generation: Robust}`` of more generations swum with them (``robust_progress``'s ``also``)."""

    generations: np.ndarray
    robust: list
    swims: np.ndarray
    n_seeds: int
    extra: dict = field(default_factory=dict)

    def at(self, generation: int):
        """The ``Robust`` of ``generation``'s best, sampled or in ``extra`` (None: not swum)."""
        hit = np.flatnonzero(self.generations == generation)
        return self.robust[int(hit[0])] if len(hit) else self.extra.get(int(generation))

    @property
    def mean(self) -> np.ndarray:
        return np.array([r.mean for r in self.robust])

    @property
    def sd(self) -> np.ndarray:
        return np.array([r.sd for r in self.robust])

    def rows(self) -> list[dict]:
        """One dict per sampled generation: generation, swims, mean, sd (the JSON lines of bench/progress.py)."""
        return [{"generation": int(g), "swims": int(s), "mean": r.mean, "sd": r.sd, "seeds": self.n_seeds}
                for g, s, r in zip(self.generations, self.swims, self.robust)]


def sampled_generations(done: int, every: int) -> np.ndarray:
    """0, every, 2 every, ... below ``done``, and the last generation ``done - 1``."""
    if every < 1:
        raise ValueError(f"every must be a positive number of generations, got {every}")
    return np.unique(np.r_[np.arange(0, done, every), done - 1]).astype(np.int64) if done else np.zeros(0, np.int64)


def robust_generations(path, generations, n_seeds: int = ROBUST_SEEDS, evaluator=None, device=None) -> dict:
    """``{generation: Robust}``: the stored bests of ``generations`` of run file ``path`` swum under
    ``robust_seeds(run seed, generation, n_seeds)`` (as ``animat-cl replay --seeds N``), all in one launch."""
    info = runfile.read_info(path)
    config, run_seed = info.config, info.seed
    gens = sorted({int(g) for g in generations})
    groups, seeds_of, cases = [], [], []
    for g in gens:
        seeds = robust_seeds(run_seed, g, n_seeds)
        bodies, case = seed_bodies(develop(runfile.read_best(path, g)[0], config), config, seeds)
        groups.append(bodies)
        seeds_of.append(seeds)
        cases.append(case)
    if not gens:
        return {}
    evaluator = evaluator or Evaluator(config, device=device)
    dist = swim_groups(groups, evaluator)
    return {g: Robust(s, d, c, g) for g, s, d, c in zip(gens, seeds_of, dist, cases)}


def robust_progress(path, every: int, n_seeds: int = ROBUST_SEEDS, evaluator=None, device=None,
                    also=()) -> Progress:
    """``Progress`` of run file ``path`` every ``every`` generations; every swim in one launch.

    ``also``: more generations swum in the same launch (morphology.png's), in ``Progress.extra``."""
    info = runfile.read_info(path)
    gens = sampled_generations(info.generations_done, every)
    swum = robust_generations(path, [*gens.tolist(), *also], n_seeds, evaluator, device)
    swims = np.cumsum(info.history["swims"])[gens] if "swims" in info.history else np.full(len(gens), -1)
    robust = [swum[int(g)] for g in gens]
    extra = {g: r for g, r in swum.items() if g not in set(gens.tolist())}
    return Progress(gens, robust, np.asarray(swims, np.int64), n_seeds, extra)


def search_history(info) -> dict:
    """The search figures of a run's ``runfile.RunInfo``, (G,) arrays: sigma_median, sigma_min, sigma_max,
    novel and plans (NaN where the file has none: made before they were stored), swims (cumulative; NaN
    likewise), restarts (cumulative, ``es.restart_after``; 0 where not stored)."""
    h, n = info.history, info.generations_done
    nan = np.full(n, np.nan)
    out = {k: np.asarray(h.get(k, nan), np.float64) for k in ("sigma_median", "sigma_min", "sigma_max", "novel", "plans")}
    out["swims"] = np.cumsum(h["swims"]).astype(np.float64) if "swims" in h else nan
    out["restarts"] = np.asarray(h["restarts"], np.float64) if "restarts" in h else np.zeros(n)
    return out


def restart_generations(restarts) -> np.ndarray:
    """(R,) int64: the generations after which the ES restarted, from the cumulative (G,) ``restarts``
    of a run file (``es.restart_after``)."""
    return np.flatnonzero(np.diff(np.r_[0, np.asarray(restarts)]) > 0)


def paper_swims(config, generations: int) -> np.ndarray:
    """(G,) cumulative fitness draws of the paper's ES: lam in generation 0, then lam + mu a generation with
    es.reevaluate (300 + 299 x 345 = 103,455 by generation 299), the guard's dt / 2 swims not counted (they
    do not count against es.swim_budget either)."""
    es = config.es
    per = es.lam + (es.mu if es.reevaluate else 0)
    return es.lam + per * np.arange(generations, dtype=np.int64)


def budget_generations(info, budgets) -> list:
    """The last generation of run ``info`` (``runfile.RunInfo``) whose cumulative fitness draws stay within
    each budget of ``budgets``, or None where the run has not spent it yet (a run stops at the first
    generation that reaches its ``es.swim_budget``, so the generation before it is the one within).  A run file made before the
    draws were stored counts them as the paper's ES makes them (``paper_swims``)."""
    n = info.generations_done
    swims = np.cumsum(info.history["swims"]) if "swims" in info.history else paper_swims(info.config, n)
    spent = int(swims[-1]) if n else 0
    out = []
    for b in budgets:
        if b < 0:
            raise ValueError(f"a swim budget must not be negative, got {b}")
        within = np.flatnonzero(swims <= b)
        out.append(int(within[-1]) if len(within) and spent >= b else None)
    return out

