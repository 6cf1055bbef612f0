"""results/search/map_finish.py, the map experiment's table and figures, on tiny MAP-Elites runs.

The experiment's runs take many sittings; this script turns them into the
table, the maps and the galleries of docs/search.md, so it runs here on two
tiny runs, against a search table.json written by hand.
"""

from __future__ import annotations

import json

import numpy as np

from animat_cl.analyze.archive import archive_map
from animat_cl.analyze.replay import archive_of
from animat_cl.run import evolve
from animat_cl.sweep.spec import load_spec, plan
from helpers import load_script

SPEC = """seeds = [3, 4]
[base.es]
mu = 6
lam = 24
elitists = 2
generations = 3
[base.genome]
n_ru = 20
n_su = 20
[base.swim]
t_sim = 60.0
[base.search]
algorithm = "map-elites"
reevaluate = 3
[grid]
"search.objective_draws" = [2]
"""


def load_map_finish():
    return load_script("results/search/map_finish.py", "map_finish")


def es_row(seed, last):
    return {"seed": seed, "mean": [None, None, last]}


def test_map_finish_tables_the_archives_against_the_best_es_arm(tmp_path, make_evaluator):
    spec_path = tmp_path / "map.toml"
    spec_path.write_text(SPEC)
    runs = plan(load_spec(spec_path))
    (tmp_path / "map").mkdir()
    ev = make_evaluator(runs[0].config)
    for run in runs:
        evolve(tmp_path / "map" / run.filename, run.config, run.seed, evaluator=ev)
    # seed 3: an arm beats the paper ES; seed 4: the paper ES is best, out of any tiny run's reach
    es = tmp_path / "table.json"
    es.write_text(json.dumps({"budgets": [1, 2, 3], "paper_es": [es_row(3, 0.5), es_row(4, 1e6)],
                              "arms": {"es.draws=4": [es_row(3, 0.75), es_row(4, None)]}}))
    out = tmp_path / "out"
    mod = load_map_finish()
    assert mod.main(["--spec", str(spec_path), "--es", str(es), "--out", str(out), "--seeds", "3",
                     "--threshold", "0"]) == 0
    data = json.loads((out / "table.json").read_text())
    rows = {r["seed"]: r for r in data["arms"]["search.objective_draws=2"]}
    assert (rows[3]["best_es"], rows[3]["best_es_arm"]) == (0.75, "es.draws=4")
    assert (rows[4]["best_es"], rows[4]["best_es_arm"]) == (1e6, "paper ES")
    cfg = runs[0].config
    n_grid = cfg.search.cell_bins * cfg.search.elongation_bins
    for run in runs:
        path = tmp_path / "map" / run.filename
        r, elites = rows[run.seed], archive_of(path)
        assert r["coverage"] == len(elites.cell) / n_grid and r["elites"] == len(elites.cell) > 0
        means = archive_map(path, 3, evaluator=ev).means  # the same seeds: the same means, independently
        assert r["best_mean"] == np.nanmax(means)
        assert r["cells_at_threshold"] == int(np.sum(np.nan_to_num(means, nan=-1) >= 0))
        assert r["fins_checked"] == max(r["cells_at_threshold"], 1)
        assert all(f["rear_flare"] >= mod.FIN_RATIO for f in r["tail_fins"])
        for kind in ("archive", "gallery"):
            assert (out / f"{run.name}-{kind}.png").stat().st_size > 0
    assert (out / "qd.png").is_file()
    assert mod.arm_summary(list(rows.values()))["reaches_es"] == int(rows[3]["best_mean"] >= 0.75)
    md = (out / "table.md").read_text()
    assert "| search.objective_draws=2 | 3 |" in md and "1e+06" not in md and "1000000.0 (paper ES)" in md


def test_map_finish_without_runs_is_a_clear_error(tmp_path, capsys):
    spec_path = tmp_path / "map.toml"
    spec_path.write_text(SPEC)
    mod = load_map_finish()
    try:
        mod.main(["--spec", str(spec_path), "--out", str(tmp_path / "out")])
    except SystemExit as e:
        assert e.code == 2
    else:
        raise AssertionError("no error without run files")
    assert "no run files" in capsys.readouterr().err
