"""The three fakes side by side, a backend wired to each, and real test images."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from chain_of_modality.vlm import RetryPolicy, VLMBackend, make_backend
from fakes.anthropic_server import FakeAnthropic
from fakes.gemini_server import FakeGemini
from fakes.openai_server import FakeOpenAI
from fakes.server import FakeAPIServer

FAKES: dict[str, type[FakeAPIServer]] = {
    "openai": FakeOpenAI,
    "gemini": FakeGemini,
    "anthropic": FakeAnthropic,
}
# A key distinctive enough to grep for in every file and message the backends produce.
SECRET = "sk-test-DO-NOT-LEAK-7f3a9c"
KEY_VARIABLE = {"openai": "OPENAI_API_KEY", "gemini": "GEMINI_API_KEY", "anthropic": "ANTHROPIC_API_KEY"}
# How each SDK carries the key (header name, value).
KEY_HEADER = {
    "openai": ("authorization", f"Bearer {SECRET}"),
    "gemini": ("x-goog-api-key", SECRET),
    "anthropic": ("authorization", f"Bearer {SECRET}"),
}
# Retries without waiting (no jitter, waits of at most 10 ms) and a short time-out [s].
FAST_RETRY = RetryPolicy(max_retries=2, backoff_s=0.001, backoff_max_s=0.01, jitter=0.0)
TIMEOUT_S = 0.5
PHOTO = Path(__file__).parent.parent / "data" / "hand-photos" / "hands-2.jpg"


def backend_for(provider: str, fake: FakeAPIServer, **options: Any) -> VLMBackend:
    """A backend of ``provider`` pointed at ``fake``, with the test key and fast retries."""
    options.setdefault("retry", FAST_RETRY)
    options.setdefault("timeout_s", TIMEOUT_S)
    return make_backend(
        f"{provider}:test-model", base_url=fake.base_url, env={KEY_VARIABLE[provider]: SECRET}, **options
    )


def photo_jpeg() -> bytes:
    """A real photograph (two hands; see tests/data/hand-photos/README.md), JPEG bytes."""
    return PHOTO.read_bytes()


def photo_png(width: int = 96) -> bytes:
    """The same photograph shrunk to ``width`` pixels and encoded as PNG."""
    from PIL import Image

    with Image.open(PHOTO) as image:
        small = image.convert("RGB").resize((width, round(width * image.height / image.width)))
    buffer = io.BytesIO()
    small.save(buffer, format="PNG")
    return buffer.getvalue()
