"""analyze.progress: the generations a run reaches at equal swim budgets (docs/search.md, "The experiment")."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from animat_cl import Config
from animat_cl.analyze.progress import budget_generations, paper_swims


def info(swims=None, generations=None, config=None):
    config = config or Config()
    history = {} if swims is None else {"swims": np.asarray(swims)}
    n = len(swims) if swims is not None else generations
    return SimpleNamespace(config=config, history=history, generations_done=n)


def test_paper_swims_by_hand():
    s = paper_swims(Config(), 300)
    assert s[0] == 300 and s[1] == 645 and s[99] == 34_455 and s[199] == 68_955 and s[299] == 103_455
    no_re = Config().replace(es={"reevaluate": False})
    assert paper_swims(no_re, 3).tolist() == [300, 600, 900]


def test_budget_generations_of_a_paper_file_are_99_199_299():
    assert budget_generations(info(generations=1000), (34_455, 68_955, 103_455)) == [99, 199, 299]


def test_budget_generations_from_stored_draws():
    run = info([500, 500, 600, 400, 500])            # cumulative 500, 1000, 1600, 2000, 2500
    assert budget_generations(run, (999, 1000, 1999, 2500)) == [0, 1, 2, 4]
    assert budget_generations(run, (2600,)) == [None]  # not spent yet: the run goes on
    assert budget_generations(run, (0,)) == [None]  # spent, but no generation within it


def test_a_run_ended_by_its_swim_budget_is_compared_at_the_generation_within_it():
    """A run stops at the first generation that reaches es.swim_budget: the one before is within it."""
    ended = info([500, 500, 700], config=Config().replace(es={"swim_budget": 1600}))
    assert budget_generations(ended, (1600,)) == [1]
    with pytest.raises(ValueError, match="negative"):
        budget_generations(ended, (-1,))
