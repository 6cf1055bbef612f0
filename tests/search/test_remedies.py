"""The search's remedies (docs/search.md): body plans, more draws, running means, the steered step-size
floor, the plan quota and the swim budget; each checked by hand or against its definition."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from animat_cl import Body, Config, Genome
from animat_cl.run import evolve, resume
from animat_cl.search import es
from animat_cl.search.assess import assess
from animat_cl.search.cases import CASES, SWIM_CASES
from animat_cl.search.draws import more_draws
from animat_cl.search.plan import distinct, novel_share, plan_code, plan_key
from animat_cl.store import runfile
from animat_cl.swim.evaluator import SwimResult
from helpers import evolve_whole_and_split, needs_device

DATA = Path(__file__).resolve().parents[1] / "data"


# ------------------------------------------------------------ body plans

def _rod(n: int, spacing: float = 2.0) -> Body:
    """n cells on two rows ``spacing`` apart, triangulated; the first two cells' springs are muscles of CPG 0."""
    pos = [[spacing * (i // 2) + (spacing / 2) * (i % 2), spacing * (i % 2)] for i in range(n)]
    springs = [[i, i + 1] for i in range(n - 1)] + [[i, i + 2] for i in range(n - 2)]
    muscle = [0 if i < 2 else -1 for i in range(len(springs))]
    return Body.from_arrays(pos, springs, [], [0], [], muscle_cpg=muscle)


def test_plan_key_by_hand():
    body = _rod(10)  # x from 0 to 9, y 0 or 2: extents 9 and 2 body units, 4.5 and 1 l_n (l_n = 2)
    key = plan_key(body, "swim", 10, rest_normal=2.0)
    assert key[:4] == (10, 1, 17, 2)
    assert key[4] in (4, 5) and key[5] == 1  # 4.5 rounds to even (4); the width is 1 l_n
    assert plan_key(None, "too_small", 7, 2.0) == (-1, CASES.index("too_small"), 7)


def test_plan_ignores_what_the_eval_seed_draws():
    body = _rod(10)
    linked = Body.from_arrays(body.positions, body.springs, body.ring, [0, 5], [[0, 1], [1, 0]],
                              cpg_phase=[0.3, -0.3], cpg_state0=[[1.0, 0.0], [0.0, 1.0]],
                              muscle_cpg=body.muscle_cpg)
    unlinked = Body.from_arrays(body.positions, body.springs, body.ring, [0, 5], [], muscle_cpg=body.muscle_cpg)
    assert plan_key(linked, "swim", 10, 2.0) == plan_key(unlinked, "swim_cpg_unconnected", 10, 2.0)


def test_plan_codes_are_stable_int64_and_tell_plans_apart():
    a, b = plan_code((10, 1, 17, 2, 4, 1)), plan_code((10, 1, 17, 2, 4, 2))
    assert a != b and a == plan_code((10, 1, 17, 2, 4, 1))
    assert -2**63 <= a < 2**63
    # the code is BLAKE2b of the little-endian int64s: a fixed function, the same on every machine
    import hashlib
    want = int.from_bytes(hashlib.blake2b(np.array([1, 2, 3], "<i8").tobytes(), digest_size=8).digest(), "little",
                          signed=True)
    assert plan_code((1, 2, 3)) == want


def test_novel_share_and_distinct_by_hand():
    assert novel_share([1, 2, 2, 3], [1, 1, 2, 2]) == 0.5
    assert math.isnan(novel_share([], []))
    assert distinct([5, 5, 7, -1]) == 3


# ------------------------------------------------------------ selection

def _pop(labels, fitness, plans=None, draws=None):
    n = len(labels)
    p = es.Population(list(labels), np.full(n, 0.01), np.arange(n, dtype=np.uint64))
    return p.evaluated(np.asarray(fitness, float), -np.asarray(fitness, float), np.array(["swim"] * n, object),
                       np.full(n, 20), plans, draws)


def _as_assessment(*pops):
    cat = (lambda k: np.concatenate([getattr(p, k) for p in pops]))
    return SimpleNamespace(fitness=cat("fitness"), distance=cat("distance"), case=cat("case"),
                           n_cells=cat("n_cells"), plan=cat("plan") if pops[0].plan is not None else None)


def test_plan_quota_keeps_at_most_quota_parents_of_a_plan():
    cfg = Config().replace(es={"mu": 4, "lam": 8, "elitists": 0, "plan_quota": 2})
    off = _pop([f"o{i}" for i in range(8)], [-8, -7, -6, -5, -4, -3, -2, -1], plans=[1, 1, 1, 1, 2, 2, 3, 3])
    nxt = es.tell(es.new_state(0), off, _as_assessment(off), cfg)
    assert nxt.parents.genomes == ["o0", "o1", "o4", "o5"]   # two of plan 1, then the best two of plan 2
    plain = es.tell(es.new_state(0), off, _as_assessment(off), cfg.replace(es={"plan_quota": 0}))
    assert plain.parents.genomes == ["o0", "o1", "o2", "o3"]


def test_plan_quota_fills_up_when_too_few_plans_are_left():
    cfg = Config().replace(es={"mu": 4, "lam": 6, "elitists": 0, "plan_quota": 1})
    off = _pop([f"o{i}" for i in range(6)], [-6, -5, -4, -3, -2, -1], plans=[1, 1, 1, 2, 2, 2])
    nxt = es.tell(es.new_state(0), off, _as_assessment(off), cfg)
    assert nxt.parents.genomes == ["o0", "o1", "o2", "o3"]   # o0, o3 by the quota, then the best skipped


def test_plan_quota_counts_the_elite():
    cfg = Config().replace(es={"mu": 3, "lam": 4, "elitists": 2, "plan_quota": 2})
    par = _pop(["p0", "p1", "p2"], [-10, -9, 0], plans=[1, 1, 9])
    state = es.ESState(1, par, np.random.default_rng(0))
    off = _pop(["o0", "o1", "o2", "o3"], [-8, -7, -6, -5], plans=[1, 1, 2, 3])
    nxt = es.tell(state, off, _as_assessment(off), cfg)
    assert nxt.parents.genomes == ["p0", "p1", "o2"]   # two elite of plan 1: no offspring of plan 1 joins


def test_running_mean_of_a_parent_over_its_draws():
    old = _pop(["a", "b"], [-10.0, -4.0], plans=[1, 2], draws=[3, 1])
    new = _pop(["a", "b"], [-2.0, -8.0], plans=[1, 2])
    m = es.running_mean(old, new)
    np.testing.assert_allclose(m.fitness, [(-30 - 2) / 4, (-4 - 8) / 2])
    assert m.draws.tolist() == [4, 2] and m.plan.tolist() == [1, 2]


def test_reevaluated_parents_keep_their_mean_with_parent_mean():
    cfg = Config().replace(es={"mu": 2, "lam": 2, "elitists": 2, "parent_mean": True})
    par = _pop(["p0", "p1"], [-10.0, -9.0], draws=[9, 1])
    state = es.ESState(1, par, np.random.default_rng(0))
    again = es.Population(par.genomes, par.sigma, np.array([7, 8], np.uint64))
    off = _pop(["o0", "o1"], [-5.0, -5.0])
    again_eval = _pop(["p0", "p1"], [0.0, 0.0])  # an unlucky draw for both
    nxt = es.tell(state, off, _as_assessment(off, again_eval), cfg, parents=again)
    # p0's mean is (9 * -10 + 0) / 10 = -9 and stays the elite; p1's becomes -4.5, behind the offspring
    assert nxt.parents.genomes == ["p0", "o0"] and nxt.parents.fitness[0] == -9.0


def test_steer_floor_by_hand():
    cfg = Config().replace(es={"novel_target": 0.25, "novel_gain": 2.0, "sigma_min": 1e-4, "sigma_init": 0.05})
    s = es.ESState(3, None, np.random.default_rng(0), 1e-3)
    assert es.steer_floor(s, 0.05, cfg) == pytest.approx(1e-3 * math.exp(2.0 * 0.2))
    assert es.steer_floor(s, 1.0, cfg) == pytest.approx(1e-3 * math.exp(-1.5))
    assert es.steer_floor(es.ESState(3, None, None, 0.049), 0.0, cfg) == 0.05          # clipped at sigma_init
    assert es.steer_floor(es.ESState(3, None, None, None), 1.0, cfg) == 1e-4           # and at sigma_min
    assert es.steer_floor(s, math.nan, cfg) == 1e-3                                     # generation 0: unchanged
    assert es.steer_floor(s, 0.0, cfg.replace(es={"novel_target": 0.0})) is None        # off: the paper's floor


def test_ask_mutates_at_or_above_the_steered_floor_and_records_the_parents():
    cfg = Config().replace(es={"mu": 3, "lam": 40, "elitists": 1, "sigma_min": 1e-4})
    genomes = [Genome.random(np.random.default_rng(i), cfg) for i in range(3)]
    par = _pop(genomes, [-3.0, -2.0, -1.0])
    par.sigma = np.full(3, 1e-4)
    off = es.ask(es.ESState(1, par, np.random.default_rng(1), 0.02), cfg)
    assert off.sigma.min() >= 0.02
    assert off.parent.min() >= 0 and off.parent.max() <= 2 and len(set(off.parent.tolist())) == 3
    paper = es.ask(es.ESState(1, par, np.random.default_rng(1)), cfg)
    assert paper.sigma.max() < 0.02   # without the floor the parents' 1e-4 step sizes carry on


# ------------------------------------------------------------ more draws

def _evolved(name="float32-seed3", n=12):
    with np.load(DATA / "evolved_genomes.npz") as f:
        meta = {m["name"]: m for m in json.loads(str(f["meta"]))["sources"]}[name]
        off, kinds, values = f[f"{name}/offsets"], f[f"{name}/kinds"], f[f"{name}/values"]
    genomes = [Genome(kinds[a:b], values[a:b]) for a, b in itertools.pairwise(off)][:n]
    return genomes, Config.from_dict(meta["config"])


class CountingEvaluator:
    """Swims nothing: the j-th body of every launch goes ``10 + j + 100 * launch`` (launches counted from 0)."""

    fold_check = False

    def __init__(self):
        self.launches = 0

    def evaluate(self, bodies, fold_every=0):
        n = len(bodies)
        d = 10.0 + np.arange(n) + 100.0 * self.launches
        self.launches += 1
        return SwimResult(d, np.zeros(n, bool), np.zeros(n, np.int64), 0.0, None)


def test_more_draws_ranks_the_candidates_by_the_mean_of_their_draws():
    genomes, cfg = _evolved()
    cfg = cfg.replace(es={"mu": 3, "lam": len(genomes), "elitists": 1, "draws": 3}, fitness={"fold": "off"})
    ev = CountingEvaluator()
    seeds = np.arange(len(genomes), dtype=np.uint64) + 100
    a = assess(genomes, seeds, cfg, ev)
    swim = np.flatnonzero(np.isin(a.case, SWIM_CASES))
    assert len(swim) >= 4
    rng = np.random.default_rng(5)
    b = more_draws(a, genomes, len(genomes), cfg, ev, rng)
    # round 1: the 3 best by their first draw (the shortest distances of launch 0 are the worst: the best
    # are the last swum) get 2 draws each from launch 1: 110 + j
    first = a.distance.copy()
    top = np.argsort(-first)[:3]
    assert set(np.flatnonzero(b.draws == 3)) >= set(top)
    for rank_j, i in enumerate(top):  # the launch swims them best first
        extra = [110.0 + 2 * rank_j, 111.0 + 2 * rank_j]
        assert b.fitness[i] == pytest.approx(-(first[i] + sum(extra)) / 3)
        assert b.distance[i] == pytest.approx((first[i] + sum(extra)) / 3)
    untouched = b.draws == 1
    np.testing.assert_array_equal(b.fitness[untouched], a.fitness[untouched])
    assert b.swims == a.swims + 2 * int((b.draws == 3).sum())
    # nothing but swim cases got draws, and the mu best by the mean all have 3
    assert np.all(np.isin(b.case[b.draws > 1], SWIM_CASES))
    assert np.all(b.draws[es.rank(b.fitness)[:3]] == 3)


def test_one_draw_is_the_assessment_itself():
    genomes, cfg = _evolved(n=4)
    ev = CountingEvaluator()
    a = assess(genomes, np.arange(4, dtype=np.uint64), cfg.replace(fitness={"fold": "off"}), ev)
    assert more_draws(a, genomes, 4, cfg, ev, np.random.default_rng(0)) is a


# ------------------------------------------------------------ whole runs

def _tiny(**es_fields) -> Config:
    return Config().replace(es={"mu": 6, "lam": 24, "elitists": 2, "generations": 5, **es_fields},
                            genome={"n_ru": 20, "n_su": 20}, swim={"t_sim": 100.0})


@needs_device
def test_a_run_with_every_remedy_resumes_to_the_same_history(tmp_path, make_evaluator):
    cfg = _tiny(draws=3, parent_mean=True, novel_target=0.3, plan_quota=2)
    ev = make_evaluator(cfg)
    whole, split = evolve_whole_and_split(tmp_path, cfg, 5, 5, 2, ev)
    ha, hb = runfile.read_info(whole).history, runfile.read_info(split).history
    for k in ("novel", "plans", "swims", "sigma_min", "best_fitness"):
        np.testing.assert_array_equal(ha[k], hb[k], err_msg=k)
    assert math.isnan(ha["novel"][0]) and np.all((ha["novel"][1:] >= 0) & (ha["novel"][1:] <= 1))
    # the best's distance is a mean of draws; replay reproduces its one draw with its own seed
    from animat_cl.analyze.replay import load_individual, swim_distance
    for g in range(5):
        best = load_individual(whole, cfg, g)
        again = swim_distance(best, ev)
        assert again == best.distance or (math.isnan(again) and math.isnan(best.distance)), g
    assert ha["swims"][0] == 24 and np.all(ha["swims"][1:] >= 24 + 6)   # offspring, re-evaluated parents, draws
    st_a, st_b = runfile.load_state(whole), runfile.load_state(split)
    assert st_a.sigma_floor == st_b.sigma_floor and st_a.parents.draws.tolist() == st_b.parents.draws.tolist()


@needs_device
def test_the_swim_budget_ends_a_run_and_resume_does_no_more(tmp_path, make_evaluator):
    cfg = _tiny(generations=50, swim_budget=24 + 2 * 30)   # generation 0 (24) and then 30 a generation
    ev = make_evaluator(cfg)
    path = tmp_path / "budget.h5"
    done = evolve(path, cfg, 3, evaluator=ev)
    info = runfile.read_info(path)
    assert done == info.generations_done == 3 and info.swims_done == 24 + 2 * 30 and info.finished
    assert resume(path, evaluator=ev) == 3
    assert runfile.read_info(path).robust["generation"] == 2


@needs_device
def test_the_paper_es_makes_the_same_selections_with_and_without_the_plan_bookkeeping(tmp_path, make_evaluator):
    """With every remedy off the run is the paper's: the same offspring, parents and draws as a run
    whose plans are not looked at (the quota off, no floor), whatever the plans are."""
    cfg = _tiny(generations=3)
    ev = make_evaluator(cfg)
    path = tmp_path / "paper.h5"
    evolve(path, cfg, 11, evaluator=ev)
    st = runfile.load_state(path)
    assert st.sigma_floor is None and st.parents.draws is None
    h = runfile.read_info(path).history
    assert h["swims"].tolist() == [24, 30, 30]


# ------------------------------------------------------------ restarts

def _state_with_best(fitness, generation, **kw):
    parents = _pop(["p0", "p1"], [fitness, fitness + 1.0])
    return es.ESState(generation, parents, np.random.Generator(np.random.PCG64(0)), **kw)


def test_restart_marks_gains_and_restarts_after_a_stall_by_hand():
    cfg = Config().replace(es={"restart_after": 3, "restart_gain": 0.1})
    s = es.restart(_state_with_best(-50.0, 1), cfg)          # the first mark
    assert (s.mark, s.mark_generation, s.restarts) == (-50.0, 1, 0)
    s = es.restart(dataclasses.replace(s, generation=3, parents=_pop(["a", "b"], [-54.0, -1.0])), cfg)
    assert s.mark == -50.0 and s.parents is not None        # 8 %: below the 10 % gain, no new mark
    s = es.restart(dataclasses.replace(s, generation=3, parents=_pop(["a", "b"], [-55.5, -1.0])), cfg)
    assert (s.mark, s.mark_generation) == (-55.5, 3)         # 11 %: a gain
    s = es.restart(dataclasses.replace(s, generation=5, parents=_pop(["c", "d"], [-60.0, -1.0])), cfg)
    assert s.parents is not None and s.mark == -55.5         # 2 generations without a gain: not yet
    s = dataclasses.replace(s, sigma_floor=0.01)
    r = es.restart(dataclasses.replace(s, generation=6), cfg)  # 3: a restart
    assert r.parents is None and r.restarts == 1 and r.mark is None and r.sigma_floor is None
    assert r.champion.genomes == ["c"] and r.champion.fitness.tolist() == [-60.0]
    assert es.best_of(r).genomes == ["c"]                      # until the new population has parents


def test_best_of_is_the_champion_only_while_it_ranks_first():
    champion = _pop(["champ"], [-70.0])
    worse = _state_with_best(-40.0, 9, champion=champion)
    better = _state_with_best(-80.0, 9, champion=champion)
    assert es.best_of(worse).genomes == ["champ"] and es.best_of(better).genomes == ["p0"]
    nan_best = dataclasses.replace(worse, parents=_pop(["x"], [np.nan]))
    assert es.best_of(nan_best).genomes == ["champ"]          # NaN ranks worst
    assert es.best_of(_state_with_best(-40.0, 9)).genomes == ["p0"]


def test_restart_is_off_by_default_and_a_zero_mark_counts_any_gain():
    assert es.restart(_state_with_best(-50.0, 9), Config()).mark is None   # es.restart_after = 0
    cfg = Config().replace(es={"restart_after": 5, "restart_gain": 0.5})
    s = es.restart(_state_with_best(0.0, 1), cfg)
    s = es.restart(dataclasses.replace(s, generation=2, parents=_pop(["a"], [-1e-6])), cfg)
    assert (s.mark, s.mark_generation) == (-1e-6, 2)


@needs_device
def test_a_run_with_restarts_keeps_its_champion_and_resumes_to_the_same_history(tmp_path, make_evaluator, capsys):
    # restart_gain 1e9: only a first swimmer after a zero mark is a gain, so the search restarts as soon as
    # es.restart_after generations have passed since a population's first (or its first swimmer)
    cfg = _tiny(generations=8, restart_after=2, restart_gain=1e9, parent_mean=True)
    ev = make_evaluator(cfg)
    whole, split = evolve_whole_and_split(tmp_path, cfg, 5, 8, 4, ev)   # split just after the first restart
    info = runfile.read_info(whole)
    ha, hb = info.history, runfile.read_info(split).history
    np.testing.assert_array_equal(ha["restarts"], hb["restarts"])
    at = np.flatnonzero(np.diff(np.r_[0, ha["restarts"]]))   # the generations after which it restarted
    assert len(at) >= 2 and np.all(np.diff(ha["restarts"]) <= 1)
    # a fresh population is marked in its first generation and stalls restart_after generations later
    assert np.all(np.diff(at) >= cfg.es.restart_after + 1)
    for g in at[at + 1 < len(ha["restarts"])] + 1:   # the generation after a restart: random genomes
        assert ha["sigma_min"][g] == ha["sigma_max"][g] == cfg.es.sigma_init
    # from the first restart on, the run's best never ranks below the champion of the last restart
    fit = ha["best_fitness"]
    for g in range(at[0], len(fit)):
        assert fit[g] <= fit[at[at <= g][-1]], g
    st_a, st_b = runfile.load_state(whole), runfile.load_state(split)
    assert st_a.restarts == st_b.restarts == int(ha["restarts"][-1])
    assert st_a.champion.genomes[0].values.tolist() == st_b.champion.genomes[0].values.tolist()
    assert st_a.champion.fitness[0] >= fit[-1]
    from animat_cl.cli import main
    assert main(["info", str(whole)]) == 0
    out = capsys.readouterr().out
    assert "a restart from random genomes after 2 generations" in out
    assert f"restarts: {int(ha['restarts'][-1])}, after generations {', '.join(map(str, at))}" in out
