"""The issue's target, measured: this checkout's generation time over an older commit's, pair by pair.

    git worktree add /tmp/old ea4710c            # the main the target is measured against
    python bench/generation_ratio.py /tmp/old [--pairs 5] [--run RUN.h5] [--new-precision float32]

Runs ``bench/generation.py --legacy --repeat 2 --synthetic 0 --no-split``
(this checkout's script, which only uses functions an older animat_cl also
has) alternately against the old checkout (``PYTHONPATH=OLD``) and this one,
``--pairs`` times, each in a fresh process, so both commits see the same
drift of a noisy machine.  Reported per pair: both totals and phases, the
ratio new / old and the machine's 1-minute load average just before each
run (stop other work first: a load above about 0.5 on an idle 2-core
machine means something else is running); overall the median, min and max
ratio and the median ratio per phase.  ``--new-precision float32`` swims
this checkout's side in single precision (the old side stays in the run
file's float64).  Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
PHASES = ("develop", "build", "swim", "total")


def one(pythonpath: str | None, run: str | None, precision: str | None = None) -> dict:
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    cmd = [sys.executable, str(HERE / "generation.py"), "--legacy", "--repeat", "2", "--synthetic", "0", "--no-split"]
    if run:
        cmd.insert(2, run)
    if precision:
        cmd += ["--precision", precision]
    load = os.getloadavg()[0]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout
    line = next(ln for ln in out.splitlines() if ln.startswith("{"))
    d = json.loads(line)
    return {"commit": d["commit"], "load_before": round(load, 2), **{k: d["seconds"][k] for k in PHASES}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path, help="a checkout of the older commit (git worktree add ...)")
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--run", default=None, help="run file (default: bench/generation.py's reference run)")
    ap.add_argument("--new-precision", choices=("float64", "float32"), default=None,
                    help="swim precision of this checkout's side (default: the run file's)")
    args = ap.parse_args()
    if not (args.old / "animat_cl" / "__init__.py").is_file():
        raise SystemExit(f"{args.old}: not a checkout of animat-cl (no animat_cl/__init__.py)")
    pairs = []
    for i in range(max(1, args.pairs)):
        old = one(str(args.old.resolve()), args.run)
        new = one(None, args.run, args.new_precision)
        pairs.append({"old": old, "new": new, "ratio": round(new["total"] / old["total"], 3)})
        print(f"pair {i + 1}: old {old['total']:.2f} s, new {new['total']:.2f} s, ratio {pairs[-1]['ratio']}",
              file=sys.stderr, flush=True)
    ratios = [p["ratio"] for p in pairs]
    print(json.dumps({
        "bench": "generation_ratio", "old_commit": pairs[0]["old"]["commit"], "new_commit": pairs[0]["new"]["commit"],
        "new_precision": args.new_precision,
        "pairs": pairs, "ratio_median": statistics.median(ratios), "ratio_min": min(ratios), "ratio_max": max(ratios),
        "phase_ratio_median": {k: round(statistics.median(p["new"][k] / p["old"][k] for p in pairs), 3)
                               for k in PHASES},
        "machine": {"host": platform.node(), "cores": os.cpu_count(), "python": platform.python_version()}}))


if __name__ == "__main__":
    main()
