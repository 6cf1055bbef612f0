"""Body builders and small helpers shared by the tests (imported by conftest)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from animat_cl import Body, DIE, DIV, Genome, NEURON, OTHER, RU, TF


def config_with(base=None, **sections):
    """``Config`` with some fields changed: ``config_with(swim={"dt": 0.02})``.

    The base is today's defaults in float64 (``F64``), not the float32 default:
    the kernel tests hold the kernel to the float64 numpy reference at
    round-off; float32 has its own tests and tolerances (test_float32.py,
    the ``precision`` cases of test_kernel_vs_reference.py).
    """
    base = base or F64()
    return base.replace(**sections) if sections else base


def F64():
    """Today's default config with the swim in float64 (the precision the kernel tests check to round-off)."""
    from animat_cl import Config

    return Config().replace(swim={"precision": "float64"})


def hanging_body() -> Body:
    """A triangle 0-1-2 with a tail cell 3 hanging on the single spring (1, 3).

    Counter-clockwise outer walk: 0 -> 1 -> 3 -> 1 -> 2, so ring entry 2 (cell
    3) has the same cell (1) before and after it: its tangent must be
    perpendicular to the spring.  Cell 1 appears twice.
    """
    pos = [[0.0, 0.0], [2.0, 0.0], [1.0, 1.7], [4.0, 0.3]]
    springs = [[0, 1], [1, 2], [2, 0], [1, 3]]
    return Body.from_arrays(pos, springs, [0, 1, 3, 1, 2], [0], [], cpg_state0=[[1.0, 0.0]],
                            muscle_cpg=[-1, 0, -1, 0], muscle_neuron=[0, 1, 0, 0])


def bowtie_body() -> Body:
    """Two triangles sharing cell 0 (a pinch): cell 0 is twice in the ring, not hanging."""
    pos = [[0.0, 0.0], [-2.0, -1.0], [-2.0, 1.2], [2.0, -1.0], [2.1, 1.0]]
    springs = [[0, 1], [1, 2], [2, 0], [0, 3], [3, 4], [4, 0]]
    return Body.from_arrays(pos, springs, [1, 0, 3, 4, 0, 2], [1, 4], [[0, 1], [1, 0]],
                            cpg_phase=[0.4, -0.4], cpg_state0=[[1.0, 0.0], [0.0, 1.0]],
                            muscle_cpg=[0, -1, 0, 1, -1, 1], muscle_neuron=[0, 0, 1, 1, 0, 0])


def hub_body(n_spokes: int = 96, seed: int = 0) -> Body:
    """A jittered wheel: one hub cell with ``n_spokes`` muscle spokes to a rim.

    The hub's degree makes its fastest mode (and its dashpots) far stiffer than
    in a lattice body: an explicit step that is stable for a blob blows this up
    (semi-implicit Euler at dt = 0.02 diverges for 96 spokes, is fine for 64).
    The jitter breaks the symmetry so the unstable mode is excited by the
    dynamics, not by round-off, and the divergence step is reproducible.
    """
    rng = np.random.default_rng(seed)
    ang = (np.arange(n_spokes) + rng.uniform(-0.2, 0.2, n_spokes)) * 2 * np.pi / n_spokes
    rr = 2.0 * rng.uniform(0.9, 1.1, n_spokes)
    pos = np.vstack([[0.3, -0.2], np.column_stack([rr * np.cos(ang), rr * np.sin(ang)])])
    rim = np.arange(1, n_spokes + 1)
    springs = np.vstack([np.column_stack([np.zeros(n_spokes, int), rim]),
                         np.column_stack([rim, np.roll(rim, -1)])])
    return Body.from_arrays(pos, springs, rim, [0], [],
                            muscle_cpg=[0] * n_spokes + [-1] * n_spokes,
                            muscle_neuron=[0] * n_spokes + [1] * n_spokes)


def rest_body_345() -> Body:
    """A 4 x 3 rectangle with both diagonals: every coordinate, centre and
    spring length (3, 4, 5) is exact in binary, so a body at rest must stay
    at rest bit for bit (no round-off source at all)."""
    pos = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]
    springs = [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]]
    return Body.from_arrays(pos, springs, [0, 1, 2, 3], [0, 2], [[0, 1]],
                            cpg_state0=[[0.3, 0.0], [0.0, 1.0]])


def mirrored(body: Body) -> Body:
    """x -> -x; the ring reversed so it stays counter-clockwise; CPGs and neurons kept."""
    return Body.from_arrays(body.positions * [-1.0, 1.0], body.springs, body.ring[::-1], body.cpg_cells,
                            body.cpg_links, body.cpg_phase, body.cpg_state0, body.muscle_cpg,
                            body.muscle_neuron, body.rest_lengths)


def with_positions(body: Body, positions) -> Body:
    """The same body (topology, CPGs, muscles) at other positions, stress-free there."""
    return Body.from_arrays(positions, body.springs, body.ring, body.cpg_cells, body.cpg_links,
                            body.cpg_phase, body.cpg_state0, body.muscle_cpg, body.muscle_neuron)


def passive(body: Body) -> Body:
    """The same body with every muscle switched off (CPGs still oscillate)."""
    return Body.from_arrays(body.positions, body.springs, body.ring, body.cpg_cells, body.cpg_links,
                            body.cpg_phase, body.cpg_state0, None, None, body.rest_lengths)


def body_size(body: Body) -> float:
    return float(np.ptp(body.positions, axis=0).max())


# ------------------------------------------------ hand-built genome units

def ru(aff, theta=0.0, l=1.0, s=1.0):
    return RU, [aff, theta, l, s, 0, 0]


def tf(aff, decay=0.0, diff=0.0, f=0.5, beta=0.5, pext=1.0):
    return TF, [aff, decay, diff, f, beta, pext]


def div(a=0.0):
    return DIV, [a, 0, 0, 0, 0, 0]


def die():
    return DIE, [0] * 6


def neuron(c1, c2, c3, s4):
    return NEURON, [c1, c2, c3, s4, 0, 0]


def other():
    return OTHER, [0] * 6


def genome(*units):
    return Genome([u[0] for u in units], np.array([u[1] for u in units], float).reshape(len(units), 6))


def reference_genes(kinds):
    """Straight loop over units: a gene = RU run + following non-empty SU run."""
    n = len(kinds)
    gene = [-1] * n
    g, i = 0, 0
    while i < n:
        if kinds[i] != RU:
            i += 1
            continue
        r0 = i
        while i < n and kinds[i] == RU:
            i += 1
        s0 = i
        while i < n and kinds[i] != RU:
            i += 1
        if i > s0:
            for u in range(r0, i):
                gene[u] = g
            g += 1
    return gene, g


# ------------------------------------------------------------ device marks

try:
    from animat_cl.swim.device import list_devices

    HAS_DEVICE = bool(list_devices())
except ImportError:  # pyopencl missing
    HAS_DEVICE = False

needs_device = pytest.mark.skipif(not HAS_DEVICE, reason="no OpenCL device")


def assert_same_rows(a, b) -> None:
    """Run files ``a`` and ``b`` hold the same offspring rows and bests, bit for bit (``runfile.read_rows``)."""
    from animat_cl.store import runfile

    ra, rb = runfile.read_rows(a), runfile.read_rows(b)
    assert ra.keys() == rb.keys()
    for k in ra:
        np.testing.assert_array_equal(ra[k], rb[k], err_msg=k)


def evolve_whole_and_split(tmp_path, cfg, seed, until, split_at, evaluator):
    """A run of ``cfg`` to ``until`` generations in one go, and one stopped after ``split_at`` and resumed:
    ``(whole, split)`` paths, rows already checked equal."""
    from animat_cl.run import evolve, resume

    whole, split = tmp_path / "whole.h5", tmp_path / "split.h5"
    evolve(whole, cfg, seed, evaluator=evaluator)
    evolve(split, cfg.replace(es={"generations": split_at}), seed, evaluator=evaluator)
    resume(split, until, evaluator=evaluator)
    assert_same_rows(whole, split)
    return whole, split


def dask_env() -> dict:
    """The environment of a ``dask scheduler`` / ``dask worker`` process a test starts: this checkout first on
    the path, and one PoCL thread per worker (the sweep's tasks are one process each)."""
    import os

    import animat_cl

    root = str(Path(animat_cl.__file__).resolve().parents[1])
    return dict(os.environ, POCL_MAX_PTHREAD_COUNT="1", POCL_CPU_MAX_CU_NUM="1",
                PYTHONPATH=os.pathsep.join([root, os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))


def scheduler_address(sched_file, proc, log_file, limit_s: float) -> str:
    """The address a ``dask scheduler --scheduler-file`` process ``proc`` writes, once it has;
    ``pytest.fail`` with the tail of its ``log_file`` if it dies or takes more than ``limit_s``."""
    import json
    import time

    t0 = time.monotonic()
    while not Path(sched_file).exists() or not Path(sched_file).read_text().strip():
        if proc.poll() is not None or time.monotonic() - t0 > limit_s:
            pytest.fail(f"dask scheduler did not start: {Path(log_file).read_text()[-2000:]}")
        time.sleep(0.2)
    return json.loads(Path(sched_file).read_text())["address"]


def load_script(relpath: str, name: str):
    """The module of a script of this checkout that is not in the package (``results/search/finish.py``)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, Path(__file__).resolve().parents[1] / relpath)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
