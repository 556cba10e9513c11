"""A model's reply and what model calls cost, at the bottom of the package.

The errors import them (an error carries the replies paid for before it), and so does every backend.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

# Normalised finish reasons; a backend maps its provider's own onto these (other reasons pass through).
FINISH_STOP = "stop"
FINISH_LENGTH = "length"
FINISH_REFUSAL = "refusal"


@dataclass(frozen=True)
class Reply:
    """A model's answer to one conversation.

    Attributes:
        text: the answer (thinking or reasoning parts left out); for a refusal, the refusal message.
        model: the model that answered, as the API names it (may be more specific than asked).
        tokens_in: prompt tokens the API counted (0 if the API did not say).
        tokens_out: output tokens the API counted, reasoning included (0 if the API did not say).
        finish_reason: ``"stop"``, ``"length"``, ``"refusal"``, or the provider's own reason.
        latency_s: wall time of the backend's ``complete`` call that gave it [s]: every attempt and
            back-off wait, or only the look-up for a cache hit.
        cached: True when the reply came from the response cache (it cost nothing this time).
    """

    text: str
    model: str
    tokens_in: int
    tokens_out: int
    finish_reason: str = FINISH_STOP
    latency_s: float = 0.0
    cached: bool = False


@dataclass(frozen=True)
class Usage:
    """What model calls cost, summed.

    Attributes:
        calls: replies received from an API (a refused or truncated reply counts: it was paid for).
        cache_hits: replies served by the response cache instead.
        tokens_in: prompt tokens paid for (cache hits add none).
        tokens_out: output tokens paid for.
        latency_s: wall time spent in model calls [s].
        retries: attempts repeated after a rate limit, server error, time-out or lost connection.
    """

    calls: int = 0
    cache_hits: int = 0
    tokens_in: int = 0
    tokens_out: int = 0
    latency_s: float = 0.0
    retries: int = 0

    def __add__(self, other: Usage) -> Usage:
        return Usage(
            calls=self.calls + other.calls,
            cache_hits=self.cache_hits + other.cache_hits,
            tokens_in=self.tokens_in + other.tokens_in,
            tokens_out=self.tokens_out + other.tokens_out,
            latency_s=self.latency_s + other.latency_s,
            retries=self.retries + other.retries,
        )

    @classmethod
    def of_reply(cls, reply: Reply, retries: int = 0) -> Usage:
        """The usage one reply stands for: a paid call, or a free cache hit."""
        if reply.cached:
            return cls(cache_hits=1, latency_s=reply.latency_s)
        return cls(
            calls=1,
            tokens_in=reply.tokens_in,
            tokens_out=reply.tokens_out,
            latency_s=reply.latency_s,
            retries=retries,
        )

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types, for reports."""
        return {
            "calls": self.calls,
            "cache_hits": self.cache_hits,
            "tokens_in": self.tokens_in,
            "tokens_out": self.tokens_out,
            "latency_s": round(self.latency_s, 6),
            "retries": self.retries,
        }
