"""UDS (ISO 14229) on ISO-TP (ISO 15765-2), on an injected clock: the protocol layer.

Used by the bench's tester (:mod:`hil.uds.tester`) and by the reference TCU's server
(:mod:`hil.tcu.uds_server`); it imports neither.  ISO-TP is can-isotp's, the request and
response codecs are udsoncan's service classes (never udsoncan's blocking Client, which waits
on the wall clock), and every timer reads the clock it is given, so the same code runs in
virtual time and in real time.
"""

from hil.uds.addressing import DEFAULT_ADDRESSING, UdsAddressing
from hil.uds.transport import ClockTimer, IsoTpLink

__all__ = [
    "DEFAULT_ADDRESSING",
    "ClockTimer",
    "IsoTpLink",
    "UdsAddressing",
]
