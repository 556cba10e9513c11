"""A fake Anthropic Messages API: ``POST /v1/messages``.

Refusal variant: ``"refusal"`` (``stop_reason == "refusal"`` with ``stop_details.explanation``).
"""

from __future__ import annotations

import base64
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

PATH = "/v1/messages"
_ERROR_TYPES = {
    400: "invalid_request_error",
    401: "authentication_error",
    404: "not_found_error",
    429: "rate_limit_error",
    529: "overloaded_error",
}


class FakeAnthropic(FakeAPIServer):
    """Answers as api.anthropic.com does; ``base_url`` is what the SDK's ``base_url`` should be."""

    @property
    def base_url(self) -> str:
        return self.url

    def model_of(self, path: str) -> str | None:
        return "from-body" if path == PATH else None

    def render(
        self, behaviour: Behaviour, model: str, request: RecordedRequest
    ) -> tuple[int, dict[str, str], Any]:
        if isinstance(behaviour, Fail):
            headers = {} if behaviour.retry_after is None else {"retry-after": f"{behaviour.retry_after:g}"}
            return behaviour.status, headers, self.error_body(behaviour.status, behaviour.message, None)
        content: list[dict[str, Any]] = []
        stop_reason, stop_details = "end_turn", None
        tokens_in, tokens_out = 123, 45
        if isinstance(behaviour, Answer):
            if behaviour.thought is not None:
                content.append(
                    {"type": "thinking", "thinking": behaviour.thought, "signature": "c2lnbmF0dXJl"}
                )
            content.append({"type": "text", "text": behaviour.text})
            tokens_in, tokens_out = behaviour.tokens_in, behaviour.tokens_out
        elif isinstance(behaviour, Truncate):
            content.append({"type": "text", "text": behaviour.text})
            stop_reason = "max_tokens"
        elif isinstance(behaviour, Refuse):
            stop_reason = "refusal"
            stop_details = {"type": "refusal", "category": "general_harms", "explanation": behaviour.text}
        elif isinstance(behaviour, Empty):
            pass
        body = {
            "id": "msg_fake",
            "type": "message",
            "role": "assistant",
            "model": request.body["model"],
            "content": content,
            "stop_reason": stop_reason,
            "stop_sequence": None,
            "stop_details": stop_details,
            "usage": {
                "input_tokens": tokens_in,
                "output_tokens": tokens_out,
                "cache_creation_input_tokens": 0,
                "cache_read_input_tokens": 0,
                "service_tier": "standard",
            },
        }
        return 200, {}, body

    def error_body(self, status: int, message: str, retry_after: float | None) -> Any:
        kind = _ERROR_TYPES.get(status, "api_error")
        return {"type": "error", "error": {"type": kind, "message": message}, "request_id": "req_fake"}

    @staticmethod
    def conversation(body: dict[str, Any]) -> list[Turn]:
        assert isinstance(body["max_tokens"], int), "max_tokens is required"
        turns: list[Turn] = []
        system = body.get("system")
        if system is not None:
            texts = [system] if isinstance(system, str) else [block["text"] for block in system]
            turns.append(("system", texts))
        for message in body["messages"]:
            assert message["role"] in ("user", "assistant"), message["role"]
            content = message["content"]
            if isinstance(content, str):
                turns.append((message["role"], [content]))
                continue
            parts: list[str | tuple[str, bytes]] = []
            for block in content:
                if block["type"] == "text":
                    parts.append(block["text"])
                else:
                    assert block["type"] == "image" and message["role"] == "user", block["type"]
                    source = block["source"]
                    assert source["type"] == "base64", source["type"]
                    assert source["media_type"] in ("image/png", "image/jpeg", "image/gif", "image/webp")
                    parts.append((source["media_type"], base64.b64decode(source["data"], validate=True)))
            turns.append((message["role"], parts))
        return turns
