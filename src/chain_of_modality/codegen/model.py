"""Model code generation: a plan (and the analyses behind it) in, a validated robot program out.

The prompt (the templates under ``codegen/prompts/``) shows the model the Chain-of-Modality stage
analyses, the plan's canonical text and the skill API as Python stubs generated from the API
itself, and asks for one program in a fenced block. The program is checked by
:func:`~chain_of_modality.codegen.validate.validate_program`; a reply without a program, or with
one the validator refuses, is re-asked in the same conversation with the validator's message, so
the model sees what to fix. Every call goes through :meth:`VLMBackend.complete` under the stage
``codegen``, so the response cache, replay and usage counting work as for reasoning.
"""

from __future__ import annotations

import ast
import re
import string
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources

from chain_of_modality.codegen.api_text import skill_api_text
from chain_of_modality.codegen.validate import SAFE_BUILTINS, validate_program
from chain_of_modality.errors import ChainOfModalityError, ProgramValidationError
from chain_of_modality.plan.schema import TaskPlan
from chain_of_modality.reasoning.analysis_text import STAGE_HEADINGS
from chain_of_modality.reasoning.result import FINAL_STAGE
from chain_of_modality.robot.api import SKILL_NAMES
from chain_of_modality.vlm.base import CallLog, VLMBackend
from chain_of_modality.vlm.errors import ModelReplyUnusable
from chain_of_modality.vlm.messages import Message
from chain_of_modality.vlm.reask import DEFAULT_MAX_REASKS, complete_parsed

CODEGEN_STAGE = "codegen"
"""The stage label model calls for code are counted (and cached, and recorded) under."""

_PROMPTS = "prompts"
_PARAGRAPH = "\n\n"
_CODE_LANGUAGES = frozenset({"", "python", "python3", "py"})
# A fenced block: an opening fence with an optional language word, then everything up to a closing fence line.
_FENCE = re.compile(
    r"^[ \t]*```[ \t]*(?P<language>[^\s`]*)[^\n]*\n(?P<code>.*?)^[ \t]*```[ \t]*$", re.MULTILINE | re.DOTALL
)


@dataclass(frozen=True)
class GeneratedProgram:
    """A program a model wrote, accepted by the validator.

    Attributes:
        source: the program's Python text.
        attempts: replies it took (1: the first reply was accepted).
        reasks: the validator's message for each reply re-asked, in order.
    """

    source: str
    attempts: int
    reasks: list[str]


class ProgramNotFoundError(ProgramValidationError):
    """A model's reply holds no program: no ```python block, and the reply is not Python itself."""


class CodegenError(ChainOfModalityError):
    """No reply, re-asks included, held a program that the validator accepts.

    Attributes:
        attempts: replies received.
        problems: what was wrong with each reply (the validator's messages), in order.
        last_error: the last reply's error (a ``ProgramRejectedError`` names its ``rule``), or
            None when no model was asked (bad settings).
        transcript: the whole conversation, every reply and re-ask included.
    """

    def __init__(
        self,
        message: str,
        *,
        attempts: int = 0,
        problems: list[str] | None = None,
        last_error: Exception | None = None,
        transcript: tuple[Message, ...] = (),
    ) -> None:
        super().__init__(message)
        self.attempts = attempts
        self.problems = problems or []
        self.last_error = last_error
        self.transcript = transcript


def generate_program(
    plan: TaskPlan,
    analysis: Mapping[str, str] | None,
    backend: VLMBackend,
    *,
    log: CallLog | None = None,
    max_reasks: int = DEFAULT_MAX_REASKS,
) -> GeneratedProgram:
    """Ask ``backend`` for a program that performs ``plan``, re-asking while the validator refuses it.

    Args:
        plan: the plan to perform.
        analysis: the analysis stages by name (``AnalysisResult.stages``); ``force``, ``hand`` and
            ``image`` go into the prompt, ``final`` is left out (the plan stands for it). None: none.
        backend: the model.
        log: a second log to count the calls in, besides ``backend.log``.
        max_reasks: re-asks allowed after the first reply.

    Returns:
        The accepted program, with the attempts and the re-asks it took.

    Raises:
        CodegenError: no reply held a valid program (the message quotes the last validator
            message), or ``max_reasks`` is negative.
        ModelError: a model call failed (refusal, empty or truncated reply, unavailable, rejected).
    """
    if max_reasks < 0:
        raise CodegenError(f"max_reasks must be >= 0 (0: no re-asks), got {max_reasks}")
    problems: list[str] = []

    def accept(reply: str) -> str:
        try:
            return checked_program(reply)
        except ProgramValidationError as error:
            problems.append(str(error))
            raise

    try:
        source, _ = complete_parsed(
            backend,
            codegen_messages(plan, analysis),
            accept,
            max_reasks=max_reasks,
            what=_fill("correction"),
            parse_errors=(ProgramValidationError,),
            stage=CODEGEN_STAGE,
            log=log,
        )
    except ModelReplyUnusable as failure:
        attempts = len(problems)
        raise CodegenError(
            f"{backend.name} ({CODEGEN_STAGE}): no valid program after {attempts} "
            f"attempt{'s' * (attempts > 1)}; last: {failure.last_error}. "
            f"Try another model or allow more re-asks",
            attempts=attempts,
            problems=problems,
            last_error=failure.last_error,
            transcript=failure.transcript,
        ) from None
    return GeneratedProgram(source=source, attempts=len(problems) + 1, reasks=problems)


def codegen_messages(plan: TaskPlan, analysis: Mapping[str, str] | None = None) -> tuple[Message, ...]:
    """The conversation :func:`generate_program` opens with: the system turn and the request."""
    request = _fill(
        "request",
        plan=plan.to_text(),
        api=skill_api_text(),
        builtins=", ".join(f"`{name}`" for name in SAFE_BUILTINS),
    )
    sections = [
        _fill(
            "analysis", heading=STAGE_HEADINGS.get(stage, f"{stage.capitalize()} analysis"), text=text.strip()
        )
        for stage, text in _ordered_stages(analysis or {})
    ]
    if sections:
        request = f"{_fill('analyses', sections=_PARAGRAPH.join(sections))}{_PARAGRAPH}{request}"
    return (Message.text("system", _fill("system")), Message.text("user", request))


def checked_program(reply: str) -> str:
    """The program in a model's reply, once the validator accepts it.

    The code is the fenced block that is the program (:func:`extract_code`); without a fenced
    block, the whole reply if it parses as Python.

    Raises:
        ProgramNotFoundError: the reply holds no program.
        ProgramRejectedError: the program breaks a rule of the validator (``rule``, ``line``).
    """
    source = extract_code(reply)
    validate_program(source, SKILL_NAMES)
    return source


def extract_code(reply: str) -> str:
    """The code of a model's reply (not yet validated), ending with one newline.

    Models often open with a recap of the API or a sketch, so the block taken is the one that is a
    program: of the ```python (or bare ```) blocks, the last that imports ``skills`` and calls a
    skill; else the last that calls a skill; else the first block (for the validator to say what
    is wrong with it). Without a fenced block, the whole reply if it parses as Python.

    Raises:
        ProgramNotFoundError: no ```python or bare fenced block, and the reply is not Python; or
            every such block is empty.
    """
    blocks = [
        fence["code"].strip("\n")
        for fence in _FENCE.finditer(reply)
        if fence["language"].lower() in _CODE_LANGUAGES
    ]
    if blocks:
        filled = [code for code in blocks if code.strip()]
        if not filled:
            raise ProgramNotFoundError("the reply's ```python block is empty: write the whole program in it")
        ranked = sorted(enumerate(filled), key=lambda item: (_program_rank(item[1]), item[0]))
        best_rank = _program_rank(ranked[-1][1])
        return (ranked[-1][1] if best_rank else filled[0]) + "\n"
    code = reply.strip("\n")
    try:
        ast.parse(code)
    except (SyntaxError, ValueError) as error:
        where = f" (line {error.lineno}: {error.msg})" if isinstance(error, SyntaxError) else ""
        raise ProgramNotFoundError(
            f"the reply holds no ```python fenced block and is not a Python program itself{where}"
        ) from None
    return code + "\n"


def _program_rank(code: str) -> int:
    """How surely a block is the program: 2 imports ``skills`` and calls a skill, 1 calls one, 0 neither."""
    try:
        tree = ast.parse(code)
    except (SyntaxError, ValueError):
        return 0
    imports = any(
        (isinstance(node, ast.ImportFrom) and node.module == "skills")
        or (isinstance(node, ast.Import) and any(alias.name == "skills" for alias in node.names))
        for node in ast.walk(tree)
    )
    calls = any(
        isinstance(node, ast.Call)
        and (
            (isinstance(node.func, ast.Name) and node.func.id in SKILL_NAMES)
            or (isinstance(node.func, ast.Attribute) and node.func.attr in SKILL_NAMES)
        )
        for node in ast.walk(tree)
    )
    return 2 if imports and calls else 1 if calls else 0


def _ordered_stages(analysis: Mapping[str, str]) -> list[tuple[str, str]]:
    """The analysis stages to show, known ones in Chain-of-Modality order, the plan's own left out."""
    order = [stage for stage in STAGE_HEADINGS if stage != FINAL_STAGE]
    known = [(stage, analysis[stage]) for stage in order if stage in analysis]
    others = [(stage, text) for stage, text in analysis.items() if stage not in STAGE_HEADINGS]
    return [(stage, text) for stage, text in known + others if text.strip()]


@cache
def _template(name: str) -> string.Template:
    """The template ``codegen/prompts/<name>.md`` (package data), without its final newline."""
    path = resources.files(__package__).joinpath(_PROMPTS, f"{name}.md")
    return string.Template(path.read_text(encoding="utf-8").rstrip("\n"))


def _fill(name: str, **values: str) -> str:
    """The template ``name`` with its ``${blanks}`` filled (a KeyError names a blank left unfilled)."""
    return _template(name).substitute(values)
