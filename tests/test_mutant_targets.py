"""bench/mutants.py stays aimed: its planted bugs still find their text, and their catchers exist.

The mutation check is slow (minutes per mutant), so it is run by hand, not
in CI; this fast test keeps it runnable.  A refactor that moves the text a
mutant edits (as the split of kernels/swim.cl into forces.cl and cpg.cl
did, and a rename in batch.py did before, unnoticed) fails here and names
the mutant to re-target, instead of surfacing the next time someone runs
the bench.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest
from helpers import load_bench

ROOT = Path(__file__).resolve().parents[1]


def load_mutants():
    bench = str(ROOT / "bench")
    sys.path.insert(0, bench)  # as when run as a script: mutant_list.py beside it
    try:
        mod = load_bench("mutants")
    finally:
        sys.path.remove(bench)  # bench/ has generation.py, swim.py, ...: keep them out of other tests' imports
    return mod


def test_every_mutant_finds_its_text():
    mod = load_mutants()
    mod.check_targets(mod.MUTANTS)  # raises TargetError naming the mutant


def test_check_targets_refuses_a_stale_mutant():
    mod = load_mutants()
    stale = [{"name": "stale", "edits": [("kernels/swim.cl", "text that is in no kernel", "x")]}]
    with pytest.raises(mod.TargetError, match="stale"):
        mod.check_targets(stale)


def test_every_listed_catcher_is_a_test_function():
    mod = load_mutants()
    names = {m["name"] for m in mod.MUTANTS}
    assert len(names) == len(mod.MUTANTS), "mutant names must be unique"
    for m in mod.MUTANTS:
        assert m["catchers"], f"mutant {m['name']} lists no catcher"
        assert all(e[1] != e[2] for e in m["edits"]), f"mutant {m['name']} has an edit that changes nothing"
        for catcher in m["catchers"]:
            path, func = catcher.split("::")
            tree = ast.parse((ROOT / path).read_text())
            defined = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
            assert func in defined, f"mutant {m['name']}: {catcher} does not exist"
    for f in mod.SUITE:
        assert (ROOT / f).is_file(), f"SUITE lists {f}, which does not exist"
