"""A small expression language for input signals of time, parsed once and compiled to a function.

A user string such as ``"np.where(t < 20, 4, 3)"`` is never given to ``eval``:
it is parsed with Python's own parser (:mod:`ast`, which only builds a tree),
every node is checked against the grammar below, and the tree is compiled
into nested closures that compute the value from ``t`` [s].

Grammar (a strict subset of Python's expression syntax):

* numbers (``2``, ``0.5``, ``1e-3``), the names ``t`` [s] and ``pi``, and the
  constants ``np.pi``, ``np.e``, ``np.inf``, ``np.nan``;
* unary ``-`` and ``+``; binary ``+ - * / ** %``; parentheses;
* comparisons ``< <= > >= == !=`` (also chained, ``0 < t < 5``), combined
  with ``&`` (and), ``|`` (or) and ``~`` (not);
* calls, with positional arguments only, of :data:`FUNCTIONS`
  (``np.sin(t)``, ``np.where(t < 5, 1.0, -0.5)``, ``np.clip(t, 0, 1)``).

Anything else (other names, other attributes, subscripts, strings,
comprehensions, lambdas, keyword arguments, calls of anything unlisted) is an
:class:`ExpressionError` naming the part that is not allowed. Arithmetic is
numpy's (``float64``): an overflow or a division by zero gives ``inf`` or
``nan``, which the caller's finiteness checks report.
"""
from __future__ import annotations

import ast
import operator
from typing import Callable

import numpy as np

MAX_LENGTH = 2000          # characters of one expression
MAX_DEPTH = 60             # nesting of operations and calls

# numpy function name -> number of positional arguments
FUNCTIONS = {
    **{name: 1 for name in ("sin", "cos", "tan", "arcsin", "arccos", "arctan", "sinh", "cosh", "tanh", "exp",
                            "log", "log10", "sqrt", "abs", "sign", "floor", "ceil", "deg2rad", "rad2deg")},
    **{name: 2 for name in ("minimum", "maximum", "arctan2", "hypot", "mod", "heaviside")},
    "clip": 3,
    "where": 3,
}
CONSTANTS = {"pi": np.pi, "e": np.e, "inf": np.inf, "nan": np.nan}     # as np.<name>; pi also bare

_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
           ast.Pow: operator.pow, ast.Mod: operator.mod, ast.BitAnd: operator.and_, ast.BitOr: operator.or_}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos, ast.Invert: np.logical_not}
_COMPARE = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge,
            ast.Eq: operator.eq, ast.NotEq: operator.ne}

_WHAT = {"BoolOp": "'and' / 'or' (write & and | between comparisons)", "ListComp": "a list comprehension",
         "GeneratorExp": "a generator", "SetComp": "a set comprehension", "DictComp": "a dict comprehension",
         "Subscript": "indexing", "Lambda": "a lambda", "IfExp": "'if ... else' (write np.where)",
         "NamedExpr": "an assignment", "List": "a list", "Tuple": "a tuple", "Dict": "a dict", "Set": "a set",
         "JoinedStr": "an f-string", "Starred": "unpacking", "Await": "await", "Yield": "yield",
         "Slice": "a slice", "MatMult": "@"}
ALLOWED = ("numbers, t, pi, np.pi, np.e, np.inf, np.nan, + - * / ** %, comparisons, & | ~, parentheses and "
           + ", ".join(f"np.{name}" for name in FUNCTIONS))


class ExpressionError(ValueError):
    """A string that is not an expression of this language; the message names the offending part."""


def compile_expression(text: str, name: str = "expression") -> Callable[[float], float]:
    """Parse ``text`` once and return ``f(t) -> float``; ``name`` prefixes error messages."""
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"{name}: the expression has {len(text)} characters, more than {MAX_LENGTH}")
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"{name} = {_shown(text)}: not a number, a CSV file or a valid expression "
                              f"({exc.msg})") from None
    except (RecursionError, MemoryError, ValueError):
        raise ExpressionError(f"{name} = {_shown(text)}: not a valid expression (too deeply nested)") from None
    evaluate = _Compiler(text, name).node(tree.body, 0)

    def signal(t: float) -> float:
        return float(evaluate(np.float64(t)))

    return signal


def _shown(text: str, limit: int = 80) -> str:
    """``text`` quoted for a message, cut to ``limit`` characters."""
    return repr(text if len(text) <= limit else text[:limit - 3] + "...")


class _Compiler:
    """Turns checked AST nodes into closures ``f(t)``; rejects every node outside the grammar."""

    def __init__(self, text: str, name: str):
        self.text, self.name = text, name

    def reject(self, node: ast.AST, why: str):
        part = ast.get_source_segment(self.text, node) or type(node).__name__
        raise ExpressionError(f"{self.name} = {_shown(self.text)}: {_shown(part)} is not allowed ({why}); "
                              f"allowed: {ALLOWED}")

    def node(self, node: ast.AST, depth: int):
        if depth > MAX_DEPTH:
            self.reject(node, f"nested deeper than {MAX_DEPTH} levels")
        method = getattr(self, f"_{type(node).__name__}", None)
        if method is None:
            kind = type(node).__name__
            self.reject(node, f"{_WHAT.get(kind, kind)} is not part of the expression language")
        return method(node, depth + 1)

    def _Constant(self, node: ast.Constant, depth: int):
        value = node.value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.reject(node, "only real numbers are constants")
        try:
            number = np.float64(float(value))
        except OverflowError:
            self.reject(node, "the number is too large")
        return lambda t: number

    def _Name(self, node: ast.Name, depth: int):
        if node.id == "t":
            return lambda t: t
        if node.id == "pi":
            return lambda t: np.float64(np.pi)
        self.reject(node, "the only names are t and pi; numpy functions are written np.<name>")

    def _Attribute(self, node: ast.Attribute, depth: int):
        if isinstance(node.value, ast.Name) and node.value.id == "np" and node.attr in CONSTANTS:
            value = np.float64(CONSTANTS[node.attr])
            return lambda t: value
        if isinstance(node.value, ast.Name) and node.value.id == "np" and node.attr in FUNCTIONS:
            self.reject(node, f"a function must be called, as np.{node.attr}(t)")
        self.reject(node, "not a listed numpy constant")

    def _UnaryOp(self, node: ast.UnaryOp, depth: int):
        op = _UNARY.get(type(node.op))
        if op is None:
            self.reject(node, "unary operator")
        operand = self.node(node.operand, depth)
        return lambda t: op(operand(t))

    def _BinOp(self, node: ast.BinOp, depth: int):
        op = _BINARY.get(type(node.op))
        if op is None:
            self.reject(node, "operator")
        left, right = self.node(node.left, depth), self.node(node.right, depth)
        return lambda t: op(left(t), right(t))

    def _Compare(self, node: ast.Compare, depth: int):
        ops = [_COMPARE.get(type(op)) for op in node.ops]
        if None in ops:
            self.reject(node, "comparison operator")
        terms = [self.node(n, depth) for n in (node.left, *node.comparators)]
        pairs = list(zip(ops, range(len(ops))))

        def compare(t):
            values = [term(t) for term in terms]
            result = np.True_
            for op, k in pairs:
                result = result & op(values[k], values[k + 1])
            return result

        return compare

    def _Call(self, node: ast.Call, depth: int):
        func = node.func
        if not (isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name) and func.value.id == "np"
                and func.attr in FUNCTIONS):
            self.reject(func, "not a listed numpy function")
        if node.keywords:
            self.reject(node.keywords[0].value, "keyword arguments are not allowed")
        arity = FUNCTIONS[func.attr]
        if len(node.args) != arity:
            self.reject(node, f"np.{func.attr} takes {arity} argument{'s' if arity > 1 else ''}, "
                              f"got {len(node.args)}")
        function = getattr(np, func.attr)
        args = [self.node(arg, depth) for arg in node.args]
        return lambda t: function(*(arg(t) for arg in args))
