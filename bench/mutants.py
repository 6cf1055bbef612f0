"""Planted bugs that the test suite must catch (issue 16): a mutation check.

Each mutant below is a short list of exact text edits (file, original,
replacement) to the kernel, the numpy reference or the host code, with the
tests expected to catch it.  For each mutant the script copies the
repository's code and tests to a temporary folder, applies the edits there
(the checkout is never touched), runs the mutant's tests with pytest and
records which failed.  A mutant is *killed* when at least one test fails.

It refuses to run (exit 2, naming the mutant) when a mutant's original text
is not found exactly ``count`` times (default once): a later change to the
code must re-target the mutant, not silently disable it.  It fails (exit 1)
when a mutant survives, or when a test listed as its catcher passed (the
list must stay true), or when the unmutated tests do not pass.

    python bench/mutants.py [--only NAME ...] [--suite] [--no-baseline] [--list]

``--suite`` runs every mutant against the whole swim/body part of the suite
(``SUITE``) instead of the files of its catchers; ``--list`` checks the
targets and prints the mutants without running anything.  Prints progress
on stderr and one JSON line on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COPY = ("animat_cl", "kernels", "tests", "pyproject.toml")
SWIM = "kernels/swim.cl"
REF = "animat_cl/swim_reference.py"

# Every mutant: name, what it breaks, edits [(file, original, replacement[, count])], catchers (test
# functions, "file::name", that must fail; the files of the catchers are what runs by default).
MUTANTS = [
    {
        "name": "phase-loop-sign",
        "what": "sign flip in the 4-sender phase-delay loop: R(phi) x_j with -sin for +sin (kernel)",
        "edits": [(SWIM, "gu[i] += (m0[i] * u0 - s0[i] * v0)", "gu[i] += (m0[i] * u0 + s0[i] * v0)")],
        "catchers": ["tests/test_evolved_bodies.py::test_phase_delays_float64_match_reference",
                     "tests/test_evolved_bodies.py::test_float32_within_tolerance"],
    },
    {
        "name": "count-remainder-offset",
        "what": "wrong sender offset in the link-count remainder loop (senders j >= 4; the production path)",
        "edits": [(SWIM, "global const uchar *restrict a0 = B->mcnt + j * k;",
                   "global const uchar *restrict a0 = B->mcnt + (j & 3) * k;")],
        "catchers": ["tests/test_evolved_bodies.py::test_link_counts_float64_match_reference",
                     "tests/test_evolved_bodies.py::test_float32_within_tolerance"],
    },
    {
        "name": "count-loop-weight",
        "what": "the fourth sender of each pass subtracted in the link-count loop",
        "edits": [(SWIM, "gu[i] += (w0 * u0 + w1 * u1) + (w2 * u2 + w3 * u3);",
                   "gu[i] += (w0 * u0 + w1 * u1) + (w2 * u2 - w3 * u3);")],
        "catchers": ["tests/test_evolved_bodies.py::test_link_counts_float64_match_reference"],
    },
    {
        "name": "phase-remainder-offset",
        "what": "the sine matrix of the wrong sender (k - 1 - j for j) in the phase-delay remainder loop",
        "edits": [(SWIM, "*restrict ms = B->msin + j * k;", "*restrict ms = B->msin + (k - 1 - j) * k;")],
        "catchers": ["tests/test_evolved_bodies.py::test_phase_delays_float64_match_reference"],
    },
    {
        "name": "drag-swap",
        "what": "lambda_T and lambda_N swapped (Eqs. 11/12) in kernel AND reference",
        "edits": [(SWIM, "const real ft = -R(DRAG_T) * vt", "const real ft = -R(DRAG_N) * vt"),
                  (SWIM, "const real fn = -R(DRAG_N) * vn", "const real fn = -R(DRAG_T) * vn"),
                  (REF, "ft = -config.swim.drag_t *", "ft = -config.swim.drag_n *"),
                  (REF, "fn = -config.swim.drag_n *", "fn = -config.swim.drag_t *")],
        "catchers": ["tests/test_hand_physics.py::test_reference_drag_by_hand",
                     "tests/test_hand_physics.py::test_reference_drag_of_a_hanging_cell_by_hand",
                     "tests/test_hand_physics.py::test_kernel_drag_by_hand"],
    },
    {
        "name": "hanging-tangent",
        "what": "a hanging cell's tangent along its spring instead of across it, in kernel AND reference",
        "edits": [(SWIM, "const real hx = py[c] - py[p], hy = px[p] - px[c];",
                   "const real hx = px[p] - px[c], hy = py[p] - py[c];"),
                  (REF, "t[hang] = np.column_stack([-spoke[:, 1], spoke[:, 0]])", "t[hang] = spoke")],
        "catchers": ["tests/test_hand_physics.py::test_reference_drag_of_a_hanging_cell_by_hand",
                     "tests/test_hand_physics.py::test_kernel_drag_by_hand"],
    },
    {
        "name": "muscle-sign",
        "what": "the bounded stroke runs the wrong way (1 - y for 1 + y: longest at y = +1), kernel AND reference",
        "edits": [(SWIM, "(L0i < R(REST_N) ? L0i : R(REST_N)) * (R(1) + y[S[i]])",
                   "(L0i < R(REST_N) ? L0i : R(REST_N)) * (R(1) - y[S[i]])"),
                  (REF, "np.minimum(L0, b.rest_normal) * (1.0 + y) / 2.0",
                   "np.minimum(L0, b.rest_normal) * (1.0 - y) / 2.0")],
        "catchers": ["tests/test_physics.py::test_reference_stroke_law_by_hand",
                     "tests/test_physics.py::test_kernel_stroke_law_by_hand"],
    },
    {
        "name": "rk4-weight",
        "what": "wrong RK4 weights (1/6, 1/3, 1/6, 1/3) in the tableau kernel and reference share",
        "edits": [("animat_cl/evaluator.py", '"rk4": ((0.0, 0.5, 0.5, 1.0), (1 / 6, 1 / 3, 1 / 3, 1 / 6), 4)',
                   '"rk4": ((0.0, 0.5, 0.5, 1.0), (1 / 6, 1 / 3, 1 / 6, 1 / 3), 4)')],
        "catchers": ["tests/test_physics.py::test_cpg_convergence_order",
                     "tests/test_physics.py::test_swim_distance_convergence_order"],
    },
    {
        "name": "rk4-weight-kernel",
        "what": "the kernel's last two stage weights swapped (the reference keeps the tableau)",
        "edits": [(SWIM, "const real W[4] = {R(RK_B0), R(RK_B1), R(RK_B2), R(RK_B3)};",
                   "const real W[4] = {R(RK_B0), R(RK_B1), R(RK_B3), R(RK_B2)};")],
        "catchers": ["tests/test_kernel_vs_reference.py::test_float64_distance_matches_reference",
                     "tests/test_evolved_bodies.py::test_link_counts_float64_match_reference"],
    },
    {
        "name": "no-centring",
        "what": "bodies no longer moved to the origin before the swim (float32 loses precision far out)",
        "edits": [("animat_cl/batch.py", "centre /= np.maximum(n, 1)[:, None]", "centre[:] = 0.0")],
        "catchers": ["tests/test_float32.py::test_float32_body_far_from_the_origin"],
    },
    {
        "name": "eq9-distance-scale",
        "what": "Eq. 9 with d - c3 for d - 10 c3",
        "edits": [("animat_cl/morphology.py", "(dist - 10.0 * c[:, 2:3])", "(dist - c[:, 2:3])")],
        "catchers": ["tests/test_hand_physics.py::test_eq9_threshold_by_hand",
                     "tests/test_morphology.py::test_link_frequencies_match_eq9"],
    },
    {
        "name": "eq9-threshold-direction",
        "what": "a link when p > phi instead of p < phi",
        "edits": [("animat_cl/morphology.py", "link = p < phi[i, j]", "link = p > phi[i, j]")],
        "catchers": ["tests/test_hand_physics.py::test_eq9_threshold_by_hand",
                     "tests/test_morphology.py::test_link_frequencies_match_eq9"],
    },
    {
        "name": "ring-start-edge",
        "what": "the ring walk leaves its start cell by the last neighbour instead of the first",
        "edits": [("animat_cl/morphology.py", "e0 = int(first[start])", "e0 = int(first[start] + deg[start] - 1)")],
        "catchers": ["tests/test_ring_walk.py::test_walk_starting_at_a_pinch_cell"],
    },
]

# --suite: the tests of the swim, the body and their physics
SUITE = ["tests/test_kernel_vs_reference.py", "tests/test_physics.py", "tests/test_evolved_bodies.py",
         "tests/test_hand_physics.py", "tests/test_float32.py", "tests/test_ring_walk.py",
         "tests/test_morphology.py", "tests/test_device_paths.py", "tests/test_launch_split.py",
         "tests/test_body.py"]


class TargetError(Exception):
    pass


def check_targets(mutants) -> None:
    """Every edit's original text occurs exactly as often as it says (default once), else TargetError."""
    for m in mutants:
        for edit in m["edits"]:
            path, original, count = edit[0], edit[1], (edit[3] if len(edit) > 3 else 1)
            text = (ROOT / path).read_text()
            found = text.count(original)
            if found != count:
                raise TargetError(f"mutant {m['name']}: {path}: the text {original!r} occurs {found} times, "
                                  f"expected {count}; re-target the mutant")


def copy_tree(dest: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".hypothesis", ".pytest_cache")
    for name in COPY:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=ignore)
        else:
            shutil.copy2(src, dest / name)
    with open(dest / "tests" / "conftest.py", "a") as fh:
        fh.write(PROFILE)


# appended to the copy's tests/conftest.py: a failing example is enough, no shrinking (which
# took minutes on a mutant that fails every hypothesis test)
PROFILE = """

from hypothesis import Phase as _Phase, settings as _settings  # added by bench/mutants.py
_settings.register_profile("mutants", phases=[_Phase.explicit, _Phase.reuse, _Phase.generate])
"""


def apply(dest: Path, mutant) -> None:
    for edit in mutant["edits"]:
        path, original, new = dest / edit[0], edit[1], edit[2]
        path.write_text(path.read_text().replace(original, new))


def catcher_files(mutant) -> list[str]:
    return sorted({c.split("::")[0] for c in mutant["catchers"]})


def run_pytest(dest: Path, selection: list[str], log) -> tuple[int, set, set, int]:
    """Run ``selection`` in ``dest``; (exit code, failed test functions, errored ones, tests run)."""
    report = dest / "report.xml"
    env = dict(os.environ, PYTHONPATH=str(dest), PYTHONDONTWRITEBYTECODE="1")
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--hypothesis-seed=0",
           "--hypothesis-profile=mutants", f"--junitxml={report}",
           *selection]
    r = subprocess.run(cmd, cwd=dest, env=env, capture_output=True, text=True)
    log.write(r.stdout[-3000:] + r.stderr[-2000:])
    failed, errored, total = set(), set(), 0
    if report.exists():
        for case in ET.parse(report).getroot().iter("testcase"):
            total += 1
            name = re.sub(r"\[.*$", "", case.get("name", ""))  # the test function, without its parameters
            func = f"{case.get('classname', '').replace('.', '/')}.py::{name}"
            if case.find("failure") is not None:
                failed.add(func)
            elif case.find("error") is not None:
                errored.add(func)
        report.unlink()
    return r.returncode, failed, errored, total


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", metavar="NAME", help="run only these mutants")
    ap.add_argument("--suite", action="store_true", help="run every mutant against SUITE, not its catchers' files")
    ap.add_argument("--no-baseline", action="store_true", help="skip the run of the unmutated tests")
    ap.add_argument("--list", action="store_true", help="check the targets, list the mutants, run nothing")
    args = ap.parse_args()
    mutants = MUTANTS
    if args.only:
        unknown = set(args.only) - {m["name"] for m in MUTANTS}
        if unknown:
            print(f"mutants.py: unknown mutant(s): {', '.join(sorted(unknown))}", file=sys.stderr)
            return 2
        mutants = [m for m in MUTANTS if m["name"] in args.only]
    try:
        check_targets(mutants)
    except TargetError as e:
        print(f"mutants.py: {e}", file=sys.stderr)
        return 2
    if args.list:
        for m in mutants:
            print(f"{m['name']}: {m['what']}\n  caught by: {', '.join(m['catchers'])}")
        return 0

    log = sys.stderr
    out = {"bench": "mutants", "suite": args.suite, "mutants": []}
    ok = True
    with tempfile.TemporaryDirectory(prefix="animat-mutants-") as tmp:
        tmp = Path(tmp)
        if not args.no_baseline:
            base = tmp / "baseline"
            copy_tree(base)
            selection = SUITE if args.suite else sorted({f for m in mutants for f in catcher_files(m)})
            t0 = time.perf_counter()
            print(f"baseline: {' '.join(selection)}", file=log, flush=True)
            rc, failed, errored, total = run_pytest(base, selection, open(os.devnull, "w"))
            out["baseline"] = {"tests": total, "failed": sorted(failed | errored),
                               "seconds": round(time.perf_counter() - t0, 1)}
            if rc != 0 or failed or errored:
                print(f"baseline FAILED: {sorted(failed | errored)} (exit {rc})", file=log)
                out["ok"] = False
                print(json.dumps(out))
                return 1
            shutil.rmtree(base)
        for m in mutants:
            dest = tmp / m["name"]
            copy_tree(dest)
            apply(dest, m)
            selection = SUITE if args.suite else catcher_files(m)
            t0 = time.perf_counter()
            rc, failed, errored, total = run_pytest(dest, selection, open(os.devnull, "w"))
            seconds = round(time.perf_counter() - t0, 1)
            killed = bool(failed or errored)
            missing = sorted(c for c in m["catchers"] if c not in failed | errored)
            row = {"name": m["name"], "killed": killed, "caught_by": sorted(failed), "errored": sorted(errored),
                   "catchers_that_passed": missing, "tests": total, "seconds": seconds}
            out["mutants"].append(row)
            ok &= killed and not missing
            status = "killed" if killed else "SURVIVED"
            print(f"{m['name']}: {status} in {seconds} s by {len(failed)} failing and {len(errored)} erroring "
                  f"test functions of {total} tests" + (f"; listed catchers that passed: {missing}" if missing else ""),
                  file=log, flush=True)
            shutil.rmtree(dest)
    out["survivors"] = [r["name"] for r in out["mutants"] if not r["killed"]]
    out["ok"] = ok
    print(json.dumps(out))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
