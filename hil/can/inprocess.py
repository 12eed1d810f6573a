"""The bench's own virtual buses: python-can's virtual bus without its per-frame overhead.

python-can's :class:`~can.interfaces.virtual.VirtualBus` deep-copies every frame once per
receiver (``copy.deepcopy``'s generic machinery) and hands it over through a ``queue.Queue`` (a
lock and a condition for each put and get), and ``BusABC.recv`` wraps every take in timeout
arithmetic and a logging call: in a virtual-time run, where every frame the bench and the
reference TCU exchange goes through it, that was the largest cost left outside the physics
(``benchmarks/bench_virtual.py``'s profile).  :class:`InProcessBus` is the same bus to everyone
who uses it (a python-can ``BusABC``, a ``VirtualBus`` even, on python-can's own channel
registry, so a plain ``can.Bus(interface="virtual", channel=...)`` opened on the same channel
hears it and is heard), with three changes in how a frame travels:

* **a private copy per receiver, made field by field** (:func:`received_copy`, ≈ 0.3 µs
  against ≈ 0.9 µs for ``copy.deepcopy``): each receiver owns its frame, as python-can gives it,
  so no side sees another's change.  One immutable frame shared by all receivers would save
  that copy too, but python-can code sets fields of what it receives (``msg.channel = ...``
  before logging it) and must go on working; on the bench's buses there is one receiver per
  channel, so the shared frame would save nothing here.
* **a deque, not a queue.**  Receivers of this class read a ``collections.deque`` (appends and
  pops are atomic in CPython); the condition is touched only while a receiver is blocked in
  ``recv`` with a timeout.
* ``recv`` takes the next frame directly when ``BusABC.recv`` would only return it (no filter
  set, python-can's receive logging off), and otherwise goes through ``BusABC.recv`` (filters,
  timeouts, logging) as any backend does.

Frames keep the sender's timestamp (python-can's ``preserve_timestamps=True``): the bench and
the TCU stamp frames with bench time, so what a receiver sees is deterministic in virtual time.
A plain python-can virtual bus on the channel gets its copy exactly as python-can makes it.
:func:`hil.can.channels.open_bus` opens a ``virtual`` bus spec without options as this class,
and one with python-can options (``rx_queue_size=...``) as python-can's own.
"""

from __future__ import annotations

import copy
import logging
import threading
import time
from collections import deque
from typing import Any

import can
from can.interfaces.virtual import VirtualBus, channels, channels_lock
from can.typechecking import Channel

from hil.can.frame import Frame

__all__ = ["InProcessBus", "received_copy"]

_new = object.__new__
_RECV_LOG = logging.getLogger("can.bus")  # the logger BusABC.recv writes to


def received_copy(msg: can.Message, channel: Channel) -> Frame:
    """A receiver's own copy of ``msg`` as it arrives on ``channel`` (what python-can's virtual
    bus makes with ``copy.deepcopy``, field by field: the payload in a new bytearray)."""
    frame = _new(Frame)
    frame.timestamp = msg.timestamp
    frame.arbitration_id = msg.arbitration_id
    frame.is_extended_id = msg.is_extended_id
    frame.is_remote_frame = msg.is_remote_frame
    frame.is_error_frame = msg.is_error_frame
    frame.channel = channel
    frame.dlc = msg.dlc
    frame.data = bytearray(msg.data)
    frame.is_fd = msg.is_fd
    frame.is_rx = True
    frame.bitrate_switch = msg.bitrate_switch
    frame.error_state_indicator = msg.error_state_indicator
    return frame


class _Inbox:
    """The receive side of one :class:`InProcessBus`: what python-can's virtual bus keeps in a
    ``queue.Queue`` (``put`` is what a plain python-can virtual bus on the channel calls; the
    deque is named ``queue`` as the Queue's is, so :func:`~hil.can.channels.waiting_probe`
    reads its length the same way)."""

    __slots__ = ("cond", "queue", "waiting")

    def __init__(self) -> None:
        self.queue: deque[can.Message] = deque()
        self.cond = threading.Condition()
        self.waiting = 0
        """Receivers blocked in ``recv`` with a timeout (a sender wakes them)."""

    def put(self, msg: can.Message, block: bool = True, timeout: float | None = None) -> None:
        self.queue.append(msg)
        if self.waiting:
            with self.cond:
                self.cond.notify_all()

    def get(self, timeout: float | None) -> can.Message | None:
        """The next frame, waiting up to ``timeout`` s (None: for ever; 0: not at all)."""
        frames = self.queue
        if frames:
            return frames.popleft()
        if timeout is not None and timeout <= 0:
            return None
        deadline = None if timeout is None else time.monotonic() + timeout
        with self.cond:
            self.waiting += 1
            try:
                while not frames:
                    left = None if deadline is None else deadline - time.monotonic()
                    if left is not None and left <= 0:
                        return None
                    self.cond.wait(left)
            finally:
                self.waiting -= 1
        return frames.popleft()


class InProcessBus(VirtualBus):
    """A python-can virtual bus without the per-frame overhead (see the module docstring);
    ``channel`` as python-can's, the only other option ``receive_own_messages``."""

    def __init__(
        self,
        channel: Channel = "channel-0",
        receive_own_messages: bool = False,
        protocol: can.CanProtocol = can.CanProtocol.CAN_20,
        **kwargs: Any,
    ) -> None:
        can.BusABC.__init__(
            self, channel=channel, receive_own_messages=receive_own_messages, **kwargs
        )
        self.channel_id = channel
        self._can_protocol = protocol
        self.channel_info = f"In-process virtual bus channel {channel}"
        self.receive_own_messages = receive_own_messages
        self.preserve_timestamps = True
        self._open = True
        self._inbox = _Inbox()
        with channels_lock:
            self.channel = channels.setdefault(channel, [])
            self.queue = self._inbox  # type: ignore[assignment]  # VirtualBus.shutdown removes it
            self.channel.append(self._inbox)  # type: ignore[arg-type]  # a Queue's put

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self._check_if_open()
        own = self._inbox
        for inbox in self.channel:
            if inbox is own and not self.receive_own_messages:
                continue
            if type(inbox) is _Inbox:
                inbox.put(received_copy(msg, self.channel_id))
            else:  # a python-can VirtualBus on the channel: its own copy, as python-can does
                clone = copy.deepcopy(msg)
                clone.channel = self.channel_id
                clone.is_rx = True
                try:
                    inbox.put(clone, block=True, timeout=timeout)
                except Exception:  # queue.Full of a bounded python-can queue
                    raise can.CanOperationError("Could not send message to a recipient") from None

    def recv(self, timeout: float | None = None) -> can.Message | None:
        # the next frame directly when BusABC.recv would only return it (no filter, no log)
        frames = self._inbox.queue
        if frames and self._filters is None and not _RECV_LOG.isEnabledFor(self.RECV_LOGGING_LEVEL):
            return frames.popleft()
        return super().recv(timeout)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        self._check_if_open()
        return self._inbox.get(timeout), False

    def shutdown(self) -> None:
        super().shutdown()
        self._inbox.queue.clear()  # a closed bus hands out nothing (recv raises)
