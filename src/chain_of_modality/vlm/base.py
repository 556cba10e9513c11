"""The model backend interface: a conversation in, a reply out, through one cache and bounded retries.

A backend implements one method, :meth:`VLMBackend._complete`: send the conversation once and map
the provider's reply (or failure) onto a :class:`~chain_of_modality.vlm.reply.Reply` (or
:class:`RetryableFailure` / :class:`~chain_of_modality.vlm.errors.ModelError`). Everything else is
the same for every backend and lives here, in :meth:`VLMBackend.complete`: checking the
conversation, the response cache, retries with exponential back-off (the SDKs' own retries are
switched off so that every backend behaves alike and every attempt is counted), refusal,
empty-reply and truncation errors, recording for replay, and token and latency accounting per stage.
"""

from __future__ import annotations

import logging
import random
import threading
import time
import types
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

from chain_of_modality.vlm.errors import (
    ModelError,
    ModelRefusal,
    ModelReplyTruncated,
    ModelRequestError,
    ModelUnavailable,
)
from chain_of_modality.vlm.messages import Message, check_conversation, request_document
from chain_of_modality.vlm.reply import FINISH_LENGTH, FINISH_REFUSAL, Reply, Usage
from chain_of_modality.vlm.tokens import estimate_tokens

if TYPE_CHECKING:
    from chain_of_modality.vlm.cache import ResponseCache
    from chain_of_modality.vlm.replay import Recorder

_LOG = logging.getLogger(__name__)

DEFAULT_MAX_TOKENS = 4096
DEFAULT_MAX_RETRIES = 4
DEFAULT_STAGE = "default"


@dataclass(frozen=True)
class UsageReport:
    """A frozen copy of a :class:`CallLog`, for results to carry.

    Attributes:
        stages: usage per stage label, in the order the stages first called a model.
        total: the sum over stages.
    """

    stages: Mapping[str, Usage] = field(default_factory=lambda: types.MappingProxyType({}))
    total: Usage = Usage()

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types: ``{"stages": {label: usage}, "total": usage}``."""
        return {
            "stages": {name: usage.to_json() for name, usage in self.stages.items()},
            "total": self.total.to_json(),
        }


class CallLog:
    """Sums the usage of model calls per stage label (``"force"``, ``"hand"``, ``"final"``); thread-safe."""

    def __init__(self) -> None:
        self._stages: dict[str, Usage] = {}
        self._lock = threading.Lock()

    def add(self, stage: str, usage: Usage) -> None:
        """Add ``usage`` to ``stage``'s sum."""
        with self._lock:
            self._stages[stage] = self._stages.get(stage, Usage()) + usage

    def report(self) -> UsageReport:
        """The sums so far, frozen."""
        with self._lock:
            stages = dict(self._stages)
        total = sum(stages.values(), Usage())
        return UsageReport(stages=types.MappingProxyType(stages), total=total)

    @property
    def total(self) -> Usage:
        """The sum over every stage."""
        return self.report().total


@dataclass(frozen=True)
class RetryPolicy:
    """How often and how patiently a failed attempt is repeated.

    The wait before retry ``k`` (0-based) is ``backoff_s * 2**k``, raised to the server's
    ``Retry-After`` when it asks for longer, capped at ``backoff_max_s``, then stretched by a random
    factor in ``[1, 1 + jitter)`` so that parallel workers do not retry in lockstep.

    Attributes:
        max_retries: attempts after the first (0: never retry).
        backoff_s: first wait [s].
        backoff_max_s: longest wait before jitter [s], also the cap on ``Retry-After``.
        jitter: relative random stretch of each wait.
    """

    max_retries: int = DEFAULT_MAX_RETRIES
    backoff_s: float = 1.0
    backoff_max_s: float = 60.0
    jitter: float = 0.25

    def __post_init__(self) -> None:
        if self.max_retries < 0 or self.backoff_s < 0 or self.backoff_max_s < 0 or self.jitter < 0:
            raise ModelError(f"retry settings must be >= 0, got {self}")

    def delay(self, retry: int, retry_after_s: float | None, rng: random.Random) -> float:
        """Seconds to wait before retry number ``retry`` (0-based)."""
        wait = self.backoff_s * 2.0**retry
        if retry_after_s is not None:
            wait = max(wait, retry_after_s)
        return min(wait, self.backoff_max_s) * (1.0 + self.jitter * rng.random())


class RetryableFailure(Exception):
    """Raised by :meth:`VLMBackend._complete` for a failure worth another attempt.

    Attributes:
        description: what happened, for messages (``"HTTP 429: rate limit"``, ``"time-out after 2 s"``).
        status: the HTTP status, or None when no response came.
        retry_after_s: how long the server asked the client to wait [s], if it said.
    """

    def __init__(
        self, description: str, *, status: int | None = None, retry_after_s: float | None = None
    ) -> None:
        super().__init__(description)
        self.description = description
        self.status = status
        self.retry_after_s = retry_after_s


class VLMBackend(ABC):
    """A vision-language model behind one method: :meth:`complete` (conversation in, reply out).

    Subclasses set ``kind`` and ``key_env`` and implement :meth:`_complete`. Replies are cached
    by a key made of ``kind``, ``model``, ``endpoint`` and the canonical request; the API key is
    never part of anything stored.

    Attributes:
        kind: provider name used in specs (``"openai"``).
        key_env: environment variable(s) the API key comes from, for messages (``"OPENAI_API_KEY"``).
        model: the model asked for.
        endpoint: the base URL when not the provider's default (a local OpenAI-compatible server
            is a different model from the official API, so it is part of the cache key), else None.
        cache: the response cache, or None to always ask.
        recorder: where every reply (cache hits included) is appended for ``replay:``, or None.
        retry: the retry policy.
        log: usage of every call made through this backend, per stage.
    """

    kind: str = ""
    key_env: str = ""

    def __init__(
        self,
        model: str,
        *,
        endpoint: str | None = None,
        cache: ResponseCache | None = None,
        recorder: Recorder | None = None,
        retry: RetryPolicy | None = None,
        rng: random.Random | None = None,
    ) -> None:
        self.model = model
        self.endpoint = endpoint
        self.cache = cache
        self.recorder = recorder
        self.retry = retry or RetryPolicy()
        self.log = CallLog()
        self._rng = rng or random.Random()
        self._sleep = time.sleep  # tests swap it to see the waits without waiting

    @property
    def name(self) -> str:
        """The spec of this backend, ``kind:model``."""
        return f"{self.kind}:{self.model}"

    @property
    def identity(self) -> dict[str, str | None]:
        """Who answers: the part of the cache key that is not the request."""
        return {"backend": self.kind, "model": self.model, "endpoint": self.endpoint}

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, endpoint={self.endpoint!r})"

    def complete(
        self,
        messages: Sequence[Message],
        *,
        temperature: float = 0.0,
        max_tokens: int = DEFAULT_MAX_TOKENS,
        seed: int | None = None,
        stage: str = DEFAULT_STAGE,
        log: CallLog | None = None,
    ) -> Reply:
        """The model's reply to ``messages``, from the cache or from the API.

        Args:
            messages: the conversation, ending with a user message.
            temperature: sampling temperature (a backend whose API has none ignores it).
            max_tokens: output-token limit.
            seed: sampling seed where the API takes one.
            stage: label the usage is counted under (``"force"``, ``"final"``).
            log: a second log to count this call in (e.g. one per demo), besides :attr:`log`.

        Returns:
            The reply; ``reply.cached`` tells whether it cost anything.

        Raises:
            ConversationError: the messages break a rule of :func:`check_conversation`.
            ModelRefusal: the model refused or gave an empty reply.
            ModelReplyTruncated: the reply hit ``max_tokens``.
            ModelUnavailable: every attempt failed with a retryable error.
            ModelRequestError: the API rejected the request (not retried).
        """
        messages = check_conversation(messages)
        if max_tokens < 1:
            raise ModelRequestError(f"{self.name}: max_tokens must be >= 1, got {max_tokens}", status=None)
        document = request_document(messages, temperature=temperature, max_tokens=max_tokens, seed=seed)
        start = time.monotonic()
        reply = self.cache.get(self.identity, document) if self.cache is not None else None
        retries = 0
        if reply is not None:
            reply = replace(reply, cached=True, latency_s=time.monotonic() - start)
        else:
            try:
                reply, retries = self._complete_with_retries(
                    messages, temperature=temperature, max_tokens=max_tokens, seed=seed, stage=stage
                )
            except ModelUnavailable as error:  # the time and the attempts were spent all the same
                self._count(stage, Usage(latency_s=time.monotonic() - start, retries=error.attempts - 1), log)
                raise
            reply = replace(reply, cached=False, latency_s=time.monotonic() - start)
        self._count(stage, Usage.of_reply(reply, retries), log)
        self._raise_if_unusable(reply, stage, max_tokens)
        if self.cache is not None and not reply.cached:
            self.cache.put(self.identity, document, reply)
        if self.recorder is not None:
            self.recorder.append(self.identity, document, reply, stage=stage)
        _LOG.debug(
            "%s %s: %d tokens in, %d out, %.3f s%s",
            self.name,
            stage,
            reply.tokens_in,
            reply.tokens_out,
            reply.latency_s,
            " (cached)" if reply.cached else "",
        )
        return reply

    def _count(self, stage: str, usage: Usage, log: CallLog | None) -> None:
        self.log.add(stage, usage)
        if log is not None:
            log.add(stage, usage)

    def _complete_with_retries(
        self,
        messages: tuple[Message, ...],
        *,
        temperature: float,
        max_tokens: int,
        seed: int | None,
        stage: str,
    ) -> tuple[Reply, int]:
        """One reply from the API after at most ``retry.max_retries`` retries; and the retries made."""
        attempts = self.retry.max_retries + 1
        for attempt in range(attempts):
            try:
                reply = self._complete(messages, temperature=temperature, max_tokens=max_tokens, seed=seed)
                return reply, attempt
            except RetryableFailure as failure:
                if attempt + 1 == attempts:
                    raise ModelUnavailable(
                        f"{self.name} ({stage}): no answer after {attempts} attempt{'s' * (attempts > 1)}; "
                        f"last: {failure.description}. Try again later or raise --max-retries",
                        attempts=attempts,
                        last_status=failure.status,
                    ) from None
                wait = self.retry.delay(attempt, failure.retry_after_s, self._rng)
                _LOG.warning(
                    "%s (%s): %s; retry %d/%d in %.2f s",
                    self.name,
                    stage,
                    failure.description,
                    attempt + 1,
                    attempts - 1,
                    wait,
                )
                self._sleep(wait)
        raise AssertionError("unreachable: the loop returns or raises")

    def _raise_if_unusable(self, reply: Reply, stage: str, max_tokens: int) -> None:
        where = f"{self.name} ({stage})"
        if reply.finish_reason == FINISH_REFUSAL:
            detail = f": {reply.text.strip()}" if reply.text.strip() else ""
            raise ModelRefusal(f"{where} refused to answer{detail}", reason="refusal", reply=reply)
        if reply.finish_reason == FINISH_LENGTH:
            raise ModelReplyTruncated(
                f"{where}: the reply stopped at the output limit of {max_tokens} tokens "
                f"({reply.tokens_out} tokens out): raise max tokens",
                reply=reply,
            )
        if not reply.text.strip():
            raise ModelRefusal(
                f"{where} gave an empty reply "
                f"(finish reason {reply.finish_reason!r}, {reply.tokens_out} tokens out)",
                reason="empty",
                reply=reply,
            )

    def estimate_tokens(self, messages: Sequence[Message]) -> int:
        """Prompt tokens ``messages`` will cost on this provider, estimated before sending."""
        return estimate_tokens(messages, provider=self.kind)

    @abstractmethod
    def _complete(
        self, messages: tuple[Message, ...], *, temperature: float, max_tokens: int, seed: int | None
    ) -> Reply:
        """Send the conversation once and return the reply with a normalised ``finish_reason``.

        Raises:
            RetryableFailure: a rate limit, a server error, a time-out or a lost connection.
            ModelRequestError: the API rejected the request.
        """
