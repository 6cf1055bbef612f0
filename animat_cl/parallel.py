"""Development and body building in a pool of processes (``assess(..., workers=N)``).

Development is numpy on small arrays, so one process keeps one core busy
with Python overhead; the swim already uses every core through OpenCL.
``grow`` splits the genomes into contiguous chunks, develops and builds each
chunk in a worker process with ``fitness.grow`` and joins the results in
the original order.  Every worker runs the same deterministic code on the
same inputs, so the bodies are bit-identical to the serial path.

The pool (``concurrent.futures.ProcessPoolExecutor``, spawn start method,
so no OpenCL state is forked) is created on first use and kept for the
process's lifetime: one pool per worker count.
"""

from __future__ import annotations

import atexit
import multiprocessing
import os
import threading
import time
from concurrent.futures import ProcessPoolExecutor

from .config import Config

CHUNKS_PER_WORKER = 4  # several chunks per worker even out genomes of very different cost
PARENT_POLL_S = 0.5    # how often a worker checks that its parent is alive, s
_POOLS: dict[int, ProcessPoolExecutor] = {}


def pool(workers: int) -> ProcessPoolExecutor:
    """The process pool with ``workers`` processes (made once)."""
    if workers not in _POOLS:
        _POOLS[workers] = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                              initializer=_watch_parent, initargs=(os.getpid(),))
    return _POOLS[workers]


def _watch_parent(parent: int) -> None:
    """In each worker: exit once the parent is gone.

    A pool worker blocks on its task queue, which it holds both ends of, so
    it never sees the parent die; after a SIGKILL of ``animat-cl evolve``
    (or of a test) the workers would live on as orphans.
    """
    def watch():
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="animat-cl-parent-watch", daemon=True).start()


@atexit.register
def _shutdown() -> None:
    for p in _POOLS.values():
        p.shutdown(cancel_futures=True)
    _POOLS.clear()


def _grow_chunk(genomes, seeds, config: Config):
    from .fitness import grow as grow_serial

    return grow_serial(genomes, seeds, config)


def grow(genomes: list, seeds: list, config: Config, workers: int):
    """``fitness.grow`` over ``workers`` processes: (bodies, cases, n_cells, s developing, s building).

    The two times are the wall time of the pooled phase, split in the
    proportion of the workers' own development and building times.
    """
    t0 = time.perf_counter()
    n = len(genomes)
    k = max(1, min(n, workers * CHUNKS_PER_WORKER))
    bounds = [n * i // k for i in range(k + 1)]
    futures = [pool(workers).submit(_grow_chunk, genomes[a:b], seeds[a:b], config)
               for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
    bodies, cases, n_cells, t_dev, t_build = [], [], [], 0.0, 0.0
    for f in futures:
        b, c, nc, td, tb = f.result()
        bodies += b
        cases += c
        n_cells += nc
        t_dev += td
        t_build += tb
    wall = time.perf_counter() - t0
    share = t_dev / (t_dev + t_build) if t_dev + t_build > 0 else 1.0
    return bodies, cases, n_cells, wall * share, wall * (1.0 - share)
