"""The one entry point, ``hil``, with a module per subcommand (cantools style).

Every subcommand module offers ``add_subparser(subparsers)`` and sets ``func``.  User mistakes are
:class:`hil.errors.HilError`: printed as one ``error: ...`` line on stderr with exit code 2; the
traceback only with ``--debug`` (accepted anywhere on the command line).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
from collections.abc import Sequence
from types import FrameType

from hil.errors import HilError

__all__ = ["build_parser", "main"]

_EXIT_BAD_INPUT = 2


def build_parser() -> argparse.ArgumentParser:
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
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    from hil.commands import replay as replay_command
    from hil.commands import run as run_command
    from hil.commands import tcu as tcu_command

    run_command.add_subparser(subparsers)
    tcu_command.add_subparser(subparsers)
    replay_command.add_subparser(subparsers)
    return parser


def _terminate(signum: int, frame: FrameType | None) -> None:
    """SIGTERM ends a run like Ctrl-C does, so logs are closed cleanly."""
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    args_list = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args_list
    args_list = [a for a in args_list if a != "--debug"]
    try:
        parser = build_parser()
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
        message = " ".join(str(exc).split())
        print(f"error: {message}", file=sys.stderr)
        return _EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the output went to a pager or `head` that closed early
        with contextlib.suppress(OSError):
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the flush at exit
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
