"""Parameter paths: where in a scenario (or its vehicle or calibration file) a value goes.

A campaign varies a scenario by writing values into the scenario's own YAML data, then loading
the result through the normal scenario loader, so every variant is a plain scenario.  A path
names one value (the syntax is specified in ``docs/campaign-format.md``)::

    road.grade_pct                      a key, keys separated by '.'
    timeline[1].pedal_pct               [N] picks item N (from 0) of a list
    faults[label=clutch lost].start_s   [KEY=VALUE] picks the one list item whose KEY is VALUE
    vehicle:vehicle.mass_kg             'vehicle:' addresses the vehicle file the scenario uses
    calibration:schedule.upshift_kmh.1-2[6]   'calibration:' the reference TCU's calibration

Setting creates a missing last key (or missing mappings on the way), so ``road.adhesion`` works
on a scenario without ``road:``; list items must exist.  Whether the key is meaningful is the
scenario loader's business, which checks every variant like any scenario.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Literal

__all__ = ["DOCUMENTS", "ParamPath", "PathError", "parse_path", "set_value"]

Document = Literal["scenario", "vehicle", "calibration"]
DOCUMENTS: tuple[Document, ...] = ("scenario", "vehicle", "calibration")

_TOKEN = re.compile(r"\.?([^.\[\]=]+)|\[(\d+)\]|\[([^=\[\]]+)=([^\[\]]*)\]")


class PathError(ValueError):
    """A path that cannot be parsed or does not fit the data (the message says why)."""


Step = str | int | tuple[str, str]
"""A mapping key, a list index, or a (key, value) selector of a list item."""


@dataclass(frozen=True)
class ParamPath:
    """A parsed path: which document, and the steps into it."""

    text: str
    document: Document
    steps: tuple[Step, ...]


def parse_path(text: str) -> ParamPath:
    """Parse ``text``; raises :class:`PathError` with the reason."""
    document: Document = "scenario"
    body = text.strip()
    for prefix in ("vehicle", "calibration"):
        if body.startswith(prefix + ":"):
            document = prefix
            body = body[len(prefix) + 1 :]
            break
    if not body:
        raise PathError(f"empty path {text!r}")
    steps: list[Step] = []
    pos = 0
    while pos < len(body):
        match = _TOKEN.match(body, pos)
        if match is None or (match.group(1) is not None and pos > 0 and body[pos] != "."):
            raise PathError(f"cannot read path {text!r} at {body[pos:]!r}")
        key, index, sel_key, sel_value = match.groups()
        if key is not None:
            if pos == 0 and body.startswith("."):
                raise PathError(f"path {text!r} starts with '.'")
            steps.append(key.strip())
        elif index is not None:
            if not steps:
                raise PathError(f"path {text!r} starts with an index; name a key first")
            steps.append(int(index))
        else:
            if not steps:
                raise PathError(f"path {text!r} starts with a selector; name a key first")
            steps.append((sel_key.strip(), sel_value.strip()))
        pos = match.end()
    if not isinstance(steps[-1], str) and not isinstance(steps[-1], int):
        raise PathError(f"path {text!r} ends with a selector; name the key to set inside it")
    return ParamPath(text, document, tuple(steps))


def set_value(data: dict[str, Any], path: ParamPath, value: Any) -> None:
    """Write ``value`` at ``path`` inside ``data`` (changed in place)."""
    node: Any = data
    where = ""
    for i, step in enumerate(path.steps):
        last = i == len(path.steps) - 1
        if isinstance(step, str):
            if not isinstance(node, dict):
                raise PathError(f"{path.text}: {where or 'the top'} is not a mapping")
            if last:
                node[step] = value
                return
            if step not in node or node[step] is None:
                node[step] = {}
            node = node[step]
            where = f"{where}.{step}" if where else step
        elif isinstance(step, int):
            if not isinstance(node, list):
                raise PathError(f"{path.text}: {where} is not a list")
            if step >= len(node):
                raise PathError(f"{path.text}: {where} has {len(node)} items, no [{step}]")
            if last:
                node[step] = value
                return
            node = node[step]
            where = f"{where}[{step}]"
        else:
            key, wanted = step
            if not isinstance(node, list):
                raise PathError(f"{path.text}: {where} is not a list")
            hits = [
                item for item in node if isinstance(item, dict) and str(item.get(key)) == wanted
            ]
            if len(hits) != 1:
                found = "no item" if not hits else f"{len(hits)} items"
                raise PathError(f"{path.text}: {where} has {found} with {key} = {wanted!r}")
            node = hits[0]
            where = f"{where}[{key}={wanted}]"
