"""The CAN layer: DBC codec, E2E protection, receive supervision, channels, scheduling.

Pure logic (codec, E2E, supervision, event log, scheduler) never touches a bus; only
:mod:`hil.can.channels` opens python-can buses (and :mod:`hil.can.event_spool` writes the
event list to a file).
"""

from hil.can.channels import BusSpec, default_bus_specs, format_bus_spec, open_bus, parse_bus_spec
from hil.can.codec import BusDatabase, MessageCodec
from hil.can.e2e import E2EConfig, E2EMessageSpec, crc8_sae_j1850, get_profile, register_profile
from hil.can.event_log import EventLog
from hil.can.event_spool import EventSpool
from hil.can.scheduler import PeriodicMessage, PeriodicScheduler, spread_offsets, zero_offsets
from hil.can.supervision import BusReceiver, MessageSupervisor, RxReason, SupervisionEvent

__all__ = [
    "BusDatabase",
    "BusReceiver",
    "BusSpec",
    "E2EConfig",
    "E2EMessageSpec",
    "EventLog",
    "EventSpool",
    "MessageCodec",
    "MessageSupervisor",
    "PeriodicMessage",
    "PeriodicScheduler",
    "RxReason",
    "SupervisionEvent",
    "crc8_sae_j1850",
    "default_bus_specs",
    "format_bus_spec",
    "get_profile",
    "open_bus",
    "parse_bus_spec",
    "register_profile",
    "spread_offsets",
    "zero_offsets",
]
