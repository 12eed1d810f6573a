"""An FMI 3.0 co-simulation instance through FMPy, with one chokepoint for every call.

Every call into the FMU's code goes through :meth:`Slave.call`: a status of discard, error or
fatal (FMPy's ``FMICallException``) becomes an :class:`FmuAbort` of one line naming the FMU,
the function, the status, the bench time and the FMU's last warning or error message, which
the runner turns into a kept, marked run folder (exit 2), as for a lock-step TCU that fails.
"""

from __future__ import annotations

import contextlib
from collections import deque
from collections.abc import Callable
from typing import Any, TypeVar

from hil.errors import TcuError

from .archive import FmuArchive, FmuError

__all__ = ["FmuAbort", "Slave"]

_NS = 1_000_000_000
_STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")


def call_fmu(
    who: str, now_ns: int, fn: Callable[..., T], *args: Any, tail: Callable[[], str] = str
) -> T:
    """``fn(*args)`` (an FMPy call), a failing status turned into an :class:`FmuAbort` that
    names ``who``, the function, its status and the bench time (``tail()`` adds to it)."""
    from fmpy.fmi1 import FMICallException

    try:
        return fn(*args)
    except FMICallException as exc:
        status = _STATUS[exc.status] if 0 <= exc.status < len(_STATUS) else str(exc.status)
        raise FmuAbort(
            f"{who}: {exc.function} returned {status} at t = {now_ns / _NS:.3f} s{tail()}",
            now_ns,
        ) from None
T = TypeVar("T")


class FmuAbort(TcuError):
    """An FMU failed mid-run; the run ends at ``time_ns`` with this one line."""

    def __init__(self, message: str, time_ns: int) -> None:
        super().__init__(message)
        self.time_ns = time_ns


class Slave:
    """One instance of an FMI 3.0 co-simulation FMU in event mode (FMPy's FMU3Slave)."""

    def __init__(self, archive: FmuArchive, instance_name: str) -> None:
        from fmpy.fmi3 import FMU3Slave

        self.archive = archive
        self.name = instance_name
        self.now_ns = 0
        self._messages: deque[str] = deque(maxlen=1)
        self._fmu: Any = None
        try:
            fmu = FMU3Slave(
                guid=archive.model.guid,
                unzipDirectory=str(archive.unzip_dir),
                modelIdentifier=archive.identifier,
                instanceName=instance_name,
            )
        except Exception as exc:  # ctypes cannot load the library, a symbol is missing
            raise FmuError(f"{archive.path}: its binary cannot be loaded ({exc})") from None
        try:
            fmu.instantiate(
                loggingOn=True,
                eventModeUsed=True,
                earlyReturnAllowed=False,
                logMessage=self._log,
            )
        except Exception:
            raise FmuError(
                f"{archive.path}: fmi3InstantiateCoSimulation failed{self._last()}"
            ) from None
        self._fmu = fmu

    def _log(self, env: object, status: int, category: bytes, message: bytes) -> None:
        if status >= 1:  # warning and worse: the line an abort quotes
            text = message.decode("utf-8", "replace") if message else ""
            self._messages.append(" ".join(text.split())[:200])

    def _last(self) -> str:
        return f" ({self._messages[-1]})" if self._messages else ""

    def call(self, function: str, fn: Callable[..., T], *args: Any) -> T:
        """``fn(*args)``, a failing status turned into an :class:`FmuAbort`."""
        return call_fmu(f"FMU {self.archive.path.name}", self.now_ns, fn, *args, tail=self._last)

    @property
    def fmu(self) -> Any:
        return self._fmu

    def free(self) -> None:
        """Terminate (when it can) and free the instance; never raises."""
        fmu = self._fmu
        self._fmu = None
        if fmu is None:
            return
        with contextlib.suppress(Exception):
            fmu.terminate()
        with contextlib.suppress(Exception):
            fmu.freeInstance()
