"""Backends from their specs: ``openai:MODEL``, ``gemini:MODEL``, ``anthropic:MODEL``, ``replay:FILE``.

Keys come from the ``env`` mapping the caller passes (the CLI passes ``os.environ``); this module
never reads the environment itself. Provider SDKs are imported only when their backend is made.
"""

from __future__ import annotations

import difflib
import os
import random
import types
from collections.abc import Mapping
from pathlib import Path

from chain_of_modality.vlm.base import DEFAULT_MAX_RETRIES, RetryPolicy, VLMBackend
from chain_of_modality.vlm.cache import ResponseCache
from chain_of_modality.vlm.errors import MissingAPIKey, UnknownBackendError
from chain_of_modality.vlm.hosted import DEFAULT_TIMEOUT_S
from chain_of_modality.vlm.replay import Recorder, ReplayBackend

PROVIDERS = ("openai", "gemini", "anthropic", "replay")
# The spec of the offline reasoner: accepted wherever a model is, but it is no backend.
BUILTIN_REASONER = "builtin"
# Where each provider's key is looked for, in order.
KEY_VARIABLES: dict[str, tuple[str, ...]] = {
    "openai": ("OPENAI_API_KEY",),
    "gemini": ("GEMINI_API_KEY", "GOOGLE_API_KEY"),
    "anthropic": ("ANTHROPIC_API_KEY",),
}
# Servers on a --base-url often need no key, but every SDK insists on one.
PLACEHOLDER_KEY = "no-key-needed"
_EXAMPLES = {"openai": "gpt-4o", "gemini": "gemini-2.5-flash", "anthropic": "claude-sonnet-4-5"}
# Names people try for a provider, and the provider they mean.
_ALIASES = {
    "google": "gemini",
    "claude": "anthropic",
    "gpt": "openai",
    "vllm": "openai",
    "ollama": "openai",
    "lmstudio": "openai",
}
_NO_ENV: Mapping[str, str] = types.MappingProxyType({})


def make_backend(
    spec: str,
    *,
    base_url: str | None = None,
    cache_path: str | os.PathLike[str] | None = None,
    record: str | os.PathLike[str] | None = None,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    max_retries: int = DEFAULT_MAX_RETRIES,
    retry: RetryPolicy | None = None,
    env: Mapping[str, str] = _NO_ENV,
    rng: random.Random | None = None,
) -> VLMBackend:
    """The backend a spec names, with its cache and recorder.

    Args:
        spec: ``PROVIDER:MODEL`` (``openai:gpt-4o``), or ``replay:FILE`` (``replay:FILE@MODEL`` to
            pick one model's answers from a file that holds several).
        base_url: an OpenAI-compatible server for ``openai:`` (vLLM, Ollama, LM Studio), or
            another endpoint for ``gemini:`` / ``anthropic:``. With a base URL a missing key is
            allowed (local servers need none).
        cache_path: the response cache file, or None for no cache (``--no-cache``).
        record: a JSONL file to append every reply to (``--record FILE``), or None.
        timeout_s: time limit of one attempt [s].
        max_retries: attempts after the first on rate limits, server errors and time-outs.
        retry: the full retry policy instead (its ``max_retries`` wins over ``max_retries``).
        env: the environment to read API keys from.
        rng: randomness of the back-off jitter.

    Returns:
        The backend.

    Raises:
        UnknownBackendError: the spec is malformed, ``builtin``, or names no provider (the
            message suggests the closest).
        MissingAPIKey: the provider's key variable is not set.
        ReplayError: the replay file cannot be used.
        CacheError: the cache file cannot be used.
    """
    provider, colon, rest = spec.partition(":")
    provider = provider.strip().lower()
    if provider == BUILTIN_REASONER:
        raise UnknownBackendError(
            f"{BUILTIN_REASONER!r} is the offline reasoner, not a model: "
            "the reasoning stage runs it without a backend"
        )
    if provider not in PROVIDERS:
        raise UnknownBackendError(f"unknown backend {spec!r}; {_suggestion(spec, provider, bool(colon))}")
    if not rest.strip():
        what, example = ("file", "FILE") if provider == "replay" else ("model", _EXAMPLES[provider])
        raise UnknownBackendError(f"backend {spec!r} names no {what}: write {provider}:{example}")
    options = {
        "recorder": None if record is None else Recorder(record),
        "retry": retry or RetryPolicy(max_retries=max_retries),
        "rng": rng,
    }
    if provider == "replay":
        if base_url is not None:
            raise UnknownBackendError("--base-url does not apply to replay: a replay backend calls no server")
        path, model = _replay_target(rest)
        return ReplayBackend(path, model=model, **options)  # no cache: the answers are on disk already
    api_key = _api_key(provider, env, base_url)
    cache = None if cache_path is None else ResponseCache(cache_path)
    if provider == "openai":
        from chain_of_modality.vlm.openai_backend import OpenAIBackend as backend_class
    elif provider == "gemini":
        from chain_of_modality.vlm.gemini_backend import GeminiBackend as backend_class
    else:
        from chain_of_modality.vlm.anthropic_backend import AnthropicBackend as backend_class
    return backend_class(
        rest.strip(), api_key=api_key, base_url=base_url, timeout_s=timeout_s, cache=cache, **options
    )


def _api_key(provider: str, env: Mapping[str, str], base_url: str | None) -> str:
    """The provider's key from ``env``; a placeholder when a base URL is given and no key is set."""
    names = KEY_VARIABLES[provider]
    for name in names:
        value = env.get(name, "").strip()
        if value:
            return value
    if base_url is not None:
        return PLACEHOLDER_KEY
    raise MissingAPIKey(
        f"{provider}: no API key; set {' or '.join(names)} in the environment "
        f"(or give --base-url for a local server that needs none)"
    )


def _replay_target(rest: str) -> tuple[Path, str | None]:
    """The file (and model) of ``replay:FILE`` or ``replay:FILE@MODEL``."""
    path = Path(rest.strip())
    if path.exists() or "@" not in rest:
        return path, None
    file_part, _, model = rest.strip().rpartition("@")
    return Path(file_part), model or None


def _suggestion(spec: str, provider: str, has_colon: bool) -> str:
    """A hint for a spec that names no provider: the provider it most likely means."""
    prefixes = {**{name: name for name in PROVIDERS}, **_ALIASES}
    guess = next((name for prefix, name in prefixes.items() if provider.startswith(prefix)), None)
    if guess is None:
        guess = next(iter(difflib.get_close_matches(provider, PROVIDERS, n=1, cutoff=0.5)), None)
    if guess is None:
        hint = ""
    elif has_colon or provider in prefixes:
        hint = f"did you mean {guess!r}? "
    else:  # a bare model name such as gpt-4o
        hint = f"did you mean '{guess}:{spec.strip()}'? "
    return f"{hint}backends are {', '.join(f'{name}:...' for name in PROVIDERS)} (and {BUILTIN_REASONER})"
