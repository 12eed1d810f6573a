"""The code :mod:`dataclasses` generates, compiled once per text and kept between ``hil`` processes.

The frozen dataclasses of ``hil`` and ``plant`` are the project's style for configuration and
records, and building them is the largest part of importing the bench (issue 27): on Python
3.11 the decorator writes each class's methods (``__init__``, ``__repr__``, ``__eq__``,
``__hash__``, ``__setattr__``, ``__delattr__``) as source text and compiles every one with
``exec``, 0.3-0.5 ms a class, 0.05-0.08 s of the 0.2 s that ``hil run`` spent before its first
step on about 150 classes.  The text depends only on the class (its fields, defaults and
options), so its compiled code can be kept as Python keeps a module's in a ``.pyc``: in the
``hil`` process (:func:`hil.cli.console_main`, first, before anything that defines a dataclass
is imported) :func:`install` gives :mod:`dataclasses` an ``exec`` that looks each text up in a
cache of code objects and compiles only a text it has not seen, and :func:`save` (when the
command is done) adds what it compiled to the cache file.

Nothing about the classes changes: the same text compiled with the same flags (none inherited,
the interpreter's optimisation level) is the same code object; only the compiling is skipped.
The file is ``marshal`` data (the format of ``.pyc`` files), one per interpreter (its cache tag
and bytecode magic number) and optimisation level, under ``$XDG_CACHE_HOME/dct-hil/`` beside the
compiled plant's builds; the key of a text is its BLAKE2b digest.  A file that cannot be read
(missing, truncated, another format) is an empty cache; one that cannot be written is not
written; the cache is rewritten whole (a temporary file renamed into place, so two processes
ending together leave one of their files, never a mix), and keeps at most
:data:`MAX_ENTRIES` texts (beyond, only those the last process used).  A library or test user
of ``hil`` is not affected: only the ``hil`` command installs it.
"""

from __future__ import annotations

import builtins
import dataclasses
import hashlib
import importlib.util
import marshal
import os
import sys
from pathlib import Path
from types import CodeType
from typing import Any

__all__ = ["MAX_ENTRIES", "CodeCache", "cache_file", "install", "installed", "save"]

MAX_ENTRIES = 5_000
"""Texts kept in the cache file (a ``hil run`` uses about 850; 5,000 are about 4 MB, read in a
few milliseconds)."""

_FORMAT = 2


def cache_file() -> Path:
    """This interpreter's cache file (RuntimeError without a home folder, as the compiled
    plant's cache)."""
    from hil.compiled_plant import cache_root

    magic = importlib.util.MAGIC_NUMBER.hex()
    name = f"{sys.implementation.cache_tag}-{magic}-O{sys.flags.optimize}.marshal"
    return cache_root().parent / "dataclass-code" / name


class CodeCache:
    """Code objects by the digest of their source text, read from and saved to one file.

    The file maps each digest to its code object's own marshal bytes, unmarshalled when the
    text is met: reading the file costs little for the entries a command does not use (the
    file holds what every command and every version of the sources compiled), and a command
    pays for its own entries only (about 15 us each against 60-70 us to compile)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.blobs = _read(path)
        """Marshal bytes of each cached code object, by digest."""
        self.new: dict[bytes, bytes] = {}
        """What this process compiled, for :meth:`save`."""
        self.used: set[bytes] = set()
        self.found = 0
        """Texts found in the cache."""
        self.compiled = 0
        """Texts compiled (not found in the cache)."""

    def exec(self, source: Any, globals: dict[str, Any] | None = None, locals: Any = None) -> None:
        """``exec(source, globals, locals)``, a source text compiled only when not cached."""
        if not isinstance(source, str):
            builtins.exec(source, globals, locals)
            return
        key = hashlib.blake2b(source.encode("utf-8", "surrogatepass"), digest_size=16).digest()
        code = self._cached(key)
        if code is None:
            code = compile(source, "<string>", "exec", dont_inherit=True)
            self.blobs[key] = self.new[key] = marshal.dumps(code)
            self.compiled += 1
        else:
            self.found += 1
        self.used.add(key)
        builtins.exec(code, globals, locals)

    def _cached(self, key: bytes) -> CodeType | None:
        blob = self.blobs.get(key)
        if blob is None:
            return None
        try:
            code = marshal.loads(blob)
        except (EOFError, ValueError, TypeError):
            return None
        return code if isinstance(code, CodeType) else None

    def save(self) -> None:
        """Write the cache if this process compiled anything: the file's entries (as another
        process may have saved them meanwhile) and this process's; beyond
        :data:`MAX_ENTRIES`, only the ones this process used."""
        if not self.new:
            return
        import tempfile

        blobs = _read(self.path)
        blobs.update(self.new)
        if len(blobs) > MAX_ENTRIES:
            blobs = {key: self.blobs[key] for key in self.used if key in self.blobs}
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd, temporary = tempfile.mkstemp(dir=self.path.parent, prefix=".tmp-")
            try:
                with os.fdopen(fd, "wb") as out:
                    marshal.dump((_FORMAT, blobs), out)
                os.replace(temporary, self.path)
            except BaseException:
                Path(temporary).unlink(missing_ok=True)
                raise
        except OSError:
            return  # a cache that cannot be written is only a slower next start
        self.new = {}


def _read(path: Path) -> dict[bytes, bytes]:
    try:
        with open(path, "rb") as file:
            data = marshal.load(file)
    except (OSError, EOFError, ValueError, TypeError):
        return {}
    if not (isinstance(data, tuple) and len(data) == 2 and data[0] == _FORMAT):
        return {}
    blobs = data[1]
    if not isinstance(blobs, dict):
        return {}
    return {k: v for k, v in blobs.items() if isinstance(k, bytes) and isinstance(v, bytes)}


_installed: CodeCache | None = None


def install() -> CodeCache | None:
    """Give :mod:`dataclasses` the cached ``exec`` (once per process; None without a home
    folder for the cache)."""
    global _installed
    if _installed is None:
        try:
            path = cache_file()
        except RuntimeError:
            return None
        _installed = CodeCache(path)
        # the name the decorator runs its generated text with (a global of the module, so its
        # own binding comes before the builtin)
        dataclasses.exec = _installed.exec  # type: ignore[attr-defined]
    return _installed


def installed() -> CodeCache | None:
    """The cache this process installed, if any."""
    return _installed


def save() -> None:
    """Save what this process compiled (nothing when nothing is installed or new)."""
    if _installed is not None:
        _installed.save()
