"""An evolution run: the generation loop joining the search and the run file.

``evolve`` starts a run file and ``resume`` continues one; both call
``run_generations``, so a resumed run takes exactly the path an
uninterrupted one would (the checkpoint holds the ES state and the run RNG).
The CLI and the sweep call these functions.

Both hold the run file's lock (``filesafe.run_lock``) for the whole run and
check everything they can before the first file is created or replaced:
the seed, the output path, the existing file (``writer``).
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np

from animat_cl._version import __version__
from animat_cl.config import Config
from animat_cl.errors import RunFileError
from animat_cl.search import es
from animat_cl.search import map_elites as me
from animat_cl.search.cases import SWIM_CASES
from animat_cl.search.generation import next_generation
from animat_cl.search.robust import ROBUST_SEEDS, robust
from animat_cl.store import filesafe, runfile
from animat_cl.store.layout import GEN_QD, GEN_SCALARS, GEN_SEARCH
from animat_cl.swim.evaluator import Evaluator


def generation_row(offspring: es.Population, state: es.ESState, stats: dict) -> dict:
    """The statistics of one generation, named and typed as ``store.layout.GEN_SCALARS`` and ``GEN_SEARCH``.

    ``offspring``: the evaluated offspring; ``state``: the state after
    selection (``es.best_of``: its best parent, or the champion before a restart); ``stats``: next_generation's
    (the seconds develop, build, swim and total; novel, plans and swims where
    known).  Pure: the run file writes the row as it is, and the CLI prints it.
    """
    qd = isinstance(state, me.MEState)
    best = me.best_row(state.elites, offspring) if qd else es.best_of(state)
    fit = offspring.fitness
    values = {
        "best_fitness": best.fitness[0], "median_fitness": np.nanmedian(np.where(np.isnan(fit), np.inf, fit)),
        "best_distance": stats["best_objective"] if qd else best.distance[0], "swimmers": int(np.isin(offspring.case, SWIM_CASES).sum()),
        "sigma_min": offspring.sigma.min(), "sigma_median": np.median(offspring.sigma),
        "sigma_max": offspring.sigma.max(), **{f"seconds_{k}": stats[k] for k in ("develop", "build", "swim", "total")},
    }
    row = {name: np.asarray(values[name], dtype=dt).item() for name, dt, _ in GEN_SCALARS}
    row.update({name: np.asarray(stats[name], dtype=dt).item() for name, dt, _ in GEN_SEARCH + GEN_QD
                if name in stats})
    return row


def run_generations(path, config: Config, evaluator, until: int, on_generation=None, workers: int = 1) -> int:
    """Evaluate generations until ``until`` are done, or the ``es.swim_budget`` is spent; returns the number done.

    ``on_generation(generation, row)`` is called after each generation is
    safely on disk (``row``: its ``generation_row``, as written).
    """
    state = runfile.load_state(path)
    swims = runfile.read_info(path).swims_done if state.generation else 0
    ran = False
    while not runfile.finished(config, state.generation, swims, until):
        state, offspring, stats = next_generation(state, config, evaluator, workers)
        row = generation_row(offspring, state, stats)
        runfile.append_generation(path, offspring, state, row,
                                  target=None if until == config.es.generations else until)
        swims = None if swims is None or "swims" not in row else swims + row["swims"]
        ran = True
        if on_generation is not None:
            on_generation(state.generation - 1, row)
    info = runfile.read_info(path) if state.generation else None
    if info is not None and (ran or info.robust is None or info.robust["generation"] != state.generation - 1):
        # the run's last generation: store the final best's many-seed figure, the number to quote
        last = state.generation - 1
        genome, _, _, _ = runfile.read_best(path, last)
        runfile.write_robust(path, robust(genome, info.config, info.seed, last, ROBUST_SEEDS, evaluator))
    return state.generation


@contextlib.contextmanager
def writer(path, new: bool, force: bool = False, seed=None, wait: bool = False):
    """Check that ``path`` may be written and hold its lock; yields the real path.

    ``new``: for ``evolve`` (``seed`` checked; an existing file is refused
    unless ``force``); else for ``resume`` (the file must exist).  Every
    refusal is one ``UserError`` line, raised before any work.  Re-entrant
    within a thread: the CLI and the sweep take it before building the
    evaluator, ``evolve``/``resume`` take it again.
    """
    def check():
        real = filesafe.target(path)
        if new and real.exists() and not force:
            raise RunFileError(f"{path} exists; choose another --out or pass --force to overwrite it")
        if not new and not real.exists():
            raise RunFileError(f"run file {path} does not exist")

    if new:
        runfile.check_seed(seed)
    check()
    with filesafe.run_lock(path, wait=wait) as real:
        check()  # again under the lock: the file may have changed while this waited for it
        yield real


def evolve(path, config: Config, seed: int, device=None, force: bool = False, on_generation=None,
           evaluator=None, workers: int = 1) -> int:
    """A new run of ``config.es.generations`` generations into ``path`` (``workers``: development processes).

    With ``force``, an existing file is replaced only once the new run's
    generation 0 is on disk (it is made under a temporary name until then),
    so a failure before that keeps the old run.
    """
    with writer(path, new=True, force=force, seed=seed) as real:
        evaluator = evaluator or Evaluator(config, device=device)
        if not real.exists():
            runfile.create(path, config, seed, evaluator.device_name, __version__)
            return run_generations(path, config, evaluator, config.es.generations, on_generation, workers)
        staging = filesafe.tmp_name(real, ".new")
        try:
            runfile.create(staging, config, seed, evaluator.device_name, __version__)
            state, offspring, stats = next_generation(runfile.load_state(staging), config, evaluator, workers)
            row = generation_row(offspring, state, stats)
            runfile.append_generation(staging, offspring, state, row)
            filesafe.replace(staging, path)
        finally:
            staging.unlink(missing_ok=True)
        if on_generation is not None:
            on_generation(0, row)
        return run_generations(path, config, evaluator, config.es.generations, on_generation, workers)


def resume(path, generations: int | None = None, device=None, on_generation=None, evaluator=None,
           workers: int = 1) -> int:
    """Continue the run in ``path`` up to ``generations`` in total (default: its target, ``RunInfo.target``);
    a new target is recorded in the file with the first generation it adds, so ``info`` counts against it."""
    path = Path(path)
    with writer(path, new=False):
        info = runfile.read_info(path)
        runfile.load_state(path)  # the checkpoint's structure too, before the evaluator is built
        until = info.target if generations is None else generations
        evaluator = evaluator or Evaluator(info.config, device=device)
        return run_generations(path, info.config, evaluator, until, on_generation, workers)
