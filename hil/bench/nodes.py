"""What runs on the bench's clock after each step: nodes (the in-process TCU) and observers.

The bench polls them itself, inline in its step (the hot path); this module only holds their
shapes and the small records that say when each is next due.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from hil.bench.core import Bench

__all__ = ["EveryStep", "Node", "Observer", "ScheduledNode", "StepObserver"]


class Node(Protocol):
    """Anything that runs on the bench's clock in the same process (the reference TCU).

    A node may also have an attribute ``next_poll_ns``: the bench time before which a poll
    would do nothing (the reference TCU's next cycle or send); the bench then skips the polls
    before it.  A node without one is polled after every step.
    """

    def poll(self, now_ns: int) -> None: ...


class ScheduledNode(Protocol):
    """A node that says when it next wants the clock (the reference TCU: its 10 ms task), so
    the bench skips the steps in between instead of polling it after every one."""

    next_poll_ns: int

    def poll(self, now_ns: int) -> None: ...


class EveryStep:
    """A node without a schedule of its own: polled after every step."""

    __slots__ = ("next_poll_ns", "node")

    def __init__(self, node: Node) -> None:
        self.node = node
        self.next_poll_ns = 0

    def poll(self, now_ns: int) -> None:
        self.node.poll(now_ns)


StepObserver = Callable[["Bench", int], None]


class Observer:
    """A step observer and when it is next due (mutable: updated in place every call)."""

    __slots__ = ("every_ns", "fn", "next_ns")

    def __init__(self, every_ns: int, fn: StepObserver) -> None:
        self.every_ns = every_ns
        self.next_ns = 0
        self.fn = fn
