"""Reading a bus database file in any format cantools reads: DBC, AUTOSAR ARXML, KCD, SYM.

Wherever the bench accepts a DBC (a map's ``dbc:``, ``builtin:``, the TCU's databases, replay)
it accepts the others too, so a production matrix that is an AUTOSAR system description loads
unmodified.  The format is chosen by the file's content when it says (an XML root ``AUTOSAR``
or ``NetworkDefinition``, a SYM ``FormatVersion=`` line, DBC keywords), else by its suffix, so
a ``matrix.xml`` that is ARXML and a DBC without a suffix both load.

The text is read under the input limits (:func:`hil.input_files.read_input_bytes`: a regular
file, size cap) and parsed with ``strict=False``, as the DBC path always was: the bench checks
the messages a map uses itself (:func:`hil.can.codec.message_problems`) and leaves the others
out with a warning.  Every refusal is one :class:`~hil.errors.DbcError` line naming the file
and what cantools said, condensed; a file that looks like no bus database is not quoted.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path
from typing import Final

import cantools
import cantools.database

from hil.errors import DbcError
from hil.input_files import excerpt, read_input_bytes

__all__ = ["FORMATS", "detect_format", "parse_database"]

#: The formats read, by cantools' name for them, with the suffixes that name them.
FORMATS: Final[dict[str, tuple[str, ...]]] = {
    "dbc": (".dbc",),
    "arxml": (".arxml",),
    "kcd": (".kcd",),
    "sym": (".sym",),
}
_DBC_MARKS = ("VERSION", "BO_ ", "BU_", "NS_")
_XML_ROOT = re.compile(rb"<(?![?!])(?:[\w.-]+:)?([\w.-]+)")
_SYNTAX = re.compile(r'(Invalid syntax at line \d+, column \d+): "(.*)"\Z', re.S)


def detect_format(path: Path, data: bytes) -> str:
    """The cantools format of ``data`` (read from ``path``): by content, else by suffix, else
    ``dbc`` (whose parse error then says the file is not a DBC)."""
    head = data[:4096].lstrip(b"\xef\xbb\xbf \t\r\n")
    if head.startswith(b"<"):
        root = _xml_root(head)
        if root == b"AUTOSAR" or (root is None and b"autosar.org" in head):
            return "arxml"
        if root == b"NetworkDefinition":
            return "kcd"
    if re.search(rb"^\s*FormatVersion\s*=", head, re.M):
        return "sym"
    suffix = path.suffix.lower()
    for fmt, suffixes in FORMATS.items():
        if suffix in suffixes:
            return fmt
    if head.startswith(b"<"):
        return "arxml"  # XML of no known root: cantools' ARXML reader names the root it found
    return "dbc"


def _xml_root(head: bytes) -> bytes | None:
    """The local name of the first element of an XML document head (None if none seen)."""
    text = re.sub(rb"<!--.*?-->", b"", head, flags=re.S)
    match = _XML_ROOT.search(text)
    return match.group(1) if match else None


def parse_database(path: Path) -> tuple[cantools.database.can.Database, str]:
    """The cantools database in ``path`` and its format; :class:`DbcError` ``"<file>: ..."``.

    The file is read every time; a text parsed before in this process is not parsed again
    (:func:`_parsed`): ``hil run scenarios/launch_and_shift.yaml`` loads each of its two DBC
    files five times (signal maps, TCU map, cross-checks), and parsing them was the largest
    part of building its bench (issue 27).
    """
    data = read_input_bytes(path, what="bus database", error=DbcError, missing="file not found")
    fmt = detect_format(path, data)
    text = _decode(data, fmt)
    try:
        db = _parsed(text, fmt)
    except RecursionError:
        raise DbcError(f"{path}: nested too deeply to parse") from None
    except Exception as exc:  # cantools raises several types; condense them to one line
        raise DbcError(f"{path}: {_condense(exc, text, fmt)}") from None
    if not isinstance(db, cantools.database.can.Database):
        raise DbcError(f"{path}: not a CAN database")
    return db, fmt


@functools.lru_cache(maxsize=16)
def _parsed(text: str, fmt: str) -> object:
    """cantools' database of ``text``, shared by every load of the same text: nothing in the
    bench changes a cantools database or its messages once parsed (each load builds its own
    codecs from it).  A parse that fails is not cached."""
    return cantools.database.load_string(text, database_format=fmt, strict=False)


def _decode(data: bytes, fmt: str) -> str:
    """The text of the file as cantools reads it: DBC and SYM are cp1252, XML its declared
    encoding (UTF-8 unless it says otherwise)."""
    if fmt in ("dbc", "sym"):
        return data.decode("cp1252", "replace")
    declared = re.match(rb"""\s*<\?xml[^>]*encoding\s*=\s*["']([\w.-]+)["']""", data[:200])
    encoding = declared.group(1).decode("ascii") if declared else "utf-8"
    try:
        text = data.decode(encoding, "replace")
    except LookupError:
        text = data.decode("utf-8", "replace")
    # ElementTree refuses a str whose declaration names another encoding than it was decoded
    # from only for bytes; a str is fine, but a BOM would be read as text before the root
    return text.lstrip("\ufeff")


def _condense(exc: Exception, source: str, fmt: str) -> str:
    """cantools' messages look like 'DBC: "Invalid syntax at line 3, ...: "<the line>""' or
    'ARXML: "Encountered dangling reference ..."': keep the inside, and of a DBC line only a few
    characters around the error; a file that does not look like a DBC at all (``dbc:
    /etc/shadow``) is not quoted."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    for prefix in ("DBC", "ARXML", "KCD", "SYM"):
        head = f'{prefix}: "'
        if text.startswith(head) and text.endswith('"'):
            text = text[len(head) : -1]
            break
    if fmt != "dbc":
        return f"not a valid {fmt.upper()} file: {excerpt(text, 200)}"
    match = _SYNTAX.match(text)
    if match is None:
        return excerpt(text, 200)
    where, line = match.groups()
    if not any(mark in source[:4096] for mark in _DBC_MARKS):
        return f"not a DBC file ({where[0].lower()}{where[1:]})"
    before, _, after = line.partition(">>!<<")
    snippet = f'"{excerpt(before[-12:], 12)}>>!<<{excerpt(after[:12], 12)}"'
    return f"{where}: {snippet}" + ("" if after else " (unexpected end of file)")
