"""Backends that reach a provider's API through its official SDK, and how an SDK's failures are read.

Every failure becomes one of two things, the same way for every provider: a
:class:`~chain_of_modality.vlm.base.RetryableFailure` (a time-out, a lost connection, a rate limit, a
server error; :meth:`~chain_of_modality.vlm.base.VLMBackend.complete` tries again) or a
:class:`~chain_of_modality.vlm.errors.ModelRequestError` with a hint at the fix. The API key is
redacted from any text an API sends back before it reaches a message.
"""

from __future__ import annotations

import types
from abc import abstractmethod
from collections.abc import Mapping
from typing import Any

from chain_of_modality.vlm.base import RetryableFailure, VLMBackend
from chain_of_modality.vlm.errors import ModelRequestError
from chain_of_modality.vlm.messages import Message
from chain_of_modality.vlm.reply import Reply

DEFAULT_TIMEOUT_S = 120.0  # one attempt; a model reading a dozen images can take a minute
# HTTP statuses worth another attempt: time-out, conflict (a lock on the provider's side), rate limit,
# and every server error (529: Anthropic "overloaded").
_RETRYABLE_STATUSES = frozenset({408, 409, 429}) | frozenset(range(500, 600))
_REDACTED = "[redacted]"


class HostedBackend(VLMBackend):
    """A provider's API through its official SDK: the key, endpoint and time limit every such backend holds.

    Subclasses set ``official_base_url`` and build their SDK client in :meth:`_make_client`, with the
    SDK's own retries off (``complete`` retries, the same way for every provider).

    Args:
        model: the model id the provider knows.
        api_key: the key; kept only to build the client and to redact it from error messages.
        base_url: another endpoint (an OpenAI-compatible server, a proxy, a test server), or None for
            the provider's own.
        timeout_s: time limit of one attempt [s].
        **options: cache, recorder, retry, rng (see :class:`VLMBackend`).
    """

    official_base_url: str

    def __init__(
        self,
        model: str,
        *,
        api_key: str,
        base_url: str | None = None,
        timeout_s: float = DEFAULT_TIMEOUT_S,
        **options: Any,
    ) -> None:
        super().__init__(model, endpoint=base_url.rstrip("/") if base_url else None, **options)
        self._secret = api_key
        self._timeout_s = timeout_s
        self._base_url = base_url or self.official_base_url
        self._client = self._make_client(api_key, self._base_url, timeout_s)

    @abstractmethod
    def _make_client(self, api_key: str, base_url: str, timeout_s: float) -> Any:
        """The SDK client for ``base_url``, with a ``timeout_s`` limit and no retries of its own."""

    def _timed_out(self) -> RetryableFailure:
        """The failure of an attempt that ran out of time."""
        return RetryableFailure(f"time-out after {self._timeout_s:g} s")

    def _unreachable(self, url: object, cause: str) -> RetryableFailure:
        """The failure of an attempt that reached no server at ``url``; ``cause`` as the transport said."""
        return RetryableFailure(f"no connection to {url}: {_redact(cause, self._secret)}")

    def _http_failure(self, status: int, api_message: str, retry_after_s: float | None) -> Exception:
        """The exception for an HTTP error status, retryable or not.

        :class:`RetryableFailure` for a time-out, rate limit or server error; otherwise
        :class:`ModelRequestError` with a hint at the fix.

        Args:
            status: the HTTP status.
            api_message: the error message the API sent (the key is redacted from it here).
            retry_after_s: the server's requested wait [s], if any.
        """
        message = " ".join(_redact(api_message, self._secret).split())[:300]
        if status in _RETRYABLE_STATUSES:
            return RetryableFailure(f"HTTP {status}: {message}", status=status, retry_after_s=retry_after_s)
        hints = {
            401: f"check the API key in {self.key_env}",
            403: f"check the API key in {self.key_env} and its permissions",
            404: f"check the model name {self.model!r} and the base URL",
        }
        hint = hints.get(status, "the request was not retried")
        rejection = f"{self.name}: HTTP {status} from the API: {message} ({hint})"
        return ModelRequestError(rejection, status=status)


class StainlessBackend(HostedBackend):
    """A provider whose SDK is built like ``openai``'s (``openai``, ``anthropic``: both made by Stainless).

    Such SDKs take the same client arguments and raise the same three errors (time-out, no
    connection, an HTTP status), so one :meth:`_complete` reads them for both; a subclass names its
    SDK, sends the request in :meth:`_send` and reads the answer in :meth:`_read`.
    """

    sdk: types.ModuleType
    client_class: type[Any]

    def _make_client(self, api_key: str, base_url: str, timeout_s: float) -> Any:
        return self.client_class(api_key=api_key, base_url=base_url, timeout=timeout_s, max_retries=0)

    def _complete(
        self, messages: tuple[Message, ...], *, temperature: float, max_tokens: int, seed: int | None
    ) -> Reply:
        try:
            response = self._send(messages, temperature=temperature, max_tokens=max_tokens, seed=seed)
        except self.sdk.APITimeoutError:
            raise self._timed_out() from None
        except self.sdk.APIConnectionError as error:
            raise self._unreachable(self._client.base_url, str(error.__cause__ or error)) from None
        except self.sdk.APIStatusError as error:
            retry_after_s = parse_retry_after(error.response.headers)
            raise self._http_failure(error.status_code, self._api_message(error), retry_after_s) from None
        return self._read(response)

    @abstractmethod
    def _send(
        self, messages: tuple[Message, ...], *, temperature: float, max_tokens: int, seed: int | None
    ) -> Any:
        """The SDK's response to one request for ``messages``."""

    @abstractmethod
    def _read(self, response: Any) -> Reply:
        """The reply in ``response``, with a normalised ``finish_reason``."""

    @abstractmethod
    def _api_message(self, error: Any) -> str:
        """The message of an HTTP error response (the SDK's own summary when the body has none)."""


def _redact(text: str, secret: str | None) -> str:
    """``text`` with every occurrence of ``secret`` (an API key) replaced."""
    return text.replace(secret, _REDACTED) if secret else text


def parse_retry_after(headers: Mapping[str, str] | None) -> float | None:
    """The wait a response asks for [s], from ``retry-after-ms`` or ``retry-after`` (seconds)."""
    if not headers:
        return None
    lowered = {key.lower(): value for key, value in headers.items()}
    for name, scale in (("retry-after-ms", 1e-3), ("retry-after", 1.0)):
        try:
            value = float(lowered[name]) * scale
        except (KeyError, ValueError):
            continue
        if value >= 0:
            return value
    return None
