"""The layout a reader can hold: size limits and no run-time import cycle in hil/ and plant/.

Why a test: issue 29 asks that no function or method in ``hil/`` or ``plant/`` exceed 100 lines
and no class 600, and that no two modules import each other (directly or round a longer loop)
when the program runs.  Both rot silently unless something fails when they come back.

Sizes are read from the AST (``end_lineno - lineno + 1`` of each ``def`` and ``class``, nested ones
by their dotted qualified name, decorators not counted).  Imports are the module-level ones that
run at import time: statements at the top of the module, in class bodies, under ``try`` and under
``if`` — except ``if TYPE_CHECKING:`` — but not inside functions (a function-local import is the
accepted way to defer).  ``import a.b`` imports ``a.b``; ``from a import b`` imports ``a`` and
also ``a.b`` when that is a module; relative imports are resolved.  Only edges between modules of
the two trees count.  The layers of DESIGN.md (:data:`LAYERS`) are checked on every import that
runs, inside functions too: none runs back up, and the reference TCU imports neither the plant
nor the bench.

:data:`KNOWN_OVERSIZE` lists what may still exceed a limit while its owner splits it; an entry
that is no longer oversize (or no longer exists) fails the test, so the list can only shrink.
"""

from __future__ import annotations

import ast
import functools
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TREES = ("hil", "plant")
FUNCTION_LIMIT = 100
CLASS_LIMIT = 600

# (path relative to the repository, qualified name) still over its limit, each being split by
# its owner; remove an entry when its split lands (the test fails until you do).
KNOWN_OVERSIZE: frozenset[tuple[str, str]] = frozenset()

# Import cycles tolerated while their owners break them (none today); the same rule: it can only
# shrink.  Each entry is the sorted tuple of the modules of one strongly connected component.
KNOWN_CYCLES: frozenset[tuple[str, ...]] = frozenset()


def _sources() -> Iterator[tuple[str, Path]]:
    for tree in TREES:
        for path in sorted((ROOT / tree).rglob("*.py")):
            yield path.relative_to(ROOT).as_posix(), path


@functools.cache
def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), str(path))


def _definitions(node: ast.AST, prefix: str = "") -> Iterator[tuple[str, int, int]]:
    """(qualified name, length in lines, limit) of every def and class under ``node``."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            name = prefix + child.name
            assert child.end_lineno is not None
            limit = CLASS_LIMIT if isinstance(child, ast.ClassDef) else FUNCTION_LIMIT
            yield name, child.end_lineno - child.lineno + 1, limit
            yield from _definitions(child, name + ".")
        else:
            yield from _definitions(child, prefix)


@functools.cache
def oversize() -> dict[tuple[str, str], tuple[int, int]]:
    """Every definition over its limit: (path, qualified name) -> (lines, limit)."""
    found = {}
    for rel, path in _sources():
        for name, lines, limit in _definitions(_tree(path)):
            if lines > limit:
                found[(rel, name)] = (lines, limit)
    return found


def _module_name(rel: str) -> str:
    parts = rel.removesuffix(".py").split("/")
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _run_time_imports(
    node: ast.AST, deferred: bool = False
) -> Iterator[ast.Import | ast.ImportFrom]:
    """Import statements that run when the module is imported (with ``deferred``, also those
    inside functions, which run when the function does)."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.Import, ast.ImportFrom)):
            yield child
        elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            if deferred:
                yield from _run_time_imports(child, deferred)
        elif isinstance(child, ast.If) and _is_type_checking(child.test):
            for branch in child.orelse:
                yield from _run_time_imports(ast.Module(body=[branch], type_ignores=[]), deferred)
        else:
            yield from _run_time_imports(child, deferred)


@functools.cache
def import_graph(deferred: bool = False) -> dict[str, set[str]]:
    """Module -> the modules of the two trees it imports at run time (``deferred``: also from
    inside its functions)."""
    packages = set()
    files = {}
    for rel, path in _sources():
        name = _module_name(rel)
        files[name] = path
        if path.name == "__init__.py":
            packages.add(name)
    graph: dict[str, set[str]] = {}
    for name, path in files.items():
        edges = graph.setdefault(name, set())
        package = name if name in packages else name.rpartition(".")[0]
        for statement in _run_time_imports(_tree(path), deferred):
            if isinstance(statement, ast.Import):
                targets = [alias.name for alias in statement.names]
            else:
                if statement.level:
                    base = package.split(".")
                    base = base[: len(base) - statement.level + 1]
                    stem = ".".join([*base, statement.module] if statement.module else base)
                else:
                    stem = statement.module or ""
                targets = [stem] + [f"{stem}.{alias.name}" for alias in statement.names]
            edges.update(target for target in targets if target in files and target != name)
    return graph


def cycles(graph: dict[str, set[str]]) -> set[tuple[str, ...]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: set[tuple[str, ...]] = set()
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, successors = work[-1]
            for succ in successors:
                if succ not in index:
                    index[succ] = low[succ] = len(index)
                    stack.append(succ)
                    on_stack.add(succ)
                    work.append((succ, iter(sorted(graph[succ]))))
                    break
                if succ in on_stack:
                    low[node] = min(low[node], index[succ])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        found.add(tuple(sorted(component)))
    return found


def test_no_definition_over_its_limit() -> None:
    over = oversize()
    new = sorted(set(over) - KNOWN_OVERSIZE)
    assert not new, "over the size limit (split it): " + "; ".join(
        f"{path}::{name} {over[(path, name)][0]} lines > {over[(path, name)][1]}"
        for path, name in new
    )


def test_allowlist_only_shrinks() -> None:
    fixed = sorted(KNOWN_OVERSIZE - set(oversize()))
    assert not fixed, "no longer oversize, remove from KNOWN_OVERSIZE: " + "; ".join(
        f"{path}::{name}" for path, name in fixed
    )


def test_no_import_cycle_at_run_time() -> None:
    found = cycles(import_graph())
    new = sorted(found - KNOWN_CYCLES)
    assert not new, "import cycles at run time: " + "; ".join(" <-> ".join(c) for c in new)
    gone = sorted(KNOWN_CYCLES - found)
    assert not gone, "no longer a cycle, remove from KNOWN_CYCLES: " + "; ".join(
        " <-> ".join(c) for c in gone
    )


#: DESIGN.md's layers, top to bottom: a module may import its own layer's and lower ones only.
#: Modules of neither list (hil.errors, hil.config, the map readers ...) are shared below all.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("hil.cli", "hil.commands", "hil.pytest_plugin", "hil.__main__"),
    ("hil.campaign",),
    ("hil.scenario",),
    ("hil.bench",),
    ("hil.tcu",),
    ("hil.sil", "hil.fmi"),
    ("hil.uds",),
    ("hil.can",),
    ("hil.clock",),
    ("plant",),
)
#: And what DESIGN.md says a layer never imports, though it is lower: the reference TCU must be
#: replaceable by external firmware with no one noticing.
NEVER: tuple[tuple[str, str], ...] = (("hil.tcu", "plant"), ("hil.tcu", "hil.bench"))


def _in(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def _layer(module: str) -> int | None:
    for index, group in enumerate(LAYERS):
        if any(_in(module, prefix) for prefix in group):
            return index
    return None


def test_imports_point_downwards() -> None:
    """No module imports one of a higher layer, not even inside a function (a deferred import
    still runs back up), and the TCU imports neither the plant nor the bench."""
    wrong = []
    for module, targets in sorted(import_graph(deferred=True).items()):
        here = _layer(module)
        for target in sorted(targets):
            there = _layer(target)
            if here is not None and there is not None and there < here:
                wrong.append(f"{module} imports {target} (a higher layer)")
            wrong.extend(
                f"{module} imports {target} ({below} never imports {above})"
                for below, above in NEVER
                if _in(module, below) and _in(target, above)
            )
    assert not wrong, "; ".join(wrong)


def test_the_checks_see_what_they_claim() -> None:
    """The walkers find a known long definition and a known cycle in hand-made sources."""
    source = "class A:\n    def f(self):\n" + "        x = 1\n" * 120
    assert [(n, lines) for n, lines, _ in _definitions(ast.parse(source))] == [
        ("A", 122),
        ("A.f", 121),
    ]
    tree = ast.parse(
        "from typing import TYPE_CHECKING\nimport a\nif TYPE_CHECKING:\n    import b\n"
        "else:\n    import c\ntry:\n    from d import e\nexcept ImportError:\n    pass\n"
        "def g():\n    import h\nclass K:\n    import k\n"
    )
    seen = [
        alias.name if isinstance(s, ast.Import) else s.module
        for s in _run_time_imports(tree)
        for alias in s.names[:1]
    ]
    assert seen == ["typing", "a", "c", "d", "k"]
    deferred = [
        s.names[0].name if isinstance(s, ast.Import) else s.module
        for s in _run_time_imports(tree, deferred=True)
    ]
    assert deferred == ["typing", "a", "c", "d", "h", "k"]
    assert _layer("hil.scenario.runner") == 2 and _layer("plant") == 9
    assert _layer("hil.errors") is None and _layer("hil.canary") is None
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == {("a", "b", "c")}
    assert cycles({"a": {"b"}, "b": set()}) == set()
