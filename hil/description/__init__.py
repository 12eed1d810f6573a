"""TCU descriptions: what the TCU under test declares, in the library's vocabulary.

>>> from hil.description import load_description
>>> reference = load_description("builtin:reference")
>>> [hex(d.number) for d in reference.dtcs_for("ENGINE_MSG_LOST")]
['0xc10087']

The format is ``docs/tcu-description.md``; the vocabulary is :mod:`hil.description.vocabulary`.
This package sits below :mod:`hil.scenario` and never imports the reference TCU (whose own
description is a shipped data file, ``builtin:reference``).
"""

from hil.description.codec import LayoutCodec
from hil.description.loader import BUILTIN_DESCRIPTIONS, load_description, resolve_description
from hil.description.model import Diagnostics, DidEntry, DtcEntry, FieldLayout, TcuDescription
from hil.description.vocabulary import (
    CAPABILITIES,
    DID_NAMES,
    FAULT_CLASSES,
    LIMP_HOME_KINDS,
    STATUS_FIELDS,
)

__all__ = [
    "BUILTIN_DESCRIPTIONS",
    "CAPABILITIES",
    "DID_NAMES",
    "FAULT_CLASSES",
    "LIMP_HOME_KINDS",
    "STATUS_FIELDS",
    "Diagnostics",
    "DidEntry",
    "DtcEntry",
    "FieldLayout",
    "LayoutCodec",
    "TcuDescription",
    "load_description",
    "resolve_description",
]
