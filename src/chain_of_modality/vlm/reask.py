"""Ask, parse, and re-ask with the parser's complaint when a reply cannot be used."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TypeVar

from chain_of_modality.errors import PlanParseError
from chain_of_modality.vlm.base import DEFAULT_MAX_TOKENS, DEFAULT_STAGE, CallLog, VLMBackend
from chain_of_modality.vlm.errors import ModelError, ModelReplyUnusable
from chain_of_modality.vlm.messages import Message
from chain_of_modality.vlm.reply import Reply

T = TypeVar("T")

DEFAULT_MAX_REASKS = 2
DEFAULT_PARSE_ERRORS: tuple[type[Exception], ...] = (PlanParseError, ValueError)
REASK_TEMPLATE = "Your answer could not be used: {error}. Answer again with {what}."
DEFAULT_WHAT = "the complete answer in the format asked for above, and nothing else"


def complete_parsed(
    backend: VLMBackend,
    messages: Sequence[Message],
    parse: Callable[[str], T],
    *,
    max_reasks: int = DEFAULT_MAX_REASKS,
    what: str = DEFAULT_WHAT,
    parse_errors: tuple[type[Exception], ...] = DEFAULT_PARSE_ERRORS,
    temperature: float = 0.0,
    max_tokens: int = DEFAULT_MAX_TOKENS,
    seed: int | None = None,
    stage: str = DEFAULT_STAGE,
    log: CallLog | None = None,
) -> tuple[T, tuple[Message, ...]]:
    """Ask ``backend`` and parse the reply; on a parse error, re-ask at most ``max_reasks`` times.

    A re-ask appends the unusable reply as an assistant message and a user message quoting the
    parser's error (:data:`REASK_TEMPLATE`), then asks again, so the model sees what was wrong.

    Args:
        backend: the model.
        messages: the conversation, ending with a user message.
        parse: turns a reply text into the value wanted; raises one of ``parse_errors`` when it
            cannot, with a message that says what is wrong (it is shown to the model).
        max_reasks: re-asks allowed after the first reply.
        what: what the re-ask asks for (ends the sentence "Answer again with ...").
        parse_errors: the exceptions of ``parse`` that mean "unusable reply"; others propagate.
        temperature: as :meth:`VLMBackend.complete`.
        max_tokens: as :meth:`VLMBackend.complete`.
        seed: as :meth:`VLMBackend.complete`.
        stage: as :meth:`VLMBackend.complete`.
        log: as :meth:`VLMBackend.complete`.

    Returns:
        The parsed value, and the transcript: the messages, every reply and re-ask, ending with the
        reply that parsed.

    Raises:
        ModelReplyUnusable: every reply failed to parse; the message quotes the last parse error.
        ModelError: a model call failed (refusal, truncation, unavailable, ...).
        Both carry ``transcript`` (everything sent and received so far) and ``replies``.
    """
    transcript = tuple(messages)
    replies: list[Reply] = []
    for attempt in range(max_reasks + 1):
        try:
            reply = backend.complete(
                transcript, temperature=temperature, max_tokens=max_tokens, seed=seed, stage=stage, log=log
            )
        except ModelError as error:
            error.transcript, error.replies = transcript, tuple(replies)
            raise
        replies.append(reply)
        transcript += (Message.text("assistant", reply.text),)
        try:
            return parse(reply.text), transcript
        except parse_errors as error:
            last_error = error
            if attempt < max_reasks:
                reask = REASK_TEMPLATE.format(error=str(error).rstrip("."), what=what)
                transcript += (Message.text("user", reask),)
    failure = ModelReplyUnusable(
        f"{backend.name} ({stage}): no usable reply after {max_reasks + 1} attempt{'s' * (max_reasks > 0)}; "
        f"last problem: {last_error}",
        last_error=last_error,
    )
    failure.transcript, failure.replies = transcript, tuple(replies)
    raise failure
