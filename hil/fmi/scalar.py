"""A co-simulation FMU that exchanges scalars (FMI 2.0 or 3.0): the plant FMU and the
signal-level TCU FMU start, feed and end it the same way, so it is written once.

:class:`ScalarSlave` instantiates the FMU through FMPy (one line naming the FMU and ``what``
it is when that fails), gives its typed getters and setters by kind (looked up once, not per
call), runs initialization and, at the end, terminates and frees it without raising.  A
variable is read and written with the accessors of its own type (:func:`kind_of`): FMI 2.0
``Real``/``Integer``/``Boolean`` (an ``Enumeration`` as an ``Integer``), FMI 3.0
``Float64``/``Float32``, the eight integer types and ``Boolean`` (an ``Enumeration`` as an
``Int64``, as the standard says).  FMI 3.0 has no implicit conversion: ``getFloat64`` on a
Float32 variable, or ``getInt32`` on an enumeration, is an error of the FMU.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import Any

from .archive import FmuArchive, FmuError

__all__ = ["INTEGER_KINDS", "ScalarSlave", "kind_of"]

_NS = 1_000_000_000

_FMI2_KINDS = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean"}
_FMI3_INTEGERS = ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")
_FMI3_KINDS = {
    "Float64": "Float64",
    "Float32": "Float32",
    **{name: name for name in _FMI3_INTEGERS},
    "Enumeration": "Int64",
    "Boolean": "Boolean",
}
INTEGER_KINDS = frozenset({"Integer", *_FMI3_INTEGERS})
"""Kinds whose accessors carry integers (the others: floats, and ``Boolean``)."""


def kind_of(fmi3: bool, variable_type: str) -> str | None:
    """The kind of accessor that carries a variable of ``variable_type`` (the FMI type name of
    the ``get``/``set`` pair: ``Real``, ``Float32``, ``UInt8``, ...; an enumeration is an
    ``Integer`` in FMI 2.0 and an ``Int64`` in FMI 3.0), None for one that is not a number."""
    return (_FMI3_KINDS if fmi3 else _FMI2_KINDS).get(variable_type)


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
        kinds = set((_FMI3_KINDS if self.fmi3 else _FMI2_KINDS).values())
        self.get: dict[str, Call] = {kind: getattr(fmu, "get" + kind) for kind in kinds}
        """The typed getter of each kind (``getFloat64``, ``getInteger``, ...)."""
        self.set: dict[str, Call] = {kind: getattr(fmu, "set" + kind) for kind in kinds}
        """The typed setter of each kind."""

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
