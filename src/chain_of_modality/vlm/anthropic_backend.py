"""Claude through the official ``anthropic`` SDK (Messages API).

Wire format (``POST {base_url}/v1/messages``): the system message as the top-level ``system``
(a string; a list of text blocks when it has several parts), the turns as ``messages`` with content
blocks, images as ``{"type": "image", "source": {"type": "base64", "media_type", "data"}}``,
``max_tokens`` always (the API requires it). The SDK of this release takes no sampling
temperature or seed (current Claude models fix them), so both are left out of the request; they
still count in the cache key. A reply is read from ``content[].text`` (thinking blocks left out);
``stop_reason`` ``"refusal"`` is a refusal, ``"max_tokens"`` a truncation; usage from
``input_tokens`` (+ prompt-cache reads and writes) and ``output_tokens``. The SDK's own retries are
off (``max_retries=0``): the base class retries. This SDK release sends the key as
``Authorization: Bearer``.
"""

from __future__ import annotations

import base64
from typing import Any

import anthropic

from chain_of_modality.vlm.hosted import StainlessBackend
from chain_of_modality.vlm.messages import ImagePart, Message, TextPart
from chain_of_modality.vlm.reply import FINISH_LENGTH, FINISH_REFUSAL, FINISH_STOP, Reply

_FINISH_REASONS = {
    "end_turn": FINISH_STOP,
    "stop_sequence": FINISH_STOP,
    "max_tokens": FINISH_LENGTH,
    "model_context_window_exceeded": FINISH_LENGTH,
    "refusal": FINISH_REFUSAL,
}


class AnthropicBackend(StainlessBackend):
    """``anthropic:MODEL``: Anthropic's Claude models."""

    kind = "anthropic"
    key_env = "ANTHROPIC_API_KEY"
    official_base_url = "https://api.anthropic.com"
    sdk = anthropic
    client_class = anthropic.Anthropic

    def _send(
        self, messages: tuple[Message, ...], *, temperature: float, max_tokens: int, seed: int | None
    ) -> Any:
        system = [message for message in messages if message.role == "system"]
        extra: dict[str, Any] = {"system": _system(system[0])} if system else {}
        return self._client.messages.create(
            model=self.model,
            max_tokens=max_tokens,
            messages=[_message(message) for message in messages if message.role != "system"],
            **extra,
        )

    def _api_message(self, error: anthropic.APIStatusError) -> str:
        return str(error.api_message or error.message)

    def _read(self, response: Any) -> Reply:
        usage = response.usage
        tokens_in = (
            usage.input_tokens
            + (usage.cache_creation_input_tokens or 0)
            + (usage.cache_read_input_tokens or 0)
        )
        text = "".join(block.text for block in response.content if block.type == "text")
        finish = _FINISH_REASONS.get(str(response.stop_reason), str(response.stop_reason))
        if finish == FINISH_REFUSAL:
            details = response.stop_details
            text = (details.explanation if details and details.explanation else "") or text
        return Reply(text, response.model or self.model, tokens_in, usage.output_tokens, finish_reason=finish)


def _system(message: Message) -> str | list[dict[str, str]]:
    if len(message.parts) == 1:
        return message.joined_text
    return [{"type": "text", "text": part.text} for part in message.parts if isinstance(part, TextPart)]


def _message(message: Message) -> dict[str, Any]:
    return {"role": message.role, "content": [_block(part) for part in message.parts]}


def _block(part: TextPart | ImagePart) -> dict[str, Any]:
    if isinstance(part, TextPart):
        return {"type": "text", "text": part.text}
    data = base64.b64encode(part.data).decode("ascii")
    return {"type": "image", "source": {"type": "base64", "media_type": part.mime, "data": data}}
