"""PNG plots of a run, read back from its trace CSV (so the run itself keeps no history).

``vehicle.png`` follows the paper's Figures 10-12 (acceleration, speed and distance against time,
shift instants marked); ``driveline.png`` shows engine and shaft speeds, gears (plant and TCU
target), clutch torques and clutch pressures (commanded and measured).  Matplotlib's
object-oriented API with the Agg canvas is used directly: no pyplot state, no GUI backend,
safe in parallel test workers.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_run"]

VEHICLE_PNG = "vehicle.png"
DRIVELINE_PNG = "driveline.png"


def _read_trace(path: Path) -> dict[str, np.ndarray]:
    with path.open(encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def plot_run(trace_csv: Path, folder: Path, shifts: Sequence[dict[str, Any]] = ()) -> list[str]:
    """Draw the plots of the trace into ``folder``; the file names written."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    cols = _read_trace(trace_csv)
    t = cols["time_s"]
    shift_times = [s["start_s"] for s in shifts if s.get("start_s") is not None]

    fig = Figure(figsize=(10, 9), dpi=90, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    _line(axes[0], t, cols, "vehicle_accel_mps2", "acceleration [m/s²]")
    _line(axes[1], t, cols, "speed_kmh", "speed [km/h]")
    _line(axes[2], t, cols, "distance_m", "distance [m]")
    for ax in axes:
        for st in shift_times:
            ax.axvline(st, color="0.7", linewidth=0.6, linestyle="--")
        ax.grid(True, linewidth=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("vehicle: acceleration, speed, distance (shift requests dashed)")
    fig.savefig(folder / VEHICLE_PNG)

    fig = Figure(figsize=(10, 11), dpi=90, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(4, 1, sharex=True)
    for name in ("engine_speed_rpm", "shaft1_speed_rpm", "shaft2_speed_rpm"):
        _line(axes[0], t, cols, name, "speed [rpm]", label=name.removesuffix("_speed_rpm"))
    _line(axes[1], t, cols, "gear", "gear", label="plant drive gear", step=True)
    if "tcu_gear_target" in cols:
        _line(
            axes[1], t, cols, "tcu_gear_target", "gear", label="TCU target", step=True, style="--"
        )
    for i in (1, 2):
        _line(axes[2], t, cols, f"clutch{i}_torque_nm", "clutch torque [Nm]", label=f"clutch {i}")
        _line(
            axes[3],
            t,
            cols,
            f"clutch{i}_pressure_cmd_bar",
            "pressure [bar]",
            label=f"clutch {i} cmd",
            style="--",
        )
        _line(axes[3], t, cols, f"clutch{i}_pressure_bar", "pressure [bar]", label=f"clutch {i}")
    for ax in axes:
        ax.grid(True, linewidth=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("driveline: speeds, gears, clutch torques and pressures")
    fig.savefig(folder / DRIVELINE_PNG)
    return [VEHICLE_PNG, DRIVELINE_PNG]


def _line(
    ax: Any,
    t: np.ndarray,
    cols: dict[str, np.ndarray],
    name: str,
    ylabel: str,
    *,
    label: str | None = None,
    step: bool = False,
    style: str = "-",
) -> None:
    if name not in cols:
        return
    if step:
        ax.step(t, cols[name], where="post", linestyle=style, linewidth=1.0, label=label)
    else:
        ax.plot(t, cols[name], linestyle=style, linewidth=1.0, label=label)
    ax.set_ylabel(ylabel)
