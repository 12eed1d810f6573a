"""report.html: one self-contained file (inline CSS, PNG figures as data URIs, no scripts).

Sections: the verdict per check; a pass/fail map over two parameters; every check's margin
and every metric that varies, against every parameter; the worst variants with their plots and
the command that reruns each alone; the search's progress; the table of all variants.
Figures are drawn with matplotlib's object API on the Agg canvas (no pyplot state).
"""

from __future__ import annotations

import base64
import html
import io
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .model import Scalar

if TYPE_CHECKING:
    from .run import CampaignResult

__all__ = ["figure_sections", "write_report"]

_PASS = "#2e7d32"
_FAIL = "#c62828"
_NA = "#9e9e9e"
_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:24px;
color:#1d1d1d;max-width:1400px}
h1{margin-bottom:4px}h2{margin-top:32px;border-bottom:1px solid #ddd;padding-bottom:4px}
table{border-collapse:collapse;font-size:13px;margin:8px 0}
th,td{border:1px solid #ddd;padding:3px 8px;text-align:right}
th{background:#f4f4f4}td.l,th.l{text-align:left}
.pass{color:#2e7d32;font-weight:600}.fail{color:#c62828;font-weight:600}
.error{color:#8d6e00;font-weight:600}
td.cp{background:#e8f5e9}td.cf{background:#ffebee}
code,pre{background:#f6f8fa;padding:2px 5px;border-radius:3px;font-size:12px}
pre{padding:8px;overflow-x:auto}
.meta{color:#555}.badge{display:inline-block;padding:2px 10px;border-radius:10px;color:#fff}
.worst{border:1px solid #ddd;border-radius:6px;padding:8px 16px;margin:12px 0}
img{max-width:100%}
"""


def write_report(
    result: CampaignResult, path: Path, *, command: str = "", figures: dict[str, str] | None = None
) -> None:
    """Write the report of ``result`` to ``path`` (atomically); ``figures`` from
    :func:`figure_sections` when drawn beforehand."""
    text = render(result, command=command, figures=figures)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def figure_sections(result: CampaignResult) -> dict[str, str]:
    """The report's charts (matplotlib: most of the report's cost), which depend on the
    variants' outcomes only: :func:`hil.campaign.run.run_campaign` draws them while the worst
    variants rerun with plots."""
    return {
        "map": _map_section(result),
        "scatter": _scatter_section(result),
        "search": _search_section(result) if result.history else "",
    }


def render(
    result: CampaignResult, *, command: str = "", figures: dict[str, str] | None = None
) -> str:
    if figures is None:
        figures = figure_sections(result)
    c = result.campaign
    total = len(result.outcomes)
    passed, failed, errors = result.count("passed"), result.count("failed"), result.count("error")
    verdict = "PASSED" if result.passed and total else "FAILED"
    colour = _PASS if verdict == "PASSED" else _FAIL
    how = (
        f"{c.design.kind} design, {c.design.count} variants"
        if c.design is not None
        else f"search ({c.search.method}, {_goal(c)}), budget {c.search.budget}"  # type: ignore[union-attr]
    )
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>campaign {_e(c.name)}</title><style>{_CSS}</style></head><body>",
        f"<h1>Campaign {_e(c.name)} <span class='badge' style='background:{colour}'>"
        f"{verdict}</span></h1>",
        f"<p>{_e(c.description)}</p>" if c.description else "",
        "<p class='meta'>",
        f"base scenario <code>{_e(str(c.base))}</code> · {how} · seed {c.seed}<br>",
        f"{total} variants: <span class='pass'>{passed} passed</span>, "
        f"<span class='fail'>{failed} failed</span>, <span class='error'>{errors} errors</span>"
        f" · {result.resumed} resumed from an earlier run · {result.workers} workers · "
        f"{result.wall_s:.1f} s wall<br>",
        f"command: <code>{_e(command)}</code>" if command else "",
        "</p>",
        _parameters_table(result),
        _checks_table(result),
    ]
    if result.nondeterministic:
        parts.append(
            "<p class='fail'>Rerunning variants "
            + ", ".join(str(i) for i in result.nondeterministic)
            + " gave another result than their first run (not deterministic).</p>"
        )
    parts.append(figures["map"])
    parts.append(figures["scatter"])
    if result.history:
        parts.append(figures["search"])
    parts.append(_worst_section(result))
    parts.append(_variants_table(result))
    parts.append("</body></html>\n")
    return "".join(p for p in parts if p)


# ---------------------------------------------------------------------- tables
def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _n(x: float | int | None, digits: int = 4) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    if isinstance(x, int):
        return str(x)
    return f"{x + 0.0:.{digits}g}"  # + 0.0: a -0.0 read back from an older results.csv -> "0"


def _v(x: Scalar) -> str:
    return _n(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else str(x)


def _goal(c: Any) -> str:
    s = c.search
    return {
        "min_margin": f"minimise the margin of '{s.target}'",
        "max": f"maximise {s.target}",
        "min": f"minimise {s.target}",
    }[s.goal]


def _parameters_table(result: CampaignResult) -> str:
    rows = []
    for p in result.campaign.parameters:
        if p.values is not None:
            domain = "values " + ", ".join(_v(v) for v in p.values)
        elif p.distribution is not None:
            d = p.distribution
            domain = f"{d.kind}({_n(d.a)}, {_n(d.b)})"
        else:
            assert p.bounds is not None
            domain = f"range [{_n(p.bounds[0])}, {_n(p.bounds[1])}]"
            if p.count:
                domain += f", {p.count} points"
        paths = "<br>".join(f"<code>{_e(x.text)}</code>" for x in p.paths)
        rows.append(
            f"<tr><td class='l'>{_e(p.name)}</td><td class='l'>{paths}</td>"
            f"<td class='l'>{_e(domain)}</td></tr>"
        )
    return (
        "<h2>Parameters</h2><table><tr><th class='l'>name</th><th class='l'>path</th>"
        "<th class='l'>domain</th></tr>" + "".join(rows) + "</table>"
    )


def _checks_table(result: CampaignResult) -> str:
    rows = []
    ran = [o for o in result.outcomes if o.status != "error"]
    for name in result.campaign.check_names:
        checks = [(o, o.check(name)) for o in ran]
        ok = sum(1 for _, ch in checks if ch is not None and ch.passed)
        # a check that did not apply to the TCU is neither passed nor failed: out of the count
        checks = [(o, ch) for o, ch in checks if ch is None or ch.passed is not None]
        margins = [
            (ch.margin, o.index) for o, ch in checks if ch is not None and ch.margin is not None
        ]
        lowest = min(margins) if margins else None
        limit = next((ch.limit for _, ch in checks if ch is not None and ch.limit), "")
        cls = "pass" if ok == len(checks) else "fail"
        rows.append(
            f"<tr><td class='l'>{_e(name)}</td><td class='l'>{_e(limit)}</td>"
            f"<td class='{cls}'>{ok}/{len(checks)}</td>"
            f"<td>{_n(lowest[0]) if lowest else '–'}</td>"
            f"<td>{f'v{lowest[1]:04d}' if lowest else '–'}</td></tr>"
        )
    return (
        "<h2>Verdict per check</h2><p class='meta'>margin: signed distance of the value to "
        "the limit, positive = passing (docs/campaign-format.md)</p><table><tr>"
        "<th class='l'>check</th><th class='l'>limit</th><th>passed</th>"
        "<th>lowest margin</th><th>in variant</th></tr>" + "".join(rows) + "</table>"
    )


def _check_cell(passed: bool | None, margin: float | None) -> str:
    if passed is None:
        return "<td title='not applicable to the TCU under test'>n/a</td>"
    return f"<td class='{'cp' if passed else 'cf'}'>{_n(margin)}</td>"


def _variants_table(result: CampaignResult) -> str:
    c = result.campaign
    head = "".join(f"<th>{_e(p)}</th>" for p in c.parameter_names)
    head += "".join(f"<th>{_e(n)}<br><small>margin</small></th>" for n in c.check_names)
    rows = []
    for o in result.outcomes:
        values = result.values[o.index]
        cells = "".join(f"<td>{_e(_v(values[p]))}</td>" for p in c.parameter_names)
        for name in c.check_names:
            ch = o.check(name)
            if ch is None:
                cells += "<td>–</td>"
            else:
                cells += _check_cell(ch.passed, ch.margin)
        note = f"<td class='l'>{_e(o.error)}</td>" if o.error else "<td></td>"
        rows.append(
            f"<tr><td>v{o.index:04d}</td><td class='{o.status}'>{o.status}</td>{cells}{note}</tr>"
        )
    return (
        "<h2>All variants</h2><table><tr><th>variant</th><th>status</th>"
        + head
        + "<th class='l'>error</th></tr>"
        + "".join(rows)
        + "</table>"
    )


# ---------------------------------------------------------------------- figures
def _png(fig: Any) -> str:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def _img(uri: str, alt: str) -> str:
    return f"<img src='{uri}' alt='{_e(alt)}'>"


def _numeric(result: CampaignResult, name: str) -> tuple[list[float], list[str] | None]:
    """A parameter's values as x coordinates (a list of strings: their position, with labels)."""
    raw = [result.values[o.index][name] for o in result.outcomes]
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in raw):
        return [float(v) for v in raw], None
    labels = sorted({str(v) for v in raw})
    return [float(labels.index(str(v))) for v in raw], labels


def _map_section(result: CampaignResult) -> str:
    from matplotlib.figure import Figure

    names = result.campaign.report.map_params
    if not result.outcomes:
        return ""
    fig = Figure(figsize=(7.5, 5.2), dpi=90, layout="constrained")
    ax = fig.add_subplot()
    passed = [o.passed for o in result.outcomes]
    if len(names) == 2:
        (xs, xl), (ys, yl) = _numeric(result, names[0]), _numeric(result, names[1])
        cells: dict[tuple[float, float], list[bool]] = {}
        for x, y, ok in zip(xs, ys, passed, strict=True):
            cells.setdefault((x, y), []).append(ok)
        grid_like = len(cells) < len(xs) or len(cells) <= 400
        for (x, y), oks in cells.items():
            share = sum(oks) / len(oks)
            colour = (1 - share) * _rgb(_FAIL) + share * _rgb(_PASS)
            ax.scatter(
                [x],
                [y],
                s=260 if grid_like else 40,
                marker="s" if grid_like else "o",
                color=[tuple(colour)],
                edgecolors="white",
            )
            if len(oks) > 1:
                ax.annotate(
                    f"{sum(oks)}/{len(oks)}",
                    (x, y),
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white",
                )
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        _labels(ax, xl, yl)
        title = f"pass/fail over {names[0]} × {names[1]}"
        if len(result.campaign.parameters) > 2:
            title += " (a cell: passed/all over the other parameters)"
    else:
        xs, xl = _numeric(result, names[0])
        ax.scatter(
            xs, [1 if ok else 0 for ok in passed], c=[_PASS if ok else _FAIL for ok in passed]
        )
        ax.set_yticks([0, 1], ["failed", "passed"])
        ax.set_xlabel(names[0])
        _labels(ax, xl, None)
        title = f"pass/fail over {names[0]}"
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    return (
        f"<h2>Pass/fail map</h2><p class='meta'>green: passed, red: failed; "
        f"{_e(' × '.join(names))}</p>" + _img(_png(fig), "pass/fail map")
    )


def _rgb(hex_colour: str) -> Any:
    import numpy as np

    return np.array([int(hex_colour[i : i + 2], 16) / 255 for i in (1, 3, 5)])


def _labels(ax: Any, xl: list[str] | None, yl: list[str] | None) -> None:
    if xl is not None:
        ax.set_xticks(range(len(xl)), xl)
    if yl is not None:
        ax.set_yticks(range(len(yl)), yl)


def _series(result: CampaignResult) -> list[tuple[str, list[float | None]]]:
    """Each check's margin, then each metric that varies over the variants."""
    out: list[tuple[str, list[float | None]]] = []
    outs = result.outcomes
    for name in result.campaign.check_names:
        ys = [(ch.margin if (ch := o.check(name)) is not None else None) for o in outs]
        if any(y is not None for y in ys):
            out.append((f"margin: {name}", ys))
    chosen = result.campaign.report.metrics
    for name in chosen if chosen is not None else result.campaign.metric_names:
        ys = [o.metric(name) for o in outs]
        present = {y for y in ys if y is not None}
        if len(present) > 1 or (chosen is not None and present):
            out.append((name, ys))
    return out


def _scatter_section(result: CampaignResult) -> str:
    from matplotlib.figure import Figure

    series = _series(result)
    params = result.campaign.parameter_names
    if not series or not result.outcomes:
        return ""
    images = []
    xs_of = {p: _numeric(result, p) for p in params}
    for label, ys in series:
        colours = _point_colours(result, label)
        fig = Figure(figsize=(3.4 * len(params) + 0.6, 2.5), dpi=80, layout="constrained")
        axes = fig.subplots(1, len(params), squeeze=False)[0]
        for ax, p in zip(axes, params, strict=True):
            xs, xl = xs_of[p]
            pts = [(x, y, col) for x, y, col in zip(xs, ys, colours, strict=True) if y is not None]
            ax.scatter([q[0] for q in pts], [q[1] for q in pts], c=[q[2] for q in pts], s=14)
            if label.startswith("margin: "):
                ax.axhline(0.0, color="#888", lw=0.8, ls="--")
            ax.set_xlabel(p, fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            _labels(ax, xl, None)
        axes[0].set_ylabel(label, fontsize=8)
        fig.suptitle(label, fontsize=9)
        images.append(_img(_png(fig), label))
    return (
        "<h2>Margins and metrics against each parameter</h2><p class='meta'>one point per "
        "variant; a check's margin coloured by that check (green passed, red failed, grey "
        "did not apply), a metric by the variant's verdict; a margin below the dashed line "
        "fails; metrics "
        "that are the same in every variant are left out</p>" + "".join(images)
    )


def _point_colours(result: CampaignResult, label: str) -> list[str]:
    """One colour per variant for the chart ``label``.

    A check's margin chart is coloured by that check's own verdict (grey: it did not apply or
    never ran), so a point above the dashed line is never red because another check of the
    variant failed; a metric chart, which plots no check, by the variant's verdict.
    """
    if not label.startswith("margin: "):
        return [_PASS if o.passed else _FAIL for o in result.outcomes]
    name = label.removeprefix("margin: ")
    verdicts = [(ch.passed if (ch := o.check(name)) is not None else None) for o in result.outcomes]
    return [_NA if ok is None else _PASS if ok else _FAIL for ok in verdicts]


def _search_section(result: CampaignResult) -> str:
    from matplotlib.figure import Figure

    h = result.history
    fig = Figure(figsize=(7, 3), dpi=90, layout="constrained")
    ax = fig.add_subplot()
    ax.plot(range(len(h)), h, ".", color="#555", label="variant")
    best = [min(h[: i + 1]) for i in range(len(h))]
    ax.plot(range(len(h)), best, "-", color=_FAIL, label="best so far")
    ax.set_xlabel("variant (evaluation order)")
    ax.set_ylabel("objective (minimised)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return (
        f"<h2>Search</h2><p class='meta'>scipy.optimize.differential_evolution, "
        f"{_e(_goal(result.campaign))}; {len(h)} runs</p>" + _img(_png(fig), "search")
    )


def _worst_section(result: CampaignResult) -> str:
    if not result.worst:
        return ""
    blocks = []
    for index in result.worst:
        o = next(x for x in result.outcomes if x.index == index)
        values = result.values[index]
        folder = (result.out / "runs" / f"v{index:04d}").resolve()
        params = ", ".join(f"{k} = {_v(v)}" for k, v in values.items())
        failed = [ch for ch in o.checks if ch.passed is False]
        lines = (
            "".join(
                f"<li><span class='fail'>FAIL</span> {_e(ch.name)}: {_n(ch.value)} "
                f"(limit {_e(ch.limit or '?')}, margin {_n(ch.margin)})</li>"
                for ch in failed
            )
            or "<li><span class='pass'>all checks passed</span></li>"
        )
        rerun_out = f"runs/{result.campaign.name}-v{index:04d}"
        cmd = f"hil run {folder / 'input' / 'scenario.yaml'} --out {rerun_out}"
        plots = "".join(
            _img(_file_uri(folder / name), name)
            for name in ("vehicle.png", "driveline.png", "shifts.png")
            if (folder / name).is_file()
        )
        blocks.append(
            f"<div class='worst'><h3>v{index:04d} <span class='{o.status}'>{o.status}</span>"
            f"</h3><p>{_e(params)} · seed {o.seed} · run folder <code>{_e(str(folder))}</code>"
            f"</p><ul>{lines}</ul><p>rerun alone:</p><pre>{_e(cmd)}</pre>{plots}</div>"
        )
    return "<h2>Worst variants</h2>" + "".join(blocks)


def _file_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")
