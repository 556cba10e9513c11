"""Model code generation against the fake APIs: the prompt, extraction, validation and re-asks."""

from __future__ import annotations

import ast
import inspect
import json
from pathlib import Path

import pytest

from chain_of_modality.codegen.api_text import skill_api_text
from chain_of_modality.codegen.model import (
    CODEGEN_STAGE,
    CodegenError,
    ProgramNotFoundError,
    checked_program,
    extract_code,
    generate_program,
)
from chain_of_modality.plan import TaskPlan
from chain_of_modality.robot.api import SKILL_NAMES, SkillAPI
from chain_of_modality.tasks import get_task
from chain_of_modality.trials import robot_task, run_trial
from chain_of_modality.vlm import CallLog, ModelRefusal, make_backend
from fakes.fixtures import loopback_without_proxy  # noqa: F401 - an autouse fixture
from fakes.providers import FAKES, backend_for
from fakes.server import Answer, Refuse

PLAN = TaskPlan.from_text(
    "Grasp(arm='right', object='cap', force=80)\n"
    "Twist(arm='right', direction='counterclockwise', angle=180)\n"
    "Twist(arm='right', direction='counterclockwise', angle=180)\n"
    "Release(arm='right', object='cap')"
)
ANALYSIS = {
    "force": "Force event 1 (1.20-4.80 s): firm, peak 0.81.",
    "hand": "The right hand grasps at 1.2 s and turns the cap twice.",
    "final": "FINAL-STAGE-REPLY-NOT-IN-PROMPT",
}
PROGRAM = (
    "from skills import Grasp, Release, Twist\n"
    "\n"
    "Grasp('right', 'cap', force=80)\n"
    "for _ in range(2):\n"
    "    Twist('right', 'counterclockwise', 180)\n"
    "Release('right', 'cap')\n"
)
FENCED = f"Here is the program:\n\n```python\n{PROGRAM}```\n\nIt grasps the cap, then turns it twice."
WITH_IMPORT_OS = f"```python\nimport os\n{PROGRAM}```"


@pytest.fixture
def openai():
    with FAKES["openai"]() as server:
        yield server


def turns(fake, index):
    """The (role, text) turns of the ``index``-th request the fake received."""
    return [(role, "\n".join(parts)) for role, parts in fake.conversation(fake.requests[index].body)]


def test_the_request_carries_the_plan_the_analyses_and_the_generated_api(openai):
    openai.script(Answer(FENCED))
    backend, log = backend_for("openai", openai), CallLog()

    program = generate_program(PLAN, ANALYSIS, backend, log=log)

    [(system_role, _), (user_role, prompt)] = turns(openai, 0)
    assert (system_role, user_role) == ("system", "user")
    assert PLAN.to_text() in prompt
    assert ANALYSIS["force"] in prompt and ANALYSIS["hand"] in prompt
    assert (
        prompt.index("### Force analysis") < prompt.index("### Hand analysis") < prompt.index("## Task plan")
    )
    assert ANALYSIS["final"] not in prompt  # the plan stands for the final stage
    assert "def Twist(arm: str, direction: str, angle: float) -> None:" in prompt
    assert all(f"def {name}(" in prompt for name in SKILL_NAMES)
    assert inspect.getdoc(SkillAPI.Wipe).splitlines()[0] in prompt
    assert "from skills import" in prompt and "for _ in range(n)" in prompt
    assert program.source == PROGRAM and program.attempts == 1 and program.reasks == []
    assert log.report().stages[CODEGEN_STAGE].calls == 1
    assert backend.log.report().stages[CODEGEN_STAGE].calls == 1


def test_without_analyses_the_prompt_starts_at_the_plan(openai):
    openai.script(Answer(FENCED))
    generate_program(PLAN, None, backend_for("openai", openai))
    prompt = turns(openai, 0)[1][1]
    assert prompt.startswith("## Task plan") and "analysis" not in prompt.lower()


@pytest.mark.parametrize("provider", sorted(FAKES))
def test_an_import_is_re_asked_with_the_validator_message_and_the_fix_accepted(provider):
    with FAKES[provider]() as fake:
        fake.script(Answer(WITH_IMPORT_OS), Answer(FENCED))
        program = generate_program(PLAN, ANALYSIS, backend_for(provider, fake))

        assert len(fake.requests) == 2
        second = turns(fake, 1)
    assert [role for role, _ in second] == ["system", "user", "assistant", "user"]
    assert second[2][1] == WITH_IMPORT_OS
    reask = second[3][1]
    assert "program refused (rule 'import', line 1)" in reask and "import os" in reask
    assert "corrected program" in reask
    assert program.source == PROGRAM and program.attempts == 2
    assert len(program.reasks) == 1 and "rule 'import'" in program.reasks[0]


def test_three_refused_programs_raise_codegen_error_naming_the_rule(openai):
    attribute = f"```python\n{PROGRAM}Release.__globals__\n```"
    openai.script(Answer(WITH_IMPORT_OS), Answer("I cannot write code."), Answer(attribute))

    with pytest.raises(
        CodegenError, match=r"no valid program after 3 attempts; last: program refused"
    ) as caught:
        generate_program(PLAN, ANALYSIS, backend_for("openai", openai))

    assert len(openai.requests) == 3
    error = caught.value
    assert "rule 'attribute'" in str(error) and error.last_error.rule == "attribute"
    assert error.attempts == 3 and "rule 'import'" in error.problems[0]
    assert "no ```python fenced block" in error.problems[1]
    assert [m.joined_text for m in error.transcript if m.role == "assistant"][-1] == attribute


def test_without_re_asks_the_first_refused_program_is_final(openai):
    openai.script(Answer(WITH_IMPORT_OS))
    with pytest.raises(CodegenError, match=r"after 1 attempt; last: program refused \(rule 'import'"):
        generate_program(PLAN, ANALYSIS, backend_for("openai", openai), max_reasks=0)
    assert len(openai.requests) == 1
    with pytest.raises(CodegenError, match="max_reasks must be >= 0"):
        generate_program(PLAN, ANALYSIS, backend_for("openai", openai), max_reasks=-1)
    assert len(openai.requests) == 1


def test_a_cached_second_run_sends_no_request(openai, tmp_path):
    openai.script(Answer(WITH_IMPORT_OS), Answer(FENCED))
    cache = tmp_path / "vlm.sqlite"
    first = generate_program(PLAN, ANALYSIS, backend_for("openai", openai, cache_path=cache))

    again = backend_for("openai", openai, cache_path=cache)
    second = generate_program(PLAN, ANALYSIS, again)

    assert len(openai.requests) == 2  # both of the first run's, none of the second's
    assert second == first
    usage = again.log.report().stages[CODEGEN_STAGE]
    assert (usage.calls, usage.cache_hits) == (0, 2)


def test_a_recorded_run_replays_without_a_server(openai, tmp_path):
    openai.script(Answer(WITH_IMPORT_OS), Answer(FENCED))
    record = tmp_path / "answers.jsonl"
    first = generate_program(PLAN, ANALYSIS, backend_for("openai", openai, record=record))

    replayed = generate_program(PLAN, ANALYSIS, make_backend(f"replay:{record}"))

    assert replayed == first and len(openai.requests) == 2


def test_a_reply_that_is_only_python_is_accepted(openai):
    openai.script(Answer(PROGRAM))
    program = generate_program(PLAN, ANALYSIS, backend_for("openai", openai))
    assert program.source == PROGRAM and program.attempts == 1


def test_a_prose_reply_is_re_asked(openai):
    openai.script(Answer("The robot should grasp the cap and turn it twice."), Answer(FENCED))
    program = generate_program(PLAN, ANALYSIS, backend_for("openai", openai))
    reask = turns(openai, 1)[3][1]
    assert "no ```python fenced block and is not a Python program itself" in reask
    assert program.source == PROGRAM and program.attempts == 2


def test_a_refusal_passes_through_unchanged(openai):
    openai.script(Refuse("I can't help with robots."))
    with pytest.raises(ModelRefusal):
        generate_program(PLAN, ANALYSIS, backend_for("openai", openai))
    assert len(openai.requests) == 1


def test_extraction_takes_the_block_that_is_the_program():
    reply = f"```text\nnot code\n```\n```\n{PROGRAM}```\n```python\nsecond()\n```"
    assert extract_code(reply) == PROGRAM
    recap = (
        "```python\ndef Grasp(arm, object=None, force=50): ...\ndef Twist(arm, direction, angle): ...\n```"
    )
    sketch = "```python\nGrasp('right', 'cap', force=80)\n```"
    assert extract_code(f"The API:\n{recap}\nSketch:\n{sketch}\nProgram:\n```python\n{PROGRAM}```") == PROGRAM
    assert (
        extract_code(f"{recap}\n{sketch}\n```python\nprint('done')\n```")
        == "Grasp('right', 'cap', force=80)\n"
    )
    assert extract_code("```python\nx = 1\n```\n```python\ny = 2\n```") == "x = 1\n"
    assert extract_code(f"```Python\n\n{PROGRAM}\n```") == PROGRAM
    with pytest.raises(ProgramNotFoundError, match="block is empty"):
        extract_code("```python\n\n```")
    with pytest.raises(ProgramNotFoundError, match=r"not a Python program itself \(line 1: "):
        extract_code("Grasp the cap.")


def test_the_api_stubs_have_every_skill_with_its_real_signature():
    stubs = ast.parse(skill_api_text())
    functions = [node for node in stubs.body if isinstance(node, ast.FunctionDef)]
    assert [f.name for f in functions] == list(SKILL_NAMES)
    for function in functions:
        signature = inspect.signature(getattr(SkillAPI, function.name))
        params = list(signature.parameters.values())[1:]
        assert [a.arg for a in function.args.args] == [p.name for p in params]
        assert [ast.unparse(a.annotation) for a in function.args.args] == [p.annotation for p in params]
        defaults = [p.default for p in params if p.default is not p.empty]
        assert [ast.literal_eval(d) for d in function.args.defaults] == defaults
        assert ast.get_docstring(function) == inspect.getdoc(getattr(SkillAPI, function.name))
    defined = {target.id for node in stubs.body if isinstance(node, ast.Assign) for target in node.targets}
    defined |= {node.name for node in stubs.body if isinstance(node, ast.ClassDef)}
    named = {
        name.id
        for function in functions
        for annotation in [*(a.annotation for a in function.args.args), function.returns]
        for name in ast.walk(annotation)
        if isinstance(name, ast.Name)
    }
    assert named - {"str", "float", "None"} == defined  # every type a signature names is defined first


# --- the codegen corpus: replies as models write them, each program run in the simulator ----------------

CODEGEN = Path(__file__).parent / "data" / "codegen"
CODEGEN_TRUTH = json.loads((CODEGEN / "truth.json").read_text())["cases"]


def test_every_codegen_reply_has_its_truth():
    assert {path.stem for path in CODEGEN.glob("*.md")} == set(CODEGEN_TRUTH)


@pytest.mark.parametrize("name", sorted(CODEGEN_TRUTH))
def test_codegen_reply_is_accepted(name):
    source = checked_program((CODEGEN / f"{name}.md").read_text())
    assert "skills" in source and "def Grasp" not in source  # the program, not an API recap


def test_the_accepted_codegen_replies_open_the_bottle_in_the_simulator():
    task = get_task("open_bottle")
    variation = robot_task(task).reference()
    for name, case in sorted(CODEGEN_TRUTH.items()):
        result = run_trial(checked_program((CODEGEN / f"{name}.md").read_text()), task, variation)
        assert (name, result.success, result.calls) == (name, True, case["calls"]), result.detail
