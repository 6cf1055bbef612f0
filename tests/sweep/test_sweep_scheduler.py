"""``animat-cl sweep --scheduler``: a real ``dask scheduler`` and ``dask worker`` on
127.0.0.1, started here and stopped at the end; an unreachable scheduler;
two sweeps sharing one output folder.

Every run is tiny (mu 3, lambda 6, 3 generations, t_sim 4, 6 development
steps).  The cluster processes are started in their own session and stopped
by their process group at the end of the module, whatever happens; the
scheduler also stops itself after 10 idle minutes and the worker 60 s after
losing the scheduler, and every test runs under a hang guard.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from animat_cl.store import runfile
from animat_cl.cli import main
from animat_cl.run import evolve
from animat_cl.sweep import load_spec, plan, run_sweep

from helpers import dask_env, scheduler_address, HAS_DEVICE
from test_sweep import BASE_TOML, HISTORY, hang_guard

pytestmark = pytest.mark.skipif(not HAS_DEVICE, reason="no OpenCL device")

START_LIMIT_S = 90


def dask_command(*args) -> list[str]:
    """``dask ARGS`` with this interpreter (the ``dask`` script may not be on PATH)."""
    return [sys.executable, "-m", "dask", *args]


def stop(proc: subprocess.Popen) -> None:
    """SIGTERM to the process group we started, then SIGKILL if it lingers."""
    if proc.poll() is not None:
        return
    for sig, wait in ((signal.SIGTERM, 20), (signal.SIGKILL, 10)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def dask_processes(d: Path, scheduler_args, worker_args):
    """A ``dask scheduler`` (``scheduler_args``, its file in ``d``) and a ``dask worker`` (``worker_args`` after
    the scheduler's address) started in ``d``, logging to ``d/cluster.log``; yields (address, scheduler file),
    and stops both at the end."""
    sched_file = d / "scheduler.json"
    env = dask_env()
    log = open(d / "cluster.log", "w")
    procs = []
    try:
        procs.append(subprocess.Popen(
            dask_command("scheduler", *scheduler_args, "--scheduler-file", str(sched_file), "--idle-timeout", "600s"),
            env=env, cwd=d, stdout=log, stderr=subprocess.STDOUT, start_new_session=True))
        address = scheduler_address(sched_file, procs[0], d / "cluster.log", START_LIMIT_S)
        procs.append(subprocess.Popen(dask_command("worker", address, *worker_args), env=env, cwd=d, stdout=log,
                                      stderr=subprocess.STDOUT, start_new_session=True))
        yield address, sched_file
    finally:
        for p in reversed(procs):
            stop(p)
        log.close()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """``(address, scheduler_file)`` of a scheduler with two one-thread worker processes on 127.0.0.1."""
    distributed = pytest.importorskip("distributed")
    d = tmp_path_factory.mktemp("dask")
    with dask_processes(d, ("--host", "127.0.0.1", "--port", "0", "--no-dashboard"),
                        ("--nworkers", "2", "--nthreads", "1", "--no-dashboard", "--death-timeout", "60s",
                         "--local-directory", str(d / "work"))) as (address, sched_file):
        with distributed.Client(address, timeout=START_LIMIT_S) as client:
            client.wait_for_workers(2, timeout=START_LIMIT_S)
        yield address, sched_file


def write_spec(folder: Path, seeds=(5, 6), name="sweep.toml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "base.toml").write_text(BASE_TOML)
    (folder / name).write_text(f'base = "base.toml"\nseeds = {list(seeds)}\n')
    return folder / name


def histories(folder: Path, names) -> dict:
    return {n: {k: runfile.read_info(folder / f"{n}.h5").history[k].tolist() for k in HISTORY} for n in names}


@pytest.fixture(scope="module")
def solo_histories(tmp_path_factory):
    """The runs of seeds 5, 6 and 9 made by ``evolve`` in this process, no Dask: what every sweep must give."""
    d = tmp_path_factory.mktemp("solo")
    spec = write_spec(d, seeds=(5, 6, 9))
    out = {}
    for run in plan(load_spec(spec)):
        evolve(d / run.filename, run.config, run.seed)
        out[run.name] = {k: runfile.read_info(d / run.filename).history[k].tolist() for k in HISTORY}
    return out


def same(a, b) -> bool:
    return all(np.array_equal(np.asarray(a[n][k], float), np.asarray(b[n][k], float), equal_nan=True)
               for n in a for k in HISTORY)


@pytest.mark.parametrize("via", ["address", "scheduler-file"])
def test_cli_sweep_on_an_existing_cluster(cluster, solo_histories, tmp_path, capsys, via):
    address, sched_file = cluster
    spec = write_spec(tmp_path)
    with hang_guard():
        rc = main(["sweep", str(spec), "--scheduler", address if via == "address" else str(sched_file),
                   "--quiet"])
    assert rc == 0, capsys.readouterr().err
    out = tmp_path / "sweep"
    names = ["seed5", "seed6"]
    assert sorted(p.name for p in out.glob("*.h5")) == [f"{n}.h5" for n in names]
    assert same(histories(out, names), {n: solo_histories[n] for n in names})
    with open(out / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["run"] for r in rows] == ["seed5.h5", "seed6.h5"] and all(r["generations"] == "3" for r in rows)
    # the runs ran on the cluster's workers (their own processes), not here
    devices = {runfile.read_info(out / f"{n}.h5").device for n in names}
    assert devices and all(devices)


def test_unreachable_scheduler_exits_2_and_writes_nothing(tmp_path, capsys):
    pytest.importorskip("distributed")
    import dask

    spec = write_spec(tmp_path)
    addr = f"tcp://127.0.0.1:{free_port()}"             # nothing listens there
    t0 = time.monotonic()
    with hang_guard(), dask.config.set({"distributed.comm.timeouts.connect": "3s"}):
        rc = main(["sweep", str(spec), "--scheduler", addr, "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    assert "cannot reach the Dask scheduler" in err and addr in err and "Traceback" not in err
    assert not (tmp_path / "sweep").exists()             # the cluster is checked before any output
    assert time.monotonic() - t0 < 60
    # a scheduler file that names a dead scheduler: the same one line
    dead = tmp_path / "dead.json"
    dead.write_text(json.dumps({"type": "Scheduler", "address": addr}))
    with hang_guard(), dask.config.set({"distributed.comm.timeouts.connect": "3s"}):
        assert main(["sweep", str(spec), "--scheduler", str(dead), "--quiet"]) == 2
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err


def test_two_sweeps_at_once_into_one_folder(cluster, solo_histories, tmp_path):
    # the same spec twice at the same time on one cluster: every run is written by one
    # task at a time (the run lock), the other finds it done; both end with all runs complete
    address, _ = cluster
    spec = write_spec(tmp_path)
    results, errors = {}, []

    def sweep_once(tag):
        try:
            results[tag] = run_sweep(spec, scheduler=address)
        except BaseException as e:  # noqa: BLE001 - reported below
            errors.append(e)

    with hang_guard():
        threads = [threading.Thread(target=sweep_once, args=(t,)) for t in ("a", "b")]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    assert not errors, errors
    names = ["seed5", "seed6"]
    out = tmp_path / "sweep"
    assert same(histories(out, names), {n: solo_histories[n] for n in names})
    for rows in results.values():
        assert [r["generations"] for r in rows] == [3, 3]
    assert not list(out.glob("*.tmp")) and not list(out.glob(".*.new*"))


def test_a_sweep_outlives_a_newer_client_in_its_process(cluster, solo_histories, tmp_path):
    # a sweep on client A while a newer client B of the same process closes mid-sweep: the sweep
    # waits for its futures on A's event loop, not on the newest client's (which dies with B);
    # on B's loop its finished futures were never reported and two sweeps in one process hung
    distributed = pytest.importorskip("distributed")
    address, _ = cluster
    spec = write_spec(tmp_path)
    a = distributed.Client(address, timeout=START_LIMIT_S)  # not `with`: that makes it the current client
    b = distributed.Client(address, timeout=START_LIMIT_S)
    try:
        assert distributed.default_client() is b  # the newer one is the default

        def close_b(ev):
            if ev["event"] == "start" and b.status != "closed":
                b.close()

        rows, errors = [], []

        def sweep():
            try:
                rows.extend(run_sweep(spec, client=a, on_progress=close_b))
            except BaseException as e:  # noqa: BLE001 - reported below
                errors.append(e)

        t = threading.Thread(target=sweep, daemon=True)
        t.start()
        t.join(timeout=120)  # the two tiny runs take seconds
        assert not t.is_alive(), "the sweep never saw its runs finish"
    finally:
        b.close()
        a.close()
    assert not errors, errors
    assert [r["generations"] for r in rows] == [3, 3]
    assert same(histories(tmp_path / "sweep", ["seed5", "seed6"]),
                {n: solo_histories[n] for n in ("seed5", "seed6")})


def test_a_second_spec_adds_its_runs_and_leaves_the_first_alone(cluster, solo_histories, tmp_path):
    address, _ = cluster
    first = write_spec(tmp_path, seeds=(5, 6), name="first.toml")
    second = write_spec(tmp_path, seeds=(6, 9), name="second.toml")  # seed 6 is shared
    out = tmp_path / "runs"
    with hang_guard():
        run_sweep(first, out, scheduler=address)
        before = {n: (out / f"{n}.h5").read_bytes() for n in ("seed5", "seed6")}
        rows = run_sweep(second, out, scheduler=address)
    assert [r["run"] for r in rows] == ["seed6.h5", "seed9.h5"]       # the summary is the last sweep's
    assert {n: (out / f"{n}.h5").read_bytes() for n in before} == before  # finished runs untouched
    assert same(histories(out, ["seed5", "seed6", "seed9"]), solo_histories)
    assert not (out / ".locks").exists()                                # no run is being written
