"""Requests as plain text for people: every message's text, each image as a one-line placeholder.

A request that continues the previous one's conversation (the chain's next turn, a re-ask) shows
only its new messages, so a transcript reads as the conversation it is. Images appear as
``<image frame 42, 1.40 s | 512x384 image/jpeg | sha256 1a2b3c4d5e6f>``: enough to tell which
frame was sent and to compare two transcripts exactly, as the golden prompt files do.
"""

from __future__ import annotations

from collections.abc import Sequence

from chain_of_modality.reasoning.strategies import Request
from chain_of_modality.vlm.messages import ImagePart, Message, TextPart
from chain_of_modality.vlm.tokens import estimate_tokens, image_size

_SHA_CHARS = 12


def render_requests(requests: Sequence[Request], *, provider: str = "openai") -> str:
    """The requests of an analysis as text, with each one's estimated prompt tokens on ``provider``.

    A message shown before in full (the system message of each of several requests) is shown
    again only as a reference to the request it first appeared in.
    """
    blocks = []
    previous: tuple[Message, ...] = ()
    first_seen: dict[Message, int] = {}
    for number, request in enumerate(requests, 1):
        tokens = estimate_tokens(request.messages, provider=provider)
        continues = bool(previous) and request.messages[: len(previous)] == previous
        shown = request.messages[len(previous) :] if continues else request.messages
        how = "continues the conversation above" if continues else f"{len(request.messages)} messages"
        blocks.append(
            f"=== request {number} of {len(requests)}: stage {request.stage}, {how}, "
            f"~{tokens} prompt tokens ({provider}) ==="
        )
        for message in shown:
            if message in first_seen:
                blocks.append(f"--- {message.role}: as in request {first_seen[message]} ---")
            else:
                first_seen[message] = number
                blocks.append(render_message(message))
        blocks.append(f"=== reply to request {number} ===\n{request.reply}")
        previous = (*request.messages, Message.text("assistant", request.reply))
    return "\n\n".join(blocks) + "\n"


def render_message(message: Message) -> str:
    """One message: a ``--- role ---`` line, then its parts, images as placeholders."""
    lines = [f"--- {message.role} ---"]
    for part in message.parts:
        lines.append(part.text if isinstance(part, TextPart) else image_placeholder(part))
    return "\n".join(lines)


def image_placeholder(image: ImagePart) -> str:
    """``<image LABEL | WxH MIME | sha256 PREFIX>``."""
    width, height = image_size(image)
    label = f"{image.label} | " if image.label else ""
    return f"<image {label}{width}x{height} {image.mime} | sha256 {image.sha256[:_SHA_CHARS]}>"
