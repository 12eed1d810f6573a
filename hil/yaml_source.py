"""Safe YAML with line numbers: every value remembers where it was written.

The reader of scenarios and of every configuration file :mod:`hil.config` declares (signal
maps, TCU maps, TCU descriptions, campaigns), below all of them in the layers, so a TCU
description is read without loading the scenario package; ``hil.scenario.source`` re-exports it
under its old name.

A scenario author who mistypes a key deserves ``scenario.yaml: line 17: timeline[3]: unknown key
'pedel_pct'``, not a traceback.  This module composes PyYAML's event stream (from libyaml when
PyYAML has it, else from its pure-Python parser) straight into :class:`Node` values (plain data
plus file, line and a dotted path) and offers the small set of typed accessors the scenario
parser needs.  Only the safe constructor resolves scalars, so a scenario can never construct
Python objects; aliases are refused (they add nothing a scenario needs and open the door to
exponential documents); nesting is limited, without recursion, so a file nested a million deep
is one error line; duplicate keys, which PyYAML silently collapses, are an error.

Loading is one pass over the events with a few small objects per value (no PyYAML node tree,
no per-value path string), so time and memory grow linearly and leanly with the file:
``benchmarks/bench_scenario_load.py`` measures it beside bare ``yaml.load``.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn, cast

import yaml

from hil.config_yaml import MAX_DEPTH
from hil.errors import ScenarioError
from hil.input_files import excerpt, read_input_text
from plant.input_numbers import MAX_NUMBER, MIN_NUMBER, RANGE_TEXT, number_problem

__all__ = [
    "MAX_NUMBER",
    "MIN_NUMBER",
    "Node",
    "closest",
    "excerpt",
    "load_yaml_file",
    "load_yaml_text",
    "read_scenario_text",
    "require",
]

Scalar = str | int | float | bool | None

MAX_SCENARIO_BYTES = 4 * 1024 * 1024
"""The largest scenario file read: about 110,000 timeline entries, which load in about 3.6 s
of CPU and 82 MB at the peak on the (shared) development machine, half the time and 0.3x the
memory of bare ``yaml.load`` with libyaml on the same text (``python
benchmarks/bench_scenario_load.py --fill-cap``).  Loading is linear, so the cap is what bounds
the cost of a file from anywhere; a longer drive belongs in several files or a campaign."""
# Every number in a scenario is 0 or between MIN_NUMBER and MAX_NUMBER in magnitude: ``1e300``
# seconds or Hz would overflow the integer nanoseconds they become, ``1e-300`` a period derived
# from them.  The rule is every input file's (plant.input_numbers); here it applies to each
# scalar as it is read, so the error names its line.
_PLAIN_TAGS = frozenset({"tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"})


class _Place:
    """Where a mapping or list sits: the place of its own container and its key there (the
    file's place: no container, the file name as key).  One per collection, shared by all its
    values, so no value carries a path string of its own."""

    __slots__ = ("key", "up")

    def __init__(self, up: _Place | None, key: str | int | None) -> None:
        self.up = up
        self.key = key


class Node:
    """One YAML value: ``value`` is a scalar, ``dict[str, Node]`` or ``list[Node]``.

    Lean on purpose, a scenario may hold a few hundred thousand of them: slots, and the file
    and the dotted path (``timeline[3].at_s``) are found when an error needs them, by walking
    up the places of the enclosing collections.  Not to be changed once loaded."""

    __slots__ = ("_at", "_key", "key_line", "line", "value")

    def __init__(
        self,
        value: object,
        line: int,
        at: _Place,
        key: str | int | None = None,
        key_line: int | None = None,
    ) -> None:
        self.value = value
        self.line = line
        """The line the value starts on (1-based)."""
        self.key_line = key_line
        """For a mapping value: the line of its key (where 'unknown key' errors point)."""
        self._at = at
        self._key = key

    @property
    def file(self) -> str:
        return _file_of(self._at)

    @property
    def path(self) -> str:
        """The value's dotted path from the top of the document (``""`` for the top)."""
        return _path(self._at, self._key)

    # ------------------------------------------------------------------ errors
    def fail(self, problem: str) -> NoReturn:
        """Raise a :class:`ScenarioError` naming this value's file, line and path."""
        where = f"{self.path}: " if self.path else ""
        raise ScenarioError(f"{self.file}: line {self.line}: {where}{problem}")

    # ------------------------------------------------------------------ shapes
    def mapping(self, allowed: Sequence[str] | None = None) -> dict[str, Node]:
        """This value as a mapping; with ``allowed``, any other key is an error."""
        if not isinstance(self.value, dict):
            self.fail(f"expected a mapping, got {_describe(self)}")
        if allowed is not None:
            for key, child in self.value.items():
                if key not in allowed:
                    child.fail_key(key, allowed)
        return self.value

    def sequence(self) -> list[Node]:
        if not isinstance(self.value, list):
            self.fail(f"expected a list, got {_describe(self)}")
        return self.value

    def fail_key(self, key: str, allowed: Sequence[str]) -> NoReturn:
        """Raise the error for an unknown key (this node is the key's value)."""
        hint = closest(key, allowed)
        suggestion = f" (did you mean {hint!r}?)" if hint else ""
        parent = self.path.rpartition(".")[0] if "." in self.path else ""
        line = self.key_line if self.key_line is not None else self.line
        raise ScenarioError(
            f"{self.file}: line {line}: {parent + ': ' if parent else ''}unknown key "
            f"{excerpt(key)!r}{suggestion}; expected one of {', '.join(sorted(allowed))}"
        )

    # ------------------------------------------------------------------ scalars
    @property
    def is_scalar(self) -> bool:
        return not isinstance(self.value, (dict, list))

    def string(self) -> str:
        if not isinstance(self.value, str) or not self.value.strip():
            self.fail(f"expected a non-empty string, got {_describe(self)}")
        return self.value

    def number(
        self,
        *,
        minimum: float | None = None,
        maximum: float | None = None,
        positive: bool = False,
    ) -> float:
        """A finite number (int or float, not bool) within the given bounds."""
        v = self.value
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(f"expected a number, got {_describe(self)}{quoted_number_hint(v)}")
        x = float(v)
        if not math.isfinite(x):
            self.fail(f"expected a finite number, got {v}")
        if positive and x <= 0.0:
            self.fail(f"must be greater than 0, got {_fmt(x)}")
        if minimum is not None and x < minimum:
            self.fail(f"{_fmt(x)} is below the minimum {_fmt(minimum)}")
        if maximum is not None and x > maximum:
            self.fail(f"{_fmt(x)} is above the maximum {_fmt(maximum)}")
        return x

    def integer(self, *, minimum: int | None = None, maximum: int | None = None) -> int:
        v = self.value
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(f"expected a whole number, got {_describe(self)}")
        if minimum is not None and v < minimum:
            self.fail(f"{v} is below the minimum {minimum}")
        if maximum is not None and v > maximum:
            self.fail(f"{v} is above the maximum {maximum}")
        return v

    def boolean(self) -> bool:
        if not isinstance(self.value, bool):
            self.fail(f"expected true or false, got {_describe(self)}")
        return self.value

    def choice(self, options: Sequence[str], what: str = "known name") -> str:
        if not isinstance(self.value, str) or self.value not in options:
            hint = closest(str(self.value), options)
            suggestion = f" (did you mean {hint!r}?)" if hint else ""
            if len(options) <= 12:
                self.fail(f"{_describe(self)} is not one of {', '.join(options)}{suggestion}")
            self.fail(f"{_describe(self)} is not a {what}{suggestion}")
        return self.value

    def plain(self) -> object:
        """The value with every Node unwrapped (for echoing into records)."""
        if isinstance(self.value, dict):
            return {k: v.plain() for k, v in self.value.items()}
        if isinstance(self.value, list):
            return [v.plain() for v in self.value]
        return self.value

    def items(self) -> Iterator[tuple[str, Node]]:
        return iter(self.mapping().items())

    def replaced(self, value: object) -> Node:
        """A node at this one's place holding ``value`` instead (a map's ``extends:`` merges
        the base's buses into the extending file's ``buses:``; each child keeps its own file)."""
        return Node(value, self.line, self._at, self._key, self.key_line)


def require(mapping: Mapping[str, Node], key: str, owner: Node) -> Node:
    """``mapping[key]``; a missing key fails at ``owner`` (the mapping's node) with its line."""
    if key not in mapping:
        owner.fail(f"missing required key {key!r}")
    return mapping[key]


def load_yaml_file(path: Path) -> Node:
    """Read and compose ``path``; any problem is a one-line :class:`ScenarioError`.

    Only a regular file of at most :data:`~hil.input_files.MAX_INPUT_BYTES` is read (see
    :mod:`hil.input_files`)."""
    return load_yaml_text(read_scenario_text(path), str(path))


def read_scenario_text(path: Path) -> str:
    """The text of scenario file ``path``, read under the input limits."""
    return read_input_text(path, what="scenario", error=ScenarioError, limit=MAX_SCENARIO_BYTES)


def load_yaml_text(text: str, file: str, *, libyaml: bool = True, what: str = "scenario") -> Node:
    """Compose YAML ``text`` (named ``file`` in errors) into a :class:`Node` tree.

    ``what`` names the kind of file in the few errors about the file as a whole (``one signal
    map per file``); signal maps, TCU maps and descriptions are read here too (:mod:`hil.config`).

    The events come from libyaml (PyYAML's C parser) when it is installed and ``libyaml`` is
    true, else from PyYAML's pure-Python parser; one composer (:class:`_Composer`) turns either
    stream into the tree and holds the guards, so both paths accept the same files and refuse
    them with the same lines.  Whatever libyaml itself refuses is parsed again by the pure
    parser, which decides: it accepts what libyaml does not (a lone-surrogate escape such as
    ``"\\udc80"``) and words the syntax errors the bench has always printed."""
    bad = _NON_PRINTABLE.search(text)  # what PyYAML's reader refuses, checked once for both
    if bad is not None:
        line = text.count("\n", 0, bad.start()) + 1
        raise ScenarioError(
            f"{file}: line {line}: the character #x{ord(bad.group()):04x} is not allowed in YAML"
        )
    if libyaml and _LIBYAML is not None:
        try:
            return _Composer(file, what).compose(yaml.parse(text, Loader=_LIBYAML))
        except (yaml.YAMLError, ValueError):  # libyaml's refusal: the pure parser decides
            pass
    try:
        return _Composer(file, what).compose(yaml.parse(text, Loader=yaml.SafeLoader))
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else 1
        problem = exc.problem or exc.context or "malformed YAML"
        raise ScenarioError(f"{file}: line {line}: invalid YAML: {problem}") from None
    except yaml.reader.ReaderError as exc:
        raise _reader_error(exc, text, file) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{file}: line 1: invalid YAML: {excerpt(str(exc))}") from None


ALIAS_PROBLEM = "YAML aliases (*name) are not supported; write the value out"
_LIBYAML: type[yaml.CSafeLoader] | None = getattr(yaml, "CSafeLoader", None)
_NON_PRINTABLE = yaml.reader.Reader.NON_PRINTABLE
_MERGE_TAG = "tag:yaml.org,2002:merge"
_SCALAR_EVENT = yaml.ScalarEvent
_MAPPING_START = yaml.MappingStartEvent
_SEQUENCE_START = yaml.SequenceStartEvent
_ALIAS_EVENT = yaml.AliasEvent
_COLLECTION_END = (yaml.MappingEndEvent, yaml.SequenceEndEvent)
_SAFE = yaml.constructor.SafeConstructor
_PLAIN_SCALARS: dict[str, Any] = {
    f"tag:yaml.org,2002:{name}": getattr(_SAFE, f"construct_yaml_{name}")
    for name in ("null", "bool", "int", "float", "str")
}
"""The safe constructor's own functions for the scalars a scenario holds, called directly
(what ``construct_object`` would call for these tags, without its bookkeeping per value)."""


class _Open:
    """A mapping or list being filled while its events arrive."""

    __slots__ = ("is_mapping", "items", "key", "key_line", "place")

    def __init__(self, items: dict[str, Node] | list[Node], place: _Place) -> None:
        self.items = items
        self.is_mapping = isinstance(items, dict)
        self.place = place
        self.key: str | None = None
        """In a mapping: the key whose value comes next (None: a key comes next)."""
        self.key_line = 0


class _Composer:
    """PyYAML events -> :class:`Node` tree, in one pass and without recursion.

    It keeps PyYAML's composer's rules and the bench's guards, in the order the recursive
    composer and the former tree converter applied them:

    * in the order the events come, anywhere in the file: an alias refused where it is
      written, a value nested deeper than :data:`~hil.config_yaml.MAX_DEPTH` refused (one
      line, however deep the file goes on: nothing here recurses), an anchor defined twice in a
      document refused (PyYAML's "second occurrence");
    * then an empty file, then a second document;
    * then the first problem of the document's values: a tag (other than plain mapping/list),
      a merge key, a key that is not a name, a key given twice, a scalar the safe constructor
      does not make into a string, number, boolean or null, a number out of range.  Once one
      is found nothing more is built, but the events are still read to the end for the
      problems that come before it.
    """

    def __init__(self, file: str, what: str = "scenario") -> None:
        self.file = file
        self.what = what
        self.top = _Place(None, file)
        self.resolver = yaml.resolver.Resolver()
        self.constructor = _SAFE()
        self.scratch = yaml.ScalarNode("", "")
        """The one node handed to the constructor functions of :data:`_PLAIN_SCALARS`."""
        self.names: dict[tuple[str, str | None, bool], str] = {}
        """The keys met so far, by their event's text, tag and plainness: each checked and
        kept once (a timeline repeats ``at_s`` in every entry)."""
        self.root: Node | None = None

    def compose(self, events: Iterable[Any]) -> Node:
        """The document of ``events`` (PyYAML event objects, from either parser)."""
        file = self.file
        stack: list[_Open | None] = []  # the open collections (None: not built)
        anchors: dict[str, int] = {}
        documents = 0
        second_line = 0
        last_line = 0
        problem: ScenarioError | None = None
        for event in events:
            kind = event.__class__
            if kind in _COLLECTION_END:
                stack.pop()
                continue
            if (
                kind is not _SCALAR_EVENT
                and kind is not _MAPPING_START
                and kind is not _SEQUENCE_START
                and kind is not _ALIAS_EVENT
            ):
                if kind is yaml.DocumentStartEvent:
                    documents += 1
                elif kind is yaml.DocumentEndEvent:
                    anchors = {}  # an anchor is known within its document
                continue
            line = event.start_mark.line + 1
            if line == last_line:  # one int per line, shared by the values written on it
                line = last_line
            last_line = line
            if kind is _ALIAS_EVENT:
                raise ScenarioError(f"{file}: line {line}: {ALIAS_PROBLEM}")
            if len(stack) >= MAX_DEPTH:
                raise ScenarioError(f"{file}: line {line}: nested deeper than {MAX_DEPTH} levels")
            anchor = event.anchor
            if anchor is not None:
                if anchor in anchors:
                    raise ScenarioError(f"{file}: line {line}: invalid YAML: second occurrence")
                anchors[anchor] = line
            opened: _Open | None = None
            if documents == 1 and problem is None:
                try:
                    opened = self._add(event, line, stack[-1] if stack else None)
                except ScenarioError as exc:
                    problem = exc
            elif documents > 1 and not second_line:
                second_line = line
            if kind is not _SCALAR_EVENT:
                stack.append(opened)
        if documents == 0:
            raise ScenarioError(f"{file}: line 1: the file is empty")
        if second_line:
            raise ScenarioError(
                f"{file}: line {second_line}: one {self.what} per file (found a second '---')"
            )
        if problem is not None:
            raise problem
        assert self.root is not None
        return self.root

    def _add(self, event: Any, line: int, into: _Open | None) -> _Open | None:
        """Build the value that ``event`` starts inside ``into`` (None: the document); the
        new collection to fill, if it starts one."""
        key: str | int | None = None
        key_line: int | None = None
        if into is None:
            at = self.top
        elif not into.is_mapping:
            at, key = into.place, len(into.items)
        elif into.key is None:
            self._key(event, line, into)
            return None
        else:
            at, key, key_line = into.place, into.key, into.key_line
            into.key = None
        opened: _Open | None = None
        if event.__class__ is _SCALAR_EVENT:
            node = Node(self._scalar(event, line, at, key), line, at, key, key_line)
        else:
            tag = event.tag
            if tag is not None and tag != "!" and tag not in _PLAIN_TAGS:
                raise ScenarioError(
                    f"{self.file}: line {line}: {_prefix(at, key)}the tag {tag!r} "
                    f"is not allowed ({self.what}s allow plain YAML values only)"
                )
            items: dict[str, Node] | list[Node] = {} if event.__class__ is _MAPPING_START else []
            node = Node(items, line, at, key, key_line)
            opened = _Open(items, _Place(at, key))
        if into is None:
            self.root = node
        elif isinstance(key, str):
            cast(dict[str, Node], into.items)[key] = node
        else:
            cast(list[Node], into.items).append(node)
        return opened

    def _key(self, event: Any, line: int, mapping: _Open) -> None:
        """Take ``event`` as the next key of ``mapping``: a name, not given before."""
        scalar = event.__class__ is _SCALAR_EVENT
        seen = (event.value, event.tag, event.implicit[0]) if scalar else None
        key = self.names.get(seen) if seen is not None else None
        if key is None:  # a key not met before in this file: the full checks
            key = self._new_key(event, line, mapping)
            if seen is not None:
                self.names[seen] = key
        items = cast(dict[str, Node], mapping.items)
        if key in items:
            raise ScenarioError(
                f"{self.file}: line {line}: {_prefix(mapping.place.up, mapping.place.key)}"
                f"duplicate key {key!r} (first given on line {items[key].line})"
            )
        mapping.key = key
        mapping.key_line = line

    def _new_key(self, event: Any, line: int, mapping: _Open) -> str:
        up, at_key = mapping.place.up, mapping.place.key  # a key's errors name the mapping
        assert up is not None
        tag = event.tag
        scalar = event.__class__ is _SCALAR_EVENT
        if scalar and (tag is None or tag == "!"):
            tag = self.resolver.resolve(yaml.ScalarNode, event.value, event.implicit)
        if tag == _MERGE_TAG:
            raise ScenarioError(
                f"{self.file}: line {line}: merge keys (<<) are not supported in {self.what}s"
            )
        if not scalar:
            raise ScenarioError(
                f"{self.file}: line {line}: {_prefix(up, at_key)}expected a plain value here"
            )
        key = self._scalar(event, line, up, at_key)
        if not isinstance(key, str):
            raise ScenarioError(
                f"{self.file}: line {line}: {_prefix(up, at_key)}keys must be names, got {key!r}"
            )
        return key

    def _scalar(self, event: Any, line: int, at: _Place, key: str | int | None) -> Scalar:
        """The value of scalar ``event`` (at ``key`` in the collection at ``at``) through the
        safe constructor only, as a string, number, boolean or null in range."""
        text = event.value
        tag = event.tag
        if tag is None or tag == "!":
            tag = self.resolver.resolve(yaml.ScalarNode, text, event.implicit)
        construct = _PLAIN_SCALARS.get(tag)
        try:
            if construct is not None:
                self.scratch.value = text
                value = construct(self.constructor, self.scratch)
            else:  # any other tag: the constructor's own dispatch (and its refusal)
                node = yaml.ScalarNode(tag, text, event.start_mark, event.end_mark, event.style)
                value = self.constructor.construct_object(node, deep=True)
        except yaml.constructor.ConstructorError as exc:
            problem = (exc.problem or "unsupported value").split("\n")[0]
            raise ScenarioError(
                f"{self.file}: line {line}: {_prefix(at, key)}{problem} "
                f"({self.what}s allow plain YAML values only)"
            ) from None
        except ValueError:  # an integer of thousands of digits (Python's conversion limit)
            self._out_of_range(text, line, at, key)
        if not isinstance(value, (str, int, float, bool)) and value is not None:
            raise ScenarioError(
                f"{self.file}: line {line}: {_prefix(at, key)}unsupported value "
                f"{excerpt(text)!r} (use numbers, strings, true/false, lists and mappings)"
            )
        finite = isinstance(value, int) or (isinstance(value, float) and math.isfinite(value))
        if finite and number_problem(value) is not None:  # NaN, inf: number() refuses them
            self._out_of_range(text, line, at, key)
        return value

    def _out_of_range(self, text: str, line: int, at: _Place, key: str | int | None) -> NoReturn:
        raise ScenarioError(
            f"{self.file}: line {line}: {_prefix(at, key)}the number {excerpt(text)} is out of "
            f"range ({RANGE_TEXT})"
        )


def _file_of(at: _Place) -> str:
    while at.up is not None:
        at = at.up
    return str(at.key)


def _path(at: _Place | None, key: str | int | None) -> str:
    """The dotted path of the value at ``key`` in the collection at ``at``."""
    keys: list[str | int] = []
    while at is not None and at.up is not None:
        if key is not None:
            keys.append(key)
        key, at = at.key, at.up
    path = ""
    for k in reversed(keys):
        path = f"{path}[{k}]" if isinstance(k, int) else (f"{path}.{k}" if path else k)
    return path


def _prefix(at: _Place | None, key: str | int | None) -> str:
    path = _path(at, key)
    return f"{path}: " if path else ""


def _describe(node: Node) -> str:
    v = node.value
    if isinstance(v, dict):
        return "a mapping"
    if isinstance(v, list):
        return "a list"
    if v is None:
        return "nothing (null)"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        if not node.path:  # the whole document is one string: not a file the user wrote as
            return "a string (is this a YAML file of the right kind?)"  # one; never quote it
        return repr(excerpt(v))
    return _fmt(float(v)) if isinstance(v, float) else str(v)


def _reader_error(exc: yaml.reader.ReaderError, text: str, file: str) -> ScenarioError:
    line = text.count("\n", 0, exc.position) + 1
    what = f"#x{exc.character:04x}" if isinstance(exc.character, int) else "byte"
    return ScenarioError(f"{file}: line {line}: the character {what} is not allowed in YAML")


def _fmt(x: float) -> str:
    return f"{x:g}"


def closest(word: str, options: Sequence[str]) -> str | None:
    """The known name closest to ``word`` (None: none is close): the hint of every error
    about an unknown key or name."""
    matches = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return matches[0] if matches else None


def quoted_number_hint(value: object) -> str:
    """The hint for text that reads as a number: PyYAML's float needs a '.' and a signed
    exponent, so an unquoted 1.0e3 (or a quoted number) arrives as text; '' otherwise."""
    if not isinstance(value, str):
        return ""
    try:
        float(value)
    except ValueError:
        return ""
    return (
        " (write it without quotes; YAML reads an exponent as a number only "
        "with a '.' and a sign: 1.0e+3, not 1e3 or 1.0e3)"
    )
