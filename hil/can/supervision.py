"""Receive-side supervision: which frames to believe, and when a message is valid.

A real ECU acts only on messages it trusts.  :class:`MessageSupervisor` applies, per received
message, the checks a production CAN stack does (DLC, CRC, alive counter, timeout) and keeps a
validity flag the bench uses to apply the hardware's safe reaction; :class:`BusReceiver` puts the
supervisors of one bus together, rejects what is not a wanted data frame at all, decodes what it
accepts and counts every frame by outcome.  Pure logic: the caller passes frames and the time.

Rules (``RxReason`` values in brackets):

* a message is invalid until its first good frame;
* a frame whose payload length differs from the DBC's [``bad_dlc``], whose CRC is wrong
  [``bad_crc``], whose counter is the reserved value [``counter_invalid``], repeats the last
  counter [``counter_repeat``] or jumps by more than 2 [``counter_jump``] is rejected and makes
  the message invalid at once; counter delta 1 is normal and delta 2 is accepted (one lost frame,
  counted in ``lost_frames``).  After a jump the receiver resynchronises on the new counter;
* no good frame for more than ``timeout_factor`` x cycle time makes the message invalid
  [``timeout``]; the next frame may then carry any counter;
* after an invalid period a message is valid again only after ``recovery_frames`` (default 2)
  consecutive good frames;
* a message without E2E is checked for DLC and timeout only; a message without a cycle time
  never times out.

Each change of validity is a :class:`SupervisionEvent` with its time, handed to a sink as it
happens; nothing here keeps the history (a noisy sender makes thousands a second: the bench's
:class:`~hil.can.event_log.EventLog` counts them and streams the full list to the run folder).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from enum import Enum

import can
from cantools.database.can import Message as CantoolsMessage

from hil.can.codec import BusDatabase, MessageCodec, contained_key, frame_key
from hil.errors import DbcError

__all__ = ["BusReceiver", "MessageSupervisor", "RxReason", "SupervisionEvent"]

_NEVER = 1 << 62
_EXTENDED_KEY = frame_key(0, True)


class RxReason(str, Enum):
    """Why a frame was accepted or rejected (and, for events, why validity changed)."""

    OK = "ok"
    UNKNOWN_ID = "unknown_id"
    """Not one of the bus's receive messages."""
    BAD_DLC = "bad_dlc"
    BAD_CRC = "bad_crc"
    COUNTER_REPEAT = "counter_repeat"
    COUNTER_JUMP = "counter_jump"
    COUNTER_INVALID = "counter_invalid"
    """The counter holds a reserved value (15 for a 0..14 counter)."""
    REMOTE_FRAME = "remote_frame"
    ERROR_FRAME = "error_frame"
    WRONG_ID_TYPE = "wrong_id_type"
    """An 11-bit id where the DBC has a 29-bit one, or the other way round."""
    FD_MISMATCH = "fd_mismatch"
    """A CAN FD frame for a classic message, or the other way round."""
    UNDECODABLE = "undecodable"
    """Passed the checks but cannot be decoded (a multiplexer value the DBC does not define)."""
    MALFORMED = "malformed"
    """Not a CAN frame at all: a datagram the driver could not unpack (``recv`` raised), an id
    below 0 or beyond 29 bits, a DLC above 64 (what an unchecked python-can Message may hold)."""
    TIMEOUT = "timeout"
    """Event reason only: no good frame within timeout_factor x cycle time."""


@dataclass(frozen=True)
class SupervisionEvent:
    """A change of a message's validity, at bench time ``time_ns``."""

    time_ns: int
    bus: str
    message: str
    valid: bool
    reason: str


EventSink = Callable[[SupervisionEvent], None]


class MessageSupervisor:
    """Validity of one received message (rules in the module docstring).

    ``valid`` is False until the first good frame.  Each validity change goes to ``sink`` when
    given (and is returned by :meth:`poll` for a timeout); none is kept here.
    """

    def __init__(
        self,
        codec: MessageCodec,
        bus_name: str = "",
        *,
        recovery_frames: int = 2,
        sink: EventSink | None = None,
    ) -> None:
        if recovery_frames < 1:
            raise ValueError("recovery_frames must be at least 1")
        self.codec = codec
        self.bus_name = bus_name
        self.recovery_frames = recovery_frames
        self.valid = False
        cycle = codec.cycle_time_ms
        self.timeout_ns: int | None = (
            codec.timeout_factor * int(cycle) * 1_000_000 if cycle else None
        )
        self.last_good_ns: int | None = None
        self.accepted = 0
        self.lost_frames = 0
        self.rejected: dict[str, int] = {}
        self._sink = sink
        self._e2e = codec.e2e
        self._modulo = codec.e2e.counter_modulo if codec.e2e is not None else 0
        self._length = codec.length
        self._frame_length = codec.frame_length
        """An FD message whose length no DLC gives arrives padded to the next FD length."""
        self._last_counter: int | None = None
        self._good_run = 0
        self._ever_valid = False
        self._timed_out = False

    def __repr__(self) -> str:
        return f"MessageSupervisor({self.codec.name!r}, valid={self.valid})"

    # ------------------------------------------------------------------ frames
    def on_frame(self, now_ns: int, data: bytes | bytearray) -> RxReason:
        """Check one data frame of this message received at ``now_ns``; the verdict."""
        last_good = self.last_good_ns
        if (
            last_good is not None
            and self.timeout_ns is not None
            and now_ns - last_good > self.timeout_ns  # the cheap test first: most frames are
            and not self._timed_out  # on time, and then no call is made
        ):
            self._check_timeout(now_ns)
        if len(data) != self._length and len(data) != self._frame_length:
            return self.reject(now_ns, RxReason.BAD_DLC)
        e2e = self._e2e
        if e2e is not None:
            crc_ok, counter = self.codec.check_e2e(data)
            if not crc_ok or counter is None:
                return self.reject(now_ns, RxReason.BAD_CRC)
            modulo = self._modulo
            if counter >= modulo:
                return self.reject(now_ns, RxReason.COUNTER_INVALID)
            last = self._last_counter
            if last is not None:
                delta = (counter - last) % modulo
                if delta == 0:
                    return self.reject(now_ns, RxReason.COUNTER_REPEAT)
                if delta > 2:
                    self._last_counter = counter  # resynchronise on the sender's counter
                    return self.reject(now_ns, RxReason.COUNTER_JUMP)
                if delta == 2:
                    self.lost_frames += 1
            self._last_counter = counter
        self.accepted += 1
        self.last_good_ns = now_ns
        self._timed_out = False
        if not self.valid:
            self._good_run += 1
            if self._good_run >= (self.recovery_frames if self._ever_valid else 1):
                self.valid = True
                self._ever_valid = True
                self._emit(now_ns, True, RxReason.OK)
        return RxReason.OK

    @property
    def timed_out(self) -> bool:
        """True from a timeout until the next good frame."""
        return self._timed_out

    def reject(self, now_ns: int, reason: RxReason) -> RxReason:
        """Count a bad frame of this message and make the message invalid; returns ``reason``."""
        self.rejected[reason.value] = self.rejected.get(reason.value, 0) + 1
        self._good_run = 0
        if self.valid:
            self.valid = False
            self._emit(now_ns, False, reason)
        return reason

    def count_only(self, reason: RxReason) -> RxReason:
        """Count a frame with this message's id that is not one of its data frames (a remote
        frame, the wrong id type) without touching validity."""
        self.rejected[reason.value] = self.rejected.get(reason.value, 0) + 1
        return reason

    # ------------------------------------------------------------------ time
    def poll(self, now_ns: int) -> SupervisionEvent | None:
        """Apply the timeout at ``now_ns``; the event if validity changed."""
        if self.timeout_ns is None or self.last_good_ns is None or self._timed_out:
            return None
        return self._check_timeout(now_ns)

    def _check_timeout(self, now_ns: int) -> SupervisionEvent | None:
        assert self.timeout_ns is not None and self.last_good_ns is not None
        if now_ns - self.last_good_ns <= self.timeout_ns:
            return None
        self._timed_out = True
        self._last_counter = None
        self._good_run = 0
        if not self.valid:
            return None
        self.valid = False
        return self._emit(now_ns, False, RxReason.TIMEOUT)

    def _emit(self, now_ns: int, valid: bool, reason: RxReason) -> SupervisionEvent:
        event = SupervisionEvent(now_ns, self.bus_name, self.codec.name, valid, reason.value)
        if self._sink is not None:
            self._sink(event)
        return event

    def counts(self) -> dict[str, object]:
        return {
            "accepted": self.accepted,
            "rejected": dict(sorted(self.rejected.items())),
            "lost_frames": self.lost_frames,
        }


class BusReceiver:
    """Everything one bus receives: filter, supervise, decode, count.

    Every frame given to :meth:`accept` is counted once, as accepted or as rejected with a
    :class:`RxReason`, in total and per message (``counts``).  Accepted means the frame passed
    its checks; whether its message is *valid* (see the recovery rule) is :meth:`is_valid`.
    Validity events are handed out once by :meth:`poll` / :meth:`pending_events` and then
    forgotten (only ``event_count`` remains): memory holds only the events since the last
    poll (the bench polls every step).
    """

    def __init__(
        self,
        bus_name: str,
        db: BusDatabase,
        rx_ids: Iterable[int],
        *,
        recovery_frames: int = 2,
    ) -> None:
        self.bus_name = bus_name
        self.db = db
        self.event_count = 0
        """Validity events ever emitted by this bus's supervisors."""
        self._pending: list[SupervisionEvent] = []
        self._supervisors: dict[int, MessageSupervisor] = {}
        self._containers: dict[int, CantoolsMessage] = {}
        """Frame key -> the container PDU whose contained PDUs this bus supervises."""
        for frame_id in rx_ids:
            # a key of db.codecs; a bare 29-bit frame id finds its extended message too
            codec = db.codecs.get(frame_id) or db.codecs.get(frame_key(frame_id, True))
            if codec is None:
                raise DbcError(f"{db.path}: no message with frame id 0x{frame_id:X} to receive")
            self._supervisors[codec.key] = MessageSupervisor(
                codec, bus_name, recovery_frames=recovery_frames, sink=self._emit
            )
            if codec.container is not None:
                carrier = codec.container
                key = frame_key(carrier.frame_id, bool(carrier.is_extended_frame))
                self._containers[key] = carrier
        self.has_containers = bool(self._containers)
        """Whether :meth:`split` can give anything (a caller skips the call when not)."""
        self.received = 0
        self.accepted = 0
        self.rejected: dict[str, int] = {}
        self._next_timeout_ns = _NEVER
        """No supervisor can time out before this (an exact lower bound while frames come in
        through :meth:`accept`): :meth:`poll` skips the scan before it."""

    def __repr__(self) -> str:
        return f"BusReceiver({self.bus_name!r}, {len(self._supervisors)} messages)"

    def split(self, msg: can.Message) -> list[can.Message] | None:
        """The contained PDUs of a container frame this bus supervises PDUs of, each as a frame
        of its own (its :func:`~hil.can.codec.contained_key` as the id, its bytes as the data)
        for :meth:`check`; None for any other frame.  The container frame counts as received;
        a header ID no PDU of the container has (or a truncated PDU) is a rejected
        ``unknown_id`` (``malformed``), padding (header ID 0) is skipped."""
        if not self._containers or msg.is_error_frame or msg.is_remote_frame:
            return None
        key = msg.arbitration_id | _EXTENDED_KEY if msg.is_extended_id else msg.arbitration_id
        carrier = self._containers.get(key)
        if carrier is None:
            return None
        try:
            parts = carrier.unpack_container(bytes(msg.data), allow_truncated=False)
        except Exception:  # cantools: a PDU running past the frame
            self.count_malformed()
            return []
        out = []
        for contained, data in parts:
            if isinstance(contained, int):  # a header ID the container does not list
                if contained != 0:  # 0: the padding after the last PDU
                    self.received += 1
                    self._reject(RxReason.UNKNOWN_ID)
                continue
            out.append(
                can.Message(
                    timestamp=msg.timestamp,
                    arbitration_id=contained_key(int(contained.header_id or 0)),
                    data=data,
                    is_extended_id=False,
                    is_fd=msg.is_fd,
                    bitrate_switch=msg.bitrate_switch,
                    check=False,
                )
            )
        return out

    def _emit(self, event: SupervisionEvent) -> None:
        self.event_count += 1
        self._pending.append(event)

    def _reject(self, reason: RxReason) -> None:
        self.rejected[reason.value] = self.rejected.get(reason.value, 0) + 1

    def count_malformed(self) -> None:
        """Count one receive that gave no usable frame (``recv`` raised, or the frame cannot be
        a CAN frame): received, and rejected as ``malformed``; no message's validity changes."""
        self.received += 1
        self._reject(RxReason.MALFORMED)

    def accept(self, msg: can.Message, now_ns: int) -> tuple[MessageCodec, dict[str, float]] | None:
        """Check ``msg`` received at ``now_ns``: its codec and decoded values, None if rejected."""
        codec = self.check(msg, now_ns)
        return None if codec is None else (codec, codec.decode(msg.data))

    def check(self, msg: can.Message, now_ns: int) -> MessageCodec | None:
        """Check ``msg`` received at ``now_ns`` as :meth:`accept` does: its codec if accepted
        (its payload then has the message's length and decodes), None if rejected.  For a
        caller that decodes only the signals it uses (:meth:`MessageCodec.unpacker`)."""
        self.received += 1
        if msg.is_error_frame:
            self._reject(RxReason.ERROR_FRAME)
            return None
        arbitration_id = msg.arbitration_id
        sup = self._supervisors.get(
            arbitration_id | _EXTENDED_KEY if msg.is_extended_id else arbitration_id
        )
        if sup is None:
            # the same number of the other id kind: a wrong id type, not an unknown frame
            sup = self._supervisors.get(
                arbitration_id if msg.is_extended_id else arbitration_id | _EXTENDED_KEY
            )
            if sup is None:
                self._reject(RxReason.UNKNOWN_ID)
                return None
        codec = sup.codec
        if msg.is_extended_id != codec.is_extended and codec.container is None:
            self._reject(sup.count_only(RxReason.WRONG_ID_TYPE))
            return None
        if msg.is_remote_frame:
            self._reject(sup.count_only(RxReason.REMOTE_FRAME))
            return None
        if msg.is_fd != codec.is_fd:
            self._reject(sup.reject(now_ns, RxReason.FD_MISMATCH))
            return None
        data = msg.data
        if codec.uses_cantools and len(data) == codec.length:
            # Only the cantools path (multiplexed messages) can fail on a full-length payload.
            try:
                codec.decode(data)
            except ValueError:
                self._reject(sup.reject(now_ns, RxReason.UNDECODABLE))
                return None
        reason = sup.on_frame(now_ns, data)
        if reason is not RxReason.OK:
            self._reject(reason)
            return None
        self.accepted += 1
        timeout = sup.timeout_ns
        if timeout is not None and now_ns + timeout < self._next_timeout_ns:
            self._next_timeout_ns = now_ns + timeout  # times out after, not at, this instant
        return codec

    def poll(self, now_ns: int) -> list[SupervisionEvent]:
        """Apply timeouts at ``now_ns``; every event not yet handed out, oldest first.

        Called every step by the bench, so it scans its supervisors only once the earliest
        possible timeout has passed (frames fed to a :meth:`supervisor` directly, not through
        :meth:`accept`, are not seen by that shortcut)."""
        if now_ns > self._next_timeout_ns:
            earliest = _NEVER
            for sup in self._supervisors.values():
                last, timeout = sup.last_good_ns, sup.timeout_ns
                if last is None or timeout is None or sup.timed_out:
                    continue
                if now_ns - last > timeout:
                    sup.poll(now_ns)
                elif last + timeout < earliest:
                    earliest = last + timeout
            self._next_timeout_ns = earliest
        if not self._pending:
            return []
        out, self._pending = self._pending, []
        return out

    def pending_events(self) -> list[SupervisionEvent]:
        """Events since the last :meth:`poll` / :meth:`pending_events` (each given out once)."""
        if not self._pending:
            return []
        out, self._pending = self._pending, []
        return out

    def is_valid(self, frame_id: int) -> bool:
        """Whether the message with key (or bare frame id) ``frame_id`` is valid."""
        sup = self._supervisors.get(frame_id)
        if sup is None:
            sup = self._supervisors.get(frame_id | _EXTENDED_KEY)
        return sup is not None and sup.valid

    def supervisor(self, frame_id: int) -> MessageSupervisor:
        sup = self._supervisors.get(frame_id)
        return sup if sup is not None else self._supervisors[frame_id | _EXTENDED_KEY]

    @property
    def counts(self) -> dict[str, object]:
        """``{"received", "accepted", "rejected": {reason: n}, "lost_frames",
        "messages": {name: {"accepted", "rejected", "lost_frames"}}}``;
        received == accepted + sum(rejected)."""
        return {
            "received": self.received,
            "accepted": self.accepted,
            "rejected": dict(sorted(self.rejected.items())),
            "lost_frames": sum(s.lost_frames for s in self._supervisors.values()),
            "messages": {s.codec.name: s.counts() for s in self._supervisors.values()},
        }
