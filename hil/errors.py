"""One exception tree for the whole bench.

Every error that a user can cause (a broken DBC, a map naming a missing signal, a malformed
scenario, an unknown bus spec) is a :class:`HilError` whose message is one line naming the file or
frame and the problem.  The CLI prints ``error: <message>`` for these and exits 2; anything else is
a bug and shows its traceback only with ``--debug``.
"""

from __future__ import annotations

__all__ = [
    "BusSpecError",
    "ConfigError",
    "DbcError",
    "DescriptionError",
    "HilError",
    "MapError",
    "ScenarioError",
    "TcuError",
]


class HilError(Exception):
    """Base of every error the bench raises on purpose."""


class ConfigError(HilError):
    """A configuration file (vehicle, calibration, station) is missing or invalid."""


class DbcError(ConfigError):
    """A DBC file cannot be loaded or lacks what the bench needs."""


class MapError(ConfigError):
    """A signal map names a message or signal the DBC lacks, or cannot hold a quantity."""


class BusSpecError(ConfigError):
    """A ``NAME=INTERFACE:CHANNEL[,key=value]`` bus spec is malformed or names an unknown bus."""


class ScenarioError(ConfigError):
    """A scenario file is malformed; the message gives file, line and what is wrong."""


class DescriptionError(ConfigError):
    """A TCU description (or the PDX it names) is malformed: ``FILE: line N: key: problem``."""


class TcuError(HilError):
    """The TCU side could not run (no valid frames in time, a channel failed)."""
