"""OpenAI chat completions, and every OpenAI-compatible server (vLLM, Ollama, LM Studio, ...).

Wire format (``POST {base_url}/chat/completions``): the system message first, then the turns;
a message of one text part is sent as a plain string (what every compatible server accepts),
others as content parts, images as ``{"type": "image_url", "image_url": {"url":
"data:image/png;base64,..."}}``. The output limit goes out as ``max_completion_tokens`` to the
official API (which requires it for reasoning models) and as ``max_tokens`` to other servers
(the name all of them know). A reply is read from ``choices[0].message.content``; ``refusal`` or
``finish_reason == "content_filter"`` is a refusal; usage from ``prompt_tokens`` and
``completion_tokens``. The SDK's own retries are off (``max_retries=0``): the base class retries.
"""

from __future__ import annotations

import base64
from typing import Any

import openai

from chain_of_modality.vlm.hosted import StainlessBackend
from chain_of_modality.vlm.messages import ImagePart, Message, TextPart
from chain_of_modality.vlm.reply import FINISH_LENGTH, FINISH_REFUSAL, FINISH_STOP, Reply

_FINISH_REASONS = {"stop": FINISH_STOP, "length": FINISH_LENGTH, "content_filter": FINISH_REFUSAL}


class OpenAIBackend(StainlessBackend):
    """``openai:MODEL``: the official ``openai`` SDK, against the OpenAI API or a compatible server."""

    kind = "openai"
    key_env = "OPENAI_API_KEY"
    official_base_url = "https://api.openai.com/v1"
    sdk = openai
    client_class = openai.OpenAI

    def _send(
        self, messages: tuple[Message, ...], *, temperature: float, max_tokens: int, seed: int | None
    ) -> Any:
        limit = {"max_tokens" if self.endpoint else "max_completion_tokens": max_tokens}
        extra = {} if seed is None else {"seed": seed}
        return self._client.chat.completions.create(
            model=self.model,
            messages=[_message(message) for message in messages],
            temperature=temperature,
            **limit,
            **extra,
        )

    def _api_message(self, error: openai.APIStatusError) -> str:
        body = error.body if isinstance(error.body, dict) else {}
        return str(body.get("message") or error.message)

    def _read(self, completion: Any) -> Reply:
        # Compatible servers leave out fields the official API always sends: read defensively.
        usage = getattr(completion, "usage", None)
        tokens_in = getattr(usage, "prompt_tokens", None) or 0
        tokens_out = getattr(usage, "completion_tokens", None) or 0
        answered_by = getattr(completion, "model", None) or self.model
        choices = getattr(completion, "choices", None)
        if not choices:
            return Reply("", answered_by, tokens_in, tokens_out, finish_reason="no choices")
        choice = choices[0]
        if choice.message.refusal:
            text, finish = choice.message.refusal, FINISH_REFUSAL
        else:
            text = choice.message.content or ""
            finish = _FINISH_REASONS.get(choice.finish_reason, str(choice.finish_reason))
        return Reply(text, answered_by, tokens_in, tokens_out, finish_reason=finish)


def _message(message: Message) -> dict[str, Any]:
    """One chat message in the OpenAI format."""
    if len(message.parts) == 1 and isinstance(message.parts[0], TextPart):
        return {"role": message.role, "content": message.parts[0].text}
    return {"role": message.role, "content": [_part(part) for part in message.parts]}


def _part(part: TextPart | ImagePart) -> dict[str, Any]:
    if isinstance(part, TextPart):
        return {"type": "text", "text": part.text}
    url = f"data:{part.mime};base64,{base64.b64encode(part.data).decode('ascii')}"
    return {"type": "image_url", "image_url": {"url": url}}
