"""The one entry point, ``hil``, with a module per subcommand (cantools style).

Every subcommand module offers ``add_subparser(subparsers)`` and sets ``func``.  User mistakes are
:class:`hil.errors.HilError`: printed as one ``error: ...`` line on stderr with exit code 2; the
traceback only with ``--debug`` (accepted anywhere on the command line, as is ``--pure-plant``).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import os
import signal
import sys
from collections.abc import Callable, Sequence
from types import FrameType
from typing import Any, TextIO

from hil.errors import HilError

__all__ = ["build_parser", "console_main", "main"]

_EXIT_BAD_INPUT = 2


_COMMANDS = {
    "run": "run",
    "tcu": "tcu",
    "replay": "replay",
    "campaign": "campaign",
    "export-fmu": "export_fmu",
    "describe": "describe",
}
"""Each subcommand and its module under :mod:`hil.commands`, in ``hil --help``'s order."""


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``hil`` parser; with ``command`` (a subcommand's name) only that subcommand's module
    is imported and registered: a process runs one command, and importing the others (the
    replayer, the FMU exporter...) was part of every start (issue 27).  Without it, or for a
    name that is not a subcommand, all of them (``hil --help``, argparse's list of choices)."""
    parser = argparse.ArgumentParser(
        prog="hil",
        description=(
            "dct-hil: a hardware-in-the-loop bench for dual-clutch transmission control units. "
            "A plant model of the car runs in virtual or real time and talks to a TCU over CAN "
            "(python-can interfaces), or to the built-in reference TCU."
        ),
        epilog="Add --debug anywhere to see the traceback of an error.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    parser.add_argument(
        "--pure-plant",
        action="store_true",
        help="step the pure-Python plant (the reference) even where the compiled plant is "
        "built (it is used by default when it was built from these sources; docs/design.md)",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    names = [command] if command in _COMMANDS else list(_COMMANDS)
    for name in names:
        module = importlib.import_module(f"hil.commands.{_COMMANDS[name]}")
        module.add_subparser(subparsers)
    return parser


def _terminate(signum: int, frame: FrameType | None) -> None:
    """SIGTERM ends a run like Ctrl-C does, so logs are closed cleanly."""
    raise KeyboardInterrupt


class _OutputGuard:
    """``sys.stdout``/``sys.stderr`` for the length of a command: output can neither change
    the exit code nor crash the command.

    A reader that went away (``hil run S.yaml | head -1``) makes the next write raise
    ``BrokenPipeError``; caught here, the stream's descriptor is pointed at ``/dev/null`` (what
    the Python documentation advises, so the flush at exit does not fail either) and the
    command carries on to its verdict.  Text that the stream's encoding cannot hold (a lone
    surrogate in a check name) is written with backslash escapes instead of raising.
    """

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream
        self.closed_pipe = False
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            with contextlib.suppress(Exception):
                reconfigure(errors="backslashreplace")

    def write(self, text: str) -> int:
        if self.closed_pipe:
            return len(text)
        try:
            return self._stream.write(text)
        except UnicodeEncodeError:
            encoding = getattr(self._stream, "encoding", None) or "utf-8"
            safe = text.encode(encoding, "backslashreplace").decode(encoding, "replace")
            return self._guarded(lambda: self._stream.write(safe))
        except BrokenPipeError:
            self._silence()
            return len(text)

    def flush(self) -> None:
        if not self.closed_pipe:
            self._guarded(self._stream.flush)

    def _guarded(self, call: Callable[[], object]) -> int:
        try:
            call()
        except BrokenPipeError:
            self._silence()
        return 0

    def _silence(self) -> None:
        self.closed_pipe = True
        with contextlib.suppress(OSError, ValueError, AttributeError, io.UnsupportedOperation):
            devnull = os.open(os.devnull, os.O_WRONLY)
            try:
                os.dup2(devnull, self._stream.fileno())
            finally:
                os.close(devnull)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


_MAX_ERROR_CHARS = 1000


def _error_line(text: str) -> str:
    """One line, only printable characters (a control sequence from a file never reaches the
    terminal), at most ``_MAX_ERROR_CHARS`` long."""
    text = " ".join(text.split())
    text = "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in text)
    return text if len(text) <= _MAX_ERROR_CHARS else text[: _MAX_ERROR_CHARS - 1] + "…"


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; the exit code is the command's verdict and nothing else (never the
    state of the pipe the output goes to)."""
    stdout, stderr = sys.stdout, sys.stderr
    sys.stdout = _OutputGuard(stdout)
    sys.stderr = _OutputGuard(stderr)
    try:
        code = _main(argv)
        with contextlib.suppress(Exception):
            sys.stdout.flush()
            sys.stderr.flush()
        return code
    finally:
        sys.stdout, sys.stderr = stdout, stderr


def console_main() -> int:
    """The ``hil`` command's process: the garbage collector held back while it starts
    (:mod:`hil.startup_gc`), the dataclasses' generated code taken from the cache of
    earlier processes (:mod:`hil.dataclass_code`), python-can imported without its MF4
    module's asammdf cost (:mod:`hil.python_can_import`; MF4 is loaded when a log asks for
    it), then :func:`main`, then what was compiled saved and the process's objects frozen for
    its exit (:func:`_freeze_for_exit`)."""
    from hil import dataclass_code, startup_gc

    startup_gc.hold()
    dataclass_code.install()
    from hil.python_can_import import import_python_can_without_mf4

    import_python_can_without_mf4()
    _choose_plant(sys.argv[1:])
    code = main()
    dataclass_code.save()
    _freeze_for_exit()
    return code


def _freeze_for_exit() -> None:
    """Take every object left out of the cyclic garbage collector's reach (:func:`gc.freeze`):
    the process ends now, and the interpreter's finalisation runs full collections over every
    object the command built (the imported packages, the run's data), 0.02-0.04 s after a
    ``hil run`` (issue 27: as much as all the scenario loading), to free memory the exit frees
    anyway.  Objects are still released by reference counting as modules are torn down, atexit
    handlers still run (logging, temporary folders); only garbage held in reference cycles is
    left to the operating system, and nothing the command writes is: its files are closed when
    it returns (the run folder by its run's ``ExitStack``).  Called in the ``hil`` process only,
    never by :func:`main`, which a library or a test may call many times in one process."""
    import gc

    gc.freeze()


#: The command that steps a plant in this process: the first without a compiled plant builds it.
_PLANT_COMMANDS = frozenset({"run"})


def _choose_plant(argv: Sequence[str]) -> None:
    """The compiled plant when it is built from the plant's sources in use, unless
    ``--pure-plant``; else the pure plant, and a command that steps it, run at a terminal,
    starts the build in the background for the next runs (:mod:`hil.compiled_plant`).
    Before any plant module the build compiles is imported, so here, first."""
    if "--pure-plant" in argv:
        return
    from hil import compiled_plant

    if compiled_plant.use_compiled_plant():
        return
    command = next((a for a in argv if not a.startswith("-")), None)
    if command in _PLANT_COMMANDS and sys.stderr.isatty():  # a person's run, not a script's
        compiled_plant.start_background_build()


def _main(argv: Sequence[str] | None) -> int:
    args_list = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args_list
    args_list = [a for a in args_list if a not in ("--debug", "--pure-plant")]
    try:
        parser = build_parser(args_list[0] if args_list else None)
        args = parser.parse_args(args_list)
        args.debug = debug
        previous = signal.signal(signal.SIGTERM, _terminate)
        try:
            return int(args.func(args))
        finally:
            signal.signal(signal.SIGTERM, previous)
    except HilError as exc:
        if debug:
            raise
        print(f"error: {_error_line(str(exc))}", file=sys.stderr)
        return _EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
