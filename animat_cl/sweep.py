"""Parameter sweeps: many evolution runs on a Dask cluster (docs/sweeps.md).

A sweep spec (TOML, or the same as a dict) names a base config, a list of
seeds and a grid of ``"section.key"`` overrides; every (grid point, seed) is
one evolution run with its own run file in the output folder, named after the
point (``es.lam=300_dev.steps=9_seed1.h5``).  Each run is one Dask task that
calls ``animat_cl.evolution`` (``evolve`` for a new file, ``resume`` for an
existing one), so a run whose worker dies is resubmitted and continues from
its last checkpoint, and running the same sweep again skips the finished runs
and resumes the unfinished ones.

``dask.distributed`` is an optional dependency (``pip install
'animat-cl[sweep]'``) and is imported only when a sweep is run; loading and
checking a spec (``load_spec``, ``plan``) works without it.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import os
import queue
import re
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from . import filesafe
from .config import Config, read_toml
from .errors import UserError

INSTALL_HINT = "pip install 'animat-cl[sweep]'"
SPEC_KEYS = ("base", "seeds", "grid")
RETRIES = 3
SUMMARY = "summary.csv"
POINTS = "summary-points.csv"
_NAME_BAD = re.compile(r"[^A-Za-z0-9._=+-]")
_MAX_SEED = 2**63 - 1  # runfile.MAX_SEED


class SpecError(UserError):
    """A sweep spec that cannot be run: a bad key, seed, grid value or run name."""


class SweepError(RuntimeError):
    """Some runs of a sweep failed (after Dask's retries); the others are done and summarised.

    ``rows``: the summary rows of every run, as ``run_sweep`` returns them.
    """

    def __init__(self, message: str, rows: list | None = None):
        super().__init__(message)
        self.rows = rows or []


@dataclass(frozen=True)
class Run:
    """One run of a sweep: a grid point (``values``: ``(("es.lam", 300), ...)``) and a seed."""

    name: str          # file stem, e.g. "es.lam=300_dev.steps=9_seed1"
    values: tuple      # ((key, value), ...) in the spec's grid order, values as the config holds them
    seed: int
    config: Config

    @property
    def filename(self) -> str:
        return self.name + ".h5"

    @property
    def point(self) -> str:
        """The grid point alone, e.g. "es.lam=300, dev.steps=9" ("base" for an empty grid)."""
        return ", ".join(f"{k}={_fmt_value(v)}" for k, v in self.values) or "base"


@dataclass(frozen=True)
class Spec:
    """A checked sweep spec: the base config, the seeds and the grid (key -> values)."""

    base: Config
    seeds: tuple
    grid: tuple        # ((key, (value, ...)), ...)
    source: str        # the spec file, or "sweep spec" for a dict: used in messages

    @property
    def keys(self) -> tuple:
        return tuple(k for k, _ in self.grid)


# ------------------------------------------------------------------ the spec

def _fmt_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v) if isinstance(v, float) else str(v)


def _field_names() -> dict:
    return {sec: [f.name for f in dataclasses.fields(typ)] for sec, typ in Config.sections().items()}


def _flatten_grid(grid: dict, where: str) -> list:
    """``{"es.lam": [...]}`` and ``{"es": {"lam": [...]}}`` (TOML dotted keys) both give ``[("es.lam", [...])]``."""
    out = []
    for key, values in grid.items():
        if isinstance(values, dict):  # unquoted es.lam = [...] in TOML, or [grid.es]
            for sub, v in values.items():
                if isinstance(v, dict):
                    raise SpecError(f"{where}: grid key {key}.{sub} is nested too deeply; use \"section.key\"")
                out.append((f"{key}.{sub}", v))
        else:
            out.append((key, values))
    return out


def load_spec(spec, base_dir=None) -> Spec:
    """Read and check a sweep spec: a TOML file path or a dict of the same shape.

    ``base`` (a config TOML path, relative to the spec file, or to ``base_dir``
    / the current folder for a dict; or a table of config sections),
    ``seeds`` (a non-empty list of distinct integers >= 0) and ``grid``
    (``"section.key" = [values]``, optional).  Raises ``SpecError`` with one
    clear line for anything wrong.
    """
    if isinstance(spec, (str, os.PathLike)):
        path = Path(spec)
        data = read_toml(path, "sweep spec")
        where, base_dir = f"sweep spec {path}", path.parent
    elif isinstance(spec, dict):
        data, where = spec, "sweep spec"
        base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
    else:
        raise SpecError(f"sweep spec must be a TOML file or a dict, got {type(spec).__name__}")

    unknown = [k for k in data if k not in SPEC_KEYS]
    if unknown:
        raise SpecError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(SPEC_KEYS)})")

    base = data.get("base")
    if base is None:
        base_cfg = Config()
    elif isinstance(base, str):
        bpath = Path(base)
        if not bpath.is_absolute():
            bpath = base_dir / bpath
        try:
            base_cfg = Config.from_toml(bpath)
        except UserError as e:
            raise SpecError(f"{where}: base: {e}") from None
    elif isinstance(base, dict):
        try:
            base_cfg = Config.from_dict(base)
        except UserError as e:
            raise SpecError(f"{where}: base: {e}") from None
    else:
        raise SpecError(f"{where}: base must be a config file name or a table of config sections, "
                         f"got {type(base).__name__}")

    if "seeds" not in data:
        raise SpecError(f"{where}: seeds is missing (e.g. seeds = [1, 2, 3, 4])")
    seeds = data["seeds"]
    if not isinstance(seeds, list) or not seeds:
        raise SpecError(f"{where}: seeds must be a non-empty list of integers, got {seeds!r}")
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, int):
            raise SpecError(f"{where}: seeds must be a non-empty list of integers; {s!r} is a {type(s).__name__}")
        if not 0 <= s <= _MAX_SEED:
            raise SpecError(f"{where}: seed {s} is out of range (0 to 2**63 - 1)")
    dup = sorted({s for s in seeds if seeds.count(s) > 1})
    if dup:
        raise SpecError(f"{where}: seed {dup[0]} is listed more than once")

    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        raise SpecError(f"{where}: grid must be a table of \"section.key\" = [values], got {type(grid).__name__}")
    fields = _field_names()
    items = []
    for key, values in _flatten_grid(grid, where):
        sec, dot, name = key.partition(".")
        if not dot or "." in name:
            raise SpecError(f"{where}: grid key {key!r} is not \"section.key\" (e.g. \"es.lam\")")
        if sec not in fields:
            raise SpecError(f"{where}: grid key {key!r}: unknown config section {sec!r} "
                             f"(known: {', '.join(fields)})")
        if name not in fields[sec]:
            raise SpecError(f"{where}: grid key {key!r} is not a config field ({sec} has: {', '.join(fields[sec])})")
        if any(k == key for k, _ in items):
            raise SpecError(f"{where}: grid key {key!r} is given twice")
        if not isinstance(values, list) or not values:
            raise SpecError(f"{where}: grid {key} must be a non-empty list of values, got {values!r}")
        items.append((key, tuple(values)))
    return Spec(base_cfg, tuple(seeds), tuple(items), where)


def _overrides(pairs) -> dict:
    out: dict = {}
    for key, value in pairs:
        sec, _, name = key.partition(".")
        out.setdefault(sec, {})[name] = value
    return out


def plan(spec: Spec) -> list[Run]:
    """Every run of the sweep, grid points in order (the last grid key varies fastest), then seeds.

    Each point's config is built (``Config.from_dict`` checks every value)
    before anything runs; a bad value or combination raises ``SpecError``
    naming the point.
    """
    import itertools

    keys = spec.keys
    runs, names = [], {}
    for combo in itertools.product(*(values for _, values in spec.grid)):
        pairs = list(zip(keys, combo))
        label = ", ".join(f"{k}={v!r}" for k, v in pairs)
        try:
            cfg = spec.base.replace(**_overrides(pairs)) if pairs else spec.base
        except UserError as e:
            raise SpecError(f"{spec.source}: grid point {label}: {e}") from None
        # the values as the config holds them (an int given for a float field is a float)
        values = tuple((k, getattr(getattr(cfg, k.split(".")[0]), k.split(".")[1])) for k in keys)
        stem = "_".join(f"{k}={_fmt_value(v)}" for k, v in values)
        for seed in spec.seeds:
            name = _NAME_BAD.sub("-", f"{stem}_seed{seed}" if stem else f"seed{seed}")
            size = len(f"{name}.h5".encode())
            if size > filesafe.MAX_NAME_BYTES:  # else every worker fails on it, after the spec was accepted
                raise SpecError(f"{spec.source}: grid point {label}: its run file name is {size} bytes, at most "
                                f"{filesafe.MAX_NAME_BYTES}; put grid keys with a single value into base instead")
            if name in names:
                raise SpecError(f"{spec.source}: grid points {names[name]} and {label} give the same run "
                                 f"name {name!r} (duplicate values?)")
            names[name] = label
            runs.append(Run(name, values, int(seed), cfg))
    return runs


# ------------------------------------------------- one run (a Dask task)

def _without_generations(cfg: Config) -> dict:
    d = cfg.to_dict()
    d["es"].pop("generations")
    return d


def config_diff(a: Config, b: Config) -> list[str]:
    """``["es.lam: 300 vs 1000", ...]`` for every field that differs."""
    da, db = a.to_dict(), b.to_dict()
    return [f"{sec}.{k}: {da[sec][k]!r} vs {db[sec][k]!r}" for sec in da for k in da[sec] if da[sec][k] != db[sec][k]]


def check_existing(path, run: Run) -> int:
    """Generations done in the existing run file ``path`` of ``run``; ``UserError`` if it is another run.

    The file must hold the run's seed and config; only ``es.generations`` may
    differ (the ES does not depend on it: a run can be extended by asking for
    more generations in the spec).
    """
    from . import runfile

    stored, seed = runfile.read_config(path)
    if seed != run.seed or _without_generations(stored) != _without_generations(run.config):
        what = [f"seed: {seed} vs {run.seed}"] if seed != run.seed else []
        what += [d for d in config_diff(stored, run.config) if not d.startswith("es.generations:")]
        raise UserError(f"{path} holds another run than the sweep's {run.name} (file vs spec: {'; '.join(what)}); "
                         "move it away or choose another output folder")
    return runfile.read_info(path).generations_done


def _emit(topic, msg: dict) -> None:
    """An event for the client's progress display (nothing outside a Dask worker)."""
    if topic is None:
        return
    try:
        from distributed import get_worker

        worker = get_worker()
        worker.log_event(topic, {**msg, "worker": worker.address})
    except Exception:  # not in a worker, or the worker is shutting down: progress only
        pass


def run_task(path: str, run: Run, device=None, topic=None) -> dict:
    """Bring one run to ``run.config.es.generations`` generations; the body of a sweep task.

    Idempotent: no file, ``evolve`` it; a file, check it is this run and
    ``resume`` it (nothing to do when it is complete).  The run's lock
    (``filesafe.run_lock``, the one ``evolve``/``resume`` take) is held
    throughout; a second task of the same run waits for it (Dask may run a
    task twice at once: a worker it lost touch with keeps running; a sweep
    restarted while the old one's tasks still run on a shared cluster), then
    finds the run done or further on.  Temporary files from a killed worker
    are removed when the lock is taken.  The Evaluator (the OpenCL context)
    is made by evolve/resume, here in the worker.
    """
    from .evolution import evolve, resume

    path = Path(path)
    target = run.config.es.generations
    t0 = time.perf_counter()
    with filesafe.run_lock(path, wait=True):
        start = check_existing(path, run) if path.exists() else None
        _emit(topic, {"event": "start", "run": run.name, "generations_done": start or 0, "target": target})

        def on_generation(g, stats):
            _emit(topic, {"event": "generation", "run": run.name, "generation": int(g), "target": target,
                          "best_distance": stats["best_distance"]})

        if start is None:
            done = evolve(path, run.config, run.seed, device=device, on_generation=on_generation)
        elif start < target:  # resume swims with the file's own config (es.generations may differ)
            done = resume(path, target, device=device, on_generation=on_generation)
        else:
            done = start
    return {"run": run.name, "generations_done": int(done), "started_from": start or 0,
            "seconds": time.perf_counter() - t0}


# ----------------------------------------------------------------- summary

def run_row(path, run: Run) -> dict:
    """The summary row of one run, from its run file (the numbers of ``animat-cl info --json``)."""
    from . import runfile

    row = {"run": run.filename, **dict(run.values), "seed": run.seed}
    if not Path(path).exists():
        return {**row, "generations": 0, "best_distance": math.nan, "best_fitness": math.nan,
                "robust_mean": math.nan, "robust_sd": math.nan, "robust_seeds": 0, "seconds": 0.0}
    info = runfile.read_info(path)
    h = info.history
    last = info.generations_done - 1
    r = info.robust or {"mean": math.nan, "sd": math.nan, "seeds": 0}
    return {**row, "generations": info.generations_done,
            "best_distance": float(h["best_distance"][last]) if last >= 0 else math.nan,
            "best_fitness": float(h["best_fitness"][last]) if last >= 0 else math.nan,
            "robust_mean": r["mean"], "robust_sd": r["sd"], "robust_seeds": r["seeds"],
            "seconds": math.fsum(float(x) for x in h["seconds_total"])}


def point_rows(rows: list[dict], keys) -> list[dict]:
    """Per grid point: seeds, how many best parents swam, mean and std (ddof 1) of the last best distance
    and of the runs' robust means (the final best's many-seed mean, runfile.ROBUST_ATTRS)."""
    groups: dict = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    out = []
    for vals, rs in groups.items():
        d = [r["best_distance"] for r in rs if not math.isnan(r["best_distance"])]
        mean, std = _mean_std(d)
        robust_mean, robust_std = _mean_std([r["robust_mean"] for r in rs if not math.isnan(r["robust_mean"])])
        out.append({**dict(zip(keys, vals)), "seeds": len(rs), "swum": len(d),
                    "generations": min(r["generations"] for r in rs),
                    "mean_best_distance": mean, "std_best_distance": std,
                    "mean_robust_mean": robust_mean, "std_robust_mean": robust_std})
    return out


def _mean_std(d: list) -> tuple[float, float]:
    """Mean and sample std (ddof 1) of a list; NaN where undefined."""
    mean = math.fsum(d) / len(d) if d else math.nan
    std = math.sqrt(math.fsum((x - mean) ** 2 for x in d) / (len(d) - 1)) if len(d) > 1 else math.nan
    return mean, std


def _csv_value(v) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    return _fmt_value(v)


def write_csv(path, rows: list[dict]) -> None:
    """``rows`` as CSV (floats in full precision, NaN as ``nan``), written atomically."""
    path = Path(path)
    buf = io.StringIO()
    if rows:
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(list(rows[0]))
        for r in rows:
            w.writerow([_csv_value(v) for v in r.values()])
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(buf.getvalue())
    os.replace(tmp, path)


def _num(v) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    return _fmt_value(v)


def format_table(rows: list[dict]) -> str:
    """Rows as an aligned text table."""
    if not rows:
        return "(no runs)"
    cols = list(rows[0])
    cells = [[_num(r[c]) for c in cols] for r in rows]
    width = [max(len(c), *(len(x[i]) for x in cells)) for i, c in enumerate(cols)]
    line = (lambda xs: "  ".join(x.rjust(w) for x, w in zip(xs, width)).rstrip())
    return "\n".join([line(cols), line(["-" * w for w in width])] + [line(x) for x in cells])


# --------------------------------------------------------------- the sweep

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


def _local_cluster(distributed, workers: int, dashboard_address=None):
    # one task per process, and one PoCL thread per process: n workers on n cores
    env = {var: os.environ.get(var, "1") for var in ("POCL_MAX_PTHREAD_COUNT", "POCL_CPU_MAX_CU_NUM")}
    return distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                    dashboard_address=dashboard_address, env=env)


def _connect(distributed, scheduler: str):
    try:
        if scheduler.endswith(".json") and Path(scheduler).is_file():
            return distributed.Client(scheduler_file=scheduler)
        return distributed.Client(scheduler)
    except (OSError, TimeoutError, ValueError) as e:
        raise UserError(f"cannot reach the Dask scheduler {scheduler}: {' '.join(str(e).split())}") from None


def run_sweep(spec, out_dir=None, scheduler=None, workers=None, client=None, on_progress=None, device=None,
              progress_bar=False, dashboard_address=None) -> list[dict]:
    """Run a sweep; returns one summary row per run (and writes ``summary.csv``, ``summary-points.csv``).

    ``spec``: a spec file or dict (``load_spec``); ``out_dir``: the run files'
    folder (default for a file: next to it, named after its stem).  The
    cluster: ``client`` (a ``distributed.Client`` you hold), else
    ``scheduler`` (an address or a scheduler JSON file), else a new
    ``LocalCluster`` of ``workers`` processes (default one per core).
    ``on_progress(event)`` is called in this thread with dicts: ``start``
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

    # every existing file is checked before anything runs: another run's file stops the sweep
    todo, finished = [], []
    for run in runs:
        path = out_dir / run.filename
        done = check_existing(path, run) if path.exists() else 0
        (finished if done >= run.config.es.generations else todo).append((run, done))
    if todo:  # a read-only folder or run file fails here, not 4 times on the workers
        filesafe.check_folder(out_dir, "sweep output folder")
        for run, _ in todo:
            if (out_dir / run.filename).exists():
                filesafe.target(out_dir / run.filename)

    notify = on_progress or (lambda event: None)
    events: queue.Queue = queue.Queue()
    gens = {run.name: min(done, run.config.es.generations) for run, done in todo + finished}
    total_gens = sum(run.config.es.generations for run in runs)
    failures, bar, cluster, own_client = [], None, None, None
    try:
        if todo:  # the cluster first: a missing dask or an unreachable scheduler stops before any output
            distributed = import_distributed()
            if client is None:
                if scheduler is not None:
                    client = own_client = _connect(distributed, scheduler)
                else:
                    if device is not None:  # the local workers see this machine's devices: check it here
                        from .evaluator import choose_context

                        choose_context(device)
                    cluster = _local_cluster(distributed, workers or default_workers(), dashboard_address)
                    client = own_client = distributed.Client(cluster)
            out_dir.mkdir(parents=True, exist_ok=True)
        if progress_bar:
            from tqdm import tqdm

            bar = tqdm(total=len(runs), initial=len(finished), unit="run", file=sys.stderr, dynamic_ncols=True)

        def show():
            if bar is not None:
                bar.set_postfix_str(f"{sum(gens.values())}/{total_gens} generations", refresh=False)
                bar.refresh()

        for run, done in finished:
            notify({"event": "finished", "run": run.name, "status": "skipped", "generations_done": done})
        show()
        if todo:
            failures = _run_on(client, distributed, todo, out_dir, device, events, notify, gens, bar, show)
    finally:
        if bar is not None:
            bar.close()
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


def _run_on(client, distributed, todo, out_dir, device, events, notify, gens, bar, show) -> list:
    """Submit the runs in ``todo`` and wait for them; returns ``[(name, error)]`` of the failed ones."""
    topic = f"animat-cl-sweep-{uuid.uuid4().hex[:12]}"
    tag = uuid.uuid4().hex[:8]
    client.subscribe_topic(topic, lambda ev: events.put(ev[1]))  # called on the client's event-loop thread
    failures, futures = [], {}

    def handle(ev):
        # events and results travel separately: an event may come after its task's result
        if ev.get("event") == "generation":
            gens[ev["run"]] = max(gens.get(ev["run"], 0), ev["generation"] + 1)
        elif ev.get("event") == "start":
            gens[ev["run"]] = max(gens.get(ev["run"], 0), ev["generations_done"])
        notify(dict(ev))
        show()

    def drain():
        while True:
            try:
                handle(events.get_nowait())
            except queue.Empty:
                return

    try:
        for run, _ in todo:
            fut = client.submit(run_task, str(out_dir / run.filename), run, device, topic,
                                key=f"animat-cl-{run.name}-{tag}", retries=RETRIES, pure=False)
            futures[fut.key] = (fut, run)
        ac = distributed.as_completed([f for f, _ in futures.values()])
        while not ac.is_empty():
            batch = ac.next_batch(block=False)
            if not batch:
                try:  # wait for an event or a short while
                    handle(events.get(timeout=0.25))
                except queue.Empty:
                    pass
            drain()
            for fut in batch:
                run = futures[fut.key][1]
                if fut.status == "finished":
                    res = fut.result()
                    gens[run.name] = res["generations_done"]
                    drain()
                    notify({"event": "finished", "run": run.name, "status": "done",
                            "generations_done": res["generations_done"], "started_from": res["started_from"],
                            "seconds": res["seconds"]})
                else:
                    try:
                        exc = fut.exception()
                        err = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
                    except Exception as e:  # cancelled
                        err = f"{type(e).__name__}: {e}"
                    failures.append((run.name, err))
                    notify({"event": "finished", "run": run.name, "status": "failed", "error": err})
                if bar is not None:
                    bar.update(1)
                show()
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
    return failures
