"""How far do bodies of each size swim in a run?  Every offspring of every generation, by cell count.

A run file keeps the distance and the cell count of every offspring it
evaluated (``runfile.read_rows``), so this reads the whole search of a run
without swimming anything: per cell-count bin, how many offspring swam
(the swim cases), the median, 99th percentile and largest distance, and
the share of all swimmers in the bin; and how many generations' bests had
each size.  It shows which body sizes a run's population explores and what
they reach there (docs/reproduction.md, "Two niches").

    python bench/cell_counts.py RUN.h5 [RUN2.h5 ...] [--bins 10,16,32,64,100,128,129,200,300,501] [--markdown]

Prints one JSON line per run (and a markdown table per run with ``--markdown``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform

import numpy as np

from animat_cl import runfile
from animat_cl.fitness import CASES, SWIM_CASES

BINS = (10, 16, 32, 64, 100, 128, 129, 200, 300, 501)  # [lo, hi) edges; 128 = 2**7 on its own


def by_size(path, edges) -> dict:
    rows = runfile.read_rows(path)
    cells, dist = rows["n_cells"], rows["distance"]
    swum = np.isin(rows["case"], [CASES.index(c) for c in SWIM_CASES]) & np.isfinite(dist)
    total = int(swum.sum())
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = swum & (cells >= lo) & (cells < hi)
        d = dist[m]
        out.append({"cells": [int(lo), int(hi)], "swam": int(m.sum()), "share": round(m.sum() / max(total, 1), 4),
                    "median": float(np.median(d)) if d.size else None,
                    "p99": float(np.percentile(d, 99)) if d.size else None,
                    "max": float(d.max()) if d.size else None,
                    "best_generations": int(np.sum((rows["best_n_cells"] >= lo) & (rows["best_n_cells"] < hi)))})
    return {"bench": "cell_counts", "run": str(path), "generations": int(cells.shape[0]),
            "offspring": int(cells.size), "swam": total, "bins": out,
            "machine": {"host": platform.node(), "cores": os.cpu_count(), "python": platform.python_version()}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--bins", default=",".join(map(str, BINS)), help="comma-separated cell-count edges, [lo, hi)")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    edges = [int(x) for x in args.bins.split(",")]
    if len(edges) < 2 or any(b <= a for a, b in zip(edges, edges[1:])):
        raise SystemExit(f"cell_counts.py: --bins must be increasing edges, got {args.bins}")
    results = [by_size(p, edges) for p in args.runs]
    for r in results:
        print(json.dumps(r), flush=True)
    if args.markdown:
        num = (lambda v: "—" if v is None else f"{v:.2f}")
        for r in results:
            print(f"\n{r['run']}: {r['generations']} generations, {r['swam']} of {r['offspring']} offspring swam\n")
            print("| cells | swam | share | median | 99th percentile | largest | generations whose best has them |")
            print("|---|---|---|---|---|---|---|")
            for b in r["bins"]:
                lo, hi = b["cells"]
                size = str(lo) if hi == lo + 1 else f"{lo}-{hi - 1}"
                print(f"| {size} | {b['swam']} | {100 * b['share']:.1f} % | {num(b['median'])} | {num(b['p99'])} | "
                      f"{num(b['max'])} | {b['best_generations']} |")


if __name__ == "__main__":
    main()
