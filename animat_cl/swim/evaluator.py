"""Swim whole batches of bodies in one OpenCL launch (kernels/swim.cl).

The device is chosen by ``device.choose_context`` (the ``device`` argument,
else ``PYOPENCL_CTX``, else PoCL's CPU device).  The program is built once
per ``Evaluator``, with the model constants of its ``Config`` compiled in.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from animat_cl.config import Config
from animat_cl.swim.body import Body
from animat_cl.swim.device import POCL_PLATFORM, DeviceError, choose_context, device_label, kernel_dir
from animat_cl.swim import lanes
from animat_cl.swim.pack import META, Batch, pack

# Explicit Runge-Kutta schemes whose stage s+1 is taken at y + A[s+1] dt k_s.
TABLEAUS = {
    "midpoint": ((0.0, 0.5, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), 2),
    "rk4": ((0.0, 0.5, 0.5, 1.0), (1 / 6, 1 / 3, 1 / 3, 1 / 6), 4),
}
# Scratch reals per cell and per CPG (cscr and gscr in swim.cl's layout header).
SCRATCH = {"semi-implicit-euler": (2, 2), "midpoint": (14, 8), "rk4": (14, 8)}
# The swim kernel's arguments in order; _run binds them by these names, and
# tests/swim/test_kernel_args.py checks the table against the built kernel.
KERNEL_ARGS = ("n_units", "n_steps", "record_every", "units", "meta", "state", "cpg", "partner", "src", "L0", "out_len",
               "in_idx", "rc", "rp", "rn", "rh", "deg", "mcnt", "mcos", "msin", "real_matrix",
               "fscr", "cscr", "gscr", "yscr", "com", "status", "rec", "fold_every", "centre", "pscr", "fold")


@dataclass
class SwimResult:
    """Outcome of one ``evaluate`` call, in the order of the bodies given.

    distance (n,) float64: centre-of-mass displacement over t_sim (NaN if diverged)
    diverged (n,) bool:    a non-finite state stopped the body
    steps    (n,) int64:   integrator steps completed
    seconds  float:        wall time of the launch (upload, run, download)
    fold     (n,) int64:   with ``evaluate(..., fold_every=E)``: the first frame
                           (every E steps from t = 0, as ``simulate(body, E)``
                           records them) in which the outer ring crosses itself,
                           -1 if none (kernels/fold.cl); None when not checked
    """

    distance: np.ndarray
    diverged: np.ndarray
    steps: np.ndarray
    seconds: float
    fold: np.ndarray | None = None


@dataclass
class Trajectory:
    """A recorded swim: t (T,), positions (T, n, 2), cpg (T, k, 2) = (u, v); NaN after a divergence."""

    t: np.ndarray
    positions: np.ndarray
    cpg: np.ndarray
    diverged: bool


class Evaluator:
    """Builds kernels/swim.cl for one config and device; swims batches of bodies.

    ``kernels``: the folder with swim.cl and its includes (default ``kernel_dir()``; bench/kernel_ab.py
    builds an edited copy beside it).
    """

    def __init__(self, config: Config | None = None, device=None, extra_options=(), kernels=None):
        import pyopencl as cl

        self.config = config or Config()
        self.context = choose_context(device)
        self.device = self.context.devices[0]
        self.device_name = device_label(self.context)
        self.fp64 = self.config.swim.precision == "float64"
        if self.fp64 and not self.device.double_fp_config:
            raise DeviceError(f"device {self.device_name} has no float64 support; use swim.precision = 'float32'")
        self.real = np.float64 if self.fp64 else np.float32
        self.fold_check = bool(self.device.double_fp_config)  # kernels/fold.cl decides in double
        self.queue = cl.CommandQueue(self.context)
        self.extra_options = list(extra_options)  # e.g. bench/generation.py's -DBENCH_NO_* cost split
        self.kernels = Path(kernels) if kernels is not None else kernel_dir()
        src = (self.kernels / "swim.cl").read_text()
        self.lanes = self.config.swim.lanes
        try:
            self._build(src)
        except (cl.Error, AttributeError) as e:  # pyopencl names a missing kernel with an AttributeError
            if not self.lanes:
                raise
            # Lanes are a speed setting (results are bit for bit the same without them): a compiler that
            # cannot build them gets the one-body kernel.
            warnings.warn(f"{self.device_name}: the lane kernel (swim.lanes = {self.lanes}) did not build, so "
                          f"bodies swim one per work-item ({type(e).__name__}: {str(e).splitlines()[0][:200]})",
                          RuntimeWarning, stacklevel=2)
            self.lanes = 0
            self._build(src)
        self.is_cpu = bool(self.device.type & cl.device_type.CPU)
        self.max_launch_bytes = None  # None: launch_budget() from the device
        self.last_launches = 0

    def _build(self, src: str) -> None:
        """``program`` and ``kernel`` from swim.cl's source, with ``build_options()``."""
        import pyopencl as cl

        self.program = cl.Program(self.context, src).build(options=self.build_options())
        self.kernel = self.program.swim

    def build_options(self) -> list[str]:
        """Compiler options: precision, layout indices and the model constants."""
        cfg = self.config
        b, c, w = cfg.body, cfg.cpg, cfg.swim
        opts = [f"-I{self.kernels}"]
        if self.fp64:
            opts.append("-DUSE_FP64")
        if self.device.platform.name == POCL_PLATFORM:
            opts.append("-DANIMAT_BUILTIN_MATH")
        if self.fold_check:
            opts.append("-DFOLD_CHECK")
        if self.lanes:
            opts.append(f"-DVW={self.lanes}")
        opts += [f"-DM_{name.upper()}={i}" for i, name in enumerate(META)] + [f"-DMETA_LEN={len(META)}"]
        consts = {
            "STIFF": b.stiffness, "DAMP": b.damping, "SHORTF": b.rest_short / b.rest_normal - 1.0,
            "INV_MASS": 1.0 / b.mass, "DRAG_T": w.drag_t, "DRAG_N": w.drag_n,
            "CPG_K": c.k, "OMEGA": c.omega, "LAM_RHO2": c.lam / c.rho**2, "RHO2_SIGMA": c.rho**2 * c.sigma,
            "INV_AMP": 1.0 / (c.rho * np.sqrt(c.sigma)), "DT": w.dt,
        }
        if b.stroke == "bounded":
            opts.append("-DSTROKE_BOUNDED")
            consts["REST_N"] = b.rest_normal
        if w.integrator == "semi-implicit-euler":
            opts.append("-DINTEGRATOR_EULER")
        else:
            a, wt, stages = TABLEAUS[w.integrator]
            consts.update({f"RK_A{i}": a[i] for i in (1, 2, 3)})
            consts.update({f"RK_B{i}": wt[i] for i in range(4)})
            opts.append(f"-DN_STAGES={stages}")
        cell_w, cpg_w = SCRATCH[w.integrator]
        opts += [f"-DCELL_W={cell_w}", f"-DCPG_W={cpg_w}"]
        opts += [f"-D{k}={float(v)!r}" for k, v in consts.items()]
        return opts + self.extra_options

    def _run(self, batch: Batch, record_every: int, fold_every: int = 0, unit_table=None):
        """One launch; ``unit_table`` (U, 2) from ``lanes.units`` (default: ``lanes.one_per_body``)."""
        import pyopencl as cl

        mf = cl.mem_flags
        real = self.real
        n_bodies = batch.n_bodies
        n_cells, n_cpg = batch.total("n_cells"), batch.total("n_cpg")
        cell_w, cpg_w = SCRATCH[self.config.swim.integrator]

        def buf(a, write=False):
            a = np.ascontiguousarray(a)
            if a.size == 0:
                a = np.zeros(1, a.dtype)
            flags = (mf.READ_WRITE if write else mf.READ_ONLY) | mf.COPY_HOST_PTR
            return cl.Buffer(self.context, flags, hostbuf=a)

        def scratch(n, dtype=real):
            return cl.Buffer(self.context, mf.READ_WRITE, size=max(1, n) * np.dtype(dtype).itemsize)

        n_steps = self.config.swim.n_steps
        n_rec = n_steps // record_every + 1 if record_every > 0 else 0
        rec_size = n_rec * 2 * (n_cells + n_cpg)
        rec_host = np.full(max(rec_size, 1), np.nan, real)
        state = buf(batch.state, True)
        cpg = buf(batch.cpg_state, True)
        rec = buf(rec_host, True)
        com = np.zeros(4 * n_bodies, real)
        status = np.zeros(2 * n_bodies, np.int32)
        com_d, status_d = scratch(len(com)), scratch(len(status), np.int32)
        fold = np.zeros(n_bodies, np.int32)
        fold_d = scratch(n_bodies, np.int32)
        fold_t = np.float64 if self.fold_check else real  # evaluate refuses fold_every without fold_check
        if unit_table is None:
            unit_table = lanes.one_per_body(0, n_bodies)
        args = dict(
            n_units=np.int32(len(unit_table)), n_steps=np.int32(n_steps), record_every=np.int32(record_every),
            units=buf(unit_table), meta=buf(batch.meta), state=state, cpg=cpg, partner=buf(batch.partner), src=buf(batch.src),
            L0=buf(batch.rest), out_len=buf(batch.out_len), in_idx=buf(batch.in_idx), rc=buf(batch.ring_c),
            rp=buf(batch.ring_p), rn=buf(batch.ring_n), rh=buf(batch.ring_hang), deg=buf(batch.cpg_degree),
            mcnt=buf(batch.mat_count), mcos=buf(batch.mat_cos), msin=buf(batch.mat_sin),
            real_matrix=np.int32(batch.real_matrix), fscr=scratch(2 * batch.fs_size),
            cscr=scratch(cell_w * n_cells), gscr=scratch(cpg_w * n_cpg), yscr=scratch(2 * n_cpg + n_bodies),
            com=com_d, status=status_d, rec=rec, fold_every=np.int32(fold_every),
            centre=buf(batch.centre.reshape(-1).astype(fold_t)),
            pscr=scratch(2 * (batch.total("n_ring") + n_bodies) if fold_every else 1, fold_t), fold=fold_d)
        assert args.keys() == set(KERNEL_ARGS), "KERNEL_ARGS and the arguments bound here differ"
        local = (1,) if self.is_cpu else None
        self.kernel(self.queue, (len(unit_table),), local, *(args[name] for name in KERNEL_ARGS))
        cl.enqueue_copy(self.queue, com, com_d)
        cl.enqueue_copy(self.queue, status, status_d)
        cl.enqueue_copy(self.queue, fold, fold_d)
        if rec_size:
            cl.enqueue_copy(self.queue, rec_host, rec)
        self.queue.finish()
        return com.reshape(n_bodies, 4).astype(np.float64), status.reshape(n_bodies, 2), rec_host, fold

    def body_bytes(self, body: Body) -> int:
        """Device memory one body needs in a launch, bytes (an upper estimate)."""
        r = np.dtype(self.real).itemsize
        n, s, b, k = body.n_cells, body.n_springs, len(body.ring), body.n_cpg
        cell_w, cpg_w = SCRATCH[self.config.swim.integrator]
        slots = 2 * s + b  # owned springs plus reactions and drags, padded below by a factor 2
        mat = k * k * (1 if not np.any(body.cpg_phase) else 2 * r)
        fold = 8 * (2 * (b + 1) + 2) + 4  # the fold check's double scratch and centre, its answer
        return int(r * (n * (4 + cell_w) + k * (2 + cpg_w + 3)) + 2 * slots * (4 + 4 + r + 2 * r) + 16 * b + mat
                   + fold + 256)

    def launch_budget(self) -> int:
        """Bytes one launch may use: a quarter of the device memory, at most one allocation."""
        if self.max_launch_bytes is not None:
            return int(self.max_launch_bytes)
        return int(min(self.device.global_mem_size // 4, self.device.max_mem_alloc_size))

    def evaluate(self, bodies: list[Body], fold_every: int = 0) -> SwimResult:
        """Swim every body for t_sim; results in the given order.

        One launch for the whole list, unless its buffers would exceed
        ``launch_budget()``: then consecutive launches of as many bodies as
        fit, transparently (every body's result is the same either way).
        ``fold_every`` > 0 (on a device with fp64, ``fold_check``): also the
        fold check of every body in the frames ``simulate(body, fold_every)``
        would record, decided exactly as ``swim.fold.ring_crossings`` of them
        (``SwimResult.fold``); it adds well under 1 % to the swim.
        """
        if not isinstance(fold_every, (int, np.integer)) or fold_every < 0:
            raise ValueError(f"evaluate: fold_every must be a non-negative integer, got {fold_every!r}")
        if fold_every and not self.fold_check:
            raise DeviceError(f"device {self.device_name} has no float64 support, which the in-kernel fold check "
                              "needs; check folds with search.guard.folds instead")
        bodies = list(bodies)
        for i, b in enumerate(bodies):
            if not isinstance(b, Body):
                raise ValueError(f"evaluate: item {i} is a {type(b).__name__}, not a Body")
        t0 = time.perf_counter()
        if not bodies:
            return SwimResult(np.zeros(0), np.zeros(0, bool), np.zeros(0, np.int64), 0.0,
                              np.zeros(0, np.int64) if fold_every else None)
        # Largest first, so the last work-groups handed out are the short ones.
        order = np.argsort([-(b.n_cells + b.n_springs) for b in bodies], kind="stable")
        need = np.array([self.body_bytes(bodies[i]) for i in order])
        budget = self.launch_budget()
        if need.max() > budget:
            raise ValueError(f"evaluate: a body needs {need.max()} bytes, more than one launch may use ({budget})")
        starts, used = [0], 0
        for i, nb in enumerate(need):  # greedy: a new launch when the next body would not fit
            if used and used + nb > budget:
                starts.append(i)
                used = 0
            used += nb
        starts.append(len(order))
        dist, diverged, steps = (np.empty(len(order)), np.empty(len(order), bool), np.empty(len(order), np.int64))
        fold = np.empty(len(order), np.int64)
        self.last_launches = len(starts) - 1
        for a, b in zip(starts[:-1], starts[1:]):
            idx = order[a:b]
            com, status, fold_l = self._swim_launch([bodies[i] for i in idx], int(fold_every))
            fold[idx] = fold_l
            d = np.hypot(com[:, 2] - com[:, 0], com[:, 3] - com[:, 1])
            bad = status[:, 1] != 0
            d[bad] = np.nan
            dist[idx], diverged[idx], steps[idx] = d, bad, status[:, 0]
        return SwimResult(dist, diverged, steps, time.perf_counter() - t0, fold if fold_every else None)

    def _swim_launch(self, chunk: list[Body], fold_every: int):
        """One launch of ``chunk``, lane groups formed as ``swim.lanes`` says; rows in ``chunk``'s order."""
        width = self.lanes
        perm, n_grouped = lanes.plan(chunk, width)
        batch = pack([chunk[i] for i in perm], self.config)
        table = lanes.units(batch, n_grouped, width)
        com, status, _, fold = self._run(lanes.interleave(batch, table, width), 0, fold_every, table)
        back = lanes.first_places(perm)
        return com[back], status[back], fold[back]

    def simulate(self, body: Body, record_every: int = 10) -> Trajectory:
        """Swim one body, recording every ``record_every`` steps (t = 0 included)."""
        if not isinstance(body, Body):
            raise ValueError(f"simulate: expected a Body, got {type(body).__name__}")
        if not isinstance(record_every, (int, np.integer)) or record_every < 1:
            raise ValueError(f"simulate: record_every must be a positive integer, got {record_every!r}")
        batch = pack([body], self.config, record_every)
        _, status, rec, _ = self._run(batch, int(record_every))
        n, k = body.n_cells, body.n_cpg
        T = self.config.swim.n_steps // record_every + 1
        rec = rec[: T * 2 * (n + k)].astype(np.float64).reshape(T, 2 * (n + k))
        pos = np.empty((T, n, 2))
        pos[:, batch.order[0], 0] = rec[:, :n]  # back to the body's own cell numbering
        pos[:, batch.order[0], 1] = rec[:, n:2 * n]
        pos += batch.centre[0]
        cpg = np.stack([rec[:, 2 * n:2 * n + k], rec[:, 2 * n + k:]], axis=-1)
        t = np.arange(T) * record_every * self.config.swim.dt
        return Trajectory(t, pos, cpg, bool(status[0, 1]))
