"""The plots' decimation keeps what a pixel can show, and a run without plots loads no plotting.

:func:`hil.scenario.plots.pixel_envelope` is what makes the plots cheap on long traces (issue
27); these tests hold it to its promise: every column's first, last, minimum and maximum
sample survives (and the neighbours of its extremes), gaps survive, nothing is invented.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from hil.scenario.plots import pixel_envelope

ROOT = Path(__file__).resolve().parents[2]


def _columns(t: np.ndarray, x0: float, x1: float, columns: int) -> np.ndarray:
    return np.clip(((t - x0) * (columns / (x1 - x0))).astype(np.int64), 0, columns - 1)


def test_every_pixel_column_keeps_its_first_last_min_and_max() -> None:
    rng = np.random.default_rng(27)
    t = np.linspace(0.0, 60.0, 60_001)
    y = np.cumsum(rng.normal(size=t.size))
    y[rng.integers(0, t.size, 40)] += rng.normal(0, 500, 40)  # one-sample spikes
    tk, yk = pixel_envelope(t, y, 0.0, 60.0, 900)
    assert len(tk) <= 8 * 900 < len(t)
    assert np.all(np.diff(tk) > 0)  # time order kept, no sample twice
    full, kept = _columns(t, 0.0, 60.0, 900), _columns(tk, 0.0, 60.0, 900)
    for c in range(900):
        ys, ks = y[full == c], yk[kept == c]
        assert ks.min() == ys.min() and ks.max() == ys.max(), c
        assert ks[0] == ys[0] and ks[-1] == ys[-1], c
    for extreme in (np.argmax(y), np.argmin(y)):  # a spike stays a needle
        assert {t[extreme - 1], t[extreme], t[extreme + 1]} <= set(tk.tolist())
    assert set(zip(tk.tolist(), yk.tolist(), strict=True)) <= set(
        zip(t.tolist(), y.tolist(), strict=True)
    )  # only real samples, none invented


def test_a_gap_keeps_its_column_whole_and_a_short_series_is_untouched() -> None:
    t = np.linspace(0.0, 10.0, 10_001)
    y = np.sin(t)
    y[5000:5003] = np.nan
    tk, yk = pixel_envelope(t, y, 0.0, 10.0, 100)
    assert np.isnan(yk).sum() == 3
    col = _columns(t, 0.0, 10.0, 100)
    assert set(t[col == col[5000]].tolist()) <= set(tk.tolist())  # the gap's column whole
    short = np.linspace(0.0, 1.0, 800)
    assert pixel_envelope(short, short, 0.0, 1.0, 100)[0] is short


def test_a_run_without_plots_loads_no_plotting_or_heavy_library(tmp_path: Path) -> None:
    code = (
        "import sys\n"
        "from hil.cli import console_main\n"
        f"sys.argv = ['hil', 'run', {str(ROOT / 'scenarios/launch_and_shift.yaml')!r},"
        f" '--no-plots', '--out', {str(tmp_path / 'run')!r}]\n"
        "code = console_main()\n"
        "heavy = ('matplotlib', 'numpy', 'dask', 'scipy', 'pandas', 'asammdf', 'fmpy',"
        " 'odxtools')\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & set(heavy)), code)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=600
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "[] 0"


def test_a_plot_title_names_a_calibration_file_without_its_temporary_folder() -> None:
    from hil.scenario.model import TcuSpec
    from hil.scenario.reports import tcu_label

    variant = TcuSpec(calibration="/tmp/hil-v0003-k2j9/input/my_calibration.yaml")
    assert tcu_label(variant) == "reference (my_calibration.yaml)"
    assert tcu_label(TcuSpec()) == "reference (paper_dsg)"
    assert tcu_label(TcuSpec(kind="external", calibration="/tmp/x/cal.yaml")) == "external"


def test_the_jerk_curve_reaches_the_peak_each_shift_title_names(tmp_path: Path) -> None:
    """A 10 ms trace of a 1 ms run: the plotted jerk (trace ``jerk_mps3``) holds the step
    the shift's ``peak_jerk_mps3`` came from, instead of a jerk re-filtered from the rows."""
    import csv
    from dataclasses import replace

    from hil.scenario import RunOptions, load_scenario, run_scenario

    root = Path(__file__).resolve().parents[2]
    scenario = load_scenario(root / "scenarios" / "launch_grade10.yaml")
    scenario = replace(scenario, duration_ns=6_000_000_000, trace_ns=10_000_000)
    result = run_scenario(scenario, tmp_path / "run", RunOptions(plots=False))
    with (tmp_path / "run" / "trace.csv").open(encoding="utf-8") as f:
        rows = [(float(r["time_s"]), float(r["jerk_mps3"])) for r in csv.DictReader(f)]
    shifts = [s for s in result.metrics["shifts"] if s.get("peak_jerk_mps3") is not None]
    assert shifts
    for s in shifts:
        start, end = s["start_s"], s["start_s"] + (s["settle_s"] or s["duration_s"])
        plotted = max(abs(j) for t, j in rows if start - 0.1 <= t <= end + 0.15)
        assert plotted >= s["peak_jerk_mps3"] - 0.05, (s, plotted)


def _panel_frames(png: Path) -> int:
    """Panels on a page: the black frame's top and bottom edges are the only long black runs."""
    from PIL import Image

    with Image.open(png) as im:
        black = (np.asarray(im.convert("RGB")) == 0).all(axis=2)
    edges = np.diff(np.pad(black, ((0, 0), (1, 1))).astype(np.int8), axis=1)
    runs = 0
    for row in range(black.shape[0]):
        starts, ends = np.flatnonzero(edges[row] == 1), np.flatnonzero(edges[row] == -1)
        runs += int(((ends - starts) >= 200).sum())
    return runs // 2


def test_every_page_has_every_panel_and_no_matplotlib_is_loaded(tmp_path: Path) -> None:
    """launch_and_shift with its plots, as the ``hil`` command draws them: vehicle.png's 3
    panels, driveline.png's 9, shifts.png's 3 per shift (two shifts), each with lines in it;
    and the drawing loads Pillow, not matplotlib (issue 27)."""
    out = tmp_path / "run"
    code = (
        "import sys\n"
        "from hil.cli import console_main\n"
        f"sys.argv = ['hil', 'run', {str(ROOT / 'scenarios/launch_and_shift.yaml')!r},"
        f" '--out', {str(out)!r}]\n"
        "code = console_main()\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'matplotlib', 'PIL'}), code)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=600
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "['PIL'] 0"
    assert _panel_frames(out / "vehicle.png") == 3
    assert _panel_frames(out / "driveline.png") == 9
    assert _panel_frames(out / "shifts.png") == 3 * 2
    from PIL import Image

    for name, height in (("vehicle.png", 810), ("driveline.png", 1980), ("shifts.png", 585)):
        with Image.open(out / name) as im:
            pixels = np.asarray(im.convert("RGB")).astype(int)
        assert pixels.shape[0] == height
        blue = (np.abs(pixels - (31, 119, 180)).max(axis=2) <= 8).sum()
        assert blue > 500, name  # the first line of every panel is drawn in matplotlib's C0
