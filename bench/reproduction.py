"""The paper's table, ours beside it: one row per run file (docs/reproduction.md).

Per run: generations done, the stored best distance of the last generation,
its 30-seed mean ± sd (the run's stored robust figure when it has one for
that generation, else ``replay.robust``), the first generation whose stored
best is elongated (length / width > 3 along its midline and at least two
cells across it, ``midline.bent_shape``, so that a strip that bends counts
by its length along the bend; of the bests of every ``--every``-th
generation and the last), the share of those bests that are elongated and
the generation since which all of them are (``elongated_since``; None when
the last is not), the same along the principal axes (the ``_straight``
keys, ``analysis.shape``), that last best's cells and CPGs, its
rear flare and whether that makes a tail-fin-like triangle (``tailfin``:
the end that trails in its recorded swim), the share of the sampled bests
with such a flare at either end (``fin_end_share``), and the seconds per generation
(the mean over the run, and the median of its last ``RECENT``).

    python bench/reproduction.py results/paper/paper/seed*.h5 [--seeds 30] [--every 1] [--markdown]

Prints one JSON line per run (and the markdown table with ``--markdown``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform

import numpy as np

from animat_cl import Evaluator, runfile
from animat_cl.analysis import shape
from animat_cl.midline import bent_shape
from animat_cl.replay import last_robust, load_individual
from animat_cl.tailfin import FIN_RATIO, flares, rear_flare_of

# the paper's final best distances of its runs 1-4 (1000 generations), beside our seeds 1-4
PAPER = {1: 53.9, 2: 82.3, 3: 53.5, 4: 62.2}
RECENT = 50  # generations of the recent pace
ELONGATED = 3.0                   # length / width above this, and two or more cells across


def elongated(aspect: float, cells_across: float) -> bool:
    return aspect > ELONGATED and cells_across >= 2


def sampled_bests(path, config, done: int, every: int) -> tuple[list, list]:
    """Generations 0, every, 2 every, ... and the last, and their stored bests (``replay.Individual``)."""
    gens = sorted(set(range(0, done, every)) | {done - 1})
    return gens, [load_individual(path, config, g) for g in gens]


def elongation(gens: list, bodies: list, config) -> dict:
    """Of the sampled bests: the first elongated one (generation, aspect), the share of them elongated,
    and the generation from which every one is (None: the last is not).

    Measured along each body's midline (``midline.bent_shape``); the ``_straight`` keys the same along
    its principal axes (``analysis.shape``), which count a bent strip as short and wide."""
    out = {}
    for key, measure in (("", lambda b: bent_shape(b.positions)),
                         ("_straight", lambda b: shape(b, config.body.rest_normal))):
        flags, first = [], (None, None)
        for g, body in zip(gens, bodies):
            m = measure(body) if body is not None else None
            flags.append(m is not None and elongated(m.aspect, m.cells_across))
            if flags[-1] and first[0] is None:
                first = (g, round(m.aspect, 2))
        since = None
        for g, ok in zip(reversed(gens), reversed(flags)):
            if not ok:
                break
            since = g
        out.update({f"first_elongated_generation{key}": first[0], f"first_elongated_aspect{key}": first[1],
                    f"elongated_share{key}": round(sum(flags) / len(flags), 3), f"elongated_since{key}": since})
    return out


def fin_ends(gens: list, bodies: list) -> dict:
    """Of the sampled bests: the share with a tail-fin-like flare (``FIN_RATIO``) at either end of
    their midline (no swim: the end that trails is not asked), and the largest such flare and its
    generation.  Bodies too short to measure count as not flared."""
    ends = []
    for g, body in zip(gens, bodies):
        f = flares(body.positions) if body is not None and body.n_cells >= 2 else None
        m = max((x for x in (f.plus, f.minus) if np.isfinite(x)), default=np.nan) if f else np.nan
        ends.append((m, g))
    finned = [m >= FIN_RATIO for m, _ in ends if np.isfinite(m)]
    largest = max(((m, g) for m, g in ends if np.isfinite(m)), default=(np.nan, None))
    return {"fin_end_share": round(sum(finned) / len(ends), 3),
            "largest_end_flare": None if np.isnan(largest[0]) else round(float(largest[0]), 2),
            "largest_end_flare_generation": largest[1]}


def row(path, n_seeds: int, every: int) -> dict:
    info = runfile.read_info(path)
    config, done = info.config, info.generations_done
    last = done - 1
    evaluator = Evaluator(config)
    mean, sd, seeds = last_robust(path, n_seeds, evaluator)
    gens, inds = sampled_bests(path, config, done, every)  # developed once for every measure
    bodies, ind = [i.body for i in inds], inds[-1]          # the last generation is always sampled
    el = {**elongation(gens, bodies, config), **fin_ends(gens, bodies)}
    s = shape(ind.body, config.body.rest_normal) if ind.body is not None else None
    bent = bent_shape(ind.body.positions) if ind.body is not None else None
    flare = rear_flare_of(ind, config, evaluator)
    return {"bench": "reproduction", "run": str(path), "seed": info.seed, "generations_done": done,
            "stored_best_distance": float(info.history["best_distance"][last]),
            "robust_mean": mean, "robust_sd": sd, "robust_seeds": seeds,
            **el,
            "cells": ind.body.n_cells if ind.body is not None else None,
            "cpgs": ind.body.n_cpg if ind.body is not None else None,
            "last_aspect": round(bent.aspect, 2) if bent else None,
            "last_cells_across": bent.cells_across if bent else None,
            "last_aspect_straight": round(s.aspect, 2) if s else None,
            "last_cells_across_straight": s.cells_across if s else None,
            "rear_flare": None if np.isnan(flare) else round(flare, 2), "tail_fin": bool(flare >= FIN_RATIO),
            "seconds_per_generation": float(np.mean(info.history["seconds_total"])),
            # a generation paused or shared with other work counts in the mean; the median of
            # the last RECENT is the undisturbed pace of the run's current bodies
            "seconds_per_generation_recent_median": float(np.median(info.history["seconds_total"][-RECENT:])),
            "machine": {"host": platform.node(), "cores": os.cpu_count(), "python": platform.python_version()}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--every", type=int, default=1, help="check every k-th generation for elongation")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    rows = [row(p, args.seeds, args.every) for p in args.runs]
    for r in rows:
        print(json.dumps(r), flush=True)
    if args.markdown:
        print("\n| run | paper: final best (gen 999) | ours: generations done | stored best | 30 seeds: mean ± sd "
              "| first elongated (gen; share of generations) | cells | CPGs | length / width along the midline "
              "(along the straight axes) | rear flare (tail fin; sampled bests with a fin-like end) "
              f"| s per generation: mean (median of the last {RECENT}) |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            paper = PAPER.get(r["seed"], "—")  # a seed the paper has no run for
            first = r["first_elongated_generation"]
            elongated = "—" if first is None else f"{first} ({100 * r['elongated_share']:.0f} %)"
            print(f"| seed {r['seed']} | {paper} | {r['generations_done']} | {r['stored_best_distance']:.2f} | "
                  f"{r['robust_mean']:.2f} ± {r['robust_sd']:.2f} | {elongated} | "
                  f"{r['cells']} | {r['cpgs']} | {r['last_aspect']} ({r['last_aspect_straight']}) | {r['rear_flare']} "
                  f"({'yes' if r['tail_fin'] else 'no'}; {100 * r['fin_end_share']:.0f} %) | {r['seconds_per_generation']:.1f} "
                  f"({r['seconds_per_generation_recent_median']:.1f}) |")


if __name__ == "__main__":
    main()
