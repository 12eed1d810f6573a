"""A co-simulation FMU that exchanges scalars (FMI 2.0 or 3.0): the plant FMU and the
signal-level TCU FMU start, feed and end it the same way, so it is written once.

:class:`ScalarSlave` instantiates the FMU through FMPy (one line naming the FMU and ``what``
it is when that fails), gives its typed getters and setters by kind (looked up once, not per
call), runs initialization and, at the end, terminates and frees it without raising.  The
kinds follow the model description's variable types: FMI 2.0 ``Real``/``Integer``/``Boolean``
and FMI 3.0 ``Float64``/``Float32``/``Int32``/``Boolean`` (an ``Enumeration`` as an integer).
A Float32 variable is read and written with ``getFloat32``/``setFloat32``: FMI 3.0 has no
implicit conversion, so the Float64 accessors on it are an error.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import Any

from .archive import FmuArchive, FmuError

__all__ = ["KINDS", "ScalarSlave"]

_NS = 1_000_000_000

KINDS: dict[str, str] = {
    "Real": "real",
    "Float64": "real",
    "Float32": "real32",
    "Integer": "int",
    "Int32": "int",
    "Enumeration": "int",
    "Boolean": "bool",
}
"""Model-description variable type -> the kind of accessor that carries it."""

Call = Callable[..., Any]
"""The owner's chokepoint: ``call(function_name, fn, *args)`` (:func:`hil.fmi.slave.call_fmu`)."""


class ScalarSlave:
    """One instance of a scalar co-simulation FMU (FMPy's FMU2Slave or FMU3Slave)."""

    def __init__(self, archive: FmuArchive, instance_name: str, what: str) -> None:
        self.fmi3 = archive.fmi_version.startswith("3")
        kwargs = {
            "guid": archive.model.guid,
            "unzipDirectory": str(archive.unzip_dir),
            "modelIdentifier": archive.identifier,
            "instanceName": instance_name,
        }
        try:
            if self.fmi3:
                from fmpy.fmi3 import FMU3Slave

                fmu: Any = FMU3Slave(**kwargs)
            else:
                from fmpy.fmi2 import FMU2Slave

                fmu = FMU2Slave(**kwargs)
            fmu.instantiate()
        except Exception as exc:
            raise FmuError(f"{archive.path}: the {what} cannot be instantiated ({exc})") from None
        self.fmu: Any = fmu
        if self.fmi3:
            self.get: dict[str, Call] = {
                "real": fmu.getFloat64,
                "real32": fmu.getFloat32,
                "int": fmu.getInt32,
                "bool": fmu.getBoolean,
            }
            self.set: dict[str, Call] = {
                "real": fmu.setFloat64,
                "real32": fmu.setFloat32,
                "int": fmu.setInt32,
                "bool": fmu.setBoolean,
            }
        else:
            self.get = {"real": fmu.getReal, "int": fmu.getInteger, "bool": fmu.getBoolean}
            self.set = {"real": fmu.setReal, "int": fmu.setInteger, "bool": fmu.setBoolean}

    def initialize(self, call: Call, start_ns: int) -> None:
        """Initialization mode at ``start_ns`` (entered and left), through ``call``."""
        fmu = self.fmu
        if self.fmi3:
            call("fmi3EnterInitializationMode", fmu.enterInitializationMode, None, start_ns / _NS)
        else:
            call("fmi2SetupExperiment", fmu.setupExperiment, None, start_ns / _NS)
            call("fmi2EnterInitializationMode", fmu.enterInitializationMode)
        call("ExitInitializationMode", fmu.exitInitializationMode)

    def free(self) -> None:
        """Terminate (when it can) and free the instance; never raises, runs once."""
        fmu = self.fmu
        self.fmu = None
        if fmu is not None:
            with contextlib.suppress(Exception):
                fmu.terminate()
            with contextlib.suppress(Exception):
                fmu.freeInstance()
