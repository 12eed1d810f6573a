"""Lock-step protocol v1 (docs/lockstep-protocol.md): the wire codec and a TCU-side client.

One module, standard library only, importable without the rest of dct-hil: a firmware team can
copy this file next to its Python firmware.  The bench's server (:mod:`hil.sil.server`) uses the
same codec, so both ends read and write the bytes through the same code.

A firmware loop::

    client = LockstepClient("unix:/tmp/tcu.sock", name="my_tcu", tick_ns=10_000_000,
                            buses=("vehicle", "plant"))
    client.connect()                      # retries until the bench listens
    while client.next_step():             # sends "step done" for the previous step, waits
        while (frame := client.recv("vehicle")) is not None:
            ...                           # frames that reached the bus since the last step
        client.send("plant", 0x280, payload)   # stamped client.now_ns
    client.close()

The bench owns time: :attr:`LockstepClient.now_ns` is the granted step's virtual time and only
:meth:`LockstepClient.next_step` moves it.
"""

from __future__ import annotations

import contextlib
import errno
import socket
import struct
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

__all__ = [
    "DEFAULT_TCP_HOST",
    "MAGIC",
    "MAX_MESSAGE",
    "PROTOCOL_VERSION",
    "Bye",
    "CanFrame",
    "Done",
    "ErrorCode",
    "ErrorMessage",
    "Hello",
    "LockstepClient",
    "PeerClosed",
    "PeerError",
    "ProtocolError",
    "Shutdown",
    "Step",
    "Welcome",
    "connect_socket",
    "decode_message",
    "encode_frames",
    "encode_message",
    "parse_address",
    "peer_text",
    "read_message",
]

PROTOCOL_VERSION = 1
MAGIC = b"DCTL"
MAX_MESSAGE = 1 << 20
"""Largest length field accepted (bytes after the length: type + body)."""
MAX_BUSES = 16
DEFAULT_TCP_HOST = "127.0.0.1"

T_HELLO, T_WELCOME, T_STEP, T_DONE, T_SHUTDOWN, T_BYE, T_ERROR = 1, 2, 3, 4, 5, 6, 0x7F

F_EXTENDED, F_FD, F_BRS, F_ESI, F_REMOTE, F_ERROR = 1, 2, 4, 8, 16, 32
_FLAGS_KNOWN = 0x3F
_FD_LENGTHS = frozenset((*range(9), 12, 16, 20, 24, 32, 48, 64))

_LEN = struct.Struct("<I")
_RECORD = struct.Struct("<BBBBIQ")
_STEP = struct.Struct("<QQQI")
_DONE = struct.Struct("<QI")
_U16 = struct.Struct("<H")
_U16X2 = struct.Struct("<HH")
_Q = struct.Struct("<Q")
_RECV_SIZE = 1 << 16


class ErrorCode:
    """ERROR codes (spec section 3)."""

    GARBAGE = 1
    VERSION = 2
    HANDSHAKE = 3
    ORDER = 4
    FRAME = 5
    LENGTH = 6
    WATCHDOG = 7
    INTERNAL = 8


class ProtocolError(Exception):
    """The peer broke the protocol; ``code`` is the ERROR code to answer with."""

    def __init__(self, message: str, code: int = ErrorCode.GARBAGE) -> None:
        super().__init__(message)
        self.code = code


class PeerError(ProtocolError):
    """The peer sent an ERROR message (and closed)."""


class PeerClosed(ProtocolError):
    """The peer closed the connection (or the socket failed)."""


# --------------------------------------------------------------------------- messages
@dataclass(frozen=True)
class CanFrame:
    """One CAN frame on the wire: bus index, id, payload, virtual timestamp and flags."""

    bus: int
    can_id: int
    data: bytes
    timestamp_ns: int
    extended: bool = False
    fd: bool = False
    brs: bool = False
    esi: bool = False
    remote: bool = False
    error: bool = False
    dlc: int | None = None
    """For a remote frame: the requested DLC (it carries no data); otherwise ``len(data)``."""

    @property
    def flags(self) -> int:
        return (
            (F_EXTENDED if self.extended else 0)
            | (F_FD if self.fd else 0)
            | (F_BRS if self.brs else 0)
            | (F_ESI if self.esi else 0)
            | (F_REMOTE if self.remote else 0)
            | (F_ERROR if self.error else 0)
        )


@dataclass(frozen=True)
class Hello:
    tick_ns: int
    name: str
    buses: tuple[str, ...]
    version: int = PROTOCOL_VERSION
    magic: bytes = MAGIC


@dataclass(frozen=True)
class Welcome:
    tick_ns: int
    step_ns: int
    first_ns: int
    buses: tuple[str, ...]
    info: str = ""
    version: int = PROTOCOL_VERSION


@dataclass(frozen=True)
class Step:
    index: int
    now_ns: int
    until_ns: int
    frames: tuple[CanFrame, ...] = ()


@dataclass(frozen=True)
class Done:
    index: int
    frames: tuple[CanFrame, ...] = ()


@dataclass(frozen=True)
class Shutdown:
    now_ns: int
    reason: str = ""


@dataclass(frozen=True)
class Bye:
    reason: str = ""


@dataclass(frozen=True)
class ErrorMessage:
    code: int
    text: str


Message = Hello | Welcome | Step | Done | Shutdown | Bye | ErrorMessage


# --------------------------------------------------------------------------- encoding
def _short_text(text: str, limit: int = 255) -> bytes:
    raw = text.encode("utf-8")[:limit]
    return bytes((len(raw),)) + raw


def _long_text(text: str) -> bytes:
    raw = text.encode("utf-8")[:65535]
    return _U16.pack(len(raw)) + raw


def _names(names: Sequence[str]) -> bytes:
    return bytes((len(names),)) + b"".join(_short_text(n) for n in names)


def encode_frames(frames: Iterable[CanFrame]) -> bytes:
    """The frame records of ``frames``, back to back."""
    parts: list[bytes] = []
    pack = _RECORD.pack
    for f in frames:
        length = f.dlc if f.remote and f.dlc is not None else len(f.data)
        parts.append(pack(f.bus, f.flags, length, 0, f.can_id, f.timestamp_ns))
        if not f.remote:
            parts.append(bytes(f.data))
    return b"".join(parts)


def encode_message(message: Message) -> bytes:
    """The bytes of one message, length field included."""
    if isinstance(message, Hello):
        body = (
            bytes((T_HELLO,))
            + message.magic
            + _U16.pack(message.version)
            + _Q.pack(message.tick_ns)
            + _short_text(message.name)
            + _names(message.buses)
        )
    elif isinstance(message, Welcome):
        body = (
            bytes((T_WELCOME,))
            + _U16.pack(message.version)
            + struct.pack("<QQQ", message.tick_ns, message.step_ns, message.first_ns)
            + _names(message.buses)
            + _short_text(message.info)
        )
    elif isinstance(message, Step):
        body = (
            bytes((T_STEP,))
            + _STEP.pack(message.index, message.now_ns, message.until_ns, len(message.frames))
            + encode_frames(message.frames)
        )
    elif isinstance(message, Done):
        body = (
            bytes((T_DONE,))
            + _DONE.pack(message.index, len(message.frames))
            + encode_frames(message.frames)
        )
    elif isinstance(message, Shutdown):
        body = bytes((T_SHUTDOWN,)) + _Q.pack(message.now_ns) + _long_text(message.reason)
    elif isinstance(message, Bye):
        body = bytes((T_BYE,)) + _long_text(message.reason)
    elif isinstance(message, ErrorMessage):
        raw = message.text.encode("utf-8")[:65535]
        body = bytes((T_ERROR,)) + _U16X2.pack(message.code, len(raw)) + raw
    else:  # pragma: no cover - the union is closed
        raise TypeError(f"not a protocol message: {message!r}")
    return _LEN.pack(len(body)) + body


def encode_step(index: int, now_ns: int, until_ns: int, count: int, records: bytes) -> bytes:
    """A STEP from pre-encoded frame records (the bench's hot path)."""
    body_len = 1 + _STEP.size + len(records)
    return b"".join(
        (_LEN.pack(body_len), b"\x03", _STEP.pack(index, now_ns, until_ns, count), records)
    )


def encode_done(index: int, count: int, records: bytes) -> bytes:
    """A DONE from pre-encoded frame records (a client's hot path)."""
    body_len = 1 + _DONE.size + len(records)
    return b"".join((_LEN.pack(body_len), b"\x04", _DONE.pack(index, count), records))


def pack_record(
    bus: int, flags: int, can_id: int, timestamp_ns: int, data: bytes | bytearray
) -> bytes:
    """One frame record (a data frame)."""
    return _RECORD.pack(bus, flags, len(data), 0, can_id, timestamp_ns) + bytes(data)


# --------------------------------------------------------------------------- decoding
def peer_text(raw: bytes) -> str:
    """The text a peer sent (a name, a reason, an error line), as it may be shown on one line.

    Every text reaches a console or a log line (``external TCU left at t = ...: REASON``), so
    a newline would break the one-line promise and an escape sequence would drive the terminal:
    bytes that are not UTF-8 become U+FFFD, and every character that is not printable
    (newline, tab, ESC and the other controls) is shown as its escape (``\\n``, ``\\x1b``)."""
    text = raw.decode("utf-8", errors="replace")
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class _Reader:
    """Reads fields from a body; any overrun is a :class:`ProtocolError` naming the message."""

    __slots__ = ("body", "pos", "what")

    def __init__(self, body: bytes, what: str) -> None:
        self.body = body
        self.pos = 0
        self.what = what

    def take(self, n: int) -> bytes:
        end = self.pos + n
        if end > len(self.body):
            raise ProtocolError(f"{self.what}: body ends after {len(self.body)} bytes")
        chunk = self.body[self.pos : end]
        self.pos = end
        return chunk

    def unpack(self, st: struct.Struct) -> tuple[int, ...]:
        return st.unpack(self.take(st.size))

    def u8(self) -> int:
        return self.take(1)[0]

    def u16(self) -> int:
        return int(self.unpack(_U16)[0])

    def u64(self) -> int:
        return int(self.unpack(_Q)[0])

    def short_text(self) -> str:
        return peer_text(self.take(self.u8()))

    def long_text(self) -> str:
        return peer_text(self.take(self.u16()))

    def names(self) -> tuple[str, ...]:
        return tuple(self.short_text() for _ in range(self.u8()))

    def end(self) -> None:
        if self.pos != len(self.body):
            raise ProtocolError(
                f"{self.what}: {len(self.body) - self.pos} bytes beyond the message's layout"
            )


_new_object = object.__new__


def _wire_frame(
    bus: int,
    can_id: int,
    data: bytes,
    timestamp_ns: int,
    flags: int,
    dlc: int | None,
) -> CanFrame:
    """A :class:`CanFrame` as the decoder makes one per frame on the wire: the instance's fields
    written straight into its ``__dict__``.  The frozen dataclass's ``__init__`` assigns each
    of its eleven fields through ``object.__setattr__``, three times the cost, and decoding a
    step's frames was most of a lock-step client's own time (issue 27); the object is the same
    (equal, same hash and repr) as ``CanFrame(...)`` with these values."""
    frame = _new_object(CanFrame)
    fields = frame.__dict__
    fields["bus"] = bus
    fields["can_id"] = can_id
    fields["data"] = data
    fields["timestamp_ns"] = timestamp_ns
    if flags:
        fields["extended"] = bool(flags & F_EXTENDED)
        fields["fd"] = bool(flags & F_FD)
        fields["brs"] = bool(flags & F_BRS)
        fields["esi"] = bool(flags & F_ESI)
        fields["remote"] = bool(flags & F_REMOTE)
        fields["error"] = bool(flags & F_ERROR)
    else:
        fields["extended"] = fields["fd"] = fields["brs"] = False
        fields["esi"] = fields["remote"] = fields["error"] = False
    fields["dlc"] = dlc
    return frame


def decode_frames(reader: _Reader, count: int) -> tuple[CanFrame, ...]:
    """``count`` frame records from ``reader``'s position on, each checked (spec section 4)."""
    body, pos, what = reader.body, reader.pos, reader.what
    end = len(body)
    size = _RECORD.size
    unpack_from = _RECORD.unpack_from
    frames: list[CanFrame] = []
    append = frames.append
    for i in range(count):
        if pos + size > end:
            raise ProtocolError(f"{what}: body ends after {end} bytes")
        bus, flags, length, reserved, can_id, ts = unpack_from(body, pos)
        pos += size
        if flags & ~_FLAGS_KNOWN or reserved:
            raise ProtocolError(
                f"{what}: frame {i}: flags 0x{flags:02X} / reserved {reserved} not allowed",
                ErrorCode.FRAME,
            )
        if can_id > (0x1FFFFFFF if flags & F_EXTENDED else 0x7FF):
            raise ProtocolError(f"{what}: frame {i}: id 0x{can_id:X} out of range", ErrorCode.FRAME)
        if length > 8 and not (flags & F_FD and length in _FD_LENGTHS):
            raise ProtocolError(
                f"{what}: frame {i}: data length {length} not allowed", ErrorCode.FRAME
            )
        if flags & F_REMOTE:
            append(_wire_frame(bus, can_id, b"", ts, flags, length))
            continue
        if pos + length > end:
            raise ProtocolError(f"{what}: body ends after {end} bytes")
        append(_wire_frame(bus, can_id, body[pos : pos + length], ts, flags, None))
        pos += length
    reader.pos = pos
    return tuple(frames)


_NAMES = {
    T_HELLO: "HELLO",
    T_WELCOME: "WELCOME",
    T_STEP: "STEP",
    T_DONE: "DONE",
    T_SHUTDOWN: "SHUTDOWN",
    T_BYE: "BYE",
    T_ERROR: "ERROR",
}


def decode_message(kind: int, body: bytes) -> Message:
    """One message from its type byte and body (the bytes after the type)."""
    name = _NAMES.get(kind)
    if name is None:
        raise ProtocolError(f"unknown message type 0x{kind:02X}")
    r = _Reader(body, name)
    message: Message
    if kind == T_HELLO:
        magic = r.take(4)
        if magic != MAGIC:
            raise ProtocolError(f"HELLO: bad magic {magic!r} (expected {MAGIC!r})")
        version = r.u16()
        if version != PROTOCOL_VERSION:  # the rest may be laid out differently: stop here
            return Hello(tick_ns=0, name="", buses=(), version=version)
        message = Hello(tick_ns=r.u64(), name=r.short_text(), buses=r.names(), version=version)
    elif kind == T_WELCOME:
        version = r.u16()
        tick, step, first = r.unpack(struct.Struct("<QQQ"))
        message = Welcome(tick, step, first, r.names(), r.short_text(), version)
    elif kind == T_STEP:
        index, now, until, count = r.unpack(_STEP)
        message = Step(index, now, until, decode_frames(r, count))
    elif kind == T_DONE:
        index, count = r.unpack(_DONE)
        message = Done(index, decode_frames(r, count))
    elif kind == T_SHUTDOWN:
        message = Shutdown(r.u64(), r.long_text())
    elif kind == T_BYE:
        message = Bye(r.long_text())
    else:
        code, length = r.unpack(_U16X2)
        message = ErrorMessage(code, peer_text(r.take(length)))
    r.end()
    return message


def _recv_exactly(
    sock: socket.socket,
    n: int,
    what: str,
    deadline: float | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> bytes:
    chunks: list[bytes] = []
    got = 0
    while got < n:
        if deadline is not None:
            # the deadline holds for the whole message, not for each recv: a peer trickling
            # one byte at a time must not hold the reader off (each recv gets what is left)
            left = deadline - clock()
            if left <= 0:
                raise TimeoutError(f"{what} not complete by the deadline ({got} of {n} bytes)")
            sock.settimeout(left)
        try:
            chunk = sock.recv(n - got)
        except (ConnectionResetError, BrokenPipeError) as exc:
            raise PeerClosed(f"connection lost while reading {what} ({exc.strerror})") from None
        if not chunk:
            raise PeerClosed(
                "the peer closed the connection" + (f" in the middle of {what}" if got else "")
            )
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks) if len(chunks) != 1 else chunks[0]


def read_message(
    sock: socket.socket,
    deadline: float | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> tuple[int, bytes]:
    """(type, body) of the next message; the length is checked before anything else is read,
    so a garbage peer can neither exhaust memory nor make the reader wait for bytes it never
    announced.  With a ``deadline`` (a reading of ``clock``) the whole message must be in by
    then, or :class:`TimeoutError`: the reader's watchdog is per message, not per ``recv``."""
    head = _recv_exactly(sock, 4, "a message length", deadline, clock)
    (length,) = _LEN.unpack(head)
    if not 1 <= length <= MAX_MESSAGE:
        raise ProtocolError(
            f"message length {length} out of range (1..{MAX_MESSAGE}): not this protocol?",
            ErrorCode.LENGTH,
        )
    data = _recv_exactly(sock, length, "a message", deadline, clock)
    return data[0], data[1:]


# --------------------------------------------------------------------------- addresses
def parse_address(address: str) -> tuple[int, object]:
    """``unix:PATH`` / ``tcp:HOST:PORT`` / ``tcp:PORT`` -> (socket family, sockaddr)."""
    scheme, sep, rest = address.partition(":")
    if not sep or not rest:
        raise ValueError(f"address {address!r}: expected unix:PATH or tcp:HOST:PORT")
    if scheme == "unix":
        if len(rest.encode()) > 107:
            raise ValueError(f"address {address!r}: a unix socket path has at most 107 bytes")
        return socket.AF_UNIX, rest
    if scheme == "tcp":
        host, sep, port_text = rest.rpartition(":")
        if not sep:
            host, port_text = DEFAULT_TCP_HOST, rest
        host = host.strip("[]") or DEFAULT_TCP_HOST
        try:
            port = int(port_text)
        except ValueError:
            port = -1
        if not 0 <= port <= 65535:
            raise ValueError(f"address {address!r}: port {port_text!r} is not 0..65535")
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        return family, (host, port)
    raise ValueError(f"address {address!r}: unknown scheme {scheme!r} (unix or tcp)")


def connect_socket(address: str, timeout_s: float, *, retry_s: float = 0.005) -> socket.socket:
    """Connect to ``address``, retrying while nobody listens yet, for at most ``timeout_s``.

    Every 5 ms: a TCU started beside the bench (``hil tcu --sil`` with ``hil run``) waits for
    the bench to listen, and what it waits past that moment is on the run's critical path (25 ms
    on average at the 50 ms this was, 3 % of a 10 s lock-step run; issue 27); a refused connect
    costs some microseconds."""
    family, sockaddr = parse_address(address)
    deadline = time.monotonic() + timeout_s
    while True:
        sock = socket.socket(family, socket.SOCK_STREAM)
        try:
            sock.connect(sockaddr)  # type: ignore[arg-type]
        except OSError as exc:
            sock.close()
            waiting = exc.errno in (errno.ENOENT, errno.ECONNREFUSED, errno.EAGAIN)
            if not waiting or time.monotonic() >= deadline:
                raise PeerClosed(
                    f"cannot connect to {address}: {exc.strerror or exc}"
                    + (f" (waited {timeout_s:g} s)" if waiting else "")
                ) from None
            time.sleep(retry_s)  # the bench is not up yet
            continue
        if family != socket.AF_UNIX:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return sock


# --------------------------------------------------------------------------- the client
class LockstepClient:
    """The TCU's end of one lock-step session.

    :meth:`next_step` sends "step done" with everything :meth:`send` queued for the current
    step, then blocks until the bench grants the next one; it returns False when the bench
    shut the run down.  Frames of the step are read per bus with :meth:`recv` (or all at once
    from :attr:`step`).
    """

    def __init__(
        self,
        address: str,
        *,
        name: str,
        tick_ns: int,
        buses: Sequence[str] = ("vehicle", "plant"),
    ) -> None:
        if tick_ns <= 0:
            raise ValueError("tick_ns must be positive")
        if not 1 <= len(buses) <= MAX_BUSES:
            raise ValueError(f"1 to {MAX_BUSES} buses")
        parse_address(address)
        self.address = address
        self.name = name
        self.tick_ns = tick_ns
        """The tick HELLO asks for; a firmware may set it until :meth:`connect`."""
        self.buses = tuple(buses)
        self._index = {bus: i for i, bus in enumerate(self.buses)}
        self._queues: tuple[deque[CanFrame], ...] = tuple(deque() for _ in self.buses)
        self._out: list[bytes] = []
        self._out_count = 0
        self._sock: socket.socket | None = None
        self._buffer = bytearray()
        """Bytes received and not yet read as a message (see :meth:`_next_message`)."""
        self.welcome: Welcome | None = None
        self.step: Step | None = None
        self.shutdown: Shutdown | None = None
        self.now_ns = 0
        self.until_ns = 0

    # -- session
    def connect(self, timeout_s: float = 60.0) -> Welcome:
        """Connect (retrying until the bench listens) and shake hands."""
        sock = connect_socket(self.address, timeout_s)
        self._sock = sock
        self._buffer.clear()
        sock.sendall(encode_message(Hello(self.tick_ns, self.name, self.buses)))
        message = self._read()
        if not isinstance(message, Welcome):
            raise ProtocolError(f"expected WELCOME, got {type(message).__name__}", ErrorCode.ORDER)
        self.welcome = message
        return message

    def next_step(self) -> bool:
        """Finish the current step (DONE with the queued frames) and wait for the next grant.

        True with :attr:`now_ns` moved on; False when the bench shut the run down.
        """
        sock = self._need_socket()
        if self.step is not None:
            sock.sendall(encode_done(self.step.index, self._out_count, b"".join(self._out)))
            self._out.clear()
            self._out_count = 0
        message = self._read()
        if isinstance(message, Shutdown):
            self.shutdown = message
            self.now_ns = message.now_ns
            self.close()
            return False
        if not isinstance(message, Step):
            raise self._fail(
                ProtocolError(f"expected STEP, got {type(message).__name__}", ErrorCode.ORDER)
            )
        self.step = message
        self.now_ns = message.now_ns
        self.until_ns = message.until_ns
        queues = self._queues
        for frame in message.frames:
            if frame.bus >= len(queues):
                raise self._fail(
                    ProtocolError(f"STEP {message.index}: bus index {frame.bus}", ErrorCode.FRAME)
                )
            queues[frame.bus].append(frame)
        return True

    def recv(self, bus: str) -> CanFrame | None:
        """The oldest frame received on ``bus`` not yet taken, or None."""
        queue = self._queues[self._index[bus]]
        return queue.popleft() if queue else None

    def send(
        self,
        bus: str,
        can_id: int,
        data: bytes | bytearray,
        *,
        extended: bool = False,
        fd: bool = False,
        brs: bool = False,
        timestamp_ns: int | None = None,
    ) -> None:
        """Queue a frame for this step (default timestamp :attr:`now_ns`)."""
        if self.step is None:
            raise RuntimeError("send() before the first step")
        ts = self.now_ns if timestamp_ns is None else timestamp_ns
        if not self.now_ns <= ts < self.until_ns:
            raise ValueError(
                f"timestamp {ts} ns outside this step [{self.now_ns}, {self.until_ns}) ns"
            )
        flags = (F_EXTENDED if extended else 0) | (F_FD if fd else 0) | (F_BRS if brs else 0)
        self._out.append(pack_record(self._index[bus], flags, can_id, ts, data))
        self._out_count += 1

    def bye(self, reason: str = "") -> None:
        """Leave the run (instead of the next DONE) and close."""
        if self._sock is not None:
            with contextlib.suppress(OSError):
                self._sock.sendall(encode_message(Bye(reason)))
        self.close()

    def close(self) -> None:
        if self._sock is not None:
            with contextlib.suppress(OSError):
                self._sock.close()
            self._sock = None

    def __enter__(self) -> LockstepClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- internals
    def _need_socket(self) -> socket.socket:
        if self._sock is None:
            raise PeerClosed("not connected")
        return self._sock

    def _read(self) -> Message:
        sock = self._need_socket()
        try:
            kind, body = self._next_message(sock)
            message = decode_message(kind, body)
        except PeerClosed:
            self.close()
            raise
        except ProtocolError as exc:
            raise self._fail(exc) from None
        if isinstance(message, ErrorMessage):
            self.close()
            raise PeerError(f"the bench reports error {message.code}: {message.text}", message.code)
        return message

    def _next_message(self, sock: socket.socket) -> tuple[int, bytes]:
        """(type, body) of the next message, as :func:`read_message` reads it (the length
        checked first, the same errors), through a buffer: one ``recv`` takes whatever the
        bench has sent, usually the whole STEP, where reading the length and then the body
        took two system calls per step."""
        buffer = self._buffer
        while True:
            have = len(buffer)
            if have >= 4:
                (length,) = _LEN.unpack_from(buffer)
                if not 1 <= length <= MAX_MESSAGE:
                    raise ProtocolError(
                        f"message length {length} out of range (1..{MAX_MESSAGE}): "
                        "not this protocol?",
                        ErrorCode.LENGTH,
                    )
                if have >= 4 + length:
                    kind, body = buffer[4], bytes(buffer[5 : 4 + length])
                    del buffer[: 4 + length]
                    return kind, body
            what = "a message" if have >= 4 else "a message length"
            try:
                chunk = sock.recv(_RECV_SIZE)
            except (ConnectionResetError, BrokenPipeError) as exc:
                raise PeerClosed(f"connection lost while reading {what} ({exc.strerror})") from None
            if not chunk:
                raise PeerClosed(
                    "the peer closed the connection" + (f" in the middle of {what}" if have else "")
                )
            buffer += chunk

    def _fail(self, exc: ProtocolError) -> ProtocolError:
        """Tell the bench what went wrong (best effort), close, and hand the error back."""
        if self._sock is not None:
            with contextlib.suppress(OSError):
                self._sock.sendall(encode_message(ErrorMessage(exc.code, str(exc))))
        self.close()
        return exc
