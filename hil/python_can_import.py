"""python-can without its MF4 module's import-time cost, for the ``hil`` command's own process.

``import can`` imports ``can.io.mf4``, which imports asammdf when it is installed, and asammdf
imports pandas and canmatrix: 0.5-1.5 s on this project's machines, more than a whole
``hil run --no-plots`` of the smoke test needs.  Only a run that writes or replays an MF4 log
uses it.  So the CLI (and nothing else: a library or pytest user of ``hil`` gets python-can as it
is) imports python-can while asammdf is hidden, and :func:`python_can_mf4` brings MF4 back in
place the first time it is needed: it re-executes ``can.io.mf4`` in its own namespace, so the
classes python-can already handed out (``can.MF4Writer``, the writer and reader registries of
``can.Logger`` and ``can.LogReader``) find asammdf too, since their methods read the module's
globals.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from types import ModuleType

__all__ = ["import_python_can_without_mf4", "python_can_mf4"]

_hidden = False


def import_python_can_without_mf4() -> None:
    """Import python-can with asammdf hidden, unless someone imported either already."""
    global _hidden
    if "can" in sys.modules or "asammdf" in sys.modules:
        return
    sys.modules["asammdf"] = None  # type: ignore[assignment]  # makes `import asammdf` fail
    try:
        import can  # noqa: F401
    finally:
        if sys.modules.get("asammdf", 0) is None:
            del sys.modules["asammdf"]
    _hidden = True


def python_can_mf4() -> ModuleType:
    """``can.io.mf4`` with asammdf loaded, if asammdf is installed (re-executed once if hidden)."""
    global _hidden
    import can.io.mf4 as mf4

    if _hidden:
        _hidden = False
        if importlib.util.find_spec("asammdf") is not None:
            mf4 = importlib.reload(mf4)
    return mf4
