"""The bench's end of the lock-step protocol: one more participant on the bench's virtual buses.

:class:`LockstepNode` is a :class:`hil.bench.Node`, polled on the bench clock after every plant
step.  It owns python-can buses on the bench's own virtual channels, exactly as the in-process
reference TCU does, so the frames are the same frames of the same DBCs, logged by the same
recorder, supervised and faulted by the same bench code; the bench never knows who answers.

Every poll drains its buses (each frame stamped with the bench time it was seen at); at each
grant time it sends a STEP with those frames, waits for the TCU's DONE (the only wall-clock wait:
the watchdog) and puts the TCU's frames on the buses at their virtual timestamps.  A TCU that
stops answering, disconnects, leaves or talks nonsense mid-run raises :class:`LockstepAbort`
(one line, with the virtual time), which the runner turns into a kept, marked run folder.
"""

from __future__ import annotations

import contextlib
import heapq
import socket
import stat
import struct
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import can

from hil.can.channels import BusSpec, open_bus, waiting_probe
from hil.errors import ConfigError, TcuError

from .client import (
    F_BRS,
    F_ERROR,
    F_ESI,
    F_EXTENDED,
    F_FD,
    F_REMOTE,
    PROTOCOL_VERSION,
    Bye,
    Done,
    ErrorCode,
    ErrorMessage,
    Hello,
    PeerClosed,
    ProtocolError,
    Shutdown,
    Welcome,
    decode_message,
    encode_message,
    encode_step,
    parse_address,
    read_message,
)
from .messages import to_can_message

__all__ = ["LockstepAbort", "LockstepListener", "LockstepNode", "open_lockstep"]

_NS = 1_000_000_000
_MAX_TICK_NS = _NS
_RECORD_HEAD = struct.Struct("<BBBBIQ")


class LockstepAbort(TcuError):
    """The external TCU failed mid-run; the run ends at ``time_ns`` with this one line."""

    def __init__(self, message: str, time_ns: int) -> None:
        super().__init__(message)
        self.time_ns = time_ns


def _at(t_ns: int) -> str:
    return f"t = {t_ns / _NS:.3f} s"


class LockstepListener:
    """A listening socket on ``unix:PATH`` or ``tcp:HOST:PORT`` (loopback unless told)."""

    def __init__(self, address: str) -> None:
        try:
            family, sockaddr = parse_address(address)
        except ValueError as exc:
            raise ConfigError(f"--sil {exc}") from None
        self.address = address
        self._path: Path | None = None
        sock = socket.socket(family, socket.SOCK_STREAM)
        try:
            if family == socket.AF_UNIX:
                assert isinstance(sockaddr, str)
                self._claim_unix_path(Path(sockaddr))
                sock.bind(sockaddr)
                self._path = Path(sockaddr)
            else:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                sock.bind(sockaddr)  # type: ignore[arg-type]
            sock.listen(1)
        except OSError as exc:
            sock.close()
            raise ConfigError(f"--sil {address}: cannot listen ({exc.strerror or exc})") from None
        self._sock = sock

    @property
    def bound(self) -> str:
        """The address actually bound (a TCP port 0 becomes the port the OS chose)."""
        name = self._sock.getsockname()
        if isinstance(name, tuple):
            return f"tcp:{name[0]}:{name[1]}"
        return f"unix:{name}"

    @staticmethod
    def _claim_unix_path(path: Path) -> None:
        """Remove a stale socket left by a killed bench; refuse a live one or another file."""
        try:
            mode = path.lstat().st_mode
        except FileNotFoundError:
            return
        if not stat.S_ISSOCK(mode):
            raise OSError(0, f"{path} exists and is not a socket")
        probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            probe.connect(str(path))
        except OSError:
            path.unlink()  # nobody listens there any more
            return
        finally:
            probe.close()
        raise OSError(0, "another bench is listening there")

    def accept(self, timeout_s: float) -> socket.socket:
        self._sock.settimeout(timeout_s)
        try:
            conn, _ = self._sock.accept()
        except TimeoutError:
            raise TcuError(
                f"no external TCU connected to {self.address} within {timeout_s:g} s "
                f"(start it with e.g. `hil tcu --sil {self.address}`)"
            ) from None
        conn.settimeout(None)
        if conn.family != socket.AF_UNIX:
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return conn

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self._sock.close()
        if self._path is not None:
            with contextlib.suppress(OSError):
                self._path.unlink()
            self._path = None


def _read(
    conn: socket.socket, deadline: float, clock: Callable[[], float] = time.monotonic
) -> object:
    """The next whole message, failing with :class:`TimeoutError` past ``deadline`` (a reading
    of ``clock``, the bench's wall clock): the deadline is per message, so a TCU trickling a
    message byte by byte cannot hold the watchdog off."""
    kind, body = read_message(conn, deadline, clock)
    return decode_message(kind, body)


def _send_error(conn: socket.socket, code: int, text: str) -> None:
    with contextlib.suppress(OSError):
        conn.settimeout(1.0)
        conn.sendall(encode_message(ErrorMessage(code, text)))


def _flags(msg: can.Message) -> int:
    return (
        (F_EXTENDED if msg.is_extended_id else 0)
        | (F_FD if msg.is_fd else 0)
        | (F_BRS if msg.bitrate_switch else 0)
        | (F_ESI if msg.error_state_indicator else 0)
        | (F_REMOTE if msg.is_remote_frame else 0)
        | (F_ERROR if msg.is_error_frame else 0)
    )


class LockstepNode:
    """The external TCU as a node on the bench clock (build it with :func:`open_lockstep`)."""

    def __init__(
        self,
        conn: socket.socket,
        hello: Hello,
        buses: Mapping[str, can.BusABC],
        *,
        step_ns: int,
        step_timeout_s: float,
        address: str,
    ) -> None:
        self.name = hello.name
        self.address = address
        self.tick_ns = hello.tick_ns
        self.step_timeout_s = step_timeout_s
        self.bus_names = hello.buses
        self._conn: socket.socket | None = conn
        self._buses = [buses[name] for name in hello.buses]
        self._rx = tuple((index, bus, waiting_probe(bus)) for index, bus in enumerate(self._buses))
        self._records: list[bytes] = []
        self._held: list[tuple[int, int, int, can.Message]] = []
        self._seq = 0
        self.first_ns = step_ns
        self._next_grant = step_ns
        self.index = 0
        self.now_ns = 0
        self.frames_to_tcu = 0
        self.frames_from_tcu = 0
        self.wall_wait_s = 0.0
        """Wall time spent waiting for DONE (the firmware's share of the run)."""

    # ------------------------------------------------------------------ the Node protocol
    def poll(self, now_ns: int) -> None:
        self.now_ns = now_ns
        records = self._records
        pack = _RECORD_HEAD.pack
        for index, bus, waiting in self._rx:
            if waiting is not None and not waiting():
                continue
            while (msg := bus.recv(0)) is not None:
                if msg.is_remote_frame:
                    records.append(pack(index, _flags(msg), msg.dlc, 0, msg.arbitration_id, now_ns))
                else:
                    data = bytes(msg.data)
                    records.append(
                        pack(index, _flags(msg), len(data), 0, msg.arbitration_id, now_ns) + data
                    )
        if self._held and self._held[0][0] <= now_ns:
            self._release(now_ns)
        if now_ns >= self._next_grant:
            self._grant(now_ns)

    # ------------------------------------------------------------------ steps
    def _grant(self, now_ns: int) -> None:
        conn = self._conn
        if conn is None:
            raise LockstepAbort(f"external TCU is not connected at {_at(now_ns)}", now_ns)
        until = now_ns + self.tick_ns
        index = self.index
        records = self._records
        self.frames_to_tcu += len(records)
        try:
            # the last read left the socket's timeout at what remained of its deadline
            conn.settimeout(self.step_timeout_s)
            conn.sendall(encode_step(index, now_ns, until, len(records), b"".join(records)))
        except OSError as exc:
            self._abort(f"external TCU disconnected at {_at(now_ns)} ({exc.strerror or exc})")
        records.clear()
        wall0 = time.monotonic()
        try:
            message = _read(conn, wall0 + self.step_timeout_s)
        except TimeoutError:
            self._abort(
                f"external TCU did not answer the step at {_at(now_ns)} "
                f"(no step done within tcu.step_timeout_s = {self.step_timeout_s:g} s)",
                ErrorCode.WATCHDOG,
            )
        except PeerClosed as exc:
            self._abort(f"external TCU disconnected at {_at(now_ns)} ({exc})", send=False)
        except ProtocolError as exc:
            self._abort(f"external TCU broke the protocol at {_at(now_ns)}: {exc}", exc.code)
        self.wall_wait_s += time.monotonic() - wall0
        if isinstance(message, Done):
            if message.index != index:
                self._abort(
                    f"external TCU answered step {index} at {_at(now_ns)} with a DONE for step "
                    f"{message.index}",
                    ErrorCode.ORDER,
                )
            self._take(message, now_ns, until)
        elif isinstance(message, Bye):
            self._abort(
                f"external TCU left at {_at(now_ns)}"
                + (f": {message.reason}" if message.reason else ""),
                send=False,
            )
        elif isinstance(message, ErrorMessage):
            self._abort(
                f"external TCU reported error {message.code} at {_at(now_ns)}: {message.text}",
                send=False,
            )
        else:
            self._abort(
                f"external TCU sent {type(message).__name__} at {_at(now_ns)} where a DONE was due",
                ErrorCode.ORDER,
            )
        self.index = index + 1
        self._next_grant = now_ns + self.tick_ns

    def _take(self, done: Done, now_ns: int, until: int) -> None:
        n_buses = len(self._buses)
        held = self._held
        for i, frame in enumerate(done.frames):
            if frame.bus >= n_buses:
                self._abort(
                    f"external TCU sent frame {i} of step {done.index} at {_at(now_ns)} on bus "
                    f"index {frame.bus} (it declared {n_buses} buses)",
                    ErrorCode.FRAME,
                )
            if not now_ns <= frame.timestamp_ns < until:
                self._abort(
                    f"external TCU sent frame {i} (id 0x{frame.can_id:X}) of step {done.index} "
                    f"stamped {frame.timestamp_ns} ns, outside the step [{now_ns}, {until}) ns",
                    ErrorCode.FRAME,
                )
            self._seq += 1
            heapq.heappush(held, (frame.timestamp_ns, self._seq, frame.bus, to_can_message(frame)))
        self.frames_from_tcu += len(done.frames)
        if held and held[0][0] <= now_ns:
            self._release(now_ns)

    def _release(self, now_ns: int) -> None:
        held = self._held
        buses = self._buses
        while held and held[0][0] <= now_ns:
            _, _, bus, msg = heapq.heappop(held)
            try:
                buses[bus].send(msg)
            except can.CanError as exc:
                raise LockstepAbort(
                    f"bus {self.bus_names[bus]!r} refused a frame of the external TCU at "
                    f"{_at(now_ns)}: {exc}",
                    now_ns,
                ) from None

    def _abort(self, text: str, code: int = ErrorCode.INTERNAL, *, send: bool = True) -> None:
        conn = self._conn
        if conn is not None:
            if send:
                _send_error(conn, code, text)
            with contextlib.suppress(OSError):
                conn.close()
        self._conn = None
        raise LockstepAbort(text, self.now_ns)

    # ------------------------------------------------------------------ end
    def close(self, reason: str = "end of the run") -> None:
        """SHUTDOWN to a TCU still connected, then close the socket and the buses."""
        conn = self._conn
        self._conn = None
        if conn is not None:
            with contextlib.suppress(OSError):
                conn.settimeout(1.0)
                conn.sendall(encode_message(Shutdown(self.now_ns, reason)))
            with contextlib.suppress(OSError):
                conn.close()
        for bus in self._buses:
            with contextlib.suppress(Exception):
                bus.shutdown()
        self._buses = []


def open_lockstep(
    address: str,
    bus_specs: Mapping[str, BusSpec],
    *,
    step_ns: int,
    connect_timeout_s: float,
    step_timeout_s: float,
    info: str = "dct-hil",
    on_listening: Callable[[str], None] | None = None,
) -> LockstepNode:
    """Listen on ``address``, accept one TCU, shake hands and open its buses.

    Any failure before the run starts (nobody connects, a wrong version, garbage, an unknown
    bus) is a :class:`TcuError` of one line; the socket and the unix path are cleaned up.
    """
    listener = LockstepListener(address)
    try:
        if on_listening is not None:
            on_listening(listener.bound)
        conn = listener.accept(connect_timeout_s)
    finally:
        listener.close()  # one TCU per run: nobody else may connect
    try:
        hello = _handshake(conn, address, bus_specs, step_ns, connect_timeout_s)
        buses: dict[str, can.BusABC] = {}
        try:
            for name in hello.buses:
                buses[name] = open_bus(bus_specs[name])
        except BaseException:
            for bus in buses.values():
                bus.shutdown()
            raise
        welcome = Welcome(
            tick_ns=hello.tick_ns,
            step_ns=step_ns,
            first_ns=step_ns,
            buses=hello.buses,
            info=info,
        )
        conn.settimeout(step_timeout_s)
        try:
            conn.sendall(encode_message(welcome))
        except OSError as exc:
            for bus in buses.values():
                bus.shutdown()
            raise TcuError(
                f"external TCU on {address} went away during the handshake ({exc.strerror or exc})"
            ) from None
        return LockstepNode(
            conn, hello, buses, step_ns=step_ns, step_timeout_s=step_timeout_s, address=address
        )
    except BaseException:
        with contextlib.suppress(OSError):
            conn.close()
        raise


def _handshake(
    conn: socket.socket,
    address: str,
    bus_specs: Mapping[str, BusSpec],
    step_ns: int,
    timeout_s: float,
) -> Hello:
    where = f"external TCU on {address}"
    try:
        message = _read(conn, time.monotonic() + timeout_s)
    except TimeoutError:
        _send_error(conn, ErrorCode.HANDSHAKE, "no HELLO in time")
        raise TcuError(f"{where} connected but sent no HELLO within {timeout_s:g} s") from None
    except PeerClosed as exc:
        raise TcuError(f"{where} closed the connection before its HELLO ({exc})") from None
    except ProtocolError as exc:
        _send_error(conn, exc.code, str(exc))
        raise TcuError(f"{where} does not speak the lock-step protocol: {exc}") from None
    if not isinstance(message, Hello):
        text = f"expected HELLO, got {type(message).__name__}"
        _send_error(conn, ErrorCode.ORDER, text)
        raise TcuError(f"{where}: {text}")
    if message.version != PROTOCOL_VERSION:
        text = (
            f"protocol version {message.version} not supported; this bench speaks "
            f"{PROTOCOL_VERSION}"
        )
        _send_error(conn, ErrorCode.VERSION, text)
        raise TcuError(f"{where}: {text}")
    problem = _hello_problem(message, bus_specs, step_ns)
    if problem is not None:
        _send_error(conn, ErrorCode.HANDSHAKE, problem)
        raise TcuError(f"{where} ({message.name or 'unnamed'}): {problem}")
    return message


def _hello_problem(hello: Hello, bus_specs: Mapping[str, BusSpec], step_ns: int) -> str | None:
    if hello.tick_ns <= 0 or hello.tick_ns % step_ns or hello.tick_ns > _MAX_TICK_NS:
        return (
            f"tick {hello.tick_ns} ns must be a positive multiple of the bench step "
            f"({step_ns} ns) and at most 1 s"
        )
    if not hello.buses:
        return "no bus named"
    for name in hello.buses:
        if name not in bus_specs:
            return f"no bus named {name!r} on this bench (it has {', '.join(sorted(bus_specs))})"
    if len(set(hello.buses)) != len(hello.buses):
        return "a bus is named twice"
    return None
