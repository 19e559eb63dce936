"""Dask distributed for polyshade: an embedded LocalCluster of worker processes, or an existing scheduler.

``workers_for(requested, tasks, frames)`` decides where a command's work
runs: ``"auto"`` (the default) an embedded LocalCluster when there is more
than one task's worth of work (and, for a render batch, at least
AUTO_MIN_FRAMES frames) and more than one core, this process otherwise;
``0`` this process; ``N`` N workers. ``connect(workers=N)`` starts N worker
processes on this machine, one thread each, with ``LP_NUM_THREADS`` set so
that workers x lavapipe threads fit the cores; ``connect(scheduler="tcp://host:8786")`` (or ``POLYSHADE_SCHEDULER``)
uses a running cluster, whose workers need polyshade installed. Dask's own
log lines and warnings are kept from the user; the dashboard gets a free
port (never the "8787 is already in use" message) and its address is given.
"""

from __future__ import annotations

import contextlib
import logging
import os
import warnings

from polyshade.errors import DeviceError, InputError

QUIET = {"distributed": "error", "distributed.nanny": "critical", "distributed.scheduler": "error",
         "distributed.worker": "error", "distributed.core": "critical", "distributed.comm": "critical",
         "bokeh": "critical", "tornado": "critical", "asyncio": "critical"}


def quiet_logging() -> None:
    """Dask's loggers at error (worker deaths it recovers from are not the user's concern)."""
    import dask

    dask.config.set({"logging": QUIET, "distributed.admin.system-monitor.gil.enabled": False,
                     "distributed.admin.tick.limit": "1h"})
    for name, level in QUIET.items():
        logging.getLogger(name).setLevel(getattr(logging, level.upper()))


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


AUTO = "auto"
# --workers auto starts a LocalCluster for a render batch only from this many frames: on this 2-core
# machine, at 256x256, two workers were slower end to end up to 64 frames (the cluster's start-up and
# each worker's Vulkan context and compilation), even at 128 and 1.2x faster at 256
# (bench/scale.py --breakeven, docs/scale.md "When the cluster pays")
AUTO_MIN_FRAMES = 256


def workers_option(value: str):
    """``--workers`` as given: "auto", or a count >= 0 (0: this process)."""
    import argparse

    if value == AUTO:
        return AUTO
    try:
        n = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{value!r}: auto, 0 (this process) or a number of workers") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"{value}: must be >= 0 (0: in this process)")
    return n


def requested_workers(value, scheduler: str | None = None):
    """``--workers`` after the environment: the option, else POLYSHADE_WORKERS, else "auto"; with a
    scheduler and no count, the scheduler's workers ("scheduler")."""
    if value is None:
        env = os.environ.get("POLYSHADE_WORKERS", "").strip()
        if env:
            import argparse

            try:
                value = workers_option(env)
            except argparse.ArgumentTypeError as exc:
                raise InputError(f"POLYSHADE_WORKERS={env}: {exc}") from None
    scheduler = scheduler or os.environ.get("POLYSHADE_SCHEDULER") or None
    if value == 0:
        return 0
    if scheduler:
        return "scheduler"
    return AUTO if value is None else value


def workers_for(requested, tasks: int, frames: int | None = None, threads: int | None = None):
    """Where the work of ``tasks`` tasks (``frames`` frames for a render batch) runs: 0 (this process),
    a number of LocalCluster workers, or "scheduler". ``requested`` as from requested_workers."""
    if requested != AUTO:
        return requested
    n = min(cores() // max(1, threads or 1), tasks)
    if n < 2 or (frames is not None and frames < AUTO_MIN_FRAMES):
        return 0  # one task, one core, or a batch too short to pay for the cluster's start-up
    return n


def lavapipe_threads(workers: int, threads: int | None = None) -> int:
    """LP_NUM_THREADS for each of ``workers`` processes: the cores shared out, at least 1."""
    if threads is not None:
        if threads < 1:
            raise InputError(f"--threads {threads}: must be >= 1")
        return threads
    return max(1, cores() // max(1, workers))


@contextlib.contextmanager
def connect(workers: int | None = None, scheduler: str | None = None, threads: int | None = None,
            announce=print):
    """A ``distributed.Client`` on a new LocalCluster or on ``scheduler``; closed (cluster too) on exit."""
    quiet_logging()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from distributed import Client, LocalCluster

    scheduler = scheduler or os.environ.get("POLYSHADE_SCHEDULER") or None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if scheduler:
            try:
                client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(f"--scheduler {scheduler}: cannot reach it: {exc}") from None
            cluster = None
            announce(f"dask: scheduler {scheduler}, {len(client.scheduler_info()['workers'])} workers, "
                     f"dashboard {client.dashboard_link}")
        else:
            n = workers or min(cores(), 2)
            if n < 1:
                raise InputError(f"--workers {n}: must be >= 1")
            lp = lavapipe_threads(n, threads)
            # worker processes read Dask's logging settings at import, before the nanny hands them the
            # caller's: their own environment keeps them quiet too (no "event loop was unresponsive"
            # while a worker compiles its shaders)
            env = {"LP_NUM_THREADS": str(lp), "PYTHONWARNINGS": "ignore", "DASK_LOGGING__DISTRIBUTED": "error",
                   "DASK_DISTRIBUTED__ADMIN__TICK__LIMIT": "1h"}
            for name in ("POLYSHADE_CACHE_DIR", "POLYSHADE_DEVICE", "POLYSHADE_VALIDATION", "VK_ICD_FILENAMES",
                         "VK_DRIVER_FILES", "VK_LAYER_PATH"):
                if name in os.environ:
                    env[name] = os.environ[name]
            import time

            t0 = time.perf_counter()
            try:
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                                       silence_logs=logging.ERROR, env=env, scheduler_port=0)
            except RuntimeError as exc:  # e.g. a script without `if __name__ == "__main__":` (spawned workers)
                raise DeviceError(f"dask: the worker processes failed to start ({exc}); from a script, start them "
                                  f"under `if __name__ == \"__main__\":`") from None
            client = Client(cluster)
            announce(f"dask: LocalCluster of {n} worker process(es) x {lp} lavapipe thread(s), started in "
                     f"{time.perf_counter() - t0:.1f} s, dashboard {client.dashboard_link}")
    try:
        yield client
    finally:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            logging.getLogger("distributed").setLevel(logging.CRITICAL)
            client.close()
            if cluster is not None:
                cluster.close()
