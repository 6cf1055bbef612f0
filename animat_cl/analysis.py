"""Numbers about bodies, genes and runs, no drawing (figures: plots_analysis.py; definitions: docs/analysis.md).

- ``shape``: a body's length and width along its principal axes, how many
  cells wide it is, and how long its longest springs are relative to l_n.
- ``symmetry``: the mirror-symmetry index of a body, in [0, 1].
- ``knockouts``: silence each gene of a genome in turn (``knockout``; the
  gene of Fig. 2), develop, build and swim every knock-out with N eval
  seeds in one launch, and give each gene a role (``ROLES``).
- ``evolutionary_path``: cells, CPGs, CPG links, symmetry, CPG phase spread
  and the N-seed mean distance of a run's best over sampled generations.

Lengths of bodies are in body units (the median spring is l_n), of embryos
in development-grid units; angles in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.spatial import cKDTree

from .body import Body
from .config import Config
from .development import Embryo
from .development_batch import develop_many
from .fitness import SWIM_CASES, classify
from .genome import KIND_NAMES, RU, TF, Genome
from .morphology import BodyInfo, build

LONG_SPRING = 2.5  # a spring longer than this times l_n counts as long (issue "Physical bodies")


@dataclass(frozen=True)
class Shape:
    """Geometry of one body, body units (the median spring is l_n).

    length, width     extent along the first and second principal axis of the cell positions
    cells_across      median number of cells in slices across the first axis, each as thick as
                      the median nearest-neighbour distance: 1 for a one-cell-wide chain,
                      2 or more for a 2D body
    longest_spring    longest spring at t = 0; longest_over_median: that over the median spring
    long_springs      springs longer than ``LONG_SPRING`` * l_n
    """

    length: float
    width: float
    cells_across: float
    longest_spring: float
    longest_over_median: float
    long_springs: int

    @property
    def aspect(self) -> float:
        return self.length / self.width if self.width > 0 else float("inf")


def principal_axes(positions: np.ndarray) -> np.ndarray:
    """(2, 2) unit rows: the first and second principal axis of (n, 2) positions."""
    p = positions - positions.mean(axis=0)
    _, vecs = np.linalg.eigh(p.T @ p)
    return vecs[:, ::-1].T  # eigh sorts ascending


def cell_spacing(positions: np.ndarray) -> float:
    """Median nearest-neighbour distance of cell positions (n, 2), n >= 2 (the slices' thickness here)."""
    return float(np.median(cKDTree(positions).query(positions, k=2)[0][:, 1]))


def cells_across(along: np.ndarray, spacing: float) -> float:
    """Median number of cells in slices across ``along`` (n,), each ``spacing`` thick (``Shape.cells_across``)."""
    counts = np.bincount(np.floor((along - along.min()) / max(spacing, 1e-12)).astype(np.int64))
    return float(np.median(counts[counts > 0]))


def shape(body: Body, rest_normal: float = 2.0) -> Shape:
    """The ``Shape`` of ``body``; ``rest_normal`` is l_n (``config.body.rest_normal``)."""
    p = body.positions - body.positions.mean(axis=0)
    proj = p @ principal_axes(body.positions).T                      # (n, 2) along, across
    extent = proj.max(axis=0) - proj.min(axis=0)
    spacing = cell_spacing(p) if len(p) > 1 else 1.0
    lengths = body.spring_lengths()
    longest = float(lengths.max()) if len(lengths) else 0.0
    return Shape(float(extent[0]), float(extent[1]), cells_across(proj[:, 0], spacing), longest,
                 longest / float(np.median(lengths)) if len(lengths) else 0.0,
                 int(np.count_nonzero(lengths > LONG_SPRING * rest_normal)))


# ------------------------------------------------------------------ symmetry

AXIS_STEPS = 360  # coarse search over mirror axes, pi / 360 apart, then refined to 1e-9 rad


@dataclass(frozen=True)
class Symmetry:
    """index in [0, 1] = max(0, 1 - mean_distance / spacing); axis: the best mirror axis through the
    centre of mass, radians in [0, pi) from +x; mean_distance: the mean distance of a mirrored cell to
    its nearest cell about that axis (the positions' units)."""

    index: float
    axis: float
    mean_distance: float


def mirror_distance(positions: np.ndarray, angles) -> np.ndarray:
    """(A,) mean distance of the cells mirrored about the axis through the centre of mass at each of
    ``angles`` (A,) to their nearest cell; ``positions`` (n, 2), n >= 1."""
    p = np.asarray(positions, np.float64) - np.mean(positions, axis=0)
    a = np.atleast_1d(np.asarray(angles, np.float64))
    c, s = np.cos(2 * a)[:, None], np.sin(2 * a)[:, None]          # reflection [[c, s], [s, -c]]
    mirrored = np.stack([c * p[:, 0] + s * p[:, 1], s * p[:, 0] - c * p[:, 1]], axis=-1)   # (A, n, 2)
    d = cKDTree(p).query(mirrored.reshape(-1, 2))[0].reshape(len(a), len(p))
    return d.mean(axis=1)


def symmetry(positions: np.ndarray, spacing: float) -> Symmetry:
    """The mirror symmetry of (n, 2) ``positions`` whose cells lie ``spacing`` apart (docs/analysis.md).

    1 when the mirror image about the best axis through the centre of mass
    puts every cell onto a cell; 0 when the mirrored cells are on average a
    spacing or more from the nearest cell.  NaN for no cells.
    """
    p = np.asarray(positions, np.float64).reshape(-1, 2)
    if len(p) == 0:
        return Symmetry(math.nan, math.nan, math.nan)
    coarse = np.pi * np.arange(AXIS_STEPS) / AXIS_STEPS
    d = mirror_distance(p, coarse)
    best, best_d = float(coarse[np.argmin(d)]), float(d.min())
    h = np.pi / AXIS_STEPS
    r = minimize_scalar(lambda a: float(mirror_distance(p, a)[0]), bounds=(best - h, best + h), method="bounded",
                        options={"xatol": 1e-9})
    if r.fun < best_d:
        best, best_d = float(r.x), float(r.fun)
    return Symmetry(max(0.0, 1.0 - best_d / spacing), best % np.pi, best_d)


def body_symmetry(body: Body | None, config: Config) -> float:
    """``symmetry(body.positions, l_n).index`` (``body.rest_normal``); NaN without a body."""
    return math.nan if body is None else symmetry(body.positions, config.body.rest_normal).index


def phase_spread(phases: np.ndarray) -> float:
    """Mean absolute deviation of the CPGs' u phases from their circular mean, radians in [0, pi].

    ``phases``: ``replay.phase_shifts`` output (2k,) u_1, v_1, u_2, ...; 0 for
    one CPG, NaN for none.
    """
    u = np.asarray(phases, np.float64)[0::2]
    if len(u) == 0:
        return math.nan
    mean = np.angle(np.mean(np.exp(1j * u)))
    return float(np.mean(np.abs(np.angle(np.exp(1j * (u - mean))))))


# ------------------------------------------------------------------ knock-outs

ROLES = ("lethal", "morphology", "control", "both", "neutral")
GEOMETRY_TOL = 1e-9  # grid units: cells farther apart than this are a changed geometry


def knockout(genome: Genome, gene: int) -> Genome:
    """``genome`` with gene ``gene`` (``genome.genes()`` numbering) silenced.

    The length l of each of its RUs becomes 0, so its expression g_k (Eq. 7)
    is 0 in every cell: the gene is never active and its SUs never act.
    Nothing else changes: the other genes' units, every TF species (a
    silenced TF SU stays a species that is never produced, so the CPGs
    orient by the same species as before) and every affinity.
    """
    genes = genome.genes()
    if not 0 <= gene < genes.n_genes:
        raise ValueError(f"knockout: no gene {gene} (the genome has {genes.n_genes})")
    kinds, values = genome.to_arrays()
    values[(genes.gene == gene) & (kinds == RU), 2] = 0.0
    return Genome(kinds, values)


@dataclass
class Outcome:
    """What one genome gives under N eval seeds.

    n_cells, n_cpg: cells and CPGs of its embryo; n_outside: distinct cells on
    the outer ring (0 without a body); n_links: CPG links, mean over the seeds
    (0 without a body); case: the fitness case under the first seed;
    symmetry: ``body_symmetry``; distances (N,): NaN where not swum or diverged.
    """

    n_cells: int
    n_cpg: int
    n_outside: int
    n_links: float
    case: str
    symmetry: float
    distances: np.ndarray

    @property
    def swims(self) -> bool:
        return bool(np.isfinite(self.distances).any())

    @property
    def distance_mean(self) -> float:
        d = self.distances[np.isfinite(self.distances)]
        return float(d.mean()) if len(d) else math.nan

    @property
    def distance_sd(self) -> float:
        """Sample sd (ddof 1) of the finite distances; NaN for fewer than two."""
        d = self.distances[np.isfinite(self.distances)]
        return float(d.std(ddof=1)) if len(d) > 1 else math.nan


@dataclass
class GeneEffect:
    """One gene's knock-out: ``gene`` index, ``units`` its kinds in genome order ("RU RU DIV"),
    first_unit / last_unit its unit indices, ``role`` (``ROLES``), ``outcome`` of the knock-out,
    ``geometry_changed`` / ``controller_changed`` (docs/analysis.md) and the changes against the intact."""

    gene: int
    units: str
    first_unit: int
    last_unit: int
    role: str
    outcome: Outcome
    geometry_changed: bool
    controller_changed: bool
    intact: Outcome

    def row(self) -> dict:
        """The knockout.csv row: counts and their change (knock-out minus intact), the mean distance."""
        o, i = self.outcome, self.intact
        return {"gene": self.gene, "units": self.units, "first_unit": self.first_unit, "last_unit": self.last_unit,
                "role": self.role, "case": o.case, "n_cells": o.n_cells, "d_cells": o.n_cells - i.n_cells,
                "n_cpg": o.n_cpg, "d_cpg": o.n_cpg - i.n_cpg, "n_outside": o.n_outside,
                "d_outside": o.n_outside - i.n_outside, "n_links": o.n_links, "d_links": o.n_links - i.n_links,
                "symmetry": o.symmetry, "distance_mean": o.distance_mean,
                "distance_change": o.distance_mean - i.distance_mean,
                "geometry_changed": self.geometry_changed, "controller_changed": self.controller_changed}


@dataclass
class Knockouts:
    """``knockouts``' result: the intact genome's ``Outcome``, one ``GeneEffect`` per gene, the seeds (N,)."""

    intact: Outcome
    genes: list
    seeds: np.ndarray


def _built(embryo: Embryo, config: Config, seeds) -> list:
    """``[(body, info)]`` per seed: ``morphology.build`` (built even outside the cell window)."""
    if embryo.n_cells < 3:
        return [(None, BodyInfo(embryo.n_cells, int(embryo.is_cpg.sum())))] * len(seeds)
    return [build(embryo, config, int(s)) for s in seeds]


def _outcome(embryo: Embryo, built: list, config: Config, n: int) -> tuple[Outcome, list]:
    """The ``Outcome`` (distances NaN) of an embryo built with every seed, and the bodies to swim."""
    body, info = built[0]
    case = classify(info, config)
    outside = len(np.unique(body.ring)) if body is not None else 0
    links = float(np.mean([i.n_links for b, i in built])) if body is not None else 0.0
    out = Outcome(embryo.n_cells, int(embryo.is_cpg.sum()), outside, links, case, body_symmetry(body, config),
                  np.full(n, np.nan))
    return out, [b for b, _ in built] if case in SWIM_CASES else []


def _swim_pending(pending: list, evaluator) -> None:
    """Swim every ``(Outcome, bodies)`` of ``pending`` in ONE launch and fill each outcome's distances."""
    bodies = [b for _, bs in pending for b in bs]
    if not bodies:
        return
    res = evaluator.evaluate(bodies)
    dist, at = np.where(res.diverged, np.nan, res.distance), 0
    for out, bs in pending:
        if bs:
            out.distances[:] = dist[at:at + len(bs)]
            at += len(bs)


def _same_geometry(a: Embryo, b: Embryo) -> bool:
    return a.n_cells == b.n_cells and (a.n_cells == 0 or
                                       float(np.max(np.abs(a.positions - b.positions))) <= GEOMETRY_TOL)


def _orienting_species(e: Embryo) -> np.ndarray:
    """(k,) species index whose gradient orients each CPG (affinity closest to s4; morphology)."""
    s4 = np.nan_to_num(e.neuron[e.is_cpg, 3])
    return np.argmin(np.abs(e.species_affinity[None, :] - s4[:, None]), axis=1)


def _controller_changed(a: Embryo, ai: BodyInfo, b: Embryo, bi: BodyInfo, same_geometry: bool,
                        gene_species: np.ndarray) -> bool:
    """Whether knock-out ``b`` has another controller than intact ``a`` (docs/analysis.md)."""
    if same_geometry:  # cell by cell: which cells are CPGs, their NEURON values, their orientation
        return not (np.array_equal(a.is_cpg, b.is_cpg) and np.array_equal(a.neuron, b.neuron, equal_nan=True)
                    and np.array_equal(ai.cpg_angle, bi.cpg_angle))
    rows = [np.unique(e.neuron[e.is_cpg], axis=0) for e in (a, b)]  # which NEURON SUs make CPGs
    same_rows = rows[0].shape == rows[1].shape and np.array_equal(rows[0], rows[1])
    return not same_rows or bool(np.isin(_orienting_species(a), gene_species).any())


def _role(intact: Outcome, ko: Outcome, geometry: bool, controller: bool) -> str:
    if intact.swims and not ko.swims:
        return "lethal"
    return {(True, True): "both", (True, False): "morphology", (False, True): "control"}.get((geometry, controller),
                                                                                          "neutral")


def knockouts(genome: Genome, config: Config, seeds, evaluator) -> Knockouts:
    """Silence each gene of ``genome`` in turn; develop, build and swim every knock-out with each of
    ``seeds`` (N,) in ONE ``evaluator.evaluate`` launch.

    A knock-out whose embryo has the intact geometry and controller builds
    the intact bodies under every seed (a body depends on nothing else), so
    it takes the intact outcome without another swim: its role is neutral
    and its distance change exactly 0.
    """
    seeds = np.asarray(seeds, np.uint64).reshape(-1)
    if len(seeds) == 0:
        raise ValueError("knockouts: at least one eval seed is needed")
    genes = genome.genes()
    kinds = genome.kinds
    tf_species = np.full(len(genome), -1)  # species index of every TF SU in a gene (GRN.from_genome order)
    tf_units = (genes.gene >= 0) & (kinds == TF)
    tf_species[tf_units] = 2 + np.arange(int(tf_units.sum()))
    # every knock-out developed in one develop_many call (bit for bit develop, faster)
    intact_emb, *knocked = develop_many([genome] + [knockout(genome, k) for k in range(genes.n_genes)], config)
    intact_built = _built(intact_emb, config, seeds)
    intact, to_swim = _outcome(intact_emb, intact_built, config, len(seeds))
    pending = [(intact, to_swim)]
    effects = []
    for k, emb in enumerate(knocked):
        first = _built(emb, config, seeds[:1])[0]
        same_geo = _same_geometry(intact_emb, emb)
        units = np.flatnonzero(genes.gene == k)
        ctrl = _controller_changed(intact_emb, intact_built[0][1], emb, first[1], same_geo,
                                   tf_species[units][tf_species[units] >= 0])
        if same_geo and not ctrl:
            out = intact
        else:
            built = [first] + (_built(emb, config, seeds[1:]) if first[0] is not None else [first] * (len(seeds) - 1))
            out, bodies = _outcome(emb, built, config, len(seeds))
            pending.append((out, bodies))
        effects.append(GeneEffect(k, " ".join(KIND_NAMES[c] for c in kinds[units]), int(units[0]), int(units[-1]),
                                  "", out, not same_geo, ctrl, intact))
    _swim_pending(pending, evaluator)
    for e in effects:
        e.role = _role(intact, e.outcome, e.geometry_changed, e.controller_changed)
    return Knockouts(intact, effects, seeds)


# ------------------------------------------------------------ evolutionary path

@dataclass
class EvolutionaryPath:
    """The best individual of sampled generations (G,) of a run: n_cells, n_cpg, n_links (mean over the
    seeds), symmetry (``body_symmetry``), phase_spread (``phase_spread`` of its swim with its stored
    eval seed; NaN when it does not swim), distance_mean / distance_sd over ``n_seeds`` eval seeds
    (``replay.robust_seeds``, so ``animat-cl replay --seeds N`` gives the same)."""

    generations: np.ndarray
    n_cells: np.ndarray
    n_cpg: np.ndarray
    n_links: np.ndarray
    symmetry: np.ndarray
    phase_spread: np.ndarray
    distance_mean: np.ndarray
    distance_sd: np.ndarray
    n_seeds: int


def sample_generations(last: int, n: int) -> list[int]:
    """Up to ``n`` generations from 0 to ``last``, evenly spaced, both ends included."""
    if n < 1:
        raise ValueError(f"sample_generations: n must be positive, got {n}")
    return sorted(set(np.linspace(0, last, min(n, last + 1)).round().astype(int).tolist()))


def evolutionary_path(path, generations, n_seeds: int, evaluator) -> EvolutionaryPath:
    """``EvolutionaryPath`` of run file ``path`` over ``generations``; all N-seed swims in one launch."""
    from . import runfile
    from .replay import load_individual, phase_shifts, robust_seeds, trajectory, valid_frames

    config, run_seed = runfile.read_config(path)
    gens = [int(g) for g in generations]
    rows, pending = [], []
    for g in gens:
        ind = load_individual(path, config, g)
        built = _built(ind.embryo, config, robust_seeds(run_seed, g, n_seeds))
        out, bodies = _outcome(ind.embryo, built, config, n_seeds)
        spread = math.nan
        if ind.swims:
            spread = phase_spread(phase_shifts(valid_frames(trajectory(ind, config, evaluator)).cpg))
        rows.append((out, spread))
        pending.append((out, bodies))
    _swim_pending(pending, evaluator)
    outs = [o for o, _ in rows]
    return EvolutionaryPath(np.array(gens), np.array([o.n_cells for o in outs]), np.array([o.n_cpg for o in outs]),
                            np.array([o.n_links for o in outs]), np.array([o.symmetry for o in outs]),
                            np.array([p for _, p in rows]), np.array([o.distance_mean for o in outs]),
                            np.array([o.distance_sd for o in outs]), n_seeds)
