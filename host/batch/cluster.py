"""Dask distributed for polyshade: an embedded LocalCluster of worker processes, or an existing scheduler.

``connect(workers=N)`` starts N worker processes on this machine, one thread
each, with ``LP_NUM_THREADS`` set so that workers x lavapipe threads fit the
cores; ``connect(scheduler="tcp://host:8786")`` (or ``POLYSHADE_SCHEDULER``)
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
            try:
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                                       silence_logs=logging.ERROR, env=env, scheduler_port=0)
            except RuntimeError as exc:  # e.g. a script without `if __name__ == "__main__":` (spawned workers)
                raise DeviceError(f"dask: the worker processes failed to start ({exc}); from a script, start them "
                                  f"under `if __name__ == \"__main__\":`") from None
            client = Client(cluster)
            announce(f"dask: LocalCluster of {n} worker process(es) x {lp} lavapipe thread(s), "
                     f"dashboard {client.dashboard_link}")
    try:
        yield client
    finally:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            logging.getLogger("distributed").setLevel(logging.CRITICAL)
            client.close()
            if cluster is not None:
                cluster.close()
