"""The run's signal trace as ASAM MDF 4 (``--trace-format mf4``): ``trace.mf4`` beside
``trace.csv``.

The CSV stays the run's trace of record (the metrics, the plots and scenarios/README's
definitions read it, and it is written row by row as the run goes); the MF4 is made from it
when the run ends, through asammdf: one channel group, ``time_s`` the master channel, one
float64 channel per column, the start time the run's epoch and the file history stamped with
it too, so a rerun gives the same bytes.  asammdf is imported only when an MF4 trace is asked
for.
"""

from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from hil.recorder_mf4 import stamp_history

__all__ = ["write_trace_mf4"]


def write_trace_mf4(csv_path: Path, mf4_path: Path, *, start_epoch_s: float) -> int:
    """Write the trace at ``csv_path`` as an MF4 file at ``mf4_path``; the number of channels."""
    import asammdf

    with open(csv_path, encoding="utf-8") as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(csv_path, delimiter=",", skiprows=1, ndmin=2, dtype=np.float64)
    if data.shape[0] == 0:
        data = np.zeros((0, len(names)))
    mdf = asammdf.MDF(version="4.10")
    try:
        mdf.header.start_time = datetime.fromtimestamp(start_epoch_s, tz=timezone.utc)
        time = data[:, 0]
        signals = [
            asammdf.Signal(samples=np.ascontiguousarray(data[:, i]), timestamps=time, name=name)
            for i, name in enumerate(names)
            if i > 0
        ]
        mdf.append(signals, comment="dct-hil signal trace")
        mdf.save(mf4_path, overwrite=True, compression=1)
    finally:
        mdf.close()
    stamp_history(mf4_path, round(start_epoch_s * 1e9))
    return len(signals)
