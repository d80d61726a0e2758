"""The allow-list a meta-planner program must pass before it runs: :func:`check_program`.

The check is static and over the syntax tree: only the constructs listed in
:func:`check_program` are accepted, so whatever Python adds later is rejected until
someone decides otherwise. It is the layer that keeps a program away from the
interpreter's internals; :class:`micobot.program.Sandbox` adds the process and its limits.
"""

from __future__ import annotations

import ast
import keyword
import re
import threading
import warnings
from collections.abc import Collection, Iterable
from typing import NoReturn

from micobot.errors import ProgramRejected

ALLOWED_BUILTINS = frozenset(
    {
        "len", "range", "min", "max", "sum", "any", "all", "sorted", "reversed", "enumerate",
        "zip", "abs", "int", "float", "str", "bool", "list", "dict", "set", "tuple", "round",
    }
)  # fmt: skip
"""The builtins a program may use; it gets a fresh dict of exactly these."""

ALLOWED_METHODS = frozenset(
    {
        "append", "extend", "get", "items", "keys", "values", "count", "index", "lower",
        "upper", "strip", "split", "startswith", "endswith", "pop", "insert", "remove", "add",
        "update", "copy",
    }
)  # fmt: skip
"""The only attributes a program may read (and none may be assigned)."""

FILENAME = "<program>"
"""The file name programs are parsed and compiled under (tracebacks name it)."""
_MAX_NODE_DEPTH = 100  # keeps the recursive checker and the compiler far from the C stack
_PARSE_LOCK = threading.Lock()
"""``ast.parse`` one thread at a time: in CPython 3.11 concurrent parses can fail with
``SystemError: AST constructor recursion depth mismatch`` (python/cpython#106905), which
killed 1 browser-demo session in 200 under 8 threads. A parse takes microseconds."""


def check_program(
    source: str,
    api: Collection[str],
    *,
    inputs: Collection[str] = (),
    max_chars: int = 4000,
    max_depth: int = 10,
) -> ast.Module:
    """Check a program against the allow-list and return its syntax tree.

    Allowed: assignments (plain, augmented, annotated; to names, subscripts and tuples of
    those), ``if``/``elif``/``else``, ``for``, ``while``, ``break``/``continue``/``pass``,
    calls, comparisons, boolean, unary and binary operators except ``**``, ``<<`` and
    ``@``, conditional expressions, list/tuple/dict/set displays and comprehensions,
    subscripts and slices, f-strings whose format specs hold no nested fields (``f'{x:>8}'``
    but not ``f'{x:{w}}'``), and constants that are ``None``, booleans, numbers or strings.
    Everything else is rejected, notably ``def``, ``lambda``, ``class``, ``import``,
    ``try``/``raise``, ``with``, ``global``, ``del``, ``assert``, ``match``, ``async``,
    ``yield``, decorators, ``:=`` and starred expressions or ``**`` unpacking.

    A name may be read only if it is an input, a variable assigned earlier in the program
    (in reading order), an allowed builtin (:data:`ALLOWED_BUILTINS`) or an API function;
    no name may start with ``_`` (``ast`` reports identifiers NFKC-normalised, so
    look-alike letters are seen as what they normalise to), and API and builtin names
    cannot be assigned. The only attributes are reads of :data:`ALLOWED_METHODS`.

    Nesting is counted in levels: the body of each ``for``/``while``/``if`` is one level
    (an ``elif`` is not another), each expression inside another is one (``a + b + c``
    and chains of ``else ... if`` are flat), and so is each open bracket.

    Args:
        source: The program text.
        api: The API function names the program may call.
        inputs: The input names bound as variables before it runs.
        max_chars: The longest source accepted.
        max_depth: The deepest nesting accepted.

    Returns:
        The parsed module.

    Raises:
        ProgramRejected: The program is not allowed; the message names the line and the
            construct, e.g. ``line 3: imports are not allowed``.
        ValueError: An API or input name is not a plain identifier, starts with ``_`` or
            is an allowed builtin, or a name is both an input and an API function.
        TypeError: ``api`` or ``inputs`` is a single string rather than a collection.
    """
    if not isinstance(source, str):
        raise ProgramRejected(f"the program must be text (str), not {type(source).__name__}")
    if len(source) > max_chars:
        raise ProgramRejected(
            f"the program is {len(source)} characters long; the limit is {max_chars}"
        )
    api_names = _identifiers("API function", api)
    input_names = _identifiers("input", inputs)
    if api_names & input_names:
        raise ValueError(
            f"names are both inputs and API functions: {sorted(api_names & input_names)}"
        )
    _check_text(source)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # invalid escapes and the like are not our business
            with _PARSE_LOCK:
                tree = ast.parse(source, FILENAME)
    except SyntaxError as exc:
        raise ProgramRejected(f"syntax error: {exc.msg}", exc.lineno) from None
    except (ValueError, RecursionError, MemoryError, OverflowError) as exc:
        raise ProgramRejected(f"the program cannot be parsed ({type(exc).__name__})") from None
    _check_brackets(source, max_depth)
    try:
        _Checker(api_names, input_names, max_depth).block(tree.body, 0)
    except RecursionError:  # only if the caller's own stack is nearly full
        raise ProgramRejected("the program is too deeply nested to check") from None
    return tree


def _identifiers(what: str, names: Collection[str]) -> frozenset[str]:
    if isinstance(names, str):
        raise TypeError(f"{what} names must be a collection of names, not one string")
    out = frozenset(names)
    for name in out:
        if not isinstance(name, str) or not name.isidentifier() or keyword.iskeyword(name):
            raise ValueError(f"{what} name {name!r} is not an identifier")
        if name.startswith("_") or name in ALLOWED_BUILTINS:
            raise ValueError(f"{what} name {name!r} starts with '_' or is an allowed builtin")
    return out


def _check_text(source: str) -> None:
    if "\x00" in source:
        raise ProgramRejected(
            "nul characters are not allowed", source.count("\n", 0, source.index("\x00")) + 1
        )
    try:
        source.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise ProgramRejected(
            "the program is not valid Unicode (it holds a lone surrogate)",
            source.count("\n", 0, exc.start) + 1,
        ) from None


# Strings and comments, so that the brackets they hold are not counted.
_LEXEME = re.compile(
    r"""\#[^\n]*|'''(?:\\.|[^\\])*?'''|\"\"\"(?:\\.|[^\\])*?\"\"\""""
    r"""|'(?:\\.|[^\\'\n])*'|"(?:\\.|[^\\"\n])*"|[()\[\]{}]""",
    re.DOTALL,
)


def _check_brackets(source: str, max_depth: int) -> None:
    """Bound bracket nesting, which the tree does not show: ``((((1))))`` is one constant."""
    depth = 0
    for match in _LEXEME.finditer(source):
        char = match.group()
        if char in "([{":
            depth += 1
            if depth > max_depth:
                raise ProgramRejected(
                    f"brackets nested more than {max_depth} deep; "
                    "split the expression into several assignments",
                    source.count("\n", 0, match.start()) + 1,
                )
        elif char in ")]}":
            depth -= 1


_REJECTED: dict[type[ast.AST], str] = {
    ast.Import: "imports are not allowed",
    ast.ImportFrom: "imports are not allowed",
    ast.FunctionDef: "function definitions are not allowed",
    ast.AsyncFunctionDef: "function definitions are not allowed",
    ast.ClassDef: "class definitions are not allowed",
    ast.Return: "return is not allowed",
    ast.Delete: "del is not allowed",
    ast.Try: "try statements are not allowed",
    ast.TryStar: "try statements are not allowed",
    ast.Raise: "raise is not allowed",
    ast.Assert: "assert is not allowed",
    ast.With: "with statements are not allowed",
    ast.AsyncWith: "with statements are not allowed",
    ast.AsyncFor: "async code is not allowed",
    ast.Await: "async code is not allowed",
    ast.Global: "global declarations are not allowed",
    ast.Nonlocal: "nonlocal declarations are not allowed",
    ast.Match: "match statements are not allowed",
    ast.Lambda: "lambda is not allowed",
    ast.NamedExpr: "assignment expressions (:=) are not allowed",
    ast.Yield: "yield is not allowed",
    ast.YieldFrom: "yield is not allowed",
    ast.Starred: "starred expressions (*x) are not allowed",
}
_FORBIDDEN_OPERATORS: dict[type[ast.operator], str] = {
    ast.Pow: "the power operator ** is not allowed",
    ast.LShift: "the left shift operator << is not allowed",
    ast.MatMult: "the matrix operator @ is not allowed",
}
_CONSTANT_TYPES = (type(None), bool, int, float, str)


class _Checker:
    """Walks the tree, counting nesting as it goes, which also bounds its own recursion.

    ``level`` is the nesting of the node being checked (see :func:`check_program`);
    ``self.nodes`` counts the nodes enclosing it, flat chains included.
    """

    def __init__(self, api: frozenset[str], inputs: frozenset[str], max_depth: int) -> None:
        self.api = api
        self.inputs = inputs
        self.max_depth = max_depth
        self.assigned: set[str] = set()
        self.loops = 0
        self.nodes = 0

    def enter(self, node: ast.AST, level: int) -> None:
        if level > self.max_depth:
            self.reject(
                node,
                f"nested more than {self.max_depth} levels deep; "
                "split it into simpler statements or assignments",
            )
        self.nodes += 1  # no need to decrement on rejection: that ends the check
        if self.nodes > _MAX_NODE_DEPTH:
            self.reject(
                node,
                f"more than {_MAX_NODE_DEPTH} nested or chained operations; "
                "split them into several assignments",
            )

    def block(self, body: Iterable[ast.stmt], level: int) -> None:
        for node in body:
            self.statement(node, level)

    def statement(self, node: ast.stmt, level: int) -> None:
        self.enter(node, level)
        if isinstance(node, ast.Expr):
            self.expression(node.value, level)
        elif isinstance(node, ast.Assign):
            self.expression(node.value, level)
            for target in node.targets:
                self.target(target, level)
        elif isinstance(node, ast.AugAssign):
            self.operator(node.op, node)
            if isinstance(node.target, ast.Name):
                self.read(node.target)  # ``x += 1`` reads x first
            self.expression(node.value, level)
            self.target(node.target, level)
        elif isinstance(node, ast.AnnAssign):
            self.expression(node.annotation, level)
            if node.value is not None:
                self.expression(node.value, level)
                self.target(node.target, level)
            elif not isinstance(node.target, ast.Name):  # ``x: int`` binds nothing
                self.target(node.target, level)
        elif isinstance(node, ast.If):
            self.expression(node.test, level)
            self.block(node.body, level + 1)
            if len(node.orelse) == 1 and isinstance(node.orelse[0], ast.If):
                self.statement(node.orelse[0], level)  # elif: not one level deeper
            else:
                self.block(node.orelse, level + 1)
        elif isinstance(node, ast.For | ast.While):
            if isinstance(node, ast.For):
                self.expression(node.iter, level)
                self.target(node.target, level)
            else:
                self.expression(node.test, level)
            self.loops += 1
            self.block(node.body, level + 1)
            self.loops -= 1
            self.block(node.orelse, level + 1)
        elif isinstance(node, ast.Break | ast.Continue):
            if not self.loops:
                what = "break" if isinstance(node, ast.Break) else "continue"
                self.reject(node, f"{what} outside a loop")
        elif not isinstance(node, ast.Pass):
            self.reject(node)
        self.nodes -= 1

    def target(self, node: ast.expr, level: int) -> None:
        self.enter(node, level)
        if isinstance(node, ast.Name):
            self.bind(node)
        elif isinstance(node, ast.Subscript):
            self.expressions((node.value, node.slice), level + 1)
        elif isinstance(node, ast.Tuple | ast.List):
            for element in node.elts:
                self.target(element, level + 1)
        elif isinstance(node, ast.Attribute):
            self.reject(node, "assigning to attributes is not allowed")
        else:
            self.reject(node)
        self.nodes -= 1

    def bind(self, node: ast.Name) -> None:
        name = node.id
        if name.startswith("_"):
            self.reject(node, f"names starting with '_' are not allowed ({name!r})")
        if name in self.api:
            self.reject(node, f"cannot assign to the API function {name!r}")
        if name in ALLOWED_BUILTINS:
            self.reject(node, f"cannot assign to the builtin {name!r}; choose another name")
        self.assigned.add(name)

    def expression(self, node: ast.expr, level: int) -> None:
        self.enter(node, level)
        inner = level + 1
        if isinstance(node, ast.Name):
            self.read(node)
        elif isinstance(node, ast.Constant):
            if type(node.value) not in _CONSTANT_TYPES:
                self.reject(node, f"{type(node.value).__name__} constants are not allowed")
        elif isinstance(node, ast.Attribute):
            if node.attr not in ALLOWED_METHODS:
                allowed = ", ".join(sorted(ALLOWED_METHODS))
                self.reject(node, f"attribute {node.attr!r} is not allowed (allowed: {allowed})")
            self.expression(node.value, level)  # in ``x.get(k)`` the call is the level
        elif isinstance(node, ast.Call):
            self.expression(node.func, inner)
            self.expressions(node.args, inner)
            for kw in node.keywords:
                if kw.arg is None:
                    self.reject(kw.value, "** arguments are not allowed")
                if kw.arg.startswith("_"):
                    self.reject(kw.value, f"names starting with '_' are not allowed ({kw.arg!r})")
                self.expression(kw.value, inner)
        elif isinstance(node, ast.BinOp):
            self.operator(node.op, node)
            self.expression(node.left, level if isinstance(node.left, ast.BinOp) else inner)
            self.expression(node.right, inner)
        elif isinstance(node, ast.UnaryOp):
            self.expression(node.operand, inner)
        elif isinstance(node, ast.BoolOp):
            self.expressions(node.values, inner)
        elif isinstance(node, ast.Compare):
            self.expressions((node.left, *node.comparators), inner)
        elif isinstance(node, ast.IfExp):
            self.expressions((node.test, node.body), inner)
            self.expression(node.orelse, level if isinstance(node.orelse, ast.IfExp) else inner)
        elif isinstance(node, ast.List | ast.Tuple | ast.Set):
            self.expressions(node.elts, inner)
        elif isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values, strict=True):
                if key is None:
                    self.reject(value, "** in dict displays is not allowed")
                self.expressions((key, value), inner)
        elif isinstance(node, ast.Subscript):
            self.expressions((node.value, node.slice), inner)
        elif isinstance(node, ast.Slice):
            self.expressions((node.lower, node.upper, node.step), inner)
        elif isinstance(node, ast.ListComp | ast.SetComp | ast.GeneratorExp):
            self.comprehension(node.generators, (node.elt,), inner)
        elif isinstance(node, ast.DictComp):
            self.comprehension(node.generators, (node.key, node.value), inner)
        elif isinstance(node, ast.JoinedStr):
            self.fstring(node, inner)
        else:
            self.reject(node)
        self.nodes -= 1

    def expressions(self, nodes: Iterable[ast.expr | None], level: int) -> None:
        for node in nodes:
            if node is not None:
                self.expression(node, level)

    def read(self, node: ast.Name) -> None:
        name = node.id
        if name.startswith("_"):
            self.reject(node, f"names starting with '_' are not allowed ({name!r})")
        known = name in self.assigned or name in self.inputs or name in self.api
        if not known and name not in ALLOWED_BUILTINS:
            self.reject(
                node,
                f"name {name!r} is not defined; a program may read only its inputs, "
                "variables it assigned earlier, the API functions and the allowed builtins",
            )

    def operator(self, op: ast.operator, node: ast.AST) -> None:
        reason = _FORBIDDEN_OPERATORS.get(type(op))
        if reason is not None:
            self.reject(node, reason)

    def comprehension(
        self, generators: list[ast.comprehension], results: tuple[ast.expr, ...], level: int
    ) -> None:
        outer = self.assigned
        self.assigned = set(outer)  # comprehension variables do not leak out, as in Python
        for gen in generators:
            if gen.is_async:
                self.reject(gen.iter, "async code is not allowed")
            self.expression(gen.iter, level)
            self.target(gen.target, level)
            self.expressions(gen.ifs, level)
        self.expressions(results, level)
        self.assigned = outer

    def fstring(self, node: ast.JoinedStr, level: int) -> None:
        for part in node.values:
            if isinstance(part, ast.FormattedValue):
                self.expression(part.value, level + 1)
                spec = part.format_spec
                if spec is not None and not all(
                    isinstance(piece, ast.Constant) for piece in getattr(spec, "values", ())
                ):
                    self.reject(part, "f-string format specs with nested fields are not allowed")
            elif not isinstance(part, ast.Constant):
                self.reject(part)

    def reject(self, node: ast.AST, reason: str | None = None) -> NoReturn:
        if reason is None:
            reason = _REJECTED.get(type(node), f"{type(node).__name__} is not allowed")
        raise ProgramRejected(reason, getattr(node, "lineno", None))
