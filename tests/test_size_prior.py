"""bench/size_prior.py: every swim is counted once, in its size's bin, and the guard's verdicts are the guard's."""

from __future__ import annotations

import numpy as np

from animat_cl import Config
from animat_cl.synthetic import blob_body
from helpers import load_bench

SHORT = {"swim": {"t_sim": 16.0}}


def test_blobs_are_counted_once_in_their_bins(make_evaluator):
    bench = load_bench("size_prior")
    ev = make_evaluator(Config().replace(**SHORT))
    sizes, per = [12, 24, 64], 3
    cells, dist, (folded, unconverged) = bench.from_blobs(ev, sizes, per, 2.5, np.random.default_rng(0))
    assert len(cells) + folded + unconverged == len(sizes) * per
    assert set(cells.tolist()) <= set(sizes) and np.isfinite(dist).all()
    rows = bench.binned(cells, dist)
    assert sum(r["swam"] for r in rows) == len(cells)
    for size in sizes:  # 12 in 10-14, 24 in 20-29, 64 in 50-79: each size its own bin
        (row,) = [r for r in rows if r["cells"][0] <= size <= r["cells"][1]]
        assert row["swam"] == int((cells == size).sum())
        if row["swam"]:
            assert row["max"] == round(float(dist[cells == size].max()), 2)


def test_kept_leaves_out_a_folded_and_an_unconverged_swim(make_evaluator):
    bench = load_bench("size_prior")
    ev = make_evaluator(Config().replace(**SHORT))
    rng = np.random.default_rng(1)
    bodies = [blob_body(rng, 20, 6, muscles="ring") for _ in range(3)]
    res = ev.evaluate(bodies)
    dist = res.distance.copy()
    dist[2] *= 1.5  # far from its dt / 2 swim: not converged by the guard's rule
    ok, folded, unconverged = bench.kept(ev, bodies, dist, np.array([-1, 40, -1]))  # body 1 folded at frame 40
    assert ok.tolist() == [True, False, False] and (folded, unconverged) == (1, 1)
