"""The reasoning strategies: Chain-of-Modality and the paper's four baselines, as requests to a model.

Each strategy builds its requests from a :class:`~chain_of_modality.reasoning.prompt.PromptBuilder`
and sends them through a :class:`Session` (a model for :func:`~chain_of_modality.reasoning.analyze.analyze`,
stand-in replies for a preview). The requests, for modalities M (in the order force, hand, image):

- ``com`` (:class:`ChainOfModality`): a conversation. One user turn per modality of M, each
  holding only that modality (its description, the example's data and expected analysis, the
  demo's data) and, from the second on, asking to refine the previous analysis; the model's
  analyses stay in the conversation, while each earlier turn's data is replaced by a note that
  it is left out (the chain needs the analyses, not the data again); a last turn gives the
  skills and asks for the plan. len(M) + 1 requests.
- ``com`` with ``chain="single"`` (:class:`ChainOfModalitySingle`): the same staged instructions in
  one request; the answer has one section per stage, each refining the previous, then the plan.
- ``merged`` (:class:`Merged`): one request, all modalities interleaved in time; answer: the plan.
- ``merged-sep`` (:class:`MergedSeparate`): the same input; answer: one independent section per
  modality, then the plan.
- ``sep-merged`` (:class:`SeparateMerged`): one request, each modality in its own block; answer:
  the plan.
- ``sep-sep`` (:class:`SeparateSeparate`): one request per modality, each with that modality
  alone, so that each analysis is independent of the others (the paper's "separates each modality
  input and generates separate answers for each"; in one request the model would see, and
  lean on, the other modalities' data while analysing one); then one request that gets the
  separate analyses (not the raw data) and asks for the plan. len(M) + 1 requests.

Free-text analyses must be real answers: an empty or refused reply raises
:class:`~chain_of_modality.vlm.errors.ModelRefusal`. The plan is read by
:func:`~chain_of_modality.plan.parse.parse_plan`; an unreadable plan is asked for again (at most
:data:`MAX_REASKS` times) with the parser's complaint.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar

from chain_of_modality.plan.parse import ParseResult, looks_like_refusal, parse_plan
from chain_of_modality.reasoning.analysis_text import split_sections
from chain_of_modality.reasoning.config import AnalysisConfig
from chain_of_modality.reasoning.prompt import Answer, Layout, PromptBuilder
from chain_of_modality.reasoning.result import FINAL_STAGE
from chain_of_modality.vlm.base import CallLog, VLMBackend
from chain_of_modality.vlm.errors import ModelRefusal
from chain_of_modality.vlm.messages import Message
from chain_of_modality.vlm.reask import complete_parsed

MAX_REASKS = 2
"""Re-asks after an unreadable plan."""

_REASK_WHAT = "the complete plan of the demonstration, one step a line, in the form asked for above"
# An analysis reply shorter than this that opens like a refusal ("I'm sorry, I can't...") is one;
# a real analysis that happens to say "I'm unable to tell ..." is longer.
_REFUSAL_MAX_CHARS = 400


@dataclass(frozen=True)
class Request:
    """One request a strategy sent, and the reply it got.

    Attributes:
        stage: ``force``, ``hand``, ``image`` or ``final``.
        messages: the conversation sent.
        reply: the reply's text.
    """

    stage: str
    messages: tuple[Message, ...]
    reply: str


@dataclass(frozen=True)
class PlanAnswer:
    """The replies to a plan request.

    Attributes:
        first: the reply to the request itself (a one-request answer's sections are in it).
        last: the reply the plan was read from (``first`` unless the plan was asked for again).
        parsed: the plan read from ``last``; None for stand-in replies.
    """

    first: str
    last: str
    parsed: ParseResult | None


@dataclass(frozen=True)
class Outcome:
    """What a strategy produced: each stage's text (``final``: the plan's reply) and the plan."""

    stages: dict[str, str]
    parsed: ParseResult | None


class Session(ABC):
    """Where a strategy's requests go; records every request with its reply in :attr:`requests`."""

    def __init__(self) -> None:
        self.requests: list[Request] = []

    @abstractmethod
    def analysis(self, messages: Sequence[Message], stage: str) -> str:
        """The reply to an analysis request (free text)."""

    @abstractmethod
    def plan(self, messages: Sequence[Message]) -> PlanAnswer:
        """The replies to the plan request, the plan read from them."""


class ModelSession(Session):
    """Requests to a model backend, counted in ``log``.

    Args:
        backend: the model.
        config: temperature and output limit.
        log: the usage log of this analysis.
    """

    def __init__(self, backend: VLMBackend, config: AnalysisConfig, log: CallLog) -> None:
        super().__init__()
        self.backend = backend
        self.config = config
        self.log = log

    def analysis(self, messages: Sequence[Message], stage: str) -> str:
        """Ask for one stage's analysis.

        Raises:
            ModelRefusal: the model refused, said nothing, or answered with a short refusal.
            ModelError: any other failure of the call.
        """
        reply = self.backend.complete(
            messages,
            temperature=self.config.temperature,
            max_tokens=self.config.max_tokens,
            seed=self.config.seed,
            stage=stage,
            log=self.log,
        )
        text = reply.text.strip()
        if len(text) < _REFUSAL_MAX_CHARS and looks_like_refusal(text):
            raise ModelRefusal(
                f"{self.backend.name} ({stage}) refused to analyse the {stage} data: {text}",
                reason="refusal",
                reply=reply,
            )
        self.requests.append(Request(stage, tuple(messages), reply.text))
        return reply.text

    def plan(self, messages: Sequence[Message]) -> PlanAnswer:
        """Ask for the plan, re-asking with the parser's complaint while it cannot be read.

        Raises:
            ModelReplyUnusable: no reply held a readable plan.
            ModelError: a call failed (refusal, truncation, unavailable, ...).
        """
        parsed, transcript = complete_parsed(
            self.backend,
            messages,
            parse_plan,
            max_reasks=MAX_REASKS,
            what=_REASK_WHAT,
            temperature=self.config.temperature,
            max_tokens=self.config.max_tokens,
            seed=self.config.seed,
            stage=FINAL_STAGE,
            log=self.log,
        )
        # The transcript is the messages, then (reply, re-ask) pairs, ending with the reply that parsed.
        sent = range(len(messages), len(transcript), 2)
        for end in sent:
            self.requests.append(Request(FINAL_STAGE, transcript[:end], transcript[end].joined_text))
        return PlanAnswer(transcript[len(messages)].joined_text, transcript[-1].joined_text, parsed)


class StandInSession(Session):
    """Stand-in replies instead of a model, to see and measure the requests before paying for them.

    Args:
        replies: the reply to give for each stage (``final`` included).
    """

    def __init__(self, replies: Mapping[str, str]) -> None:
        super().__init__()
        self.replies = dict(replies)

    def analysis(self, messages: Sequence[Message], stage: str) -> str:
        """The stand-in reply of ``stage``."""
        self.requests.append(Request(stage, tuple(messages), self.replies[stage]))
        return self.replies[stage]

    def plan(self, messages: Sequence[Message]) -> PlanAnswer:
        """The stand-in reply of the final stage; no plan is read."""
        reply = self.replies[FINAL_STAGE]
        self.requests.append(Request(FINAL_STAGE, tuple(messages), reply))
        return PlanAnswer(reply, reply, None)


class ReasoningStrategy(ABC):
    """One reasoning procedure: which requests, in what order, with what in them.

    Attributes:
        name: the strategy's name in :data:`~chain_of_modality.reasoning.config.STRATEGIES`.
    """

    name: ClassVar[str]

    @abstractmethod
    def run(self, prompts: PromptBuilder, session: Session) -> Outcome:
        """Send the strategy's requests through ``session`` and collect its stages and plan."""


class ChainOfModality(ReasoningStrategy):
    """``com``: a conversation of one turn per modality, each refining the last, then the plan."""

    name = "com"

    def run(self, prompts: PromptBuilder, session: Session) -> Outcome:
        """One turn per modality (its data only), the analyses kept in the conversation, then the plan."""
        conversation = [prompts.system("framing_com", skills=False)]
        stages: dict[str, str] = {}
        for modality in prompts.modalities:
            stages[modality] = session.analysis(
                [*conversation, prompts.stage_turn(modality, known=list(stages))], modality
            )
            conversation += [prompts.stage_recap(modality), Message.text("assistant", stages[modality])]
        conversation.append(prompts.final_turn(skills=True))
        answer = session.plan(conversation)
        return Outcome({**stages, FINAL_STAGE: answer.last}, answer.parsed)


class SeparateSeparate(ReasoningStrategy):
    """``sep-sep``: one independent request per modality, then the plan from the separate analyses."""

    name = "sep-sep"

    def run(self, prompts: PromptBuilder, session: Session) -> Outcome:
        """Each modality analysed in its own request, without the others; then the plan request."""
        system = prompts.system("framing_sep_sep")
        stages = {
            modality: session.analysis([system, prompts.stage_turn(modality, known=())], modality)
            for modality in prompts.modalities
        }
        answer = session.plan([system, prompts.separate_final(stages)])
        return Outcome({**stages, FINAL_STAGE: answer.last}, answer.parsed)


class _OneRequest(ReasoningStrategy):
    """A strategy of one request: a layout of the data and a form of the answer.

    Attributes:
        layout: ``separate`` blocks or ``interleaved`` stretches.
        answer: ``direct``, ``chained`` or ``independent`` (see :meth:`PromptBuilder.one_request`).
        framing: the framing template of the system message.
    """

    layout: ClassVar[Layout]
    answer: ClassVar[Answer]
    framing: ClassVar[str]

    def __init_subclass__(cls, *, name: str, layout: Layout, answer: Answer, framing: str) -> None:
        """Each one-request strategy is its four settings, given as the class's keywords."""
        super().__init_subclass__()
        cls.name, cls.layout, cls.answer, cls.framing = name, layout, answer, framing

    def run(self, prompts: PromptBuilder, session: Session) -> Outcome:
        """The one request; stages are the answer's sections (if it has them) and the plan."""
        answer = session.plan([prompts.system(self.framing), prompts.one_request(self.layout, self.answer)])
        if self.answer == "direct":
            return Outcome({FINAL_STAGE: answer.last}, answer.parsed)
        sections = split_sections(answer.first)
        stages = {modality: sections[modality] for modality in prompts.modalities if modality in sections}
        # The plan's own section, unless the plan came from a re-ask.
        final = sections.get(FINAL_STAGE, answer.last) if answer.last == answer.first else answer.last
        return Outcome({**stages, FINAL_STAGE: final}, answer.parsed)


class ChainOfModalitySingle(
    _OneRequest, name="com", layout="separate", answer="chained", framing="framing_com_single"
):
    """``com`` with ``chain="single"``: the staged instructions of the chain in one request."""


class Merged(_OneRequest, name="merged", layout="interleaved", answer="direct", framing="framing_merged"):
    """``merged``: all modalities interleaved in time, the plan directly."""


class MergedSeparate(
    _OneRequest, name="merged-sep", layout="interleaved", answer="independent", framing="framing_merged_sep"
):
    """``merged-sep``: all modalities interleaved, a separate analysis of each, then the plan."""


class SeparateMerged(
    _OneRequest, name="sep-merged", layout="separate", answer="direct", framing="framing_sep_merged"
):
    """``sep-merged``: each modality in its own block, the plan directly."""


_STRATEGIES: dict[tuple[str, str], type[ReasoningStrategy]] = {
    ("com", "multi"): ChainOfModality,
    ("com", "single"): ChainOfModalitySingle,
    ("merged", "multi"): Merged,
    ("merged-sep", "multi"): MergedSeparate,
    ("sep-merged", "multi"): SeparateMerged,
    ("sep-sep", "multi"): SeparateSeparate,
}


def strategy_for(config: AnalysisConfig) -> ReasoningStrategy:
    """The strategy ``config`` names (its chain form for ``com``)."""
    return _STRATEGIES[(config.strategy, config.chain)]()
