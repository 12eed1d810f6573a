"""Condition expressions such as ``gear == 3`` or ``clutch1_locked and clutch2_locked``.

A scenario states conditions over bench signals in a small, safe language: numbers, signal names,
``+ - * /``, comparisons (chains allowed: ``2 <= gear <= 4``), ``and``/``or``/``not``,
parentheses and the functions ``abs``, ``min`` and ``max``.  Python's own parser reads the text
(``ast.parse`` only parses; nothing is executed) and this module accepts a whitelist of node
kinds, so no attribute access, subscript, lambda or call to anything else can slip through.

A signal whose value is unknown (NaN: a TCU signal before its first valid frame) satisfies no
comparison, ``!=`` included, and counts as false in ``and``/``or``, so ``tcu_active_dtc != 0``
is false until the TCU has spoken.

Compilation is two-phase: :func:`parse_expression` checks syntax and names at load time (so a typo
is a load error with its line), :meth:`Expression.bind` turns the tree into nested closures over
live getters when the bench exists.  Evaluating a bound expression is a handful of Python calls on
plain floats, cheap enough to run every millisecond.
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from hil.input_files import excerpt

__all__ = ["Expression", "ExpressionError", "Getter", "parse_expression"]

Getter = Callable[[], float]
"""A zero-argument function returning a signal's present value."""

_FUNCTIONS: dict[str, Callable[..., float]] = {"abs": abs, "min": min, "max": max}
_COMPARE: dict[type[ast.cmpop], Callable[[float, float], bool]] = {
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
}
_BINARY: dict[type[ast.operator], Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: lambda a, b: a / b if b != 0 else math.nan,
}
_QUALIFIERS = ("truth", "sensors", "inputs", "valid")


class ExpressionError(ValueError):
    """The expression text is not valid; the message says what (without file and line)."""


@dataclass(frozen=True)
class Expression:
    """A parsed, name-checked condition; :meth:`bind` makes it evaluable."""

    text: str
    tree: ast.expr
    names: tuple[str, ...]
    """Signal names it reads, as written (``gear``, ``sensors.wheel_speed_fl_kmh``)."""

    @property
    def is_boolean(self) -> bool:
        """Whether the bound function returns exactly 0.0 or 1.0 (a comparison, and/or/not)."""
        tree = self.tree
        return isinstance(tree, (ast.Compare, ast.BoolOp)) or (
            isinstance(tree, ast.UnaryOp) and isinstance(tree.op, ast.Not)
        )

    def bind(self, getters: Mapping[str, Getter]) -> Callable[[], float]:
        """A zero-argument function evaluating the expression on the live getters."""
        return _bind(self.tree, getters)


def parse_expression(text: str, known: Callable[[str], bool]) -> Expression:
    """Parse ``text``; ``known(name)`` says whether a signal name exists.

    Raises :class:`ExpressionError` naming the first problem.
    """
    if not isinstance(text, str) or not text.strip():
        raise ExpressionError("the condition is empty")
    if len(text) > MAX_EXPRESSION_CHARS:
        raise ExpressionError(
            f"the condition is {len(text)} characters long; the limit is {MAX_EXPRESSION_CHARS}"
        )
    try:
        module = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, UnicodeError, RecursionError, MemoryError) as exc:
        # ValueError: a NUL; UnicodeError: a lone surrogate; the others: absurd nesting
        offset = getattr(exc, "offset", None)
        col = f" at column {offset}" if offset else ""
        raise ExpressionError(f"cannot parse condition {excerpt(text.strip())!r}{col}") from None
    if _depth(module.body) > MAX_EXPRESSION_DEPTH:
        raise ExpressionError(f"the condition is nested deeper than {MAX_EXPRESSION_DEPTH} levels")
    names: list[str] = []
    _check(module.body, known, names)
    return Expression(text=text.strip(), tree=module.body, names=tuple(dict.fromkeys(names)))


MAX_EXPRESSION_CHARS = 2000
MAX_EXPRESSION_DEPTH = 50
"""Limits of a condition: checking and binding walk the tree recursively."""


def _depth(root: ast.AST) -> int:
    """How deeply ``root`` nests (iteratively: no recursion on a hostile tree)."""
    deepest, stack = 0, [(root, 1)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        if depth <= MAX_EXPRESSION_DEPTH:
            stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))
    return deepest


def _name_of(node: ast.expr) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if (
        isinstance(node, ast.Attribute)
        and isinstance(node.value, ast.Name)
        and node.value.id in _QUALIFIERS
    ):
        return f"{node.value.id}.{node.attr}"
    return None


def _check(node: ast.expr, known: Callable[[str], bool], names: list[str]) -> None:
    name = _name_of(node)
    if name is not None:
        if name in _FUNCTIONS:
            raise ExpressionError(f"{name!r} is a function; call it as {name}(...)")
        if not known(name):
            raise ExpressionError(f"unknown signal {name!r}")
        names.append(name)
        return
    if isinstance(node, ast.Constant):
        if not isinstance(node.value, (int, float)):  # bool is an int: True/False allowed
            raise ExpressionError(f"only numbers are allowed as constants, not {node.value!r}")
        return
    if isinstance(node, ast.BoolOp):
        for v in node.values:
            _check(v, known, names)
        return
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.Not, ast.USub, ast.UAdd)):
        _check(node.operand, known, names)
        return
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        _check(node.left, known, names)
        _check(node.right, known, names)
        return
    if isinstance(node, ast.Compare) and all(type(op) in _COMPARE for op in node.ops):
        _check(node.left, known, names)
        for c in node.comparators:
            _check(c, known, names)
        return
    if isinstance(node, ast.Call):
        fname = node.func.id if isinstance(node.func, ast.Name) else None
        if fname not in _FUNCTIONS or node.keywords:
            raise ExpressionError(
                f"only the functions {', '.join(_FUNCTIONS)} may be called in a condition"
            )
        if fname == "abs" and len(node.args) != 1:
            raise ExpressionError("abs() takes one argument")
        if fname != "abs" and len(node.args) < 2:
            raise ExpressionError(f"{fname}() takes two or more arguments")
        for a in node.args:
            _check(a, known, names)
        return
    if isinstance(node, ast.Attribute):
        raise ExpressionError(
            f"attribute access is not allowed (only {', '.join(q + '.NAME' for q in _QUALIFIERS)})"
        )
    raise ExpressionError(f"{type(node).__name__.lower()} is not allowed in a condition")


def _bind(node: ast.expr, getters: Mapping[str, Getter]) -> Callable[[], float]:
    name = _name_of(node)
    if name is not None:
        return getters[name]
    if isinstance(node, ast.Constant):
        value = float(node.value)  # type: ignore[arg-type]  # _check allows numbers only
        return lambda: value
    if isinstance(node, ast.BoolOp):
        parts = [_bind(v, getters) for v in node.values]
        combine = _and if isinstance(node.op, ast.And) else _or
        fn = parts[-1]
        for part in reversed(parts[:-1]):  # a and b and c -> a and (b and c): short-circuits
            fn = combine(part, fn)
        return fn
    if isinstance(node, ast.UnaryOp):
        inner = _bind(node.operand, getters)
        if isinstance(node.op, ast.Not):
            return lambda: float(not inner())
        if isinstance(node.op, ast.USub):
            return lambda: -inner()
        return inner
    if isinstance(node, ast.BinOp):
        left, right = _bind(node.left, getters), _bind(node.right, getters)
        op = _BINARY[type(node.op)]
        return lambda: op(left(), right())
    if isinstance(node, ast.Compare):
        operands = (_bind(node.left, getters), *(_bind(c, getters) for c in node.comparators))
        ops = tuple(_COMPARE[type(o)] for o in node.ops)
        if len(ops) == 1:
            a, b, op1 = operands[0], operands[1], ops[0]

            def compare() -> float:
                x, y = a(), b()
                if x != x or y != y:  # an unknown (NaN) value satisfies no comparison
                    return 0.0
                return 1.0 if op1(x, y) else 0.0

            return compare

        def chain() -> float:
            left_value = operands[0]()
            for op_i, right_fn in zip(ops, operands[1:], strict=True):
                right_value = right_fn()
                if left_value != left_value or right_value != right_value:
                    return 0.0
                if not op_i(left_value, right_value):
                    return 0.0
                left_value = right_value
            return 1.0

        return chain
    if isinstance(node, ast.Call):
        assert isinstance(node.func, ast.Name)
        fn = _FUNCTIONS[node.func.id]
        args = tuple(_bind(a, getters) for a in node.args)
        if len(args) == 1:
            only = args[0]
            return lambda: fn(only())
        return lambda: fn(*(a() for a in args))
    raise AssertionError(f"unchecked node {ast.dump(node)}")  # _check rejects everything else


def _and(a: Callable[[], float], b: Callable[[], float]) -> Callable[[], float]:
    """``a and b`` as 1.0/0.0; an unknown (NaN) operand counts as false."""

    def both() -> float:
        x = a()
        if x != x or not x:
            return 0.0
        y = b()
        return 1.0 if y == y and y else 0.0

    return both


def _or(a: Callable[[], float], b: Callable[[], float]) -> Callable[[], float]:
    """``a or b`` as 1.0/0.0; an unknown (NaN) operand counts as false."""

    def either() -> float:
        x = a()
        if x == x and x:
            return 1.0
        y = b()
        return 1.0 if y == y and y else 0.0

    return either
