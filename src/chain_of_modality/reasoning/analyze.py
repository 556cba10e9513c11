"""``analyze``: one demonstration in, its plan and stage analyses out, by a model or the built-in reasoner.

``analyze(demo, backend, config)`` encodes the demo's modalities as ``config`` asks (reading only
its recordings: never ``plan.json`` or ``synth.json``), pairs them with the bundled example encoded
the same way, runs the strategy's requests through the backend and returns the plan with every
stage's text, the usage the calls cost and the estimated prompt tokens sent. ``preview`` builds the
same requests with stand-in replies, without a model, to read them or count their tokens.

``backend`` may also be any object with an ``analyze(demo, config) -> AnalysisResult`` method (a
:class:`Reasoner`); ``None`` or ``"builtin"`` is the offline built-in reasoner of
``reasoning/builtin/``, which renders its findings with the same text renderers as the example.
"""

from __future__ import annotations

import types
from dataclasses import dataclass

from chain_of_modality.demo.folder import MultimodalDemo
from chain_of_modality.reasoning.analysis_text import render_stage
from chain_of_modality.reasoning.builtin import BuiltinReasoner
from chain_of_modality.reasoning.config import AnalysisConfig
from chain_of_modality.reasoning.errors import ReasoningConfigError
from chain_of_modality.reasoning.example import load_example
from chain_of_modality.reasoning.material import demo_material
from chain_of_modality.reasoning.prompt import PromptBuilder
from chain_of_modality.reasoning.result import BUILTIN, FINAL_STAGE, AnalysisResult, Reasoner
from chain_of_modality.reasoning.strategies import (
    ModelSession,
    Request,
    StandInSession,
    strategy_for,
)
from chain_of_modality.vlm.base import CallLog, VLMBackend
from chain_of_modality.vlm.tokens import estimate_tokens

STAND_IN_NOTE = "[stand-in for the model's {stage} reply: the example's expected one]"
"""First line of a preview's stand-in replies."""


@dataclass(frozen=True)
class Preview:
    """The requests an analysis would send, with stand-in replies (see :func:`preview`).

    Attributes:
        requests: each request, in order, with the stand-in reply it got.
        prompt_tokens: estimated prompt tokens of all of them.
        provider: the provider the estimate is for.
    """

    requests: tuple[Request, ...]
    prompt_tokens: int
    provider: str


def analyze(
    demo: MultimodalDemo,
    backend: VLMBackend | Reasoner | str | None = None,
    config: AnalysisConfig | None = None,
) -> AnalysisResult:
    """Analyse a demonstration into its plan.

    Args:
        demo: the loaded demo.
        backend: a model backend (``make_backend(...)``), a :class:`Reasoner`, or ``None`` /
            ``"builtin"`` for the built-in reasoner.
        config: strategy, modalities and prompt settings (default: CoM over all modalities).

    Returns:
        The plan, the stage texts, the usage and the prompt tokens.

    Raises:
        MissingModalityError: ``config`` asks for force or hand and the demo lacks it.
        ModelRefusal: the model refused or gave an empty reply.
        ModelReplyUnusable: no reply held a readable plan, re-asks included.
        ModelError: any other model failure (unavailable, truncated, rejected, ...).
        ReasoningConfigError: ``backend`` is none of the above.
    """
    config = config or AnalysisConfig()
    if backend is None or backend == BUILTIN:
        return BuiltinReasoner().analyze(demo, config)
    if isinstance(backend, VLMBackend):
        return _analyze_with_model(demo, backend, config)
    if callable(getattr(backend, "analyze", None)):
        return backend.analyze(demo, config)  # type: ignore[union-attr]
    raise ReasoningConfigError(
        f"cannot analyse with {backend!r}: give a model backend (make_backend('openai:MODEL')), "
        f"a reasoner with an analyze(demo, config) method, or {BUILTIN!r}"
    )


def preview(
    demo: MultimodalDemo, config: AnalysisConfig | None = None, *, provider: str = "openai"
) -> Preview:
    """The requests :func:`analyze` would send, with stand-in replies instead of a model's.

    Each stand-in reply is the example's expected answer for that stage (marked by
    :data:`STAND_IN_NOTE`), so later requests have a realistic length.

    Args:
        demo: the loaded demo.
        config: the analysis settings.
        provider: whose tokenizer the token estimate is for (``openai``, ``gemini``, ``anthropic``).

    Raises:
        MissingModalityError: ``config`` asks for force or hand and the demo lacks it.
    """
    config = config or AnalysisConfig()
    prompts = _prompts(demo, config)
    session = StandInSession(_stand_ins(prompts))
    strategy_for(config).run(prompts, session)
    requests = tuple(session.requests)
    return Preview(requests, _prompt_tokens(requests, provider), provider)


def _analyze_with_model(demo: MultimodalDemo, backend: VLMBackend, config: AnalysisConfig) -> AnalysisResult:
    prompts = _prompts(demo, config)
    log = CallLog()
    session = ModelSession(backend, config, log)
    outcome = strategy_for(config).run(prompts, session)
    assert outcome.parsed is not None  # a model session always reads the plan
    return AnalysisResult(
        plan=outcome.parsed.plan,
        stages=types.MappingProxyType(outcome.stages),
        usage=log.report(),
        prompt_tokens=_prompt_tokens(session.requests, backend.kind),
        repairs=outcome.parsed.repairs,
    )


def _prompts(demo: MultimodalDemo, config: AnalysisConfig) -> PromptBuilder:
    """The demo and the example, encoded with ``config``'s settings, ready to build messages."""
    material = demo_material(demo, config)
    example = load_example()
    return PromptBuilder(
        config,
        demo=material,
        example=example.material(config, material.force_kind),
        example_findings=example.findings_for(material.force_kind),
        example_plan=example.plan,
    )


def _stand_ins(prompts: PromptBuilder) -> dict[str, str]:
    """Stand-in replies: the example's expected answer for each stage, marked as stand-ins."""
    findings, replies = prompts.example_findings, {}
    for modality in prompts.modalities:
        known = list(replies) if prompts.config.strategy == "com" else []
        replies[modality] = (
            f"{STAND_IN_NOTE.format(stage=modality)}\n{render_stage(modality, findings, known)}"
        )
    replies[FINAL_STAGE] = f"{STAND_IN_NOTE.format(stage=FINAL_STAGE)}\n{prompts.example_plan_text()}"
    return replies


def _prompt_tokens(requests: list[Request] | tuple[Request, ...], provider: str) -> int:
    return sum(estimate_tokens(request.messages, provider=provider) for request in requests)
