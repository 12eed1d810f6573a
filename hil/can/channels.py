"""Bus specs (``NAME=INTERFACE:CHANNEL[,key=value]...``) and opening python-can buses.

The CLI's ``--bus`` option and the station configuration name buses this way, for example
``vehicle=virtual:veh``, ``plant=socketcan:vcan1``, ``vehicle=pcan:PCAN_USBBUS1,bitrate=500000``
or ``vehicle=udp_multicast:239.74.163.2,port=43114``.  Buses are opened with python-can's
configuration files and environment variables ignored, so a run depends only on what it was
given (a ``~/.canrc`` never changes a bench's bitrate behind its back).
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import socket
import struct
import sys
import traceback
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import can
import can.interfaces
from can.interfaces.virtual import VirtualBus

from hil.can.inprocess import InProcessBus
from hil.errors import BusSpecError
from plant.input_numbers import number_problem

__all__ = [
    "LOOPBACK_OPTION",
    "BusSpec",
    "check_distinct_channels",
    "confine_to_loopback",
    "default_bus_specs",
    "echoes_own_frames",
    "enlarge_receive_buffer",
    "format_bus_spec",
    "open_bus",
    "parse_bus_spec",
    "parse_bus_specs",
    "scenario_bus_problem",
    "waiting_probe",
]

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*\Z")
_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
OptionValue = int | float | bool | str


@dataclass(frozen=True)
class BusSpec:
    """One named bus: a python-can interface, its channel and extra bus arguments."""

    name: str
    interface: str
    channel: str
    options: tuple[tuple[str, object], ...] = ()
    origin: str = field(default="", compare=False)
    """Where the spec was written, for the error when the bus cannot be opened: a scenario's
    ``FILE: line N: buses.NAME``, or the option (``--bus NAME``); empty when the bench made it."""

    def __str__(self) -> str:
        return format_bus_spec(self)

    def kwargs(self) -> dict[str, object]:
        """The options as python-can keyword arguments."""
        return dict(self.options)


def format_bus_spec(spec: BusSpec) -> str:
    """The text form ``NAME=INTERFACE:CHANNEL[,key=value]`` that :func:`parse_bus_spec` reads."""
    text = f"{spec.name}={spec.interface}:{spec.channel}"
    for key, value in spec.options:
        text += f",{key}={str(value).lower() if isinstance(value, bool) else value}"
    return text


def _parse_value(text: str) -> OptionValue:
    lowered = text.lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    parsers: tuple[Callable[[str], int | float], ...] = (lambda t: int(t, 0), int, float)
    for parse in parsers:
        try:
            return parse(text)
        except ValueError:
            pass
    return text


def parse_bus_spec(text: str) -> BusSpec:
    """Parse ``NAME=INTERFACE:CHANNEL[,key=value]...``; values become int, float, bool or str.

    :class:`BusSpecError` (one line naming the spec and the problem) when it is malformed or
    names an interface python-can does not know.
    """

    def fail(problem: str) -> BusSpecError:
        return BusSpecError(f"bus spec {text!r}: {problem}")

    example = "e.g. vehicle=virtual:veh or plant=socketcan:vcan0,bitrate=1000000"
    name, sep, rest = text.strip().partition("=")
    if not sep or ":" in name or "," in name:
        raise fail(f"must start with a bus name, NAME=INTERFACE:CHANNEL ({example})")
    name = name.strip()
    if not _NAME.match(name):
        raise fail(f"bus name {name!r} must be a word (letters, digits, '_', '-')")
    head, *option_texts = rest.split(",")
    interface, sep, channel = head.partition(":")
    interface, channel = interface.strip(), channel.strip()
    if not sep or not interface:
        raise fail(f"expected INTERFACE:CHANNEL after '{name}=' ({example})")
    if not channel:
        raise fail(f"no channel after '{interface}:'")
    if interface not in can.interfaces.VALID_INTERFACES:
        raise fail(f"unknown interface {interface!r} ({_known_interfaces()})")
    options: list[tuple[str, object]] = []
    for item in option_texts:
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key or not value:
            raise fail(f"option {item.strip()!r} must be key=value")
        if not _KEY.match(key):
            raise fail(f"option name {key!r} is not a python-can argument name")
        if key in ("interface", "channel", "bustype"):
            raise fail(f"option {key!r} is given by INTERFACE:CHANNEL, not as an option")
        if any(k == key for k, _ in options):
            raise fail(f"option {key!r} given twice")
        parsed = _parse_value(value)
        problem = number_problem(parsed)  # bitrate=1e300, =nan, 400 digits: the input rule
        if problem is not None:
            raise fail(f"option {key!r}: {problem}")
        options.append((key, parsed))
    return BusSpec(name=name, interface=interface, channel=channel, options=tuple(options))


def parse_bus_specs(
    texts: Iterable[str], *, allowed: Sequence[str] | None = None
) -> dict[str, BusSpec]:
    """Several ``--bus`` values by bus name; a bus given twice (or not in ``allowed``) is a
    :class:`BusSpecError` naming the spec, so every command treats ``--bus`` alike."""
    specs: dict[str, BusSpec] = {}
    for text in texts:
        spec = parse_bus_spec(text)
        spec = replace(spec, origin=f"--bus {spec.name}")
        if allowed is not None and spec.name not in allowed:
            raise BusSpecError(
                f"bus spec {text!r}: unknown bus {spec.name!r} (expected {', '.join(allowed)})"
            )
        if spec.name in specs:
            raise BusSpecError(f"bus spec {text!r}: bus {spec.name!r} given twice")
        specs[spec.name] = spec
    return specs


UDP_MULTICAST_DEFAULT_PORT = 43113
"""python-can's default port for ``udp_multicast``."""


def channel_identity(spec: BusSpec) -> tuple[str, str]:
    """What a bus spec opens on the host: two specs with the same identity hear each other.

    ``udp_multicast`` binds its socket to the port on every address, so on Linux two groups on
    one port receive each other's datagrams: its identity is the port (and IP version).  Every
    other interface is identified by its channel (a vcan device, a virtual channel name, a PCAN
    or Kvaser channel).
    """
    if spec.interface == "udp_multicast":
        port = dict(spec.options).get("port", UDP_MULTICAST_DEFAULT_PORT)
        family = "ipv6" if ":" in spec.channel else "ipv4"
        return (spec.interface, f"{family} port {port}")
    return (spec.interface, spec.channel)


def check_distinct_channels(specs: Iterable[BusSpec]) -> None:
    """:class:`BusSpecError` when two buses would share one channel: every frame would appear
    on both, the bench would reject the other bus's traffic by thousands and a run could still
    pass.  Different buses must be different wires."""
    seen: dict[tuple[str, str], BusSpec] = {}
    for spec in specs:
        key = channel_identity(spec)
        other = seen.get(key)
        if other is not None:
            why = (
                f"both use udp_multicast {key[1]} (python-can binds the port on every address, "
                "so two groups on one port hear each other); give each bus its own port"
                if spec.interface == "udp_multicast"
                else f"both use {spec.interface}:{spec.channel}; give each bus its own channel"
            )
            raise BusSpecError(
                f"buses {other.name!r} and {spec.name!r} are on the same channel: {why}"
            )
        seen[key] = spec


def _known_interfaces() -> str:
    return "known: " + ", ".join(sorted(can.interfaces.VALID_INTERFACES))


def echoes_own_frames(spec: BusSpec) -> bool:
    """Whether a bus opened from ``spec`` hands its own sent frames back to ``recv``:
    udp_multicast always does (multicast loop-back); others only when asked to."""
    if spec.interface == "udp_multicast":
        return True
    return spec.interface != "virtual" and any(
        k == "receive_own_messages" and v is True for k, v in spec.options
    )


def open_bus(
    spec: BusSpec,
    *,
    bitrate: int | None = None,
    fd: bool = False,
    data_bitrate: int | None = None,
) -> can.BusABC:
    """Open ``spec`` as a python-can bus; ``bitrate`` (the DBC's) unless the spec sets one.

    ``fd`` opens it as a CAN FD channel (python-can's ``fd=True``; a virtual bus with the
    CAN FD protocol), with ``data_bitrate`` for the data phase unless the spec sets one (for
    interfaces that take a bitrate).

    A virtual bus never receives its own frames; one without options (the bench's default
    buses) is an :class:`~hil.can.inprocess.InProcessBus`, which python-can's virtual buses on
    the same channel hear and are heard by.  Any failure (unknown interface, missing
    driver, channel that does not exist, bad argument) raises :class:`BusSpecError`, one line
    naming where the spec was written (its :attr:`~BusSpec.origin`):
    ``"FILE: line N: buses.NAME: cannot open INTERFACE:CHANNEL: <reason>"`` for a scenario's
    bus, ``"--bus NAME: cannot open INTERFACE:CHANNEL: <reason>"`` for the command line's, and
    ``"bus 'NAME' (INTERFACE:CHANNEL): <reason>"`` for a spec with no origin.
    """
    if spec.origin:
        where = f"{spec.origin}: cannot open {spec.interface}:{spec.channel}"
    else:
        where = f"bus {spec.name!r} ({spec.interface}:{spec.channel})"
    if spec.interface not in can.interfaces.VALID_INTERFACES:
        raise BusSpecError(f"{where}: unknown interface ({_known_interfaces()})")
    kwargs: dict[str, Any] = spec.kwargs()
    if bitrate is not None:
        kwargs.setdefault("bitrate", bitrate)
    if spec.interface == "virtual":
        kwargs["receive_own_messages"] = False
        if fd:
            kwargs.setdefault("protocol", can.CanProtocol.CAN_FD)
    elif fd:
        kwargs.setdefault("fd", True)
        if data_bitrate is not None and "bitrate" in kwargs:
            kwargs.setdefault("data_bitrate", data_bitrate)
    loopback = True
    if spec.interface == "udp_multicast":
        loopback = kwargs.pop(LOOPBACK_OPTION, True)
        if not isinstance(loopback, bool):
            raise BusSpecError(f"{where}: {LOOPBACK_OPTION}= must be true or false")
    try:
        if spec.interface == "virtual" and not spec.options:
            # the bench's own virtual buses: one shared immutable frame per send, no deep copy
            # per receiver and no queue.Queue (hil.can.inprocess); still a python-can bus
            bus: can.BusABC = InProcessBus(channel=spec.channel, **kwargs)
        else:
            bus = can.Bus(
                channel=spec.channel, interface=spec.interface, ignore_config=True, **kwargs
            )
    except Exception as exc:  # drivers raise anything from OSError to ImportError or TypeError
        reason = _one_line(exc)
        _discard_half_made_bus(exc)
        raise BusSpecError(f"{where}: {reason}") from None
    if spec.interface == "udp_multicast":
        if loopback:
            try:
                confine_to_loopback(bus, spec.channel)
            except OSError as exc:
                bus.shutdown()
                raise BusSpecError(
                    f"{where}: cannot keep the channel on the loopback interface "
                    f"({exc.strerror or exc}); {LOOPBACK_OPTION}=false opens it to the network"
                ) from None
        enlarge_receive_buffer(bus)
    return bus


LOOPBACK_OPTION = "loopback"
"""The udp_multicast bus option (ours, not python-can's) that says whether the channel stays on
this machine's loopback interface: true by default; ``loopback=false`` on the command line
opens it to the network, as python-can alone does."""

_IP_MULTICAST_ALL = getattr(socket, "IP_MULTICAST_ALL", 49)  # Linux; absent from some Pythons


def confine_to_loopback(bus: can.BusABC, group: str) -> None:
    """Keep a python-can udp_multicast bus on the loopback interface, in both directions.

    python-can binds ``("", port)`` and joins the group on the default interface, so any host
    on the LAN can send it frames (multicast, or plain unicast to the port) and its frames go
    out on the LAN.  On the bus's own socket (through a duplicate of its descriptor, so only
    public python-can API is used): bind it to the device ``lo`` (Linux ``SO_BINDTODEVICE``:
    only datagrams that arrive on loopback are received, whoever sent them to the port), move
    the group membership from the default interface to loopback, send through loopback, and
    receive only groups this socket joined.  Raises ``OSError`` if the system refuses.
    """
    fd = bus.fileno()
    ipv6 = ":" in group
    family = socket.AF_INET6 if ipv6 else socket.AF_INET
    with socket.socket(family, socket.SOCK_DGRAM, fileno=os.dup(fd)) as sock:
        bind_to_device = getattr(socket, "SO_BINDTODEVICE", None)
        if bind_to_device is not None:
            sock.setsockopt(socket.SOL_SOCKET, bind_to_device, b"lo")
        packed = socket.inet_pton(family, group)
        if ipv6:
            lo = socket.if_nametoindex("lo")
            with contextlib.suppress(OSError):
                sock.setsockopt(
                    socket.IPPROTO_IPV6, socket.IPV6_LEAVE_GROUP, packed + struct.pack("@I", 0)
                )
            sock.setsockopt(
                socket.IPPROTO_IPV6, socket.IPV6_JOIN_GROUP, packed + struct.pack("@I", lo)
            )
            sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_IF, struct.pack("@I", lo))
        else:
            loopback = socket.inet_aton("127.0.0.1")
            with contextlib.suppress(OSError):  # python-can's join on the default interface
                sock.setsockopt(
                    socket.IPPROTO_IP,
                    socket.IP_DROP_MEMBERSHIP,
                    packed + struct.pack("@I", socket.INADDR_ANY),
                )
            sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, packed + loopback)
            sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, loopback)
            if sys.platform.startswith("linux"):
                sock.setsockopt(socket.IPPROTO_IP, _IP_MULTICAST_ALL, 0)


def scenario_bus_problem(spec: BusSpec) -> str | None:
    """Why a bus spec written in a *scenario file* is not allowed, or None.

    A scenario is data from anywhere; the buses it may name are the ones that stay on this
    machine: ``virtual``, ``socketcan`` (vcan or the machine's own CAN hardware) and
    ``udp_multicast`` kept on loopback with hop limit 1.  Anything else (a socketcand server on
    another host, a multicast TTL of 255, a vendor driver) must come from the command line
    (``--bus``), which is the user's own choice and not limited.
    """
    if spec.interface in ("virtual", "socketcan"):
        return None
    if spec.interface == "udp_multicast":
        options = dict(spec.options)
        port = options.get("port", 43113)
        if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
            return f"udp_multicast port {port!r} is not a port number (1-65535)"
        if options.get("hop_limit", 1) != 1:
            return "udp_multicast in a scenario must keep hop_limit=1 (the frames stay here)"
        if options.get(LOOPBACK_OPTION, True) is not True:
            return f"udp_multicast in a scenario must stay on loopback ({LOOPBACK_OPTION}=true)"
        return None
    return (
        f"interface {spec.interface!r} may reach beyond this machine; a scenario may name only "
        "virtual, socketcan or udp_multicast buses (give any other with --bus)"
    )


#: Socket receive buffer asked for on socket-based buses: a saturated 1 Mbit/s bus (≈ 9,000
#: frames/s, each ≈ 1 KiB of kernel memory as a datagram) for ≈ 0.4 s of stall.  Linux caps it
#: at ``net.core.rmem_max`` (root may force more).
RECEIVE_BUFFER_BYTES = 4 << 20


def enlarge_receive_buffer(bus: can.BusABC, size: int = RECEIVE_BUFFER_BYTES) -> int:
    """Grow the kernel receive buffer of a socket-based bus so that a stalled bench (a VM stall
    of tens of ms, a slow flush) loses no frame; the size in effect, 0 if the bus has no socket.

    The default (≈ 208 KiB) holds only ≈ 25 ms of a saturated bus over udp_multicast.  Works on
    a duplicate of the bus's descriptor, so only public python-can API is used.
    """
    try:
        fd = bus.fileno()
    except (NotImplementedError, AttributeError, OSError):
        return 0
    if not isinstance(fd, int) or fd < 0:
        return 0
    try:
        sock = socket.socket(fileno=os.dup(fd))
    except OSError:
        return 0
    with sock:
        for option in (getattr(socket, "SO_RCVBUFFORCE", None), socket.SO_RCVBUF):
            if option is None:
                continue
            try:
                sock.setsockopt(socket.SOL_SOCKET, option, size)
                break
            except OSError:
                continue
        return int(sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF))


def _not_shut_down_warning(record: logging.LogRecord) -> bool:
    return "was not properly shut down" not in record.getMessage()


def _discard_half_made_bus(exc: BaseException) -> None:
    """Free, now and quietly, the bus object whose ``__init__`` raised ``exc``.

    python-can's ``BusABC.__del__`` warns "<Bus> was not properly shut down" about it, a second
    line under the one error line, whenever the traceback holding it happens to be collected.
    Clearing the frames of ``exc`` and of the exceptions chained to it frees it here, with that
    one warning filtered out (``__del__`` still shuts down what was opened)."""
    bus_log = logging.getLogger("can.bus")
    bus_log.addFilter(_not_shut_down_warning)
    try:
        seen: set[int] = set()
        chained: BaseException | None = exc
        while chained is not None and id(chained) not in seen:
            seen.add(id(chained))
            traceback.clear_frames(chained.__traceback__)
            chained = chained.__cause__ or chained.__context__
    finally:
        bus_log.removeFilter(_not_shut_down_warning)


def _one_line(exc: BaseException) -> str:
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return " ".join(lines) if lines else type(exc).__name__


def default_bus_specs(run_tag: str) -> dict[str, BusSpec]:
    """The default ``vehicle`` and ``plant`` buses: virtual channels unique to ``run_tag``, so
    benches running side by side in one process never hear each other."""
    return {
        name: BusSpec(name=name, interface="virtual", channel=f"dct-hil-{run_tag}-{name}")
        for name in ("vehicle", "plant")
    }


def waiting_probe(bus: can.BusABC) -> Callable[[], int] | None:
    """A cheap "anything to receive?" check for ``bus``, or None where only ``recv`` can tell.

    A node that drains its buses every step mostly finds them empty, and on python-can's
    virtual bus an empty ``recv(0)`` costs ≈ 1.1 µs (filters, the queue's lock and condition).
    Its receive queue is a ``queue.Queue`` whose ``deque`` length can be read without the
    lock (≈ 0.03 µs): frames are still taken only through ``recv``, the check only skips a
    call that would have returned None.  The bench's own
    :class:`~hil.can.inprocess.InProcessBus` (a ``VirtualBus``) keeps its frames in a deque
    named the same way, read the same way.  A virtual bus delivers inside ``send``, so in
    virtual time the answer is exact and runs stay deterministic.  Other interfaces (sockets,
    drivers) return None: poll them with ``recv(0)``.
    """
    if not isinstance(bus, VirtualBus):
        return None
    items = getattr(getattr(bus, "queue", None), "queue", None)
    return items.__len__ if isinstance(items, deque) else None
