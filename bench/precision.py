"""How far float32 swims (and float64 ones) drift from the numpy reference over a whole t_sim.

The tests compare precisions over short swims (tests/swim/test_evolved_bodies.py: 150
steps).  Over the full t_sim some evolved bodies amplify round-off (thin
bodies with tails: a perturbation of the start grows by orders of
magnitude), so a float32 distance can be far from the float64 one.  For the
evolved bodies of tests/data/evolved_bodies.npz and, given run files, the
parents of their checkpoints (built under the default config), this swims
every body for the default t_sim in float64 and float32 and, unless
``--no-reference``, with the numpy reference, and reports per body and in
summary the relative distance differences |d32 - d64| / d64 and
|d64 - d_ref| / d_ref, and how many bodies' float32 distance is more than
``--tolerance`` (2 %, the convergence criterion of docs/model.md) off.
It also times the two precisions' swims of all the bodies, alternated
``--repeat`` times in one process (the fastest of each; ``f32_over_f64``).

    python bench/precision.py [RUN.h5 ...] [--t-sim 500] [--no-reference] [--tolerance 0.02] [--repeat 2]

Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from animat_cl import Body, Config, Evaluator, build_body, develop
from animat_cl.search.cases import SWIM_CASES
from animat_cl.store import runfile
from animat_cl.swim.reference import swim

FIXTURES = Path(__file__).resolve().parents[1] / "tests" / "data" / "evolved_bodies.npz"
FIELDS = ("positions", "springs", "ring", "cpg_cells", "cpg_links", "cpg_phase", "cpg_state0",
          "muscle_cpg", "muscle_neuron", "rest_lengths")


def load_evolved() -> dict:
    """The evolved bodies of the tests (tests/data/make_evolved_bodies.py)."""
    data = np.load(FIXTURES)
    meta = json.loads(str(data["meta"]))
    return {m["name"]: Body.from_arrays(*[data[f"{m['name']}/{f}"] for f in FIELDS]) for m in meta["bodies"]}


def checkpoint_bodies(path, config):
    state = runfile.load_state(path)
    if state.parents is None:
        raise SystemExit(f"{path}: its checkpoint has no parents (the run restarted after its last generation, "
                         "es.restart_after); use a run file of another generation")
    out = {}
    for i, (g, s) in enumerate(zip(state.parents.genomes, state.parents.seed)):
        body, case = build_body(develop(g, config), config, int(s))
        if case in SWIM_CASES:
            out[f"{Path(path).stem}/parent{i}"] = body
    return out


def rel(a, b):
    return float(abs(a - b) / abs(b)) if np.isfinite(a) and np.isfinite(b) and b != 0 else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="*")
    ap.add_argument("--t-sim", type=float, default=None, help="default: the config's (500)")
    ap.add_argument("--no-reference", action="store_true")
    ap.add_argument("--tolerance", type=float, default=0.02)
    ap.add_argument("--device", default=None)
    ap.add_argument("--repeat", type=int, default=1, help="timed swims per precision, alternated")
    args = ap.parse_args()
    config = Config() if args.t_sim is None else Config().replace(swim={"t_sim": args.t_sim})
    bodies = {f"fixture/{k}": b for k, b in load_evolved().items()}
    for p in args.runs:
        bodies.update(checkpoint_bodies(p, config))
    names = list(bodies)
    ev64 = Evaluator(config, device=args.device)
    ev32 = Evaluator(config.replace(swim={"precision": "float32"}), device=args.device)
    batch = [bodies[n] for n in names]
    ev64.evaluate(batch[:1])  # builds and caches each program before the timed swims
    ev32.evaluate(batch[:1])
    t64, t32 = [], []
    for _ in range(max(1, args.repeat)):
        r64, r32 = ev64.evaluate(batch), ev32.evaluate(batch)
        t64.append(r64.seconds)
        t32.append(r32.seconds)
    d64, d32 = r64.distance, r32.distance
    t0 = time.perf_counter()
    dref = (np.full(len(names), np.nan) if args.no_reference
            else np.array([swim(bodies[n], config)[0] for n in names]))
    rows = [{"body": n, "cells": bodies[n].n_cells, "cpgs": bodies[n].n_cpg, "d64": float(a), "d32": float(b),
             "f32_vs_f64": rel(b, a), "f64_vs_reference": rel(a, c)} for n, a, b, c in zip(names, d64, d32, dref)]
    f32 = np.array([r["f32_vs_f64"] for r in rows])
    f64 = np.array([r["f64_vs_reference"] for r in rows])
    out = {"bench": "precision", "t_sim": config.swim.t_sim, "integrator": config.swim.integrator,
           "dt": config.swim.dt, "bodies": len(rows), "device": ev64.device_name,
           "f32_vs_f64_median": float(np.nanmedian(f32)), "f32_vs_f64_max": float(np.nanmax(f32)),
           "f32_off_by_more_than_tolerance": int(np.sum(f32 > args.tolerance)), "tolerance": args.tolerance,
           "f64_vs_reference_median": None if args.no_reference else float(np.nanmedian(f64)),
           "f64_vs_reference_max": None if args.no_reference else float(np.nanmax(f64)),
           "swim_f64_s": round(min(t64), 3), "swim_f32_s": round(min(t32), 3),
           "f32_over_f64": round(min(t32) / min(t64), 3), "repeat": max(1, args.repeat),
           "reference_s": round(time.perf_counter() - t0, 1), "rows": rows,
           "machine": {"host": platform.node(), "cores": os.cpu_count(), "python": platform.python_version()}}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
