"""``allow:``: windows in which a message the bench receives from the TCU may be invalid
(timed out, bad counter or CRC) without failing the run, e.g. while a fault is expected to
upset it."""

from __future__ import annotations

from ..model import Allowance
from ..source import Node, require
from .context import Section

__all__ = ["read_allow"]


def read_allow(node: Node | None, section: Section) -> tuple[Allowance, ...]:
    """``allow:`` entries: a message the bench receives, ``from_s``, optional ``to_s``,
    ``bus`` and ``reason``."""
    if node is None:
        return ()
    buses = section.map.buses
    out: list[Allowance] = []
    for entry in node.sequence():
        m = entry.mapping(("message", "bus", "from_s", "to_s", "reason"))
        bus = m["bus"].choice(tuple(buses)) if "bus" in m else None
        msg_node = require(m, "message", entry)
        name = msg_node.string()
        where = [b for b, bm in buses.items() if name in {r.codec.name for r in bm.receive}]
        if not where or (bus is not None and bus not in where):
            known = ", ".join(sorted(section.map.received_names()))
            msg_node.fail(
                f"allow: {name!r} is not a message the bench receives from the TCU"
                f" (those are: {known})"
            )
        start = section.time(require(m, "from_s", entry), end_ok=False)
        end = section.time(m["to_s"]) if "to_s" in m else None
        if end is not None and end <= start:
            m["to_s"].fail("must be after from_s")
        reason = m["reason"].string() if "reason" in m else ""
        out.append(Allowance(name, start, end, bus, reason))
    return tuple(out)
