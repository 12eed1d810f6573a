"""Run variant tasks on Dask distributed: a LocalCluster of worker processes, or any scheduler.

Each variant is one task (``hil.campaign.worker.run_variant``) on a worker with one thread, so
a worker process runs one variant at a time and a variant that crashes its process takes only
itself down.  Dask reschedules the task of a worker that died; the local cluster is made with
``distributed.scheduler.allowed-failures = 1``, so a variant costs one retry and then comes
back as ``KilledWorker``, which the campaign records as an ``error`` and goes on.  With
``--scheduler`` the scheduler's own setting applies (start it with
``DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=1`` and
``DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION=1.0`` for the same rule).
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import sys
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, TextIO

from hil.errors import ConfigError

from .variants import VariantTask
from .worker import VariantOutcome, run_variant

__all__ = ["Executor", "Progress", "dask_client"]

ALLOWED_FAILURES = 1
"""Worker deaths a variant may cost before it is reported as an error (one retry)."""


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Any]:
    """A connected ``distributed.Client``: to ``scheduler``, or to a new LocalCluster of
    ``workers`` processes (default: the machine's cores), closed on exit."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="5s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers if workers is not None else (os.cpu_count() or 1)
    settings: dict[str, Any] = {
        "distributed.scheduler.allowed-failures": ALLOWED_FAILURES,
        # one task per one-thread worker, none queued behind it: a dying worker then takes only
        # the variant it was running (a queued one would count a death too)
        "distributed.scheduler.worker-saturation": 1.0,
        "distributed.worker.daemon": False,
        # Dask's statistical profiler samples every worker thread's stack every 10 ms for a
        # dashboard the local cluster does not serve (dashboard_address=None)
        "distributed.worker.profile.enabled": False,
    }
    if "forkserver" in multiprocessing.get_all_start_methods():
        # workers forked from one server that has imported Dask already (spawn starts a new
        # interpreter per worker and imports it again), and a forked worker leaves without
        # the interpreter's teardown: about a second less at start and at close on 2 workers
        # (benchmarks/bench_campaign.py)
        settings["distributed.worker.multiprocessing-method"] = "forkserver"
    import plant

    if plant.compiled():  # the local workers step the plant this process steps (hil run's)
        settings["distributed.worker.preload"] = ["hil.compiled_plant"]
    with dask.config.set(settings):
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            # the scheduler's HTTP server (health routes) on a free loopback port, not :8787
            scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
            memory_limit=0,
            # Dask's own logging stays quiet: at shutdown a worker's heartbeat may race the
            # scheduler's close and log "Failed to communicate with scheduler during
            # heartbeat" with a traceback at ERROR, which is no error of the campaign.  What
            # goes wrong with a variant (a worker that dies, a bug) is its error row and line.
            silence_logs=logging.CRITICAL,
        )
        try:
            client = Client(cluster)
            try:
                yield client
            finally:
                client.close()
        finally:
            cluster.close()


def worker_count(client: Any) -> int:
    """How many workers the scheduler has now."""
    return len(client.scheduler_info(n_workers=-1).get("workers", {}))


class Progress:
    """A progress bar with rate and ETA (tqdm) on a terminal; elsewhere a line every 10 s."""

    def __init__(
        self,
        total: int,
        done: int = 0,
        stream: TextIO | None = None,
        *,
        force: bool = False,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.total = total
        self.done = done
        self.clock = clock
        self.start = clock()
        self.start_done = done
        self.next_line = self.start + 10.0
        self.bar: Any = None
        if force or getattr(self.stream, "isatty", lambda: False)():
            from tqdm import tqdm

            self.bar = tqdm(
                total=total,
                initial=done,
                unit="variant",
                file=self.stream,
                dynamic_ncols=True,
                smoothing=0.1,
                bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}, {rate_fmt}]",
            )

    def update(self, status: str) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.set_postfix_str(status, refresh=False)
            self.bar.update(1)
            return
        now = self.clock()
        if now >= self.next_line or self.done == self.total:
            self.next_line = now + 10.0
            rate = (self.done - self.start_done) / max(now - self.start, 1e-9)
            left = (self.total - self.done) / rate if rate > 0 else float("nan")
            eta = "?" if left != left else time.strftime("%H:%M:%S", time.gmtime(left))
            self.stream.write(f"{self.done}/{self.total} variants, ETA {eta}\n")
            self.stream.flush()

    def grow(self, total: int) -> None:
        self.total = total
        if self.bar is not None:
            self.bar.total = total
            self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


@dataclass
class Executor:
    """Submits tasks to a client and hands each outcome to ``on_done`` as it finishes."""

    client: Any
    on_done: Callable[[VariantTask, VariantOutcome], None]
    token: str = ""

    def __post_init__(self) -> None:
        self.token = self.token or uuid.uuid4().hex[:8]

    def key(self, task: VariantTask, suffix: str = "") -> str:
        """The Dask key of a task (unique on a shared scheduler; names the variant)."""
        return f"hil-variant-{self.token}-{task.label}{suffix}"

    def run(self, tasks: Sequence[VariantTask], *, suffix: str = "") -> list[VariantOutcome]:
        """Run ``tasks``; the outcomes in the order of ``tasks``."""
        return self.gather(self.submit(tasks, suffix=suffix))

    def submit(self, tasks: Sequence[VariantTask], *, suffix: str = "") -> dict[Any, VariantTask]:
        """Start ``tasks`` on the cluster and return at once (the futures, for :meth:`gather`),
        so the caller can do its own work meanwhile."""
        return {
            self.client.submit(run_variant, t, key=self.key(t, suffix), pure=False): t
            for t in tasks
        }

    def gather(self, futures: dict[Any, VariantTask]) -> list[VariantOutcome]:
        """Wait for :meth:`submit`'s tasks, handing each outcome to ``on_done`` as it comes;
        the outcomes in the order the tasks were given."""
        from distributed import as_completed

        if not futures:
            return []
        outcomes: dict[int, VariantOutcome] = {}
        try:
            for future in as_completed(list(futures)):
                task = futures[future]
                outcome = _outcome_of(future, task)
                outcomes[task.index] = outcome
                self.on_done(task, outcome)
        except BaseException:
            for future in futures:
                future.cancel()
            raise
        return [outcomes[t.index] for t in futures.values()]


def _outcome_of(future: Any, task: VariantTask) -> VariantOutcome:
    from distributed import KilledWorker

    try:
        result = future.result()
    except KilledWorker:
        return VariantOutcome(
            task.index,
            task.seed,
            "error",
            error=f"the worker process running it died {ALLOWED_FAILURES + 1} times "
            "(Dask KilledWorker)",
        )
    except Exception as exc:  # e.g. the worker could not import hil
        return VariantOutcome(task.index, task.seed, "error", error=f"{type(exc).__name__}: {exc}")
    if not isinstance(result, VariantOutcome):  # pragma: no cover - a foreign worker
        return VariantOutcome(task.index, task.seed, "error", error="unexpected task result")
    return result
