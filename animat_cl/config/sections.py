"""The config sections, one frozen dataclass per concern (paper Tables 1-3, docs/model.md).

Every constant of the model is a field here, with its default from the paper
or from docs/model.md and a one-line description in the field's metadata
(``doc``).
"""

from __future__ import annotations

from dataclasses import dataclass

from animat_cl.config.fields import ConfigError, _f, _Section

INTEGRATORS = ("semi-implicit-euler", "midpoint", "rk4")
PRECISIONS = ("float64", "float32")
REST_MODES = ("stress-free", "normal")
STROKES = ("bounded", "relative")
GUARDS = ("exclude", "lower", "off")
FOLDS = ("exclude", "off")
ALGORITHMS = ("es", "map-elites")
MATERNAL_X = ("linear", "mirrored")
DIVISIONS = ("absolute", "mirrored")
# the kernel counts integrator steps in a signed 32-bit int
MAX_STEPS = 2**31 - 1


@dataclass(frozen=True)
class CPGConfig(_Section):
    """Coupled Hopf-Kuramoto oscillators, Eqs. (1)-(2), paper Table 1."""

    _name = "cpg"
    k: float = _f(0.01, "coupling strength k of Eq. (1)", lo=0.0)
    omega: float = _f(0.3, "angular frequency omega of Eq. (2), rad per time unit", lo=0.0)
    rho: float = _f(1.0, "radius parameter rho of Eq. (2); limit-cycle amplitude is rho*sqrt(sigma)", lo=0.0, lo_open=True)
    lam: float = _f(1.0, "convergence rate lambda of Eq. (2)", lo=0.0)
    sigma: float = _f(1.0, "amplitude parameter sigma of Eq. (2)", lo=0.0, lo_open=True)


@dataclass(frozen=True)
class BodyConfig(_Section):
    """Spring-mass body, paper Table 2 and docs/model.md, 'From cells to a body' and 'The swim'."""

    _name = "body"
    mass: float = _f(0.5, "mass m of every cell", lo=0.0, lo_open=True)
    radius: float = _f(0.5, "cell radius r (drawing only; no collisions in the swim)", lo=0.0, lo_open=True)
    damping: float = _f(1.0, "dashpot constant d of every spring", lo=0.0)
    stiffness: float = _f(5.0, "spring strength c", lo=0.0)
    rest_normal: float = _f(2.0, "normal natural spring length l_n", lo=0.0, lo_open=True)
    rest_short: float = _f(1.2, "short natural length l_s; a fully contracted muscle has L0*l_s/l_n", lo=0.0, lo_open=True)
    period_min: float = _f(10.0, "T_min of Table 2, shortest CPG period; unused: omega is fixed by cpg.omega "
                           "(Table 1), kept for an encoded per-CPG omega", lo=0.0, lo_open=True)
    period_max: float = _f(400.0, "T_max of Table 2, longest CPG period; unused, like period_min", lo=0.0, lo_open=True)
    muscle_reach: float = _f(8.0, "a muscle farther than this from every CPG is passive", lo=0.0)
    stroke: str = _f("bounded", "muscle stroke: 'bounded' swings the rest length by (1 - l_s/l_n) min(L0, l_n); "
                     "'relative' by (1 - l_s/l_n) L0 (old runs; rewards long muscles, docs/model.md)", choices=STROKES)
    rest_mode: str = _f("stress-free", "'stress-free': rest length = built length; 'normal': passive springs get l_n", choices=REST_MODES)
    spring_cutoff: float = _f(1.75, "keep Delaunay edges no longer than this multiple of the median edge (docs/model.md, 'Springs')", lo=1.0)
    spring_local: float = _f(2.5, "also drop Delaunay edges longer than this times the larger nearest-neighbour "
                             "distance of their two cells; 0: off (old runs; docs/model.md)", lo=0.0)
    flat_triangle: float = _f(1e-6, "Delaunay triangles lower than this times their longest edge are flat: that edge is "
                              "dropped; only flat triangles: no body (docs/model.md)", lo=0.0)
    min_area: float = _f(0.1, "a body whose outer ring encloses less than this times n_cells l_n^2 is flat (its cells "
                         "on a line, a hair apart): case 'flat', scored as disconnected; 0: off (old runs; "
                         "docs/model.md)", lo=0.0)


@dataclass(frozen=True)
class SwimConfig(_Section):
    """The swim: time span, integrator and water drag, Eqs. (10)-(16)."""

    _name = "swim"
    t_sim: float = _f(500.0, "simulated time t_sim, time units (paper Table 2)", lo=0.0, lo_open=True)
    dt: float = _f(0.08, "integrator time step, time units (docs/model.md: convergence study)", lo=0.0, lo_open=True)
    integrator: str = _f("rk4", "semi-implicit-euler (the step order of docs/model.md, 'Integrators'), midpoint (explicit RK2) or rk4 (classic)",
                         choices=INTEGRATORS)
    drag_t: float = _f(0.001, "tangential drag coefficient lambda_T of Eq. (11)", lo=0.0)
    drag_n: float = _f(2.5, "normal drag coefficient lambda_N of Eq. (12)", lo=0.0)
    precision: str = _f("float32", "floating-point type of the OpenCL kernel; float64 for the runs made before "
                        "issue 11's float32 default (docs/model.md, 'Swim precision')", choices=PRECISIONS)
    lanes: int = _f(8, "bodies with the same spring and ring tables swum in the SIMD lanes of one work-item "
                    "(4, 8 or 16; 0: one body per work-item); results are bit for bit the same either way "
                    "(docs/performance.md, 'Lane groups')", choices=(0, 4, 8, 16))

    @property
    def n_steps(self) -> int:
        """Number of integrator steps, t_sim / dt."""
        return int(round(self.t_sim / self.dt))

    def __post_init__(self):
        super().__post_init__()
        n = self.t_sim / self.dt
        if n > MAX_STEPS:
            raise ConfigError(f"config swim.t_sim / swim.dt = {n:.4g} steps: at most {MAX_STEPS} "
                              "(the kernel's step counter is 32-bit)")
        if abs(n - round(n)) > 1e-6 * max(1.0, n):
            raise ConfigError(f"config swim.t_sim = {self.t_sim} is not a whole number of swim.dt = {self.dt} steps")


@dataclass(frozen=True)
class GenomeConfig(_Section):
    """Random genomes, docs/model.md, 'Random genomes' (paper Table 3: 50 RUs and 50 SUs)."""

    _name = "genome"
    n_ru: int = _f(50, "regulatory units in a random genome (at most 10,000)", lo=0, hi=10_000)
    n_su: int = _f(50, "structural units in a random genome (at most 10,000)", lo=0, hi=10_000)
    weight_tf: float = _f(0.3, "relative weight of TF among random SU kinds", lo=0.0)
    weight_div: float = _f(0.2, "relative weight of DIV", lo=0.0)
    weight_die: float = _f(0.05, "relative weight of DIE", lo=0.0)
    weight_neuron: float = _f(0.1, "relative weight of NEURON", lo=0.0)
    weight_other: float = _f(0.35, "relative weight of OTHER (does nothing)", lo=0.0)
    min_units: int = _f(2, "deletion never shrinks a genome below this many units", lo=0)

    def __post_init__(self):
        super().__post_init__()
        # checked here, not first when generation 0 draws its genomes (after the run file exists)
        if self.weight_tf + self.weight_div + self.weight_die + self.weight_neuron + self.weight_other <= 0:
            raise ConfigError("config genome.weight_*: at least one SU kind weight must be positive")


@dataclass(frozen=True)
class GRNConfig(_Section):
    """Gene regulation, Eqs. (3)-(8)."""

    _name = "grn"
    epsilon: float = _f(0.2, "binding window epsilon of Eq. (3)", lo=0.0)
    expression_gain: float = _f(100.0, "factor of Eq. (7)", lo=0.0, lo_open=True)
    production_slope: float = _f(20.0, "factor in the sigmoid of Eq. (8)", lo=0.0)
    sign_threshold: float = _f(0.5, "an RU is activating when s >= this, repressive otherwise (2s-1 read as +-1)", lo=0.0, hi=1.0)


@dataclass(frozen=True)
class DevConfig(_Section):
    """Development on the 100 x 80 grid, docs/model.md, 'Development'."""

    _name = "dev"
    width: int = _f(100, "grid points along x (one per unit length); at most 1,000: every TF field of an "
                    "embryo is a width x height array", lo=3, hi=1000)
    height: int = _f(80, "grid points along y (at most 1,000)", lo=3, hi=1000)
    steps: int = _f(9, "developmental steps", lo=0)
    max_cells: int = _f(700, "cell cap; further divisions of a step are dropped (paper: 700; at most 100,000)",
                        lo=1, hi=100_000)
    cell_radius: float = _f(1.0, "developmental cell radius r_dev (neighbours settle about 1.9 apart)", lo=0.0, lo_open=True)
    maternal_x_affinity: float = _f(0.25, "affinity of the maternal gradient m_x = x / width", lo=0.0, hi=1.0)
    maternal_y_affinity: float = _f(0.75, "affinity of the maternal gradient m_y = y / height", lo=0.0, hi=1.0)
    maternal_x: str = _f("linear", "'linear': m_x = x / width (paper); 'mirrored': m_x = |x - c| / c with c = "
                         "(width - 1) / 2, the same cue on both sides of the midline (docs/analysis.md)",
                         choices=MATERNAL_X)
    division: str = _f("absolute", "'absolute': the daughter goes in direction 2 pi a (paper); 'mirrored': left of "
                       "the midline x = (width - 1) / 2 in the mirror image of that direction (docs/analysis.md)",
                       choices=DIVISIONS)
    founders: int = _f(1, "1: one cell at (width / 2, height / 2) (paper); 2: a pair r_dev apart across the "
                       "midline x = (width - 1) / 2 at height / 2, as if the first division were left-right", lo=1, hi=2)
    relax_substeps: int = _f(5, "overdamped relaxation substeps per developmental step", lo=0)
    relax_rate: float = _f(0.2, "relaxation step x += rate * F (0.2 is at the stability limit)", lo=0.0)
    repulsion: float = _f(1.0, "repulsion strength: repulsion * (2 r_dev - d) for d < 2 r_dev", lo=0.0)
    attraction: float = _f(0.2, "attraction strength: attraction * q exp(-q), q = (d - 2 r_dev) / attraction_scale", lo=0.0)
    attraction_scale: float = _f(0.5, "length scale of the attraction", lo=0.0, lo_open=True)
    interaction_cutoff: float = _f(3.5, "no pair force beyond this distance", lo=0.0)


@dataclass(frozen=True)
class FitnessConfig(_Section):
    """Fitness cases, Eq. (17) and docs/model.md, 'Fitness' (minimised)."""

    _name = "fitness"
    min_cells: int = _f(10, "fewer cells: fitness too_small_base - n_c", lo=0)
    max_cells: int = _f(500, "more cells: fitness n_c", lo=0)
    too_small_base: float = _f(600.0, "too_small fitness is this minus the cell count")
    disconnected: float = _f(100.0, "fitness of a body whose spring graph is not connected")
    no_motion: float = _f(0.0, "fitness of a body with no CPG or only CPGs")
    diverged: float = _f(1000.0, "fitness of a swim that turned non-finite (worse than every case)")
    unconnected_factor: float = _f(0.5, "-D is multiplied by this when the CPG network is not connected", lo=0.0)
    guard: str = _f("exclude", "the convergence guard (guard.py, docs/model.md): swim the candidates for parenthood "
                    "again at dt / guard_refine; 'exclude': an unconverged one becomes case 'unconverged' "
                    "(fitness.unconverged); 'lower': it is ranked by its lower distance; 'off': old runs",
                    choices=GUARDS)
    guard_refine: int = _f(2, "the guard's step is swim.dt divided by this (4: exactly the dt/4 test of "
                           "bench/convergence.py, at twice the guard's cost; docs/model.md)", lo=2, hi=64)
    unconverged: float = _f(0.0, "fitness of a candidate the guard found unconverged (as a body that does not move)")
    guard_tolerance: float = _f(0.02, "a candidate is unconverged when its distance's estimated relative error at "
                                "swim.dt exceeds this", lo=0.0, lo_open=True)
    fold: str = _f("exclude", "the fold check (guard.py, docs/model.md): 'exclude': a candidate for parenthood "
                   "whose outer ring crosses itself in any recorded frame of its swim (the body folded through "
                   "itself; checked in the swim kernel) becomes case 'folded' (fitness.folded); 'off': old runs",
                   choices=FOLDS)
    folded: float = _f(0.0, "fitness of a candidate that folded through itself (as a body that does not move)")


@dataclass(frozen=True)
class ESConfig(_Section):
    """The evolution strategy, paper Table 3 and docs/model.md, 'Evolution strategy'."""

    _name = "es"
    mu: int = _f(45, "parents per generation (at most es.lam)", lo=1, hi=100_000)
    lam: int = _f(300, "offspring per generation (lambda); at most 100,000: every offspring's body is held in "
                  "memory at once", lo=1, hi=100_000)
    elitists: int = _f(3, "best of parents and offspring that survive before the best offspring fill up to mu", lo=0)
    generations: int = _f(1000, "generations to run, counting the random generation 0", lo=1)
    sigma_init: float = _f(0.05, "initial mutation step size", lo=0.0, lo_open=True)
    sigma_min: float = _f(1e-4, "lower bound of the self-adapted step size (paper Table 3: sigma)", lo=0.0)
    p_dup: float = _f(0.05, "probability per offspring of duplicating a random unit", lo=0.0, hi=1.0)
    p_trans: float = _f(0.03, "probability per offspring of moving a random unit", lo=0.0, hi=1.0)
    p_del: float = _f(0.02, "probability per offspring of deleting a random unit", lo=0.0, hi=1.0)
    reevaluate: bool = _f(True, "swim every parent again each generation with a fresh eval seed, and rank it by that "
                          "draw; false: elitists keep their first draw (old runs; docs/model.md)")
    draws: int = _f(1, "fitness draws of a candidate for parenthood: the es.mu best offspring (by their draws so "
                    "far) are swum again with fresh eval seeds until each has this many, and ranked by their mean "
                    "fitness; 1: one draw, as the paper (docs/search.md)", lo=1, hi=64)
    parent_mean: bool = _f(False, "rank a parent by the mean fitness over all its draws (as a candidate, and one "
                           "more each generation with es.reevaluate), not by its latest draw (docs/search.md)")
    novel_target: float = _f(0.0, "steer the step-size floor so that this share of the offspring has another body "
                             "plan than its parent (docs/model.md, 'Body plans'); 0: off, the floor is "
                             "es.sigma_min, as the paper (docs/search.md)", lo=0.0, hi=1.0)
    novel_gain: float = _f(2.0, "after each generation the floor is multiplied by exp(novel_gain * (novel_target - "
                           "novel share)), within [es.sigma_min, es.sigma_init]", lo=0.0)
    plan_quota: int = _f(0, "at most this many of the es.mu parents share one body plan (the rest of the best go "
                         "on, plan by plan); 0: no limit, as the paper (docs/search.md)", lo=0)
    restart_after: int = _f(0, "restart the search from random genomes (as generation 0) when the best parent's "
                            "fitness has not gained es.restart_gain in this many generations; the best parent so far "
                            "is kept as the run's champion, outside selection (docs/search.md); 0: never, as the "
                            "paper", lo=0)
    restart_gain: float = _f(0.05, "the relative gain in the best parent's fitness that counts as progress for "
                             "es.restart_after", lo=0.0)
    swim_budget: int = _f(0, "end the run after the generation in which its fitness draws (run file 'swims': "
                          "offspring, re-evaluated parents, extra draws) reach this many, even before es.generations; "
                          "0: no budget (docs/search.md)", lo=0)

    def __post_init__(self):
        super().__post_init__()
        if self.elitists > self.mu:
            raise ConfigError(f"config es.elitists = {self.elitists} is more than es.mu = {self.mu}")
        if self.mu > self.lam:
            raise ConfigError(f"config es.mu = {self.mu} is more than es.lam = {self.lam}: not enough offspring to select from")


@dataclass(frozen=True)
class SearchConfig(_Section):
    """Which search breeds the genomes: the paper's evolution strategy (section es) or MAP-Elites over body
    plans (docs/search.md, "A map of body plans"); the MAP-Elites fields are unused by the ES."""

    _name = "search"
    algorithm: str = _f("es", "'es': the evolution strategy of section es (the paper); 'map-elites': keep the best "
                        "swimmer of every cell of a grid of cell count x elongation (pyribs GridArchive), breeding "
                        "es.lam offspring a generation from uniformly drawn elites", choices=ALGORITHMS)
    cell_bins: int = _f(10, "MAP-Elites: bins of the cell count, log-spaced from cells_min to cells_max", lo=1, hi=1000)
    cells_min: int = _f(10, "MAP-Elites: lower end of the cell-count axis (the fitness window's, fitness.min_cells)",
                        lo=1)
    cells_max: int = _f(500, "MAP-Elites: upper end of the cell-count axis (fitness.max_cells)", lo=2)
    elongation_bins: int = _f(10, "MAP-Elites: bins of the elongation (length / width along the body's midline, "
                              "organism.shape)", lo=1, hi=1000)
    elongation_min: float = _f(1.0, "MAP-Elites: lower end of the elongation axis", lo=0.0)
    elongation_max: float = _f(8.0, "MAP-Elites: upper end of the elongation axis (longer bodies go in the last bin)",
                               lo=0.0, lo_open=True)
    objective_draws: int = _f(1, "MAP-Elites: eval seeds an offspring is swum with; its objective is the mean of "
                              "-fitness over them (the first is its own eval seed, the rest derived from it)",
                              lo=1, hi=64)
    reevaluate: int = _f(15, "MAP-Elites: elites swum once more each generation with a fresh eval seed; the draw "
                         "joins the elite's running mean, so a lucky draw does not hold its cell for ever", lo=0)

    def __post_init__(self):
        super().__post_init__()
        if self.cells_max <= self.cells_min:
            raise ConfigError(f"config search.cells_max = {self.cells_max} must be more than search.cells_min = "
                              f"{self.cells_min}")
        if self.elongation_max <= self.elongation_min:
            raise ConfigError(f"config search.elongation_max = {self.elongation_max} must be more than "
                              f"search.elongation_min = {self.elongation_min}")
