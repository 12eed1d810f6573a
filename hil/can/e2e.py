"""End-to-end protection of CAN payloads: CRC and alive counter, by named profile.

A protected message carries an 8-bit CRC signal and an alive-counter signal (found by the name
patterns of :class:`E2EConfig`) and a data ID (a DBC message attribute).  The default profile,
``crc8_sae_j1850``, is the AUTOSAR profile 1/2 style used by the default DBCs:

* CRC-8 SAE J1850 (poly 0x1D, init 0xFF, final XOR 0xFF: AUTOSAR ``Crc_CalculateCRC8``) over
  ``[data_id & 0xFF, data_id >> 8]`` followed by every payload byte except the CRC byte;
* a 4-bit alive counter counting 0..14 and wrapping (15 is reserved).

Profiles live in a small registry (:func:`register_profile`, :func:`get_profile`) so another
scheme (for example a VW-style CRC-8 poly 0x2F with per-counter magic bytes) can be added later
without touching the codec or the supervision: both only call ``compute`` and ``check``.  The
profile modules are written against :mod:`hil.can.e2e_base` (the types, the protocol, the CRC
helpers) and export their profiles as ``PROFILES``; this module imports them and registers them,
so imports flow one way (base <- profiles <- e2e).
"""

from __future__ import annotations

import string
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from hil.can.e2e_base import (
    Bytes,
    Crc8SaeJ1850Profile,
    CrcFunction,
    E2EMessageSpec,
    E2EProfile,
    crc8_sae_j1850,
    crc_of,
    make_crc8_table,
    table_crc8,
)
from hil.can.profiles_autosar import PROFILES as _AUTOSAR_PROFILES
from hil.can.profiles_autosar_header import PROFILES as _AUTOSAR_HEADER_PROFILES
from hil.can.profiles_vw import PROFILES as _VW_PROFILES

__all__ = [
    "DEFAULT_PROFILE",
    "NO_PROFILE",
    "Bytes",
    "Crc8SaeJ1850Profile",
    "CrcFunction",
    "E2EConfig",
    "E2EMessageSpec",
    "E2EProfile",
    "crc8_sae_j1850",
    "crc_of",
    "expand_pattern",
    "get_profile",
    "known_profiles",
    "make_crc8_table",
    "register_profile",
    "table_crc8",
]


Patterns = str | tuple[str, ...]

#: Profile name that switches protection off for a bus or a message.
NO_PROFILE = "none"


@dataclass(frozen=True)
class E2EConfig:
    """How to find protected messages in a DBC: a map's ``e2e:`` block (top, bus or message).

    ``crc_signal`` and ``counter_signal`` are :meth:`str.format` patterns with a ``{message}``
    field, or tuples of them (the first that names a signal of the message wins; real matrices
    mix ``{message}_CRC``, ``CHECKSUM``, ``{message}_Chksum`` ...).  A message with both signals
    is protected by ``profile``; a message with a counter and no CRC signal is *counter-only*
    (its alive counter is supervised, counting through the counter signal's whole range).
    Profile ``none`` switches protection off.  The data ID is ``data_id`` when the map gives one
    (message level), else the DBC message attribute named ``data_id_attribute``.  Profiles that
    mix a per-counter "magic" byte into the CRC (VW's, AUTOSAR P02) read the 16 bytes from
    ``data_id_list`` (map) or the string attribute named ``data_id_list_attribute`` (hex).
    """

    profile: str = "crc8_sae_j1850"
    crc_signal: Patterns = "{message}_CRC"
    counter_signal: Patterns = "{message}_Counter"
    data_id_attribute: str = "DataID"
    data_id_list_attribute: str = "DataIDList"
    data_id: int | None = None
    data_id_list: tuple[int, ...] = ()
    explicit: frozenset[str] = frozenset()
    """The keys a map's bus or message ``e2e:`` block set (through :meth:`merged`): where the
    database gives E2E settings of its own (an ARXML's profile and data IDs), those win over the
    database's.  A map's top-level block is the default for the messages the database does not
    protect (:meth:`as_default`)."""

    def is_set(self, key: str) -> bool:
        """Whether a map's bus or message block gave ``key``."""
        return key in self.explicit

    def as_default(self) -> E2EConfig:
        """This configuration as a default: none of its keys wins over a database's E2E."""
        return replace(self, explicit=frozenset())

    @property
    def crc_patterns(self) -> tuple[str, ...]:
        return (self.crc_signal,) if isinstance(self.crc_signal, str) else self.crc_signal

    @property
    def counter_patterns(self) -> tuple[str, ...]:
        return (
            (self.counter_signal,) if isinstance(self.counter_signal, str) else self.counter_signal
        )

    def merged(self, overrides: Mapping[str, Any]) -> E2EConfig:
        """This configuration with the keys of ``overrides`` (already checked) replaced."""
        if not overrides:
            return self
        return replace(self, **dict(overrides), explicit=self.explicit | frozenset(overrides))


def expand_pattern(pattern: str, message: str) -> str:
    """``pattern`` with each ``{message}`` replaced by ``message``: the one expander of E2E
    signal name patterns (the map's check and the codec's lookup both use it).

    Only the plain field ``{message}`` is known (``{{`` and ``}}`` are literal braces).
    ``str.format`` would obey anything else -- ``{message.nope}`` raises AttributeError,
    ``{message:10000000000}`` asks for 10 GB -- so anything else is a ValueError naming the
    field.
    """
    out = []
    try:
        parts = list(string.Formatter().parse(pattern))
    except ValueError as exc:  # a single '{' or '}'
        raise ValueError(str(exc)) from None
    for literal, field_name, spec, conversion in parts:
        out.append(literal)
        if field_name is None:
            continue
        if field_name != "message" or spec or conversion:
            shown = (
                field_name + (f"!{conversion}" if conversion else "") + (f":{spec}" if spec else "")
            )
            shown = shown if len(shown) <= 40 else shown[:40] + "..."
            raise ValueError(f"unknown field {{{shown}}}")
        out.append(message)
    return "".join(out)


_PROFILES: dict[str, E2EProfile] = {}

DEFAULT_PROFILE: E2EProfile = Crc8SaeJ1850Profile()


def register_profile(profile: E2EProfile) -> None:
    """Make ``profile`` available under ``profile.name`` (replacing one of the same name)."""
    _PROFILES[profile.name] = profile


def known_profiles() -> tuple[str, ...]:
    """Names of the registered profiles, sorted."""
    return tuple(sorted(_PROFILES))


def get_profile(name: str) -> E2EProfile:
    """The registered profile ``name``; ``KeyError`` with the known names if there is none."""
    try:
        return _PROFILES[name]
    except KeyError:
        raise KeyError(
            f"E2E profile {name!r} is not known (known: {', '.join(known_profiles())})"
        ) from None


# The registry: the default first, then the profile modules' own, in a fixed order (a later one
# of the same name would replace an earlier one).
for _profile in (DEFAULT_PROFILE, *_AUTOSAR_PROFILES, *_AUTOSAR_HEADER_PROFILES, *_VW_PROFILES):
    register_profile(_profile)
