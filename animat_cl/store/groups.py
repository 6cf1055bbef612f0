"""HDF5 groups of a run file: genomes, populations, the ES state, the archive (layout: docs/run-file.md).

A group of genomes holds them concatenated (``offsets``, ``kinds``,
``values``); a population group adds one dataset per individual field
(``layout.POP_ABOUT``).  Every dataset is written with ``layout.FILTERS``: fletcher32
checksums and gzip.  ``store.runfile`` does the file handling around them.
"""

from __future__ import annotations

import h5py
import numpy as np

from animat_cl.organism.genome import Genome
from animat_cl.search.cases import CASES
from animat_cl.search.es import ESState, Population
from animat_cl.search.map_elites import ARRAYS as ARCHIVE_ARRAYS
from animat_cl.search.map_elites import Elites
from animat_cl.store.layout import (ARCHIVE_ABOUT, FILTERS, GENOME_ABOUT, POP_ABOUT, POP_OPTIONAL,
                                    POP_OPTIONAL_DTYPES)

def write_genomes(g: h5py.Group, genomes: list) -> None:
    lens = np.array([len(x) for x in genomes], np.int64)
    g.create_dataset("offsets", data=np.r_[0, np.cumsum(lens)].astype(np.int64), **FILTERS)
    g.create_dataset("kinds", data=np.concatenate([x.kinds for x in genomes]) if genomes else np.zeros(0, np.int8),
                     **FILTERS)
    g.create_dataset("values", data=np.concatenate([x.values for x in genomes]) if genomes else np.zeros((0, 6)),
                     **FILTERS)
    g.attrs["about"] = "genomes i: kinds[offsets[i]:offsets[i+1]] (int8 kind codes), values[...] (n, 6) in [0, 1]"
    for name, about in GENOME_ABOUT.items():
        g[name].attrs["about"] = about


def read_genomes(g: h5py.Group) -> list:
    off, kinds, values = g["offsets"][()], g["kinds"][()], g["values"][()]
    return [Genome(kinds[a:b], values[a:b]) for a, b in zip(off[:-1], off[1:])]


def write_population(g: h5py.Group, pop: Population) -> None:
    g.attrs["about"] = "individuals, best first; genomes/ holds their genomes"
    write_genomes(g.create_group("genomes"), pop.genomes)
    data = {"sigma": pop.sigma, "seed": pop.seed.astype(np.uint64), "fitness": pop.fitness,
            "distance": pop.distance, "case": np.array([CASES.index(c) for c in pop.case], np.uint8),
            "n_cells": pop.n_cells.astype(np.int64)}
    for name, values in data.items():
        g.create_dataset(name, data=values, **FILTERS).attrs["about"] = POP_ABOUT[name]
    for name, about in POP_OPTIONAL.items():
        if getattr(pop, name) is not None:
            g.create_dataset(name, data=np.asarray(getattr(pop, name), POP_OPTIONAL_DTYPES[name]),
                             **FILTERS).attrs["about"] = about


def read_population(g: h5py.Group) -> Population:
    optional = {name: g[name][()].astype(POP_OPTIONAL_DTYPES[name]) for name in POP_OPTIONAL if name in g}
    return Population(read_genomes(g["genomes"]), g["sigma"][()], g["seed"][()].astype(np.uint64),
                      g["fitness"][()], g["distance"][()], np.array([CASES[i] for i in g["case"][()]], object),
                      g["n_cells"][()], **optional)


ARCHIVE_DTYPES = {"sigma": np.float64, "seed": np.uint64, "objective": np.float64, "first": np.float64,
                  "draws": np.int64, "measures": np.float64, "n_cells": np.int64, "plan": np.int64, "cell": np.int64}


def write_archive(g: h5py.Group, elites: Elites) -> None:
    g.attrs["about"] = "the MAP-Elites archive, one elite per occupied cell in cell order; genomes/ holds theirs"
    write_genomes(g.create_group("genomes"), elites.genomes)
    for name in ARCHIVE_ARRAYS:
        g.create_dataset(name, data=np.asarray(getattr(elites, name), ARCHIVE_DTYPES[name]),
                         **FILTERS).attrs["about"] = ARCHIVE_ABOUT[name]


def read_archive(g: h5py.Group) -> Elites:
    return Elites(read_genomes(g["genomes"]), *(g[name][()].astype(ARCHIVE_DTYPES[name]) for name in ARCHIVE_ARRAYS))


def write_es_state(cp: h5py.Group, state: ESState) -> None:
    """The ES's part of a checkpoint group (after ``generation`` and ``rng_state``): the parents (none
    just after a restart), the steered floor, and with ``es.restart_after`` the champion and the mark."""
    if state.sigma_floor is not None:
        cp.attrs["sigma_floor"] = float(state.sigma_floor)
    if state.parents is not None:
        write_population(cp.create_group("parents"), state.parents)
    if state.champion is not None:
        write_population(cp.create_group("champion"), state.champion)
    if state.restarts or state.mark is not None:
        cp.attrs.update(restarts=int(state.restarts), mark_generation=int(state.mark_generation))
        if state.mark is not None:
            cp.attrs["mark"] = float(state.mark)


def read_es_state(cp: h5py.Group, rng: np.random.Generator) -> ESState:
    """``write_es_state``'s state back, with the checkpoint's generation and ``rng``."""
    a = cp.attrs
    return ESState(int(a["generation"]), read_population(cp["parents"]) if "parents" in cp else None, rng,
                   float(a["sigma_floor"]) if "sigma_floor" in a else None,
                   read_population(cp["champion"]) if "champion" in cp else None,
                   float(a["mark"]) if "mark" in a else None, int(a.get("mark_generation", 0)),
                   int(a.get("restarts", 0)))
