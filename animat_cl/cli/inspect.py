"""``animat-cl info`` and ``animat-cl replay``: read a run file, and re-swim its stored bests.

``info`` prints a run's settings, progress, step sizes and robust figure
(``--json``: one object); ``replay`` re-develops and re-swims the best of a
generation, says whether it reproduces the stored distance bit for bit (or, for
a run made on another device, to round-off: ``analyze.replay.replay_verdict``), and
with ``--seeds N`` swims it with N fresh eval seeds (``analyze.replay.robust``).
Errors are ``UserError`` or ``runfile.RunFileError`` (cli.py maps them).
"""

from __future__ import annotations

import json
import math

import numpy as np

from animat_cl.analyze import replay as rp
from animat_cl.analyze.progress import restart_generations
from animat_cl.cli.common import add_command, add_which, check_which, num
from animat_cl.errors import UserError
from animat_cl.search.robust import robust as robust_of_genome
from animat_cl.store import runfile
from animat_cl.swim.evaluator import Evaluator

MAX_REPLAY_SEEDS = 100_000
EXIT_DIFFERENT = 1  # replay: the recomputed distance is not the stored one (as cmp and diff say 1)


def add_parsers(sub) -> None:
    p = add_command(sub, "info", "summary of a run file: settings, progress, step sizes, the search, the robust "
                                 "figure to quote")
    p.add_argument("run", metavar="RUN.h5")
    p.add_argument("--json", action="store_true", help="one JSON object with every per-generation figure")
    p.set_defaults(func=info)

    p = add_command(sub, "replay", "re-develop and re-swim the best individual of a generation (exit code 1 unless "
                                   "it gives the stored distance)")
    p.add_argument("run", metavar="RUN.h5")
    add_which(p)
    p.add_argument("--seeds", type=int, metavar="N",
                   help="also swim it with N fresh eval seeds (derived from the run seed and G) in one launch: "
                        "mean, sd, min, max (30 gives the robust figure a run stores)")
    p.add_argument("--device", help="OpenCL device (default: PYOPENCL_CTX, else PoCL)")
    p.add_argument("--json", action="store_true", help="one JSON object")
    p.set_defaults(func=replay)


def floats(a) -> list:
    return [None if math.isnan(float(x)) else float(x) for x in a]


def info(args) -> int:
    info = runfile.read_info(args.run)
    h = info.history
    es = info.config.es
    if args.json:
        print(json.dumps({
            "path": str(info.path), "generations_done": info.generations_done, "target": info.target,
            "seed": info.seed,
            "device": info.device, "package_version": info.version, "config": info.config.to_dict(),
            "best_fitness": floats(h["best_fitness"]), "best_distance": floats(h["best_distance"]),
            "median_fitness": floats(h["median_fitness"]), "swimmers": [int(x) for x in h["swimmers"]],
            "seconds_total": floats(h["seconds_total"]),
            **{k: floats(h[k]) for k in ("sigma_min", "sigma_median", "sigma_max", "novel") if k in h},
            **{k: [int(x) for x in h[k]] for k in ("plans", "swims", "restarts", "elites", "inserted") if k in h},
            **{k: floats(h[k]) for k in ("qd_score", "coverage", "best_objective") if k in h},
            "search": _search_settings(es), "algorithm": info.config.search.algorithm, "swims_done": info.swims_done, "finished": info.finished,
            **_robust_keys(info.robust)}))
        return 0
    print(f"{info.path}: animat-cl {info.version} run, seed {info.seed}, device {info.device}")
    budget = f", swim budget {es.swim_budget} draws ({info.swims_done} spent)" if es.swim_budget else ""
    print(f"  mu {es.mu}, lambda {es.lam}; {info.generations_done} of {info.target} generations done{budget}"
          + (" (finished)" if info.finished and info.generations_done < info.target else ""))
    print(f"  search: {_search_text(info.config)}")
    if info.generations_done:
        g = info.generations_done - 1
        print(f"  last generation {g}: best fitness {num(h['best_fitness'][g])}, "
              f"best distance {num(h['best_distance'][g])}, swimmers {int(h['swimmers'][g])}")
        print(f"  seconds per generation: mean {h['seconds_total'].mean():.1f} "
              f"(develop {h['seconds_develop'].mean():.1f}, swim {h['seconds_swim'].mean():.1f})")
        if "sigma_median" in h:  # a collapsing step size stalls the search (docs/reproduction.md)
            print(f"  offspring step size sigma, median: {h['sigma_median'][0]:.3g} at generation 0, "
                  f"{h['sigma_median'][g]:.3g} at {g} (min {h['sigma_min'][g]:.3g}, max {h['sigma_max'][g]:.3g})")
        if "novel" in h:  # the search figures of files made since they were stored (docs/search.md)
            recent = h["novel"][max(1, g - 49):g + 1]
            share = f"{np.nanmedian(recent):.0%}" if np.isfinite(recent).any() else "nan"
            print(f"  offspring with a new body plan: {share} (median of the last {len(recent)} generations); "
                  f"{int(h['plans'][g])} plans among the offspring of generation {g}; "
                  f"{info.swims_done} fitness draws in all")
        if es.restart_after and "restarts" in h:
            at = restart_generations(h["restarts"])
            print(f"  restarts: {int(h['restarts'][g])}" + (f", after generation{'s' if len(at) > 1 else ''} "
                                                             f"{', '.join(map(str, at))}" if len(at) else ""))
    if "qd_score" in h and info.generations_done:
        g = info.generations_done - 1
        print(f"  archive after generation {g}: {int(h['elites'][g])} elites, coverage {h['coverage'][g]:.0%}, "
              f"QD-score {num(float(h['qd_score'][g]))}, best objective {num(float(h['best_objective'][g]))} "
              "(its mean over its draws)")
    r = info.robust
    if r is not None:
        print(f"  robust distance of the best of generation {r['generation']} (quote this): "
              f"{num(r['mean'])} +- {num(r['sd'])} over {r['seeds']} eval seeds (min {num(r['min'])}, "
              f"max {num(r['max'])})")
    return 0


def _search_settings(es) -> dict:
    return {k: getattr(es, k) for k in ("draws", "parent_mean", "novel_target", "novel_gain", "plan_quota",
                                        "restart_after", "restart_gain", "swim_budget")}


def _search_text(config) -> str:
    """The search's settings in words: the paper's ES, which remedies are on, or MAP-Elites (docs/search.md)."""
    es, s = config.es, config.search
    if s.algorithm == "map-elites":
        return (f"MAP-Elites, {s.cell_bins} x {s.elongation_bins} cells (cells {s.cells_min}-{s.cells_max} log-spaced x "
                f"elongation {s.elongation_min:g}-{s.elongation_max:g}), {s.objective_draws} draw"
                f"{'s' if s.objective_draws > 1 else ''} per offspring, {s.reevaluate} elites re-drawn a generation")
    on = []
    if es.draws > 1:
        on.append(f"{es.draws} draws per candidate")
    if es.parent_mean:
        on.append("parents ranked by the mean of their draws")
    if es.novel_target:
        on.append(f"step-size floor steered to {es.novel_target:.0%} new body plans")
    if es.plan_quota:
        on.append(f"at most {es.plan_quota} parents per body plan")
    if es.restart_after:
        on.append(f"a restart from random genomes after {es.restart_after} generations without a "
                  f"{es.restart_gain:.0%} gain")
    return "the paper's ES" + (" with " + ", ".join(on) if on else "")


def _robust_keys(r) -> dict:
    """The robust figure for ``info --json`` (None before a run has reached its end)."""
    if r is None:
        return {"robust_mean": None, "robust_sd": None, "robust_seeds": None, "robust_generation": None}
    return {"robust_mean": floats([r["mean"]])[0], "robust_sd": floats([r["sd"]])[0],
            "robust_seeds": r["seeds"], "robust_generation": r["generation"]}


def replay(args) -> int:
    info = runfile.read_info(args.run)
    config, done = info.config, info.generations_done
    if done == 0:
        raise runfile.RunFileError(f"run file {args.run} holds no generation yet; nothing to replay")
    if args.seeds is not None and not 1 <= args.seeds <= MAX_REPLAY_SEEDS:
        raise UserError(f"--seeds must be between 1 and {MAX_REPLAY_SEEDS}, got {args.seeds}")
    check_which(args)
    gen = done - 1 if args.generation is None else args.generation
    ind = rp.load_individual(args.run, config, gen) if args.cell is None else rp.load_elite(args.run, config, *args.cell)
    evaluator = Evaluator(config, device=args.device)
    stored, recomputed = ind.distance, rp.swim_distance(ind, evaluator)
    verdict = rp.replay_verdict(stored, recomputed, info.device, evaluator.device_name)
    same = verdict == "identical"
    out = {"generation": gen, "case": ind.case, "stored_fitness": ind.fitness,
           "stored_distance": None if math.isnan(stored) else stored,
           "recomputed_distance": None if math.isnan(recomputed) else recomputed, "identical": same,
           "verdict": verdict, "run_device": info.device, "replay_device": evaluator.device_name}
    if args.cell is not None:
        out["cell"] = list(args.cell)
    if args.seeds:
        r = robust_of_genome(ind.genome, config, info.seed, gen, args.seeds, evaluator)
        out.update({"seeds": [int(x) for x in r.seeds], "distances": floats(r.distances),
                    **{k: floats([getattr(r, k)])[0] for k in ("mean", "sd", "min", "max")}})
    status = EXIT_DIFFERENT if verdict == "different" else 0
    if args.json:
        print(json.dumps(out))
        return status
    if verdict == "round-off":
        rel = abs(stored - recomputed) / abs(stored)
        what = (f"agrees to {rel:.1e} relative: the run was made on {info.device}, this is {evaluator.device_name}, "
                "and float64 differs in the last bits between CPUs (docs/model.md, 'Reproducibility')")
    else:
        what = "identical" if same else "DIFFERENT"
    where = f"cell {args.cell[0]},{args.cell[1]} of generation {gen}" if args.cell else f"generation {gen}"
    print(f"{where}: case {ind.case}, stored distance {num(stored)}, recomputed {num(recomputed)} ({what})")
    if args.seeds:
        swum = int(np.isfinite(r.distances).sum())
        print(f"{args.seeds} fresh eval seeds ({swum} swam): mean {num(r.mean)}, sd {num(r.sd)}, "
              f"min {num(r.min)}, max {num(r.max)}")
    return status
