"""Two do-nothing lock-step TCUs for bench_lockstep.py: the protocol's cost without a firmware.

* ``echo``: a bare socket client written from docs/lockstep-protocol.md alone (no dct-hil
  import): HELLO, then every STEP answered with an empty DONE, read with one ``recv_into`` of
  whatever is there.  The floor any client of protocol v1 can reach from Python.
* ``client``: the shipped :class:`hil.sil.client.LockstepClient` (what customers copy), the
  same empty answer, every granted frame taken with ``recv`` per bus.

Both ask for a 10 ms tick (the reference TCU's and the C example's) and exit 0 at SHUTDOWN.

    python benchmarks/lockstep_peers.py {echo,client} unix:/tmp/tcu.sock
"""

from __future__ import annotations

import socket
import struct
import sys
import time

TICK_NS = 10_000_000
BUSES = ("vehicle", "plant")


def _connect(address: str) -> socket.socket:
    scheme, _, rest = address.partition(":")
    if scheme != "unix":
        raise SystemExit(f"{address}: only unix:PATH here")
    deadline = time.monotonic() + 60
    while True:
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            sock.connect(rest)
            return sock
        except (FileNotFoundError, ConnectionRefusedError):
            sock.close()
            if time.monotonic() > deadline:
                raise
            time.sleep(0.005)  # as the shipped clients retry


def echo(address: str) -> int:
    """HELLO, then an empty DONE per STEP until SHUTDOWN; a message buffer, no per-field reads."""
    sock = _connect(address)
    names = b"".join(bytes((len(n),)) + n.encode() for n in BUSES)
    body = b"\x01DCTL" + struct.pack("<HQ", 1, TICK_NS) + b"\x04echo" + bytes((len(BUSES),)) + names
    sock.sendall(struct.pack("<I", len(body)) + body)
    buf = bytearray(1 << 16)
    view = memoryview(buf)
    have = 0
    done = struct.Struct("<IBQI")
    while True:
        # every complete message in the buffer, then read again
        start = 0
        while have - start >= 4:
            (length,) = struct.unpack_from("<I", buf, start)
            if have - start < 4 + length:
                break
            kind = buf[start + 4]
            if kind == 3:  # STEP: answer with its index and no frames
                (index,) = struct.unpack_from("<Q", buf, start + 5)
                sock.sendall(done.pack(13, 4, index, 0))
            elif kind in (5, 0x7F):  # SHUTDOWN (or ERROR): the run is over
                sock.close()
                return 0 if kind == 5 else 1
            start += 4 + length
        if start:
            buf[: have - start] = buf[start:have]
            have -= start
        if have == len(buf):
            buf.extend(bytes(len(buf)))
            view = memoryview(buf)
        got = sock.recv_into(view[have:])
        if not got:
            return 1
        have += got


def client(address: str) -> int:
    """The shipped client, answering every STEP with nothing sent."""
    from hil.sil.client import LockstepClient

    tcu = LockstepClient(address, name="client.py no-op", tick_ns=TICK_NS, buses=BUSES)
    tcu.connect()
    while tcu.next_step():
        for bus in BUSES:
            while tcu.recv(bus) is not None:
                pass
    return 0


if __name__ == "__main__":
    mode, address = sys.argv[1], sys.argv[2]
    sys.exit({"echo": echo, "client": client}[mode](address))
