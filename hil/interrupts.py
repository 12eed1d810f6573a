"""Ctrl-C and SIGTERM that never cut finished work in half.

Python turns SIGINT into ``KeyboardInterrupt`` wherever the main thread happens to be: inside the
BLF writer between taking a container's frames and writing them (the frames are lost), between
writing a file header and seeking back (the header is wrong), in the middle of writing the run
folder's reports (the run is deleted as if it had failed to start).  Inside :func:`deferred`
those signals are only noted; work that polls :func:`take_pending` (the bench's step loop, once
a step) turns one into ``KeyboardInterrupt`` at a safe point, and whatever is still pending when
the outermost :func:`deferred` ends is delivered then, as the handler that was in place would
have (``KeyboardInterrupt`` for Ctrl-C), unless the caller :func:`discard_pending`.

Only the main thread can own signal handlers; elsewhere :func:`deferred` changes nothing.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

__all__ = ["at_once", "deferred", "discard_pending", "pending", "starting_up", "take_pending"]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_pending: list[int] = []
_previous: dict[int, Any] = {}
_depth = 0
_at_once = [False]


def _note(signum: int, frame: FrameType | None) -> None:
    if _at_once[0]:  # nothing worth keeping yet (a run still starting): stop right here
        raise KeyboardInterrupt
    _pending.append(signum)


def at_once(enabled: bool) -> None:
    """Inside :func:`deferred`, let signals raise ``KeyboardInterrupt`` at once (``True``) or
    hold them again (``False``): a run that is still starting up (waiting minutes for an
    external TCU to connect) has nothing to protect and must stop when asked.  A run uses
    :func:`starting_up`, which cannot leave it on."""
    _at_once[0] = enabled


@contextmanager
def starting_up() -> Iterator[None]:
    """Inside :func:`deferred`: for the block (a run opening its parts), a signal raises
    ``KeyboardInterrupt`` at once; after it, however it ends, signals are held again, so what
    follows (the run, and closing its parts) is never cut short."""
    at_once(True)
    try:
        yield
    finally:
        at_once(False)


@contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGINT/SIGTERM until the block ends (re-entrant; main thread only)."""
    global _depth
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _depth == 0:
        for sig in _SIGNALS:
            _previous[sig] = signal.signal(sig, _note)
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if _depth == 0:
            _at_once[0] = False
            for sig in _SIGNALS:
                signal.signal(sig, _previous.pop(sig))
    if _depth == 0 and _pending:  # reached only when the block ended without an exception
        _deliver(_pending.pop(0))
        _pending.clear()


def pending() -> bool:
    """A signal arrived inside :func:`deferred` and has not been taken yet."""
    return bool(_pending)


def take_pending() -> None:
    """Raise ``KeyboardInterrupt`` now if a signal is pending (a safe point to stop at)."""
    if _pending:
        _pending.clear()
        raise KeyboardInterrupt


def discard_pending() -> None:
    """Forget pending signals: the work they asked to stop has ended anyway."""
    _pending.clear()


def _deliver(signum: int) -> None:
    handler = signal.getsignal(signum)
    if callable(handler):
        call: Callable[[int, FrameType | None], object] = handler
        call(signum, None)
    elif handler == signal.SIG_DFL:
        os.kill(os.getpid(), signum)
