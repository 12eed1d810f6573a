"""PNG plots of a run, read back from its trace CSV (so the run itself keeps no history).

``vehicle.png`` follows the paper's Figures 10-12 (acceleration, speed and distance against time,
shift requests marked).  ``driveline.png`` is the page a TCU engineer reads first: driver
inputs, wheel torque (synchronisers included), engine torque against the TCU's request and
intervention, clutch capacity beside clutch torque, slip speeds, rail positions against their
targets, the gear engaged on each shaft beside the TCU's reported and target gear (axis
N/1-6/R), and the jerk; fault windows and invalid-message periods are shaded, DTCs and limp
home marked, and the title names scenario, TCU, verdict and failed checks.  ``shifts.png`` has
one zoomed panel per shift, request to settled, with the shift named and its figures.
Drawn by :mod:`hil.scenario.raster` straight into Pillow images (no matplotlib: its import and
artist machinery cost three times the 10 s of driving, issue 27); no global state, safe in
parallel test workers.

Each line is decimated to its panel's pixel columns by :func:`pixel_envelope` (first, minimum,
maximum and last sample of every column, with the neighbours of the extremes: what a rasteriser
can show of the samples in one column), not to a coarser trace; the layout is fixed (margins in
inches).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .raster import Axes, Line, Page

__all__ = ["PlotInfo", "pixel_envelope", "plot_run"]

VEHICLE_PNG = "vehicle.png"
DRIVELINE_PNG = "driveline.png"
SHIFTS_PNG = "shifts.png"
MAX_SHIFT_PANELS = 12
FAULT_COLOUR = "tab:orange"
INVALID_COLOUR = "tab:red"
GEAR_TICKS = (-1, 0, 1, 2, 3, 4, 5, 6)
GEAR_LABELS = ("R", "N", "1", "2", "3", "4", "5", "6")
TCU_REVERSE = 7
"""``tcu_gear_actual``/``tcu_gear_target`` code for reverse (plotted at the R tick)."""
JERK_CUTOFF_HZ = 10.0
DPI = 90


@dataclass(frozen=True)
class PlotInfo:
    """What the plots say beyond the trace: title facts and the windows to shade."""

    scenario: str = ""
    tcu: str = ""
    verdict: str = ""
    failed: tuple[str, ...] = ()
    shifts: Sequence[dict[str, Any]] = ()
    fault_windows: tuple[tuple[float, float | None, str], ...] = ()
    """(start_s, end_s or None: to the end, label)."""
    invalid_periods: tuple[tuple[float, float | None, str], ...] = ()
    """(start_s, end_s or None, message)."""
    extra: dict[str, Any] = field(default_factory=dict)

    def title(self) -> str:
        head = f"{self.scenario} — TCU {self.tcu} — {self.verdict}"
        if self.failed:
            names = ", ".join(self.failed[:4]) + (" …" if len(self.failed) > 4 else "")
            head += f" — failed: {names}"
        return head


def _read_trace(path: Path) -> dict[str, np.ndarray]:
    with path.open(encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def plot_run(trace_csv: Path, folder: Path, info: PlotInfo | None = None) -> list[str]:
    """Draw the plots of the trace into ``folder``; the file names written."""
    info = info if info is not None else PlotInfo()
    cols = _read_trace(trace_csv)
    files = [_vehicle(cols, folder, info), _driveline(cols, folder, info)]
    if info.shifts:
        files.append(_shift_panels(cols, folder, info))
    return files


def pixel_envelope(
    t: np.ndarray, y: np.ndarray, x0: float, x1: float, columns: int
) -> tuple[np.ndarray, np.ndarray]:
    """The samples of ``(t, y)`` a line ``columns`` pixels wide over ``[x0, x1]`` can show.

    ``t`` ascending.  Per pixel column the first and the last sample are kept, and the (first)
    minimum and the (first) maximum with the sample before and after each, in time order (the
    M4 decimation, plus the neighbours of the extremes so that a one-sample spike is still
    drawn as a needle, not as a wide triangle): the line drawn through them enters and leaves
    every column where the full line does and spans the same values inside it, so every peak
    a pixel can show is drawn.  What can differ is only the antialiased fringe a stroke of
    finite width spills into the next column.  A column holding a non-finite value (a gap in
    the line) is kept whole; a series with at most eight samples per column is returned as it
    is.
    """
    n = len(t)
    if columns < 1 or n <= 8 * columns or not x1 > x0:
        return t, y
    col = np.clip(((t - x0) * (columns / (x1 - x0))).astype(np.int64), 0, columns - 1)
    starts = np.flatnonzero(np.r_[True, col[1:] != col[:-1]])
    ends = np.r_[starts[1:], n]
    lengths = ends - starts
    finite = np.isfinite(y)
    bad_col = np.logical_or.reduceat(~finite, starts)
    safe = np.where(finite, y, 0.0)
    group = np.repeat(np.arange(len(starts)), lengths)
    index = np.arange(n)
    lows = np.minimum.reduceat(safe, starts)
    highs = np.maximum.reduceat(safe, starts)
    first_low = np.minimum.reduceat(np.where(safe == lows[group], index, n), starts)
    first_high = np.minimum.reduceat(np.where(safe == highs[group], index, n), starts)
    keep = np.zeros(n, dtype=bool)
    keep[starts] = True
    keep[ends - 1] = True
    for extreme in (first_low, first_high):
        keep[np.maximum(extreme - 1, 0)] = True
        keep[extreme] = True
        keep[np.minimum(extreme + 1, n - 1)] = True
    keep |= bad_col[group]
    return t[keep], y[keep]


def _decimated(ax: Axes, t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if len(t) < 2:
        return t, y
    return pixel_envelope(t, y, float(t[0]), float(t[-1]), max(1, ax.width_px))


def _vehicle(cols: dict[str, np.ndarray], folder: Path, info: PlotInfo) -> str:
    t = cols["time_s"]
    page = Page(10, 9, DPI)
    axes = page.subplots(3, (0.85, 0.25, 0.7, 0.55), hspace=0.06)
    _line(axes[0], t, cols, "vehicle_accel_mps2", "acceleration [m/s²]")
    _line(axes[1], t, cols, "speed_kmh", "speed [km/h]")
    _line(axes[2], t, cols, "distance_m", "distance [m]")
    for ax in axes:
        _mark_shifts(ax, info.shifts)
        _shade(ax, info)
        ax.grid(True)
    axes[-1].set_xlabel("time [s]")
    page.suptitle(
        info.title() + "\nvehicle: acceleration, speed, distance (shift requests dashed)", 0.08
    )
    page.save(folder / VEHICLE_PNG)
    return VEHICLE_PNG


def _driver_inputs(ax: Axes, t: np.ndarray, cols: dict[str, np.ndarray]) -> None:
    _line(ax, t, cols, "pedal_pct", "pedal [%] / brake [bar]", label="pedal %")
    _line(ax, t, cols, "brake_pressure_bar", "pedal [%] / brake [bar]", label="brake bar")
    if "selector" in cols:
        sel = ax.twinx()
        sel.step(
            *_decimated(sel, t, cols["selector"]), color="0.4", linewidth=0.8, label="selector"
        )
        sel.set_yticks(range(5), ["P", "R", "N", "D", "S"])
        sel.set_ylim(-0.5, 4.5)
        sel.set_ylabel("selector")
    ax.set_title("driver inputs")


def _wheel_torque(ax: Axes, t: np.ndarray, cols: dict[str, np.ndarray]) -> None:
    _line(ax, t, cols, "wheel_torque_nm", "torque [Nm]", label="wheel torque (road)")
    _line(ax, t, cols, "synchro_torque_nm", "torque [Nm]", label="of it: synchronisers")
    ax.set_title("wheel torque (the torque the road sees)")


def _engine_torque(ax: Axes, t: np.ndarray, cols: dict[str, np.ndarray]) -> None:
    _line(ax, t, cols, "engine_torque_nm", "torque [Nm]", label="engine torque")
    if "engine_torque_request_nm" in cols and "engine_intervention" in cols:
        req = np.where(cols["engine_intervention"] > 0, cols["engine_torque_request_nm"], np.nan)
        ax.plot(*_decimated(ax, t, req), linestyle="--", linewidth=1.0, label="TCU torque request")
        iv = ax.twinx()
        iv.step(*_decimated(iv, t, cols["engine_intervention"]), color="0.5", linewidth=0.8)
        iv.set_yticks((0, 1, 2), ("none", "limit", "raise"))
        iv.set_ylim(-0.2, 2.2)
        iv.set_ylabel("intervention")
    ax.set_title("engine torque, request and intervention")


def _clutches(ax: Axes, t: np.ndarray, cols: dict[str, np.ndarray]) -> None:
    for i in (1, 2):
        _line(
            ax, t, cols, f"clutch{i}_capacity_nm", "torque [Nm]", label=f"C{i} capacity", style="--"
        )
        _line(ax, t, cols, f"clutch{i}_torque_nm", "torque [Nm]", label=f"C{i} torque")
    ax.set_title("clutch capacity and transmitted torque")


def _speeds(ax: Axes, t: np.ndarray, cols: dict[str, np.ndarray]) -> None:
    for name in ("engine_speed_rpm", "shaft1_speed_rpm", "shaft2_speed_rpm"):
        _line(ax, t, cols, name, "speed [rpm]", label=name.removesuffix("_speed_rpm"))
    ax.set_title("engine and input-shaft speeds")


def _slips(ax: Axes, t: np.ndarray, cols: dict[str, np.ndarray]) -> None:
    _line(ax, t, cols, "clutch1_slip_rpm", "slip [rpm]", label="C1 slip")
    _line(ax, t, cols, "clutch2_slip_rpm", "slip [rpm]", label="C2 slip")
    ax.set_title("clutch slip speeds")


def _rails(ax: Axes, t: np.ndarray, cols: dict[str, np.ndarray]) -> None:
    for r in (1, 2, 3, 4):
        line = _line(ax, t, cols, f"rail{r}_position_mm", "position [mm]", label=f"rail {r}")
        colour = line.colour if line is not None else None
        _line(ax, t, cols, f"rail{r}_target_mm", "position [mm]", style=":", colour=colour)
    ax.set_title("shift rails: positions (solid) and targets (dotted)")


def _gears(ax: Axes, t: np.ndarray, cols: dict[str, np.ndarray]) -> None:
    _gear_line(ax, t, cols, "shaft1_gear", "odd shaft (1/3/5/R)", False)
    _gear_line(ax, t, cols, "shaft2_gear", "even shaft (2/4/6)", False)
    _gear_line(ax, t, cols, "tcu_gear_actual", "TCU reported gear", True, style="--")
    _gear_line(ax, t, cols, "tcu_gear_target", "TCU target gear", True, style=":")
    ax.set_yticks(GEAR_TICKS, GEAR_LABELS)
    ax.set_ylim(-1.5, 6.5)
    ax.set_ylabel("gear")
    ax.set_title("gears engaged per shaft, TCU reported and target")


def _jerk_panel(ax: Axes, t: np.ndarray, cols: dict[str, np.ndarray]) -> None:
    jerk = _trace_jerk(t, cols)
    if jerk is not None:
        ax.plot(*_decimated(ax, t, jerk), linewidth=0.8, label="jerk")
        ax.set_ylabel("jerk [m/s³]")
    ax.set_title(
        f"jerk ({JERK_CUTOFF_HZ:g} Hz low-passed acceleration; per trace row the largest of "
        "its steps)"
    )


DRIVELINE_PANELS = (
    _driver_inputs,
    _wheel_torque,
    _engine_torque,
    _clutches,
    _speeds,
    _slips,
    _rails,
    _gears,
    _jerk_panel,
)
"""The driveline page top to bottom, one function per panel."""


def _driveline(cols: dict[str, np.ndarray], folder: Path, info: PlotInfo) -> str:
    t = cols["time_s"]
    page = Page(12, 22, DPI)
    axes = page.subplots(len(DRIVELINE_PANELS), (0.85, 0.95, 0.95, 0.55), hspace=0.17)
    for ax, panel in zip(axes, DRIVELINE_PANELS, strict=True):
        panel(ax, t, cols)
        _mark_shifts(ax, info.shifts)
        _shade(ax, info)
        _mark_tcu_events(ax, t, cols)
        ax.grid(True)
        if ax.has_labels():
            ax.legend(loc="upper left", fontsize="x-small", ncol=4)
    axes[-1].set_xlabel("time [s]")
    page.suptitle(
        info.title() + "\nshaded: fault windows (orange), invalid TCU messages (red); "
        "red lines: DTC set, purple: limp home / safe state",
        0.08,
    )
    page.save(folder / DRIVELINE_PNG)
    return DRIVELINE_PNG


def _shift_panels(cols: dict[str, np.ndarray], folder: Path, info: PlotInfo) -> str:
    t = cols["time_s"]
    shifts = [s for s in info.shifts if s.get("start_s") is not None][:MAX_SHIFT_PANELS]
    n = len(shifts)
    ncols = 2 if n > 1 else 1
    nrows = math.ceil(n / ncols)
    width, height = 7 * ncols, 6.5 * nrows
    page = Page(width, height, DPI)
    cell_w, cell_h = width / ncols, height / nrows
    jerk = _trace_jerk(t, cols)
    for k, s in enumerate(shifts):
        row, col = divmod(k, ncols)
        head = 0.3 if k < ncols else 0.0  # the page's title above the first row
        region = (col * cell_w, row * cell_h, cell_w, cell_h)
        axes = page.subplots(3, (0.85, 0.75, 0.45 + head, 0.55), hspace=0.1, region_in=region)
        _shift_panel(axes, t, cols, jerk, s)
        page.suptitle(
            _shift_title(s), region[1] + 0.08 + head, "medium", x_in=region[0] + cell_w / 2
        )
    page.suptitle(info.title(), 0.04)
    page.save(folder / SHIFTS_PNG)
    return SHIFTS_PNG


def _shift_panel(
    axes: list[Axes],
    t: np.ndarray,
    cols: dict[str, np.ndarray],
    jerk: np.ndarray | None,
    s: dict[str, Any],
) -> None:
    """One shift zoomed, request to settled: wheel torque (and jerk), speeds, clutch torques."""
    start = float(s["start_s"])
    span = s.get("settle_s") or s.get("duration_s") or 0.6
    end = start + float(span)
    m = (t >= start - 0.1) & (t <= end + 0.15)
    window = _sel(cols, m)
    _line(axes[0], t[m], window, "wheel_torque_nm", "wheel [Nm]", label="wheel")
    for name in ("engine_speed_rpm", "shaft1_speed_rpm", "shaft2_speed_rpm"):
        _line(axes[1], t[m], window, name, "speed [rpm]", label=name.removesuffix("_speed_rpm"))
    for i in (1, 2):
        _line(axes[2], t[m], window, f"clutch{i}_torque_nm", "clutch [Nm]", label=f"C{i}")
    if jerk is not None:
        twin = axes[0].twinx()
        twin.plot(*_decimated(twin, t[m], jerk[m]), color="0.6", linewidth=0.7)
        twin.set_ylabel("jerk [m/s³]", color="0.5")
    for ax in axes:
        ax.axvline(start, color="k", linewidth=0.8, linestyle="--")
        ax.axvline(end, color="k", linewidth=0.8, linestyle="-.")
        if s.get("duration_s") is not None:
            ax.axvline(start + float(s["duration_s"]), color="tab:green", linewidth=0.8)
        ax.grid(True)
        if ax.has_labels():
            ax.legend(loc="lower right", fontsize="x-small")
    axes[-1].set_xlabel("time [s] (dashed: request, green: lock, dash-dot: settled)")


def _shift_title(s: dict[str, Any]) -> str:
    def num(key: str, fmt: str) -> str:
        value = s.get(key)
        return "–" if value is None else format(value, fmt)

    return (
        f"{s['from']}-{s['to']} at {s['start_s']:.2f} s ({num('speed_kmh', '.0f')} km/h): "
        f"lock {num('duration_s', '.2f')} s, settled {num('settle_s', '.2f')} s, "
        f"hole {num('torque_hole_pct', '.0f')} %, surge {num('torque_surge_pct', '.0f')} %, "
        f"jerk {num('peak_jerk_mps3', '.1f')} m/s³"
    )


def _sel(cols: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, np.ndarray]:
    return {k: v[mask] for k, v in cols.items()}


def _trace_jerk(t: np.ndarray, cols: dict[str, np.ndarray]) -> np.ndarray | None:
    """The jerk to plot: the trace's ``jerk_mps3`` (per row the metrics' jerk of the largest
    magnitude since the previous row, so the curve reaches each shift's ``peak_jerk_mps3``);
    a trace written before that column existed gets it recomputed from its rows."""
    if "jerk_mps3" in cols:
        return cols["jerk_mps3"]
    return _jerk(t, cols.get("vehicle_accel_mps2"))


def _jerk(t: np.ndarray, accel: np.ndarray | None) -> np.ndarray | None:
    """The metrics' jerk (first-order 10 Hz low-pass, differentiated) on the trace rows."""
    if accel is None or len(t) < 2:
        return None
    dt = float(t[1] - t[0]) or 0.001
    tau = 1.0 / (2.0 * math.pi * JERK_CUTOFF_HZ)
    alpha = dt / (tau + dt)
    filtered = np.empty_like(accel)
    value = float(accel[0])
    for i, a in enumerate(accel):
        value += alpha * (float(a) - value)
        filtered[i] = value
    jerk = np.zeros_like(accel)
    jerk[1:] = np.diff(filtered) / dt
    return jerk


def _shade(ax: Axes, info: PlotInfo) -> None:
    for start, end, _label in info.fault_windows:
        ax.axvspan(start, end, color=FAULT_COLOUR, alpha=0.15)  # end None: to the right edge
    for start, end, _message in info.invalid_periods:
        ax.axvspan(start, end, color=INVALID_COLOUR, alpha=0.25)


def _mark_shifts(ax: Axes, shifts: Sequence[dict[str, Any]]) -> None:
    for s in shifts:
        if s.get("start_s") is not None:
            ax.axvline(s["start_s"], color="0.7", linewidth=0.6, linestyle="--")


def _mark_tcu_events(ax: Axes, t: np.ndarray, cols: dict[str, np.ndarray]) -> None:
    """A red line where a DTC becomes active, purple where the TCU enters limp home or safe."""
    dtc = cols.get("tcu_active_dtc")
    if dtc is not None:
        active = np.nan_to_num(dtc, nan=0.0)
        for i in np.flatnonzero((active[1:] != 0) & (active[1:] != active[:-1])) + 1:
            ax.axvline(t[i], color="tab:red", linewidth=0.9)
    state = cols.get("tcu_state")
    if state is not None:
        degraded = np.nan_to_num(state, nan=0.0) >= 3
        for i in np.flatnonzero(degraded[1:] & ~degraded[:-1]) + 1:
            ax.axvline(t[i], color="tab:purple", linewidth=0.9)


def _gear_line(
    ax: Axes,
    t: np.ndarray,
    cols: dict[str, np.ndarray],
    name: str,
    label: str,
    tcu: bool,
    *,
    style: str = "-",
) -> None:
    if name not in cols:
        return
    gear = cols[name].copy()
    if tcu:
        gear[gear == TCU_REVERSE] = -1
    ax.step(*_decimated(ax, t, gear), linestyle=style, linewidth=1.0, label=label)


def _line(
    ax: Axes,
    t: np.ndarray,
    cols: dict[str, np.ndarray],
    name: str,
    ylabel: str,
    *,
    label: str | None = None,
    style: str = "-",
    colour: str | tuple[int, int, int] | None = None,
) -> Line | None:
    if name not in cols:
        return None
    x, y = _decimated(ax, t, cols[name])
    line = ax.plot(x, y, linestyle=style, linewidth=1.0, label=label, color=colour)
    ax.set_ylabel(ylabel)
    return line
