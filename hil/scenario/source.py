"""Safe YAML with line numbers: every value remembers where it was written.

A scenario author who mistypes a key deserves ``scenario.yaml: line 17: timeline[3]: unknown key
'pedel_pct'``, not a traceback.  PyYAML's composer already knows each node's line; this module
turns its node tree into :class:`Node` values (plain data plus file, line and a dotted path) and
offers the small set of typed accessors the scenario parser needs.  Only the safe constructor
resolves scalars, so a scenario can never construct Python objects; aliases are refused (they add
nothing a scenario needs and open the door to exponential documents); duplicate keys, which
PyYAML silently collapses, are an error.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import NoReturn

import yaml

from hil.config_yaml import GuardedSafeLoader, YamlShapeError
from hil.errors import ScenarioError
from hil.input_files import excerpt, read_input_text

__all__ = ["Node", "excerpt", "load_yaml_file", "load_yaml_text", "read_scenario_text"]

Scalar = str | int | float | bool | None

MAX_SCENARIO_BYTES = 4 * 1024 * 1024
"""The largest scenario file read: about 120,000 timeline entries.  Loading is linear in the
file's size but not lean (40,000 entries, 1.3 MB: about 11 s and 210 MB on the development
machine), so the cap is what bounds time and memory; a longer drive belongs in several files or
a campaign."""
MAX_NUMBER = 1e15
MIN_NUMBER = 1e-15
"""Every number in a scenario is 0 or between these in magnitude: ``1e300`` seconds or Hz
would overflow the integer nanoseconds they become, ``1e-300`` a period derived from them."""
_PLAIN_TAGS = frozenset({"tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"})


@dataclass(frozen=True)
class Node:
    """One YAML value: ``value`` is a scalar, ``dict[str, Node]`` or ``list[Node]``."""

    value: object
    file: str
    line: int
    path: str
    key_line: int | None = None
    """For a mapping value: the line of its key (where 'unknown key' errors point)."""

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
        hint = _closest(key, allowed)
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
            extra = ""
            if isinstance(v, str):
                try:
                    float(v)
                    extra = " (write it without quotes; YAML needs a '.' in 1.0e3)"
                except ValueError:
                    pass
            self.fail(f"expected a number, got {_describe(self)}{extra}")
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
            hint = _closest(str(self.value), options)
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


def load_yaml_file(path: Path) -> Node:
    """Read and compose ``path``; any problem is a one-line :class:`ScenarioError`.

    Only a regular file of at most :data:`~hil.input_files.MAX_INPUT_BYTES` is read (see
    :mod:`hil.input_files`)."""
    return load_yaml_text(read_scenario_text(path), str(path))


def read_scenario_text(path: Path) -> str:
    """The text of scenario file ``path``, read under the input limits."""
    return read_input_text(path, what="scenario", error=ScenarioError, limit=MAX_SCENARIO_BYTES)


class _ScenarioYamlLoader(GuardedSafeLoader):
    """The guarded loader (no aliases, nesting at most :data:`hil.config_yaml.MAX_DEPTH`), worded
    for scenarios."""

    alias_problem = "YAML aliases (*name) are not supported in scenarios; write the value out"


def load_yaml_text(text: str, file: str) -> Node:
    """Compose YAML ``text`` (named ``file`` in errors) into a :class:`Node` tree."""
    try:
        loader = _ScenarioYamlLoader(text)
    except yaml.reader.ReaderError as exc:  # checked up front: NUL and other control bytes
        raise _reader_error(exc, text, file) from None
    try:
        documents: list[yaml.Node] = []
        while loader.check_node():
            node = loader.get_node()
            if node is not None:
                documents.append(node)
    except YamlShapeError as exc:
        line = exc.problem_mark.line + 1 if exc.problem_mark is not None else 1
        raise ScenarioError(f"{file}: line {line}: {exc.problem}") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else 1
        problem = exc.problem or exc.context or "malformed YAML"
        raise ScenarioError(f"{file}: line {line}: invalid YAML: {problem}") from None
    except yaml.reader.ReaderError as exc:
        raise _reader_error(exc, text, file) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{file}: line 1: invalid YAML: {excerpt(str(exc))}") from None
    except RecursionError:  # a safety net behind MAX_DEPTH
        raise ScenarioError(f"{file}: line 1: nested too deeply") from None
    finally:
        loader.dispose()
    if not documents:
        raise ScenarioError(f"{file}: line 1: the file is empty")
    if len(documents) > 1:
        line = documents[1].start_mark.line + 1
        raise ScenarioError(f"{file}: line {line}: one scenario per file (found a second '---')")
    return _Converter(file).convert(documents[0], "")


class _Converter:
    """Node tree -> :class:`Node` values, scalars through PyYAML's safe constructor only."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.constructor = yaml.constructor.SafeConstructor()

    def convert(self, node: yaml.Node, path: str) -> Node:
        line = node.start_mark.line + 1
        if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)) and node.tag not in _PLAIN_TAGS:
            raise ScenarioError(
                f"{self.file}: line {line}: {path + ': ' if path else ''}the tag {node.tag!r} "
                "is not allowed (scenarios allow plain YAML values only)"
            )
        if isinstance(node, yaml.MappingNode):
            out: dict[str, Node] = {}
            for key_node, value_node in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    raise ScenarioError(
                        f"{self.file}: line {key_node.start_mark.line + 1}: merge keys (<<) are "
                        "not supported in scenarios"
                    )
                key = self._scalar(key_node, path)
                if not isinstance(key, str):
                    raise ScenarioError(
                        f"{self.file}: line {key_node.start_mark.line + 1}: "
                        f"{path + ': ' if path else ''}keys must be names, got {key!r}"
                    )
                if key in out:
                    raise ScenarioError(
                        f"{self.file}: line {key_node.start_mark.line + 1}: "
                        f"{path + ': ' if path else ''}duplicate key {key!r} "
                        f"(first given on line {out[key].line})"
                    )
                child_path = f"{path}.{key}" if path else key
                child = self.convert(value_node, child_path)
                out[key] = replace(child, key_line=key_node.start_mark.line + 1)
            return Node(out, self.file, line, path)
        if isinstance(node, yaml.SequenceNode):
            items = [self.convert(v, f"{path}[{i}]") for i, v in enumerate(node.value)]
            return Node(items, self.file, line, path)
        return Node(self._scalar(node, path), self.file, line, path)

    def _scalar(self, node: yaml.Node, path: str) -> Scalar:
        if not isinstance(node, yaml.ScalarNode):
            raise ScenarioError(
                f"{self.file}: line {node.start_mark.line + 1}: "
                f"{path + ': ' if path else ''}expected a plain value here"
            )
        try:
            value = self.constructor.construct_object(node, deep=True)
        except yaml.constructor.ConstructorError as exc:
            problem = (exc.problem or "unsupported value").split("\n")[0]
            raise ScenarioError(
                f"{self.file}: line {node.start_mark.line + 1}: "
                f"{path + ': ' if path else ''}{problem} (scenarios allow plain YAML values only)"
            ) from None
        except ValueError:  # an integer of thousands of digits (Python's conversion limit)
            self._out_of_range(node, path)
        if not isinstance(value, (str, int, float, bool)) and value is not None:
            raise ScenarioError(
                f"{self.file}: line {node.start_mark.line + 1}: "
                f"{path + ': ' if path else ''}unsupported value {excerpt(node.value)!r} "
                "(use numbers, strings, true/false, lists and mappings)"
            )
        if isinstance(value, int) and not isinstance(value, bool):
            if not -MAX_NUMBER <= value <= MAX_NUMBER:
                self._out_of_range(node, path)
        elif isinstance(value, float) and math.isfinite(value):
            magnitude = abs(value)
            if magnitude > MAX_NUMBER or 0.0 < magnitude < MIN_NUMBER:
                self._out_of_range(node, path)
        return value

    def _out_of_range(self, node: yaml.Node, path: str) -> NoReturn:
        raise ScenarioError(
            f"{self.file}: line {node.start_mark.line + 1}: {path + ': ' if path else ''}"
            f"the number {excerpt(str(node.value))} is out of range (a scenario's numbers lie "
            f"between {MIN_NUMBER:g} and {MAX_NUMBER:g} in magnitude, or are 0)"
        )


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


def _closest(word: str, options: Sequence[str]) -> str | None:
    matches = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return matches[0] if matches else None
