"""Errors of the model backends: one root, one class per way a model call can fail.

Every message is one line that names the backend (``openai:gpt-4o``), the stage when known, what
went wrong and what to do about it. No message ever contains an API key: the backends redact the
key from any text an API sends back before it reaches an error.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from chain_of_modality.errors import ChainOfModalityError
from chain_of_modality.vlm.reply import Reply, Usage

if TYPE_CHECKING:
    from chain_of_modality.vlm.messages import Message


class ModelError(ChainOfModalityError):
    """Root of every model-call error.

    Attributes:
        transcript: the conversation up to the failure (the messages sent and the replies received),
            filled in by :func:`~chain_of_modality.vlm.reask.complete_parsed` so that nothing
            computed before the fault is lost; empty when the error came from a single call.
        replies: every reply received (and paid for) before the failure, in order.
    """

    transcript: tuple[Message, ...] = ()
    replies: tuple[Reply, ...] = ()

    @property
    def usage(self) -> Usage:
        """What the replies received before the failure cost."""
        return sum((Usage.of_reply(reply) for reply in self.replies), Usage())


class ModelReplyError(ModelError):
    """A reply came (and was paid for) but cannot be used.

    Attributes:
        reply: the reply as received.
    """

    def __init__(self, message: str, *, reply: Reply) -> None:
        super().__init__(message)
        self.reply = reply


class ModelRefusal(ModelReplyError):
    """The model refused (a safety stop, a content filter, a refusal message) or said nothing.

    Attributes:
        reason: ``"refusal"`` or ``"empty"``.
        reply: the reply as received (its text is the refusal message, if the API gave one).
    """

    def __init__(self, message: str, *, reason: str, reply: Reply) -> None:
        super().__init__(message, reply=reply)
        self.reason = reason


class ModelReplyTruncated(ModelReplyError):
    """The reply stopped at the output-token limit; ``reply.text`` holds the part received."""


class ModelUnavailable(ModelError):
    """No answer after every allowed attempt (rate limits, server errors, time-outs, no connection).

    Attributes:
        attempts: requests made.
        last_status: HTTP status of the last attempt, or None when no response came at all.
    """

    def __init__(self, message: str, *, attempts: int, last_status: int | None) -> None:
        super().__init__(message)
        self.attempts = attempts
        self.last_status = last_status


class ModelRequestError(ModelError):
    """The API rejected the request for good (bad parameters, unknown model, wrong key): not retried.

    Attributes:
        status: the HTTP status.
    """

    def __init__(self, message: str, *, status: int | None) -> None:
        super().__init__(message)
        self.status = status


class MissingAPIKey(ModelError):
    """The environment variable holding a provider's API key is not set; the message names it."""


class ConversationError(ModelError):
    """The messages given to a backend cannot be sent (no user turn, an image in a system turn, ...)."""


class ModelReplyUnusable(ModelError):
    """Every reply, re-asks included, failed the caller's parser; the message quotes the last error.

    Attributes:
        last_error: the parser's last exception.
    """

    def __init__(self, message: str, *, last_error: Exception) -> None:
        super().__init__(message)
        self.last_error = last_error


class UnknownBackendError(ModelError):
    """A backend spec names no known provider; the message suggests the closest one."""


class CacheError(ModelError):
    """The response cache file cannot be used (not a database, another schema, unwritable)."""


class ReplayError(ModelError):
    """A replay file is unreadable, or holds no answer to the request asked.

    For a missing answer the message says where the request first differs from the closest
    recorded one.
    """
