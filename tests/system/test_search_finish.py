"""results/search/finish.py, the search experiment's table at equal swim budgets, on tiny runs.

The experiment's runs take many sittings; this script turns them into the
table and figure of docs/search.md, so it runs here on tiny ones: two
"paper ES" runs and a one-arm sweep with 2 draws per candidate, compared at
budgets of 40 and 60 draws.
"""

from __future__ import annotations

import json

import numpy as np

from animat_cl import Config
from animat_cl.analyze.progress import budget_generations
from animat_cl.run import evolve
from animat_cl.store import runfile
from animat_cl.sweep.spec import load_spec, plan
from helpers import load_script

TINY = {"es": {"mu": 3, "lam": 8, "generations": 6}, "swim": {"t_sim": 8.0}, "dev": {"steps": 7}}


def load_finish():
    return load_script("results/search/finish.py", "search_finish")


def test_finish_tables_the_runs_at_equal_budgets(tmp_path, make_evaluator):
    base = Config().replace(**TINY)
    ev = make_evaluator(base)
    paper = tmp_path / "paper"
    paper.mkdir()
    for s in (1, 2):
        evolve(paper / f"seed{s}.h5", base, s, evaluator=ev)
    spec_path = tmp_path / "search.toml"
    spec_path.write_text('seeds = [1, 2]\n[base.es]\nmu = 3\nlam = 8\ngenerations = 6\ndraws = 2\n'
                         '[base.swim]\nt_sim = 8.0\n[base.dev]\nsteps = 7\n[grid]\n"es.parent_mean" = [true]\n')
    second = tmp_path / "restart.toml"  # a second spec's arm, its runs in its own folder (seed 2 not made)
    second.write_text(spec_path.read_text().replace('"es.parent_mean" = [true]', '"es.restart_after" = [2]'))
    for sp in (spec_path, second):
        (tmp_path / sp.stem).mkdir()
        for run in plan(load_spec(sp))[: 2 if sp == spec_path else 1]:
            evolve(tmp_path / sp.stem / run.filename, run.config, run.seed, evaluator=ev)
    out = tmp_path / "figures"
    assert load_finish().main(["--spec", str(spec_path), "--spec", str(second), "--paper", str(paper),
                               "--out", str(out), "--seeds", "3", "--budgets", "40,60"]) == 0
    data = json.loads((out / "table.json").read_text())
    assert {k: [r["seed"] for r in v] for k, v in data["arms"].items()} == {"es.parent_mean=true": [1, 2],
                                                                           "es.restart_after=2": [1]}
    for row in data["paper_es"]:
        # 8 draws in generation 0, then 8 + 3 re-evaluated parents: cumulative 8, 19, 30, 41, 52, 63
        assert row["generations"] == [2, 4]
    for rows in data["arms"].values():
        for row in rows:
            info = runfile.read_info(row["run"])
            assert row["generations"] == budget_generations(info, (40, 60))
            assert row["generations"][0] is not None and row["mean"][0] > 0
            assert row["swims"] == int(np.sum(info.history["swims"]))
            for g, m in zip(row["generations"], row["mean"]):
                assert (g is None) == (m is None)
    md = (out / "table.md").read_text()
    assert "| paper ES | 1 | 2 / 4 |" in md and "es.parent_mean=true" in md
    assert (out / "budget.png").stat().st_size > 0
