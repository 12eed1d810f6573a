"""The lock-step codec: the spec's worked example byte for byte, round trips, garbage."""

from __future__ import annotations

import re
import shutil
import socket
import struct
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from hil.sil.client import (
    MAX_MESSAGE,
    Bye,
    CanFrame,
    Done,
    ErrorCode,
    ErrorMessage,
    Hello,
    LockstepClient,
    PeerClosed,
    ProtocolError,
    Shutdown,
    Step,
    Welcome,
    decode_message,
    encode_message,
    parse_address,
    read_message,
)

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "docs" / "lockstep-protocol.md"


def _example_blocks() -> list[bytes]:
    """The hex blocks of the spec's section 7, as bytes (hex pairs at the start of each line)."""
    text = SPEC.read_text(encoding="utf-8")
    section = text.split("## 7. Worked example", 1)[1].split("\n## ", 1)[0]
    blocks = []
    for block in re.findall(r"```\n(.*?)```", section, flags=re.S):
        data = bytearray()
        for line in block.splitlines():
            for token in line.split():
                if not re.fullmatch(r"[0-9a-f]{2}", token):
                    break
                data.append(int(token, 16))
        blocks.append(bytes(data))
    return blocks


def test_the_specs_worked_example_is_what_the_codec_writes() -> None:
    expected = [
        Hello(10_000_000, "c_tcu", ("vehicle", "plant")),
        Welcome(10_000_000, 1_000_000, 1_000_000, ("vehicle", "plant"), "dct-hil"),
        Step(
            0,
            1_000_000,
            11_000_000,
            (CanFrame(0, 0x120, bytes.fromhex("9b000f0000000000"), 1_000_000),),
        ),
        Done(0, (CanFrame(1, 0x280, bytes.fromhex("4e00000000000000"), 1_000_000),)),
        ErrorMessage(2, "bench speaks v1"),
    ]
    blocks = _example_blocks()
    assert len(blocks) == len(expected)
    for block, message in zip(blocks, expected, strict=True):
        assert block == encode_message(message), message
        assert decode_message(block[4], block[5:]) == message


FRAMES = (
    CanFrame(0, 0x7FF, b"", 5),
    CanFrame(1, 0x1FFFFFFF, bytes(range(8)), 6, extended=True),
    CanFrame(1, 0x123, bytes(range(64)), 7, fd=True, brs=True, esi=True),
    CanFrame(0, 0x321, b"", 8, remote=True, dlc=4),
    CanFrame(0, 0, b"\x00" * 8, 9, error=True),
)


@pytest.mark.parametrize(
    "message",
    [
        Hello(1_000_000, "tcu ü", ("vehicle", "plant", "diag")),
        Welcome(1_000_000, 1_000_000, 1_000_000, ("plant",), "info"),
        Step(3, 4_000_000, 5_000_000, FRAMES),
        Step(0, 1, 2),
        Done(3, FRAMES),
        Shutdown(10_000_000_000, "end of scenario x"),
        Bye("duration reached"),
        ErrorMessage(ErrorCode.WATCHDOG, "too slow"),
    ],
)
def test_every_message_round_trips(message: object) -> None:
    raw = encode_message(message)  # type: ignore[arg-type]
    assert int.from_bytes(raw[:4], "little") == len(raw) - 4
    assert decode_message(raw[4], raw[5:]) == message


@pytest.mark.parametrize(
    ("kind", "body", "code", "words"),
    [
        (0x01, b"XXXX\x01\x00", ErrorCode.GARBAGE, "bad magic"),
        (0x42, b"", ErrorCode.GARBAGE, "unknown message type 0x42"),
        (0x03, b"\x00" * 10, ErrorCode.GARBAGE, "body ends"),
        (0x06, b"\x00\x00extra", ErrorCode.GARBAGE, "5 bytes beyond"),
        # DONE index 0, 1 frame: flags 0x80 are not defined
        (0x04, bytes(8) + b"\x01\x00\x00\x00" + b"\x00\x80\x00\x00" + bytes(12), 5, "flags"),
        # a standard id above 0x7FF
        (
            0x04,
            bytes(8) + b"\x01\x00\x00\x00" + b"\x00\x00\x00\x00\x00\x08\x00\x00" + bytes(8),
            5,
            "id 0x800",
        ),
        # 9 data bytes in a classic frame
        (
            0x04,
            bytes(8) + b"\x01\x00\x00\x00" + b"\x00\x00\x09\x00" + bytes(12) + bytes(9),
            5,
            "data length 9",
        ),
    ],
)
def test_garbage_is_one_protocol_error(kind: int, body: bytes, code: int, words: str) -> None:
    with pytest.raises(ProtocolError, match=words) as info:
        decode_message(kind, body)
    assert info.value.code == code


def test_another_version_decodes_to_a_hello_the_bench_can_refuse() -> None:
    hello = decode_message(0x01, b"DCTL\x02\x00" + b"whatever the layout of version 2 is")
    assert isinstance(hello, Hello) and hello.version == 2


@pytest.mark.parametrize("length", [0, MAX_MESSAGE + 1, 0xFFFFFFFF])
def test_an_impossible_length_fails_before_reading_more(length: int) -> None:
    a, b = socket.socketpair()
    with a, b:
        a.sendall(length.to_bytes(4, "little"))  # and nothing else: a reader must not wait
        with pytest.raises(ProtocolError, match="out of range") as info:
            read_message(b)
        assert info.value.code == ErrorCode.LENGTH


def test_a_message_cut_short_is_a_closed_peer() -> None:
    a, b = socket.socketpair()
    with b:
        a.sendall(encode_message(Bye("x"))[:-1])
        a.close()
        with pytest.raises(PeerClosed, match="in the middle"):
            read_message(b)


def test_addresses() -> None:
    assert parse_address("unix:/tmp/x.sock") == (socket.AF_UNIX, "/tmp/x.sock")
    assert parse_address("tcp:5000") == (socket.AF_INET, ("127.0.0.1", 5000))
    assert parse_address("tcp:0.0.0.0:5000") == (socket.AF_INET, ("0.0.0.0", 5000))
    assert parse_address("tcp:[::1]:5000") == (socket.AF_INET6, ("::1", 5000))
    for bad in ("unix:", "tcp:host:port", "tcp:70000", "udp:1", "nothing", "unix:/" + "x" * 120):
        with pytest.raises(ValueError, match="address"):
            parse_address(bad)


def test_the_client_is_one_module_of_the_standard_library(tmp_path: Path) -> None:
    source = ROOT / "hil" / "sil" / "client.py"
    imports = [
        line.split()[1]
        for line in source.read_text().splitlines()
        if line.startswith(("import ", "from "))
    ]
    assert all(name.split(".")[0] in sys.stdlib_module_names | {"__future__"} for name in imports)
    shutil.copy(source, tmp_path / "lockstep_client.py")
    probe = (
        "import sys; sys.path.insert(0, '.'); import lockstep_client as c; "
        "assert c.PROTOCOL_VERSION == 1; "
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('hil', 'can', 'cantools')))"
    )
    out = subprocess.run(
        [sys.executable, "-I", "-c", probe], cwd=tmp_path, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


class _Chunks:
    """A socket whose ``recv`` hands out the given chunks one by one (then end of stream):
    how the kernel may cut or join what the bench sent, made deterministic."""

    def __init__(self, chunks: list[bytes]) -> None:
        self.chunks = chunks
        self.sent: list[bytes] = []

    def recv(self, size: int) -> bytes:
        return self.chunks.pop(0)[:size] if self.chunks else b""

    def sendall(self, data: bytes) -> None:
        self.sent.append(data)

    def close(self) -> None:
        pass


def _client_on(chunks: list[bytes]) -> LockstepClient:
    client = LockstepClient("unix:/nonexistent.sock", name="t", tick_ns=10_000_000)
    client._sock = _Chunks(chunks)  # type: ignore[assignment]  # a connected session's socket
    return client


def test_the_client_reads_messages_split_and_joined_across_receives() -> None:
    """The client's buffered reader (one ``recv`` per step): a STEP cut into single bytes, then
    the next STEP and the SHUTDOWN in one piece, are read as the three messages they are."""
    frames = (
        CanFrame(0, 0x101, bytes(range(8)), 2_000_000),
        CanFrame(1, 0x3A0, b"\x01", 2_000_000, extended=False, fd=False),
    )
    first = encode_message(Step(0, 2_000_000, 12_000_000, frames))
    second = encode_message(Step(1, 12_000_000, 22_000_000, ()))
    shutdown = encode_message(Shutdown(22_000_000, "end of the run"))
    client = _client_on([*(bytes([b]) for b in first), second + shutdown])
    assert client.next_step() and client.step is not None
    assert client.step.frames == frames and client.recv("plant") == frames[1]
    assert client.next_step() and client.now_ns == 12_000_000
    assert not client.next_step() and client.shutdown == Shutdown(22_000_000, "end of the run")


@pytest.mark.parametrize(
    ("chunks", "error", "text"),
    [
        ([struct.pack("<I", MAX_MESSAGE + 1)], ProtocolError, "out of range"),
        ([struct.pack("<I", 40) + b"\x03\x00"], PeerClosed, "in the middle of a message$"),
        ([b"\x05\x00"], PeerClosed, "in the middle of a message length"),
        ([], PeerClosed, "closed the connection$"),
    ],
)
def test_the_clients_reader_rejects_a_bad_length_and_a_cut_message(
    chunks: list[bytes], error: type[Exception], text: str
) -> None:
    with pytest.raises(error, match=text):
        _client_on(chunks).next_step()


def test_a_lockstep_bus_hands_out_the_steps_frames_filtered_and_logged_as_python_can_does(
    caplog: pytest.LogCaptureFixture,
) -> None:
    """:class:`hil.sil.adapters.LockstepBus` skips ``BusABC.recv``'s wrapper only when it would
    change nothing: with a filter set, or python-can's receive logging on, the wrapper runs."""
    from hil.sil.adapters import LockstepBus

    frames = tuple(CanFrame(0, can_id, bytes([can_id & 0xFF]), 2_000_000) for can_id in (1, 2, 3))
    step = encode_message(Step(0, 2_000_000, 12_000_000, frames))

    def bus_of(**kwargs: Any) -> LockstepBus:
        client = _client_on([step])
        assert client.next_step()
        return LockstepBus(client, "vehicle", **kwargs)

    plain = bus_of()
    got = [plain.recv(0) for _ in range(4)]
    assert [m.arbitration_id if m else None for m in got] == [1, 2, 3, None]
    assert got[0] is not None and got[0].channel == "vehicle" and got[0].timestamp == 0.002
    filtered = bus_of(can_filters=[{"can_id": 1, "can_mask": 0x7FF}])
    first, second = filtered.recv(0), filtered.recv(0)  # frame 2 filtered out (recv(0) gives up)
    assert first is not None and first.arbitration_id == 1 and second is None
    logged = bus_of()
    with caplog.at_level(LockstepBus.RECV_LOGGING_LEVEL, logger="can.bus"):
        assert logged.recv(0) is not None
    assert any("Received" in r.getMessage() for r in caplog.records)
    for bus in (plain, filtered, logged):
        bus.shutdown()
