"""A fake Gemini Developer API: ``POST /v1*/models/MODEL:generateContent``.

Refusal variants: ``"refusal"`` (a candidate with ``finishReason: SAFETY``) and
``"blocked_prompt"`` (no candidates, ``promptFeedback.blockReason``). A 429 carries its wait as a
``google.rpc.RetryInfo`` detail in the body, as Google's servers send it.
"""

from __future__ import annotations

import base64
import binascii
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

_PATH = re.compile(r"^/v1[a-z0-9]*/models/([^/:]+):generateContent$")
_STATUS_NAMES = {
    400: "INVALID_ARGUMENT",
    403: "PERMISSION_DENIED",
    404: "NOT_FOUND",
    429: "RESOURCE_EXHAUSTED",
    500: "INTERNAL",
    503: "UNAVAILABLE",
}


class FakeGemini(FakeAPIServer):
    """Answers as generativelanguage.googleapis.com does."""

    @property
    def base_url(self) -> str:
        return self.url

    def model_of(self, path: str) -> str | None:
        match = _PATH.match(path)
        return match.group(1) if match else None

    def render(
        self, behaviour: Behaviour, model: str, request: RecordedRequest
    ) -> tuple[int, dict[str, str], Any]:
        if isinstance(behaviour, Fail):
            return (
                behaviour.status,
                {},
                self.error_body(behaviour.status, behaviour.message, behaviour.retry_after),
            )
        tokens_in, tokens_out, thoughts = 123, 45, 0
        parts: list[dict[str, Any]] = []
        finish = "STOP"
        if isinstance(behaviour, Answer):
            if behaviour.thought is not None:
                parts.append({"text": behaviour.thought, "thought": True})
                thoughts = 17
            parts.append({"text": behaviour.text})
            tokens_in, tokens_out = behaviour.tokens_in, behaviour.tokens_out
        elif isinstance(behaviour, Truncate):
            parts.append({"text": behaviour.text})
            finish = "MAX_TOKENS"
        elif isinstance(behaviour, Refuse):
            finish = "SAFETY"
        usage = {
            "promptTokenCount": tokens_in,
            "candidatesTokenCount": tokens_out,
            "totalTokenCount": tokens_in + tokens_out + thoughts,
            "promptTokensDetails": [{"modality": "TEXT", "tokenCount": tokens_in}],
        }
        if thoughts:
            usage["thoughtsTokenCount"] = thoughts
        if isinstance(behaviour, Refuse) and behaviour.variant == "blocked_prompt":
            body = {"promptFeedback": {"blockReason": "PROHIBITED_CONTENT"}, "usageMetadata": usage}
            return 200, {}, body
        content: dict[str, Any] = {"role": "model"}
        if parts and not isinstance(behaviour, Empty):
            content["parts"] = parts
        candidate: dict[str, Any] = {"content": content, "finishReason": finish, "index": 0}
        if isinstance(behaviour, Refuse):
            candidate["safetyRatings"] = [
                {"category": "HARM_CATEGORY_DANGEROUS_CONTENT", "probability": "HIGH", "blocked": True}
            ]
        body = {
            "candidates": [candidate],
            "usageMetadata": usage,
            "modelVersion": f"{model}-001",
            "responseId": "r1",
        }
        return 200, {}, body

    def error_body(self, status: int, message: str, retry_after: float | None) -> Any:
        error: dict[str, Any] = {
            "code": status,
            "message": message,
            "status": _STATUS_NAMES.get(status, "UNKNOWN"),
        }
        if retry_after is not None:
            error["details"] = [
                {"@type": "type.googleapis.com/google.rpc.RetryInfo", "retryDelay": f"{retry_after:g}s"}
            ]
        return {"error": error}

    @staticmethod
    def conversation(body: dict[str, Any]) -> list[Turn]:
        turns: list[Turn] = []
        if "systemInstruction" in body:
            turns.append(("system", [_part(part, "system") for part in body["systemInstruction"]["parts"]]))
        for content in body["contents"]:
            role = {"user": "user", "model": "assistant"}[content["role"]]
            turns.append((role, [_part(part, role) for part in content["parts"]]))
        return turns


def _part(part: dict[str, Any], role: str) -> str | tuple[str, bytes]:
    if "text" in part:
        return part["text"]
    inline = part["inlineData"]
    assert role == "user", f"an image in a {role} turn"
    mime = inline.get("mimeType", inline.get("mime_type"))  # proto JSON takes either spelling
    assert mime in ("image/png", "image/jpeg"), mime
    return mime, decode_proto_bytes(inline["data"])


def decode_proto_bytes(data: str) -> bytes:
    """Bytes from proto3 JSON, which takes standard or URL-safe base64, padded or not."""
    data = data.replace("-", "+").replace("_", "/")
    try:
        return base64.b64decode(data + "=" * (-len(data) % 4), validate=True)
    except binascii.Error as error:
        raise AssertionError(f"inlineData.data is not base64: {error}") from None
