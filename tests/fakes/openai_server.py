"""A fake OpenAI chat-completions API: ``POST /v1/chat/completions``.

Refusal variants: ``"refusal"`` (``message.refusal`` set, no content) and ``"content_filter"``
(``finish_reason == "content_filter"``).
"""

from __future__ import annotations

import base64
import re
from typing import Any

from fakes.server import (
    Answer,
    Behaviour,
    Empty,
    Fail,
    FakeAPIServer,
    RecordedRequest,
    Refuse,
    Truncate,
    Turn,
)

PATH = "/v1/chat/completions"
_DATA_URL = re.compile(r"data:(image/(?:png|jpeg));base64,([A-Za-z0-9+/]+=*)")
_ERROR_TYPES = {429: "rate_limit_exceeded", 400: "invalid_request_error", 401: "invalid_api_key"}


class FakeOpenAI(FakeAPIServer):
    """Answers as api.openai.com does; ``base_url`` is what the SDK's ``base_url`` should be."""

    @property
    def base_url(self) -> str:
        return f"{self.url}/v1"

    def model_of(self, path: str) -> str | None:
        return "from-body" if path == PATH else None

    def render(
        self, behaviour: Behaviour, model: str, request: RecordedRequest
    ) -> tuple[int, dict[str, str], Any]:
        if isinstance(behaviour, Fail):
            headers = {} if behaviour.retry_after is None else {"retry-after": f"{behaviour.retry_after:g}"}
            return behaviour.status, headers, self.error_body(behaviour.status, behaviour.message, None)
        content: str | None = None
        refusal = None
        finish = "stop"
        tokens_in, tokens_out = 123, 45
        if isinstance(behaviour, Answer):
            content, tokens_in, tokens_out = behaviour.text, behaviour.tokens_in, behaviour.tokens_out
        elif isinstance(behaviour, Truncate):
            content, finish = behaviour.text, "length"
        elif isinstance(behaviour, Refuse) and behaviour.variant == "content_filter":
            content, finish = "", "content_filter"
        elif isinstance(behaviour, Refuse):
            refusal = behaviour.text
        elif isinstance(behaviour, Empty):
            content = ""
        body = {
            "id": "chatcmpl-fake",
            "object": "chat.completion",
            "created": 1_700_000_000,
            "model": f"{request.body['model']}-2024-08-06",
            "choices": [
                {
                    "index": 0,
                    "message": {
                        "role": "assistant",
                        "content": content,
                        "refusal": refusal,
                        "annotations": [],
                    },
                    "logprobs": None,
                    "finish_reason": finish,
                }
            ],
            "usage": {
                "prompt_tokens": tokens_in,
                "completion_tokens": tokens_out,
                "total_tokens": tokens_in + tokens_out,
                "prompt_tokens_details": {"cached_tokens": 0, "audio_tokens": 0},
                "completion_tokens_details": {"reasoning_tokens": 0, "audio_tokens": 0},
            },
            "service_tier": "default",
            "system_fingerprint": "fp_fake",
        }
        return 200, {}, body

    def error_body(self, status: int, message: str, retry_after: float | None) -> Any:
        kind = _ERROR_TYPES.get(status, "server_error")
        return {"error": {"message": message, "type": kind, "param": None, "code": kind}}

    @staticmethod
    def conversation(body: dict[str, Any]) -> list[Turn]:
        turns: list[Turn] = []
        for message in body["messages"]:
            assert message["role"] in ("system", "user", "assistant"), message["role"]
            content = message["content"]
            if isinstance(content, str):
                turns.append((message["role"], [content]))
                continue
            parts: list[str | tuple[str, bytes]] = []
            for part in content:
                if part["type"] == "text":
                    parts.append(part["text"])
                else:
                    assert part["type"] == "image_url" and message["role"] == "user", part["type"]
                    match = _DATA_URL.fullmatch(part["image_url"]["url"])
                    assert match, part["image_url"]["url"][:40]
                    parts.append((match.group(1), base64.b64decode(match.group(2), validate=True)))
            turns.append((message["role"], parts))
        return turns
