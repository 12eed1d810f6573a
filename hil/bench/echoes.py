"""Echo matching: a channel that hands the bench its own frames back (udp_multicast loops
every frame to its sender) must not have them logged twice or supervised as the TCU's.

The sender appends what it sent to a bounded per-bus queue; the receiver takes a frame of one
of the bench's own ids off it when it is the next one expected.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping

import can

from hil.can.channels import BusSpec, echoes_own_frames

__all__ = ["pending_echoes", "take_echo"]

_MAX_PENDING_ECHOES = 4096
_ECHO_LOOKAHEAD = 16
"""How far past the oldest pending echo a frame is looked for (echoes lost in between)."""


def pending_echoes(specs: Mapping[str, BusSpec]) -> dict[str, deque[tuple[int, bytes]]]:
    """An empty queue of frames sent and not yet seen again, for each bus that echoes (in send
    order; bounded, so a channel that stops echoing costs no memory)."""
    return {
        name: deque(maxlen=_MAX_PENDING_ECHOES)
        for name, spec in specs.items()
        if echoes_own_frames(spec)
    }


def take_echo(pending: deque[tuple[int, bytes]], msg: can.Message) -> bool:
    """True when ``msg`` is the bench's own frame handed back (and no longer pending).

    A channel echoes in send order, so the oldest pending frame is the one expected; one a few
    places later means the ones before it were lost (a full socket buffer)."""
    if not pending:
        return False
    key = (msg.arbitration_id, bytes(msg.data))
    if pending[0] == key:
        pending.popleft()
        return True
    for i in range(1, min(len(pending), _ECHO_LOOKAHEAD)):
        if pending[i] == key:
            for _ in range(i + 1):
                pending.popleft()
            return True
    return False
