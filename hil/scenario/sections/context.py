"""What every section of a scenario is read against: the file, the run's length, the map."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from hil.signal_map import SignalMap

from ..signals import SignalNames
from ..source import Node, excerpt

__all__ = ["NS", "FaultRef", "Section", "relative", "to_ns"]

NS = 1_000_000_000


def to_ns(seconds: float) -> int:
    """A time written in seconds as the integer nanoseconds the virtual clock counts in."""
    return round(seconds * NS)


def relative(scenario: Path, node: Node) -> Path:
    """A file named by ``node``, relative to the scenario's folder; it must exist."""
    p = Path(node.string())
    resolved = p if p.is_absolute() else (scenario.parent / p)
    try:
        found = resolved.is_file()
    except (OSError, ValueError) as exc:  # a name too long for the OS, a NUL in the path
        node.fail(f"file {excerpt(str(resolved))!r}: {getattr(exc, 'strerror', None) or exc}")
    if not found:
        what = "is not a regular file" if resolved.exists() else "not found"
        node.fail(f"file {excerpt(str(resolved))!r} {what}")
    return resolved


@dataclass(frozen=True)
class Section:
    """The scenario's path, duration and signal map: known once the header and map are read,
    and all that the later sections check their entries against."""

    path: Path
    duration_ns: int
    map: SignalMap
    names: SignalNames

    def relative(self, node: Node) -> Path:
        return relative(self.path, node)

    def time(self, node: Node, *, end_ok: bool = True) -> int:
        """A time in seconds inside the run; as integer ns."""
        t = node.number(minimum=0.0)
        ns = to_ns(t)
        if ns > self.duration_ns or (not end_ok and ns == self.duration_ns):
            node.fail(f"{t:g} s is beyond the run's duration ({self.duration_ns / NS:g} s)")
        return ns


@dataclass(frozen=True)
class FaultRef:
    """A labelled fault's window, which checks name (``after_fault: LABEL`` ...)."""

    label: str
    start_ns: int
    end_ns: int | None
