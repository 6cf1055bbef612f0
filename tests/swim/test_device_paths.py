"""The launch path of non-CPU devices, exercised on whatever device is here.

On a GPU the evaluator leaves the work-group size to the driver (``None``)
and builds without ``ANIMAT_BUILTIN_MATH`` (PoCL-only builtins), so the
kernel's plain ``sqrt``/``fabs`` and the driver-chosen work-groups are used.
CI machines have only PoCL's CPU device, where neither happens by itself:
these tests build and launch that way on every device the suite runs on
(and every other kernel test runs on a GPU too, where one is present).
"""

from __future__ import annotations

import numpy as np
import pytest

import animat_cl.swim.evaluator as evaluator_module
from animat_cl import Evaluator

from helpers import body_size, config_with

SCHEMES = (("rk4", 0.08), ("semi-implicit-euler", 0.02))


def gpu_style(cfg, dev, monkeypatch) -> tuple[Evaluator, list]:
    """An evaluator built and launched as for a non-PoCL, non-CPU device, and the options it was built with.

    In float64 without lanes: PoCL 3.0 compiles the portable float64 lane kernel (the one other devices
    build) for minutes and gigabytes at a work-group size above 1, or leaves its kernel out; PoCL itself
    swims its own lanes, and test_lanes.py holds the portable ones to the one-body code in float32."""
    if cfg.swim.precision == "float64" and "Portable Computing Language" in dev.platform.name:
        cfg = cfg.replace(swim={"lanes": 0})
    with monkeypatch.context() as m:
        m.setattr(evaluator_module, "POCL_PLATFORM", "no platform has this name")
        ev = Evaluator(cfg, device=dev)
        options = ev.build_options()
    ev.is_cpu = False
    return ev, options


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("integrator,dt", SCHEMES, ids=[s[0] for s in SCHEMES])
def test_non_cpu_launch_path_matches_the_reference(device, make_evaluator, reference, small_bodies, blob_random,
                                                   swimmer, monkeypatch, integrator, dt, precision):
    label, dev = device
    cfg = config_with(swim=dict(dt=dt, t_sim=200 * dt, integrator=integrator, precision=precision))
    cpu_style = make_evaluator(cfg)  # the normal path on this device (skips without fp64)
    ev, options = gpu_style(cfg, dev, monkeypatch)
    assert "-DANIMAT_BUILTIN_MATH" not in options
    bodies = [blob_random, small_bodies["hanging"], swimmer, small_bodies["bowtie"], small_bodies["blob80-random"],
              small_bodies["single-cell"], small_bodies["blob30-ring"]]  # 7: no power of two
    res = ev.evaluate(bodies)
    assert not res.diverged.any() and (res.steps == cfg.swim.n_steps).all()
    ref64 = cfg.replace(swim={"precision": "float64"})
    tol = 1e-9 if precision == "float64" else 2e-4
    for i, body in enumerate(bodies):
        d_ref = reference(body, ref64)[0]
        assert abs(res.distance[i] - d_ref) <= tol * max(d_ref, 1e-3 * body_size(body)), i
    # the two launch paths agree with each other to round-off of the precision
    base = cpu_style.evaluate(bodies).distance
    close = 1e-12 if precision == "float64" else 1e-5
    np.testing.assert_allclose(res.distance, base, rtol=close, atol=close * 1e-3)
    tr = ev.simulate(swimmer, record_every=50)
    np.testing.assert_allclose(tr.positions, cpu_style.simulate(swimmer, record_every=50).positions, rtol=0,
                               atol=(1e-12 if precision == "float64" else 1e-5) * body_size(swimmer))


def test_builtin_math_is_only_for_pocl(device, monkeypatch):
    label, dev = device
    ev = Evaluator(config_with(swim=dict(dt=0.08, t_sim=0.8)), device=dev)
    pocl = dev.platform.name == evaluator_module.POCL_PLATFORM
    assert ("-DANIMAT_BUILTIN_MATH" in ev.build_options()) == pocl
    assert "-DANIMAT_BUILTIN_MATH" not in gpu_style(ev.config, dev, monkeypatch)[1]
