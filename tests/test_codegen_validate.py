"""The allow-list: what robot programs need is accepted, everything else refused with its rule and line."""

from __future__ import annotations

import ast
import textwrap

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from chain_of_modality.codegen import ProgramRejectedError, validate_program
from chain_of_modality.codegen.validate import MAX_NODES, MAX_SOURCE_CHARS, program_text
from chain_of_modality.errors import ChainOfModalityError, ProgramValidationError
from chain_of_modality.plan.skills import PROGRAM_SKILLS as SKILL_NAMES

SKILLS = SKILL_NAMES

PAPER_LISTING = """
from skills import Find, Move_to, Grasp, Twist, Release

cap = Find('cap')
Grasp('right', 'bottle', 85)
for _ in range(3):
    Move_to('left', cap)
    Grasp('left', 'cap', 80)
    Twist('left', 'counterclockwise', 120)
    Release('left')
    Twist('left', 'clockwise', 120)
"""

MODEL_PROGRAM = """
import skills


def open_cap(turns: int, force: float = 80) -> None:
    \"\"\"Unscrew the cap.\"\"\"
    count = 0
    while count < turns:
        skills.Grasp('right', 'cap', force)
        skills.Twist('right', 'counterclockwise', 120)
        skills.Release('right')
        count += 1
        print(f"turn {count} of {turns}: force={force:.1f}, {count / turns:>6.1%}")


def main():
    bottle = skills.Find('bottle')
    print(f"bottle at {bottle!r}")
    skills.Grasp('left', 'bottle', 85)
    open_cap(3)


if __name__ == "__main__":
    main()
"""
"""A program as models write it (the model-path issue): every form the allow-list grew for it."""

ACCEPTED = {
    "paper listing": PAPER_LISTING,
    "keyword arguments": "from skills import Grasp, Wipe\nGrasp(arm='right', object='cap', force=80)\n"
    "Wipe('left', 'board', force=40, direction='left')\n",
    "a position in a variable": "from skills import Find, Move_to\np = Find('x')\nMove_to('left', p)\n",
    "arithmetic on a coordinate": """
        from skills import Find, Move_to
        p = Find('x')
        z = p[2] + 0.05 * 2
        above = (p[0], p[1], z)
        Move_to('left', above)
        Move_to('left', (p[0], p[-2], -z))
        """,
    "nested for and if": """
        from skills import Hit, Press
        n = 2
        for i in range(1, 4):
            for _ in range(n):
                if i % 2 == 0 and not i > 3:
                    Hit('right', 'drum', 90 if i == 2 else 30)
                elif i == 3:
                    Press('left', 'cube', min(100, max(0, i * 20)))
                else:
                    pass
        """,
    "unpacking, augmented assignment, safe builtins": """
        from skills import Find, Twist
        x, y, z = Find('cap')
        turns = 0
        for k in range(0, 10, 2):
            turns += 1
        print('turns', turns, len([1, 2]), abs(-x), round(y, 2), int(z), float(turns) ** 2)
        Twist('left', 'clockwise', 120 * turns)
        """,
    "the exponent limit itself": "x = 2 ** 64\ny = -(10**11) + 999999999999\n",
    "as models write it: import skills, helpers, a counted while, f-strings, a main guard": MODEL_PROGRAM,
    "a helper defined after the function that calls it": "def main():\n    helper(2)\n"
    "def helper(n):\n    return n * 2\nmain()\n",
}

# (program, rule, line): one or more per rule.
REFUSED = [
    ("import os", "import", 1),
    ("from skills import Grasp, os", "import", 1),
    ("from skills import *", "import", 1),
    ("from skills import Grasp as grab", "import", 1),
    ("from .skills import Grasp", "import", 1),
    ("x = 1\nfor _ in range(2):\n    from skills import Grasp", "import", 3),
    ("x = 1\ny = x.real", "attribute", 2),
    ("from skills import Grasp\nGrasp.__globals__", "attribute", 2),
    ("'{0.__class__}'.format(1)", "attribute", 1),
    ("from skills import Find\np = Find('x')\np()", "call", 3),
    ("from skills import Grasp\nf = Grasp\nf('left')", "call", 2),
    ("from skills import Find\nx = max(1, 2, key=Find)", "call", 2),
    ("from skills import Grasp\nprint(f'{Grasp}')", "call", 2),
    ("def f():\n    pass\ng = f", "call", 3),
    ("from skills import Grasp\nargs = ['left']\nGrasp(*args)", "call", 3),
    ("from skills import Grasp\nkw = 1\nGrasp('left', **kw)", "call", 3),
    ("x = [1]\nx[0]()", "call", 2),
    ("open('/etc/passwd')", "name", 1),
    ("exec('1')", "name", 1),
    ("y = x + 1", "name", 1),
    ("__import__('os')", "name", 1),
    ("_private = 3", "name", 1),
    ("from skills import Grasp\nGrasp = 3", "name", 2),
    ("range = 3", "name", 1),
    ("from skills import Grasp\nGrasp += 1", "name", 2),
    ("while True:\n    pass", "statement", 1),
    ("def f():\n    return f()", "statement", 1),
    ("def a():\n    b()\ndef b():\n    a()", "statement", 1),
    ("def f():\n    def g():\n        pass", "statement", 2),
    ("x = 1\nreturn x", "statement", 2),
    ("def f(*args):\n    pass", "statement", 1),
    ("def f():\n    pass\ndef f():\n    pass", "name", 3),
    ("f()\ndef f():\n    pass", "name", 1),
    ("n = 0\nwhile n < 3:\n    print(n)", "statement", 2),
    ("import skills as s", "import", 1),
    ("import skills\nskills.Jump(1)", "attribute", 2),
    ("import skills\nx = skills", "name", 2),
    ("x = 1\nclass A:\n    pass", "statement", 2),
    ("x = 1\ndel x", "statement", 2),
    ("global x", "statement", 1),
    ("for _ in [1, 2]:\n    pass", "statement", 1),
    ("for _ in range(3):\n    pass\nelse:\n    pass", "statement", 4),
    ("x = [0]\nx[0] = 1", "statement", 2),
    ("x = 1\nfor _ in range(3):\n    break", "statement", 3),
    ("f = lambda: 0", "expression", 1),
    ("x = [i for i in range(3)]", "expression", 1),
    ("x = 1\ns = f'{x:{x}}'", "expression", 2),
    ("x = 1\ns = f'{x:>1000000}'", "size", 2),
    ("x = '%0999999999d' % 1", "expression", 1),
    ("print(y := 3)", "expression", 1),
    ("x = {'a': 1}", "expression", 1),
    ("x = [1, 2, 3]\ny = x[0:2]", "expression", 2),
    ("x = 1 << 3", "expression", 1),
    ("x = b'raw'", "expression", 1),
    ("yield 1", "expression", 1),
    ("for _ in range(1001):\n    pass", "range", 1),
    ("for _ in range(10**12):\n    pass", "range", 1),
    ("for _ in range(-10**12, 0):\n    pass", "range", 1),
    ("x = 5\nfor _ in range(x, 2000):\n    pass", "range", 2),
    ("x = range(1, 2, 3, 4)", "range", 1),
    ("x = range(stop=3)", "range", 1),
    ("x = 1000000000000", "size", 1),
    ("x = 2 ** 65", "size", 1),
    ("x = 2\nx **= 100", "size", 2),
    ("x = ((2 ** 64) ** 64) ** 64", "size", 1),
    ("x = round(7, -10**9)", "size", 1),
    ("x = 3 ** (10 * 10)", "size", 1),
    ("x = 'a'\ny = '" + "b" * 10_001 + "'", "size", 2),
    ("x = (" + "0, " * 1001 + ")", "size", 1),
    ("x = " + "-" * 150 + "1", "size", 1),
    ("x = 1 +", "syntax", 1),
    ("x = 1\n  y = 2", "syntax", 2),
]


@pytest.mark.parametrize("source", ACCEPTED.values(), ids=ACCEPTED.keys())
def test_accepted_programs(source):
    tree = validate_program(textwrap.dedent(source), SKILLS)
    assert isinstance(tree, ast.Module)


@pytest.mark.parametrize(
    ("source", "rule", "line"), REFUSED, ids=[f"{r}-{i}" for i, (_, r, _) in enumerate(REFUSED)]
)
def test_refused_programs_name_rule_and_line(source, rule, line):
    with pytest.raises(ProgramRejectedError) as caught:
        validate_program(source, SKILLS)
    assert (caught.value.rule, caught.value.line) == (rule, line), str(caught.value)
    assert str(caught.value).startswith(f"program refused (rule '{rule}', line {line}): ")
    assert "\n" not in str(caught.value)


def test_message_names_rule_line_and_snippet():
    with pytest.raises(ProgramRejectedError) as caught:
        validate_program("from skills import Grasp\nx = 1\ny = ().__class__\n", SKILLS)
    assert (
        str(caught.value)
        == "program refused (rule 'attribute', line 3): attribute access is not allowed: ().__class__"
    )
    assert isinstance(caught.value, ProgramValidationError)
    assert isinstance(caught.value, ChainOfModalityError)


def test_long_snippets_are_shortened():
    with pytest.raises(ProgramRejectedError) as caught:
        validate_program("x = 1\nopen(" + " + ".join(["'abcdef'"] * 20) + ")", SKILLS)
    assert caught.value.detail.startswith("'open' is not an imported skill, a safe builtin, a function")
    assert caught.value.detail.endswith("...")
    assert len(caught.value.detail.split(": ", 1)[1]) == 60


def test_unknown_skill_import_lists_the_skills():
    with pytest.raises(ProgramRejectedError, match=r"'Jump' is not a skill \(the skills are: Find, Grasp\)"):
        validate_program("from skills import Jump", ("Grasp", "Find"))


def test_names_must_be_assigned_before_they_are_read():
    validate_program("x = 1\nif x:\n    y = 2\nprint(y)\n", SKILLS)  # bound in a branch: a run-time matter
    with pytest.raises(ProgramRejectedError) as caught:
        validate_program("for _ in range(2):\n    print(total)\n    total = 1\n", SKILLS)
    assert (caught.value.rule, caught.value.line) == ("name", 2)


def test_max_range_is_configurable():
    validate_program("for _ in range(5000):\n    pass", SKILLS, max_range=5000)
    with pytest.raises(ProgramRejectedError, match=r"range arguments beyond -10\.\.10 are not allowed: 11"):
        validate_program("for _ in range(11):\n    pass", SKILLS, max_range=10)


def test_whole_program_limits_have_no_line():
    with pytest.raises(ProgramRejectedError) as caught:
        validate_program("#" * (MAX_SOURCE_CHARS + 1), SKILLS)
    assert (caught.value.rule, caught.value.line) == ("size", None)
    assert str(caught.value).startswith("program refused (rule 'size'): the program has 100001 characters")
    many = "\n".join(f"x{i} = {i}" for i in range(MAX_NODES // 3 + 1))  # 3 nodes a line, plus the module
    with pytest.raises(ProgramRejectedError, match=f"at most {MAX_NODES} are allowed") as caught:
        validate_program(many, SKILLS)
    assert (caught.value.rule, caught.value.line) == ("size", None)


def test_compiler_limits_are_refused_as_syntax():
    nested = "".join(" " * i + "for _ in range(2):\n" for i in range(21)) + " " * 21 + "pass\n"
    with pytest.raises(ProgramRejectedError, match="too many statically nested blocks") as caught:
        validate_program(nested, SKILLS)
    assert caught.value.rule == "syntax"


def test_model_forms_are_normalised_to_the_plain_program_the_sandbox_runs():
    tree = validate_program(
        textwrap.dedent(ACCEPTED[next(k for k in ACCEPTED if k.startswith("as models"))]), SKILLS
    )
    text = ast.unparse(tree)
    assert text.startswith("from skills import Find, Grasp, Release, Twist\n")
    assert "skills." not in text and "__name__" not in text and "->" not in text
    assert text.endswith("\nmain()")


@pytest.mark.parametrize(
    ("source", "rule", "line"),
    [
        (b"x = 1\n\xff\xfe = 2\n", "syntax", 2),
        ("x = 1\ny = '\x00'\n", "syntax", 2),
        ("x = 2 ** " + "-" * 995 + "1\n", "size", 1),
        ("x = " + "-" * 100_000 + "1\n", "size", None),
        ("x = '\ud800'\n", "syntax", None),
        ("x = " + "(" * 300 + "1" + ")" * 300, "syntax", 1),
    ],
    ids=["not-utf8", "nul", "nested-minus-exponent", "huge-nesting", "surrogate", "parentheses"],
)
def test_inputs_that_once_crashed_the_checker_are_refused(source, rule, line):
    with pytest.raises(ProgramRejectedError) as caught:
        validate_program(program_text(source) if isinstance(source, bytes) else source, SKILLS)
    assert (caught.value.rule, caught.value.line) == (rule, line), str(caught.value)


def _refused_or_accepted(source: str) -> None:
    """The validator's contract on any input: a module, or a refusal naming a known rule."""
    try:
        validate_program(source, SKILLS)
    except ProgramRejectedError as error:
        assert error.rule in RULES, str(error)
        assert "\n" not in str(error)


RULES = {"import", "attribute", "call", "name", "statement", "expression", "range", "syntax", "size"}
_ATOMS = ["1", "x", "Grasp", "'s'", "2.5", "range(3)", "f'{x}'", "skills", "_", "open", "-1", "(1, 2)"]
_OPS = [" + ", " ** ", " % ", " * ", " - ", " < ", " and ", ", ", ".", "[", "("]


@st.composite
def programs(draw):
    """Programs near the allow-list's edges: nested expressions and blocks of known pieces."""

    def expression(depth):
        if depth <= 0 or draw(st.booleans()):
            return draw(st.sampled_from(_ATOMS))
        left, right = expression(depth - 1), expression(depth - 1)
        op = draw(st.sampled_from(_OPS))
        if op in "([":
            return f"{left}{op}{right}{')' if op == '(' else ']'}"
        return (
            f"({left}{op}{right})"
            if draw(st.booleans())
            else f"{'-' * draw(st.integers(0, 3))}{left}{op}{right}"
        )

    lines = ["from skills import Grasp", "import skills", "x = 1"]
    indent = ""
    for _ in range(draw(st.integers(1, 8))):
        kind = draw(st.sampled_from(["assign", "expr", "for", "while", "def", "if", "return", "print"]))
        text = expression(draw(st.integers(0, 4)))
        if kind in ("for", "while", "def", "if"):
            header = {
                "for": f"for i in range({text}):",
                "while": f"while x < {text}:",
                "def": "def helper(a, b=2):",
                "if": f"if {text}:",
            }[kind]
            lines += [indent + header, indent + "    x += 1"]
            indent += "    "
        else:
            lines.append(
                indent
                + {"assign": f"y = {text}", "expr": text, "return": f"return {text}"}.get(
                    kind, f"print(f'{{{text}}}')"
                )
            )
    return "\n".join(lines) + "\n"


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(programs())
def test_fuzzed_programs_are_accepted_or_refused_by_a_rule(source):
    _refused_or_accepted(source)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=400))
def test_random_bytes_are_refused_by_a_rule_or_accepted(data):
    try:
        source = program_text(data)
    except ProgramRejectedError as error:
        assert error.rule in RULES
        return
    _refused_or_accepted(source)


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 5000), st.sampled_from(["-", "not ", "+", "~"]))
def test_deep_unary_chains_never_crash(depth, op):
    _refused_or_accepted(f"x = 2 ** {op * depth}1\n")
