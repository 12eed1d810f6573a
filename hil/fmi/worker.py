"""One LS-BUS Network FMU in a process of its own: ``python -m hil.fmi.worker RFD WFD``.

An FMU is native code; one that crashes (a segmentation fault, an abort) inside the bench's
process would take the run and its folder with it.  :class:`RemoteDriver` runs the
:class:`~hil.fmi.driver.LsBusDriver` here instead, one request per communication point over a
pair of pipes (length-prefixed pickles between the bench and the child it started: nothing
else ever writes to them), so a crash is an end of file the bench turns into one line and a
kept, marked run folder.  The child's stdout and stderr go to /dev/null (an FMU that prints
cannot corrupt the protocol).  A point that takes longer than ``timeout_s`` of wall time (an
FMU that hangs) ends the run the same way.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .archive import BusTerminal, FmuArchive, FmuError
from .driver import LsBusDriver, PointResult
from .slave import FmuAbort, Slave

__all__ = ["RemoteDriver", "main"]

_NS = 1_000_000_000
_HEAD = struct.Struct("<I")
_ROOT = Path(__file__).resolve().parents[2]


def _read_exact(fd: int, n: int, deadline: float | None) -> bytes:
    chunks: list[bytes] = []
    while n:
        if deadline is not None:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                raise TimeoutError
        chunk = os.read(fd, n)
        if not chunk:
            raise EOFError
        chunks.append(chunk)
        n -= len(chunk)
    return b"".join(chunks)


def _write(fd: int, obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(_HEAD.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view) :]


def _read(fd: int, deadline: float | None = None) -> Any:
    (n,) = _HEAD.unpack(_read_exact(fd, _HEAD.size, deadline))
    return pickle.loads(_read_exact(fd, n, deadline))


class RemoteDriver:
    """The :class:`LsBusDriver` interface, run by a worker process."""

    def __init__(
        self,
        archive: FmuArchive,
        instance_name: str,
        terminals: Sequence[BusTerminal],
        *,
        timeout_s: float = 60.0,
    ) -> None:
        self.archive = archive
        self.timeout_s = timeout_s
        self.now_ns = 0
        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(filter(None, (str(_ROOT), env.get("PYTHONPATH"))))
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "hil.fmi.worker", str(to_child_r), str(from_child_w)],
                pass_fds=(to_child_r, from_child_w),
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                env=env,
            )
        finally:
            os.close(to_child_r)
            os.close(from_child_w)
        self._w = to_child_w
        self._r = from_child_r
        self._closed = False
        request = (str(archive.path), str(archive.unzip_dir), instance_name, tuple(terminals))
        try:
            self._ask("open", request)
        except FmuAbort as exc:  # before the run: bad input, not a run to keep
            self.free()
            raise FmuError(str(exc)) from None
        except BaseException:
            self.free()
            raise

    def _ask(self, op: str, args: Any) -> Any:
        try:
            _write(self._w, (op, args))
            reply = _read(self._r, time.monotonic() + self.timeout_s)
        except TimeoutError:
            self._kill()
            raise FmuAbort(
                f"FMU {self.archive.path.name} did not finish the point at "
                f"t = {self.now_ns / _NS:.3f} s within {self.timeout_s:g} s of wall time",
                self.now_ns,
            ) from None
        except (EOFError, BrokenPipeError, OSError):
            raise FmuAbort(self._crash_line(), self.now_ns) from None
        kind = reply[0]
        if kind == "ok":
            return reply[1]
        if kind == "error":
            raise FmuError(reply[1])
        raise FmuAbort(reply[1], reply[2])

    def _crash_line(self) -> str:
        try:
            code = self._proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self._kill()
            code = None
        name = self.archive.path.name
        at = f"t = {self.now_ns / _NS:.3f} s"
        if code is not None and code < 0:
            with contextlib.suppress(ValueError):
                return f"FMU {name} crashed at {at} ({signal.Signals(-code).name})"
        return f"FMU {name} ended its process at {at} (exit code {code})"

    def _kill(self) -> None:
        with contextlib.suppress(OSError):
            self._proc.kill()
        with contextlib.suppress(subprocess.TimeoutExpired):
            self._proc.wait(timeout=5)

    def start(self, now_ns: int, rx: Sequence[bytes]) -> PointResult:
        self.now_ns = now_ns
        result: PointResult = self._ask("start", (now_ns, tuple(rx)))
        return result

    def point(self, now_ns: int, rx: Sequence[bytes]) -> PointResult:
        self.now_ns = now_ns
        result: PointResult = self._ask("point", (now_ns, tuple(rx)))
        return result

    def free(self) -> None:
        """Free the instance and end the worker (idempotent, never raises)."""
        if self._closed:
            return
        self._closed = True
        if self._proc.poll() is None:
            with contextlib.suppress(Exception):
                _write(self._w, ("free", None))
                _read(self._r, time.monotonic() + 10)
        for fd in (self._w, self._r):
            with contextlib.suppress(OSError):
                os.close(fd)
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._kill()


def _serve(rfd: int, wfd: int) -> None:
    from fmpy import read_model_description

    driver: LsBusDriver | None = None
    while True:
        try:
            op, args = _read(rfd)
        except EOFError:
            return
        try:
            if op == "open":
                path, unzip, name, terminals = args
                model = read_model_description(str(Path(unzip) / "modelDescription.xml"))
                archive = FmuArchive(
                    path=Path(path), model=model, unzip_dir=Path(unzip), variables={}
                )
                driver = LsBusDriver(Slave(archive, name), terminals)
                _write(wfd, ("ok", None))
            elif op == "free":
                if driver is not None:
                    driver.free()
                _write(wfd, ("ok", None))
                return
            else:
                assert driver is not None
                result = driver.start(*args) if op == "start" else driver.point(*args)
                _write(wfd, ("ok", result))
        except FmuAbort as exc:
            _write(wfd, ("abort", str(exc), exc.time_ns))
        except FmuError as exc:
            _write(wfd, ("error", str(exc)))


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    _serve(int(args[0]), int(args[1]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
