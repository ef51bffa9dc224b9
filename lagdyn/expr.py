"""The expression language of robot files' numeric fields: numbers, parameter names,
+ - * / **, parentheses, pi, e, and a few functions. Parsed with `ast`, never evaluated with
`eval`.

The language is defined once here: `parse` checks a text and returns its syntax tree, and `fold`
computes a tree's value in an `Arithmetic`: `FLOAT` (floating point, what `lagdyn.load` uses, so
no expression can build a huge integer) or the exact SymPy one of `lagdyn.closed_form.exact`,
which supplies the same names. Every failure (overflow, a domain error, nesting too deep) is an
`ExprError` naming the expression."""
from __future__ import annotations

import ast
import math
import operator
from dataclasses import dataclass
from typing import Callable

FUNCTIONS = ("sqrt", "sin", "cos", "tan", "abs", "radians", "degrees")
CONSTANTS = ("pi", "e")
RESERVED = frozenset(FUNCTIONS) | frozenset(CONSTANTS)  # names a parameter may not take
MAX_LENGTH = 500                                        # characters; longer is surely a mistake
_ALLOWED = f"numbers, parameter names, pi, e, + - * / ** and {', '.join(sorted(FUNCTIONS))}"
_BINARY_OPS = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)
_UNARY_OPS = (ast.UAdd, ast.USub)


class ExprError(ValueError):
    pass


@dataclass(frozen=True)
class Arithmetic:
    """How to compute: a number literal, each function and constant of the language, and the
    binary operators (keyed by the ast operator class)."""
    number: Callable
    functions: dict
    constants: dict
    binary: dict

    def __post_init__(self):
        assert set(self.functions) == set(FUNCTIONS) and set(self.constants) == set(CONSTANTS)
        assert set(self.binary) == set(_BINARY_OPS)


FLOAT = Arithmetic(
    number=float,
    functions={"sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "tan": math.tan,
               "abs": abs, "radians": math.radians, "degrees": math.degrees},
    constants={"pi": math.pi, "e": math.e},
    binary={ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
            ast.Div: operator.truediv, ast.Pow: operator.pow})


def parse(text: str) -> ast.expr:
    """The syntax tree of an expression such as ``L1/2`` or ``-pi/2``, checked to use only the
    language's parts (names are checked when the tree is folded, against the parameters)."""
    shown = _short(text)
    if len(text) > MAX_LENGTH:
        raise ExprError(f"expression of {len(text)} characters is too long (at most {MAX_LENGTH})")
    try:
        tree = ast.parse(text.strip(), mode="eval").body
    except SyntaxError:
        raise ExprError(f"'{shown}' is not an arithmetic expression") from None
    except (RecursionError, MemoryError):
        raise ExprError(f"'{shown}' is nested too deeply") from None
    try:
        _check(tree, shown)
    except RecursionError:
        raise ExprError(f"'{shown}' is nested too deeply") from None
    return tree


def fold(tree: ast.expr, names: dict, arithmetic: Arithmetic = FLOAT, text: str = ""):
    """The value of a tree from `parse` (or an `ast.Constant` number) in `arithmetic`; `names`
    maps parameter names to values of that arithmetic."""
    shown = _short(text) if text else _short(ast.unparse(tree))
    try:
        value = _fold(tree, names, arithmetic, shown)
    except ZeroDivisionError:
        raise ExprError(f"division by zero in '{shown}'") from None
    except OverflowError:
        raise ExprError(f"'{shown}' overflows (the result is too large)") from None
    except RecursionError:
        raise ExprError(f"'{shown}' is nested too deeply") from None
    except (ValueError, TypeError) as e:          # math domain errors such as sqrt(-1)
        if isinstance(e, ExprError):
            raise
        raise ExprError(f"cannot evaluate '{shown}' ({_short(str(e))})") from None
    if isinstance(value, complex):                # (-8)**(1/3) is complex in Python
        raise ExprError(f"'{shown}' has no real value (a negative number to a fractional power)")
    return value


def evaluate(text: str, names: dict[str, float]) -> float:
    """Value of an arithmetic expression such as ``L1/2`` or ``-pi/2`` over `names`, in floats."""
    return float(fold(parse(text), names, FLOAT, text))


def _check(node, text):
    if isinstance(node, ast.Constant):
        if not (isinstance(node.value, (int, float)) and not isinstance(node.value, bool)):
            raise ExprError(f"'{text}' contains {_short(repr(node.value))}, which is not a number")
        if isinstance(node.value, int) and node.value.bit_length() > 1024:
            raise ExprError(f"'{text}' overflows (the result is too large)")
    elif isinstance(node, ast.Name):
        if node.id in FUNCTIONS:
            raise ExprError(f"'{node.id}' is a function: write {node.id}(x) in '{text}'")
    elif isinstance(node, ast.BinOp) and isinstance(node.op, _BINARY_OPS):
        _check(node.left, text)
        _check(node.right, text)
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, _UNARY_OPS):
        _check(node.operand, text)
    elif isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            what = node.func.id if isinstance(node.func, ast.Name) else _short(ast.unparse(node.func))
            raise ExprError(f"'{what}' is not an allowed function in '{text}' "
                            f"(allowed: {', '.join(sorted(FUNCTIONS))})")
        if len(node.args) != 1 or node.keywords:
            raise ExprError(f"{node.func.id}() takes exactly one argument in '{text}'")
        _check(node.args[0], text)
    elif isinstance(node, ast.Attribute):
        raise ExprError(f"attribute access ('.{node.attr}') is not allowed in '{text}'")
    else:
        raise ExprError(f"'{text}' uses something other than {_ALLOWED}")


def _fold(node, names, a: Arithmetic, text):
    if isinstance(node, ast.Constant):
        return a.number(node.value)
    if isinstance(node, ast.Name):
        if node.id in names:
            return names[node.id]
        if node.id in a.constants:
            return a.constants[node.id]
        raise ExprError(f"unknown name '{_short(node.id)}' in '{text}' (not a parameter, pi or e)")
    if isinstance(node, ast.BinOp):
        return a.binary[type(node.op)](_fold(node.left, names, a, text),
                                       _fold(node.right, names, a, text))
    if isinstance(node, ast.UnaryOp):
        x = _fold(node.operand, names, a, text)
        return -x if isinstance(node.op, ast.USub) else x
    if isinstance(node, ast.Call):
        return a.functions[node.func.id](_fold(node.args[0], names, a, text))
    raise ExprError(f"'{text}' uses something other than {_ALLOWED}")   # not from parse()


def _short(text: str, n: int = 60) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= n else text[:n - 3] + "..."
