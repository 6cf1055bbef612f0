"""Two versions of kernels/ side by side: swim time and bit-identity on one evolved generation.

A kernel change that must not change results (runs under way, replays) is
tried by copying kernels/ to a folder, editing the copy, and running

    python bench/kernel_ab.py kernels /tmp/kernels-b [RUN.h5] [--legacy] [--repeat 3] [--bodies N]

The two layouts of one kernel (swim.lanes, docs/performance.md, "Lane
groups") are compared with the same folder twice and ``--lanes A B``:

    python bench/kernel_ab.py kernels kernels RUN.h5 --lanes 0 8
    python bench/kernel_ab.py kernels kernels --random 300 --lanes 0 8   # a generation-0 population

Both versions are built into their own ``Evaluator`` in this one process
and swim the same bodies (the next generation's offspring of the run
file's checkpoint, as bench/generation.py makes them; default: the
reference run), alternated ``--repeat`` times, so the machine's drift hits
both alike (``--random N``: the swimmable bodies of N random genomes
instead, generation 0 of a run).  Reported: the fastest swim of each, ``b_over_a``, and whether
every distance is bit for bit the same (``identical``; otherwise the
largest difference).  On a noisy machine, run it again with A and B swapped:
a version run second was 3-6 % slower in this project's measurements.
Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from pathlib import Path

import numpy as np

from animat_cl import Config, Evaluator
from animat_cl.organism.genome import Genome
from animat_cl.search import es
from animat_cl.search.assess import kernel_fold_every
from animat_cl.store import runfile
from generation import bodies_of  # bench/generation.py, beside this script

REFERENCE = Path(__file__).resolve().parent.parent / "tests" / "data" / "legacy-run-seed1.h5"


def built(config, kernels: Path, device, lanes=None) -> Evaluator:
    """An Evaluator whose program is built from ``kernels``/swim.cl (and its includes), at lane width ``lanes``."""
    if not (kernels / "swim.cl").is_file():
        raise SystemExit(f"{kernels}: no swim.cl")
    if lanes is not None:
        config = config.replace(swim={"lanes": lanes})
    return Evaluator(config, device=device, kernels=kernels)


def random_bodies(n: int, config, seed: int = 0):
    """The swimmable bodies of ``n`` random genomes: a generation 0."""
    rng = np.random.default_rng(seed)
    genomes = [Genome.random(rng, config) for _ in range(n)]
    return bodies_of(genomes, rng.integers(0, 2**63, size=n), config)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path, help="kernel folder A (e.g. kernels)")
    ap.add_argument("b", type=Path, help="kernel folder B")
    ap.add_argument("run", nargs="?", default=str(REFERENCE))
    ap.add_argument("--legacy", action="store_true", help="the run file's own config, not today's defaults")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--bodies", type=int, default=None, help="swim only the first N swimmable offspring")
    ap.add_argument("--device", default=None)
    ap.add_argument("--lanes", type=int, nargs=2, metavar=("A", "B"), default=None,
                    help="swim.lanes of A and of B (default: the config's for both)")
    ap.add_argument("--random", type=int, default=0, metavar="N",
                    help="swim the swimmable bodies of N random genomes instead of a run's offspring")
    args = ap.parse_args()
    stored, _ = runfile.read_config(args.run)
    config = stored if args.legacy else Config()
    if args.random:
        bodies = random_bodies(args.random, config)[:args.bodies]
    else:
        off = es.ask(runfile.load_state(args.run), config)
        bodies = bodies_of(off.genomes, off.seed, config, limit=args.bodies)
    lanes = args.lanes or (None, None)
    evs = [built(config, d.resolve(), args.device, w) for d, w in zip((args.a, args.b), lanes)]
    for ev in evs:
        ev.evaluate(bodies[:1])
    times, dist = ([], []), [None, None]
    for _ in range(max(1, args.repeat)):
        for i, ev in enumerate(evs):
            r = ev.evaluate(bodies, fold_every=kernel_fold_every(config, ev))  # as a generation swims
            times[i].append(r.seconds)
            dist[i] = r.distance
    same = bool(np.array_equal(dist[0], dist[1], equal_nan=True))
    diff = np.abs(dist[0] - dist[1])
    print(json.dumps({
        "bench": "kernel_ab", "a": str(args.a), "b": str(args.b), "lanes": [ev.lanes for ev in evs],
        "population": f"{args.random} random genomes" if args.random else str(args.run), "legacy": args.legacy,
        "bodies": len(bodies), "cells": sum(b.n_cells for b in bodies), "cpgs": sum(b.n_cpg for b in bodies),
        "a_s": [round(t, 3) for t in times[0]], "b_s": [round(t, 3) for t in times[1]],
        "b_over_a": round(min(times[1]) / min(times[0]), 3), "identical": same,
        "max_abs_difference": None if same else float(np.nanmax(diff)) if np.any(np.isfinite(diff)) else "nan",
        "machine": {"host": platform.node(), "cores": os.cpu_count(), "python": platform.python_version(),
                    "device": evs[0].device_name}}), flush=True)


if __name__ == "__main__":
    main()
