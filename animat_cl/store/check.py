"""The structure check of a run file (docs/run-file.md): every dataset's shape
against ``generations_done`` and the config's mu and lambda, and the genome
offsets against the genomes they index.  ``store.runfile`` runs it whenever it
opens a file to read its history, best individuals or checkpoint.
"""

from __future__ import annotations

import h5py
import numpy as np

from animat_cl.config import Config
from animat_cl.errors import RunFileError
from animat_cl.store.layout import (ARCHIVE_ABOUT, BEST, BEST_SEED_DISTANCE, GEN_QD, GEN_ROWS, GEN_SCALARS, GEN_SEARCH, POP_ABOUT,
                                    POP_OPTIONAL)


def check_structure(f: h5py.File, path, config: Config) -> int:
    """``generations_done``, once every dataset's shape agrees with it and with the config's mu and lambda.

    A file whose datasets were resized, deleted or mixed up is refused here,
    before any computation, instead of being appended to (the genome offsets
    would point at the wrong genomes for good) or failing half way.
    """
    def damaged(what):
        return RunFileError(f"run file {path} is damaged: {what}")

    done = int(f.attrs["generations_done"])
    if done < 0:
        raise damaged(f"generations_done is {done}")
    lam, mu = config.es.lam, config.es.mu
    want = {f"generations/{n}": (done,) for n, _, _ in GEN_SCALARS}
    want.update({f"generations/{n}": (done, lam) for n, _, _ in GEN_ROWS})
    want.update({f"generations/{n}": (done,) for n, _, _ in GEN_SEARCH + GEN_QD if f"generations/{n}" in f})
    want.update({f"best/{n}": (done,) for n in BEST + (BEST_SEED_DISTANCE,) if n in BEST or f"best/{n}" in f})
    want["best/genomes/offsets"] = (done + 1,)
    qd = config.search.algorithm == "map-elites"
    groups = []  # the checkpoint's genome groups
    if done and qd:
        group = "checkpoint/archive"
        n = f[f"{group}/objective"].shape[0] if f"{group}/objective" in f else 0
        want.update({f"{group}/{name}": (n,) for name in ARCHIVE_ABOUT})
        want[f"{group}/measures"] = (n, 2)
        want[f"{group}/genomes/offsets"] = (n + 1,)
        groups.append(f"{group}/genomes")
    elif done:
        # just after a restart (es.restart_after) the checkpoint holds the champion and no parents
        restarted = "checkpoint/champion" in f and "checkpoint/parents" not in f
        pops = ([] if restarted else [("checkpoint/parents", mu)]) + \
               ([("checkpoint/champion", 1)] if "checkpoint/champion" in f else [])
        for group, n in pops:
            want.update({f"{group}/{name}": (n,) for name in POP_ABOUT})
            want.update({f"{group}/{name}": (n,) for name in POP_OPTIONAL if f"{group}/{name}" in f})
            want[f"{group}/genomes/offsets"] = (n + 1,)
            groups.append(f"{group}/genomes")
    for gname in ("best/genomes", *groups):
        units = f[gname]["kinds"].shape[0] if f"{gname}/kinds" in f else 0
        want[f"{gname}/kinds"] = (units,)
        want[f"{gname}/values"] = (units, 6)
    for name, shape in want.items():
        if name not in f or not isinstance(f[name], h5py.Dataset):
            raise damaged(f"dataset {name} is missing")
        if f[name].shape != shape:
            raise damaged(f"{name} has shape {f[name].shape}, expected {shape} "
                          f"({done} generations, mu {mu}, lambda {lam})")
    for gname in ("best/genomes", *groups):
        off = f[gname]["offsets"][()]
        if off[0] != 0 or np.any(np.diff(off) < 0) or off[-1] != f[gname]["kinds"].shape[0]:
            raise damaged(f"{gname}/offsets do not index {gname}/kinds")
    if done and int(f["checkpoint"].attrs["generation"]) != done:
        raise damaged(f"the checkpoint is of generation {int(f['checkpoint'].attrs['generation'])}, "
                      f"not {done}")
    return done
