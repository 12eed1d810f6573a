"""When a check looks: its window, from fixed times, a fault's start and end, a condition
(``after: EXPR``), or the TCU's calibration (``reaction_ms`` with a DTC's debounce, heal and
aging: :mod:`hil.scenario.windows`); and the fault class a DTC check names."""

from __future__ import annotations

from typing import cast

from ..model import Trigger
from ..source import Node
from ..windows import CalibratedWindow, WindowKind
from .context import NS, to_ns
from .scope import CheckScope

__all__ = ["CALIBRATED_KEYS", "WINDOW_KEYS", "calibrated", "fault_class", "window"]

WINDOW_KEYS = ("from_s", "to_s", "after_fault", "during_fault", "after", "skip_ms", "within_ms")
CALIBRATED_KEYS = (
    "reaction_ms",
    "after_heal",
    "after_aging",
    "before_aging",
    "below_debounce",
    "fault_class",
)
"""Windows that follow the TCU's calibration (hil.scenario.windows): ``dtc:``/``uds_dtc:``."""
_ALLOWED_ENDS: dict[str, tuple[str, ...]] = {
    "after_fault": (),
    "after_heal": ("to_s",),
    "after_aging": ("to_s",),
    "before_aging": ("from_s",),
    "below_debounce": ("to_s",),
}
_KIND = {
    "after_fault": "debounce",
    "after_heal": "heal",
    "after_aging": "aging",
    "before_aging": "before_aging",
    "below_debounce": "below_debounce",
}


def window(
    scope: CheckScope, m: dict[str, Node], entry: Node, mode: str
) -> tuple[int, int, bool, Trigger | None]:
    """(start_ns, end_ns, latency, trigger) of a check's window; see scenarios/README.md.

    The start is ``from_s``, a fault's start (``after_fault``/``during_fault``) or, with
    ``after: EXPR``, the first instant EXPR holds (searched from ``from_s``); ``skip_ms``
    delays it.  The end is ``to_s``, the fault's end (``during_fault``), ``within_ms`` after
    the start, or the end of the run.
    """
    anchors = [k for k in ("after_fault", "during_fault", "after") if k in m]
    if len(anchors) > 1:
        m[anchors[1]].fail(
            f"use one of after_fault, during_fault, after; not {anchors[0]} and {anchors[1]}"
        )
    anchor = anchors[0] if anchors else None
    if anchor in ("after_fault", "during_fault") and "from_s" in m:
        m["from_s"].fail(f"use either from_s or {anchor}, not both")
    if "within_ms" in m and ("to_s" in m or "during_fault" in m):
        m["within_ms"].fail("use either within_ms or an end (to_s, during_fault), not both")
    if "within_ms" in m and "skip_ms" in m:
        m["skip_ms"].fail("skip_ms does not combine with within_ms")
    start = 0
    end = scope.duration_ns
    if "from_s" in m:
        start = scope.time(m["from_s"])
    if anchor in ("after_fault", "during_fault"):
        ref = scope.fault(m[anchor])
        start = ref.start_ns
        if anchor == "during_fault" and ref.end_ns is not None:
            end = min(ref.end_ns, scope.duration_ns)
    within = to_ns(m["within_ms"].number(positive=True) / 1000.0) if "within_ms" in m else None
    skip = to_ns(m["skip_ms"].number(minimum=0.0) / 1000.0) if "skip_ms" in m else 0
    latency = within is not None and mode == "eventually"
    if "to_s" in m:
        end = scope.time(m["to_s"])
    trigger = None
    if anchor == "after":
        trigger = Trigger(scope.expression(m["after"]), skip_ns=skip, within_ns=within)
    else:
        if within is not None:
            end = min(start + within, scope.duration_ns)
        start += skip
    if end <= start:
        entry.fail(f"the check's window is empty ({start / NS:g} s to {end / NS:g} s)")
    return start, end, latency, trigger


def calibrated(
    scope: CheckScope, m: dict[str, Node], entry: Node, mode: str, fault_cls: str | None
) -> CalibratedWindow | None:
    """A window that follows the TCU's calibration (``reaction_ms:``), or None."""
    anchors: list[str] = [
        k for k in ("after_heal", "after_aging", "before_aging", "below_debounce") if k in m
    ]
    if "reaction_ms" not in m:
        if anchors:
            m[anchors[0]].fail(f"{anchors[0]} needs 'reaction_ms:' (the reaction budget)")
        if "fault_class" in m:
            m["fault_class"].fail("fault_class: goes with reaction_ms")
        return None
    budget = to_ns(m["reaction_ms"].number(minimum=0.0, maximum=600_000.0) / 1000.0)
    if "after_fault" in m:
        anchors.insert(0, "after_fault")
    if len(anchors) != 1:
        m["reaction_ms"].fail(
            "reaction_ms needs exactly one of after_fault (the DTC's debounce), after_heal "
            "(its heal time), after_aging, before_aging (its aging cycles)"
        )
    anchor = anchors[0]
    fault_cls = _calibrated_combinations(m, entry, mode, anchor, fault_cls)
    ref = scope.fault(m[anchor])
    if anchor != "after_fault" and ref.end_ns is None:
        m[anchor].fail(f"fault {ref.label!r} has no end (duration_s): it never heals or ages")
    return CalibratedWindow(
        cast(WindowKind, _KIND[anchor]),
        fault_cls,
        ref.label,
        ref.start_ns,
        ref.end_ns,
        budget,
        scope.duration_ns,
        start_ns=scope.time(m["from_s"]) if "from_s" in m else None,
        end_ns=scope.time(m["to_s"]) if "to_s" in m else None,
        ignition_offs=scope.ignition_offs,
    )


def _calibrated_combinations(
    m: dict[str, Node], entry: Node, mode: str, anchor: str, fault_cls: str | None
) -> str:
    """Check what a calibrated window combines with; return its fault class."""
    for key in ("within_ms", "skip_ms", "during_fault", "after"):
        if key in m:
            m[key].fail(f"{key} does not combine with reaction_ms (the window follows the "
                        "TCU's calibration)")  # fmt: skip
    if anchor == "after_fault" and mode != "eventually":
        m["reaction_ms"].fail("after_fault with reaction_ms times a DTC being set: use it on "
                              "a check that the DTC is reported")  # fmt: skip
    if anchor == "below_debounce" and mode != "never":
        m[anchor].fail("below_debounce checks that a DTC is not set: use it with "
                       "'reported: false' (uds_dtc) or 'dtc: none'")  # fmt: skip
    for key in ("from_s", "to_s"):
        if key in m and key not in _ALLOWED_ENDS[anchor]:
            m[key].fail(f"{key} does not combine with {anchor} and reaction_ms")
    if anchor == "before_aging" and "from_s" not in m:
        entry.fail("before_aging needs 'from_s:' (where the window starts)")
    if "fault_class" in m:
        if fault_cls is not None:
            m["fault_class"].fail("the check names its fault class already")
        fault_cls = fault_class(m["fault_class"])
    if fault_cls is None:
        m["reaction_ms"].fail(
            "a window that follows the TCU's calibration needs a fault class (the check's, "
            "or 'fault_class: CLASS')"
        )
    return fault_cls


def fault_class(node: Node) -> str | None:
    """A fault class of the library's vocabulary, or None (a number, ``any``, ``none``)."""
    from hil.description.vocabulary import FAULT_CLASSES

    value = node.value
    if not isinstance(value, str) or value in ("any", "none") or value[:1].isdigit():
        return None
    if value not in FAULT_CLASSES:
        known = ", ".join(FAULT_CLASSES)
        node.fail(f"{value!r} is not a fault class of the library (known: {known})")
    return value
