"""An evolution run: the generation loop joining ES, fitness and run file.

``evolve`` starts a run file and ``resume`` continues one; both call
``run_generations``, so a resumed run takes exactly the path an
uninterrupted one would (the checkpoint holds the ES state and the run RNG).
The CLI and the sweep call these functions.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from . import __version__, es, replay, runfile
from .config import Config
from .evaluator import Evaluator
from .fitness import assess


def next_generation(state: es.ESState, config: Config, evaluator, workers: int = 1
                    ) -> tuple[es.ESState, es.Population, dict]:
    """One generation: ask, evaluate (offspring and, with ``es.reevaluate``, the parents), tell.

    Returns ``(state after selection, evaluated offspring, seconds)``; seconds
    has the keys develop, build, swim and total.  Offspring and re-evaluated
    parents are swum in one launch; ``workers`` processes develop them (same results).
    """
    t0 = time.perf_counter()
    offspring = es.ask(state, config)
    again = es.reevaluation(state, config)
    genomes, seeds = offspring.genomes, offspring.seed
    if again is not None:
        genomes, seeds = genomes + again.genomes, np.concatenate([seeds, again.seed])
    a = assess(genomes, seeds, config, evaluator, workers=workers)
    results = [np.asarray(x) for x in (a.fitness, a.distance, a.case, a.n_cells)]
    lam = len(offspring)
    offspring = offspring.evaluated(*(x[:lam] for x in results))
    if again is not None:
        again = again.evaluated(*(x[lam:] for x in results))
    state = es.tell(state, offspring, config, parents=again)
    seconds = {"develop": a.seconds_develop, "build": a.seconds_build, "swim": a.seconds_swim,
               "total": time.perf_counter() - t0}
    return state, offspring, seconds


def run_generations(path, config: Config, evaluator, until: int, on_generation=None, workers: int = 1) -> int:
    """Evaluate generations until ``until`` are done; returns the number done.

    ``on_generation(generation, row)`` is called after each generation is
    safely on disk (``row``: the values just written, named as runfile.GEN_SCALARS).
    """
    state = runfile.load_state(path)
    ran = False
    while state.generation < until:
        state, offspring, seconds = next_generation(state, config, evaluator, workers)
        row = runfile.append_generation(path, offspring, state, seconds)
        ran = True
        if on_generation is not None:
            on_generation(state.generation - 1, row)
    info = runfile.read_info(path) if state.generation else None
    if info is not None and (ran or info.robust is None or info.robust["generation"] != state.generation - 1):
        # the run's last generation: store the final best's many-seed figure, the number to quote
        runfile.write_robust(path, replay.robust(path, state.generation - 1, replay.ROBUST_SEEDS, evaluator))
    return state.generation


def evolve(path, config: Config, seed: int, device=None, force: bool = False, on_generation=None,
           evaluator=None, workers: int = 1) -> int:
    """A new run of ``config.es.generations`` generations into ``path`` (``workers``: development processes)."""
    evaluator = evaluator or Evaluator(config, device=device)
    runfile.create(path, config, seed, evaluator.device_name, __version__, force=force)
    return run_generations(path, config, evaluator, config.es.generations, on_generation, workers)


def resume(path, generations: int | None = None, device=None, on_generation=None, evaluator=None,
           workers: int = 1) -> int:
    """Continue the run in ``path`` up to ``generations`` in total (default: its config's)."""
    path = Path(path)
    config, _ = runfile.read_config(path)
    until = config.es.generations if generations is None else generations
    evaluator = evaluator or Evaluator(config, device=device)
    return run_generations(path, config, evaluator, until, on_generation, workers)
