"""Gemini through the official ``google-genai`` SDK (Gemini Developer API).

Wire format (``POST {base_url}/{version}/models/{model}:generateContent``): the system message as
``systemInstruction``, the turns as ``contents`` with roles ``user`` and ``model``, images as
``inlineData`` (the SDK base64-encodes bytes URL-safe, with padding). A reply is read from
``candidates[0].content.parts[].text`` (thought parts left out); a ``SAFETY``-like finish reason,
a ``promptFeedback.blockReason`` or no candidate at all is a refusal; usage from
``usageMetadata.promptTokenCount`` and ``candidatesTokenCount`` + ``thoughtsTokenCount``.

google-genai retries nothing and waits forever unless told: the client gets a time-out
(``HttpOptions.timeout``, in ms) and one attempt per call (``HttpRetryOptions(attempts=1)``), and
the base class retries, as for every backend.
"""

from __future__ import annotations

import importlib
import re
from typing import Any

from google import genai
from google.genai import errors as genai_errors
from google.genai import types
from google.genai.client import DebugConfig

from chain_of_modality.vlm.hosted import HostedBackend, parse_retry_after
from chain_of_modality.vlm.messages import Message, TextPart
from chain_of_modality.vlm.reply import FINISH_LENGTH, FINISH_REFUSAL, FINISH_STOP, Reply

_ROLES = {"user": "user", "assistant": "model"}
_REFUSALS = frozenset(
    {
        "SAFETY",
        "RECITATION",
        "BLOCKLIST",
        "PROHIBITED_CONTENT",
        "SPII",
        "IMAGE_SAFETY",
        "IMAGE_PROHIBITED_CONTENT",
        "MODEL_ARMOR",
    }
)
_RETRY_DELAY = re.compile(r"^\s*(\d+(?:\.\d+)?)s\s*$")  # google.rpc.RetryInfo "retryDelay": "31s"


def _transport_errors() -> tuple[tuple[type[Exception], ...], tuple[type[Exception], ...]]:
    """(time-out, other transport) exception classes of whichever httpx the SDK may use."""
    timeouts: list[type[Exception]] = []
    transports: list[type[Exception]] = []
    for name in ("httpx2", "httpx"):
        try:
            module = importlib.import_module(name)
        except ImportError:
            continue
        timeouts.append(module.TimeoutException)
        transports.append(module.TransportError)
    return tuple(timeouts), tuple(transports)


_TIMEOUT_ERRORS, _TRANSPORT_ERRORS = _transport_errors()


class GeminiBackend(HostedBackend):
    """``gemini:MODEL``: Google's Gemini models."""

    kind = "gemini"
    key_env = "GEMINI_API_KEY (or GOOGLE_API_KEY)"
    official_base_url = "https://generativelanguage.googleapis.com/"

    def _make_client(self, api_key: str, base_url: str, timeout_s: float) -> genai.Client:
        http_options = types.HttpOptions(
            base_url=base_url,
            timeout=max(1, round(timeout_s * 1000)),
            retry_options=types.HttpRetryOptions(attempts=1),
        )
        # An explicit DebugConfig keeps GOOGLE_GENAI_CLIENT_MODE & co. from the environment out.
        debug = DebugConfig(client_mode=None, replays_directory=None, replay_id=None)
        return genai.Client(vertexai=False, api_key=api_key, http_options=http_options, debug_config=debug)

    def _complete(
        self, messages: tuple[Message, ...], *, temperature: float, max_tokens: int, seed: int | None
    ) -> Reply:
        system = [message for message in messages if message.role == "system"]
        config = types.GenerateContentConfig(
            system_instruction=_content(system[0]) if system else None,
            temperature=temperature,
            max_output_tokens=max_tokens,
            seed=seed,
            # No tools are given: without this the SDK still runs (and logs) its function-calling loop.
            automatic_function_calling=types.AutomaticFunctionCallingConfig(disable=True),
        )
        contents = [_content(message) for message in messages if message.role != "system"]
        try:
            response = self._client.models.generate_content(
                model=self.model, contents=contents, config=config
            )
        except genai_errors.APIError as error:
            api_message = str(error.message or error.status or error)
            raise self._http_failure(error.code, api_message, _retry_after(error)) from None
        except _TIMEOUT_ERRORS:
            raise self._timed_out() from None
        except _TRANSPORT_ERRORS as error:
            raise self._unreachable(self._base_url, str(error) or type(error).__name__) from None
        return _reply(response, self.model)


def _content(message: Message) -> types.Content:
    parts = [
        types.Part.from_text(text=part.text)
        if isinstance(part, TextPart)
        else types.Part.from_bytes(data=part.data, mime_type=part.mime)
        for part in message.parts
    ]
    return types.Content(role=_ROLES.get(message.role), parts=parts)


def _reply(response: types.GenerateContentResponse, model: str) -> Reply:
    usage = response.usage_metadata
    tokens_in = (usage.prompt_token_count or 0) if usage else 0
    tokens_out = ((usage.candidates_token_count or 0) + (usage.thoughts_token_count or 0)) if usage else 0
    answered_by = response.model_version or model
    if not response.candidates:
        feedback = response.prompt_feedback
        if feedback is not None and feedback.block_reason is not None:
            detail = f": {feedback.block_reason_message}" if feedback.block_reason_message else ""
            text = f"the prompt was blocked ({_name(feedback.block_reason)}){detail}"
            return Reply(text, answered_by, tokens_in, tokens_out, finish_reason=FINISH_REFUSAL)
        return Reply("", answered_by, tokens_in, tokens_out, finish_reason="no candidates")
    candidate = response.candidates[0]
    parts = candidate.content.parts if candidate.content and candidate.content.parts else []
    text = "".join(part.text for part in parts if part.text and not part.thought)
    reason = _name(candidate.finish_reason) if candidate.finish_reason is not None else "STOP"
    if reason in _REFUSALS:
        detail = f": {candidate.finish_message}" if candidate.finish_message else ""
        return Reply(
            f"stopped for {reason}{detail}", answered_by, tokens_in, tokens_out, finish_reason=FINISH_REFUSAL
        )
    finish = {"STOP": FINISH_STOP, "MAX_TOKENS": FINISH_LENGTH}.get(reason, reason.lower())
    return Reply(text, answered_by, tokens_in, tokens_out, finish_reason=finish)


def _name(value: Any) -> str:
    """An SDK enum's name (or the raw string the SDK kept when the value was new to it)."""
    return str(getattr(value, "value", value))


def _retry_after(error: genai_errors.APIError) -> float | None:
    """The wait asked for: a Retry-After header, or a google.rpc.RetryInfo detail in the body."""
    headers = getattr(error.response, "headers", None)
    wait = parse_retry_after(headers)
    if wait is not None:
        return wait
    details = error.details.get("error", error.details) if isinstance(error.details, dict) else {}
    for detail in details.get("details", []) if isinstance(details, dict) else []:
        match = _RETRY_DELAY.match(str(detail.get("retryDelay", ""))) if isinstance(detail, dict) else None
        if match:
            return float(match.group(1))
    return None
