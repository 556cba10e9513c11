"""The conversation a backend sends: messages of text and image parts, and its canonical JSON form.

The canonical form (:func:`request_document`) is what the cache key and the replay files are made
of: every field that changes what a model is asked, images by their SHA-256 instead of their bytes,
and nothing else (no API key, no image label, no stage name).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Literal

from chain_of_modality.vlm.errors import ConversationError

Role = Literal["system", "user", "assistant"]
ROLES: tuple[Role, ...] = ("system", "user", "assistant")

# What every provider accepts inline, with the leading bytes that identify each format.
IMAGE_MIMES: dict[str, tuple[bytes, ...]] = {
    "image/png": (b"\x89PNG\r\n\x1a\n",),
    "image/jpeg": (b"\xff\xd8\xff",),
}
REQUEST_FORMAT_VERSION = 1


@dataclass(frozen=True)
class TextPart:
    """A piece of text in a message."""

    text: str

    def __post_init__(self) -> None:
        if not isinstance(self.text, str):
            raise ConversationError(f"TextPart.text must be a str, got {type(self.text).__name__}")


@dataclass(frozen=True)
class ImagePart:
    """An image sent inline (base64 in the request body).

    Attributes:
        data: the encoded file, PNG or JPEG bytes (what ``mime`` says; checked on creation).
        mime: ``"image/png"`` or ``"image/jpeg"``.
        label: a name for people reading transcripts and reports (``"frame 42, 1.40 s"``). It is
            NOT sent to the model and not part of the cache key: to tell the model what an image
            shows, put a :class:`TextPart` before it.
    """

    data: bytes
    mime: str = "image/png"
    label: str | None = None

    def __post_init__(self) -> None:
        if self.mime not in IMAGE_MIMES:
            raise ConversationError(
                f"image mime {self.mime!r} is not supported; use one of {sorted(IMAGE_MIMES)}"
            )
        if not isinstance(self.data, bytes) or not self.data:
            raise ConversationError(
                f"image {self.label or ''!r} has no bytes: pass the encoded PNG or JPEG file"
            )
        if not self.data.startswith(IMAGE_MIMES[self.mime]):
            raise ConversationError(
                f"image {self.label or ''!r} is not a {self.mime} file (its first bytes are "
                f"{self.data[:8]!r}): encode it as {self.mime} or pass the right mime"
            )

    @cached_property
    def sha256(self) -> str:
        """Hex SHA-256 of the bytes: how the image appears in cache keys and replay files."""
        return hashlib.sha256(self.data).hexdigest()


Part = TextPart | ImagePart


@dataclass(frozen=True)
class Message:
    """One turn of the conversation.

    Attributes:
        role: ``"system"`` (instructions; first message only, text only), ``"user"`` or
            ``"assistant"`` (a previous model reply, text only).
        parts: the content, in order: text and images interleaved as the model should see them.
    """

    role: Role
    parts: tuple[Part, ...]

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise ConversationError(f"message role {self.role!r} is unknown; roles are {', '.join(ROLES)}")
        if not isinstance(self.parts, tuple) or not self.parts:
            raise ConversationError(f"a {self.role} message needs a non-empty tuple of parts")
        for part in self.parts:
            if not isinstance(part, TextPart | ImagePart):
                raise ConversationError(
                    f"message parts must be TextPart or ImagePart, got {type(part).__name__}"
                )
            if isinstance(part, ImagePart) and self.role != "user":
                raise ConversationError(
                    f"a {self.role} message cannot hold an image: put images in user messages"
                )

    @classmethod
    def text(cls, role: Role, text: str) -> Message:
        """A message of one text part."""
        return cls(role, (TextPart(text),))

    @property
    def joined_text(self) -> str:
        """The text parts joined by blank lines (images left out)."""
        return "\n\n".join(part.text for part in self.parts if isinstance(part, TextPart))


def check_conversation(messages: Sequence[Message]) -> tuple[Message, ...]:
    """The messages as a tuple, after checking that every provider can take them.

    Rules: at least one message; a system message only first; the last message from the user
    (a backend asks for the next assistant turn). Consecutive turns of one role are allowed and
    sent as they are.

    Raises:
        ConversationError: a rule is broken; the message says which.
    """
    messages = tuple(messages)
    if not messages:
        raise ConversationError("the conversation is empty: give at least one user message")
    for index, message in enumerate(messages):
        if not isinstance(message, Message):
            raise ConversationError(f"message {index} is a {type(message).__name__}, not a Message")
        if message.role == "system" and index != 0:
            raise ConversationError(f"message {index} is a system message: only the first message may be one")
    if messages[-1].role != "user":
        raise ConversationError(f"the last message is from the {messages[-1].role}: end with a user message")
    return messages


def request_document(
    messages: Sequence[Message], *, temperature: float, max_tokens: int, seed: int | None
) -> dict[str, Any]:
    """The canonical JSON form of a request: what was asked, images as hashes.

    Args:
        messages: the conversation.
        temperature: sampling temperature.
        max_tokens: output-token limit.
        seed: sampling seed, or None.

    Returns:
        ``{"messages": [{"role", "parts": [{"text"} | {"image": {"sha256", "mime", "bytes"}}]}],
        "temperature", "max_tokens", "seed"}``.
    """
    return {
        "messages": [
            {"role": message.role, "parts": [_part_document(part) for part in message.parts]}
            for message in messages
        ],
        "temperature": float(temperature),
        "max_tokens": int(max_tokens),
        "seed": None if seed is None else int(seed),
    }


def _part_document(part: Part) -> dict[str, Any]:
    if isinstance(part, TextPart):
        return {"text": part.text}
    return {"image": {"sha256": part.sha256, "mime": part.mime, "bytes": len(part.data)}}


def digest(document: Any) -> str:
    """Hex SHA-256 of a JSON document in canonical form (sorted keys, no spaces, UTF-8)."""
    text = json.dumps(document, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def request_key(document: dict[str, Any]) -> str:
    """The key of a request whoever answers it (replay files match on it)."""
    return digest({"v": REQUEST_FORMAT_VERSION, "request": document})
