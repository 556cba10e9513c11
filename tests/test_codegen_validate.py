"""The allow-list: what robot programs need is accepted, everything else refused with its rule and line."""

from __future__ import annotations

import ast
import textwrap

import pytest

from chain_of_modality.codegen import ProgramRejectedError, validate_program
from chain_of_modality.codegen.validate import MAX_NODES, MAX_SOURCE_CHARS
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
    ("from skills import Grasp\nf = Grasp\nf('left')", "call", 3),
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
    ("x = 1\nclass A:\n    pass", "statement", 2),
    ("x = 1\ndel x", "statement", 2),
    ("global x", "statement", 1),
    ("for _ in [1, 2]:\n    pass", "statement", 1),
    ("for _ in range(3):\n    pass\nelse:\n    pass", "statement", 4),
    ("x = [0]\nx[0] = 1", "statement", 2),
    ("x = 1\nfor _ in range(3):\n    break", "statement", 3),
    ("f = lambda: 0", "expression", 1),
    ("x = [i for i in range(3)]", "expression", 1),
    ("x = 1\ns = f'{x}'", "expression", 2),
    ("print(y := 3)", "expression", 1),
    ("x = {'a': 1}", "expression", 1),
    ("x = [1, 2, 3]\ny = x[0:2]", "expression", 2),
    ("x = 1 << 3", "expression", 1),
    ("x = b'raw'", "expression", 1),
    ("yield 1", "expression", 1),
    ("for _ in range(1001):\n    pass", "range", 1),
    ("for _ in range(10**12):\n    pass", "range", 1),
    ("x = 5\nfor _ in range(x, 2000):\n    pass", "range", 2),
    ("x = range(1, 2, 3, 4)", "range", 1),
    ("x = range(stop=3)", "range", 1),
    ("x = 1000000000000", "size", 1),
    ("x = 2 ** 65", "size", 1),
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
    assert caught.value.detail.startswith("'open' is not an imported skill, a safe builtin or a variable")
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
    with pytest.raises(ProgramRejectedError, match="range arguments above 10 are not allowed: 11"):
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
