"""The evolution strategy as ask/tell on an explicit state (docs/model.md, "Evolution strategy").

(mu, lambda) with elitists: the next parents are the ``es.elitists`` best of
parents and offspring together, then the best offspring up to mu.  Each
offspring copies a uniformly drawn parent, self-adapts its step size
log-normally, mutates every real value, then may get a duplicated, moved or
deleted unit.  Every individual carries a 64-bit eval seed.  With
``es.reevaluate`` (the default) every parent is swum again each generation
with a fresh eval seed (``reevaluation``), and that draw is what selection
ranks; without it, elitists keep their first draw forever (old runs).  NaN
fitness ranks worst.

The loop is ``ask`` (and ``reevaluation``), ``search.assess``, then
``tell(state, offspring, assessment, config)``: the fitness goes into
``tell`` as an argument, and the statistics of a generation are not kept
here (``run.generation_row``).

All randomness comes from the run's own numpy PCG64 generator, whose state
is part of ``ESState`` (and of every checkpoint).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from animat_cl.config import Config
from animat_cl.organism.genome import Genome, delete, duplicate, mutate, transpose


RESULTS = ("fitness", "distance", "case", "n_cells")  # what an evaluation gives each individual
# per-individual arrays besides the genomes, in Population's field order
ARRAYS = ("sigma", "seed", "fitness", "distance", "case", "n_cells", "plan", "draws", "parent", "seed_distance")


@dataclass
class Population:
    """Individuals as parallel lists/arrays: genomes (n,), sigma (n,) float64, seed (n,) uint64 eval
    seeds, parent (n,) int64 (the index of each offspring's parent in the parents ``ask`` drew from,
    -1 for none), and once evaluated (``with_results``) fitness, distance (float64), case (str),
    n_cells (int64), plan (int64 ``search.plan`` codes; None when not known), draws (int64: how
    many swims the fitness is the mean of; None: one) and seed_distance (float64: the distance of the
    one draw made with ``seed``, which ``animat-cl replay`` reproduces; None: ``distance`` is that draw)."""

    genomes: list
    sigma: np.ndarray
    seed: np.ndarray
    fitness: np.ndarray = field(default=None)
    distance: np.ndarray = field(default=None)
    case: np.ndarray = field(default=None)
    n_cells: np.ndarray = field(default=None)
    plan: np.ndarray = field(default=None)
    draws: np.ndarray = field(default=None)
    parent: np.ndarray = field(default=None)
    seed_distance: np.ndarray = field(default=None)

    def __len__(self) -> int:
        return len(self.genomes)

    def take(self, idx) -> "Population":
        idx = np.asarray(idx, np.int64)
        return Population([self.genomes[i] for i in idx],
                          **{k: None if getattr(self, k) is None else getattr(self, k)[idx] for k in ARRAYS})

    def evaluated(self, fitness, distance, case, n_cells, plan=None, draws=None, seed_distance=None) -> "Population":
        """A copy carrying the results of an evaluation (arrays of length ``len(self)``)."""
        arrays = [np.asarray(a) for a in (fitness, distance, case, n_cells)]
        arrays += [None if a is None else np.asarray(a, np.int64) for a in (plan, draws)]
        sd = None if seed_distance is None else np.asarray(seed_distance, np.float64)
        if any(a is not None and len(a) != len(self) for a in arrays + [sd]):
            raise ValueError(f"evaluated: {len(self)} individuals but results of lengths "
                             f"{[len(a) for a in arrays if a is not None]}")
        return Population(self.genomes, self.sigma, self.seed, *arrays, parent=self.parent, seed_distance=sd)

    def with_results(self, assessment, start: int = 0) -> "Population":
        """A copy carrying rows ``start:start + len(self)`` of an assessment's results.

        ``assessment``: anything with (n,) arrays ``RESULTS`` (fitness,
        distance, case, n_cells), and optionally ``plan`` and ``draws``, such
        as a ``search.cases.Assessment``.
        """
        rows = slice(start, start + len(self))
        extra = [getattr(assessment, k, None) for k in ("plan", "draws", "seed_distance")]
        return self.evaluated(*(np.asarray(getattr(assessment, k))[rows] for k in RESULTS),
                              *(None if a is None else np.asarray(a)[rows] for a in extra))

    @staticmethod
    def concat(a: "Population", b: "Population") -> "Population":
        def cat(k):
            x, y = getattr(a, k), getattr(b, k)
            if x is None and y is None:
                return None
            if k == "draws":  # unknown: one draw each
                x, y = (np.ones(len(p), np.int64) if v is None else v for p, v in ((a, x), (b, y)))
            elif k == "seed_distance":  # unknown: the distance is the seed's one draw
                x, y = (p.distance if v is None else v for p, v in ((a, x), (b, y)))
            elif x is None or y is None:
                return None
            return np.concatenate([x, y])

        return Population(a.genomes + b.genomes, **{k: cat(k) for k in ARRAYS})


@dataclass
class ESState:
    """generation: generations completed (0 = nothing evaluated yet);
    parents: the current parents, best first (None before generation 0,
    and after a restart); rng: the run's generator; sigma_floor: the
    step-size floor steered by ``es.novel_target`` (``steer_floor``; None:
    ``es.sigma_min``).  With ``es.restart_after`` (``restart``): champion,
    the best parent of the populations before the last restart (one
    individual, None before the first); mark, the best parent's fitness at
    its last gain of ``es.restart_gain`` (None: none yet in this
    population), made at generation ``mark_generation``; restarts, how many
    so far."""

    generation: int
    parents: Population | None
    rng: np.random.Generator
    sigma_floor: float | None = None
    champion: Population | None = None
    mark: float | None = None
    mark_generation: int = 0
    restarts: int = 0


def new_state(seed: int) -> ESState:
    return ESState(0, None, np.random.Generator(np.random.PCG64(seed)))


def seeds(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n,) uint64 eval seeds, the next draws of ``rng``."""
    return rng.integers(0, 2**64, size=n, dtype=np.uint64)


def ask(state: ESState, config: Config) -> Population:
    """The next lambda offspring (generation 0: random genomes)."""
    es, rng = config.es, state.rng
    if state.parents is None:
        genomes = [Genome.random(rng, config) for _ in range(es.lam)]
        return Population(genomes, np.full(es.lam, es.sigma_init), seeds(rng, es.lam))
    floor = es.sigma_min if state.sigma_floor is None else max(es.sigma_min, state.sigma_floor)
    genomes, sigmas, parent = breed(state.parents.genomes, state.parents.sigma, es.lam, rng, config, floor)
    return Population(genomes, sigmas, seeds(rng, es.lam), parent=parent)


def breed(genomes: list, sigma: np.ndarray, n: int, rng: np.random.Generator, config: Config, floor: float
          ) -> tuple[list, np.ndarray, np.ndarray]:
    """``n`` children of uniformly drawn parents (``genomes`` (p,), step sizes ``sigma`` (p,)): the
    self-adaptive mutation at a step of at least ``floor``, then maybe a duplicated, moved or deleted
    unit.  Returns (children (n,), their step sizes (n,) float64, their parents' indices (n,) int64).
    The draws per child, in order: the parent, the step and value noise, the three structural coins."""
    es = config.es
    children, sigmas, parent = [], np.empty(n), np.empty(n, np.int64)
    for i in range(n):
        p = parent[i] = int(rng.integers(len(genomes)))
        child, sigmas[i] = mutate(genomes[p], sigma[p], rng, floor)
        if rng.random() < es.p_dup:
            child = duplicate(child, rng)
        if rng.random() < es.p_trans:
            child = transpose(child, rng)
        if rng.random() < es.p_del:
            child = delete(child, rng, config.genome.min_units)
        children.append(child)
    return children, sigmas, parent


def ask_at_step(state: ESState, config: Config, sigma, seed: int, n: int) -> Population:
    """``n`` offspring of ``state``'s parents as ``ask`` makes them, every parent at step ``sigma``
    (float; "own": each its own), from a fresh generator seeded ``seed``; ``state`` is left alone.

    ``mutate`` draws the same numbers whatever the step, so under every ``sigma`` with the same
    ``seed`` offspring i has the same parent, standard normals, structural mutations and eval seed:
    the same mutation at another scale (the paired probe of docs/reproduction.md, "Would larger
    steps help?").  Only lambda is set to ``n``; the rest is ``config``.
    """
    parents = state.parents
    if parents is None:
        raise ValueError("ask_at_step: no parents yet (generation 0 not done)")
    if sigma != "own":
        parents = Population(parents.genomes, np.full(len(parents), float(sigma)), parents.seed,
                             parents.fitness, parents.distance, parents.case, parents.n_cells)
    probe = ESState(state.generation, parents, np.random.Generator(np.random.PCG64(seed)))
    mu = min(config.es.mu, n)  # ask reads only lam; mu and elitists only have to stay valid
    return ask(probe, config.replace(es={"lam": n, "mu": mu, "elitists": min(config.es.elitists, mu)}))


def reevaluation(state: ESState, config: Config) -> Population | None:
    """The parents with fresh eval seeds, to be evaluated with the offspring (None: nothing to re-evaluate).

    Called after ``ask``: the seeds are the next draws of the run's generator.
    """
    if not config.es.reevaluate or state.parents is None:
        return None
    p = state.parents
    return Population(p.genomes, p.sigma, seeds(state.rng, len(p)))


def rank(fitness: np.ndarray) -> np.ndarray:
    """Indices best first (lowest fitness); NaN ranks worst; ties keep order."""
    key = np.where(np.isnan(fitness), np.inf, fitness)
    return np.argsort(key, kind="stable")


def tell(state: ESState, offspring: Population, assessment, config: Config,
         parents: Population | None = None) -> ESState:
    """Select the next parents from the offspring (and the old parents' elite) by their assessment.

    ``assessment``: the evaluation of ``offspring`` followed, when ``parents``
    is given, by that of ``parents`` (this generation's ``reevaluation``), as
    one ``search.assess`` call returns it: (n,) arrays ``RESULTS``.  The
    re-evaluated parents' draws replace the old parents' stored ones in the
    selection.  The new parents carry their results (the checkpoint stores them).
    """
    es = config.es
    n_par = 0 if parents is None else len(parents)
    n = len(np.asarray(assessment.fitness))
    if n != len(offspring) + n_par:
        raise ValueError(f"tell: an assessment of {n} individuals for {len(offspring)} offspring"
                         + (f" and {n_par} re-evaluated parents" if parents is not None else ""))
    if parents is not None and n_par != len(state.parents or ()):
        raise ValueError("tell: the re-evaluated parents must be state.parents")
    offspring = offspring.with_results(assessment)
    if parents is not None:
        parents = parents.with_results(assessment, len(offspring))
        if es.parent_mean:
            parents = running_mean(state.parents, parents)
    if state.parents is None:
        chosen = np.asarray(_select(rank(offspring.fitness), offspring.plan, es.mu, es.plan_quota), np.int64)
        nxt = offspring.take(chosen[rank(offspring.fitness[chosen])])  # best first
    else:
        pool = Population.concat(state.parents if parents is None else parents, offspring)
        n_par = len(state.parents)
        elite = _select(rank(pool.fitness), pool.plan, es.elitists, es.plan_quota)
        taken = set(int(i) for i in elite)
        rest = [int(i) + n_par for i in rank(offspring.fitness) if int(i) + n_par not in taken]
        chosen = elite + _select(np.asarray(rest, np.int64), pool.plan, es.mu - len(elite), es.plan_quota,
                                 held=pool.plan[elite] if pool.plan is not None and es.plan_quota else None)
        chosen = np.asarray(chosen, np.int64)
        nxt = pool.take(chosen[rank(pool.fitness[chosen])])  # best first
    return dataclasses.replace(state, generation=state.generation + 1, parents=nxt)


def _select(order: np.ndarray, plans: np.ndarray | None, k: int, quota: int, held=None) -> list[int]:
    """The first ``k`` of ``order``, at most ``quota`` of one plan (also counting the plans ``held``)
    while others are left; then, if fewer than ``k`` remain, the best of the rest. ``quota`` 0: no limit."""
    order = [int(i) for i in order]
    if not quota or plans is None:
        return order[:k]
    count: dict = {}
    for p in ([] if held is None else held):
        count[int(p)] = count.get(int(p), 0) + 1
    out, skipped = [], []
    for i in order:
        if len(out) == k:
            break
        p = int(plans[i])
        if count.get(p, 0) < quota:
            count[p] = count.get(p, 0) + 1
            out.append(i)
        else:
            skipped.append(i)
    return out + skipped[: k - len(out)]


def running_mean(old: Population, new: Population) -> Population:
    """``new`` (the parents' draws of this generation) with fitness and distance the mean over all draws.

    ``old``: the same parents as they were (their ``draws`` so far, None: one each). Fitness is the
    mean of every draw's fitness; distance the mean of the finite distances (a draw that did not swim
    leaves it; the weights count every draw, so it is approximate when some did not swim).
    """
    n_old = np.ones(len(old), np.int64) if old.draws is None else old.draws
    n_new = np.ones(len(new), np.int64) if new.draws is None else new.draws
    w = n_old + n_new
    fit = (old.fitness * n_old + new.fitness * n_new) / w
    d_old, d_new = old.distance, new.distance
    dist = np.where(np.isnan(d_old), d_new, np.where(np.isnan(d_new), d_old, (d_old * n_old + d_new * n_new) / w))
    return Population(new.genomes, new.sigma, new.seed, fit, dist, new.case, new.n_cells, new.plan, w, new.parent,
                      new.distance if new.seed_distance is None else new.seed_distance)


def steer_floor(state: ESState, novel: float, config: Config) -> float | None:
    """The step-size floor for the next ``ask`` after a generation whose offspring had a share ``novel``
    of new body plans: floor * exp(novel_gain (novel_target - novel)) within [sigma_min, sigma_init];
    None (the floor is ``es.sigma_min``) when ``es.novel_target`` is 0 or ``novel`` is NaN (generation 0)."""
    es = config.es
    if not es.novel_target:
        return None
    floor = es.sigma_min if state.sigma_floor is None else state.sigma_floor
    if np.isnan(novel):
        return state.sigma_floor
    floor *= float(np.exp(es.novel_gain * (es.novel_target - novel)))
    return float(min(max(floor, es.sigma_min), es.sigma_init))


def _better(a: float, b: float) -> bool:
    """Fitness ``a`` ranks before ``b`` (lower; NaN ranks worst)."""
    return not np.isnan(a) and (np.isnan(b) or a < b)


def best_of(state: ESState) -> Population:
    """The run's best individual after a generation (one row): the best parent, or the champion of the
    populations before a restart when its fitness ranks before the best parent's."""
    if state.parents is None:  # just restarted
        return state.champion
    best = state.parents.take([0])
    if state.champion is not None and _better(float(state.champion.fitness[0]), float(best.fitness[0])):
        return state.champion
    return best


def restart(state: ESState, config: Config) -> ESState:
    """After ``tell``: the state itself, or, when the best parent's fitness has not gained
    ``es.restart_gain`` (relative) in ``es.restart_after`` generations, a restarted one.

    A gain is a fitness below ``mark - restart_gain |mark|`` (fitness is minimised: -distance for
    a swimmer); the generation that makes one sets the new mark.  A restart keeps the run's best
    so far as the champion (``best_of``), outside selection, drops the parents (the next ``ask``
    draws random genomes, as in generation 0, from the run's generator) and resets the step-size
    floor.  The restart of IPOP/BIPOP-CMA-ES (Auger & Hansen 2005) without the larger population:
    a population converged on one body plan does not leave it (docs/search.md).
    """
    es = config.es
    if not es.restart_after or state.parents is None:
        return state
    best = float(state.parents.fitness[0])
    if state.mark is None or _better(best, state.mark - es.restart_gain * abs(state.mark)):
        return dataclasses.replace(state, mark=best, mark_generation=state.generation)
    if state.generation - state.mark_generation < es.restart_after:
        return state
    return dataclasses.replace(state, parents=None, champion=best_of(state), mark=None,
                               mark_generation=state.generation, sigma_floor=None, restarts=state.restarts + 1)
