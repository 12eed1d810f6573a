"""A test-only Dask worker plugin that kills its worker process when a chosen variant starts.

``times=1``: only the first attempt dies (a marker file remembers it), so the variant's retry
runs normally; ``times=2``: every attempt dies, so Dask gives up (KilledWorker).  The process
ends with ``os._exit`` - no cleanup, as a crash or an OOM kill would end it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin


class KillOnStart(WorkerPlugin):
    name = "hil-test-kill-on-start"

    def __init__(self, label: str, marker_dir: str, times: int) -> None:
        self.label = label
        self.marker_dir = marker_dir
        self.times = times

    def transition(self, key: Any, start: str, finish: str, **kwargs: Any) -> None:
        if finish != "executing" or not str(key).endswith(f"-{self.label}"):
            return
        folder = Path(self.marker_dir)
        deaths = len(list(folder.glob(f"{self.label}-*")))
        if deaths >= self.times:
            return
        (folder / f"{self.label}-{deaths}").write_text(str(os.getpid()))
        os._exit(17)
