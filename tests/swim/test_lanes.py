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

import shutil
import warnings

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
        perm, grouped = lanes.plan(bodies, width)
        assert grouped == 3 * width, "two full groups of clones and one of 3 clones with repeats; 3 one-body units"
        assert len(perm) == len(bodies) + width - 3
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
    perm, grouped = lanes.plan(bodies, 4)
    # 4 of the 6 base-table bodies; their last 2 (4 and 9) with 2 repeats; the 4 others (5-8), in first-member order
    assert grouped == 12 and perm.tolist() == [0, 1, 2, 3, 4, 9, 9, 9, 5, 6, 7, 8]
    keys = [lanes.table_key(bodies[i]) for i in perm[:grouped]]
    assert all(keys[g] == keys[g + j] for g in (0, 4, 8) for j in range(4)) and keys[0] != keys[8]
    assert lanes.first_places(perm).tolist() == [0, 1, 2, 3, 4, 8, 9, 10, 11, 5]
    _, grouped8 = lanes.plan(bodies, 8)
    assert grouped8 == 16  # 6 and 4 bodies: each at least 3 of 8 lanes, each a group with repeats
    _, none = lanes.plan(bodies[:2] + bodies[5:7], 8)
    assert none == 0  # 2 and 2: one body per work-item
    big = blob_body(rng, 130, 7, muscles="ring")
    assert lanes.partial_min(big.n_cells, 8) == 5 and lanes.partial_min(base.n_cells, 8) == 3
    four = [clone(big, rng) for _ in range(4)]
    assert lanes.plan(four, 8)[1] == 0 and lanes.plan(four + [clone(big, rng)], 8)[1] == 8  # big bodies: 5 of 8
    off, none = lanes.plan(bodies, 0)
    assert off.tolist() == list(range(10)) and none == 0  # lanes off: the order as given, no groups
    with pytest.raises(ValueError, match="lane width"):
        lanes.plan(bodies, 3)


def test_units_demote_a_group_whose_tables_differ(bases):
    """table_key is a hash: a group whose packed tables differ after all swims as one-body units."""
    rng = np.random.default_rng(2)
    cfg = config_with()
    same = [clone(bases["synthetic"], rng) for _ in range(4)]
    mixed = same[:3] + [blob_body(rng, 14, 7, muscles="ring")]
    assert lanes.units(pack(same, cfg), 4, 4).tolist() == [[0, 4]]
    assert lanes.units(pack(mixed, cfg), 4, 4).tolist() == [[0, 1], [1, 1], [2, 1], [3, 1]]


def test_interleave_puts_element_i_of_lane_l_at_i_times_width_plus_l(bases):
    rng = np.random.default_rng(3)
    cfg = config_with()
    bodies = [clone(bases["synthetic"], rng) for _ in range(4)] + [blob_body(rng, 9, 2)]
    batch = pack(bodies, cfg)
    table = lanes.units(batch, 4, 4)
    lay = lanes.interleave(batch, table, 4)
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


def test_the_portable_lane_path_is_bit_for_bit_the_one_body_code(device, bases, monkeypatch):
    """Off PoCL the lanes use only standard OpenCL C (vloadN, convert_*, the vector sqrt, all()):
    built here as for another device, still every lane's result bit for bit.  In float32: PoCL 3.0
    cannot build the portable float64 program reliably (test_device_paths.gpu_style)."""
    from test_device_paths import gpu_style

    label, dev = device
    precision = "float32"
    swim = {"precision": precision, "t_sim": T_SIM}
    one, _ = gpu_style(config_with(swim={**swim, "lanes": 0}), dev, monkeypatch)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        many, options = gpu_style(config_with(swim={**swim, "lanes": 8}), dev, monkeypatch)
    assert not any("did not build" in str(w.message) for w in caught)
    assert "-DANIMAT_BUILTIN_MATH" not in options and "-DVW=8" in options and many.lanes == 8
    bodies = population(bases["synthetic"], 8, seed=11, phases=False)
    a, b = one.evaluate(bodies), many.evaluate(bodies)
    assert a.diverged.any() and not a.diverged.all()
    assert np.array_equal(a.distance, b.distance, equal_nan=True)
    assert np.array_equal(a.steps, b.steps) and np.array_equal(a.diverged, b.diverged)


def test_a_lane_kernel_that_does_not_build_falls_back_to_one_body_per_work_item(device, bases, tmp_path):
    """swim.lanes is a speed setting: a compiler that cannot build the lanes gets the one-body kernel, said."""
    from animat_cl import Evaluator
    from animat_cl.swim.device import kernel_dir

    label, dev = device
    broken = tmp_path / "kernels"
    shutil.copytree(kernel_dir(), broken)
    (broken / "vector.h").write_text('#error "this compiler has no lanes"\n')
    cfg = config_with(swim={"precision": "float32", "t_sim": T_SIM, "lanes": 8})
    with pytest.warns(RuntimeWarning, match="did not build, so bodies swim one per work-item"):
        ev = Evaluator(cfg, device=dev, kernels=broken)
    assert ev.lanes == 0 and "-DVW=8" not in ev.build_options()
    bodies = population(bases["synthetic"], 4, seed=3, phases=False)
    ref = Evaluator(cfg.replace(swim={"lanes": 0}), device=dev)
    assert np.array_equal(ev.evaluate(bodies).distance, ref.evaluate(bodies).distance, equal_nan=True)
