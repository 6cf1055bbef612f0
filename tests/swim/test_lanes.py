"""Lane groups (kernels/lanes.h, animat_cl/swim/lanes.py) against the one-body code.

A lane does the one-body code's operations in the same order, so every
result must be bit for bit the same, in float32 as in float64: distances,
step counts, divergence and fold frames.  The bodies are an evolved body of
the reference run and a synthetic swimmer, each as a set of near-clones that
share its spring and ring tables but differ in everything a lane keeps of its
own (positions, hence rest lengths; CPG states, links and phase delays), one
of them made to blow up mid-swim, plus bodies with other tables (one-body
units in the same launch).
"""

from __future__ import annotations

import numpy as np
import pytest

from animat_cl import Body
from animat_cl.config import ConfigError
from animat_cl.swim import lanes
from animat_cl.swim.pack import pack
from animat_cl.swim.synthetic import blob_body

from helpers import config_with
from test_evolved_bodies import load_evolved

T_SIM = 24.0   # 300 steps at dt 0.08: long enough to blow up the crushed clone


def clone(body: Body, rng, phases: bool = False, crush: bool = False) -> Body:
    """``body``'s tables with its own positions, rest lengths, CPG states and links."""
    pos = body.positions + rng.normal(0, 0.02, body.positions.shape)
    k = body.n_cpg
    pairs = np.array([(i, j) for i in range(k) for j in range(k) if i != j]).reshape(-1, 2)
    links = pairs[rng.random(len(pairs)) < 0.6]
    phase = rng.uniform(-np.pi, np.pi, len(links)) if phases else None
    ang = rng.uniform(0, 2 * np.pi, k)
    rest = None
    if crush:  # rest lengths 30x the springs: the body explodes
        d = pos[body.springs[:, 1]] - pos[body.springs[:, 0]]
        rest = 30 * np.hypot(d[:, 0], d[:, 1])
    return Body.from_arrays(pos, body.springs, body.ring, body.cpg_cells, links, phase,
                            np.column_stack([np.cos(ang), np.sin(ang)]), body.muscle_cpg, body.muscle_neuron, rest)


def population(base: Body, width: int, seed: int, phases: bool) -> list[Body]:
    rng = np.random.default_rng(seed)
    group = [clone(base, rng, phases, crush=(i == 2)) for i in range(2 * width + 3)]
    others = [blob_body(rng, 20 + i, 4, muscles="ring") for i in range(3)]
    return group[:width] + others[:2] + group[width:] + others[2:]


def variant(body: Body, rng, phases: bool = False, crush: bool = False) -> Body:
    """A clone of ``body`` with its own tables: one inner spring dropped, its muscles reassigned."""
    b = clone(body, rng, phases, crush)
    ring_pairs = {tuple(sorted(p)) for p in zip(b.ring.tolist(), np.roll(b.ring, -1).tolist())}
    inner = [i for i, p in enumerate(b.springs.tolist()) if tuple(sorted(p)) not in ring_pairs]
    keep = np.ones(b.n_springs, bool)
    keep[rng.choice(inner)] = False
    muscle = rng.permutation(b.muscle_cpg)[keep]
    neuron = rng.integers(0, 2, b.n_springs)[keep]
    return Body.from_arrays(b.positions, b.springs[keep], b.ring, b.cpg_cells, b.cpg_links, b.cpg_phase,
                            b.cpg_state0, muscle, neuron, b.rest_lengths[keep])


def padded_population(base: Body, width: int, seed: int, phases: bool) -> list[Body]:
    """2 width + 2 bodies of ``base``'s cell count, each with its own tables and 4-7 CPGs, one crushed."""
    rng = np.random.default_rng(seed)
    out = [variant(base, rng, phases, crush=(i == 1)) for i in range(2 * width + 2)]
    k = base.n_cpg  # some lanes with fewer CPGs (the same count // 4): their last CPG sits on no muscle
    for i in range(0, len(out), 3):
        b = out[i]
        if k % lanes.CPG_BLOCK:
            drop = k - 1
            links = b.cpg_links[(b.cpg_links != drop).all(axis=1)]
            keep = np.ones(len(b.cpg_links), bool) if b.cpg_phase is None else (b.cpg_links != drop).all(axis=1)
            muscle = np.where(b.muscle_cpg == drop, -1, b.muscle_cpg)
            out[i] = Body.from_arrays(b.positions, b.springs, b.ring, b.cpg_cells[:-1], links, b.cpg_phase[keep],
                                      b.cpg_state0[:-1], muscle, b.muscle_neuron, b.rest_lengths)
    return out + [blob_body(rng, 11, 3, muscles="ring")]


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("integrator", ["rk4", "semi-implicit-euler"])
@pytest.mark.parametrize("width", [4, 8])
@pytest.mark.parametrize("phases", [False, True])
def test_padded_lanes_are_bit_for_bit_the_one_body_code(make_evaluator, bases, precision, integrator, width, phases):
    dt = 0.08 if integrator == "rk4" else 0.02
    swim = {"precision": precision, "integrator": integrator, "dt": dt, "t_sim": T_SIM}
    one = make_evaluator(config_with(swim={**swim, "lanes": 0}))
    many = make_evaluator(config_with(swim={**swim, "lanes": width}))
    if not one.fold_check:
        pytest.skip("the device has no fp64: no in-kernel fold check to compare")
    for name, base in bases.items():
        bodies = padded_population(base, width, seed=hash((name, width, 1)) % 2**31, phases=phases)
        perm, groups = lanes.plan(bodies, width)
        assert [kind for _, kind in groups] == [lanes.UNIT_PADDED] * 2, "two padded groups"
        assert len({bodies[i].n_cpg for i in perm[:2 * width]}) == 2, "lanes of two CPG counts"
        a, b = one.evaluate(bodies, fold_every=5), many.evaluate(bodies, fold_every=5)
        assert a.diverged.any() and not a.diverged.all(), "the crushed body blows up, the others swim"
        assert np.array_equal(a.distance, b.distance, equal_nan=True), name
        assert np.array_equal(a.steps, b.steps) and np.array_equal(a.diverged, b.diverged), name
        assert np.array_equal(a.fold, b.fold), name


@pytest.fixture(scope="module")
def bases():
    evolved = load_evolved()
    name = min(evolved, key=lambda n: evolved[n].n_cells)  # a small evolved body: where lanes pay
    return {"evolved": evolved[name], "synthetic": blob_body(np.random.default_rng(5), 14, 7, muscles="ring")}


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("integrator", ["rk4", "semi-implicit-euler"])
@pytest.mark.parametrize("width", [4, 8])
@pytest.mark.parametrize("phases", [False, True])
def test_lanes_are_bit_for_bit_the_one_body_code(make_evaluator, bases, precision, integrator, width, phases):
    dt = 0.08 if integrator == "rk4" else 0.02
    swim = {"precision": precision, "integrator": integrator, "dt": dt, "t_sim": T_SIM}
    one = make_evaluator(config_with(swim={**swim, "lanes": 0}))
    many = make_evaluator(config_with(swim={**swim, "lanes": width}))
    if not one.fold_check:
        pytest.skip("the device has no fp64: no in-kernel fold check to compare")
    for name, base in bases.items():
        bodies = population(base, width, seed=hash((name, width)) % 2**31, phases=phases)
        perm, groups = lanes.plan(bodies, width, padded=False)
        assert [kind for _, kind in groups] == [lanes.UNIT_CLONES] * 2, "two full groups of clones"
        a, b = one.evaluate(bodies, fold_every=5), many.evaluate(bodies, fold_every=5)
        assert a.diverged.any() and not a.diverged.all(), "the crushed clone blows up, the others swim"
        assert np.array_equal(a.distance, b.distance, equal_nan=True), name
        assert np.array_equal(a.steps, b.steps) and np.array_equal(a.diverged, b.diverged), name
        assert np.array_equal(a.fold, b.fold), name


def test_plan_groups_only_bodies_with_the_same_tables(bases):
    rng = np.random.default_rng(1)
    base = bases["synthetic"]
    other = blob_body(rng, 14, 7, muscles="ring")
    bodies = [clone(base, rng) for _ in range(5)] + [clone(other, rng) for _ in range(4)] + [base]
    perm, groups = lanes.plan(bodies, 4, padded=False)
    assert sorted(perm.tolist()) == list(range(10))
    assert groups == [(0, lanes.UNIT_CLONES), (4, lanes.UNIT_CLONES)]  # 4 of the 6 base-table bodies, all 4 others
    keys = [lanes.table_key(bodies[i]) for i in perm[:8]]
    assert keys[0] == keys[3] and keys[4] == keys[7] and keys[0] != keys[4]
    off, none = lanes.plan(bodies, 0)
    assert off.tolist() == list(range(10)) and none == []  # lanes off: the order as given, no groups
    with pytest.raises(ValueError, match="lane width"):
        lanes.plan(bodies, 3)


def test_units_demote_a_group_whose_tables_differ(bases):
    """table_key is a hash: a group whose packed tables differ after all swims as one-body units."""
    rng = np.random.default_rng(2)
    cfg = config_with()
    same = [clone(bases["synthetic"], rng) for _ in range(4)]
    mixed = same[:3] + [blob_body(rng, 14, 7, muscles="ring")]
    clones = [(0, lanes.UNIT_CLONES)]
    assert lanes.arrange(pack(same, cfg), clones, 4)[1].units.tolist() == [[0, 0, lanes.UNIT_CLONES]]
    one = lanes.UNIT_ONE
    assert lanes.arrange(pack(mixed, cfg), clones, 4)[1].units.tolist() == [[b, b, one] for b in range(4)]


def test_interleave_puts_element_i_of_lane_l_at_i_times_width_plus_l(bases):
    rng = np.random.default_rng(3)
    cfg = config_with()
    bodies = [clone(bases["synthetic"], rng) for _ in range(4)] + [blob_body(rng, 9, 2)]
    batch = pack(bodies, cfg)
    lay, _ = lanes.arrange(batch, [(0, lanes.UNIT_CLONES)], 4)
    n = bodies[0].n_cells
    for lane in range(4):
        mine = batch.state[4 * n * lane:4 * n * (lane + 1)]      # body-major: lane's [px | py | vx | vy]
        assert np.array_equal(lay.state[lane:16 * n:4], mine)
        k = bodies[0].n_cpg
        assert np.array_equal(lay.mat_count[lane:4 * k * k:4], batch.mat_count[k * k * lane:k * k * (lane + 1)])
    tail = slice(16 * n, None)  # the one-body unit after the group is untouched
    assert np.array_equal(lay.state[tail], batch.state[tail])
    assert lay.partner is batch.partner  # the shared tables stay as packed


def test_lanes_config_is_checked():
    with pytest.raises(ConfigError, match="lanes"):
        config_with(swim={"lanes": 3})
    assert config_with(swim={"lanes": 0}).swim.lanes == 0
