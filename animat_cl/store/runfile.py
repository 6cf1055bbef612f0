"""The run file: one HDF5 file per evolution run (layout and guarantees: docs/run-file.md).

Crash safety: every change is made on an in-memory image of the file (HDF5's
core driver), whose bytes are written to a temporary file, fsync'ed and
moved over the run file with ``os.replace``, which is atomic
(``filesafe.write_atomic``).  A kill at any instant leaves either the
previous generation or the new one complete, never a half-written file, and
a disk error (a full disk) reaches HDF5 never, only a plain ``write``.  The
copy costs a few milliseconds per generation for a 1000-generation run.

Integrity: every dataset has HDF5's fletcher32 checksum, so a flipped byte is
a read error (``RunFileError``), not a wrong number, and is gzip-compressed;
the object headers, with the numeric attributes in them, carry HDF5's own
checksums (string attributes live in HDF5's global heap, which has none).
Files written before the checksums read as before.  ``store.check`` checks
every dataset's length against ``generations_done`` before a file is used.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from animat_cl.config import Config
from animat_cl.errors import RunFileError, UserError
from animat_cl.organism.genome import Genome
from animat_cl.search.cases import CASES
from animat_cl.search.es import Population, best_of, new_state
from animat_cl.store import check, filesafe
from animat_cl.search import map_elites
from animat_cl.store.groups import read_archive, read_es_state, write_archive, write_es_state
from animat_cl.store.layout import (BEST, FILE_SPACE, FILTERS, FORMAT, FORMAT_VERSION, GEN_ROWS, GEN_SCALARS,
                                    BEST_SEED_DISTANCE, GEN_QD, GEN_SEARCH, GENOME_ABOUT, LIBVER, MAX_SEED,
                                    POP_ABOUT, POP_OPTIONAL, ROBUST_ATTRS)


@dataclass
class RunInfo:
    """What the run file says about itself (``read_info``)."""

    path: Path
    config: Config
    seed: int
    device: str
    version: str
    generations_done: int
    history: dict  # name -> (G,) array of the GEN_SCALARS (and GEN_SEARCH where the file has them)
    robust: dict | None = None  # ROBUST_ATTRS of the final best (None until a run reaches its end)

    @property
    def swims_done(self) -> int | None:
        """Fitness draws over all generations done (the swim budget spent); None for a file made before they
        were counted."""
        return int(self.history["swims"].sum()) if "swims" in self.history else None

    target_generations: int | None = None  # the last resume's --generations (None: es.generations)

    @property
    def target(self) -> int:
        """Generations the run is to reach: its ``es.generations``, or the last target it was resumed to."""
        return self.config.es.generations if self.target_generations is None else self.target_generations

    @property
    def finished(self) -> bool:
        """The run has reached its end: its ``target`` generations, or its ``es.swim_budget``."""
        return finished(self.config, self.generations_done, self.swims_done, self.target)


def finished(config: Config, generations_done: int, swims_done: int | None, until: int | None = None) -> bool:
    """Whether a run of ``config`` is at its end after ``generations_done`` generations that made ``swims_done``
    fitness draws: ``until`` (default ``es.generations``) reached, or ``es.swim_budget`` spent."""
    budget = config.es.swim_budget
    return generations_done >= (config.es.generations if until is None else until) or \
        bool(budget and swims_done is not None and swims_done >= budget)


# ------------------------------------------------------------ file handling

def _atomic(path: Path, fill, copy_from: bool = False) -> None:
    """Write ``path`` atomically: ``fill`` an in-memory image (of the file, if ``copy_from``), then replace it.

    HDF5 writes to a ``BytesIO`` only; the bytes reach the disk through
    ``filesafe.write_atomic``, whose OSError leaves ``path`` as it was.  The
    image is taken after the file is closed: HDF5 writes the free-space
    manager at close, so an image taken before (the core driver's
    ``get_file_image``, used up to 4eedef5) lost every freed block and made
    the file grow by a whole checkpoint per generation.
    """
    buf = io.BytesIO(filesafe.real_path(path).read_bytes() if copy_from else b"")
    with h5py.File(buf, "r+" if copy_from else "w", libver=LIBVER, **({} if copy_from else FILE_SPACE)) as f:
        fill(f)
        f.flush()
    filesafe.write_atomic(path, buf.getvalue())


def compact(path) -> tuple[int, int]:
    """Rewrite run file ``path`` without its unused space; returns its size (bytes) before and after.

    Every object and root attribute is copied (``H5Ocopy``: datasets keep
    their chunks, filters and checksums) into a fresh image (``_atomic``)
    that replaces the file; what the file holds is unchanged.  Files written
    before the free-space fix of ``_atomic`` hold about one dead checkpoint
    per generation; ``animat-cl compact RUN.h5 ...`` compacts them (under
    each run's lock).  ``RunFileError`` for a file that fails the structure
    check; the file is then left as it was.
    """
    path = Path(path)
    with _open(path) as src:
        _checked(src, path)
        before = path.stat().st_size

        def fill(dst):
            dst.attrs.update(src.attrs)
            for name in src:
                src.copy(src[name], dst, name=name)

        _atomic(path, fill)
    return before, path.stat().st_size


def _open(path: Path) -> h5py.File:
    path = Path(path)
    if not path.exists():
        raise RunFileError(f"run file {path} does not exist")
    if not path.is_file():
        raise RunFileError(f"run file {path} is not a file")
    if not h5py.is_hdf5(path):
        raise RunFileError(f"{path} is not an HDF5 file (a run file is one; an HDF5 file that was cut short "
                           "or overwritten reads the same)")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise RunFileError(f"run file {path} is truncated or corrupt (HDF5 cannot open it: {_one_line(e)})") from None
    try:
        fmt = f.attrs.get("format")
    except (KeyError, OSError) as e:  # a damaged object header
        f.close()
        raise RunFileError(f"run file {path} is corrupt (root attributes unreadable: {_one_line(e)})") from None
    if fmt != FORMAT:
        f.close()
        raise RunFileError(f"{path} is an HDF5 file but not an animat-cl run file")
    return f


def _one_line(e: Exception) -> str:
    return " ".join(str(e).split())


READ_ERRORS = (KeyError, OSError, ValueError, IndexError, TypeError)


def check_seed(seed) -> int:
    """``seed`` as an int if it is a valid run seed (0 to ``MAX_SEED``), else ``UserError``."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) <= MAX_SEED:
        raise UserError(f"seed {seed!r} is out of range: a run seed is an integer from 0 to 2**63 - 1")
    return int(seed)


def create(path, config: Config, seed: int, device: str, version: str, force: bool = False) -> None:
    """A new run file with no generation yet; refuses to replace a file unless ``force``.

    A symlink ``path`` is followed: its target is written.
    """
    path = Path(path)
    seed = check_seed(seed)
    filesafe.target(path)
    if path.exists() and not force:
        raise RunFileError(f"{path} exists; choose another --out or pass --force to overwrite it")

    def fill(f):
        f.attrs.update({"format": FORMAT, "format_version": FORMAT_VERSION, "package_version": version,
                        "seed": int(seed), "device": device, "config_toml": config.to_toml(),
                        "generations_done": 0, "cases": json.dumps(CASES)})
        c = f.create_group("config")
        c.attrs["about"] = "every config field as an attribute 'section.key'; the same as the root attribute config_toml"
        for sec, values in config.to_dict().items():
            for key, value in values.items():
                c.attrs[f"{sec}.{key}"] = value
        gen = f.create_group("generations")
        gen.attrs["about"] = "one row per generation (generation 0 = the random initial offspring)"
        lam = config.es.lam
        for name, dt, about in GEN_SCALARS + GEN_SEARCH + (GEN_QD if _map_elites(config) else ()):
            gen.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dt, chunks=(256,), **FILTERS
                               ).attrs["about"] = about
        for name, dt, about in GEN_ROWS:
            d = gen.create_dataset(name, shape=(0, lam), maxshape=(None, lam), dtype=dt, chunks=(16, lam), **FILTERS)
            d.attrs["about"] = about
        gen["case"].attrs["cases"] = json.dumps(CASES)
        best = f.create_group("best")
        best.attrs["about"] = "the best parent after each generation's selection (row g = generation g)"
        for name, dt in zip(BEST, ("f8", "u8", "f8", "f8", "i8")):
            d = best.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dt, chunks=(256,), **FILTERS)
            d.attrs["about"] = POP_ABOUT[name]
        best.create_dataset(BEST_SEED_DISTANCE, shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,),
                            **FILTERS).attrs["about"] = POP_OPTIONAL[BEST_SEED_DISTANCE]
        bg = best.create_group("genomes")
        bg.create_dataset("offsets", data=np.zeros(1, np.int64), maxshape=(None,), chunks=(256,), **FILTERS)
        bg.create_dataset("kinds", shape=(0,), maxshape=(None,), dtype="i1", chunks=(4096,), **FILTERS)
        bg.create_dataset("values", shape=(0, 6), maxshape=(None, 6), dtype="f8", chunks=(4096, 6), **FILTERS)
        bg.attrs["about"] = "genome g: kinds[offsets[g]:offsets[g+1]], values[offsets[g]:offsets[g+1]]"
        for name, about in GENOME_ABOUT.items():
            bg[name].attrs["about"] = about

    _atomic(path, fill)


def _append(ds: h5py.Dataset, rows) -> None:
    rows = np.asarray(rows, dtype=ds.dtype)
    n = ds.shape[0]
    ds.resize(n + len(rows), axis=0)
    ds[n:] = rows


def _map_elites(config: Config) -> bool:
    return config.search.algorithm == "map-elites"


def append_generation(path, offspring: Population, state, row: dict, target: int | None = None) -> None:
    """Add one evaluated generation and the checkpoint after it, atomically.

    ``offspring``: the evaluated offspring (``GEN_ROWS``); ``state``: the
    state after selection (an ``ESState``: its best parent; a
    ``map_elites.MEState``: its best elite; and the checkpoint); ``row``: the
    generation's statistics, one value per ``GEN_SCALARS`` name, maybe
    ``GEN_SEARCH`` and ``GEN_QD`` (``run.generation_row``), written as they are.
    ``target``: the generations a resume is to reach, when not ``es.generations``
    (root attribute ``target_generations``: ``RunInfo.target``).
    """
    path = Path(path)
    names = [name for name, _, _ in GEN_SCALARS]
    search = [name for name, _, _ in GEN_SEARCH + GEN_QD]
    qd = isinstance(state, map_elites.MEState)
    if not set(names) <= set(row) or not set(row) <= set(names + search):
        raise ValueError(f"append_generation: the row must have the GEN_SCALARS {names} (and may have {search}), "
                         f"got {sorted(row)}")
    best = map_elites.best_row(state.elites, offspring) if qd else best_of(state)

    def fill(f):
        gen = f["generations"]
        done = int(f.attrs["generations_done"])
        if done != state.generation - 1:
            raise RunFileError(f"{path}: holds {done} generations, cannot append generation {state.generation - 1}")
        for name in names:
            _append(gen[name], [row[name]])
        for name in search:  # a file made before them has none: it stays as it was
            if name in gen:
                _append(gen[name], [row.get(name, np.nan if name == "novel" else -1)])
        _append(gen["fitness"], [offspring.fitness])
        _append(gen["distance"], [offspring.distance])
        _append(gen["case"], [[CASES.index(c) for c in offspring.case]])
        _append(gen["n_cells"], [offspring.n_cells])
        b = f["best"]
        for name in BEST:
            _append(b[name], getattr(best, name))
        if BEST_SEED_DISTANCE in b:  # a file made before it has none
            _append(b[BEST_SEED_DISTANCE], best.distance if best.seed_distance is None else best.seed_distance)
        g = best.genomes[0]
        bg = b["genomes"]
        _append(bg["kinds"], g.kinds)
        _append(bg["values"], g.values)
        _append(bg["offsets"], [bg["offsets"][-1] + len(g)])
        if "checkpoint" in f:
            del f["checkpoint"]
        cp = f.create_group("checkpoint")
        cp.attrs["about"] = "the search's state after the last generation: resume starts from here"
        cp.attrs["generation"] = state.generation
        cp.attrs["rng_state"] = json.dumps(state.rng.bit_generator.state)
        if qd:
            write_archive(cp.create_group("archive"), state.elites)
        else:
            write_es_state(cp, state)
        f.attrs["generations_done"] = state.generation
        if target is not None:
            f.attrs["target_generations"] = int(target)

    _atomic(path, fill, copy_from=True)


def write_robust(path, r) -> None:
    """Store a ``search.robust.Robust`` as the run's robust figure (root attributes), atomically."""
    values = {"robust_generation": int(r.generation), "robust_seeds": len(r.seeds), "robust_mean": r.mean,
              "robust_sd": r.sd, "robust_min": r.min, "robust_max": r.max,
              "robust_distances": np.asarray(r.distances, np.float64)}

    def fill(f):
        f.attrs.update(values)
        f.attrs["robust_about"] = json.dumps(ROBUST_ATTRS)

    _atomic(Path(path), fill, copy_from=True)


def _read_robust(f) -> dict | None:
    if "robust_generation" not in f.attrs:
        return None
    out = {k.removeprefix("robust_"): f.attrs[k] for k in ROBUST_ATTRS}
    out["distances"] = np.asarray(out["distances"], np.float64)
    for k in ("generation", "seeds"):
        out[k] = int(out[k])
    for k in ("mean", "sd", "min", "max"):
        out[k] = float(out[k])
    return out


def read_config(path) -> tuple[Config, int]:
    with _open(path) as f:
        try:
            return Config.from_stored_toml(f.attrs["config_toml"]), int(f.attrs["seed"])
        except READ_ERRORS as e:
            raise RunFileError(f"run file {path}: unreadable config ({_one_line(e)})") from None


def _checked(f: h5py.File, path) -> tuple[Config, int]:
    """(config, generations_done) of an open run file, its structure checked (``RunFileError``)."""
    try:
        config = Config.from_stored_toml(f.attrs["config_toml"])
    except READ_ERRORS as e:
        raise RunFileError(f"run file {path}: unreadable config ({_one_line(e)})") from None
    try:
        return config, check.check_structure(f, path, config)
    except RunFileError:
        raise
    except READ_ERRORS as e:
        raise RunFileError(f"run file {path} is incomplete or corrupt: {_one_line(e)}") from None


def read_info(path) -> RunInfo:
    path = Path(path)
    config, seed = read_config(path)
    with _open(path) as f:
        done = _checked(f, path)[1]
        try:
            hist = {name: f["generations"][name][:done] for name, _, _ in GEN_SCALARS + GEN_SEARCH + GEN_QD
                    if name in f["generations"]}
            target = int(f.attrs["target_generations"]) if "target_generations" in f.attrs else None
            return RunInfo(path, config, seed, str(f.attrs["device"]), str(f.attrs["package_version"]), done, hist,
                           _read_robust(f), target)
        except READ_ERRORS as e:
            raise RunFileError(f"run file {path} is incomplete or corrupt: {_one_line(e)}") from None


def load_state(path):
    """The checkpoint as an ``ESState``, or a ``map_elites.MEState`` for a MAP-Elites run
    (``generation`` 0 and no parents or archive for a fresh file)."""
    config, seed = read_config(path)
    with _open(path) as f:
        done = _checked(f, path)[1]
        try:
            if done == 0:
                return map_elites.new_state(seed) if _map_elites(config) else new_state(seed)
            cp = f["checkpoint"]
            rng = np.random.Generator(np.random.PCG64())
            rng.bit_generator.state = json.loads(cp.attrs["rng_state"])
            if _map_elites(config):
                return map_elites.MEState(int(cp.attrs["generation"]), read_archive(cp["archive"]), rng)
            return read_es_state(cp, rng)
        except READ_ERRORS as e:
            raise RunFileError(f"run file {path}: checkpoint unreadable ({_one_line(e)})") from None


def read_rows(path) -> dict:
    """Every offspring of every generation done: ``GEN_ROWS`` as (G, lambda) arrays, and ``BEST`` as
    ``best_<name>`` (G,) arrays of each generation's best parent.  ``case`` holds codes into ``CASES``."""
    with _open(path) as f:
        done = _checked(f, path)[1]
        try:
            out = {name: f["generations"][name][:done] for name, _, _ in GEN_ROWS}
            out.update({f"best_{name}": f["best"][name][:done] for name in BEST})
            return out
        except READ_ERRORS as e:
            raise RunFileError(f"run file {path} is incomplete or corrupt: {_one_line(e)}") from None


def read_best(path, generation: int) -> tuple[Genome, int, float, float]:
    """(genome, eval seed, fitness, distance) of the best individual of ``generation``; the distance is
    that of its one draw with the eval seed (``best/seed_distance`` where a file has it: with
    ``es.draws`` or ``es.parent_mean``, ``best/distance`` is a mean), what ``animat-cl replay`` reproduces."""
    with _open(path) as f:
        done = _checked(f, path)[1]
        if not 0 <= generation < done:
            what = f"generations 0..{done - 1}" if done else "no generation yet"
            raise RunFileError(f"run file {path} has {what}; no generation {generation}")
        try:
            b = f["best"]
            off = b["genomes"]["offsets"][generation:generation + 2]
            g = Genome(b["genomes"]["kinds"][off[0]:off[1]], b["genomes"]["values"][off[0]:off[1]])
            distance = b[BEST_SEED_DISTANCE if BEST_SEED_DISTANCE in b else "distance"][generation]
            return g, int(b["seed"][generation]), float(b["fitness"][generation]), float(distance)
        except READ_ERRORS as e:
            raise RunFileError(f"run file {path}: best individual of generation {generation} unreadable "
                               f"({_one_line(e)})") from None
