"""Raster drawing for the run plots (:mod:`hil.scenario.plots`): panels of lines on Pillow.

Why not matplotlib here (issue 27): the three PNGs of a 10 s run cost matplotlib 0.2 s to import
and 0.6-0.9 s to draw, most of it its artist machinery (a tick object of two lines and two
texts per tick, title placement measuring every text, transform trees), three times the 0.3 s
of driving.  The pages are fixed (panels placed in inches, a known set of lines, ticks, labels
and legends), so what they need is small and is drawn here straight into a Pillow image:

* lines are antialiased by supersampling: each line is drawn :data:`SUPERSAMPLE` times larger
  into a coverage mask the size of its panel (so it is clipped to the panel, as matplotlib
  clips to the axes) and box-filtered down, then painted in its colour through the mask;
  dashes follow matplotlib's patterns (scaled by the line width), non-finite samples break
  the line, as in matplotlib;
* ticks are matplotlib's ``MaxNLocator`` rule (steps 1, 2, 2.5, 5, 10; the intervals the axis
  length allows, at most 9), limits the data's with 5 % margins, labels with the decimals the
  step needs and a true minus sign;
* text is FreeType through Pillow, in the DejaVu Sans that ships with matplotlib (the same
  face the pages had), sizes in points at the page's dpi.

The API mirrors the matplotlib calls the pages were written with (``plot``, ``step``,
``axvline``, ``axvspan``, ``twinx``, ``set_yticks``, ``legend``...), so a page reads the same.
The PNG is written by :func:`write_png` (rows filtered "Up", deflate level 1 by the standard
library's zlib): Pillow's encoder has no choice of filter, tries all five on every row, and took
three times as long for the same page (29 ms against 11 ms for the driveline page, even at its
level 1), about 0.05 s of a run's 0.2 s of drawing.
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

__all__ = ["Axes", "Line", "Page", "nice_ticks", "tick_labels", "write_png"]

SUPERSAMPLE = 3
"""Coverage levels per pixel edge of an antialiased line (3: ten grey levels)."""
CYCLE = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#7f7f7f",
    "#bcbd22",
    "#17becf",
)
"""Matplotlib's default colour cycle (``tab10``), so the lines keep their colours."""
NAMED = {
    "tab:blue": CYCLE[0],
    "tab:orange": CYCLE[1],
    "tab:green": CYCLE[2],
    "tab:red": CYCLE[3],
    "tab:purple": CYCLE[4],
    "k": "#000000",
    "white": "#ffffff",
}
DASHES = {"-": (), "--": (3.7, 1.6), "-.": (6.4, 1.6, 1.0, 1.6), ":": (1.0, 1.65)}
"""Matplotlib's dash patterns in units of the line width."""
SIZES = {"x-small": 0.694, "small": 0.833, "medium": 1.0, "large": 1.2}
FONT_PT = 10.0
TICK_PT = 3.5
TICK_PAD_PT = 3.5
LABEL_PAD_PT = 4.0
TITLE_PAD_PT = 6.0
MARGIN = 0.05
GRID_RGB = (225, 225, 225)
"""matplotlib's ``#b0b0b0`` grid at 0.3 pt: the grey a 1-pixel line of that coverage shows."""
FRAME_RGB = (0, 0, 0)
MINUS = "\u2212"


def rgb(colour: str) -> tuple[int, int, int]:
    """``#rrggbb``, a name of :data:`NAMED`, or a grey level ``"0.4"`` as an RGB triple."""
    colour = NAMED.get(colour, colour)
    if colour.startswith("#"):
        return int(colour[1:3], 16), int(colour[3:5], 16), int(colour[5:7], 16)
    level = round(float(colour) * 255)
    return level, level, level


@lru_cache(maxsize=16)
def _font(size_px: float) -> ImageFont.FreeTypeFont:
    path = _font_file()
    if path is None:  # no matplotlib: Pillow's own FreeType face, so the plots are still drawn
        font = ImageFont.load_default(size_px)
        if isinstance(font, ImageFont.FreeTypeFont):
            return font
        raise RuntimeError("the plots need FreeType in Pillow (PIL.features.check('freetype2'))")
    # the basic layout (FreeType with kerning) is all Latin labels need, a fifth faster than
    # HarfBuzz shaping (raqm)
    return ImageFont.truetype(str(path), size_px, layout_engine=ImageFont.Layout.BASIC)


@lru_cache(maxsize=1)
def _font_file() -> Path | None:
    """matplotlib's DejaVu Sans, found without importing matplotlib (which is the point)."""
    import importlib.util

    spec = importlib.util.find_spec("matplotlib")
    for folder in (spec.submodule_search_locations or []) if spec else []:
        path = Path(folder) / "mpl-data" / "fonts" / "ttf" / "DejaVuSans.ttf"
        if path.is_file():
            return path
    return None


def nice_ticks(lo: float, hi: float, max_intervals: int) -> list[float]:
    """The ticks of ``[lo, hi]`` matplotlib's ``MaxNLocator(nbins=max_intervals, steps=[1, 2,
    2.5, 5, 10])`` shows: the smallest step of 1, 2, 2.5, 5 or 10 times a power of ten that is at
    least ``(hi - lo) / max_intervals``, a smaller one only if it would show fewer than two
    ticks (``tests/scenario/test_raster.py`` holds it to matplotlib's own locator)."""
    if not hi > lo:
        return [lo]
    raw = (hi - lo) / max(1, max_intervals)
    scale = 10.0 ** math.floor(math.log10(raw))
    steps = [base * scale for base in (0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 2.5, 5.0, 10.0, 20.0)]
    first_large = next(i for i, step in enumerate(steps) if step >= raw * (1 - 1e-12))
    for step in reversed(steps[: first_large + 1]):
        first, last = math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9)
        if last - first >= 1:
            break
    return [round(k * step, 12) for k in range(first, last + 1)]  # 3.4, not 3.4000000000000004


def tick_labels(ticks: Sequence[float]) -> list[str]:
    """The labels of evenly spaced ``ticks``, with the decimals their step needs."""
    if len(ticks) < 2:
        return [_number(t, 1 if ticks and ticks[0] % 1 else 0) for t in ticks]
    step = abs(ticks[1] - ticks[0])
    decimals = 0
    while decimals < 8 and abs(step * 10**decimals - round(step * 10**decimals)) > 1e-6:
        decimals += 1
    return [_number(t, decimals) for t in ticks]


def _number(value: float, decimals: int) -> str:
    text = f"{value:.{decimals}f}"
    if float(text) == 0:
        text = text.lstrip("-")
    return text.replace("-", MINUS)


@dataclass
class Line:
    x: np.ndarray
    y: np.ndarray
    colour: tuple[int, int, int]
    width_pt: float
    dashes: tuple[float, ...]
    label: str | None


@dataclass
class _YAxis:
    """One vertical scale of a panel: its lines, limits, ticks and label."""

    lines: list[Line] = field(default_factory=list)
    limits: tuple[float, float] | None = None
    ticks: tuple[Sequence[float], Sequence[str]] | None = None
    label: str | None = None
    label_colour: str = "k"
    cycle: int = 0


class Axes:
    """A panel (or, from :meth:`twinx`, its right-hand scale) with matplotlib's call names."""

    def __init__(self, page: Page, box: tuple[int, int, int, int], host: Axes | None = None):
        self.page = page
        self.box = box
        """left, top, right, bottom in pixels."""
        self.host = host
        self._y = _YAxis()
        self.twins: list[Axes] = []
        self.vlines: list[tuple[float, tuple[int, int, int], float, tuple[float, ...]]] = []
        self.spans: list[tuple[float, float, tuple[int, int, int], float]] = []
        self.title: tuple[str, str] | None = None
        self.xlabel: str | None = None
        self.xlim: tuple[float, float] | None = None
        self.x_tick_labels = True
        self.grid_on = False
        self.legend_spec: tuple[str, str, int] | None = None

    @property
    def width_px(self) -> int:
        return self.box[2] - self.box[0]

    @property
    def height_px(self) -> int:
        return self.box[3] - self.box[1]

    def twinx(self) -> Axes:
        twin = Axes(self.page, self.box, host=self)
        self.twins.append(twin)
        return twin

    def plot(
        self,
        x: np.ndarray,
        y: np.ndarray,
        *,
        linestyle: str = "-",
        linewidth: float = 1.0,
        label: str | None = None,
        color: str | tuple[int, int, int] | None = None,
    ) -> Line:
        if color is None:
            color = CYCLE[self._y.cycle % len(CYCLE)]
            self._y.cycle += 1
        line = Line(
            np.asarray(x, float),
            np.asarray(y, float),
            rgb(color) if isinstance(color, str) else color,
            linewidth,
            DASHES[linestyle],
            label,
        )
        self._y.lines.append(line)
        return line

    def step(self, x: np.ndarray, y: np.ndarray, **style: Any) -> Line:
        """A ``where="post"`` step line: each value held until the next sample."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        if len(x) > 1:
            x, y = np.repeat(x, 2)[1:], np.repeat(y, 2)[:-1]
        return self.plot(x, y, **style)

    def axvline(
        self, x: float, *, color: str = "k", linewidth: float = 1.0, linestyle: str = "-"
    ) -> None:
        self._root.vlines.append((float(x), rgb(color), linewidth, DASHES[linestyle]))

    def axvspan(self, x0: float, x1: float | None, *, color: str, alpha: float) -> None:
        """A shaded window; ``x1`` None: to the right edge."""
        self._root.spans.append(
            (float(x0), math.inf if x1 is None else float(x1), rgb(color), alpha)
        )

    def set_ylabel(self, text: str, color: str = "k") -> None:
        self._y.label, self._y.label_colour = text, color

    def set_ylim(self, lo: float, hi: float) -> None:
        self._y.limits = (lo, hi)

    def set_yticks(self, ticks: Sequence[float], labels: Sequence[str]) -> None:
        self._y.ticks = (list(ticks), list(labels))

    def set_title(self, text: str, *, loc: str = "left", fontsize: str = "small") -> None:
        self._root.title = (text, fontsize)

    def set_xlabel(self, text: str) -> None:
        self._root.xlabel = text

    def grid(self, on: bool = True) -> None:
        self._root.grid_on = on

    def legend(self, *, loc: str, fontsize: str = "x-small", ncol: int = 1) -> None:
        self.legend_spec = (loc, fontsize, ncol)

    def has_labels(self) -> bool:
        return any(line.label for line in self._y.lines)

    @property
    def _root(self) -> Axes:
        return self.host if self.host is not None else self

    # --- drawing -------------------------------------------------------------------------

    def data_xlim(self) -> tuple[float, float] | None:
        xs = [line.x for axes in (self, *self.twins) for line in axes._y.lines if len(line.x)]
        if not xs:
            return None
        return float(min(x.min() for x in xs)), float(max(x.max() for x in xs))

    def y_scale(self) -> tuple[float, float]:
        """The y limits: as set, or the data's with 5 % margins (computed once, when drawn)."""
        if self._y.limits is None:
            self._y.limits = self._data_ylim()
        return self._y.limits

    def _data_ylim(self) -> tuple[float, float]:
        finite = [line.y[np.isfinite(line.y)] for line in self._y.lines]
        finite = [f for f in finite if len(f)]
        if not finite:
            return 0.0, 1.0
        return _with_margins(
            min(float(f.min()) for f in finite), max(float(f.max()) for f in finite)
        )

    def y_ticks(self) -> tuple[list[float], list[str]]:
        lo, hi = self.y_scale()
        if self._y.ticks is not None:
            ticks, labels = self._y.ticks
            return list(ticks), list(labels)
        pt = self.page.dpi / 72.0
        intervals = int(np.clip(self.height_px / (2 * FONT_PT * pt), 1, 9))
        ticks = nice_ticks(lo, hi, intervals)
        return ticks, tick_labels(ticks)

    def draw(self) -> None:
        """The panel: spans, grid, lines, frame and ticks, labels, legend (matplotlib's order)."""
        assert self.xlim is not None
        page, (left, top, right, bottom) = self.page, self.box
        for x0, x1, colour, alpha in self.spans:
            a, b = self._x_px(x0), self._x_px(min(x1, self.xlim[1]))
            if b > a:
                page.blend((max(left, a), top, min(right, b), bottom), colour, alpha)
        xticks, xlabels = self.page.x_ticks(self)
        yticks, ylabels = self.y_ticks()
        if self.grid_on:
            for x in xticks:
                page.draw.line([(self._x_px(x), top), (self._x_px(x), bottom)], fill=GRID_RGB)
            for y in yticks:
                page.draw.line([(left, self._y_px(y)), (right, self._y_px(y))], fill=GRID_RGB)
        for axes in (self, *self.twins):
            for line in axes._y.lines:
                page.stroke(self, line, axes.y_scale())
        for x, colour, width, dashes in self.vlines:
            if self.xlim[0] <= x <= self.xlim[1]:
                page.vline(self._x_px(x), (top, bottom), colour, width, dashes)
        page.draw.rectangle((left, top, right, bottom), outline=FRAME_RGB)
        self._draw_x_axis(xticks, xlabels)
        self._draw_y_axis(self, yticks, ylabels, "left")
        for twin in self.twins:
            ticks, labels = twin.y_ticks()
            twin.xlim = self.xlim
            self._draw_y_axis(twin, ticks, labels, "right")
        if self.title is not None:
            text, size = self.title
            page.text(left, top - TITLE_PAD_PT * page.pt, text, size, anchor="ld")
        if self.legend_spec is not None:
            page.legend(self, [line for line in self._y.lines if line.label], *self.legend_spec)

    def _draw_x_axis(self, ticks: list[float], labels: list[str]) -> None:
        page, bottom = self.page, self.box[3]
        tick = TICK_PT * page.pt
        for x, label in zip(ticks, labels, strict=True):
            xp = self._x_px(x)
            page.draw.line([(xp, bottom), (xp, bottom + tick)], fill=FRAME_RGB)
            if self.x_tick_labels:
                page.text(xp, bottom + tick + TICK_PAD_PT * page.pt, label, "medium", anchor="ma")
        if self.xlabel and self.x_tick_labels:
            size = _font(FONT_PT * page.pt).size
            y = bottom + tick + TICK_PAD_PT * page.pt + size * 1.2 + LABEL_PAD_PT * page.pt
            page.text((self.box[0] + self.box[2]) / 2, y, self.xlabel, "medium", anchor="ma")

    def _draw_y_axis(self, axes: Axes, ticks: list[float], labels: list[str], side: str) -> None:
        page, (left, top, right, bottom) = self.page, self.box
        tick, pad = TICK_PT * page.pt, TICK_PAD_PT * page.pt
        lo, hi = axes.y_scale()
        widest = 0.0
        for y, label in zip(ticks, labels, strict=True):
            if not (min(lo, hi) - 1e-9 * abs(hi - lo) <= y <= max(lo, hi) + 1e-9 * abs(hi - lo)):
                continue
            yp = axes._y_px(y)
            if side == "left":
                page.draw.line([(left - tick, yp), (left, yp)], fill=FRAME_RGB)
                widest = max(widest, page.text(left - tick - pad, yp, label, "medium", anchor="rm"))
            else:
                page.draw.line([(right, yp), (right + tick, yp)], fill=FRAME_RGB)
                widest = max(
                    widest, page.text(right + tick + pad, yp, label, "medium", anchor="lm")
                )
        if axes._y.label:
            offset = tick + pad + widest + LABEL_PAD_PT * page.pt
            x = left - offset if side == "left" else right + offset
            page.text(
                x,
                (top + bottom) / 2,
                axes._y.label,
                "medium",
                anchor="rm" if side == "left" else "lm",
                rotate=True,
                colour=axes._y.label_colour,
            )

    def _x_px(self, x: float) -> float:
        assert self.xlim is not None
        x0, x1 = self.xlim
        return self.box[0] + (x - x0) * self.width_px / (x1 - x0)

    def _y_px(self, y: float) -> float:
        lo, hi = self.y_scale()
        return self.box[3] - (y - lo) * self.height_px / (hi - lo)


def _with_margins(lo: float, hi: float) -> tuple[float, float]:
    if hi - lo <= 1e-12 * max(abs(lo), abs(hi), 1.0):
        pad = abs(lo) * MARGIN if lo else MARGIN
        lo, hi = lo - pad, hi + pad
    span = hi - lo
    return lo - MARGIN * span, hi + MARGIN * span


class Page:
    """One PNG: a white RGB image ``width`` x ``height`` inches at ``dpi``, and its panels."""

    def __init__(self, width_in: float, height_in: float, dpi: int) -> None:
        self.dpi = dpi
        self.pt = dpi / 72.0
        self.size = (round(width_in * dpi), round(height_in * dpi))
        self.image = Image.new("RGB", self.size, (255, 255, 255))
        self.draw = ImageDraw.Draw(self.image)
        self.groups: list[list[Axes]] = []
        self._texts: list[tuple[float, float, str, str, str, str]] = []

    def subplots(
        self,
        rows: int,
        margins_in: tuple[float, float, float, float],
        hspace: float,
        region_in: tuple[float, float, float, float] | None = None,
    ) -> list[Axes]:
        """``rows`` panels sharing x, stacked inside ``margins_in`` (left, right, top, bottom,
        inches) of ``region_in`` (x, y, width, height in inches from the page's top left; the
        whole page by default), ``hspace`` times a panel's height between panels (matplotlib's
        gridspec rule); x tick labels on the lowest only."""
        rx, ry, rw, rh = region_in or (0.0, 0.0, self.size[0] / self.dpi, self.size[1] / self.dpi)
        m_left, m_right, m_top, m_bottom = margins_in
        left, right = (rx + m_left) * self.dpi, (rx + rw - m_right) * self.dpi
        top, bottom = (ry + m_top) * self.dpi, (ry + rh - m_bottom) * self.dpi
        height = (bottom - top) / (rows + hspace * (rows - 1))
        gap = hspace * height
        group = []
        for r in range(rows):
            y0 = top + r * (height + gap)
            box = (round(left), round(y0), round(right), round(y0 + height))
            group.append(Axes(self, box))
        for axes in group[:-1]:
            axes.x_tick_labels = False
        self.groups.append(group)
        return group

    def suptitle(
        self, text: str, y_in: float, fontsize: str = "large", x_in: float | None = None
    ) -> None:
        """A centred title whose first line's top is ``y_in`` inches from the page's top."""
        x = self.size[0] / 2 if x_in is None else x_in * self.dpi
        self._texts.append((x, y_in * self.dpi, text, fontsize, "ma", "center"))

    def x_ticks(self, axes: Axes) -> tuple[list[float], list[str]]:
        assert axes.xlim is not None
        intervals = int(np.clip(axes.width_px / (3 * FONT_PT * self.pt), 1, 9))
        ticks = nice_ticks(*axes.xlim, intervals)
        return ticks, tick_labels(ticks)

    def save(self, path: Path) -> None:
        """Draw every panel (x limits shared within each group) and write the PNG."""
        for group in self.groups:
            limits = [lim for lim in (axes.data_xlim() for axes in group) if lim is not None]
            xlim = (
                _with_margins(min(a for a, _ in limits), max(b for _, b in limits))
                if limits
                else (0.0, 1.0)
            )
            for axes in group:
                axes.xlim = xlim
                axes.draw()
        for x, y, text, size, anchor, align in self._texts:
            self.draw.multiline_text(
                (x, y), text, fill=FRAME_RGB, font=self._font(size), anchor=anchor, align=align
            )
        write_png(path, np.asarray(self.image))

    # --- primitives ----------------------------------------------------------------------

    def _font(self, size: str) -> ImageFont.FreeTypeFont:
        return _font(FONT_PT * SIZES[size] * self.pt)

    def text(
        self,
        x: float,
        y: float,
        text: str,
        size: str,
        *,
        anchor: str,
        rotate: bool = False,
        colour: str = "k",
    ) -> float:
        """Draw ``text`` at ``(x, y)`` (Pillow anchor); its width in pixels as laid out.  With
        ``rotate`` it reads upwards, ``anchor`` placing the rotated box (r: its right edge at x,
        l: its left edge; m: centred on y)."""
        font = self._font(size)
        fill = rgb(colour)
        if not rotate:
            self.draw.text((x, y), text, fill=fill, font=font, anchor=anchor)
            return float(font.getlength(text))
        left, _, right, _ = font.getbbox(text, anchor="ls")
        ascent, descent = font.getmetrics()
        mask = Image.new("L", (max(1, math.ceil(right - min(left, 0))), ascent + descent), 0)
        ImageDraw.Draw(mask).text((-min(left, 0), ascent), text, fill=255, font=font, anchor="ls")
        mask = mask.transpose(Image.Transpose.ROTATE_90)
        w, h = mask.size
        x0 = x - w if anchor[0] == "r" else x
        self.image.paste(fill, (round(x0), round(y - h / 2)), mask)
        return float(w)

    def blend(
        self, box: tuple[float, float, float, float], colour: tuple[int, int, int], alpha: float
    ) -> None:
        x0, y0, x1, y1 = (round(v) for v in box)
        if x1 > x0 and y1 > y0:
            mask = Image.new("L", (x1 - x0, y1 - y0), round(alpha * 255))
            self.image.paste(colour, (x0, y0), mask)

    def stroke(self, axes: Axes, line: Line, scale: tuple[float, float]) -> None:
        """``line`` in ``axes`` on the y scale ``scale``, split at non-finite samples."""
        assert axes.xlim is not None
        (x0, x1), (lo, hi) = axes.xlim, scale
        px = (line.x - x0) * (axes.width_px / (x1 - x0))
        py = (hi - line.y) * (axes.height_px / (hi - lo))
        finite = np.isfinite(px) & np.isfinite(py)
        if not finite.any():
            return
        edges = np.flatnonzero(np.diff(np.r_[False, finite, False].astype(np.int8)))
        xy = np.column_stack((px, py))
        runs = [xy[a:b] for a, b in zip(edges[::2], edges[1::2], strict=True)]
        self.stroke_px(axes, runs, line.colour, line.width_pt, line.dashes)

    def stroke_px(
        self,
        axes: Axes,
        runs: list[np.ndarray],
        colour: tuple[int, int, int],
        width_pt: float,
        dashes: tuple[float, ...],
    ) -> None:
        """Polylines (each an (n, 2) array of panel pixels), antialiased, clipped to the panel.

        The coverage mask spans only the lines' bounding box (aligned to whole pixels), so a
        flat line costs a strip, not the panel."""
        ss = SUPERSAMPLE
        width = max(1, round(width_pt * self.pt * ss))
        pattern = tuple(d * width_pt * self.pt * ss for d in dashes)
        runs = [run for run in runs if len(run)]
        if not runs:
            return
        reach = width / 2 + 1
        w, h = axes.width_px, axes.height_px
        lows = np.min([run.min(axis=0) for run in runs], axis=0) * ss - reach
        highs = np.max([run.max(axis=0) for run in runs], axis=0) * ss + reach
        x0, y0 = max(0, math.floor(lows[0] / ss)), max(0, math.floor(lows[1] / ss))
        x1, y1 = min(w, math.ceil(highs[0] / ss)), min(h, math.ceil(highs[1] / ss))
        if x1 <= x0 or y1 <= y0:
            return
        mask = Image.new("L", ((x1 - x0) * ss, (y1 - y0) * ss), 0)
        draw = ImageDraw.Draw(mask)
        joint = "curve" if width > 2 else None
        offset = np.array((x0 * ss, y0 * ss), float)
        for run in runs:
            scaled = run * ss - offset
            for piece in _dashed(scaled, pattern) if pattern else [scaled.tolist()]:
                if len(piece) > 1:
                    draw.line(piece, fill=255, width=width, joint=joint)
                elif piece:
                    draw.point(piece[0], fill=255)
        self.image.paste(colour, (axes.box[0] + x0, axes.box[1] + y0), mask.reduce(ss))

    def vline(
        self,
        x: float,
        span: tuple[int, int],
        colour: tuple[int, int, int],
        width_pt: float,
        dashes: tuple[float, ...],
    ) -> None:
        """A vertical line at page column ``x`` from ``span[0]`` to ``span[1]``, crisp (a
        vertical stroke has no edge to smooth), dashed as matplotlib dashes it."""
        width = max(1, round(width_pt * self.pt))
        coverage = min(1.0, width_pt * self.pt)  # a stroke thinner than a pixel paints it paler
        r, g, b = (round(255 - (255 - c) * coverage) for c in colour)
        colour = (r, g, b)
        xp = round(x)  # Pillow centres a wider stroke on it
        top, bottom = span
        if not dashes:
            self.draw.line([(xp, top), (xp, bottom)], fill=colour, width=width)
            return
        for first, last in _dash_rows(top, bottom, [d * width_pt * self.pt for d in dashes]):
            self.draw.line([(xp, first), (xp, last)], fill=colour, width=width)

    def legend(self, axes: Axes, lines: list[Line], loc: str, size: str, ncol: int) -> None:
        """matplotlib's legend box (frame 0.8 alpha, rows filled left to right)."""
        if not lines:
            return
        font = self._font(size)
        em = font.size
        cols = max(1, min(ncol, len(lines)))
        rows = math.ceil(len(lines) / cols)
        handle, gap, colgap = 2.0 * em, 0.8 * em, 2.0 * em
        widths = [
            max(font.getlength(lines[i].label or "") for i in range(c, len(lines), cols))
            for c in range(cols)
        ]
        row_h = em * 1.5
        pad = 0.4 * em
        box_w = 2 * pad + sum(handle + gap + w for w in widths) + colgap * (cols - 1)
        box_h = 2 * pad + rows * row_h - 0.5 * em
        inset = 0.5 * em
        left, top, right, bottom = axes.box
        x0 = left + inset if "left" in loc else right - inset - box_w
        y0 = top + inset if "upper" in loc else bottom - inset - box_h
        self.blend((x0, y0, x0 + box_w, y0 + box_h), (255, 255, 255), 0.8)
        self.draw.rectangle(
            (round(x0), round(y0), round(x0 + box_w), round(y0 + box_h)), outline=(204, 204, 204)
        )
        for i, line in enumerate(lines):
            r, c = divmod(i, cols)
            x = x0 + pad + sum(handle + gap + w + colgap for w in widths[:c])
            y = y0 + pad + r * row_h + em / 2
            sample = Axes(self, (round(x), round(y - em / 2), round(x + handle), round(y + em / 2)))
            self.stroke_px(
                sample,
                [np.array([(0.0, em / 2), (handle, em / 2)])],
                line.colour,
                line.width_pt,
                line.dashes,
            )
            self.draw.text(
                (x + handle + gap, y), line.label or "", fill=FRAME_RGB, font=font, anchor="lm"
            )


def _dash_rows(top: int, bottom: int, pattern: list[float]) -> list[tuple[int, int]]:
    """The runs of pixel rows (first, last, both inclusive) from ``top`` to ``bottom`` that a
    dash ``pattern`` (on, off, on, off... in pixels) paints: a row is painted when its centre
    falls on an "on" stretch.  Rounding each dash's ends instead, a gap narrower than two
    pixels could vanish where one dash's rounded end met the next one's rounded start, and
    a dashed line drew as an irregular dash-dot."""
    period = sum(pattern)
    if period <= 0:
        return [(top, bottom)]
    ends = np.cumsum(pattern)
    rows = np.arange(top, bottom + 1)
    phase = np.mod(rows - top + 0.5, period)
    on = np.searchsorted(ends, phase, side="right") % 2 == 0
    runs: list[tuple[int, int]] = []
    start: int | None = None
    for row, painted in zip(rows.tolist(), on.tolist(), strict=True):
        if painted and start is None:
            start = row
        elif not painted and start is not None:
            runs.append((start, row - 1))
            start = None
    if start is not None:
        runs.append((start, bottom))
    return runs


def _dashed(xy: np.ndarray, pattern: tuple[float, ...]) -> list[list[Any]]:
    """The "on" pieces of the polyline ``xy`` under a dash ``pattern`` (on, off, on, off...
    lengths, from the line's start): each a list of points, the cut ends interpolated."""
    if len(xy) > 1:
        seg = np.hypot(*np.diff(xy, axis=0).T)
        xy = xy[np.r_[True, seg > 0]]
    if len(xy) < 2:
        return [xy.tolist()]
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]
    period, total = sum(pattern), float(s[-1])
    offsets = np.cumsum((0.0, *pattern))[:-1][0::2]
    lengths = np.asarray(pattern[0::2])
    starts = (np.arange(int(total // period) + 1)[:, None] * period + offsets).ravel()
    ends = np.minimum((starts.reshape(-1, len(offsets)) + lengths).ravel(), total)
    keep = starts < total
    starts, ends = starts[keep], ends[keep]
    xa, ya = np.interp(starts, s, xy[:, 0]), np.interp(starts, s, xy[:, 1])
    xb, yb = np.interp(ends, s, xy[:, 0]), np.interp(ends, s, xy[:, 1])
    first = np.searchsorted(s, starts, "right").tolist()
    last = np.searchsorted(s, ends, "left").tolist()
    points = xy.tolist()
    heads = zip(xa.tolist(), ya.tolist(), strict=True)
    tails = zip(xb.tolist(), yb.tolist(), strict=True)
    return [
        [head, *points[i:j], tail]
        for head, tail, i, j in zip(heads, tails, first, last, strict=True)
    ]


def write_png(path: Path, pixels: np.ndarray) -> None:
    """An 8-bit RGB PNG of ``pixels`` (height x width x 3), every row filtered "Up" (the
    difference to the row above: a plot's rows repeat, so they become zeros) and deflated at
    level 1.  Pillow's encoder tries all five filters on every row, which made it three
    quarters of a page's drawing time; the file is a plain PNG (ISO/IEC 15948) all the same."""
    height, width, _ = pixels.shape
    rows = pixels.reshape(height, width * 3)
    data = np.empty((height, 1 + width * 3), np.uint8)
    data[:, 0] = 2  # filter type Up
    data[0, 1:] = rows[0]
    np.subtract(rows[1:], rows[:-1], out=data[1:, 1:])

    def chunk(kind: bytes, body: bytes) -> bytes:
        return (
            struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
        )

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)  # 8-bit RGB, no interlace
    png = (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(data.tobytes(), 1))
        + chunk(b"IEND", b"")
    )
    path.write_bytes(png)
