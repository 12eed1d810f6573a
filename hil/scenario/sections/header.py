"""The scenario's header: its name, duration, step and trace rates, seed, vehicle, and the
labels pytest and the applicability rules read (``tags``, ``requires``, ``xfail``)."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from ..source import Node, excerpt, require
from .context import relative, to_ns

__all__ = ["Header", "Labels", "read_header", "read_labels", "read_requires"]

_MAX_DURATION_S = 24 * 3600.0
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,99}")


@dataclass(frozen=True)
class Header:
    """The header's values, the duration and step in integer ns as the run counts them."""

    name: str
    duration_ns: int
    step_ns: int
    trace_ns: int
    description: str
    seed: int
    vehicle: str


@dataclass(frozen=True)
class Labels:
    """What pytest (markers, xfail) and the applicability rules (requires) read."""

    tags: tuple[str, ...]
    requires: tuple[str, ...]
    xfail: str


def read_header(top: dict[str, Node], root: Node, path: Path) -> Header:
    """Everything above the signal map: the later sections' times are checked against the
    duration, their rates against the step."""
    name = top["scenario"].string()
    if not _NAME.fullmatch(name):
        top["scenario"].fail(
            f"scenario name {excerpt(name)!r} must be a word of at most 100 characters "
            "(letters, digits, '_', '-', '.')"
        )
    duration_node = require(top, "duration_s", root)
    duration_s = duration_node.number(positive=True, maximum=_MAX_DURATION_S)
    step_ms = top["step_ms"].number(minimum=0.1, maximum=10.0) if "step_ms" in top else 1.0
    step_ns = round(step_ms * 1_000_000)
    if step_ns % 100_000:
        top["step_ms"].fail("must be a multiple of 0.1 ms")
    duration_ns = to_ns(duration_s)
    if duration_ns % step_ns:
        duration_node.fail(f"must be a whole number of steps ({step_ms:g} ms)")
    trace_ms = (
        top["trace_ms"].number(minimum=step_ms, maximum=1000.0)
        if "trace_ms" in top
        else max(10.0, step_ms)
    )
    if "trace_ms" in top and round(trace_ms * 1_000_000) % step_ns:
        top["trace_ms"].fail(f"must be a whole number of steps ({step_ms:g} ms)")
    description = top["description"].string() if "description" in top else ""
    seed = top["seed"].integer(minimum=0, maximum=2**32 - 1) if "seed" in top else 0
    vehicle = _vehicle(top["vehicle"], path) if "vehicle" in top else "paper_dsg"
    return Header(
        name=name,
        duration_ns=duration_ns,
        step_ns=step_ns,
        trace_ns=round(trace_ms * 1_000_000),
        description=description.strip(),
        seed=seed,
        vehicle=vehicle,
    )


def _vehicle(node: Node, path: Path) -> str:
    """A shipped vehicle name, or a vehicle file relative to the scenario."""
    vehicle = node.string()
    if vehicle.endswith((".yaml", ".yml")) or "/" in vehicle:
        return str(relative(path, node))
    return vehicle


def read_labels(top: dict[str, Node]) -> Labels:
    """``tags``, ``requires`` and ``xfail`` (none of them required)."""
    tags = tuple(t.string() for t in top["tags"].sequence()) if "tags" in top else ()
    requires = read_requires(top["requires"]) if "requires" in top else ()
    xfail = top["xfail"].string() if "xfail" in top else ""
    return Labels(tags, requires, xfail)


def read_requires(node: Node) -> tuple[str, ...]:
    """``requires: [kickdown, {limp_home: [hold_gear, fixed_gear]}]``: capabilities of the
    library's vocabulary, and what the TCU's limp home must be (kept as
    ``limp_home=KIND|KIND``); the scenario's, or one check's."""
    from hil.description.vocabulary import CAPABILITIES, LIMP_HOME_KINDS

    names = []
    for item in node.sequence():
        if isinstance(item.value, dict):
            kinds_node = item.mapping(("limp_home",)).get("limp_home")
            if kinds_node is None:
                item.fail("expected a capability or {limp_home: KIND or [KIND, ...]}")
            listed = isinstance(kinds_node.value, list)
            nodes = kinds_node.sequence() if listed else [kinds_node]
            kinds = [n.choice(tuple(LIMP_HOME_KINDS), "limp-home kind") for n in nodes]
            names.append("limp_home=" + "|".join(kinds))
            continue
        names.append(item.choice(tuple(CAPABILITIES), "capability of the library"))
    return tuple(dict.fromkeys(names))
