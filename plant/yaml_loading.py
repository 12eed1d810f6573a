"""A PyYAML safe loader's documents read with libyaml's parser: the same data, the same errors.

The vehicle file (:mod:`plant.loader`) and hil's configuration files (``hil.config_yaml``: the
TCU calibration and others) are read by ``yaml.SafeLoader`` subclasses that add guards (a key
given twice, numbers out of range, aliases, deep nesting) in their composer and constructors.
PyYAML's pure-Python scanner and parser take most of such a load: 15-20 ms for the shipped
vehicle file or calibration, the largest part of loading a scenario's bench (issue 27), where
libyaml (PyYAML's C parser, present when PyYAML was built with it) gives the same events in
about 1 ms.  :func:`load` feeds libyaml's events to the loader's own Python composer and
constructors, so every guard and constructor of the loader applies as before; only the events
come from C.  Whatever that raises (libyaml's refusal of the text, a guard's error, anything),
the text is read again by the pure-Python loader, which decides: a file the bench refuses gets
exactly the error it always got, worded by the same code.  Text with a character PyYAML's
reader refuses goes straight to the pure loader (libyaml accepts some of them).

Kept as Python in the compiled plant (``hil.compiled_plant.PYTHON_MODULES``): its loader class
derives from PyYAML's C parser type.
"""

from __future__ import annotations

from typing import Any

import yaml

__all__ = ["load", "on_libyaml"]

_NON_PRINTABLE = yaml.reader.Reader.NON_PRINTABLE


def load(text: str, loader: type[yaml.SafeLoader]) -> Any:
    """``yaml.load(text, Loader=loader)``, its events parsed by libyaml when PyYAML has it."""
    fast = on_libyaml(loader)
    if fast is not None and _NON_PRINTABLE.search(text) is None:
        try:
            return yaml.load(text, Loader=fast)  # a SafeLoader's constructors only
        except Exception:  # whatever it was, the pure loader below raises what the file raises
            pass
    return yaml.load(text, Loader=loader)


_BUILT: dict[type[yaml.SafeLoader], type[yaml.SafeLoader] | None] = {}


def on_libyaml(loader: type[yaml.SafeLoader]) -> type[yaml.SafeLoader] | None:
    """``loader`` with libyaml's parser for its events, None without libyaml.

    The class takes its events (``get_event``, ``peek_event``, ``check_event``) from PyYAML's
    ``CParser`` and everything else from ``loader``: its composer (``get_single_node`` and the
    ``compose_*`` methods, so an override such as a depth guard runs), its constructors and its
    resolver, as PyYAML's own ``CSafeLoader`` takes them from ``SafeConstructor`` and
    ``Resolver``.  Built once per loader class."""
    if loader not in _BUILT:
        _BUILT[loader] = _built_on_libyaml(loader)
    return _BUILT[loader]


def _built_on_libyaml(loader: type[yaml.SafeLoader]) -> type[yaml.SafeLoader] | None:
    cyaml = getattr(yaml, "cyaml", None)
    cparser = getattr(cyaml, "CParser", None) if getattr(yaml, "__with_libyaml__", False) else None
    if cparser is None:
        return None

    def __init__(self: Any, stream: str) -> None:
        cparser.__init__(self, stream)
        yaml.composer.Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        yaml.resolver.Resolver.__init__(self)

    namespace = {
        "__init__": __init__,
        "__doc__": f"{loader.__name__} on libyaml's parser (plant.yaml_loading).",
        "__module__": loader.__module__,
        # the composer's, not CParser's own (which composes in C, past the loader's guards)
        "check_node": loader.check_node,
        "get_node": loader.get_node,
        "get_single_node": loader.get_single_node,
    }
    fast: type[yaml.SafeLoader] = type(f"{loader.__name__}OnLibyaml", (cparser, loader), namespace)
    return fast
