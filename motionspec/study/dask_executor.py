"""The ``dask`` executor: the cases of a study as tasks of a Dask distributed cluster (``--scheduler tcp://HOST:PORT``).

Dask does the scheduling, the worker management and the retry of tasks whose worker died (up to its
``distributed.scheduler.allowed-failures``, 3 by default; then the task is a ``LostJob``).  This
module keeps about two jobs per worker thread in flight and pulls the next job only when one ends,
so a job built late can warm-start from the cases finished before it.  Workers import motionspec
once and keep their oracles between cases, like the ``local`` executor's.  Every worker writes its
case folder itself: on a cluster the study's output directory must be on a filesystem all workers
and the client share (docs/studies.md).  Ctrl-C or SIGTERM cancels the unfinished tasks.

Dask's nanny starts every worker with ``MALLOC_TRIM_THRESHOLD_=65536``: glibc then gives freed memory
back to the system as soon as 64 KiB lie free at the heap's top, and the variable turns off malloc's
dynamic mmap threshold, so every array over 128 KiB is a fresh ``mmap``.  Either way the pages fault in
again on the next touch: ~178 000 page faults and 0.6 s of system time per solve of the MOO lift
(3.3 s of CPU in a plain process, 4.2 s in a Dask worker; measured).  Each task therefore first sets
the two thresholds in its worker to where glibc's own dynamic rule takes them for 32 MiB arrays
(``_heap_for_arrays``): 3.1–3.8 s and a few hundred page faults, as in a plain process.

Needs the optional extra ``dask`` (``pip install motionspec[dask]``).
"""

from __future__ import annotations

import ctypes
import sys
import uuid
from collections.abc import Callable, Iterator
from typing import Any

from pydantic import Field

from motionspec.errors import MotionspecError
from motionspec.plugin import PluginParams
from motionspec.registry.executors import ExecutorPlugin, LostJob, WorkerStatus


class DaskExecutor(ExecutorPlugin):
    """Tasks on a Dask distributed cluster, given by its scheduler's address; Dask retries tasks of dead workers."""

    class Params(PluginParams):
        scheduler: str = Field(description="The scheduler's address, e.g. tcp://10.0.0.5:8786 (from 'dask "
                               "scheduler'), or the address of a LocalCluster / dask-jobqueue cluster.")
        in_flight: int = Field(2, ge=1, description="Tasks in flight per worker thread.")
        timeout_s: float = Field(30.0, gt=0, description="How long to wait for the scheduler to answer.")

    def describe(self) -> str:
        return f"Dask cluster at {self.params.scheduler}"

    def run(self, fn: Callable[[Any], Any], jobs: Iterator[Any], done: Callable[[Any, Any], None]) -> None:
        try:
            from distributed import Client, as_completed
        except ImportError:
            raise MotionspecError("--executor dask needs Dask distributed: pip install 'motionspec[dask]'") from None
        try:
            client = Client(self.params.scheduler, timeout=self.params.timeout_s)  # as_completed needs a default client
        except OSError as exc:
            raise MotionspecError(f"cannot reach the Dask scheduler at {self.params.scheduler}: {exc}") from None
        futures: dict[Any, Any] = {}
        self._client, self._futures = client, futures
        try:
            slots = max(1, sum(client.nthreads().values())) * self.params.in_flight
            jobs = iter(jobs)
            pending = None
            exhausted = False

            def submit_more() -> None:
                nonlocal exhausted
                while not exhausted and len(futures) < slots:
                    job = next(jobs, None)
                    if job is None:
                        exhausted = True
                        return
                    key = f"motionspec-{job.label}-{uuid.uuid4().hex[:8]}"
                    future = client.submit(on_worker, fn, job, pure=False, key=key)
                    futures[future] = job
                    if pending is not None:
                        pending.add(future)

            submit_more()
            pending = as_completed(list(futures))
            for future in pending:
                job = futures.pop(future)
                done(job, _value(future))
                submit_more()
        except BaseException:
            for future in futures:
                future.cancel()
            raise
        finally:
            self._client = None
            client.close()

    _client: Any = None
    _futures: dict | None = None

    def workers(self) -> list[WorkerStatus]:
        """Each Dask worker (its address) and the label of a job it is processing (the scheduler's view;
        how long it has run is not known here)."""
        if self._client is None:
            return []
        try:
            processing = self._client.processing()
        except Exception:  # noqa: BLE001 - the progress line must never stop a study
            return []
        labels = {future.key: job.label for future, job in list((self._futures or {}).items())}
        return [WorkerStatus(address.rsplit("//", 1)[-1], next((labels[k] for k in keys if k in labels), None))
                for address, keys in sorted(processing.items())]


MMAP_THRESHOLD_BYTES = 32 * 1024 * 1024  # glibc's largest dynamic mmap threshold on 64-bit systems
TRIM_THRESHOLD_BYTES = 2 * MMAP_THRESHOLD_BYTES  # what glibc's dynamic rule pairs with it
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # mallopt parameter numbers, <malloc.h>
_heap_tuned = False


def on_worker(fn: Callable[[Any], Any], job: Any) -> Any:
    """Run ``fn(job)`` in a Dask worker, with the worker's heap set up for the solver's arrays first."""
    _heap_for_arrays()
    return fn(job)


def _heap_for_arrays() -> None:
    """Once per process on glibc: serve allocations up to 32 MiB from the heap and keep up to 64 MiB of
    free heap instead of faulting pages in again (the module docstring says why); elsewhere nothing."""
    global _heap_tuned
    if _heap_tuned or not sys.platform.startswith("linux"):
        return
    _heap_tuned = True
    try:
        libc = ctypes.CDLL(None)
        libc.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)
        libc.mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES)
    except (OSError, AttributeError):  # not glibc
        return


def _value(future) -> Any:
    """The task's result, or a ``LostJob`` when its workers died (``KilledWorker``) or it raised."""
    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001 - KilledWorker, a cancelled task, a worker-side error
        name = type(exc).__name__
        if name == "KilledWorker":
            return LostJob("the Dask workers running it died (KilledWorker: dask's allowed-failures exhausted)")
        return LostJob(f"{name}: {exc}")
