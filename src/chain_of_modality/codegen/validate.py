"""AST allow-list for untrusted robot programs: skills, literals, names, arithmetic, ``for`` over ``range``.

Programs come from the compiler or from a language model, so they are parsed and checked node by
node against what robot programs need, and everything else is refused. Every attribute access is
refused, not only underscored ones: with no ``.`` there is no way to reach ``__class__``,
``__globals__`` or ``__subclasses__``, and ``"{0.__class__}".format(x)``-style format-string
escapes are closed too (``.format`` is itself an attribute). Names are limited to the imported
skills, a few safe builtins and variables assigned earlier, so ``open``, ``exec``, ``getattr``
and friends are simply unknown names. Size limits keep a program from allocating huge constants
at compile time; what only shows at run time (a list doubled in a loop) is the sandbox's job.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Collection
from typing import NoReturn

from chain_of_modality.codegen.errors import ProgramRejectedError

SAFE_BUILTINS = ("range", "len", "min", "max", "abs", "round", "int", "float", "print")
SKILLS_MODULE = "skills"

MAX_SOURCE_CHARS = 100_000
MAX_NODES = 2000
MAX_DEPTH = 100  # nested AST levels; deeper nesting is refused before it can exhaust the C stack
MAX_STRING_CHARS = 10_000
MAX_ITEMS = 1000  # elements of one tuple or list literal
MAX_INT_DIGITS = 12
MAX_EXPONENT = 64  # largest constant exponent of ``**``
_SNIPPET_CHARS = 60
_FOLD_LIMIT = 10**30  # constant folding stops here: beyond it a value only needs to be "huge"

_ARITHMETIC = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.FloorDiv, ast.Mod, ast.Pow)
_UNARY = (ast.UAdd, ast.USub, ast.Not)
_CONSTANT_TYPES = (bool, int, float, str, type(None))
_STATEMENTS_REFUSED = {
    ast.While: "while loops are not allowed (use for _ in range(n))",
    ast.FunctionDef: "function definitions are not allowed",
    ast.AsyncFunctionDef: "function definitions are not allowed",
    ast.ClassDef: "class definitions are not allowed",
    ast.With: "with blocks are not allowed",
    ast.AsyncWith: "with blocks are not allowed",
    ast.Try: "try blocks are not allowed",
    ast.TryStar: "try blocks are not allowed",
    ast.Raise: "raise is not allowed",
    ast.Global: "global is not allowed",
    ast.Nonlocal: "nonlocal is not allowed",
    ast.Delete: "del is not allowed",
    ast.Return: "return is not allowed",
    ast.Break: "break is not allowed",
    ast.Continue: "continue is not allowed",
    ast.AnnAssign: "annotated assignments are not allowed",
    ast.AsyncFor: "async for is not allowed",
    ast.Match: "match is not allowed",
    ast.Assert: "assert is not allowed",
}
_EXPRESSIONS_REFUSED = {
    ast.Lambda: "lambda is not allowed",
    ast.JoinedStr: "f-strings are not allowed (they can embed expressions)",
    ast.FormattedValue: "f-strings are not allowed (they can embed expressions)",
    ast.ListComp: "comprehensions are not allowed",
    ast.SetComp: "comprehensions are not allowed",
    ast.DictComp: "comprehensions are not allowed",
    ast.GeneratorExp: "comprehensions are not allowed",
    ast.NamedExpr: "the walrus operator is not allowed",
    ast.Yield: "yield is not allowed",
    ast.YieldFrom: "yield is not allowed",
    ast.Await: "await is not allowed",
    ast.Starred: "starred expressions are not allowed",
    ast.Slice: "slices are not allowed",
    ast.Dict: "dict literals are not allowed",
    ast.Set: "set literals are not allowed",
}


def validate_program(source: str, skills: Collection[str], *, max_range: int = 1000) -> ast.Module:
    """Parse ``source`` and check it against the allow-list.

    Args:
        source: the program's Python text.
        skills: the skill names a program may import from ``skills``.
        max_range: largest constant argument of ``range``.

    Returns:
        The parsed module, for the caller to compile.

    Raises:
        ProgramRejectedError: the program breaks a rule; ``rule`` and ``line`` say which and where.
    """
    if len(source) > MAX_SOURCE_CHARS:
        raise ProgramRejectedError(
            "size", None, f"the program has {len(source)} characters, at most {MAX_SOURCE_CHARS} are allowed"
        )
    try:
        tree = ast.parse(source, filename="<program>")
    except SyntaxError as error:
        text = _shorten(error.text or "")
        raise ProgramRejectedError(
            "syntax", error.lineno, f"{error.msg}: {text}" if text else error.msg
        ) from None
    except (ValueError, MemoryError, RecursionError) as error:  # null bytes; a parser out of stack
        raise ProgramRejectedError("syntax", None, f"cannot parse the program: {error}") from None
    nodes = sum(1 for _ in ast.walk(tree))
    if nodes > MAX_NODES:
        raise ProgramRejectedError(
            "size", None, f"the program has {nodes} syntax nodes, at most {MAX_NODES} are allowed"
        )
    _Checker(source, frozenset(skills), max_range).module(tree)
    try:  # the compiler's own limits, e.g. more than 20 nested blocks
        compile(tree, "<program>", "exec")
    except (SyntaxError, RecursionError, MemoryError) as error:
        line = getattr(error, "lineno", None)
        raise ProgramRejectedError(
            "syntax", line, f"cannot compile the program: {getattr(error, 'msg', None) or error}"
        ) from None
    return tree


def _shorten(text: str) -> str:
    text = " ".join(text.split())
    return text if len(text) <= _SNIPPET_CHARS else text[: _SNIPPET_CHARS - 3] + "..."


def _fold(node: ast.expr) -> float | None:
    """The value of a constant numeric expression (``10**12``, ``-3``, ``2*500``), or None.

    Values past ``_FOLD_LIMIT`` come back as infinity without being computed, so folding a
    hostile ``2**64**64`` costs nothing.
    """
    if isinstance(node, ast.Constant):
        value = node.value
        return value if isinstance(value, int | float) and not isinstance(value, bool) else None
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        value = _fold(node.operand)
        return None if value is None else (-value if isinstance(node.op, ast.USub) else value)
    if not isinstance(node, ast.BinOp):
        return None
    left, right = _fold(node.left), _fold(node.right)
    if left is None or right is None:
        return None
    if math.isinf(left) or math.isinf(right):
        return math.inf
    try:
        if isinstance(node.op, ast.Pow):
            if abs(left) > 1 and right * math.log10(abs(left)) > math.log10(_FOLD_LIMIT):
                return math.inf
            value = left**right
        elif isinstance(node.op, ast.Mult):
            value = left * right
        elif isinstance(node.op, ast.Add):
            value = left + right
        elif isinstance(node.op, ast.Sub):
            value = left - right
        else:
            return None
    except (ArithmeticError, ValueError):
        return None
    if isinstance(value, complex):
        return None
    return math.inf if abs(value) > _FOLD_LIMIT else value


class _Checker:
    """One pass over the tree in program order, tracking which names are bound so far."""

    def __init__(self, source: str, skills: frozenset[str], max_range: int) -> None:
        self.source = source
        self.skills = skills
        self.max_range = max_range
        self.imported: set[str] = set()
        self.bound: set[str] = set()
        self.depth = 0

    def refuse(self, rule: str, node: ast.AST, what: str) -> NoReturn:
        snippet = _shorten(ast.get_source_segment(self.source, node) or "")
        raise ProgramRejectedError(rule, getattr(node, "lineno", None), f"{what}: {snippet}")

    def module(self, tree: ast.Module) -> None:
        for statement in tree.body:
            if isinstance(statement, ast.ImportFrom | ast.Import):
                self.import_(statement)
            else:
                self.statement(statement)

    def import_(self, node: ast.Import | ast.ImportFrom) -> None:
        if not isinstance(node, ast.ImportFrom) or node.module != SKILLS_MODULE or node.level:
            self.refuse("import", node, f"only 'from {SKILLS_MODULE} import <skill names>' is allowed")
        for alias in node.names:
            if alias.name == "*":
                self.refuse("import", node, "import the skills by name, not with *")
            if alias.name not in self.skills:
                known = ", ".join(sorted(self.skills))
                self.refuse("import", node, f"{alias.name!r} is not a skill (the skills are: {known})")
            if alias.asname not in (None, alias.name):
                self.refuse("import", node, f"import {alias.name} under its own name, not as {alias.asname}")
            self.imported.add(alias.name)

    def block(self, statements: list[ast.stmt]) -> None:
        self.depth += 1
        for statement in statements:
            self.statement(statement)
        self.depth -= 1

    def statement(self, node: ast.stmt) -> None:
        if self.depth > MAX_DEPTH:
            self.refuse("size", node, f"blocks nest deeper than {MAX_DEPTH} levels")
        if isinstance(node, ast.Expr):
            self.expression(node.value)
        elif isinstance(node, ast.Assign):
            self.expression(node.value)
            for target in node.targets:
                self.bind(target)
        elif isinstance(node, ast.AugAssign):
            if not isinstance(node.target, ast.Name):
                self.refuse("statement", node, "only plain names can be assigned")
            self.operator(node.op, node)
            self.expression(node.target)  # it is read as well as written
            self.expression(node.value)
            self.bind(node.target)
        elif isinstance(node, ast.For):
            self.for_(node)
        elif isinstance(node, ast.If):
            self.expression(node.test)
            self.block(node.body)
            self.block(node.orelse)
        elif isinstance(node, ast.Pass):
            pass
        elif isinstance(node, ast.Import | ast.ImportFrom):
            self.refuse("import", node, "imports belong at the top level of the program")
        else:
            what = _STATEMENTS_REFUSED.get(type(node), f"{type(node).__name__} statements are not allowed")
            self.refuse("statement", node, what)

    def for_(self, node: ast.For) -> None:
        if not (isinstance(node.iter, ast.Call) and isinstance(node.iter.func, ast.Name)):
            self.refuse("statement", node.iter, "a for loop may only run over range(...)")
        if node.iter.func.id != "range":
            self.refuse("statement", node.iter, "a for loop may only run over range(...)")
        if not isinstance(node.target, ast.Name):
            self.refuse("statement", node.target, "the loop variable must be a plain name")
        if node.orelse:
            self.refuse("statement", node.orelse[0], "for ... else is not allowed")
        self.expression(node.iter)
        self.bind(node.target)
        self.block(node.body)

    def bind(self, target: ast.expr) -> None:
        if isinstance(target, ast.Tuple | ast.List):
            for element in target.elts:
                self.bind(element)
            return
        if isinstance(target, ast.Starred):
            self.refuse("expression", target, "starred expressions are not allowed")
        if not isinstance(target, ast.Name):
            self.refuse("statement", target, "only plain names can be assigned")
        name = target.id
        if name.startswith("_") and name != "_":
            self.refuse("name", target, "names starting with '_' are not allowed")
        if name in self.imported or name in SAFE_BUILTINS:
            self.refuse("name", target, f"{name!r} is a skill or builtin and cannot be reassigned")
        self.bound.add(name)

    def operator(self, op: ast.operator | ast.unaryop, node: ast.AST) -> None:
        if not isinstance(op, _ARITHMETIC + _UNARY):
            self.refuse("expression", node, f"the operator {type(op).__name__} is not allowed")

    def expression(self, node: ast.expr) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self.refuse("size", node, f"expressions nest deeper than {MAX_DEPTH} levels")
        self.check(node)
        self.depth -= 1

    def check(self, node: ast.expr) -> None:
        if isinstance(node, ast.Constant):
            self.constant(node)
        elif isinstance(node, ast.Name):
            self.name(node)
        elif isinstance(node, ast.Attribute):
            self.refuse("attribute", node, "attribute access is not allowed")
        elif isinstance(node, ast.Call):
            self.call(node)
        elif isinstance(node, ast.Tuple | ast.List):
            if len(node.elts) > MAX_ITEMS:
                self.refuse(
                    "size", node, f"a literal has {len(node.elts)} items, at most {MAX_ITEMS} are allowed"
                )
            for element in node.elts:
                self.expression(element)
        elif isinstance(node, ast.Subscript):
            self.expression(node.value)
            index = node.slice
            if isinstance(index, ast.UnaryOp) and isinstance(index.op, ast.USub | ast.UAdd):
                index = index.operand
            if not isinstance(index, ast.Constant | ast.Name):
                self.refuse("expression", node, "only constant or name indices are allowed")
            self.expression(index)
        elif isinstance(node, ast.BinOp):
            self.operator(node.op, node)
            if isinstance(node.op, ast.Pow):
                exponent = _fold(node.right)
                if exponent is not None and exponent > MAX_EXPONENT:
                    self.refuse("size", node, f"constant exponents above {MAX_EXPONENT} are not allowed")
            self.expression(node.left)
            self.expression(node.right)
        elif isinstance(node, ast.UnaryOp):
            self.operator(node.op, node)
            self.expression(node.operand)
        elif isinstance(node, ast.BoolOp):
            for value in node.values:
                self.expression(value)
        elif isinstance(node, ast.Compare):
            self.expression(node.left)
            for value in node.comparators:
                self.expression(value)
        elif isinstance(node, ast.IfExp):
            self.expression(node.test)
            self.expression(node.body)
            self.expression(node.orelse)
        else:
            what = _EXPRESSIONS_REFUSED.get(type(node), f"{type(node).__name__} expressions are not allowed")
            self.refuse("expression", node, what)

    def constant(self, node: ast.Constant) -> None:
        value = node.value
        if not isinstance(value, _CONSTANT_TYPES):
            self.refuse("expression", node, f"{type(value).__name__} literals are not allowed")
        if isinstance(value, str) and len(value) > MAX_STRING_CHARS:
            self.refuse(
                "size", node, f"a string has {len(value)} characters, at most {MAX_STRING_CHARS} are allowed"
            )
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**MAX_INT_DIGITS:
            self.refuse("size", node, f"integer constants have at most {MAX_INT_DIGITS} digits")

    def name(self, node: ast.Name, shown: ast.AST | None = None) -> None:
        """Refuse a name that is private or not bound; ``shown`` is the node quoted (a whole call)."""
        name = node.id
        if name.startswith("_") and name != "_":
            self.refuse("name", shown or node, "names starting with '_' are not allowed")
        if name not in self.imported and name not in SAFE_BUILTINS and name not in self.bound:
            self.refuse(
                "name",
                shown or node,
                f"{name!r} is not an imported skill, a safe builtin or a variable assigned earlier",
            )

    def call(self, node: ast.Call) -> None:
        func = node.func
        if not isinstance(func, ast.Name):
            if isinstance(func, ast.Attribute | ast.Lambda):
                self.expression(func)
            self.refuse("call", node, "only skills and safe builtins can be called")
        self.name(func, shown=node)
        if func.id not in self.imported and func.id not in SAFE_BUILTINS:
            self.refuse(
                "call", node, f"{func.id!r} is a variable; only skills and safe builtins can be called"
            )
        for argument in node.args:
            if isinstance(argument, ast.Starred):
                self.refuse("call", argument, "starred arguments are not allowed")
            self.expression(argument)
        for keyword in node.keywords:
            if keyword.arg is None:
                self.refuse("call", keyword.value, "**keyword unpacking is not allowed")
            self.expression(keyword.value)
        if func.id == "range":
            self.range_(node)

    def range_(self, node: ast.Call) -> None:
        if node.keywords or not 1 <= len(node.args) <= 3:
            self.refuse("range", node, "range takes 1 to 3 positional arguments")
        for argument in node.args:
            value = _fold(argument)
            if value is not None and value > self.max_range:
                self.refuse("range", argument, f"range arguments above {self.max_range} are not allowed")
