"""Prompt-size estimates before sending, for reports ("prompt tokens per minute of demo").

The real counts come back from each API (``Reply.tokens_in``); these estimates only need to be
right within some tens of percent, without a tokenizer:

- text: 4 characters a token (English prose and numbers in the providers' BPE tokenizers), plus
  4 tokens of framing per message;
- images, by provider, from the image's size in pixels (read from its header):

  - ``openai`` (GPT-4o class, detail ``auto`` = high): fit in 2048x2048, shorter side down to 768,
    then 85 + 170 per 512x512 tile;
  - ``anthropic``: long side down to 1568, then width x height / 750;
  - ``gemini``: 258 if both sides are <= 384, else 258 per 768x768 tile;
  - any other provider: as ``openai``.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence

from chain_of_modality.vlm.errors import ConversationError
from chain_of_modality.vlm.messages import ImagePart, Message, TextPart

CHARS_PER_TOKEN = 4.0
MESSAGE_OVERHEAD_TOKENS = 4
_OPENAI_BASE, _OPENAI_TILE, _OPENAI_TILE_PX, _OPENAI_MAX_PX, _OPENAI_SHORT_PX = 85, 170, 512, 2048, 768
_ANTHROPIC_MAX_PX, _ANTHROPIC_PX_PER_TOKEN = 1568, 750.0
_GEMINI_TOKENS, _GEMINI_SMALL_PX, _GEMINI_TILE_PX = 258, 384, 768


def estimate_tokens(messages: Sequence[Message], *, provider: str = "openai") -> int:
    """Estimated prompt tokens of a conversation on ``provider`` (see the module docstring).

    Args:
        messages: the conversation.
        provider: ``"openai"``, ``"anthropic"`` or ``"gemini"`` (others are estimated as openai).

    Returns:
        Tokens, >= 0.
    """
    total = 0
    for message in messages:
        total += MESSAGE_OVERHEAD_TOKENS
        for part in message.parts:
            if isinstance(part, TextPart):
                total += math.ceil(len(part.text) / CHARS_PER_TOKEN)
            else:
                total += image_tokens(part, provider=provider)
    return total


def image_tokens(image: ImagePart, *, provider: str = "openai") -> int:
    """Estimated tokens one inline image costs on ``provider``."""
    width, height = image_size(image)
    if provider == "anthropic":
        scale = min(1.0, _ANTHROPIC_MAX_PX / max(width, height))
        return math.ceil(width * scale * height * scale / _ANTHROPIC_PX_PER_TOKEN)
    if provider == "gemini":
        if width <= _GEMINI_SMALL_PX and height <= _GEMINI_SMALL_PX:
            return _GEMINI_TOKENS
        return _GEMINI_TOKENS * math.ceil(width / _GEMINI_TILE_PX) * math.ceil(height / _GEMINI_TILE_PX)
    scale = min(1.0, _OPENAI_MAX_PX / max(width, height))
    scale *= min(1.0, _OPENAI_SHORT_PX / (min(width, height) * scale))
    tiles = math.ceil(width * scale / _OPENAI_TILE_PX) * math.ceil(height * scale / _OPENAI_TILE_PX)
    return _OPENAI_BASE + _OPENAI_TILE * tiles


def image_size(image: ImagePart) -> tuple[int, int]:
    """(width, height) of an image [px], from its header (Pillow reads no pixels for this).

    Raises:
        ConversationError: the bytes are not a readable image.
    """
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(io.BytesIO(image.data)) as opened:
            return opened.size
    except (UnidentifiedImageError, OSError) as error:
        raise ConversationError(
            f"image {image.label or ''!r} cannot be read ({error}): re-encode it"
        ) from None
