"""Running a sweep on Dask: the cluster, one task per run, progress, and the summary at the end.

``dask.distributed`` is imported only here, and only when there is work to
do: a sweep whose runs are all finished needs no cluster.

What listens where, and connecting to a scheduler: ``security``.
"""

from __future__ import annotations

import os
import queue
import sys
import uuid
from pathlib import Path

from tqdm import tqdm

from animat_cl.errors import UserError
from animat_cl.store import filesafe
from animat_cl.swim.device import choose_context
from animat_cl.sweep.security import LOOPBACK, cluster_event, connect
from animat_cl.sweep.spec import load_spec, plan
from animat_cl.store.tables import write_csv
from animat_cl.sweep.summary import POINTS, SUMMARY, point_rows, run_row
from animat_cl.sweep.task import check_existing, run_finished, run_task

INSTALL_HINT = "pip install '.[sweep]' in a clone of animat-cl (or pip install 'animat-cl[sweep]')"
RETRIES = 3


class SweepError(RuntimeError):
    """Some runs of a sweep failed (after Dask's retries); the others are done and summarised.

    ``rows``: the summary rows of every run, as ``run_sweep`` returns them.
    """

    def __init__(self, message: str, rows: list | None = None):
        super().__init__(message)
        self.rows = rows or []


def import_distributed():
    """``dask.distributed``, or a ``UserError`` saying how to install it."""
    try:
        import distributed
    except ImportError as e:
        raise UserError(f"animat-cl sweep needs dask.distributed ({e}); install it with: {INSTALL_HINT}") from None
    return distributed


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def local_layout(workers: int | None, runs: int, cores: int) -> tuple[int, int]:
    """``(worker processes, PoCL threads each)`` of a local cluster for ``runs`` unfinished runs.

    ``workers``: what the user asked for (None: one per core).  No more
    workers than runs, and the cores shared among them: one run per core
    while there are as many runs as cores, and the last runs of a resumed
    sweep (or a sweep of one seed) spread over the cores the others left.
    """
    n = max(1, min(workers or cores, runs))
    return n, max(1, cores // n)


THREAD_VARS = ("POCL_MAX_PTHREAD_COUNT", "POCL_CPU_MAX_CU_NUM")  # PoCL's threads, read once per process


def _local_cluster(distributed, workers: int | None, runs: int, dashboard_address=None):
    """``(cluster, workers, threads)``: a local cluster laid out by ``local_layout`` for ``runs`` runs.

    Everything it opens listens on 127.0.0.1: the scheduler, the nannies, the
    workers and their small HTTP servers (health, metrics); the scheduler's
    HTTP server (the dashboard) on ``dashboard_address``.  With
    ``dashboard_address=None`` there is no dashboard, and the HTTP server
    that Dask's scheduler always starts serves only ``/health``, on a free
    127.0.0.1 port.
    """
    import dask.config  # there whenever distributed is

    # one task per process; the PoCL threads of each process share the cores, unless the user set them
    n, threads = local_layout(workers, runs, default_workers())
    env = {var: os.environ.get(var, str(threads)) for var in THREAD_VARS}
    if dashboard_address is not None:
        http, routes = {"dashboard_address": dashboard_address}, {}
    else:  # the scheduler reads its routes when it starts, here in this process
        http = {"dashboard_address": f"{LOOPBACK}:0", "scheduler_kwargs": {"dashboard": False}}
        routes = {"distributed.scheduler.http.routes": ["distributed.http.health"]}
    with dask.config.set(routes):
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host=LOOPBACK,
                                           worker_dashboard_address=None, env=env, **http)
    return cluster, n, threads


def relayout_rule(workers: int | None, threads: int, cores: int, environ=os.environ):
    """``rule(unfinished runs) -> bool``: would the runs left get more PoCL threads each on a new local cluster?

    Then the sweep pauses them after their generation in progress and
    resumes them on that layout (a lone last run on every core is about 1.7x
    faster on two cores; docs/sweeps.md).  None when the user fixed the
    threads (``THREAD_VARS`` set): no layout would change.
    """
    if any(var in environ for var in THREAD_VARS):
        return None
    return lambda left: 0 < left and local_layout(workers, left, cores)[1] > threads


class Progress:
    """What the client knows of a running sweep, and tells: ``on_progress`` and the tqdm bar.

    gens: generations on disk per run name; total: generations of the whole
    sweep.  ``event`` takes a worker's start/generation event, ``finished``
    a run's end; both pass the event on to ``notify`` and refresh the bar.
    """

    def __init__(self, gens: dict, total: int, notify=None, bar=None):
        self.gens, self.total, self.bar = gens, total, bar
        self.notify = notify or (lambda event: None)

    def show(self) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(f"{sum(self.gens.values())}/{self.total} generations", refresh=False)
            self.bar.refresh()

    def event(self, ev: dict) -> None:
        # events and results travel separately: an event may come after its task's result
        if ev.get("event") == "generation":
            self.gens[ev["run"]] = max(self.gens.get(ev["run"], 0), ev["generation"] + 1)
        elif ev.get("event") == "start":
            self.gens[ev["run"]] = max(self.gens.get(ev["run"], 0), ev["generations_done"])
        self.notify(dict(ev))
        self.show()

    def finished(self, name: str, status: str, **fields) -> None:
        """Run ``name`` ended with ``status`` (done, failed); ``fields`` go into the event."""
        self.notify({"event": "finished", "run": name, "status": status, **fields})
        if self.bar is not None:
            self.bar.update(1)
        self.show()


def _generations_done(path: Path, run) -> int:
    """Generations in ``run``'s file ``path`` (0: none yet); ``UserError`` if it holds another run."""
    return check_existing(path, run) if path.exists() else 0


def run_sweep(spec, out_dir=None, scheduler=None, workers=None, client=None, on_progress=None, device=None,
              progress_bar=False, dashboard_address=None, security=None) -> list[dict]:
    """Run a sweep; returns one summary row per run (and writes ``summary.csv``, ``summary-points.csv``).

    ``spec``: a spec file or dict (``load_spec``); ``out_dir``: the run files'
    folder (default for a file: next to it, named after its stem).  The
    cluster: ``client`` (a ``distributed.Client`` you hold), else
    ``scheduler`` (an address or a scheduler JSON file), else a new
    ``LocalCluster`` of ``workers`` processes (default one per core), all on
    127.0.0.1, its dashboard at ``dashboard_address`` (``HOST:PORT``; None:
    none; ``dashboard_address("...")`` parses the CLI's values).
    ``security``: for a ``tls://`` scheduler, ``TLSFiles`` or a
    ``distributed.Security`` (None: Dask's ``distributed.comm.tls`` config).
    ``on_progress(event)`` is called in this thread with dicts: ``cluster``
    (connected: ``scheduler`` address, ``dashboard`` link or None), ``start``
    (a task began; ``generations_done`` it started from), ``generation``
    (one generation is on disk), ``finished`` (``status``: ``done``,
    ``skipped`` - complete before the sweep - or ``failed`` with ``error``).
    Runs that fail after Dask's retries raise ``SweepError`` once the
    others are done and the summary is written.
    """
    spec_obj = load_spec(spec)
    runs = plan(spec_obj)
    if out_dir is None:
        if not isinstance(spec, (str, os.PathLike)):
            raise UserError("run_sweep: out_dir is needed for a spec given as a dict")
        out_dir = Path(spec).parent / Path(spec).stem
    out_dir = Path(out_dir).resolve()
    if out_dir.exists() and not out_dir.is_dir():
        raise UserError(f"sweep output {out_dir} exists and is not a folder")
    if scheduler is not None and workers is not None:
        raise UserError("--workers is for the local cluster; a cluster at --scheduler has its own workers")
    if workers is not None and workers < 1:
        raise UserError(f"--workers must be at least 1, got {workers}")
    if security is not None and scheduler is None:
        raise UserError("--tls-ca-file/--tls-cert/--tls-key are for a --scheduler tls://... address; "
                        f"the local cluster listens on {LOOPBACK} only" if client is None else
                        "run_sweep: security is for scheduler=; a client brings its own")

    # every existing file is checked before anything runs: another run's file stops the sweep
    todo, finished = [], []
    for run in runs:
        path = out_dir / run.filename
        done = _generations_done(path, run)
        (finished if run_finished(path, run) else todo).append((run, done))
    if todo:  # a read-only folder or run file fails here, not 4 times on the workers
        filesafe.check_folder(out_dir, "sweep output folder")
        for run, _ in todo:
            if (out_dir / run.filename).exists():
                filesafe.target(out_dir / run.filename)

    gens = {run.name: min(done, run.config.es.generations) for run, done in todo + finished}
    progress = Progress(gens, sum(run.config.es.generations for run in runs), on_progress)
    failures, cluster, own_client = [], None, None
    try:
        if todo:  # the cluster first: a missing dask or an unreachable scheduler stops before any output
            distributed = import_distributed()
            if client is None:
                if scheduler is not None:
                    client = own_client = connect(distributed, scheduler, security)
                else:
                    if device is not None:  # the local workers see this machine's devices: check it here
                        choose_context(device)
                    cluster, n, threads = _local_cluster(distributed, workers, len(todo), dashboard_address)
                    client = own_client = distributed.Client(cluster)
                progress.notify(cluster_event(distributed, client, cluster, dashboard_address is not None))
            out_dir.mkdir(parents=True, exist_ok=True)
        if progress_bar:
            progress.bar = tqdm(total=len(runs), initial=len(finished), unit="run", file=sys.stderr,
                                dynamic_ncols=True)
        for run, done in finished:
            progress.notify({"event": "finished", "run": run.name, "status": "skipped", "generations_done": done})
        progress.show()
        while todo:
            rule = relayout_rule(workers, threads, default_workers()) if cluster is not None else None
            failed, paused = _run_on(client, distributed, todo, out_dir, device, progress, rule)
            failures += failed
            if not paused:
                break
            # fewer runs than workers left: a new local cluster gives each of them more of the cores
            own_client.close()
            cluster.close()
            cluster = own_client = None
            gone = {name for name, _ in failures}
            on_disk = ((r, _generations_done(out_dir / r.filename, r)) for r in runs if r.name not in gone)
            todo = [(run, done) for run, done in on_disk if not run_finished(out_dir / run.filename, run)]
            if not todo:
                break
            cluster, n, threads = _local_cluster(distributed, workers, len(todo), dashboard_address)
            client = own_client = distributed.Client(cluster)
            progress.notify({"event": "layout", "workers": n, "threads": threads, "runs": len(todo)})
            progress.notify(cluster_event(distributed, client, cluster, dashboard_address is not None))
    finally:
        if progress.bar is not None:
            progress.bar.close()
        if own_client is not None:
            own_client.close()
        if cluster is not None:
            cluster.close()

    rows = [run_row(out_dir / run.filename, run) for run in runs]
    if out_dir.is_dir():
        write_csv(out_dir / SUMMARY, rows)
        write_csv(out_dir / POINTS, point_rows(rows, spec_obj.keys))
    if failures:
        by_error: dict = {}
        for name, err in failures:
            by_error.setdefault(err, []).append(name)
        raise SweepError(f"{len(failures)} of {len(runs)} runs failed (the rest are done; run the sweep again "
                         "to retry): " + "; ".join(f"{', '.join(names)}: {err}" for err, names in by_error.items()),
                         rows)
    return rows


def longest_first(todo: list) -> list:
    """``todo`` (``[(Run, generations done)]``) in the order to start them: most generations left first.

    A resumed sweep then does not end with its longest run alone on one worker
    while the others idle (longest-processing-time-first scheduling); ties keep
    the spec's order, so a fresh sweep starts its runs as the spec lists them.
    """
    return sorted(todo, key=lambda item: item[1] - item[0].config.es.generations)  # sorted() is stable


def _run_on(client, distributed, todo, out_dir: Path, device, progress: Progress, relayout=None
            ) -> tuple[list, bool]:
    """Submit the runs in ``todo`` and wait for them; returns ``([(name, error)] of the failed ones, paused)``.

    ``relayout`` (``relayout_rule``): after each run ends, when it says yes
    for the runs still going, they are asked to pause after their
    generation in progress (``run_task``'s ``pause``); ``paused`` is then
    true and the caller resumes them on a new cluster.
    """
    topic = f"animat-cl-sweep-{uuid.uuid4().hex[:12]}"
    tag = uuid.uuid4().hex[:8]
    pause = f"animat-cl-pause-{tag}" if relayout is not None else None
    asked, paused = False, []
    events: queue.Queue = queue.Queue()
    client.subscribe_topic(topic, lambda ev: events.put(ev[1]))  # called on the client's event-loop thread
    failures, futures = [], {}

    def drain():
        while True:
            try:
                progress.event(events.get_nowait())
            except queue.Empty:
                return

    try:
        ordered = longest_first(todo)
        for i, (run, _) in enumerate(ordered):  # a higher priority starts first
            fut = client.submit(run_task, str(out_dir / run.filename), run, device, topic, pause,
                                priority=len(ordered) - i,
                                key=f"animat-cl-{run.name}-{tag}", retries=RETRIES, pure=False)
            futures[fut.key] = (fut, run)
        # this client's loop: as_completed's default is the newest client's, and when that one
        # closes first (another sweep in this process) the futures are never reported done
        ac = distributed.as_completed([f for f, _ in futures.values()], loop=client.loop)
        left = len(futures)
        while not ac.is_empty():
            batch = ac.next_batch(block=False)
            if not batch:
                try:  # wait for an event or a short while
                    progress.event(events.get(timeout=0.25))
                except queue.Empty:
                    pass
            drain()
            for fut in batch:
                run = futures[fut.key][1]
                left -= 1
                if fut.status == "finished":
                    res = fut.result()
                    progress.gens[run.name] = res["generations_done"]
                    drain()
                    if res.get("paused"):
                        paused.append(run.name)
                        progress.notify({"event": "paused", "run": run.name,
                                         "generations_done": res["generations_done"]})
                    else:
                        progress.finished(run.name, "done", generations_done=res["generations_done"],
                                          started_from=res["started_from"], seconds=res["seconds"])
                else:
                    try:
                        exc = fut.exception()
                        err = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
                    except Exception as e:  # cancelled
                        err = f"{type(e).__name__}: {e}"
                    failures.append((run.name, err))
                    progress.finished(run.name, "failed", error=err)
                if pause is not None and not asked and relayout(left):
                    distributed.Event(pause, client=client).set()
                    asked = True
        drain()
    except BaseException:
        # Ctrl-C or an error here: stop what has not started; a running task stops with its
        # worker (a local cluster) or finishes its run (a shared cluster), either way safely on disk
        if futures:
            client.cancel([f for f, _ in futures.values()])
        raise
    finally:
        try:
            client.unsubscribe_topic(topic)
        except Exception:
            pass
    return failures, bool(paused)
