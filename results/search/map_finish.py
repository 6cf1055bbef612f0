"""The map experiment's table and figures (docs/search.md, "A map of body plans").

    python results/search/map_finish.py [--spec results/search/map.toml --spec ...] [--es results/search/figures/table.json]
                                        [--out results/search/figures/map] [--seeds 30]

For every MAP-Elites run of the sweep (one arm per grid point, seeds 1-4), at
its last generation (the run ends at its swim budget):

* coverage and QD-score of its archive;
* every elite swum under the same 30 fresh eval seeds (``analyze.archive``,
  the seeds of ``animat-cl replay --cell I,J --seeds 30``): the best elite's
  mean, the cells whose mean is at least 53.5 (the paper's lowest run), the
  largest body among them;
* tail fins: of the elites at 53.5 or more (and the best), those whose rear
  end, the one trailing in their own swim, flares by ``tailfin.FIN_RATIO``
  or more;
* the best ES arm's best at the same seed and budget, from the search
  experiment's ``table.json`` (``results/search/finish.py``): the largest
  30-seed mean at its last budget over its arms and the paper ES.

Per arm: the seeds with coverage >= 30 %, the seeds with at least 10 cells at
53.5, the seeds whose best elite reaches the best ES arm (the issue's
targets).  Prints the markdown table and writes OUT/table.md, OUT/table.json,
and per run OUT/<run>-archive.png, OUT/<run>-gallery.png; OUT/qd.png for all.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from animat_cl.analyze.archive import archive_map, summary
from animat_cl.analyze.tailfin import FIN_RATIO, rear_flare_of_body
from animat_cl.plots.archive import plot_archive, plot_gallery, plot_qd
from animat_cl.store import runfile
from animat_cl.sweep.spec import load_spec, plan
from animat_cl.swim.evaluator import Evaluator

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]  # the checkout: committed tables name run files relative to it
THRESHOLD = 53.5                          # the paper's lowest run (30-seed mean)
COVERAGE, GOOD_CELLS, REACH_SEEDS = 0.30, 10, 2  # the targets


def shown(path: Path) -> str:
    """``path`` relative to the checkout when inside it (a committed table points nowhere outside it)."""
    path = Path(path).resolve()
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def best_es(table_json: Path | None) -> dict:
    """``{seed: (arm, mean)}``: the best 30-seed mean at the last budget over the ES arms and the paper ES
    of the search experiment's table (empty when there is none)."""
    if table_json is None or not table_json.is_file():
        return {}
    data = json.loads(table_json.read_text())
    out: dict = {}
    for name, rows in [("paper ES", data["paper_es"]), *data["arms"].items()]:
        for r in rows:
            m = r["mean"][-1]
            if m is not None and (r["seed"] not in out or m > out[r["seed"]][1]):
                out[r["seed"]] = (name, float(m))
    return out


def measure(path: Path, seeds: int, evaluators: dict, threshold: float = THRESHOLD) -> tuple[dict, object]:
    """One run's figures (``analyze.archive.summary`` plus the tail fins) and its ``ArchiveMap``."""
    info = runfile.read_info(path)
    config = info.config
    if config.swim not in evaluators:
        evaluators[config.swim] = Evaluator(config)
    ev = evaluators[config.swim]
    m = archive_map(path, seeds, evaluator=ev)
    row = summary(m, config, threshold)
    means = np.nan_to_num(m.means, nan=-1.0)
    look = sorted(set(np.flatnonzero(means >= threshold).tolist()) | ({int(np.argmax(means))} if len(means) else set()))
    fins = []
    for k in look:  # each elite's body as archive_map built it (its base seed): None when it does not swim
        flare = rear_flare_of_body(m.bodies[k], config, ev) if m.bodies[k] is not None else math.nan
        if math.isfinite(flare) and flare >= FIN_RATIO:
            fins.append({"cell": list(m.cells[k]), "cells": int(m.elites.n_cells[k]), "mean": float(m.means[k]),
                         "rear_flare": float(flare)})
    row.update(run=shown(path), done=info.generations_done, swims=info.swims_done, fins_checked=len(look),
               tail_fins=fins)
    return row, m


def fmt(x, digits=1):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def arm_summary(rows: list) -> dict:
    """The issue's counts over one arm's seeds."""
    reached = [r for r in rows if r.get("best_es") is not None]
    return {"coverage_ok": sum(r["coverage"] >= COVERAGE for r in rows),
            "good_cells_ok": sum(r["cells_at_threshold"] >= GOOD_CELLS for r in rows),
            "reaches_es": sum(r["best_mean"] >= r["best_es"] for r in reached) if reached else None,
            "seeds": len(rows)}


def table(arms: dict, threshold: float = THRESHOLD) -> str:
    lines = ["| arm | seed | generations (draws) | coverage | QD-score | best elite's 30-seed mean (cells) | "
             f"cells >= {threshold} | largest there | tail fins | best ES arm |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, rows in arms.items():
        for r in rows:
            es = "-" if r.get("best_es") is None else f"{r['best_es']:.1f} ({r['best_es_arm']})"
            lines.append(f"| {name} | {r['seed']} | {r['done']} ({r['swims']:,}) | {r['coverage']:.0%} | "
                         f"{r['qd_score']:.0f} | {fmt(r['best_mean'])} ({r['best_cells']}) | "
                         f"{r['cells_at_threshold']} | {r['largest_at_threshold'] or '-'} | "
                         f"{len(r['tail_fins'])} of {r['fins_checked']} | {es} |")
    lines += ["", f"Targets: coverage >= {COVERAGE:.0%} in every seed; >= {GOOD_CELLS} cells at {threshold} or "
              f"more; the best elite reaches the best ES arm in {REACH_SEEDS} of 4 seeds.", "",
              f"| arm | seeds with coverage >= {COVERAGE:.0%} | seeds with >= {GOOD_CELLS} cells at {threshold} | "
              "seeds reaching the best ES arm |",
              "|---|---|---|---|"]
    for name, rows in arms.items():
        s = arm_summary(rows)
        lines.append(f"| {name} | {s['coverage_ok']} of {s['seeds']} | {s['good_cells_ok']} of {s['seeds']} | "
                     f"{fmt(s['reaches_es'], 0)} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", type=Path, action="append",
                    help="a sweep spec of MAP-Elites runs, its grid points arms (repeatable; default: map.toml and "
                         "map-k4.toml)")
    ap.add_argument("--es", type=Path, default=HERE / "figures" / "table.json",
                    help="the search experiment's table.json (results/search/finish.py); missing: no comparison")
    ap.add_argument("--out", type=Path, default=HERE / "figures" / "map")
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--threshold", type=float, default=THRESHOLD,
                    help="the 30-seed mean a good cell reaches (default: the paper's lowest run)")
    args = ap.parse_args(argv)
    spec_paths = args.spec or [p for p in (HERE / "map.toml", HERE / "map-k4.toml") if p.is_file()]
    es = best_es(args.es)
    args.out.mkdir(parents=True, exist_ok=True)
    evaluators: dict = {}
    arms: dict = {}
    infos = []
    runs = [(sp.parent / sp.stem / run.filename, run) for sp in spec_paths for run in plan(load_spec(sp))]
    for path, run in runs:
        if not path.is_file():
            continue
        row, m = measure(path, args.seeds, evaluators, args.threshold)
        arm, best = es.get(run.seed, (None, None))
        row.update(seed=run.seed, best_es=best, best_es_arm=arm)
        arms.setdefault(run.point, []).append(row)
        title = f"{run.name}: generation {m.generation}"
        plot_archive(m, args.out / f"{run.name}-archive.png", title)
        plot_gallery(m, args.out / f"{run.name}-gallery.png", title=title)
        infos.append(runfile.read_info(path))
    if not arms:
        ap.error(f"no run files of {', '.join(map(str, spec_paths))} (each in the folder named after it)")
    plot_qd(infos, args.out / "qd.png")
    md = table(arms, args.threshold)
    print(md)
    (args.out / "table.md").write_text(md + "\n")
    (args.out / "table.json").write_text(json.dumps({"threshold": args.threshold, "arms": arms}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
