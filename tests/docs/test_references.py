"""What the documentation and the docstrings name exists: every ``hil.x.y`` (module, then
attributes), every ``hil/x.py``-style path and every relative Sphinx role (``:mod:`.run_nodes```)
resolves in the tree as it is.  A module split or a function renamed leaves no page or
docstring pointing at the old name (issue 29's review found ``hil/bench.py``'s ``_rx_fault``
and ``applicability.resolve_checks`` that way).  Benchmark outputs (``docs/benchmarks-*.txt``)
are records of their day and are not read."""

from __future__ import annotations

import importlib
import io
import re
import tokenize
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = (
    ROOT / "README.md",
    ROOT / "scenarios" / "README.md",
    ROOT / "docker" / "README.md",
    *sorted((ROOT / "docs").rglob("*.md")),
    *sorted(ROOT.glob("dbc/*/README.md")),
)
SOURCES = tuple(
    sorted(
        p
        for tree in ("hil", "plant", "tools", "tests", "examples")
        for p in (ROOT / tree).rglob("*.py")
        if p != Path(__file__).resolve()  # this file names gone names on purpose
    )
)

_DOTTED = re.compile(r"(?<![\w./-])(hil(?:\.[A-Za-z_]\w*)+)")
_PATH = re.compile(r"(?<![\w./-])((?:hil|plant|tools|tests|benchmarks|examples)/[\w./-]*\w\.py)\b")
_RELATIVE_ROLE = re.compile(r":(?:func|class|meth|data|attr|mod|exc|obj):`~?(\.+[\w.]+)`")


def _prose(path: Path) -> Iterator[tuple[int, str]]:
    """(line, text) of a page, or of a module's comments and docstrings."""
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".md":
        yield from enumerate(text.splitlines(), 1)
        return
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        is_doc = tok.type == tokenize.STRING and tok.string.lstrip("rbuRBU").startswith(
            ('"""', "'''")
        )
        if tok.type == tokenize.COMMENT or is_doc:
            for offset, line in enumerate(tok.string.splitlines()):
                yield tok.start[0] + offset, line


@cache
def unresolved(dotted: str) -> str | None:
    """Why ``dotted`` (a module, then attributes) does not resolve; None when it does."""
    parts = dotted.split(".")
    for n in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:n]))
        except ImportError:
            continue
        for name in parts[n:]:
            annotations = getattr(obj, "__annotations__", {}) if isinstance(obj, type) else {}
            fields = getattr(obj, "__dataclass_fields__", {})
            if hasattr(obj, name):
                obj = getattr(obj, name)
            elif name in annotations or name in fields or name in getattr(obj, "__slots__", ()):
                return None  # an instance attribute the class declares
            else:
                return f"{getattr(obj, '__name__', obj)} has no {name!r}"
        return None
    return "no such module"


def _module_of(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _absolute(path: Path, role: str) -> str:
    """A relative role target (``.x``, ``..x``) as the absolute name it means in ``path``."""
    package = _module_of(path).split(".")
    if path.name != "__init__.py":
        package.pop()
    dots = len(role) - len(role.lstrip("."))
    base = package[: len(package) - (dots - 1)] if dots > 1 else package
    return ".".join([*base, role.lstrip(".")])


def _problems() -> list[str]:
    out: list[str] = []
    for path in (*PAGES, *SOURCES):
        where = path.relative_to(ROOT)
        for line, text in _prose(path):
            for m in _DOTTED.finditer(text):
                name = m.group(1).rstrip(".")
                if (
                    re.search(r"\.(py|md|yaml|yml|txt|json)$", name)
                    or text[m.end() : m.end() + 1] == "/"
                ):
                    continue
                if (why := unresolved(name)) is not None:
                    out.append(f"{where}:{line}: {name}: {why}")
            for m in _PATH.finditer(text):
                if not (ROOT / m.group(1)).exists():
                    out.append(f"{where}:{line}: {m.group(1)}: no such file")
            if path.suffix == ".py":
                for m in _RELATIVE_ROLE.finditer(text):
                    name = _absolute(path, m.group(1))
                    if (why := unresolved(name)) is not None:
                        out.append(f"{where}:{line}: {m.group(1)} ({name}): {why}")
    return out


def test_every_name_and_path_the_docs_and_docstrings_give_exists() -> None:
    problems = _problems()
    assert not problems, "stale references:\n" + "\n".join(problems)


@pytest.mark.parametrize(
    "name",
    ["hil.bench.Bench._rx_fault", "hil.scenario.applicability.resolve_checks", "hil.nowhere"],
)
def test_a_name_that_is_gone_is_reported(name: str) -> None:
    assert unresolved(name) is not None
    assert unresolved("hil.bench.can_faults.RxFaults.apply") is None
