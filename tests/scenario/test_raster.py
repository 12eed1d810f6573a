"""The plots' raster layer (:mod:`hil.scenario.raster`): ticks, labels, lines and the PNG file.

The run plots are drawn by this small layer on Pillow instead of matplotlib (issue 27: three
times faster for a 10 s run); these tests hold it to what the pages rely on: matplotlib's tick
rule, labels with the decimals a step needs, antialiased lines clipped to their panel, dashes
and gaps where the data has them, and a PNG any reader decodes to the pixels drawn.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from hil.scenario.raster import CYCLE, Page, nice_ticks, rgb, tick_labels, write_png


def test_ticks_follow_matplotlibs_max_n_locator() -> None:
    assert nice_ticks(-0.5, 10.5, 9) == [0, 2, 4, 6, 8, 10]  # a 10 s run's time axis
    assert nice_ticks(-1.5, 31.5, 7) == [0, 5, 10, 15, 20, 25, 30]
    assert nice_ticks(-8.4, 8.4, 7) == [-7.5, -5.0, -2.5, 0.0, 2.5, 5.0, 7.5]
    assert nice_ticks(3.35, 4.12, 9) == [3.4, 3.5, 3.6, 3.7, 3.8, 3.9, 4.0, 4.1]
    assert nice_ticks(2.0, 2.0, 5) == [2.0]


def test_ticks_are_the_ones_matplotlibs_locator_shows_on_random_ranges() -> None:
    """The pages kept matplotlib's ticks when they left matplotlib: held to its locator itself
    (a test-only import) on ranges of every size and place."""
    from matplotlib.ticker import MaxNLocator

    rng = np.random.default_rng(29)
    for _ in range(2000):
        span = float(rng.uniform(0.01, 2000.0)) * 10.0 ** int(rng.integers(-3, 2))
        lo = float(rng.uniform(-1000.0, 1000.0)) * 10.0 ** int(rng.integers(-3, 3))
        hi, intervals = lo + span, int(rng.integers(1, 10))
        locator = MaxNLocator(nbins=intervals, steps=[1, 2, 2.5, 5, 10])
        shown = [
            t for t in locator.tick_values(lo, hi) if lo - 1e-9 * span <= t <= hi + 1e-9 * span
        ]
        assert np.allclose(nice_ticks(lo, hi, intervals), shown, rtol=1e-9, atol=1e-9 * span), (
            lo,
            hi,
            intervals,
        )


def test_labels_have_the_decimals_of_their_step_and_a_true_minus() -> None:
    assert tick_labels([-7.5, -5.0, -2.5, 0.0, 2.5]) == ["−7.5", "−5.0", "−2.5", "0.0", "2.5"]
    assert tick_labels([0, 500, 1000]) == ["0", "500", "1000"]
    assert tick_labels([-0.1 + 0.1, 0.1 * 3]) == ["0.0", "0.3"]  # no "-0.0"
    assert tick_labels([3.4000000000000004, 3.5]) == ["3.4", "3.5"]


def test_a_png_decodes_to_the_pixels_written(tmp_path: Path) -> None:
    rng = np.random.default_rng(27)
    pixels = rng.integers(0, 256, size=(37, 53, 3), dtype=np.uint8)
    pixels[10:20] = pixels[9]  # repeated rows, what the Up filter turns into zeros
    write_png(tmp_path / "x.png", pixels)
    with Image.open(tmp_path / "x.png") as im:
        assert im.mode == "RGB" and im.size == (53, 37)
        assert np.array_equal(np.asarray(im), pixels)


def test_a_dashed_vertical_line_keeps_every_gap() -> None:
    """matplotlib's "--" at 0.8 pt and 100 dpi: 4.1-pixel dashes, 1.8-pixel gaps.  Each period
    paints 4 or 5 rows and leaves 1 or 2, and no gap vanishes (rounding each dash's ends
    merged two dashes wherever a gap rounded away, so the line read as dash-dot)."""
    from hil.scenario.raster import _dash_rows

    runs = _dash_rows(0, 199, [4.11, 1.78])
    assert runs[0][0] == 0 and runs[-1][1] <= 199
    lengths = [last - first + 1 for first, last in runs]
    gaps = [b[0] - a[1] - 1 for a, b in itertools.pairwise(runs)]
    assert set(lengths[:-1]) <= {4, 5} and set(gaps) <= {1, 2} and min(gaps) >= 1
    assert len(runs) == 34  # 200 rows / 5.89 per period
    assert _dash_rows(5, 9, []) == [(5, 9)]


def test_the_shift_request_line_is_dashed_not_dash_dot(tmp_path: Path) -> None:
    page = Page(4, 2, 100)
    (ax,) = page.subplots(1, (0.5, 0.5, 0.3, 0.4), hspace=0.0)
    ax.plot(np.array([0.0, 1.0]), np.array([0.0, 0.0]), color="0.9")  # the x range
    ax.set_ylim(0.0, 1.0)
    ax.axvline(0.5, color="k", linewidth=0.8, linestyle="--")
    page.save(tmp_path / "v.png")
    with Image.open(tmp_path / "v.png") as im:
        pixels = np.asarray(im.convert("L")).astype(int)
    left, top, right, bottom = ax.box
    inside = pixels[top + 2 : bottom - 1, left + 2 : right - 1]  # within the frame
    column = int(np.argmin(inside.sum(axis=0)))
    ink = inside[:, column] < 128
    rows = np.flatnonzero(ink)
    runs = np.split(rows, np.flatnonzero(np.diff(rows) > 1) + 1)
    inner = [len(r) for r in runs[1:-1]]  # the first and last dash may be cut by the frame
    assert inner and max(inner) <= 5, inner


def _page_with(tmp_path: Path, y: np.ndarray, style: str = "-") -> tuple[np.ndarray, tuple]:
    page = Page(4, 2, 90)
    (ax,) = page.subplots(1, (0.5, 0.5, 0.3, 0.4), hspace=0.0)
    ax.plot(np.linspace(0.0, 1.0, len(y)), y, linestyle=style)
    ax.set_ylim(-1.0, 1.0)
    page.save(tmp_path / "p.png")
    with Image.open(tmp_path / "p.png") as im:
        return np.asarray(im).astype(int), ax.box


def test_a_line_is_antialiased_and_clipped_to_its_panel(tmp_path: Path) -> None:
    x = np.linspace(0.0, 1.0, 200)
    pixels, (left, top, right, bottom) = _page_with(tmp_path, 3.0 * np.sin(7 * x))  # leaves [-1, 1]
    blue = np.array(rgb(CYCLE[0]))
    white = np.array((255, 255, 255))
    # pixels between the line's colour and white: partial coverage, the antialiased edge
    toward = pixels - white
    along = (toward @ (blue - white)) / ((blue - white) @ (blue - white))
    off_axis = np.abs(toward - along[..., None] * (blue - white)).max(axis=2)
    line_like = (off_axis <= 2) & (along > 0.05)
    inside = line_like[top + 1 : bottom, left + 1 : right]
    assert (along[top + 1 : bottom, left + 1 : right][inside] > 0.95).any()
    assert ((along > 0.1) & (along < 0.9) & line_like)[top + 1 : bottom, left + 1 : right].any()
    outside = line_like.copy()
    outside[top : bottom + 1, left : right + 1] = False
    assert not outside.any()  # nothing of the line beyond the frame


def test_dashes_and_gaps_break_the_line(tmp_path: Path) -> None:
    flat = np.zeros(50)
    solid, (left, top, right, bottom) = _page_with(tmp_path, flat)
    dashed, _ = _page_with(tmp_path, flat, style="--")
    gap = flat.copy()
    gap[20:30] = np.nan
    broken, _ = _page_with(tmp_path, gap)
    row = int(np.argmin(solid[top + 1 : bottom, (left + right) // 2, 0])) + top + 1
    inner = (right - left) // 10  # the data's x range is inside the 5 % margins
    span = slice(left + inner, right - inner)

    def painted(pixels: np.ndarray) -> np.ndarray:
        return pixels[row, span, 0] < 200

    assert painted(solid).all()
    runs = np.flatnonzero(np.diff(painted(dashed).astype(int)) == 1)
    assert len(runs) > 20  # 3.7 on, 1.6 off (times the width): ~60 dashes over the panel
    off = ~painted(broken)
    starts = np.flatnonzero(np.diff(off.astype(int)) == 1)
    assert len(starts) == 1  # one gap: samples 20-29 and the segments that touch them
    expected = 11 / 49 * (right - left) / (1 + 2 * 0.05)  # of the data's width in pixels
    assert abs(off.sum() - expected) <= 3


def test_without_matplotlibs_font_the_pages_use_pillows_own(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The pages take matplotlib's DejaVu Sans file; without it (no matplotlib installed) they
    are still drawn, in Pillow's built-in FreeType face."""
    from hil.scenario import raster

    raster._font.cache_clear()
    monkeypatch.setattr(raster, "_font_file", lambda: None)
    try:
        page = Page(4, 2, 90)
        (ax,) = page.subplots(1, (0.5, 0.5, 0.3, 0.4), hspace=0.0)
        ax.plot(np.linspace(0.0, 1.0, 10), np.arange(10.0), label="line")
        ax.set_title("title")
        ax.legend(loc="upper left")
        page.save(tmp_path / "p.png")
    finally:
        raster._font.cache_clear()
    with Image.open(tmp_path / "p.png") as im:
        assert (np.asarray(im) < 100).all(axis=2).sum() > 50  # text and frame drawn in black
