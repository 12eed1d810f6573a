"""``road:`` (the initial grade and adhesion) and ``timeline:`` (the driver's and the
environment's inputs over time, and the UDS requests sent at given instants)."""

from __future__ import annotations

from hil.signal_map import SignalMap

from ..model import SELECTOR_CODES, InputChange
from ..source import Node, require
from ..uds_actions import UdsAction, parse_uds_action
from .context import NS, Section, to_ns

__all__ = ["CONTINUOUS", "TIMELINE_KEYS", "read_road", "read_timeline"]

# Timeline inputs: key -> (plant input field, minimum, maximum).  Selector and paddle are discrete.
CONTINUOUS: dict[str, tuple[str, float, float]] = {
    "pedal_pct": ("pedal_pct", 0.0, 100.0),
    "brake_pressure_bar": ("brake_pressure_bar", 0.0, 150.0),
    "grade_pct": ("grade_pct", -40.0, 40.0),
    "adhesion": ("adhesion", 0.05, 1.5),
}
TIMELINE_KEYS = (
    *CONTINUOUS,
    "at_s",
    "ramp_s",
    "selector",
    "paddle",
    "paddle_hold_s",
    "ignition",
    "note",
    "uds",
)
_DEFAULT_PADDLE_HOLD_S = 0.2


def read_road(node: Node | None) -> tuple[tuple[str, float], ...]:
    """The plant's initial inputs: the selector in P, and the road's grade and adhesion."""
    initial: dict[str, float] = {"selector": float(SELECTOR_CODES["P"])}
    if node is not None:
        for key, value in node.mapping(("grade_pct", "adhesion")).items():
            field, lo, hi = CONTINUOUS[key]
            initial[field] = value.number(minimum=lo, maximum=hi)
    return tuple(sorted(initial.items()))


def read_timeline(
    node: Node | None, section: Section
) -> tuple[tuple[InputChange, ...], tuple[UdsAction, ...]]:
    """The input changes (sorted by time, the written order kept at equal times) and the UDS
    requests, in the order written; entries must be in time order."""
    if node is None:
        return (), ()
    changes: list[InputChange] = []
    actions: list[UdsAction] = []
    last_at = -1
    for entry in node.sequence():
        raw = entry.mapping()
        m = raw if "uds" in raw else entry.mapping(TIMELINE_KEYS)
        at_ns = section.time(require(m, "at_s", entry), end_ok=False)
        if at_ns < last_at:
            m["at_s"].fail(
                f"the timeline must be in time order ({at_ns / NS:g} s comes after "
                f"{last_at / NS:g} s)"
            )
        last_at = at_ns
        if "uds" in m:
            actions.append(parse_uds_action(m, entry, at_ns))
            continue
        changes.extend(_entry(m, entry, at_ns, section))
    changes.sort(key=lambda c: c.at_ns)  # stable: the order written is kept at equal times
    return tuple(changes), tuple(actions)


def _entry(m: dict[str, Node], entry: Node, at_ns: int, section: Section) -> list[InputChange]:
    """The changes one input entry makes (a paddle is a press and its release)."""
    changes: list[InputChange] = []
    ramp_ns = 0
    if "ramp_s" in m:
        ramp_ns = to_ns(m["ramp_s"].number(positive=True))
        if not any(k in m for k in CONTINUOUS):
            m["ramp_s"].fail(
                f"ramp_s needs a continuous input in the same entry ({', '.join(CONTINUOUS)})"
            )
        if at_ns + ramp_ns > section.duration_ns:
            m["ramp_s"].fail("the ramp ends after the run")
    inputs = [k for k in m if k not in ("at_s", "ramp_s", "note", "paddle_hold_s")]
    if not inputs:
        entry.fail(
            "a timeline entry must set at least one input "
            f"({', '.join((*CONTINUOUS, 'selector', 'paddle', 'ignition'))}) or "
            "send a request ('uds:')"
        )
    for key in inputs:
        value = m[key]
        if key in CONTINUOUS:
            field, lo, hi = CONTINUOUS[key]
            changes.append(InputChange(field, at_ns, value.number(minimum=lo, maximum=hi), ramp_ns))
        elif key == "selector":
            changes.append(InputChange("selector", at_ns, _selector(value)))
        elif key == "ignition":
            changes.append(InputChange("ignition", at_ns, _ignition(value, section.map)))
        elif key == "paddle":
            side = value.choice(("up", "down"))
            hold = _DEFAULT_PADDLE_HOLD_S
            if "paddle_hold_s" in m:
                hold = m["paddle_hold_s"].number(minimum=0.02, maximum=5.0)
            field = f"paddle_{side}"
            changes.append(InputChange(field, at_ns, 1.0))
            changes.append(InputChange(field, min(at_ns + to_ns(hold), section.duration_ns), 0.0))
    if "paddle_hold_s" in m and "paddle" not in m:
        m["paddle_hold_s"].fail("paddle_hold_s needs 'paddle: up|down' in the same entry")
    return changes


def _ignition(node: Node, signal_map: SignalMap) -> float:
    """``ignition: on|off`` (or true/false): terminal 15, sent in the IGNITION message."""
    sent = {q for b in signal_map.buses.values() for m in b.send for _, q in m.signals}
    if "ignition" not in sent:
        node.fail(
            f"the signal map {signal_map.path.name} sends no terminal 15 (no signal carries "
            "the 'ignition' quantity), so the ignition cannot be switched"
        )
    if isinstance(node.value, bool):
        return 1.0 if node.value else 0.0
    return 1.0 if node.choice(("on", "off")) == "on" else 0.0


def _selector(node: Node) -> float:
    if isinstance(node.value, int) and not isinstance(node.value, bool):
        return float(node.integer(minimum=0, maximum=4))
    return float(SELECTOR_CODES[node.choice(tuple(SELECTOR_CODES))])
