"""A check's limit (``in_range``, ``at_most``, ``at_least``, ``equals``, ``within``,
``within_percent``): the OpenHTF-style validator a measured value is judged by."""

from __future__ import annotations

from ..measurements import (
    AtLeast,
    AtMost,
    Equals,
    InRange,
    Validator,
    WithinPercent,
    WithinTolerance,
)
from ..source import Node, require

__all__ = ["VALIDATOR_KEYS", "read_validator"]

VALIDATOR_KEYS = ("in_range", "at_most", "at_least", "equals", "within", "within_percent")


def read_validator(m: dict[str, Node], entry: Node) -> Validator:
    """The one limit of a check entry."""
    keys = [k for k in VALIDATOR_KEYS if k in m]
    if len(keys) != 1:
        entry.fail(
            f"needs exactly one limit: {', '.join(VALIDATOR_KEYS)}"
            + (f" (got {', '.join(keys)})" if keys else "")
        )
    key = keys[0]
    node = m[key]
    if key == "in_range":
        pair = node.sequence()
        if len(pair) != 2:
            node.fail("in_range needs [MIN, MAX]")
        lo, hi = pair[0].number(), pair[1].number()
        if lo > hi:
            node.fail(f"in_range minimum {lo:g} is above its maximum {hi:g}")
        return InRange(lo, hi)
    if key == "at_most":
        return AtMost(node.number())
    if key == "at_least":
        return AtLeast(node.number())
    if key == "equals":
        return Equals(node.number())
    if key == "within":
        w = node.mapping(("target", "tolerance"))
        target = require(w, "target", node).number()
        return WithinTolerance(target, require(w, "tolerance", node).number(minimum=0.0))
    w = node.mapping(("target", "percent"))
    target = require(w, "target", node).number()
    return WithinPercent(target, require(w, "percent", node).number(positive=True))
