"""The result table of the symmetry experiment (docs/analysis.md) from the run files of a sweep folder.

Per run: generations done, the last best's symmetry index, cells and CPGs,
its 30-seed distance (``replay.robust``: the numbers of ``animat-cl replay
--seeds 30``), and the symmetry index of the best at every ``--every``-th
generation (mean and the last sampled ones).  Runs still being written are
read as they stand (every finished generation is on disk).

    python results/symmetry/table.py [results/symmetry/symmetry] [--every 10] [--seeds 30]

Prints a markdown table.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from animat_cl import Evaluator, runfile
from animat_cl.analysis import body_symmetry
from animat_cl.replay import load_individual, robust


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", nargs="?", default=str(Path(__file__).parent / "symmetry"))
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--seeds", type=int, default=30)
    args = ap.parse_args()
    print("| run | x cue | division | founders | seed | generations | best: cells, CPGs | best: symmetry | "
          f"symmetry of the best, every {args.every}th generation (mean; first -> last) | "
          f"best: {args.seeds}-seed distance |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for path in sorted(Path(args.folder).glob("*.h5")):
        info = runfile.read_info(path)
        last = info.generations_done - 1
        if last < 0:
            continue
        cfg = info.config
        ind = load_individual(path, cfg, last)
        sampled = sorted(set(range(0, last + 1, args.every)) | {last})
        sym = np.array([body_symmetry(load_individual(path, cfg, g).body, cfg) for g in sampled])
        r = robust(path, last, args.seeds, evaluator=Evaluator(cfg))
        print(f"| {path.name} | {cfg.dev.maternal_x} | {cfg.dev.division} | {cfg.dev.founders} | {info.seed} | "
              f"{last + 1} | {ind.info.n_cells}, {ind.info.n_cpg} | {body_symmetry(ind.body, cfg):.3f} | "
              f"{np.nanmean(sym):.3f}; {sym[0]:.3f} -> {sym[-1]:.3f} | {r.mean:.2f} +- {r.sd:.2f} |")


if __name__ == "__main__":
    main()
