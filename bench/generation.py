"""One whole generation (ask, assess, tell) on a real evolved population.

The population is the checkpoint of a run file (default: the committed
reference run), its parents mutated by the ES as a run would.  Reported:
seconds per phase (ask, develop, build, swim, tell, total), body-steps per
second of the swim, and the swim's cost split into springs, drag and CPG
coupling (kernels/swim.cl built with one term switched off, -DBENCH_NO_*;
the term's cost is the difference).  The same swim figures are given for
bench/swim.py's synthetic population, side by side.

    python bench/generation.py [RUN.h5] [--legacy] [--precision float32] [--repeat 2] [--workers N] [--no-split]

``--legacy`` runs with the run file's own config (for the reference run:
the model before the issue "Physical bodies"), so an older commit, which
knows only that model, can be timed on the same work:

    git worktree add /tmp/old <commit>
    PYTHONPATH=/tmp/old python bench/generation.py --legacy   # from this checkout

The script only uses functions an older animat_cl also has.  With
``swim.lanes`` on (the default), the swim figures add the same bodies swum
one body per work-item (``swim_one_body_s``, ``lanes_over_one_body``;
docs/performance.md, "Lane groups").  ``--precision``
swims in that precision instead of the config's (with ``--legacy``: the run
file's model in single precision).  Prints one JSON line per population.
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import platform
import subprocess
import time
from pathlib import Path

import numpy as np

import animat_cl
from animat_cl import Config, Evaluator, assess, develop

try:  # the layered package
    from animat_cl.search import cases as fitness, es
    from animat_cl.search.cases import build_body
    from animat_cl.store import runfile
    from animat_cl.swim.synthetic import population
except ImportError:  # older commits: one flat package
    from animat_cl import es, fitness, runfile
    from animat_cl.synthetic import population

    try:
        from animat_cl.fitness import build_body
    except ImportError:  # older still: it lived in morphology
        from animat_cl.morphology import build_body

# bodies swum: their case is a swimmable one or "diverged" (named here for commits before SWUM_CASES)
SWUM_CASES = getattr(fitness, "SWUM_CASES", ("swim", "swim_cpg_unconnected", "diverged"))

REFERENCE = Path(__file__).resolve().parent.parent / "tests" / "data" / "legacy-run-seed1.h5"
SPLIT = {"springs": "-DBENCH_NO_SPRINGS", "drag": "-DBENCH_NO_DRAG", "coupling": "-DBENCH_NO_COUPLING"}


def commit() -> str:
    here = Path(animat_cl.__file__).resolve().parent
    try:
        return subprocess.run(["git", "-C", str(here), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def assess_kwargs(workers):
    """``workers`` for assess when this animat_cl has it (older ones develop on one core)."""
    if workers is None or "workers" not in inspect.signature(assess).parameters:
        return {}
    return {"workers": workers}


def one_generation(path, config, evaluator, workers) -> dict:
    """Time ask / assess / tell from the checkpoint, the way the run loop does it."""
    state = runfile.load_state(path)
    t0 = time.perf_counter()
    offspring = es.ask(state, config)
    again = es.reevaluation(state, config) if hasattr(es, "reevaluation") else None
    t1 = time.perf_counter()
    genomes, seeds = offspring.genomes, offspring.seed
    if again is not None:
        genomes, seeds = genomes + again.genomes, np.concatenate([seeds, again.seed])
    a = assess(genomes, seeds, config, evaluator, **assess_kwargs(workers))
    t2 = time.perf_counter()
    lam = len(offspring)
    if "assessment" in inspect.signature(es.tell).parameters:  # the fitness goes into tell
        es.tell(state, offspring, a, config, parents=again)
    elif hasattr(offspring, "evaluated"):
        off = offspring.evaluated(a.fitness[:lam], a.distance[:lam], a.case[:lam], a.n_cells[:lam])
        par = None if again is None else again.evaluated(a.fitness[lam:], a.distance[lam:], a.case[lam:],
                                                         a.n_cells[lam:])
        es.tell(state, off, config, parents=par)
    else:
        offspring.fitness, offspring.distance, offspring.case, offspring.n_cells = (
            a.fitness, a.distance, a.case, a.n_cells)
        es.tell(state, offspring, config)
    t3 = time.perf_counter()
    return {"ask": t1 - t0, "develop": a.seconds_develop, "build": a.seconds_build, "swim": a.seconds_swim,
            "tell": t3 - t2, "total": t3 - t0, "individuals": len(genomes),
            "swum": int(np.isin(a.case, SWUM_CASES).sum()),
            "genomes": genomes, "seeds": seeds}


def bodies_of(genomes, seeds, config, limit: int | None = None):
    """The swimmable bodies of ``genomes`` in order, the first ``limit`` of them when given."""
    out = []
    for g, s in zip(genomes, seeds):
        body, case = build_body(develop(g, config), config, s)
        if body is not None:
            out.append(body)
            if limit and len(out) >= limit:
                break
    return out


def swim_figures(bodies, config, device, split: bool, repeat: int) -> dict:
    ev = Evaluator(config, device=device)
    ev.evaluate(bodies[:1])
    t = min(ev.evaluate(bodies).seconds for _ in range(repeat))
    steps = config.swim.n_steps
    out = {"bodies": len(bodies), "cells": sum(b.n_cells for b in bodies),
           "springs": sum(b.n_springs for b in bodies), "cpgs": sum(b.n_cpg for b in bodies),
           "cpg_links": sum(len(b.cpg_links) for b in bodies), "swim_s": round(t, 3),
           "body_steps_per_s": float(f"{len(bodies) * steps / t:.4g}"),
           "cell_steps_per_s": float(f"{sum(b.n_cells for b in bodies) * steps / t:.4g}")}
    if getattr(config.swim, "lanes", 0):  # the lane layout against one body per work-item, side by side
        ev_1 = Evaluator(config.replace(swim={"lanes": 0}), device=device)
        ev_1.evaluate(bodies[:1])
        t_one = min(ev_1.evaluate(bodies).seconds for _ in range(repeat))
        out.update(lanes=getattr(ev, "lanes", config.swim.lanes), swim_one_body_s=round(t_one, 3), lanes_over_one_body=round(t / t_one, 3))
    if split and "extra_options" in inspect.signature(Evaluator).parameters:
        for term, flag in SPLIT.items():
            ev_t = Evaluator(config, device=device, extra_options=[flag])
            ev_t.evaluate(bodies[:1])
            t_without = min(ev_t.evaluate(bodies).seconds for _ in range(repeat))
            out[f"swim_{term}_s"] = round(t - t_without, 3)
            out[f"swim_{term}_share"] = round((t - t_without) / t, 3)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", nargs="?", default=str(REFERENCE))
    ap.add_argument("--legacy", action="store_true", help="the run file's own config, not today's defaults")
    ap.add_argument("--repeat", type=int, default=2, help="generations timed; the fastest is reported")
    ap.add_argument("--workers", type=int, default=os.cpu_count(),
                    help="development processes, as `animat-cl evolve` uses (default: one per core; "
                         "an animat_cl without the pool develops on one core)")
    ap.add_argument("--device", default=None)
    ap.add_argument("--precision", choices=("float64", "float32"), default=None,
                    help="swim precision (default: the config's)")
    ap.add_argument("--no-split", action="store_true", help="skip the springs/drag/coupling split")
    ap.add_argument("--synthetic", type=int, default=300, help="synthetic bodies (0: skip)")
    args = ap.parse_args()

    stored, _ = runfile.read_config(args.run)
    base = stored if args.legacy else Config()
    config = base.replace(es={"mu": stored.es.mu, "lam": stored.es.lam, "elitists": stored.es.elitists})
    if args.precision:
        config = config.replace(swim={"precision": args.precision})
    evaluator = Evaluator(config, device=args.device)
    runs = [one_generation(args.run, config, evaluator, args.workers) for _ in range(args.repeat)]
    best = min(runs, key=lambda r: r["total"])
    bodies = bodies_of(best["genomes"], best["seeds"], config)
    machine = {"host": platform.node(), "cores": os.cpu_count(), "python": platform.python_version(),
               "device": evaluator.device_name}
    phases = {k: round(best[k], 3) for k in ("ask", "develop", "build", "swim", "tell", "total")}
    out = {"bench": "generation", "population": "evolved", "run": str(args.run), "commit": commit(),
           "legacy": args.legacy, "precision": config.swim.precision, "individuals": best["individuals"], "swum": best["swum"],
           "seconds": phases, "totals_all_repeats": [round(r["total"], 3) for r in runs],
           "develop_build_over_swim": round((best["develop"] + best["build"]) / best["swim"], 3),
           **swim_figures(bodies, config, args.device, not args.no_split, args.repeat), "machine": machine}
    print(json.dumps(out), flush=True)
    if args.synthetic:
        syn = population(0, args.synthetic)
        print(json.dumps({"bench": "generation", "population": "synthetic (bench/swim.py)", "commit": commit(),
                          **swim_figures(syn, config, args.device, not args.no_split, args.repeat),
                          "machine": machine}), flush=True)


if __name__ == "__main__":
    main()
