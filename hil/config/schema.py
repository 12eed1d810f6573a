"""One small schema mechanism for the bench's configuration files, with one error style.

Each file kind (signal map, TCU map, their E2E blocks and diagnostics addressing, ...) declares
its keys once, as data: a :class:`Table` of :class:`Key` (name, kind of value, required or
default, allowed values, range, a doc string) and the few :class:`Rule` that tie keys together.
Reading a file checks its :class:`~hil.yaml_source.Node` tree against the table, and the
documentation's key reference is generated from the same tables (``tools/docs_site.py``), so a
key the reader accepts is a key the manual lists.

Every problem is one line, ``FILE: line N: path.to.key: problem``: the nodes keep the file, the
line and the dotted path of every value (:mod:`hil.yaml_source`), an unknown key gets the closest
known one as a hint, and a value is quoted as it was written.  Why not a library: jsonschema and
pydantic validate plain data and lose the lines; strictyaml keeps them but parses its own
restricted YAML (no flow mappings, which every map uses for ``{input: x, safe: 0}``) and words
its errors over several lines; :mod:`hil.yaml_source` already holds the input guards (aliases,
depth, duplicate keys, number range) for libyaml and pure PyYAML alike.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, NoReturn

from hil.errors import ConfigError, ScenarioError
from hil.yaml_source import Node, closest

__all__ = [
    "Choice",
    "Either",
    "Flag",
    "Integer",
    "Key",
    "Kind",
    "Label",
    "ListOf",
    "MapOf",
    "Null",
    "Number",
    "Off",
    "Raw",
    "Rule",
    "Scalar",
    "Section",
    "Table",
    "Text",
    "Where",
    "errors_as",
    "walk",
]


@dataclass(frozen=True)
class Where:
    """Where a value was written: what an error names (``FILE: line N: path: problem``)."""

    file: str
    line: int
    path: str

    @staticmethod
    def of(node: Node) -> Where:
        """Where ``node`` is named: its key's line in a mapping (an entry's name), else its
        own line."""
        line = node.key_line if node.key_line is not None else node.line
        return Where(node.file, line, node.path)

    def below(self, key: str) -> Where:
        """A place named by a key under this one (for an entry the file does not spell out,
        such as a signal a DBC check names): same line, longer path."""
        return Where(self.file, self.line, f"{self.path}.{key}" if self.path else key)

    def text(self, problem: str) -> str:
        where = f"{self.path}: " if self.path else ""
        return f"{self.file}: line {self.line}: {where}{problem}"

    def fail(self, problem: str, error: type[ConfigError] = ScenarioError) -> NoReturn:
        """Raise ``error`` (by default the nodes' class, which :func:`errors_as` turns into the
        file kind's)."""
        raise error(self.text(problem))


@contextmanager
def errors_as(error: type[ConfigError]) -> Iterator[None]:
    """Raise the schema's and the YAML reader's errors (:class:`ScenarioError`, the nodes'
    class) as ``error``, the file kind's own class, with the same one line."""
    try:
        yield
    except ScenarioError as exc:
        if isinstance(exc, error):
            raise
        raise error(str(exc)) from None


class Kind:
    """A kind of value: reads a node (raising its one-line error) and says what it accepts."""

    shape = "scalar"
    """What the node must be for :class:`Either` to try this kind: scalar, mapping or list."""

    def read(self, node: Node) -> Any:
        raise NotImplementedError

    def describe(self) -> str:
        raise NotImplementedError

    def children(self) -> Iterator[tuple[str, Kind]]:
        """The kinds nested in this one with the path suffix they are written at."""
        return iter(())


@dataclass(frozen=True)
class Text(Kind):
    """A non-empty string; ``identifier``: a Python identifier (a name a check refers to)."""

    what: str = "a name"
    identifier: bool = False

    def read(self, node: Node) -> str:
        value = node.string()
        if self.identifier and not value.isidentifier():
            node.fail(f"{value!r} must be an identifier (letters, digits, _)")
        return value

    def describe(self) -> str:
        return self.what


@dataclass(frozen=True)
class Label(Kind):
    """A name written as a string or a whole number (a DBC value-table name may be ``0``)."""

    what: str = "a name"

    def read(self, node: Node) -> str:
        v = node.value
        if isinstance(v, bool) or not isinstance(v, (str, int)) or str(v).strip() == "":
            node.fail(f"expected {self.what}, got {node.plain()!r}")
        return str(v)

    def describe(self) -> str:
        return self.what


@dataclass(frozen=True)
class Number(Kind):
    """A number (an integer is taken as a float); the bounds and the unit also show in the
    generated reference."""

    minimum: float | None = None
    maximum: float | None = None
    positive: bool = False
    unit: str = ""

    def read(self, node: Node) -> float:
        return node.number(minimum=self.minimum, maximum=self.maximum, positive=self.positive)

    def describe(self) -> str:
        parts = ["number"]
        if self.unit:
            parts.append(f"({self.unit})")
        if self.positive:
            parts.append("> 0")
        if self.minimum is not None:
            parts.append(f">= {self.minimum:g}")
        if self.maximum is not None:
            parts.append(f"<= {self.maximum:g}")
        return " ".join(parts)


@dataclass(frozen=True)
class Integer(Kind):
    """A whole number; ``text``: also written as text in any base Python reads (``"0x7E1"``)."""

    minimum: int | None = None
    maximum: int | None = None
    text: bool = False
    unit: str = ""

    def read(self, node: Node) -> int:
        if self.text and isinstance(node.value, str):
            try:
                value = int(node.value, 0)
            except ValueError:
                node.fail(f"expected a whole number such as 0x7E1, got {node.plain()!r}")
            if self.minimum is not None and value < self.minimum:
                node.fail(f"{node.value} is below the minimum {self.minimum}")
            if self.maximum is not None and value > self.maximum:
                node.fail(f"{node.value} is above the maximum {self.maximum}")
            return value
        return node.integer(minimum=self.minimum, maximum=self.maximum)

    def describe(self) -> str:
        span = ""
        if self.minimum is not None and self.maximum is not None:
            span = f" {self.minimum}..{self.maximum}"
        unit = f" ({self.unit})" if self.unit else ""
        return f"whole number{span}{unit}" + (" (or text such as 0x7E1)" if self.text else "")


@dataclass(frozen=True)
class Flag(Kind):
    """``true`` or ``false``: a YAML boolean (a 1 or the text ``"true"`` is refused)."""

    def read(self, node: Node) -> bool:
        return node.boolean()

    def describe(self) -> str:
        return "true or false"


@dataclass(frozen=True)
class Choice(Kind):
    """One of a fixed set of values (names get the closest one as a hint)."""

    options: tuple[str | int, ...]

    def read(self, node: Node) -> Any:
        if all(isinstance(o, str) for o in self.options):
            return node.choice([str(o) for o in self.options])
        if node.value not in self.options or isinstance(node.value, bool):
            listed = ", ".join(str(o) for o in self.options)
            node.fail(f"{node.plain()!r} is not supported (expected {listed})")
        return node.value

    def describe(self) -> str:
        return "one of " + ", ".join(f"`{o}`" for o in self.options)


@dataclass(frozen=True)
class Raw(Kind):
    """Any value, handed on as its node (a campaign's ``set:`` writes it into a scenario,
    whose own loader checks it)."""

    @property
    def shape(self) -> str:  # type: ignore[override]
        return "any"

    def read(self, node: Node) -> Node:
        return node

    def describe(self) -> str:
        return "any value"


@dataclass(frozen=True)
class Scalar(Kind):
    """A number, a string or true/false, as written (an integer stays an integer)."""

    def read(self, node: Node) -> str | int | float | bool:
        v = node.value
        if not isinstance(v, (str, int, float, bool)):
            node.fail("expected a number, a string or true/false")
        return v

    def describe(self) -> str:
        return "number, string or true/false"


@dataclass(frozen=True)
class Null(Kind):
    """Nothing (YAML null): with :class:`Either`, a value that may be written as nothing
    (``s3_ms: null``: no S3 timeout), which is not the same as leaving the key out."""

    def read(self, node: Node) -> None:
        if node.value is not None:
            node.fail(f"expected nothing (null), got {node.plain()!r}")

    def describe(self) -> str:
        return "null"


@dataclass(frozen=True)
class Off(Kind):
    """The words that switch a feature off: ``none``, ``off``, ``false`` or null."""

    words: tuple[str, ...] = ("none", "off")

    def read(self, node: Node) -> None:
        v = node.value
        if v is None or v is False or (isinstance(v, str) and v.lower() in self.words):
            return None
        node.fail(f"expected {' or '.join(self.words)} here, got {node.plain()!r}")

    def describe(self) -> str:
        return "/".join(f"`{w}`" for w in self.words)


@dataclass(frozen=True)
class ListOf(Kind):
    """A list whose every item is one ``item`` kind, at least ``min_items`` long."""

    item: Kind
    min_items: int = 1
    unique: Callable[[Any], str] | None = None
    """Items must differ; the function shows an item in the error (``X given twice``)."""

    shape = "list"

    def read(self, node: Node) -> tuple[Any, ...]:
        items = node.sequence()
        if len(items) < self.min_items:
            node.fail(f"expected a list of at least {self.min_items} ({self.item.describe()})")
        values = tuple(self.item.read(item) for item in items)
        if self.unique is not None:
            first: dict[tuple[type, Any], Node] = {}
            for value, item in zip(values, items, strict=True):
                seen = (type(value), value)  # true is not 1, though Python says they are equal
                if seen in first:
                    item.fail(
                        f"{self.unique(value)} given twice (first on line {first[seen].line})"
                    )
                first[seen] = item
        return values

    def describe(self) -> str:
        return f"list of {self.item.describe()}"

    def children(self) -> Iterator[tuple[str, Kind]]:
        yield "[i]", self.item


@dataclass(frozen=True)
class MapOf(Kind):
    """A mapping whose keys the file names (buses, messages, signals) to values of one kind;
    ``names``: the keys allowed (None: any name)."""

    value: Kind
    name: str = "NAME"
    min_items: int = 0
    names: tuple[str, ...] | Callable[[], tuple[str, ...]] | None = None
    """The names allowed, or a function giving them when a file is read (names a package
    above the configuration layer knows, looked up without importing it here)."""

    shape = "mapping"

    def allowed(self) -> tuple[str, ...] | None:
        return self.names() if callable(self.names) else self.names

    def read(self, node: Node) -> Section:
        items = node.mapping(self.allowed())
        if len(items) < self.min_items:
            node.fail(f"expected a mapping of {self.name} to {self.value.describe()}, got none")
        return Section(node, {k: self.value.read(v) for k, v in items.items()})

    def describe(self) -> str:
        names = self.allowed()
        which = f" ({', '.join(f'`{n}`' for n in names)})" if names else ""
        return f"mapping of {self.name}{which} to {self.value.describe()}"

    def children(self) -> Iterator[tuple[str, Kind]]:
        yield f".{self.name}", self.value


@dataclass(frozen=True)
class Key:
    """One key of a :class:`Table`.  ``refused``: known here but not allowed, and why (the
    E2E block's ``data_id`` above the message level)."""

    name: str
    kind: Kind
    doc: str
    required: bool = False
    default: Any = None
    refused: str | None = None
    nullable: bool = False
    """A null value (``send:`` with nothing under it) is taken as the key left out."""
    missing: str | None = None
    """The error for a required key left out (default: ``missing required key 'K'``)."""


@dataclass(frozen=True)
class Rule:
    """A condition tying keys of one table together: ``check(section)`` returns where to point
    (a key of the section, a node inside it, None: the mapping) and the problem, or None when
    the section is sound."""

    doc: str
    check: Callable[[Section], tuple[str | Node | None, str] | None]
    early: bool = False
    """Checked on which keys are given, before any value is read (the check may only ask
    :meth:`Section.given`): a file that says two exclusive things is told that first."""


@dataclass(frozen=True)
class Table(Kind):
    """A mapping of fixed keys: the schema of one level of a file."""

    name: str
    keys: tuple[Key, ...]
    doc: str = ""
    rules: tuple[Rule, ...] = ()
    by_name: Mapping[str, Key] = field(init=False, repr=False, compare=False)

    shape = "mapping"

    def __post_init__(self) -> None:
        object.__setattr__(self, "by_name", {k.name: k for k in self.keys})

    def read(self, node: Node) -> Section:
        given = node.mapping(tuple(self.by_name))
        early = [rule for rule in self.rules if rule.early]
        if early:  # the keys it needs are there, then what is given together
            for key in self.keys:
                if key.required and key.name not in given:
                    node.fail(key.missing or f"missing required key {key.name!r}")
            for rule in early:
                self._apply(rule, Section(node, {}))
        values: dict[str, Any] = {}
        for key in self.keys:
            child = given.get(key.name)
            if child is not None and key.nullable and child.value is None:
                child = None
            if child is None:
                if key.required:
                    node.fail(key.missing or f"missing required key {key.name!r}")
                values[key.name] = key.default
                continue
            if key.refused is not None:
                child.fail(key.refused)
            values[key.name] = key.kind.read(child)
        section = Section(node, values)
        for rule in self.rules:
            if not rule.early:
                self._apply(rule, section)
        return section

    @staticmethod
    def _apply(rule: Rule, section: Section) -> None:
        found = rule.check(section)
        if found is not None:
            at, problem = found
            if isinstance(at, str):
                at = section.at(at)
            (at if at is not None else section.node).fail(problem)

    def describe(self) -> str:
        return f"mapping ({self.name})"

    def children(self) -> Iterator[tuple[str, Kind]]:
        for key in self.keys:
            yield f".{key.name}", key.kind


@dataclass(frozen=True)
class Either(Kind):
    """One of several kinds, tried by the node's shape (or chosen by ``pick(node)``)."""

    options: tuple[Kind, ...]
    pick: Callable[[Node], int] | None = None

    @property
    def shape(self) -> str:  # type: ignore[override]
        return "any"

    def read(self, node: Node) -> Any:
        if self.pick is not None:
            return self.options[self.pick(node)].read(node)
        shape = (
            "mapping"
            if isinstance(node.value, dict)
            else "list"
            if isinstance(node.value, list)
            else "scalar"
        )
        fits = [k for k in self.options if k.shape in (shape, "any")]
        if not fits:
            node.fail(f"expected {' or '.join(k.describe() for k in self.options)}")
        if len(fits) == 1 and len(self.options) > 1 and isinstance(fits[0], (Choice, Off)):
            # a word that is none of the words: name the other forms too (``design: random``
            # is wrong because random takes a COUNT, not because grid is the only design)
            try:
                return fits[0].read(node)
            except ScenarioError:
                words = [str(o) for k in self.options if isinstance(k, Choice) for o in k.options]
                hint = closest(node.value, words) if isinstance(node.value, str) else None
                also = f" (did you mean {hint!r}?)" if hint else ""
                node.fail(f"expected {self._forms()}, got {node.plain()!r}{also}")
        if len(fits) == 1 or shape != "scalar":
            return fits[0].read(node)
        problems = []
        for kind in fits:  # several scalar kinds: the first that takes the value
            try:
                return kind.read(node)
            except ScenarioError as exc:
                if not isinstance(kind, Null):  # "expected null" says nothing useful
                    problems.append(exc)
        raise problems[0]

    def describe(self) -> str:
        return " or ".join(k.describe() for k in self.options)

    def _forms(self) -> str:
        """The options as an error says them: the words, then each mapping's keys."""
        forms: list[str] = []
        for kind in self.options:
            if isinstance(kind, Choice):
                forms.extend(str(o) for o in kind.options)
            elif isinstance(kind, Off):
                forms.append(kind.words[0])
            elif isinstance(kind, Table):
                keys = ", ".join(k.name for k in kind.keys if k.refused is None)
                forms.append(f"a mapping ({keys})")
            else:
                forms.append(kind.describe())
        return ", ".join(forms[:-1]) + " or " + forms[-1]

    def children(self) -> Iterator[tuple[str, Kind]]:
        for kind in self.options:
            yield "", kind


class Section(Mapping[str, Any]):
    """A checked mapping: the values read (defaults filled in) and the node they came from,
    so a later check (against a DBC) can still name the line of any key."""

    __slots__ = ("_values", "node")

    def __init__(self, node: Node, values: dict[str, Any]) -> None:
        self.node = node
        self._values = values

    def __getitem__(self, key: str) -> Any:
        return self._values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def given(self, key: str) -> bool:
        """Whether the file wrote ``key`` (not a default)."""
        return isinstance(self.node.value, dict) and key in self.node.value

    def at(self, key: str) -> Node:
        return self.node.value[key]  # type: ignore[index]

    def where(self, key: str | None = None) -> Where:
        """Where ``key`` (None: this mapping) was written; a key not given: the mapping."""
        if key is not None and self.given(key):
            return Where.of(self.at(key))
        where = Where.of(self.node)
        return where if key is None else where.below(key)


def walk(kind: Kind, path: str = "") -> Iterator[tuple[str, Table]]:
    """Every :class:`Table` in ``kind`` with the dotted path it is written at, top first (for
    the key reference)."""
    seen: set[int] = set()

    def visit(k: Kind, at: str) -> Iterator[tuple[str, Table]]:
        if isinstance(k, Table):
            if id(k) in seen:
                return
            seen.add(id(k))
            yield at, k
        for suffix, child in k.children():
            yield from visit(child, (at + suffix).lstrip("."))

    yield from visit(kind, path)


def markdown(path: str, table: Table) -> str:
    """The reference table of one level: key, value, required or default, meaning."""
    rows = []
    for key in table.keys:
        if key.refused is not None:
            continue
        need = "required" if key.required else ("" if key.default is None else f"`{key.default}`")
        rows.append(f"| `{key.name}` | {key.kind.describe()} | {need} | {key.doc} |")
    head = f"### `{path or '(top level)'}`: {table.name}\n\n"
    if table.doc:
        head += f"{table.doc}\n\n"
    out = head + "| key | value | default | meaning |\n|---|---|---|---|\n" + "\n".join(rows) + "\n"
    if table.rules:
        out += "\n" + "\n".join(f"- {rule.doc}" for rule in table.rules) + "\n"
    return out


def names(kind: Kind) -> tuple[str, ...]:
    """Every key name of every table in ``kind`` (sorted, once)."""
    return tuple(sorted({k.name for _, t in walk(kind) for k in t.keys if k.refused is None}))
