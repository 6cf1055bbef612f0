"""One generation of the search: ask, assess (offspring and re-evaluated parents), guard, draws, tell;
or a MAP-Elites generation (``search.algorithm = "map-elites"``, ``map_elites_generation``).

The one place that joins ``search.es``, ``search.assess``, ``search.guard``
and ``search.draws``; ``run.py`` calls it in its loop and writes what it
returns to the run file.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from animat_cl.config import Config
from animat_cl.search import es
from animat_cl.search import map_elites as me
from animat_cl.search.assess import assess
from animat_cl.search.draws import more_draws
from animat_cl.search.guard import guard
from animat_cl.search.guard import is_on as guard_is_on
from animat_cl.search.plan import distinct, novel_share


def next_generation(state: es.ESState, config: Config, evaluator, workers: int = 1
                    ) -> tuple[es.ESState, es.Population, dict]:
    """One generation: ask, assess (offspring and, with ``es.reevaluate``, the parents), guard, more
    draws for the candidates (``es.draws``), tell, the step-size floor steered (``es.novel_target``),
    and maybe a restart (``es.restart_after``).

    Returns ``(state after selection, evaluated offspring, stats)``; stats has
    the seconds develop, build, swim and total, ``novel`` (share of offspring
    whose body plan differs from their parent's; NaN in generation 0),
    ``plans`` (distinct plans among the offspring) and ``swims`` (fitness
    draws made, the swim budget spent).  Offspring and re-evaluated parents are
    swum in one launch; ``workers`` processes develop them (same results).
    """
    if config.search.algorithm == "map-elites":
        return map_elites_generation(state, config, evaluator, workers)
    t0 = time.perf_counter()
    offspring = es.ask(state, config)
    again = es.reevaluation(state, config)
    genomes, seeds = offspring.genomes, offspring.seed
    if again is not None:
        genomes, seeds = genomes + again.genomes, np.concatenate([seeds, again.seed])
    guarded = guard_is_on(config)
    a = assess(genomes, seeds, config, evaluator, workers=workers, keep_bodies=guarded)
    if guarded:
        a, _ = guard(a, len(offspring), config, evaluator)
    a = more_draws(a, genomes, len(offspring), config, evaluator, state.rng, workers)
    parents = state.parents
    novel = math.nan
    if parents is not None and parents.plan is not None:
        novel = novel_share(a.plan[: len(offspring)], parents.plan[offspring.parent])
    state = es.tell(state, offspring, a, config, parents=again)
    state = dataclasses.replace(state, sigma_floor=es.steer_floor(state, novel, config))
    state = es.restart(state, config)
    stats = {"develop": a.seconds_develop, "build": a.seconds_build, "swim": a.seconds_swim,
             "total": time.perf_counter() - t0, "novel": novel, "plans": distinct(a.plan[: len(offspring)]),
             "swims": a.swims, "restarts": state.restarts}
    return state, offspring.with_results(a), stats


def map_elites_generation(state: me.MEState, config: Config, evaluator, workers: int = 1
                          ) -> tuple[me.MEState, es.Population, dict]:
    """One MAP-Elites generation (``search.map_elites``): ask, assess every offspring with
    ``search.objective_draws`` seeds and the re-drawn elites with one each (one launch), screen (fold
    check, convergence guard), tell.  Returns as ``next_generation``, stats also with the archive's
    qd_score, coverage, elites, best_objective and the offspring inserted."""
    t0 = time.perf_counter()
    asked = me.ask(state, config)
    genomes, seeds = me.eval_plan(asked, state, config)
    a = assess(genomes, seeds, config, evaluator, workers=workers, keep_bodies=True)
    t_guard = time.perf_counter()
    admitted, measures = me.screen(state, asked, a, config, evaluator)
    t_guard = time.perf_counter() - t_guard
    k, lam = config.search.objective_draws, len(asked.offspring)
    plans = np.asarray(a.plan)[np.arange(lam) * k]
    novel = math.nan
    if state.elites is not None and len(state.elites):
        novel = novel_share(plans, state.elites.plan[asked.offspring.parent])
    new, offspring, told = me.tell(state, asked, a, config, admitted, measures)
    stats = {"develop": a.seconds_develop, "build": a.seconds_build, "swim": a.seconds_swim + t_guard,
             "total": time.perf_counter() - t0, "novel": novel, "plans": distinct(plans), "swims": a.swims,
             "restarts": 0, **me.archive_stats(new.elites, config), "inserted": told["inserted"]}
    return new, offspring, stats
