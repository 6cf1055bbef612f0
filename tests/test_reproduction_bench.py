"""bench/reproduction.py's tail-fin share of the sampled bests, on lattice bodies whose flares are known by hand."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from test_tailfin import FISH, ROD, arc, lattice
from helpers import load_bench


def body(positions):
    return SimpleNamespace(positions=positions, n_cells=len(positions))


def test_fin_end_share_counts_the_fish_only():
    # a rod (flare 1 at both ends), a fish (7/3 at its tail), a bent rod (no fin along its midline),
    # and a generation without a body: one of four has a fin-like end
    gens = [0, 5, 10, 15]
    bodies = [body(lattice(ROD)), body(lattice(FISH)), body(arc(ROD, 6.0)), None]
    out = load_bench("reproduction").fin_ends(gens, bodies)
    assert out["fin_end_share"] == pytest.approx(0.25)
    assert out["largest_end_flare"] == pytest.approx(7 / 3, abs=0.005) and out["largest_end_flare_generation"] == 5


def test_fin_end_share_without_any_body():
    out = load_bench("reproduction").fin_ends([0, 1], [None, body(np.zeros((1, 2)))])
    assert out == {"fin_end_share": 0.0, "largest_end_flare": None, "largest_end_flare_generation": None}
