"""The search experiment's table and figure, at equal swim budgets (docs/search.md, "The experiment").

    python results/search/finish.py [--spec results/search/search.toml --spec ...] [--paper results/paper/paper]
                                    [--out results/search/figures] [--seeds 30] [--budgets 34455,68955,103455]

For every run of the sweep (one arm per grid point, seeds 1-4) and the paper
ES's runs (its arm: their first 300 generations):

* the generation reached at the budgets of paper generations 100, 200 and
  300, 34,455, 68,955 and 103,455 fitness draws (``analyze.progress.
  budget_generations``; the paper runs: 99, 199 and 299);
* the best's mean and sd over 30 fresh eval seeds there (the seeds of
  ``animat-cl replay --generation G --seeds 30``), all of a run in one launch;
* the median novel share and number of plans over the generations between
  the first and the last budget (paper generations 100-300).

Per arm: the 4-seed mean at each budget, the seeds beating the paper ES at
the last budget, and the seeds whose best gains 5 % or more from the second
budget to the last, beside the issue's targets (4-seed mean >= 1.25x the
baseline, 3 of 4 seeds above it, 3 of 4 gaining 5 %, median novel share >=
20 %).  A run that has not spent a budget yet shows "-" there.  Prints the
markdown table and writes OUT/table.md, OUT/table.json and OUT/budget.png.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from animat_cl.analyze.progress import budget_generations, robust_generations, search_history
from animat_cl.store import runfile
from animat_cl.sweep.spec import load_spec, plan
from animat_cl.swim.evaluator import Evaluator

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]  # the checkout: committed tables name run files relative to it
BUDGETS = (34_455, 68_955, 103_455)  # 300 + 345 (G - 1): paper generations 100, 200, 300
TARGET_GAIN, GAIN, NOVEL = 1.25, 1.05, 0.20  # the targets


def shown(path: Path) -> str:
    """``path`` relative to the checkout when inside it (a committed table points nowhere outside it)."""
    path = Path(path).resolve()
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def measure(path: Path, seeds: int, evaluators: dict, budgets=BUDGETS) -> dict:
    """One run's figures at the budgets."""
    info = runfile.read_info(path)
    gens = budget_generations(info, budgets)
    key = info.config.swim
    if key not in evaluators:
        evaluators[key] = Evaluator(info.config)
    robust = robust_generations(path, [g for g in gens if g is not None], seeds, evaluators[key])
    h = search_history(info)
    lo, hi = gens[0], next((g for g in reversed(gens) if g is not None), None)
    window = slice(lo, hi + 1) if lo is not None else slice(0, 0)
    novel, plans = h["novel"][window], h["plans"][window]
    return {"run": shown(path), "generations": gens, "done": info.generations_done,
            "swims": info.swims_done,
            "mean": [robust[g].mean if g is not None else None for g in gens],
            "sd": [robust[g].sd if g is not None else None for g in gens],
            "novel_median": float(np.nanmedian(novel)) if np.isfinite(novel).any() else None,
            "plans_median": float(np.nanmedian(plans)) if np.isfinite(plans).any() else None}


def fmt(x, digits=1):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def arm_summary(rows: list, baseline: list) -> dict:
    """4-seed means and the issue's counts; ``baseline``: the paper ES's rows in seed order."""
    means = np.array([[np.nan if m is None else m for m in r["mean"]] for r in rows])
    base_last = np.array([np.nan if b["mean"][-1] is None else b["mean"][-1] for b in baseline])
    last, mid = means[:, -1], means[:, 1]
    complete = bool(np.isfinite(last).all() and np.isfinite(base_last).all())
    return {"mean": [float(np.mean(means[:, j])) if np.isfinite(means[:, j]).all() else None
                     for j in range(means.shape[1])],
            "beats_baseline": int(np.sum(last > base_last)) if complete else None,
            "gains_5pc": int(np.sum(last >= GAIN * mid)) if complete else None,
            "novel_median": float(np.nanmedian([r["novel_median"] for r in rows if r["novel_median"] is not None]))
            if any(r["novel_median"] is not None for r in rows) else None}


def table(arms: dict, baseline: list, budgets=BUDGETS) -> str:
    last = [b["mean"][-1] for b in baseline]
    base_mean = float(np.mean(last)) if all(m is not None for m in last) else math.nan
    at = " / ".join(f"{b:,}" for b in budgets)
    lines = [f"| arm | seed | generations at {at} draws | best's 30-seed mean (sd) at each | "
             "novel share (median) | plans (median) |", "|---|---|---|---|---|---|"]
    for name, rows in [("paper ES", baseline), *arms.items()]:
        for r in rows:
            gens = " / ".join("-" if g is None else str(g) for g in r["generations"])
            ms = " / ".join(f"{fmt(m)} ({fmt(s)})" if m is not None else "-" for m, s in zip(r["mean"], r["sd"]))
            lines.append(f"| {name} | {r['seed']} | {gens} | {ms} | {fmt(r['novel_median'], 2)} | "
                         f"{fmt(r['plans_median'], 0)} |")
    lines += ["", f"Targets: 4-seed mean at {budgets[-1]:,} draws >= {TARGET_GAIN} x {base_mean:.1f} = "
              f"{TARGET_GAIN * base_mean:.1f}; beat the paper ES in 3 of 4 seeds; gain >= 5 % from {budgets[-2]:,} "
              f"to {budgets[-1]:,} in 3 of 4; median novel share >= {NOVEL:.0%}.", "",
              f"| arm | 4-seed mean at {at} | seeds above the paper ES | seeds gaining 5 % | "
              "novel share |", "|---|---|---|---|---|"]
    for name, rows in [("paper ES", baseline), *arms.items()]:
        s = arm_summary(rows, baseline)
        lines.append(f"| {name} | {' / '.join(fmt(m) for m in s['mean'])} | {fmt(s['beats_baseline'], 0)} | "
                     f"{fmt(s['gains_5pc'], 0)} | {fmt(s['novel_median'], 2)} |")
    return "\n".join(lines)


def figure(arms: dict, baseline: list, out: Path, budgets=BUDGETS) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    seeds = [b["seed"] for b in baseline]
    fig, axes = plt.subplots(1, len(seeds), figsize=(3.2 * len(seeds), 3.2), sharey=True)
    for ax, seed in zip(np.atleast_1d(axes), seeds):
        for name, rows in [("paper ES", baseline), *arms.items()]:
            r = next((r for r in rows if r["seed"] == seed), None)
            if r is None:
                continue
            pts = [(b / 1000, m, s) for b, m, s in zip(budgets, r["mean"], r["sd"]) if m is not None]
            if pts:
                x, m, s = map(np.array, zip(*pts))
                ax.errorbar(x, m, yerr=s, marker="o", capsize=3, label=name)
        ax.set_title(f"seed {seed}")
        ax.set_xlabel("fitness draws (thousands)")
    np.atleast_1d(axes)[0].set_ylabel("best's 30-seed mean distance")
    np.atleast_1d(axes)[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", type=Path, action="append",
                    help="a sweep spec whose grid points are arms (repeatable; default: search.toml and restart.toml)")
    ap.add_argument("--paper", type=Path, default=HERE.parent / "paper" / "paper")
    ap.add_argument("--out", type=Path, default=HERE / "figures")
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--budgets", default=",".join(map(str, BUDGETS)),
                    help="fitness draws to compare the runs at, comma-separated (at least two; the paper's three)")
    args = ap.parse_args(argv)
    budgets = tuple(int(b) for b in args.budgets.split(","))
    if len(budgets) < 2 or list(budgets) != sorted(budgets):
        ap.error("--budgets: at least two, in increasing order")
    spec_paths = args.spec or [p for p in (HERE / "search.toml", HERE / "restart.toml") if p.is_file()]
    specs = [load_spec(p) for p in spec_paths]
    evaluators: dict = {}
    baseline = [dict(measure(args.paper / f"seed{s}.h5", args.seeds, evaluators, budgets), seed=s)
                for s in specs[0].seeds]
    arms: dict = {}
    for spec_path, spec in zip(spec_paths, specs):
        run_dir = spec_path.parent / spec_path.stem
        for run in plan(spec):
            path = run_dir / run.filename
            if path.is_file():
                arms.setdefault(run.point, []).append(dict(measure(path, args.seeds, evaluators, budgets),
                                                           seed=run.seed))
    args.out.mkdir(parents=True, exist_ok=True)
    md = table(arms, baseline, budgets)
    print(md)
    (args.out / "table.md").write_text(md + "\n")
    (args.out / "table.json").write_text(json.dumps({"budgets": budgets, "paper_es": baseline, "arms": arms},
                                                    indent=1) + "\n")
    figure(arms, baseline, args.out / "budget.png", budgets)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
