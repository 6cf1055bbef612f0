"""Are evolved distances converged in dt?  (issue "Trustworthy fitness")

For each run file: the checkpoint's parents and the stored bests of
``--generations`` (default: every tenth and the last), each swum with its
stored eval seed at each step of ``--dts`` and at a quarter of it, under the
run's own config otherwise.  A body is *unconverged* at dt when its distance
changes by more than ``--tolerance`` (2 %) relative when dt is quartered.
A body is *ill-conditioned* when its distances at dt/4 and dt/16 differ by
more than the tolerance too: its swim amplifies the integration error of
any practical step (evolved swims can be chaotic), so no step converges it.
Reported separately: unconverged and well-conditioned (a real step-size
error of the default) against unconverged and ill-conditioned.

    python bench/convergence.py RUN.h5 [RUN2.h5 ...] [--dts 0.08,0.04] [--integrator rk4]
                                [--generations 0,50,99] [--tolerance 0.02] [--precision float32] [--markdown]

Prints one JSON line per run and dt (and a markdown table with ``--markdown``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np

from animat_cl import Evaluator, build_body, develop
from animat_cl.search.cases import SWIM_CASES
from animat_cl.store import runfile


def bodies_of(path, generations):
    """[(label, body)] of the checkpoint's parents and the stored bests of ``generations``."""
    config, _ = runfile.read_config(path)
    done = runfile.read_info(path).generations_done
    items = [(f"best{g}", *runfile.read_best(path, g)[:2]) for g in generations if 0 <= g < done]
    parents = runfile.load_state(path).parents  # None just after a restart (es.restart_after): the bests only
    if parents is not None:
        items += [(f"parent{i}", gen, int(s)) for i, (gen, s) in enumerate(zip(parents.genomes, parents.seed))]
    return config, done, swimmable(config, items)


def swimmable(config, items):
    """[(label, body)] of the swimmable ones among ``items`` (label, genome, eval seed), in order."""
    out = []
    for label, genome, seed in items:
        body, case = build_body(develop(genome, config), config, int(seed))
        if case in SWIM_CASES:
            out.append((label, body))
    return out


def study(path, dts, integrator, generations, tol, precision=None):
    config, done, bodies = bodies_of(path, generations)

    def at(h):  # the run's config at step h, with the integrator and precision asked for
        return config.replace(swim={"dt": h, "integrator": integrator or config.swim.integrator,
                                    "precision": precision or config.swim.precision})

    labels = [lab for lab, _ in bodies]
    rows = []
    for dt in dts:
        dist = {}
        secs = {}
        for h in (dt, dt / 4):
            t0 = time.perf_counter()
            dist[h] = Evaluator(at(h)).evaluate([b for _, b in bodies]).distance
            secs[h] = time.perf_counter() - t0
        a, b = dist[dt], dist[dt / 4]
        change = np.abs(a - b) / np.abs(b)
        bad = ~(change <= tol)  # NaN (diverged) counts as unconverged
        finest = Evaluator(at(dt / 16))
        c = finest.evaluate([body for _, body in bodies]).distance
        chaotic = ~(np.abs(b - c) / np.abs(c) <= tol)  # ill-conditioned
        par = np.array([lab.startswith("parent") for lab in labels])
        best = ~par
        final = np.array([lab == f"best{done - 1}" for lab in labels])
        rows.append({
            "bench": "convergence", "run": str(path), "generations_done": done,
            "integrator": integrator or config.swim.integrator, "precision": precision or config.swim.precision,
            "dt": dt, "tolerance": tol,
            "parents": int(par.sum()), "parents_unconverged": int((bad & par).sum()),
            "parents_ill_conditioned": int((chaotic & par).sum()),
            "parents_unconverged_well_conditioned": int((bad & ~chaotic & par).sum()),
            "final_best_ill_conditioned": bool((chaotic & final).any()),
            "parents_unconverged_share": round(float((bad & par).mean() / max(par.mean(), 1e-300)), 4),
            "bests": int(best.sum()), "bests_unconverged": int((bad & best).sum()),
            "bests_unconverged_well_conditioned": int((bad & ~chaotic & best).sum()),
            "final_best_unconverged": bool((bad & final).any()),
            "max_change": float(np.nanmax(change)) if np.isfinite(change).any() else None,
            "median_change": float(np.nanmedian(change)) if np.isfinite(change).any() else None,
            "diverged": int(np.isnan(a).sum() + np.isnan(b).sum()),
            "worst": [{"body": labels[i], "d_dt": float(a[i]), "d_dt_over_4": float(b[i])}
                      for i in np.argsort(-np.nan_to_num(change, nan=np.inf))[:3]],
            "seconds_dt": round(secs[dt], 2), "seconds_dt_over_4": round(secs[dt / 4], 2),
            "machine": {"host": platform.node(), "cores": os.cpu_count(), "python": platform.python_version()},
        })
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--dts", default="0.08")
    ap.add_argument("--integrator", default=None, help="default: each run's own")
    ap.add_argument("--generations", default=None, help="default: every tenth and the last")
    ap.add_argument("--tolerance", type=float, default=0.02)
    ap.add_argument("--precision", choices=("float64", "float32"), default=None, help="default: each run's own")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    dts = [float(x) for x in args.dts.split(",")]
    table = []
    for path in args.runs:
        done = runfile.read_info(path).generations_done
        gens = ([int(x) for x in args.generations.split(",")] if args.generations
                else sorted(set(range(0, done, 10)) | {done - 1}))
        for row in study(path, dts, args.integrator, gens, args.tolerance, args.precision):
            print(json.dumps(row), flush=True)
            table.append(row)
    if args.markdown:
        print("\n| run | generations | integrator | dt | parents > 2 % off at dt/4 | of them ill-conditioned "
              "| stored bests > 2 % off (well-conditioned) | final best | max change | median change |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for r in table:
            print(f"| {os.path.basename(r['run'])} | {r['generations_done']} | {r['integrator']} | {r['dt']} | "
                  f"{r['parents_unconverged']} of {r['parents']} | "
                  f"{r['parents_unconverged'] - r['parents_unconverged_well_conditioned']} | "
                  f"{r['bests_unconverged']} of {r['bests']} ({r['bests_unconverged_well_conditioned']}) | "
                  f"{'unconverged' if r['final_best_unconverged'] else 'converged'}"
                  f"{', ill-conditioned' if r['final_best_ill_conditioned'] else ''} | "
                  f"{r['max_change']:.2%} | {r['median_change']:.3%} |")


if __name__ == "__main__":
    main()
