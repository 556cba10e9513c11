"""AST allow-list for untrusted robot programs: skills, literals, names, arithmetic, loops, helper functions.

Programs come from the compiler or from a language model, so they are parsed and checked node by
node against what robot programs need, and everything else is refused. Every attribute access is
refused but ``skills.Grasp`` after ``import skills`` (rewritten to ``Grasp`` before anything runs):
with no ``.`` there is no way to reach ``__class__``, ``__globals__`` or ``__subclasses__``, and
``"{0.__class__}".format(x)``-style escapes are closed too. Names are limited to the imported
skills, a few safe builtins, functions the program defines and variables assigned earlier, so
``open``, ``exec``, ``getattr`` and friends are simply unknown names. Skills and the program's own
functions can only be called, never passed around (``max(..., key=Find)``). Functions live at the
top level (no closures), call no function in a cycle (no recursion) and are the only place for
``return``; a ``while`` loop needs a condition on a variable its body changes; f-strings take only
short constant format specs. Size and depth limits keep a program from allocating huge constants
or exhausting the checker's stack; what only shows at run time (a list doubled in a loop, a power
of a variable) is bounded by the sandbox's budgets.
"""

from __future__ import annotations

import ast
import math
import re
import warnings
from collections.abc import Collection
from typing import NoReturn

from chain_of_modality.codegen.errors import ProgramRejectedError

SAFE_BUILTINS = ("range", "len", "min", "max", "abs", "round", "int", "float", "print")
SKILLS_MODULE = "skills"

MAX_SOURCE_CHARS = 100_000
MAX_NODES = 2000
MAX_DEPTH = 100  # nested AST levels, measured without recursion before anything else walks the tree
MAX_STRING_CHARS = 10_000
MAX_ITEMS = 1000  # elements of one tuple or list literal
MAX_RANGE = 1000  # numbers one range() may give, checked here where constant and in the sandbox where not
MAX_INT_DIGITS = 12
MAX_EXPONENT = 64  # largest constant exponent of ``**``
MAX_ROUND_DIGITS = 30  # largest |ndigits| of ``round``: round(7, -10**9) computes 10**(10**9)
MAX_FORMAT_WIDTH = 100  # largest width or precision in an f-string's format spec
_SNIPPET_CHARS = 60
_FOLD_LIMIT = 10**30  # constant folding stops here: beyond it a value only needs to be "huge"
# [[fill]align][sign][z][#][0][width][grouping][.precision][type], as format() reads a spec.
_FORMAT_SPEC = re.compile(
    r"(?:.?[<>=^])?[+\- ]?z?#?0?(?P<width>\d*)[,_]?(?:\.(?P<precision>\d+))?[bcdeEfFgGnosxX%]?", re.DOTALL
)

_ARITHMETIC = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.FloorDiv, ast.Mod, ast.Pow)
_UNARY = (ast.UAdd, ast.USub, ast.Not)
_CONSTANT_TYPES = (bool, int, float, str, type(None))
_STATEMENTS_REFUSED = {
    ast.AsyncFunctionDef: "async functions are not allowed",
    ast.ClassDef: "class definitions are not allowed",
    ast.With: "with blocks are not allowed",
    ast.AsyncWith: "with blocks are not allowed",
    ast.Try: "try blocks are not allowed",
    ast.TryStar: "try blocks are not allowed",
    ast.Raise: "raise is not allowed",
    ast.Global: "global is not allowed",
    ast.Nonlocal: "nonlocal is not allowed",
    ast.Delete: "del is not allowed",
    ast.Break: "break is not allowed",
    ast.Continue: "continue is not allowed",
    ast.AnnAssign: "annotated assignments are not allowed",
    ast.AsyncFor: "async for is not allowed",
    ast.Match: "match is not allowed",
    ast.Assert: "assert is not allowed",
}
_EXPRESSIONS_REFUSED = {
    ast.Lambda: "lambda is not allowed",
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


def program_text(data: bytes) -> str:
    """A program file's bytes as text, refused (rule ``syntax``) if too long or not UTF-8.

    Raises:
        ProgramRejectedError: the bytes are not a program the validator could read.
    """
    if len(data) > 4 * MAX_SOURCE_CHARS:  # a UTF-8 character is at most 4 bytes
        raise ProgramRejectedError(
            "size",
            None,
            f"the program has {len(data)} bytes, at most {MAX_SOURCE_CHARS} characters are allowed",
        )
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        raise ProgramRejectedError(
            "syntax", line, f"the program is not UTF-8 text (byte {error.start} is {data[error.start]:#04x})"
        ) from None


def validate_program(source: str, skills: Collection[str], *, max_range: int = MAX_RANGE) -> ast.Module:
    """Parse ``source`` and check it against the allow-list.

    Every input gives a module or a refusal: a program too deep or too large for the checker
    itself is refused by rule ``size``, never a traceback.

    Args:
        source: the program's Python text.
        skills: the skill names a program may import from ``skills``.
        max_range: largest |constant argument| of ``range`` (the sandbox bounds its length too).

    Returns:
        The checked module, normalised for the sandbox: ``import skills`` becomes ``from skills
        import`` of the skills it uses, ``skills.Grasp`` becomes ``Grasp``, an ``if __name__ ==
        '__main__':`` block becomes its body, and annotations are dropped.

    Raises:
        ProgramRejectedError: the program breaks a rule; ``rule`` and ``line`` say which and where.
    """
    if len(source) > MAX_SOURCE_CHARS:
        raise ProgramRejectedError(
            "size", None, f"the program has {len(source)} characters, at most {MAX_SOURCE_CHARS} are allowed"
        )
    if "\x00" in source:
        line = source[: source.index("\x00")].count("\n") + 1
        raise ProgramRejectedError("syntax", line, "the program contains a NUL character")
    tree = _parse(source)
    _check_size(tree)
    try:
        tree = ast.fix_missing_locations(_Normaliser(frozenset(skills)).visit(tree))
        _Checker(source, frozenset(skills), max_range).module(tree)
        with warnings.catch_warnings():  # "perhaps you missed a comma?" is no business of the host's stderr
            warnings.simplefilter("ignore", SyntaxWarning)
            compile(tree, "<program>", "exec")  # the compiler's own limits, e.g. more than 20 nested blocks
    except (RecursionError, MemoryError):
        raise ProgramRejectedError("size", None, "the program is too large or too deeply nested") from None
    except SyntaxError as error:
        raise ProgramRejectedError(
            "syntax", error.lineno, f"cannot compile the program: {error.msg}"
        ) from None
    return tree


def _parse(source: str) -> ast.Module:
    try:
        return ast.parse(source, filename="<program>")
    except SyntaxError as error:
        text = _shorten(error.text or "")
        raise ProgramRejectedError(
            "syntax", error.lineno, f"{error.msg}: {text}" if text else error.msg
        ) from None
    except (ValueError, MemoryError, RecursionError) as error:  # surrogates; a parser out of stack
        raise ProgramRejectedError(
            "syntax", None, f"cannot parse the program: {_shorten(str(error))}"
        ) from None


def _check_size(tree: ast.Module) -> None:
    """Count nodes and nesting with an explicit stack, so no later recursion can run out of it."""
    nodes = 0
    stack: list[tuple[ast.AST, int]] = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        nodes += 1
        if nodes > MAX_NODES:
            raise ProgramRejectedError(
                "size",
                None,
                f"the program has over {MAX_NODES} syntax nodes, at most {MAX_NODES} are allowed",
            )
        if depth > MAX_DEPTH:
            raise ProgramRejectedError(
                "size", getattr(node, "lineno", None), f"the program nests deeper than {MAX_DEPTH} levels"
            )
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))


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


def _is_main_guard(node: ast.stmt) -> bool:
    """``if __name__ == '__main__':`` with no ``else``, as models end a script."""
    test = getattr(node, "test", None)
    return (
        isinstance(node, ast.If)
        and not node.orelse
        and isinstance(test, ast.Compare)
        and isinstance(test.left, ast.Name)
        and test.left.id == "__name__"
        and len(test.ops) == 1
        and isinstance(test.ops[0], ast.Eq)
        and isinstance(test.comparators[0], ast.Constant)
        and test.comparators[0].value == "__main__"
    )


class _Normaliser(ast.NodeTransformer):
    """Rewrites the forms models write into the plain ones the checker knows; nothing else changes."""

    def __init__(self, skills: frozenset[str]) -> None:
        self.skills = skills

    def visit_Module(self, node: ast.Module) -> ast.Module:
        body: list[ast.stmt] = []
        for statement in node.body:
            body.extend(statement.body if _is_main_guard(statement) else [statement])
        used = sorted(
            {
                child.attr
                for child in ast.walk(node)
                if isinstance(child, ast.Attribute)
                and isinstance(child.value, ast.Name)
                and child.value.id == SKILLS_MODULE
                and child.attr in self.skills
            }
        )
        node.body = []
        for statement in body:
            if isinstance(statement, ast.Import) and [(a.name, a.asname) for a in statement.names] == [
                (SKILLS_MODULE, None)
            ]:
                if used:
                    names = [ast.alias(name) for name in used]
                    node.body.append(ast.copy_location(ast.ImportFrom(SKILLS_MODULE, names, 0), statement))
                continue
            node.body.append(self.visit(statement))
        return node

    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        if isinstance(node.value, ast.Name) and node.value.id == SKILLS_MODULE and node.attr in self.skills:
            return ast.copy_location(ast.Name(node.attr, node.ctx), node)
        return self.generic_visit(node)

    def visit_FunctionDef(self, node: ast.FunctionDef) -> ast.FunctionDef:
        node.returns = None
        for argument in (*node.args.posonlyargs, *node.args.args, *node.args.kwonlyargs):
            argument.annotation = None
        return self.generic_visit(node)


class _Checker:
    """One pass over the tree in program order, tracking which names are bound so far."""

    def __init__(self, source: str, skills: frozenset[str], max_range: int) -> None:
        self.source = source
        self.skills = skills
        self.max_range = max_range
        self.imported: set[str] = set()
        self.bound: set[str] = set()
        self.declared: dict[str, ast.FunctionDef] = {}  # every top-level function, by name
        self.defined: set[str] = set()  # functions defined so far
        self.calls: dict[str, set[str]] = {}  # function -> the program's functions it calls
        self.function: str | None = None  # the function being checked

    def refuse(self, rule: str, node: ast.AST, what: str) -> NoReturn:
        snippet = _shorten(ast.get_source_segment(self.source, node) or "")
        raise ProgramRejectedError(rule, getattr(node, "lineno", None), f"{what}: {snippet}")

    def module(self, tree: ast.Module) -> None:
        for statement in tree.body:
            if isinstance(statement, ast.FunctionDef):
                if statement.name in self.declared:
                    self.refuse("name", statement, f"the function {statement.name!r} is defined twice")
                self.declared[statement.name] = statement
        for statement in tree.body:
            if isinstance(statement, ast.ImportFrom | ast.Import):
                self.import_(statement)
            elif isinstance(statement, ast.FunctionDef):
                self.function_(statement)
            else:
                self.statement(statement)
        self.no_recursion()

    def import_(self, node: ast.Import | ast.ImportFrom) -> None:
        if not isinstance(node, ast.ImportFrom) or node.module != SKILLS_MODULE or node.level:
            self.refuse(
                "import",
                node,
                f"only 'from {SKILLS_MODULE} import <skill names>' or 'import skills' is allowed",
            )
        for alias in node.names:
            if alias.name == "*":
                self.refuse("import", node, "import the skills by name, not with *")
            if alias.name not in self.skills:
                known = ", ".join(sorted(self.skills))
                self.refuse("import", node, f"{alias.name!r} is not a skill (the skills are: {known})")
            if alias.asname not in (None, alias.name):
                self.refuse("import", node, f"import {alias.name} under its own name, not as {alias.asname}")
            if alias.name in self.declared:
                self.refuse("name", node, f"{alias.name!r} is a skill and cannot be a function's name")
            self.imported.add(alias.name)

    def function_(self, node: ast.FunctionDef) -> None:
        """A top-level helper: plain parameters, checked defaults, a body in its own scope."""
        if node.decorator_list:
            self.refuse("statement", node.decorator_list[0], "decorators are not allowed")
        arguments = node.args
        if arguments.vararg or arguments.kwarg:
            self.refuse("statement", node, "*args and **kwargs parameters are not allowed")
        for default in (*arguments.defaults, *(d for d in arguments.kw_defaults if d is not None)):
            self.expression(default)
        self.check_name(node.name, node)
        outer = self.bound
        self.bound = set(outer)
        self.function = node.name
        self.calls[node.name] = set()
        for argument in (*arguments.posonlyargs, *arguments.args, *arguments.kwonlyargs):
            self.check_name(argument.arg, argument)
            self.bound.add(argument.arg)
        self.block(node.body)
        self.function = None
        self.bound = outer
        self.defined.add(node.name)

    def no_recursion(self) -> None:
        """Refuse a cycle of calls between the program's functions (a function calling itself included)."""
        done: set[str] = set()

        def visit(name: str, path: list[str]) -> None:
            if name in path:
                cycle = " -> ".join([*path[path.index(name) :], name])
                self.refuse(
                    "statement", self.declared[path[path.index(name)]], f"recursion is not allowed ({cycle})"
                )
            if name in done:
                return
            for callee in sorted(self.calls.get(name, ())):
                visit(callee, [*path, name])
            done.add(name)

        for name in sorted(self.calls):
            visit(name, [])

    def block(self, statements: list[ast.stmt]) -> None:
        for statement in statements:
            self.statement(statement)

    def statement(self, node: ast.stmt) -> None:
        if isinstance(node, ast.Expr):
            self.expression(node.value)
        elif isinstance(node, ast.Assign):
            self.expression(node.value)
            for target in node.targets:
                self.bind(target)
        elif isinstance(node, ast.AugAssign):
            self.aug_assign(node)
        elif isinstance(node, ast.For):
            self.for_(node)
        elif isinstance(node, ast.While):
            self.while_(node)
        elif isinstance(node, ast.If):
            self.expression(node.test)
            self.block(node.body)
            self.block(node.orelse)
        elif isinstance(node, ast.Pass):
            pass
        elif isinstance(node, ast.Return):
            if self.function is None:
                self.refuse("statement", node, "return is only allowed inside a function")
            if node.value is not None:
                self.expression(node.value)
        elif isinstance(node, ast.Import | ast.ImportFrom):
            self.refuse("import", node, "imports belong at the top level of the program")
        elif isinstance(node, ast.FunctionDef):
            self.refuse(
                "statement", node, "functions are defined at the top level only (no nested functions)"
            )
        else:
            what = _STATEMENTS_REFUSED.get(type(node), f"{type(node).__name__} statements are not allowed")
            self.refuse("statement", node, what)

    def aug_assign(self, node: ast.AugAssign) -> None:
        if not isinstance(node.target, ast.Name):
            self.refuse("statement", node, "only plain names can be assigned")
        self.check_name(node.target.id, node.target)
        self.operator(node.op, node)
        self.power(node.op, node.value, node)
        self.expression(node.target)  # it is read as well as written
        self.expression(node.value)
        self.bind(node.target)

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

    def while_(self, node: ast.While) -> None:
        """A loop on a counter: its condition reads a variable that its body assigns."""
        if node.orelse:
            self.refuse("statement", node.orelse[0], "while ... else is not allowed")
        read = {child.id for child in ast.walk(node.test) if isinstance(child, ast.Name)}
        written = {
            child.id
            for statement in node.body
            for child in ast.walk(statement)
            if isinstance(child, ast.Name) and isinstance(child.ctx, ast.Store)
        }
        if not read & written:
            self.refuse(
                "statement",
                node,
                "a while loop needs a condition on a variable its body changes (while n < 3: ... n += 1)",
            )
        self.expression(node.test)
        self.block(node.body)

    def check_name(self, name: str, node: ast.AST) -> None:
        """Refuse binding a private name or the name of a skill, builtin or function."""
        if name.startswith("_") and name != "_":
            self.refuse("name", node, "names starting with '_' are not allowed")
        if name in self.imported or name in SAFE_BUILTINS or name == SKILLS_MODULE:
            self.refuse("name", node, f"{name!r} is a skill or builtin and cannot be reassigned")
        if name in self.declared and not isinstance(node, ast.FunctionDef):
            self.refuse("name", node, f"{name!r} is a function and cannot be reassigned")

    def bind(self, target: ast.expr) -> None:
        if isinstance(target, ast.Tuple | ast.List):
            for element in target.elts:
                self.bind(element)
            return
        if isinstance(target, ast.Starred):
            self.refuse("expression", target, "starred expressions are not allowed")
        if not isinstance(target, ast.Name):
            self.refuse("statement", target, "only plain names can be assigned")
        self.check_name(target.id, target)
        self.bound.add(target.id)

    def operator(self, op: ast.operator | ast.unaryop, node: ast.AST) -> None:
        if not isinstance(op, _ARITHMETIC + _UNARY):
            self.refuse("expression", node, f"the operator {type(op).__name__} is not allowed")

    def power(self, op: ast.operator, exponent: ast.expr, node: ast.AST) -> None:
        """Refuse a constant exponent above ``MAX_EXPONENT`` (``**`` and ``**=`` alike)."""
        if isinstance(op, ast.Pow):
            value = _fold(exponent)
            if value is not None and value > MAX_EXPONENT:
                self.refuse("size", node, f"constant exponents above {MAX_EXPONENT} are not allowed")

    def expression(self, node: ast.expr) -> None:
        if isinstance(node, ast.Constant):
            self.constant(node)
        elif isinstance(node, ast.Name):
            self.name(node)
            if node.id in self.imported or node.id in self.declared:
                self.refuse("call", node, "skills and the program's functions can only be called")
        elif isinstance(node, ast.Attribute):
            if isinstance(node.value, ast.Name) and node.value.id == SKILLS_MODULE:
                known = ", ".join(sorted(self.skills))
                self.refuse("attribute", node, f"{node.attr!r} is not a skill (the skills are: {known})")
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
            self.binary(node)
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
        elif isinstance(node, ast.JoinedStr):
            for value in node.values:
                self.expression(value)
        elif isinstance(node, ast.FormattedValue):
            self.formatted(node)
        else:
            what = _EXPRESSIONS_REFUSED.get(type(node), f"{type(node).__name__} expressions are not allowed")
            self.refuse("expression", node, what)

    def binary(self, node: ast.BinOp) -> None:
        self.operator(node.op, node)
        self.power(node.op, node.right, node)
        if isinstance(node.op, ast.Pow) and _fold(node) == math.inf:
            self.refuse("size", node, "this constant power is too large")
        if isinstance(node.op, ast.Mod) and (
            isinstance(node.left, ast.JoinedStr)
            or (isinstance(node.left, ast.Constant) and isinstance(node.left.value, str))
        ):
            self.refuse("expression", node, "string formatting with % is not allowed (use an f-string)")
        self.expression(node.left)
        self.expression(node.right)

    def formatted(self, node: ast.FormattedValue) -> None:
        """An f-string's ``{value:spec}``: the value checked, the spec constant, short and well formed."""
        self.expression(node.value)
        spec = node.format_spec
        if spec is None:
            return
        if not all(isinstance(part, ast.Constant) for part in getattr(spec, "values", [spec])):
            self.refuse("expression", node, "an f-string's format spec must be constant (no nested {...})")
        text = "".join(part.value for part in spec.values)
        match = _FORMAT_SPEC.fullmatch(text)
        if match is None:
            self.refuse("expression", node, f"{text!r} is not a format spec")
        for part in ("width", "precision"):
            digits = match.group(part) or "0"
            if len(digits) > 3 or int(digits) > MAX_FORMAT_WIDTH:
                self.refuse("size", node, f"format {part}s above {MAX_FORMAT_WIDTH} are not allowed")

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
        known = self.imported | self.bound | self.defined
        if self.function is not None:
            known = known | self.declared.keys()  # looked up when called, after every def has run
        if name not in known and name not in SAFE_BUILTINS:
            self.refuse(
                "name",
                shown or node,
                f"{name!r} is not an imported skill, a safe builtin, a function defined earlier "
                "or a variable assigned earlier",
            )

    def call(self, node: ast.Call) -> None:
        func = node.func
        if not isinstance(func, ast.Name):
            if isinstance(func, ast.Attribute | ast.Lambda):
                self.expression(func)
            self.refuse("call", node, "only skills, safe builtins and the program's functions can be called")
        self.name(func, shown=node)
        if func.id not in self.imported and func.id not in SAFE_BUILTINS and func.id not in self.declared:
            self.refuse(
                "call",
                node,
                f"{func.id!r} is a variable; only skills, safe builtins and functions can be called",
            )
        if func.id in self.declared and self.function is not None:
            self.calls[self.function].add(func.id)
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
        if func.id == "round" and len(node.args) == 2:
            digits = _fold(node.args[1])
            if digits is not None and abs(digits) > MAX_ROUND_DIGITS:
                self.refuse("size", node, f"round() takes at most {MAX_ROUND_DIGITS} digits either way")

    def range_(self, node: ast.Call) -> None:
        if node.keywords or not 1 <= len(node.args) <= 3:
            self.refuse("range", node, "range takes 1 to 3 positional arguments")
        for argument in node.args:
            value = _fold(argument)
            if value is not None and abs(value) > self.max_range:
                self.refuse(
                    "range",
                    argument,
                    f"range arguments beyond -{self.max_range}..{self.max_range} are not allowed",
                )
