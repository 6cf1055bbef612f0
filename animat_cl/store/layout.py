"""The layout of a run file (docs/run-file.md): its format tag, datasets, attributes and filters.

One home for the names and shapes that ``store.runfile`` writes,
``store.groups`` fills and ``store.check`` checks, so none of them
imports another for a constant.
"""

from __future__ import annotations

FORMAT = "animat-cl run"
FORMAT_VERSION = 1
# stored as a signed 64-bit HDF5 attribute; numpy's PCG64 takes any seed >= 0
MAX_SEED = 2**63 - 1

# Per generation, one row each: (name, dtype, unit/meaning)
GEN_SCALARS = (
    ("best_fitness", "f8", "fitness of the best parent after selection (minimised)"),
    ("median_fitness", "f8", "median fitness of the generation's offspring"),
    ("best_distance", "f8", "swim distance of the best parent (NaN if it did not swim), body units"),
    ("swimmers", "i4", "offspring that swam (cases swim, swim_cpg_unconnected)"),  # stored in every run file: keep as is
    ("sigma_min", "f8", "smallest offspring step size"),
    ("sigma_median", "f8", "median offspring step size"),
    ("sigma_max", "f8", "largest offspring step size"),
    ("seconds_develop", "f8", "wall time developing the offspring, s"),
    ("seconds_build", "f8", "wall time building their bodies, s"),
    ("seconds_swim", "f8", "wall time of the swim launch, s"),
    ("seconds_total", "f8", "wall time of the whole generation, s"),
)
GEN_ROWS = (
    ("fitness", "f8", "fitness of every offspring (minimised)"),
    ("distance", "f8", "swim distance of every offspring (NaN: not swum or diverged), body units"),
    ("case", "u1", "fitness case code of every offspring, index into attribute 'cases'"),
    ("n_cells", "i4", "cells after development of every offspring"),
)

# Per generation, since the search issue (docs/search.md): made in every new file; a file without them
# (made before) reads, replays and resumes as before, without them
GEN_SEARCH = (
    ("novel", "f8", "share of the offspring whose body plan (search.plan) differs from their parent's; NaN in "
                    "generation 0"),
    ("plans", "i4", "distinct body plans among the offspring"),
    ("swims", "i4", "fitness draws made (offspring, re-evaluated parents, extra draws of es.draws): the swim budget "
                    "spent"),
    ("restarts", "i4", "restarts of the ES so far, after this generation (es.restart_after; 0 without)"),
)

# Per generation of a MAP-Elites run (search.algorithm = "map-elites"; docs/run-file.md)
GEN_QD = (
    ("qd_score", "f8", "QD-score: the sum of the elites' objectives (below 0 counts 0), body units"),
    ("coverage", "f8", "share of the archive's cells that hold an elite"),
    ("elites", "i4", "elites in the archive"),
    ("best_objective", "f8", "the best elite's objective: its mean distance over its draws, body units"),
    ("inserted", "i4", "offspring that took a cell this generation"),
)

BEST = ("sigma", "seed", "fitness", "distance", "n_cells")

# every dataset: a checksum (corruption is an error) and compression (shuffle helps gzip on floats)
FILTERS = {"fletcher32": True, "compression": "gzip", "compression_opts": 4, "shuffle": True}


GENOME_ABOUT = {
    "offsets": "genome i is rows offsets[i]:offsets[i+1] of kinds and values",
    "kinds": "unit kind codes: RU=0, TF=1, DIV=2, DIE=3, NEURON=4, OTHER=5",
    "values": "unit values (n, 6) in [0, 1], unused columns zero",
}

# HDF5 1.8 object headers (v2) carry a checksum: a flipped byte in one (and in a
# numeric attribute, which is stored in it) is an error on reading
LIBVER = ("v108", "latest")
# persistent free-space tracking: the space of a replaced checkpoint is reused by
# the next write, so the file grows with the history only
FILE_SPACE = {"fs_strategy": "fsm", "fs_persist": True}

POP_ABOUT = {
    "sigma": "self-adapted mutation step size",
    "seed": "64-bit eval seed (body building and swim)",
    "fitness": "fitness (minimised)",
    "distance": "swim distance, body units (NaN: not swum or diverged)",
    "case": "fitness case code, index into the root attribute 'cases'",
    "n_cells": "cells after development",
}
# The archive of a MAP-Elites checkpoint (search.map_elites.Elites), one row per elite in cell order
ARCHIVE_ABOUT = {
    "sigma": "self-adapted mutation step size",
    "seed": "64-bit base eval seed (search.map_elites.draw_seeds derives the rest of its entry draws)",
    "objective": "running mean of -fitness over the elite's draws (its entry draws and re-draws), body units",
    "first": "mean distance of the elite's entry draws (what animat-cl replay --cell reproduces), body units",
    "draws": "draws the objective is the mean of",
    "measures": "(n, 2) descriptors: log10 of the cell count, elongation along the midline",
    "n_cells": "cells after development",
    "plan": "body-plan code (search.plan), int64",
    "cell": "flat archive index: cell-count bin * search.elongation_bins + elongation bin",
}
# Population datasets written when known (since the search issue); a checkpoint without them reads as before
POP_OPTIONAL = {
    "plan": "body-plan code (search.plan), int64",
    "draws": "swims the fitness and distance are the mean of (es.draws, es.parent_mean)",
    "seed_distance": "distance of the one draw with the individual's eval seed (what animat-cl replay reproduces)",
}
POP_OPTIONAL_DTYPES = {"plan": "i8", "draws": "i8", "seed_distance": "f8"}
# The best's replayable draw, in files made since (/best/seed_distance, row g): where es.draws or
# es.parent_mean make best/distance a mean, the distance of its one draw with best/seed
BEST_SEED_DISTANCE = "seed_distance"

# The robust figure of a finished run: its final best swum with many fresh eval
# seeds (search.robust.robust_seeds), the number to quote (docs/run-file.md).
ROBUST_ATTRS = {
    "robust_generation": "generation whose best was swum with the robust seeds",
    "robust_seeds": "number of eval seeds (search.robust.robust_seeds of the run seed and that generation)",
    "robust_mean": "mean swim distance over those seeds, body units",
    "robust_sd": "sample standard deviation (ddof 1) of those distances",
    "robust_min": "smallest of those distances",
    "robust_max": "largest of those distances",
    "robust_distances": "every distance, in seed order (NaN: not swimmable with that seed, or diverged)",
}
