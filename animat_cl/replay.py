"""Re-developing and re-swimming stored individuals: what ``animat-cl replay`` and the figures need.

``load_individual`` re-develops and rebuilds the stored best of a generation
(``Individual``), ``swim_distance`` re-swims it as the fitness function did,
``trajectory`` re-simulates it with recorded frames (``valid_frames``: those
before a divergence).  ``development_steps`` reads what each cell did in each
developmental step (Fig. 7), ``phase_shifts`` the CPG phases (Fig. 10).
``plots`` draws these; nothing here imports matplotlib.

An individual's distance is a random variable of its eval seed: the seed
draws its Eq. (9) links and its initial CPG phases, while development and
body geometry do not depend on it.  ``robust`` swims a stored best with N
fresh eval seeds in one launch; the seeds derive from the run seed and the
generation alone, so the same call gives the same numbers, and the robust
figure a run stores at its end (``runfile.write_robust``) is exactly what
``animat-cl replay --seeds N`` prints for that generation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import runfile
from .body import Body
from .config import Config
from .development import Embryo, develop
from .genome import Genome
from .fitness import SWIM_CASES, build_body, classify
from .morphology import BodyInfo, build

MAX_RECORDS = 300  # recorded swim frames at most (``record_every``)
ROBUST_SEEDS = 30   # eval seeds of the robust figure stored at the end of a run
_ROBUST_TAG = 0x726F62  # keeps these streams apart from any other use of (run seed, generation)


@dataclass
class Individual:
    """The best individual of one generation, as stored and re-developed.

    genome, seed (its eval seed), fitness and distance as the run file holds
    them; embryo (``record``: with its development history); body and info
    from ``morphology.build``, built even outside the cell window (to draw
    it; None when no body can be built); case from ``fitness.classify``.
    """

    generation: int
    genome: Genome
    seed: int
    fitness: float
    distance: float
    embryo: Embryo
    body: Body | None
    info: BodyInfo
    case: str

    @property
    def swims(self) -> bool:
        """The fitness function swam this body (it may still have diverged)."""
        return self.body is not None and self.case in SWIM_CASES


def load_individual(path, config: Config, generation: int, record: bool = False) -> Individual:
    """Develop and build the best individual of ``generation`` in run file ``path``.

    ``config`` is the run's (``runfile.read_config``); ``record`` keeps the
    development history (Fig. 7).  ``RunFileError`` for a generation not in the file.
    """
    genome, seed, fitness, distance = runfile.read_best(path, generation)
    emb = develop(genome, config, record=record)
    body, info = build(emb, config, seed)
    return Individual(generation, genome, seed, fitness, distance, emb, body, info, classify(info, config))


def swim_distance(ind: Individual, evaluator) -> float:
    """``ind``'s swim distance recomputed (NaN when it does not swim or diverges).

    The same launch as in the run, so a reproducible run gives the stored
    distance bit for bit (``animat-cl replay``).
    """
    if not ind.swims:
        return math.nan
    return float(evaluator.evaluate([ind.body]).distance[0])


def record_every(n_steps: int, max_records: int = MAX_RECORDS) -> int:
    """Steps between recorded frames: at most ``max_records`` + 1 frames, the last step
    included when a divisor of ``n_steps`` allows it."""
    lo = max(1, math.ceil(n_steps / max_records))
    for d in range(lo, 2 * lo + 1):
        if n_steps % d == 0:
            return d
    return lo


def trajectory(ind: Individual, config: Config, evaluator=None, device=None):
    """``ind``'s swim re-simulated with at most ``MAX_RECORDS`` + 1 frames (``evaluator.Trajectory``)."""
    from .evaluator import Evaluator

    if ind.body is None:
        raise ValueError(f"generation {ind.generation}: no body to swim ({ind.case})")
    evaluator = evaluator or Evaluator(config, device=device)
    return evaluator.simulate(ind.body, record_every(config.swim.n_steps))


@dataclass
class Frames:
    """The frames of a ``Trajectory`` before a divergence (at least one): t (T,), positions
    (T, n, 2), cpg (T, k, 2), com (T, 2) the centre of mass; diverged as the trajectory's."""

    t: np.ndarray
    positions: np.ndarray
    cpg: np.ndarray
    com: np.ndarray
    diverged: bool


def valid_frames(traj) -> Frames:
    """The frames of ``traj`` (an ``evaluator.Trajectory``) whose positions are all finite."""
    ok = np.all(np.isfinite(traj.positions), axis=(1, 2))
    T = max(int(np.argmin(ok)) if not ok.all() else len(ok), 1)
    pos = traj.positions[:T]
    return Frames(traj.t[:T], pos, traj.cpg[:T], pos.mean(axis=1), traj.diverged)


# What a cell does in a developmental step (Fig. 7); it takes the first that applies.
ROLES = ("dies", "divides and becomes CPG", "becomes CPG", "divides", "is a CPG", "other")


def development_steps(embryo: Embryo) -> list[tuple[np.ndarray, np.ndarray]]:
    """``[(positions (n, 2), role (n,) index into ROLES)]``: the cells at the start of
    every recorded step (``develop(..., record=True)``), then the final cells."""
    steps = []
    for h in embryo.history or []:
        role = np.full(len(h["positions"]), ROLES.index("other"))
        for name, mask in (("is a CPG", h["is_cpg"]), ("divides", h["divide"]), ("becomes CPG", h["become_cpg"]),
                           ("divides and becomes CPG", h["become_cpg"] & h["divide"]), ("dies", h["die"])):
            role[np.asarray(mask, bool)] = ROLES.index(name)  # in reverse order: the first that applies wins
        steps.append((h["positions"], role))
    final = np.where(embryo.is_cpg, ROLES.index("is a CPG"), ROLES.index("other"))
    return steps + [(embryo.positions, final)]


def phase_shifts(cpg: np.ndarray) -> np.ndarray:
    """(2k,) phase of every neuron u_1, v_1, u_2, ... relative to u_1, radians in (-pi, pi].

    ``cpg``: (T, k, 2) CPG states (u, v) over time, a ``Trajectory.cpg``.
    On the limit cycle u = r cos(theta), v = r sin(theta), theta = atan2(v, u);
    a neuron's phase is that of its signal read as A cos(psi(t)) with psi
    increasing, so v lags u by a quarter period (leads, if theta turns clockwise).  The shift is the circular
    mean over the second half of the record (after the coupling settled).
    """
    T = len(cpg)
    c = cpg[T // 2:] if T >= 4 else cpg
    theta = np.unwrap(np.arctan2(c[..., 1], c[..., 0]), axis=0)
    rot = 1.0 if len(c) < 2 or theta[-1, 0] >= theta[0, 0] else -1.0
    psi = rot * theta  # u = r cos(psi); v = r cos(psi - rot pi/2)
    psi = np.stack([psi, psi - rot * np.pi / 2], axis=2).reshape(len(c), -1)
    shift = np.angle(np.nanmean(np.exp(1j * (psi - psi[:, :1])), axis=0))
    return np.where(shift <= -np.pi + 1e-9, shift + 2 * np.pi, shift)  # (-pi, pi]


# ------------------------------------------------------------ robust replay

def robust_seeds(run_seed: int, generation: int, n: int) -> np.ndarray:
    """(n,) uint64 eval seeds, a pure function of (run seed, generation); the first k of n are those of k."""
    ss = np.random.SeedSequence([int(run_seed), int(generation), _ROBUST_TAG])
    return np.random.Generator(np.random.PCG64(ss)).integers(0, 2**64, size=n, dtype=np.uint64)


@dataclass
class Robust:
    """The swim of one genome under many eval seeds.

    seeds (N,) uint64; distances (N,) float64 (NaN: not swimmable under that
    seed, or diverged); mean, sd (sample sd, ddof 1), min, max over the finite
    distances (NaN when none is finite); case of the first seed.
    """

    generation: int
    seeds: np.ndarray
    distances: np.ndarray
    case: str

    @property
    def finite(self) -> np.ndarray:
        return self.distances[np.isfinite(self.distances)]

    @property
    def mean(self) -> float:
        return float(self.finite.mean()) if len(self.finite) else math.nan

    @property
    def sd(self) -> float:
        return float(self.finite.std(ddof=1)) if len(self.finite) > 1 else math.nan

    @property
    def min(self) -> float:
        return float(self.finite.min()) if len(self.finite) else math.nan

    @property
    def max(self) -> float:
        return float(self.finite.max()) if len(self.finite) else math.nan


def build_and_swim(embryo, config: Config, seeds, evaluator) -> tuple[list, np.ndarray]:
    """``embryo`` built with each eval seed, the swimmable bodies swum in one launch.

    Returns ``(built, distances)``: ``built`` the ``fitness.build_body``
    ``(body or None, case)`` of each seed, ``distances`` (N,) float64 (NaN:
    not swimmable with that seed, or diverged).
    """
    built = [build_body(embryo, config, int(s)) for s in seeds]
    swim = [i for i, (b, case) in enumerate(built) if case in SWIM_CASES]
    dist = np.full(len(built), np.nan)
    if swim:
        res = evaluator.evaluate([built[i][0] for i in swim])
        dist[swim] = np.where(res.diverged, np.nan, res.distance)
    return built, dist


def swim_seeds(genome, config: Config, seeds, evaluator, generation: int = -1) -> Robust:
    """Develop ``genome`` once, build it with each eval seed and swim all bodies in one launch."""
    seeds = np.asarray(seeds, np.uint64)
    built, dist = build_and_swim(develop(genome, config), config, seeds, evaluator)
    return Robust(generation, seeds, dist, built[0][1] if built else "")


def last_robust(path, n: int = ROBUST_SEEDS, evaluator=None) -> tuple[float, float, int]:
    """(mean, sd, seeds) of the last generation's best: the robust figure the run stored at its end
    (``runfile.write_robust``), else ``robust`` with ``n`` seeds now."""
    info = runfile.read_info(path)
    last = info.generations_done - 1
    r = info.robust
    if r is not None and r["generation"] == last:
        return float(r["mean"]), float(r["sd"]), int(r["seeds"])
    rb = robust(path, last, n, evaluator=evaluator)
    return rb.mean, rb.sd, n


def robust(path, generation: int, n: int, evaluator=None, device=None) -> Robust:
    """The stored best of ``generation`` in run file ``path``, swum with ``robust_seeds(...)``."""
    from .evaluator import Evaluator

    config, run_seed = runfile.read_config(path)
    genome, _, _, _ = runfile.read_best(path, generation)
    evaluator = evaluator or Evaluator(config, device=device)
    return swim_seeds(genome, config, robust_seeds(run_seed, generation, n), evaluator, generation)
